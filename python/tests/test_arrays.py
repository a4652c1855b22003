"""Arrays in and out: dtypes, shapes, conversions, pickling."""

import math
import pickle

import numpy as np
import pytest

import tyrefit
from conftest import RING, TYRE


def test_load_dtypes_and_shapes():
    y = tyrefit.load(RING)
    assert y.frequency_hz.dtype == np.float64 and y.frequency_hz.ndim == 1
    assert y.values.dtype == np.complex128 and y.values.shape == y.frequency_hz.shape
    assert len(y) == y.frequency_hz.size == 3200
    assert y.quantity == "mobility" and y.unit == "m/(N s)"
    assert y.coherence is None
    assert isinstance(y.warnings, list)
    assert np.all(np.diff(y.frequency_hz) > 0)
    assert y.level_db().dtype == np.float64


def test_frf_from_arrays_round_trip(tmp_path):
    y = tyrefit.load(RING)
    z = tyrefit.Frf(y.frequency_hz, y.values)
    np.testing.assert_array_equal(z.values, y.values)
    # lists and real values are accepted (converted to float64 / complex128)
    w = tyrefit.Frf([10.0, 20.0, 30.0], [1.0, 2.0, 3.0], quantity="receptance", coherence=[1, 0.9, 0.8])
    assert w.values.dtype == np.complex128 and w.coherence.dtype == np.float64
    # CSV (exact) and UFF58 (12 significant digits) by extension
    for name, rtol in [("y.csv", 0.0), ("y.uff", 1e-11)]:
        tyrefit.write(z, tmp_path / name)
        back = tyrefit.load(tmp_path / name)
        np.testing.assert_array_equal(back.frequency_hz, z.frequency_hz)
        np.testing.assert_allclose(back.values, z.values, rtol=rtol, atol=0)
    with pytest.raises(tyrefit.TyrefitError, match="output extension"):
        tyrefit.write(z, tmp_path / "y.xlsx")


def test_quantity_conversions_are_exact():
    f = np.array([0.0, 10.0, 100.0])
    h = tyrefit.Frf(f, np.array([1 + 0j, 2 - 1j, 0.5 + 3j]), quantity="receptance")
    y = h.to("mobility")
    iw = 2j * np.pi * f
    np.testing.assert_allclose(y.values, h.values * iw, rtol=1e-15)
    a = y.to("accelerance")
    np.testing.assert_allclose(a.values, h.values * iw**2, rtol=1e-15)
    # dividing by iω drops the 0 Hz line, with a warning
    back = a.to("receptance")
    assert len(back) == 2 and back.warnings
    np.testing.assert_allclose(back.values, h.values[1:], rtol=1e-14)


def test_unit_scales_to_si():
    a = tyrefit.Frf([10.0, 20.0], [1.0, 2.0], quantity="accelerance", unit="g/N")
    np.testing.assert_allclose(a.values.real, [9.80665, 2 * 9.80665], rtol=1e-15)
    assert a.unit == "(m/s^2)/N" and a.original_unit == "g/N"


def test_pickle_is_exact():
    y = tyrefit.load(RING)
    assert pickle.loads(pickle.dumps(y)) == y
    r = tyrefit.fit("ring", y, tyre=TYRE)
    r2 = pickle.loads(pickle.dumps(r))
    assert r2.to_json() == r.to_json() and r2.parameters == r.parameters
    f = np.linspace(20, 400, 50)
    np.testing.assert_array_equal(r2.mobility(f), r.mobility(f))
    c = tyrefit.fit(["ring", "sdof"], y, tyre=TYRE)
    c2 = pickle.loads(pickle.dumps(c))
    assert c2.to_json() == c.to_json() and list(c2) == ["ring", "sdof"]


def test_simulate_and_modes():
    p = {"radius_m": 0.3, "width_m": 0.1, "mass_per_length_kg_m": 1.0, "ei_n_m2": 1.0,
         "ea_n": 1e6, "kr_n_m2": 1e6, "ktheta_n_m2": 5e5, "pressure_pa": 2e5}
    f = np.linspace(10, 500, 7)
    y = tyrefit.simulate("ring", p, f)
    assert y.dtype == np.complex128 and y.shape == (7,)
    h = tyrefit.simulate("ring", p, f, quantity="receptance")
    np.testing.assert_allclose(h * 2j * np.pi * f, y, rtol=1e-14)
    modes = tyrefit.modes("ring", p, max_order=3)
    assert all(set(m) >= {"order", "frequency_hz"} for m in modes)
    # the ring at rest: the breathing-free n ≥ 1 lower branch rises with n
    lower = [m["frequency_hz"] for m in modes if m.get("branch") == "lower"]
    assert lower == sorted(lower) and len(lower) == 3
    with pytest.raises(tyrefit.TyrefitError, match="only the timoshenko model"):
        tyrefit.simulate("ring", p, f, method="fd")


def test_resonances_list():
    peaks = tyrefit.resonances(RING, band=(20, 400))
    assert peaks and all(20 <= p["frequency_hz"] <= 400 for p in peaks)
    assert peaks == tyrefit.resonances(tyrefit.load(RING), band="20:400")


def test_tyre_as_dict_gives_the_same_fit():
    tomllib = pytest.importorskip("tomllib")  # Python ≥ 3.11
    with open(TYRE, "rb") as fh:
        sections = tomllib.load(fh)
    a = tyrefit.fit("ring", RING, tyre=sections)
    b = tyrefit.fit("ring", RING, tyre=TYRE)
    assert a.parameters == b.parameters
    # a dict is checked like a file
    with pytest.raises(tyrefit.TyrefitError, match="unknown section `rng`"):
        tyrefit.fit("ring", RING, tyre=dict(sections, rng={}))
    bad = dict(sections, ring=dict(sections["ring"], radius_m=float("nan")))
    with pytest.raises(tyrefit.TyrefitError, match=r"\[ring\] radius_m: expected a finite number"):
        tyrefit.fit("ring", RING, tyre=bad)


def test_fit_releases_the_gil():
    import threading
    import time

    y = tyrefit.load(RING)
    count = 0
    done = threading.Event()

    def spin():
        nonlocal count
        while not done.is_set():
            count += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        c0, t0 = count, time.perf_counter()
        time.sleep(0.3)
        free_rate = (count - c0) / (time.perf_counter() - t0)
        c0, t0 = count, time.perf_counter()
        tyrefit.fit("all", y, tyre=TYRE)
        elapsed = time.perf_counter() - t0
        fit_rate = (count - c0) / elapsed
    finally:
        done.set()
        t.join()
    # a pure-Python loop advances during the fit only if the fit released the
    # GIL (holding it, the loop would run for one 5 ms switch interval at most)
    assert elapsed > 0.05
    assert fit_rate > 0.2 * free_rate, (fit_rate, free_rate, elapsed)
