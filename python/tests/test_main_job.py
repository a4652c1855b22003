"""The README's main job through Python gives exactly what the command line writes."""

import json

import numpy as np

import tyrefit
from conftest import RING, TYRE


def test_fit_all_matches_cli_fit_json(cli, tmp_path):
    out = tmp_path / "report"
    cli("fit", "--model", "all", "--tyre", TYRE, RING, "--out", out)
    written = (out / "fit.json").read_text()
    results = tyrefit.fit("all", RING, tyre=TYRE)
    assert isinstance(results, tyrefit.FitCollection)
    # the same document, byte for byte
    assert results.to_json() == written
    doc = json.loads(written)
    assert [f["model"] for f in doc["fits"]] == list(results)
    for f in doc["fits"]:
        r = results[f["model"]]
        assert r.parameters == f["parameters"]  # exactly, every parameter
        assert r.free == f["free"]
    assert results.best_by_band == doc["best_by_band"]
    assert results.skipped == {s["model"]: s["reason"] for s in doc["skipped"]}
    # the ring recovers the synthetic tyre and wins the bands below 400 Hz (README)
    ring = results["ring"]
    assert ring.converged
    assert ring.residuals["rms_db"] < 0.2
    assert all(b["best"] == "ring" for b in results.best_by_band if b["hi_hz"] <= 400 and b["best"])


def test_fit_ring_json_matches_cli(cli, tmp_path):
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, RING, "--band", "20:400", "--json", path)
    r = tyrefit.fit("ring", RING, tyre=TYRE, band=(20, 400))
    assert r.to_json() + "\n" == path.read_text()
    doc = r.document()
    assert doc["schema"] == "tyrefit.fit/1"
    assert doc["parameters"] == r.parameters
    # band as text gives the same fit
    assert tyrefit.fit("ring", RING, tyre=TYRE, band="20:400").to_json() == r.to_json()


def test_options_reach_the_fit(cli, tmp_path):
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, RING, "--free", "kr_n_m2,ktheta_n_m2",
        "--orders", "1,2,3", "--no-refine", "--prominence-db", "2", "--json", path)
    r = tyrefit.fit("ring", RING, tyre=TYRE, free=["kr_n_m2", "ktheta_n_m2"], orders=[1, 2, 3],
                    refine=False, prominence_db=2.0)
    assert r.to_json() + "\n" == path.read_text()


def test_resonances_input_matches_cli(cli, tmp_path):
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, "--resonances", "122.05:1,138.35:2", "--json", path)
    r = tyrefit.fit("ring", tyre=TYRE, resonances=[(122.05, 1), (138.35, 2)])
    assert r.to_json() + "\n" == path.read_text()
    assert r.data is None


def test_mobility_regenerates_the_fitted_model():
    y = tyrefit.load(RING)
    r = tyrefit.fit("ring", y, tyre=TYRE)
    f = y.frequency_hz
    fitted = r.mobility(f)
    assert fitted.dtype == np.complex128 and fitted.shape == f.shape
    # the same as simulate() with the fitted parameters
    np.testing.assert_array_equal(fitted, tyrefit.simulate("ring", r.parameters, f))
    np.testing.assert_array_equal(fitted, tyrefit.simulate(None, r, f))
    # the ring fits the synthetic data (1 % noise) to well under 1 dB in 20–400 Hz
    band = (f >= 20) & (f <= 400)
    d = 20 * np.log10(np.abs(fitted[band]) / np.abs(y.values[band]))
    assert np.sqrt(np.mean(d**2)) < 0.2


def test_write_report(tmp_path, cli):
    r = tyrefit.fit("ring", RING, tyre=TYRE)
    r.write_report(tmp_path / "py")
    cli("fit", "--model", "ring", "--tyre", TYRE, RING, "--out", tmp_path / "cli")
    for name in ["fit.json", "curves.csv", "report.html", "level.svg"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
