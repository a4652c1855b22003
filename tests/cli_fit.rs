//! The fit/simulate/modes/resonances commands end to end (assert_cmd).

use assert_cmd::Command;
use num_complex::Complex64;
use predicates::prelude::*;
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

/// The data rows of a canonical mobility CSV: (frequency, value).
fn rows(path: &std::path::Path) -> Vec<(f64, Complex64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], Complex64::new(v[1], v[2]))
        })
        .collect()
}

/// The ring model of a JSON document's `parameters`.
fn ring_of(doc: &serde_json::Value) -> RingModel {
    let p: Parameters = doc["parameters"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_f64().unwrap()))
        .collect();
    RingModel::from_parameters(&p, &ModelOptions::default()).unwrap()
}

/// The CSV written by `simulate` holds the model's mobility on the requested grid
/// (to the CSV's round-trip precision), and `modes --json` the model's modes.
fn assert_simulated(csv: &std::path::Path, model: &RingModel, grid: &[f64]) {
    let got = rows(csv);
    assert_eq!(got.len(), grid.len());
    let f: Vec<f64> = got.iter().map(|r| r.0).collect();
    assert_eq!(f, grid);
    let want = model.mobility(&f);
    for ((fi, y), w) in got.iter().zip(&want) {
        assert!((y - w).norm() <= 1e-14 * w.norm(), "{fi} Hz: {y} vs {w}");
    }
}

fn assert_modes_json(stdout: &[u8], model: &RingModel, max_order: usize) {
    let doc: serde_json::Value = serde_json::from_slice(stdout).unwrap();
    let got = doc["modes"].as_array().unwrap();
    let want = model.modes(max_order);
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g["order"].as_i64().unwrap(), w.order);
        assert_eq!(g["branch"].as_str(), w.branch.as_deref());
        let f = g["frequency_hz"].as_f64().unwrap();
        assert!((f / w.frequency_hz - 1.0).abs() < 1e-12, "{g} vs {w:?}");
    }
}

const TYRE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/measurements/165-70R13.toml");
const MEAS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/measurements/ring_2.0bar_synthetic.csv"
);
const TRUTH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/reference/ring_2.0bar_truth.json"
);

#[test]
fn fit_shipped_measurement_writes_fit_document() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("fit.json");
    tyrefit()
        .args(["fit", "--model", "ring", "--tyre", TYRE, MEAS, "--json"])
        .arg(&json)
        .assert()
        .success()
        .stdout(predicate::str::contains("kr_n_m2"))
        .stdout(predicate::str::contains("resonances"))
        .stdout(predicate::str::contains("residuals"));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["schema"], "tyrefit.fit/1");
    assert_eq!(doc["model"], "ring");
    let kr = doc["parameters"]["kr_n_m2"].as_f64().unwrap();
    let kt = doc["parameters"]["ktheta_n_m2"].as_f64().unwrap();
    assert!((kr / 1.244e6 - 1.0).abs() < 0.02, "{kr}");
    assert!((kt / 9.455e5 - 1.0).abs() < 0.02, "{kt}");
    assert!(doc["resonance_estimate"]["kr_n_m2"].as_f64().is_some());
    assert!(doc["std_error"]["kr_n_m2"].as_f64().unwrap() > 0.0);
    assert_eq!(doc["source"]["sha256"].as_str().unwrap().len(), 64);
    assert_eq!(doc["tool"]["name"], "tyrefit");
    let r0 = &doc["resonances"][0];
    assert_eq!(r0["order"], 1);
    assert_eq!(r0["branch"], "lower");
    assert!(doc["residuals"]["rms_db"].as_f64().unwrap() < 0.2);

    // the fit document drives simulate and modes
    let csv = dir.path().join("fitted.csv");
    tyrefit()
        .args(["simulate", "--params"])
        .arg(&json)
        .args(["--freq", "20:400:1", "--out"])
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("# quantity=mobility"));
    assert_eq!(text.lines().count(), 2 + 381);
    let fitted = ring_of(&doc);
    let grid: Vec<f64> = (20..=400).map(f64::from).collect();
    assert_simulated(&csv, &fitted, &grid);
    let out = tyrefit()
        .args(["modes", "--params"])
        .arg(&json)
        .args(["--max-order", "3", "--json"])
        .assert()
        .success()
        .stdout(predicate::str::contains("\"branch\": \"lower\""));
    assert_modes_json(&out.get_output().stdout, &fitted, 3);
}

#[test]
fn fit_json_to_stdout_and_resonance_list() {
    let out = tyrefit()
        .args([
            "fit",
            "--tyre",
            TYRE,
            "--resonances",
            "123.289308,138.966355,165.733353",
            "--json",
            "-",
        ])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let doc: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(doc["source"]["format"], "resonances");
    assert!((doc["parameters"]["kr_n_m2"].as_f64().unwrap() / 1.244e6 - 1.0).abs() < 1e-5);
}

/// simulate, modes and resonances from a bare parameter file: the simulated curve is
/// the ring's mobility, the listed modes are the ring's, and the peaks `resonances`
/// finds in the simulated curve lie within 1.5 % of the ring's visible lower-branch
/// modes (a damped peak is not the natural frequency: η = 0.05 shifts it by < 1.5 %),
/// with half-power loss factors near the η = 0.05 of the file.
#[test]
fn simulate_modes_resonances_from_bare_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ring.csv");
    tyrefit()
        .args([
            "simulate",
            "--model",
            "ring",
            "--params",
            TRUTH,
            "--freq",
            "20:400:0.5",
            "--out",
        ])
        .arg(&csv)
        .assert()
        .success();
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(TRUTH).unwrap()).unwrap();
    let ring = ring_of(&truth);
    let grid: Vec<f64> = (0..=760).map(|i| 20.0 + 0.5 * i as f64).collect();
    assert_simulated(&csv, &ring, &grid);
    let out = tyrefit()
        .args(["modes", "--params", TRUTH, "--max-order", "2"])
        .assert()
        .success()
        .stdout(predicate::str::contains("123.2893"))
        .stdout(predicate::str::contains("breathing"));
    assert!(!out.get_output().stdout.is_empty());
    let out = tyrefit()
        .args(["modes", "--params", TRUTH, "--max-order", "2", "--json"])
        .assert()
        .success();
    assert_modes_json(&out.get_output().stdout, &ring, 2);
    let out = tyrefit()
        .arg("resonances")
        .arg(&csv)
        .args(["--band", "20:400", "--json"])
        .assert()
        .success()
        .stdout(predicate::str::contains("frequency_hz"));
    let doc: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let found = doc["resonances"].as_array().unwrap();
    assert!(found.len() >= 5, "{found:?}");
    let visible: Vec<f64> = ring
        .modes(12)
        .iter()
        .filter(|m| m.radial_share.unwrap() >= 0.3 && m.frequency_hz < 400.0)
        .map(|m| m.frequency_hz)
        .collect();
    for r in found {
        let f = r["frequency_hz"].as_f64().unwrap();
        let nearest = visible
            .iter()
            .map(|v| (f / v - 1.0).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 0.015,
            "peak at {f} Hz: no mode within 1.5 % ({visible:?})"
        );
        if let Some(eta) = r["loss_factor"].as_f64() {
            assert!((0.035..0.07).contains(&eta), "{f} Hz: η = {eta}");
        }
    }
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    tyrefit()
        .args(["fit", "--model", "ring", "--tyre", TYRE])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("give a mobility FILE"));
    tyrefit()
        .args(["fit", "--model", "wheel", "--tyre", TYRE, MEAS])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown model `wheel`"));
    tyrefit()
        .args(["fit", "--tyre", TYRE, MEAS, "--band", "400:20"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("band"));
    tyrefit()
        .args(["fit", "--tyre", TYRE, MEAS, "--free", "kr"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("`kr`"));
    tyrefit()
        .args(["fit", "--tyre", TYRE, "--resonances", "123,abc"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("abc"));
    tyrefit()
        .args(["fit", "--tyre", "/nonexistent/tyre.toml", MEAS])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("/nonexistent/tyre.toml"));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("p.json");
    std::fs::write(
        &bad,
        r#"{"model": "ring", "parameters": {"radius_m": "big"}}"#,
    )
    .unwrap();
    tyrefit()
        .args(["simulate", "--params"])
        .arg(&bad)
        .args(["--freq", "20:400:1", "--out"])
        .arg(dir.path().join("o.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("radius_m"));
    tyrefit()
        .args(["simulate", "--params", TRUTH, "--freq", "20:400", "--out"])
        .arg(dir.path().join("o.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("LO:HI:STEP"));
    tyrefit()
        .args(["modes", "--model", "plate", "--params", TRUTH])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--model plate"));
    tyrefit()
        .args(["resonances", "/nonexistent/file.csv"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("/nonexistent/file.csv"));
}
