"""The global search (starts, seed, ambiguity_db) and the receiver
(receiver_theta_rad) through Python: the command line's documents, and the
search record and ambiguous statuses in FitResult."""

import json
import math
import pickle

import numpy as np
import pytest

import tyrefit
from conftest import RING, TYRE


def test_search_options_give_the_cli_document(cli, tmp_path):
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, RING, "--starts", "8", "--seed", "7",
        "--ambiguity-db", "0.5", "--json", path)
    r = tyrefit.fit("ring", RING, tyre=TYRE, starts=8, seed=7, ambiguity_db=0.5)
    assert r.to_json() + "\n" == path.read_text()
    s = r.search
    assert (s["starts"], s["seed"], s["ambiguity_db"]) == (8, 7, 0.5)
    assert s == json.loads(path.read_text())["search"]
    # the minima are distinct and best first; the answer is the best one's
    rms = [m["rms_db"] for m in s["minima"]]
    assert rms == sorted(rms) and len(rms) >= 1
    for k, v in s["minima"][0]["parameters"].items():
        assert r.parameters[k] == pytest.approx(v, rel=1e-6), k


def test_defaults_are_the_cli_defaults():
    a = tyrefit.fit("ring", RING, tyre=TYRE)
    b = tyrefit.fit("ring", RING, tyre=TYRE, starts=32, seed=1, ambiguity_db=0.1)
    assert a.to_json() == b.to_json()
    assert (a.search["starts"], a.search["seed"], a.search["ambiguity_db"]) == (32, 1, 0.1)
    # the synthetic measurement has one answer
    assert a.ambiguous == {} and "ambiguous" not in a.status.values()
    # another seed finds the same minimum (to the optimiser's tolerance)
    c = tyrefit.fit("ring", RING, tyre=TYRE, seed=99)
    assert c.search["seed"] == 99
    for k in a.free:
        assert c.parameters[k] == pytest.approx(a.parameters[k], rel=1e-6), k


def test_no_refine_has_no_search_record():
    r = tyrefit.fit("ring", RING, tyre=TYRE, refine=False)
    assert r.search is None and r.ambiguous == {}


FOUR = ["kr_n_m2", "ktheta_n_m2", "mass_per_length_kg_m", "ei_n_m2"]


def test_ambiguous_parameters_are_flagged(cli, tmp_path):
    # ρA and EI free as well: the search finds a second, worse minimum (an
    # alternative order assignment). With a threshold below its rms excess
    # the answer is unique; with one above it, the parameters on which the
    # two minima disagree by more than 10 % are `ambiguous`, with their range
    unique = tyrefit.fit("ring", RING, tyre=TYRE, free=FOUR, ambiguity_db=1.0)
    assert unique.ambiguous == {} and "ambiguous" not in unique.status.values()
    r = tyrefit.fit("ring", RING, tyre=TYRE, free=FOUR, ambiguity_db=3.0)
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, RING, "--free", ",".join(FOUR),
        "--ambiguity-db", "3", "--json", path)
    assert r.to_json() + "\n" == path.read_text()
    minima = r.search["minima"]
    within = [m for m in minima if m["rms_db"] - minima[0]["rms_db"] <= 3.0]
    assert len(within) >= 2 and r.ambiguous, r.search
    assert unique.parameters == r.parameters  # the threshold changes the verdict, not the answer
    for key, (lo, hi) in r.ambiguous.items():
        assert r.status[key] == "ambiguous"
        assert lo <= r.parameters[key] <= hi
        values = [m["parameters"][key] for m in within]
        assert (lo, hi) == (min(values), max(values))
        assert hi > 1.1 * lo  # "more than 10 % away"
        rec = next(a for a in r.search["ambiguous"] if a["key"] == key)
        assert tuple(rec["range"]) == (lo, hi) and rec["minima"] == len(within)
    assert any(n.startswith("ambiguous:") for n in r.notes)
    # pickling (Dask, multiprocessing) keeps the search record and the verdict
    back = pickle.loads(pickle.dumps(r))
    assert back.search == r.search and back.ambiguous == r.ambiguous and back.status == r.status


def test_bad_search_options():
    with pytest.raises(tyrefit.TyrefitError, match="ambiguity_db"):
        tyrefit.fit("ring", RING, tyre=TYRE, ambiguity_db=-1.0)
    with pytest.raises(tyrefit.TyrefitError, match="ambiguity_db"):
        tyrefit.fit("ring", RING, tyre=TYRE, ambiguity_db=math.nan)
    with pytest.raises(OverflowError):
        tyrefit.fit("ring", RING, tyre=TYRE, starts=-1)


def ring_truth():
    return tyrefit.fit("ring", RING, tyre=TYRE).parameters


def test_receiver_symmetry_and_driving_point():
    p = ring_truth()
    f = np.linspace(20, 400, 40)
    y0 = tyrefit.simulate("ring", p, f)
    # θ = 0 is the driving point; a ring at rest is symmetric, Y(θ) = Y(−θ)
    np.testing.assert_array_equal(tyrefit.simulate("ring", p, f, receiver_theta_rad=0.0), y0)
    yp = tyrefit.simulate("ring", p, f, receiver_theta_rad=0.7)
    ym = tyrefit.simulate("ring", p, f, receiver_theta_rad=-0.7)
    np.testing.assert_allclose(yp, ym, rtol=1e-12)
    assert np.max(np.abs(yp - y0) / np.abs(y0)) > 0.1
    with pytest.raises(tyrefit.TyrefitError, match="sdof model has no receiver"):
        tyrefit.simulate("sdof", {"mass_kg": 1.0, "stiffness_n_m": 1e4, "damping_n_s_m": 1.0}, f,
                         receiver_theta_rad=0.5)


def test_transfer_fit_recovers_the_ring(cli, tmp_path):
    truth = ring_truth()
    f = np.arange(20.0, 400.0, 0.5)
    theta = math.pi / 6  # the paper's position 2
    data = tmp_path / "transfer.csv"
    tyrefit.write(tyrefit.Frf(f, tyrefit.simulate("ring", truth, f, receiver_theta_rad=theta)), data)
    r = tyrefit.fit("ring", data, tyre=TYRE, receiver_theta_rad=theta)
    assert r.parameters["receiver_theta_rad"] == theta
    for k in ["kr_n_m2", "ktheta_n_m2"]:
        assert r.parameters[k] == pytest.approx(truth[k], rel=1e-9), k
    assert r.residuals["rms_db"] < 1e-6
    # the same data taken for a driving point: another (wrong) ring
    wrong = tyrefit.fit("ring", data, tyre=TYRE, receiver_theta_rad=0.0)
    assert abs(wrong.parameters["kr_n_m2"] / truth["kr_n_m2"] - 1) > 0.01 or wrong.residuals["rms_db"] > 0.5
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, data, "--receiver-theta-rad", repr(theta), "--json", path)
    assert r.to_json() + "\n" == path.read_text()
    with pytest.raises(tyrefit.TyrefitError, match="receiver_theta_rad"):
        tyrefit.fit("ring", data, tyre=TYRE, receiver_theta_rad=math.inf)


def test_transfer_fit_with_orders_given(tmp_path):
    # at θ = 0.6 rad the n = 3 peak is weak (cos 3θ ≈ −0.23); with the orders
    # given, the receiver's fit recovers the ring exactly (the automatic
    # assignment does not, in the library as of this commit: no physical ring)
    truth = ring_truth()
    f = np.arange(20.0, 400.0, 0.5)
    y = tyrefit.Frf(f, tyrefit.simulate("ring", truth, f, receiver_theta_rad=0.6))
    r = tyrefit.fit("ring", y, tyre=TYRE, receiver_theta_rad=0.6, orders=range(1, 8))
    for k in ["kr_n_m2", "ktheta_n_m2"]:
        assert r.parameters[k] == pytest.approx(truth[k], rel=1e-9), k


@pytest.mark.parametrize("source", ["peaks", "poles"])
def test_resonances_from_gives_the_cli_document(cli, tmp_path, source):
    path = tmp_path / "fit.json"
    cli("fit", "--model", "ring", "--tyre", TYRE, RING, "--resonances-from", source, "--json", path)
    r = tyrefit.fit("ring", RING, tyre=TYRE, resonances_from=source)
    assert r.to_json() + "\n" == path.read_text()


def test_bad_resonances_from():
    with pytest.raises(tyrefit.TyrefitError, match="resonances_from|resonance"):
        tyrefit.fit("ring", RING, tyre=TYRE, resonances_from="guess")
