"""tyrefit.fe and tyrefit.batch against the command line; Ctrl-C stops an FE run."""

import _thread
import json
import threading
import time

import numpy as np
import pytest

import tyrefit

# the coarse tyre of tests/fe_cli.rs (seconds, not minutes)
COARSE = {
    "name": "coarse test tyre",
    "geometry": {"rim_radius_m": 0.1651, "section_width_m": 0.165,
                 "sidewall_height_m": 0.1155, "tread_thickness_m": 0.010},
    "material": {"young_pa": 80e6, "poisson": 0.49, "density_kg_m3": 1100.0},
    "fe": {"tread_element_m": 0.03, "sidewall_elements": 3, "groove_positions_m": [-0.05, 0.05],
           "groove_width_m": 0.012, "groove_depth_m": 0.005, "sectors": 12, "max_order": 12,
           "harmonic_tolerance": 0.0, "patch_radius_m": 0.012, "receiver_theta_rad": 0.5},
}


def toml_text(d):
    lines = [f'name = "{d["name"]}"']
    for section in ["geometry", "material", "fe"]:
        lines.append(f"[{section}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in d[section].items()]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("method", ["harmonic", "periodic"])
def test_fe_matches_cli(cli, tmp_path, method):
    tyre = tmp_path / "t.toml"
    tyre.write_text(toml_text(COARSE))
    out = tmp_path / "fe.csv"
    cli("fe", "--tyre", tyre, "--method", method, "--freq", "50:450:100", "--grooved", "--out", out)
    y = tyrefit.fe(COARSE, method=method, frequency_hz="50:450:100", grooved=True)
    assert y.quantity == "mobility" and y.values.dtype == np.complex128
    ref = tyrefit.load(out)
    np.testing.assert_array_equal(y.frequency_hz, ref.frequency_hz)
    np.testing.assert_array_equal(y.values, ref.values)
    rec = tyrefit.fe(tyre, method=method, frequency_hz=np.arange(50.0, 451.0, 100.0), grooved=True,
                     receiver=True)
    np.testing.assert_array_equal(rec.values, tyrefit.load(tmp_path / "fe.receiver.csv").values)
    assert y.metadata["labels"]["method"] == method


def test_fe_rejects_a_bad_grid_before_solving():
    with pytest.raises(tyrefit.TyrefitError, match="frequency_hz: point 2"):
        tyrefit.fe(COARSE, method="harmonic", frequency_hz=[100.0, 50.0])


def test_ctrl_c_stops_an_fe_run_between_lines():
    # a full-model sweep of 20 000 lines (one sparse LU of the whole ring per
    # line); Ctrl-C after 1 s must stop it within a few lines. The time of one
    # line is measured first, so the bound holds on a loaded machine too
    t0 = time.perf_counter()
    tyrefit.fe(COARSE, method="full", frequency_hz=[100.0])
    line = time.perf_counter() - t0
    timer = threading.Timer(1.0, _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        tyrefit.fe(COARSE, method="full", frequency_hz="1:20000:1")
    elapsed = time.perf_counter() - t0
    timer.cancel()
    # the set-up and the line in progress finish, no more
    assert elapsed < 1.0 + 2.5 * line, (elapsed, line)
    # the next run is not cancelled
    y = tyrefit.fe(COARSE, method="harmonic", frequency_hz=[100.0, 200.0])
    assert len(y) == 2


def test_batch_matches_cli_summary(cli, tmp_path):
    manifest = "measurements/pressure-series/manifest.csv"
    tyre = "measurements/pressure-series/tyre.toml"
    cli("batch", "--model", "ring", "--tyre", tyre, "--manifest", manifest, "--out", tmp_path / "cli")
    calls = []
    summary = tyrefit.batch("ring", manifest, tyre, out=tmp_path / "py",
                            progress=lambda done, total: calls.append((done, total)))
    expected = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert summary == expected
    assert sorted(calls) == [(i, 5) for i in range(1, 6)]
    for name in ["summary.csv", "trend.svg", "index.html"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes()
    # without out, the reports are not kept
    again = tyrefit.batch("ring", manifest, tyre)
    assert [r["parameters"] for r in again["rows"]] == [r["parameters"] for r in expected["rows"]]
    assert all(r["output_dir"] is None for r in again["rows"])


def test_summarize_is_the_batch_summary(tmp_path):
    files = [f"measurements/pressure-series/smooth_{p}bar.csv" for p in ["1.0", "2.0", "3.0"]]
    tyre = "measurements/pressure-series/tyre.toml"
    batch = tyrefit.batch("ring", files, tyre)
    results = [tyrefit.fit("ring", f, tyre, pressure_bar=tyrefit.pressure_from_name(f)) for f in files]
    summary = tyrefit.summarize(results, tyre=tyre)
    assert summary == batch
    # a failure is a row with its error, the others are kept
    bad = tyrefit.summarize(results[:2] + [tyrefit.TyrefitError("x.csv: broken")], files=files,
                            tyre=tyre, out=tmp_path)
    assert bad["failed"] == 1 and bad["rows"][2]["error"] == "x.csv: broken"
    assert (tmp_path / "summary.csv").exists()
