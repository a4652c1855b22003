//! The fit/simulate/modes/resonances commands end to end (assert_cmd).

use assert_cmd::Command;
use predicates::prelude::*;

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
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
    tyrefit()
        .args(["modes", "--params"])
        .arg(&json)
        .args(["--max-order", "3", "--json"])
        .assert()
        .success()
        .stdout(predicate::str::contains("\"branch\": \"lower\""));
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
    tyrefit()
        .args(["modes", "--params", TRUTH, "--max-order", "2"])
        .assert()
        .success()
        .stdout(predicate::str::contains("123.2893"))
        .stdout(predicate::str::contains("breathing"));
    tyrefit()
        .arg("resonances")
        .arg(&csv)
        .args(["--band", "20:400", "--json"])
        .assert()
        .success()
        .stdout(predicate::str::contains("frequency_hz"));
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
