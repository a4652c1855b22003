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

/// A transfer mobility (receiver θ = π/6, the paper's position 2) simulated from the
/// ring with 1 % noise: fitted with the receiver from the tyre file's `[rig]` it gives
/// back kr, kθ within 1 % (and the document holds the receiver angle, not fitted);
/// fitted as a driving point (`--receiver-theta-rad 0`) it does not; the receiver
/// angle cannot be made free.
#[test]
fn fit_a_transfer_mobility() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("transfer.csv");
    tyrefit()
        .args(["simulate", "--params", TRUTH, "--freq", "20:400:0.5"])
        .args([
            "--receiver-theta-rad",
            "0.5235987755982988",
            "--noise",
            "0.01",
        ])
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    let tyre = dir.path().join("t.toml");
    let text = std::fs::read_to_string(TYRE).unwrap();
    std::fs::write(
        &tyre,
        text.replace(
            "[rig]\n",
            "[rig]\nreceiver_theta_rad = 0.5235987755982988\n",
        ),
    )
    .unwrap();
    let fit = |extra: &[&str]| -> serde_json::Value {
        let out = tyrefit()
            .args(["fit", "--model", "ring", "--tyre"])
            .arg(&tyre)
            .arg(&csv)
            .args(extra)
            .args(["--json", "-"])
            .output()
            .unwrap();
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let doc = fit(&[]);
    let p = &doc["parameters"];
    assert!((p["receiver_theta_rad"].as_f64().unwrap() - PI_6).abs() < 1e-15);
    assert!(!doc["free"]
        .as_array()
        .unwrap()
        .iter()
        .any(|k| k == "receiver_theta_rad"));
    let kr = p["kr_n_m2"].as_f64().unwrap();
    let kt = p["ktheta_n_m2"].as_f64().unwrap();
    assert!((kr / 1.244e6 - 1.0).abs() < 0.01, "kr {kr}");
    assert!((kt / 9.455e5 - 1.0).abs() < 0.01, "kθ {kt}");
    assert!(doc["residuals"]["rms_db"].as_f64().unwrap() < 0.2);
    // the same data taken for a driving point: a different (wrong) ring
    let wrong = fit(&["--receiver-theta-rad", "0"]);
    assert_eq!(wrong["parameters"]["receiver_theta_rad"], 0.0);
    assert!(
        wrong["notes"]
            .as_array()
            .unwrap()
            .iter()
            .any(|n| n.as_str().unwrap().contains("driving point (as asked)")),
        "{}",
        wrong["notes"]
    );
    let wrong_rms = wrong["residuals"]["rms_db"]
        .as_f64()
        .unwrap_or(f64::INFINITY);
    let wrong_kr = wrong["parameters"]["kr_n_m2"].as_f64().unwrap_or(0.0);
    assert!(
        wrong_rms > 1.0 || (wrong_kr / 1.244e6 - 1.0).abs() > 0.05,
        "the transfer fitted as a driving point: rms {wrong_rms} dB, kr {wrong_kr}"
    );
    // held, never fitted
    let a = tyrefit()
        .args(["fit", "--model", "ring", "--tyre"])
        .arg(&tyre)
        .arg(&csv)
        .args(["--free", "kr_n_m2,receiver_theta_rad"])
        .assert()
        .code(2);
    let e = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(
        e.contains("receiver_theta_rad") && e.contains("never fitted"),
        "{e}"
    );
}

const PI_6: f64 = std::f64::consts::FRAC_PI_6;

/// The shipped FE receiver curve (`tyrefit fe` writes `# response: receiver (θ = …)`)
/// is fitted as the transfer to the tyre file's `[fe]` receiver, and says so; its
/// driving-point curve as the driving point.
#[test]
#[allow(clippy::approx_constant)] // 0.5236: the tyre file's [fe] value, not π/6
fn fe_receiver_file_is_fitted_at_the_fe_receiver() {
    let root = env!("CARGO_MANIFEST_DIR");
    let tyre = format!("{root}/measurements/165-70R13-fe-consistent.toml");
    for (file, theta) in [
        ("fe_165-70R13_smooth.receiver.csv", 0.5236),
        ("fe_165-70R13_smooth.csv", 0.0),
    ] {
        let out = tyrefit()
            .args(["fit", "--model", "ring", "--tyre", &tyre])
            .arg(format!("{root}/measurements/{file}"))
            .args(["--free", "kr_n_m2,ktheta_n_m2,mass_per_length_kg_m,ei_n_m2"])
            .args(["--json", "-"])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(doc["parameters"]["receiver_theta_rad"], theta, "{file}");
        let notes = doc["notes"].to_string();
        if theta != 0.0 {
            assert!(notes.contains("from [fe] receiver_theta_rad"), "{notes}");
            assert!(notes.contains("not used"), "the 75 Hz bump: {notes}");
        }
        // the ring describes the FE curve to a few dB at both positions
        let rms = doc["residuals"]["rms_db"].as_f64().unwrap();
        assert!(rms < 2.5, "{file}: {rms} dB");
    }
}
