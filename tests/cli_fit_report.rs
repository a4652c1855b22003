//! `tyrefit fit --model all --out DIR`: every model the tyre file can
//! parametrise is fitted, the others are listed as skipped, and the report
//! files are written and parse.

use std::path::PathBuf;

use assert_cmd::Command;
use serde_json::Value;

fn root(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tyrefit-fit-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn model_all_writes_every_fit_and_the_best_model_per_band() {
    let out = tmpdir("all");
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["fit", "--model", "all", "--tyre"])
        .arg(root("measurements/165-70R13.toml"))
        .arg(root("measurements/ring_2.0bar_synthetic.csv"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(doc["schema"], "tyrefit.fit/1");
    let fits = doc["fits"].as_array().unwrap();
    let names: Vec<&str> = fits.iter().map(|f| f["model"].as_str().unwrap()).collect();
    assert_eq!(names, ["ring", "plate", "timoshenko", "sdof"]);
    // The data are a ring model's: the ring fits them to well under 0.2 dB RMS and
    // recovers kr, kθ (truth 1.244e6, 9.455e5 N/m²) within 1 %.
    let ring = &fits[0];
    assert!(ring["residuals"]["rms_db"].as_f64().unwrap() < 0.2);
    let kr = ring["parameters"]["kr_n_m2"].as_f64().unwrap();
    let kt = ring["parameters"]["ktheta_n_m2"].as_f64().unwrap();
    assert!((kr / 1.244e6 - 1.0).abs() < 0.01, "kr {kr}");
    assert!((kt / 9.455e5 - 1.0).abs() < 0.01, "ktheta {kt}");
    // Per band, the best model below 300 Hz is the ring (the data's own model).
    let bands = doc["best_by_band"].as_array().unwrap();
    assert!(!bands.is_empty());
    for b in bands
        .iter()
        .filter(|b| b["hi_hz"].as_f64().unwrap() < 300.0)
    {
        assert_eq!(b["best"], "ring", "band {}", b["centre_hz"]);
    }
    // curves.csv: frequency, measured and each model's re/im/level.
    let csv = std::fs::read_to_string(out.join("curves.csv")).unwrap();
    let header = csv.lines().find(|l| !l.starts_with('#')).unwrap();
    for m in ["ring", "plate", "timoshenko", "sdof"] {
        assert!(header.contains(m), "{header}");
    }
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<svg") && html.contains("ring_2.0bar_synthetic.csv"));
    assert!(std::fs::read_to_string(out.join("level.svg"))
        .unwrap()
        .starts_with("<"));
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn model_all_skips_what_the_tyre_file_cannot_parametrise() {
    let out = tmpdir("skip");
    let tyre = out.join("empty.toml");
    std::fs::write(&tyre, "name = \"nothing but a name\"\n").unwrap();
    let json = out.join("fit.json");
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["fit", "--model", "all", "--tyre"])
        .arg(&tyre)
        .arg(root("measurements/sdof_mobility_ascii.uff"))
        .arg("--json")
        .arg(&json)
        .assert()
        .success()
        .stdout(predicates::str::contains("skipped ring"));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let fitted: Vec<&str> = doc["fits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["model"].as_str().unwrap())
        .collect();
    assert!(fitted.contains(&"sdof"), "{fitted:?}");
    let skipped = doc["skipped"].as_array().unwrap();
    assert!(skipped
        .iter()
        .any(|s| s["model"] == "ring" && !s["reason"].as_str().unwrap().is_empty()));
    // The SDOF file's own parameters (m = 10 kg, k = 1e6 N/m, c = 50 N s/m) come back.
    let sdof = doc["fits"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["model"] == "sdof")
        .unwrap();
    let k = sdof["parameters"]["stiffness_n_m"].as_f64().unwrap();
    assert!((k / 1e6 - 1.0).abs() < 1e-3, "k {k}");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn single_model_out_writes_one_document() {
    let out = tmpdir("one");
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["fit", "--model", "ring", "--tyre"])
        .arg(root("measurements/165-70R13.toml"))
        .arg(root("measurements/ring_2.0bar_synthetic.csv"))
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(doc["model"], "ring");
    assert!(doc["resonance_estimate"].is_object());
    std::fs::remove_dir_all(&out).unwrap();
}

/// Review 3.11: `fit --out` naming an existing file (or a path under one) is
/// refused up front with one line naming it: nothing is fitted or written
/// (not even `--json`), and the file is left alone.
#[test]
fn fit_out_that_is_a_file_is_refused_up_front() {
    let dir = tmpdir("out-is-file");
    let target = dir.join("a.json");
    std::fs::write(&target, "keep me").unwrap();
    let json = dir.join("fit.json");
    for (out, want) in [
        (
            target.clone(),
            format!(
                "--out {}: must be a directory (it is a file)",
                target.display()
            ),
        ),
        (
            target.join("sub"),
            format!(
                "--out {}: must be a directory ({} is a file)",
                target.join("sub").display(),
                target.display()
            ),
        ),
    ] {
        let run = Command::cargo_bin("tyrefit")
            .unwrap()
            .args(["fit", "--model", "ring", "--tyre"])
            .arg(root("measurements/165-70R13.toml"))
            .arg(root("measurements/ring_2.0bar_synthetic.csv"))
            .arg("--json")
            .arg(&json)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2));
        let e = String::from_utf8_lossy(&run.stderr);
        assert_eq!(e.trim_end(), format!("tyrefit: error: {want}"));
        assert!(!e.contains("os error"), "{e}");
        assert!(run.stdout.is_empty());
        assert!(!json.exists(), "--json written before --out was checked");
    }
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `simulate` regenerates a fitted model from a `--model all` collection and from
/// a batch summary row; the ring chosen from the collection is the same model as
/// the one fitted alone, so both curves agree to the last bit.
#[test]
fn simulate_reads_collections_and_summary_rows() {
    let out = tmpdir("simulate");
    let data = root("measurements/ring_2.0bar_synthetic.csv");
    let tyre = root("measurements/165-70R13.toml");
    let bin = || Command::cargo_bin("tyrefit").unwrap();
    bin()
        .args(["fit", "--model", "all", "--tyre"])
        .arg(&tyre)
        .arg(&data)
        .arg("--json")
        .arg(out.join("all.json"))
        .assert()
        .success();
    bin()
        .args(["fit", "--model", "ring", "--tyre"])
        .arg(&tyre)
        .arg(&data)
        .arg("--json")
        .arg(out.join("ring.json"))
        .assert()
        .success();
    let sim = |params: &PathBuf, extra: &[&str], csv: &str| {
        bin()
            .arg("simulate")
            .arg("--params")
            .arg(params)
            .args(extra)
            .args(["--freq", "20:400:5", "--out"])
            .arg(out.join(csv))
            .assert()
            .success();
        std::fs::read_to_string(out.join(csv)).unwrap()
    };
    let from_collection = sim(&out.join("all.json"), &["--model", "ring"], "a.csv");
    let alone = sim(&out.join("ring.json"), &[], "b.csv");
    assert_eq!(from_collection, alone);
    assert_eq!(
        from_collection
            .lines()
            .filter(|l| !l.starts_with('#'))
            .count(),
        1 + 77
    );
    // A collection without --model is ambiguous: a clear usage error.
    bin()
        .arg("simulate")
        .arg("--params")
        .arg(out.join("all.json"))
        .args(["--freq", "20:400:5", "--out"])
        .arg(out.join("c.csv"))
        .assert()
        .code(2)
        .stderr(predicates::prelude::PredicateBooleanExt::and(
            predicates::str::contains("--model: "),
            predicates::str::contains("choose one"),
        ));
    // A batch summary row by label.
    let summary = root("reports/pressure-series/summary.json");
    let row = sim(&summary, &["--label", "smooth_2.0bar"], "d.csv");
    assert!(row.starts_with("# quantity=mobility"));
    std::fs::remove_dir_all(&out).unwrap();
}
