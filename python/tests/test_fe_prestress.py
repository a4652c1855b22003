"""tyrefit.fe about the inflated state (pressure_pa, prestress), against
`tyrefit fe --pressure-pa --prestress` (docs/prestress.md §5.1)."""

import numpy as np
import pytest

import tyrefit
from test_fe_batch import COARSE, toml_text

GRID = "60:300:60"


@pytest.mark.parametrize("prestress", ["linear", "nonlinear"])
def test_prestressed_fe_matches_cli(cli, tmp_path, prestress):
    tyre = tmp_path / "t.toml"
    tyre.write_text(toml_text(COARSE))
    out = tmp_path / "fe.csv"
    cli("fe", "--tyre", tyre, "--method", "harmonic", "--freq", GRID, "--pressure-pa", "2e5",
        "--prestress", prestress, "--out", out)
    y = tyrefit.fe(COARSE, method="harmonic", frequency_hz=GRID, pressure_pa=2e5, prestress=prestress)
    np.testing.assert_array_equal(y.values, tyrefit.load(out).values)
    labels = y.metadata["labels"]
    assert labels["pressure_pa"] == "200000" and prestress in labels["prestress"]


def first_peak_hz(y):
    a = np.abs(y.values)
    i = next(i for i in range(1, len(a) - 1) if a[i] > a[i - 1] and a[i] > a[i + 1])
    return y.frequency_hz[i]


def test_pressure_stiffens_and_zero_is_unstressed():
    f = np.arange(60.0, 180.0, 1.0)
    free = tyrefit.fe(COARSE, method="harmonic", frequency_hz=f)
    zero = tyrefit.fe(COARSE, method="harmonic", frequency_hz=f, pressure_pa=0.0)
    # 0 Pa is the unstressed model bit for bit (COARSE has no [rig] pressure)
    np.testing.assert_array_equal(zero.values, free.values)
    # inflation tensions the carcass: the first resonance rises with pressure
    lin = [tyrefit.fe(COARSE, method="harmonic", frequency_hz=f, pressure_pa=p, prestress="linear")
           for p in [1e5, 2e5]]
    peaks = [first_peak_hz(y) for y in [free] + lin]
    assert peaks == sorted(peaks) and peaks[0] < peaks[1] < peaks[2], peaks
    # the nonlinear state differs from the linear one by O(p): the same first
    # resonance to within 2 % at 2 bar, but not the same response
    non = tyrefit.fe(COARSE, method="harmonic", frequency_hz=f, pressure_pa=2e5, prestress="nonlinear")
    assert first_peak_hz(non) == pytest.approx(peaks[2], rel=0.02)
    assert np.max(np.abs(non.values - lin[1].values)) > 0


def test_prestress_errors():
    with pytest.raises(tyrefit.TyrefitError, match=r"pressure_pa -1: must be ≥ 0 Pa"):
        tyrefit.fe(COARSE, method="harmonic", frequency_hz=[100.0], pressure_pa=-1.0)
    with pytest.raises(tyrefit.TyrefitError, match="prestress `quadratic`: expected linear or nonlinear"):
        tyrefit.fe(COARSE, method="harmonic", frequency_hz=[100.0], pressure_pa=1e5, prestress="quadratic")
    y = tyrefit.fe(COARSE, method="harmonic", frequency_hz=[100.0], prestress="linear")
    assert any("no effect at 0 Pa" in w for w in y.warnings)
