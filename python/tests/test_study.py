"""tyrefit.study: the pressure study (an FE mobility per inflation pressure,
the models fitted to each, trends), against tyrefit.fe and tyrefit.fit."""

import json

import numpy as np
import pytest

import tyrefit
from test_fe_batch import COARSE

GRID = "20:400:2"


def test_study_is_fe_then_fit_at_each_pressure(tmp_path):
    calls = []
    s = tyrefit.study(COARSE, [0.0, 1.0, 2.0], tmp_path, method="harmonic", frequency_hz=GRID,
                      prestress="linear", models=["sdof"], fit_reports=False,
                      progress=lambda *a: calls.append(a))
    assert s["schema"] == "tyrefit.study/1" and s["failed"] == 0
    assert s == json.loads((tmp_path / "summary.json").read_text())
    assert [p["pressure_bar"] for p in s["points"]] == [0.0, 1.0, 2.0]
    assert max(c[0] for c in calls) == 3 and all(c[1] == 3 for c in calls)
    rows = s["models"][0]["fitted"]["rows"]
    for p, row in zip(s["points"], rows):
        # the study's FE mobility is tyrefit.fe's at that pressure, exactly
        y = tyrefit.fe(COARSE, method="harmonic", frequency_hz=GRID, pressure_pa=p["pressure_pa"],
                       prestress="linear")
        written = tyrefit.load(tmp_path / p["fe_file"])
        np.testing.assert_array_equal(written.values, y.values)
        # and its fit is tyrefit.fit's of that mobility
        assert row["parameters"] == tyrefit.fit("sdof", y).parameters
    # inflation stiffens the tyre: the SDOF stiffness rises with pressure
    k = [r["parameters"]["stiffness_n_m"] for r in rows]
    assert k[0] < k[1] < k[2], k


def test_study_errors(tmp_path):
    with pytest.raises(tyrefit.TyrefitError, match="pressure"):
        tyrefit.study(COARSE, [1.0, 1.0], tmp_path, method="harmonic")
    with pytest.raises(tyrefit.TyrefitError, match="method"):
        tyrefit.study(COARSE, [1.0], tmp_path, method="full")
    with pytest.raises(tyrefit.TyrefitError, match="unknown model"):
        tyrefit.study(COARSE, [1.0], tmp_path, models=["donut"])
