"""Many fits and FE runs mapped over dask.distributed on a LocalCluster."""

import numpy as np
import pytest

import tyrefit
import tyrefit.distributed as td
from conftest import need

distributed = need("distributed")

from test_fe_batch import COARSE  # noqa: E402

SERIES = "measurements/pressure-series"


@pytest.fixture(scope="module")
def client():
    # two worker processes: the tasks and their results cross process
    # boundaries by pickling, as on a cluster
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            yield c


def test_fits_over_dask_give_the_batch_summary(client):
    files = [f"{SERIES}/smooth_{p}bar.csv" for p in ["1.0", "1.5", "2.0", "2.5", "3.0"]]
    tyre = f"{SERIES}/tyre.toml"
    summary = td.fit_many(client, "ring", files + [f"{SERIES}/missing_2.0bar.csv"], tyre)
    batch = tyrefit.batch("ring", files, tyre)
    assert summary["rows"][:5] == batch["rows"]
    assert summary["rows"][5]["status"] == "failed"
    assert "missing_2.0bar.csv" in summary["rows"][5]["error"]
    assert summary["failed"] == 1
    assert summary["trends"] == batch["trends"]  # the failed row stays out of the trends


def test_results_come_back_whole(client):
    futures = client.map(tyrefit.fit, ["ring", "sdof"], [f"{SERIES}/smooth_2.0bar.csv"] * 2,
                         [f"{SERIES}/tyre.toml"] * 2, pure=False)
    ring, sdof = client.gather(futures)
    local = tyrefit.fit("ring", f"{SERIES}/smooth_2.0bar.csv", f"{SERIES}/tyre.toml")
    assert ring.to_json() == local.to_json()
    f = np.linspace(20, 400, 11)
    np.testing.assert_array_equal(ring.mobility(f), local.mobility(f))
    assert sdof.model == "sdof"


def test_fe_variants_over_dask(client):
    # a design study: the same tyre at three Young's moduli, one FE run per task
    variants = []
    for e in [60e6, 80e6, 100e6]:
        t = {k: dict(v) if isinstance(v, dict) else v for k, v in COARSE.items()}
        t["material"]["young_pa"] = e
        variants.append(t)
    grid = [100.0, 200.0, 300.0]
    frfs = td.fe_many(client, variants, method="harmonic", frequency_hz=grid)
    for t, y in zip(variants, frfs):
        np.testing.assert_array_equal(y.values, tyrefit.fe(t, method="harmonic", frequency_hz=grid).values)
    # stiffer rubber, higher first resonance: the mobility at 100 Hz (below it) falls
    assert abs(frfs[0].values[0]) > abs(frfs[2].values[0])


def test_fe_design_study_gathered_into_the_summary(client):
    # one FE run per inflation pressure, one SDOF fit per FE mobility (each
    # its own task), gathered into the batch summary with the trend
    pressures = [1.0, 2.0, 3.0]
    grid = "20:400:2"
    broken = dict(COARSE, material=dict(COARSE["material"], poisson=0.7))  # no such rubber
    s = td.fe_fit_many(client, "sdof", [COARSE] * 3 + [broken], labels=["1 bar", "2 bar", "3 bar", "bad"],
                       pressures_bar=pressures + [2.0],
                       fe=dict(method="harmonic", frequency_hz=grid, prestress="linear"))
    assert s["schema"] == "tyrefit.summary/1" and s["failed"] == 1
    assert [r["label"] for r in s["rows"]] == ["1 bar", "2 bar", "3 bar", "bad"]
    assert s["rows"][3]["status"] == "failed" and "poisson" in s["rows"][3]["error"]
    # each row is the fit of that FE run, computed here
    for p, row in zip(pressures, s["rows"]):
        y = tyrefit.fe(COARSE, method="harmonic", frequency_hz=grid, pressure_pa=p * 1e5, prestress="linear")
        assert row["parameters"] == tyrefit.fit("sdof", y, pressure_bar=p).parameters
        assert row["pressure_bar"] == p
    # inflation stiffens the tyre: the SDOF stiffness rises with pressure
    k = [r["parameters"]["stiffness_n_m"] for r in s["rows"][:3]]
    assert k[0] < k[1] < k[2]
    trend = next(t for t in s["trends"] if t["parameter"] == "stiffness_n_m")
    assert trend["slope_per_bar"] > 0 and trend["points"] == 3
