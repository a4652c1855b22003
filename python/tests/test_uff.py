"""A UFF dataset read by pyuff and passed in as arrays gives the fit of the file."""

import numpy as np
import pytest

import tyrefit
from conftest import RING, TYRE, need

pyuff = need("pyuff")


def frf_from_pyuff(path, quantity="mobility"):
    u = pyuff.UFF(str(path))
    first_58 = list(u.get_set_types()).index(58)  # tyrefit writes a dataset 164 (units) first
    d = u.read_sets(first_58)
    assert d["type"] == 58 and d["func_type"] == 4
    return tyrefit.Frf(d["x"], d["data"], quantity=quantity)


def test_sdof_file_written_by_pyuff():
    path = "measurements/sdof_mobility_ascii.uff"
    arrays = frf_from_pyuff(path)
    from_file = tyrefit.load(path)
    np.testing.assert_array_equal(arrays.frequency_hz, from_file.frequency_hz)
    np.testing.assert_array_equal(arrays.values, from_file.values)
    a = tyrefit.fit("sdof", arrays)
    b = tyrefit.fit("sdof", path)
    assert a.parameters == b.parameters and a.std_error == b.std_error
    # the shipped file is m = 10 kg, k = 1e6 N/m, c = 50 N s/m
    assert a.parameters["mass_kg"] == pytest.approx(10.0, rel=1e-6)


def test_ring_written_as_uff_read_by_pyuff(tmp_path):
    uff = tmp_path / "ring.uff"
    tyrefit.write(tyrefit.load(RING), uff)
    arrays = frf_from_pyuff(uff)
    a = tyrefit.fit("ring", arrays, tyre=TYRE)
    b = tyrefit.fit("ring", uff, tyre=TYRE)
    assert a.parameters == b.parameters and a.std_error == b.std_error
    # UFF58 holds 12 significant digits: the CSV's fit to within them
    c = tyrefit.fit("ring", RING, tyre=TYRE)
    for k in a.free:
        assert a.parameters[k] == pytest.approx(c.parameters[k], rel=1e-8)
