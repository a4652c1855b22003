//! Command-line behaviour found wanting by an adversarial review of the CLI (session 2):
//! each test reproduces a finding and checks the fix.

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
const SDOF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/measurements/sdof_mobility_canonical.csv"
);
const TRUTH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/reference/ring_2.0bar_truth.json"
);

/// A flat mobility, 20–800 Hz: no resonance anywhere.
fn flat_file(dir: &std::path::Path) -> std::path::PathBuf {
    let mut s = String::from("# quantity=mobility unit=m/(N s)\nfrequency_hz,re,im\n");
    for f in 20..=800 {
        s.push_str(&format!("{f}.0,1e-4,0.0\n"));
    }
    let p = dir.join("flat.csv");
    std::fs::write(&p, s).unwrap();
    p
}

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

#[test]
fn modes_max_order_is_bounded() {
    tyrefit()
        .args(["modes", "--params", TRUTH, "--max-order", "100000000"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--max-order 100000000: at most 10000",
        ));
}

#[test]
fn modes_lists_the_free_ring_rigid_body_modes() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("rigid.json");
    std::fs::write(
        &p,
        r#"{"model":"ring","parameters":{"radius_m":0.275,"width_m":0.165,"mass_per_length_kg_m":1.815,"ea_n":1.32e5,"ei_n_m2":1.1,"pressure_pa":0,"rotation_rad_s":0,"kr_n_m2":0,"ktheta_n_m2":0}}"#,
    )
    .unwrap();
    let out = tyrefit()
        .args(["modes", "--json", "--max-order", "3", "--params"])
        .arg(&p)
        .assert()
        .success();
    let doc: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    let modes = doc["modes"].as_array().unwrap();
    let zero: Vec<(i64, &str)> = modes
        .iter()
        .filter(|m| m["frequency_hz"].as_f64() == Some(0.0))
        .map(|m| (m["order"].as_i64().unwrap(), m["branch"].as_str().unwrap()))
        .collect();
    assert_eq!(zero, vec![(0, "rotation"), (1, "lower")], "{modes:?}");
    assert!(modes
        .iter()
        .any(|m| m["order"] == 1 && m["branch"] == "upper"));
}

#[test]
fn an_overriding_unit_is_reported_by_fit_and_resonances() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("fit.json");
    tyrefit()
        .args(["fit", "--model", "sdof", SDOF, "--unit", "g/N", "--json"])
        .arg(&json)
        .assert()
        .success()
        .stdout(predicate::str::contains("overrides"));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let notes: Vec<&str> = doc["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .collect();
    assert!(
        notes
            .iter()
            .any(|n| n.starts_with("input:") && n.contains("g/N")),
        "{notes:?}"
    );
    tyrefit()
        .args(["resonances", SDOF, "--unit", "g/N"])
        .assert()
        .success()
        .stderr(predicate::str::contains("warning:").and(predicate::str::contains("g/N")));
}

#[test]
fn no_resonance_is_an_error_for_plate_and_resonances() {
    let dir = tempfile::tempdir().unwrap();
    let flat = flat_file(dir.path());
    let a = tyrefit()
        .args(["fit", "--model", "plate", "--tyre", TYRE])
        .arg(&flat)
        .assert()
        .code(2);
    let e = stderr_of(&a);
    assert!(
        e.contains("no resonance found") && e.contains("flat.csv"),
        "{e}"
    );
    assert!(!e.contains("panicked"));
    // `all` fits nothing and says why for each model
    tyrefit()
        .args(["fit", "--model", "all", "--tyre", TYRE])
        .arg(&flat)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("plate:").and(predicate::str::contains("no resonance")));
    tyrefit()
        .arg("resonances")
        .arg(&flat)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no resonance found in 20–800 Hz"));
}

#[test]
fn fit_option_values_are_checked() {
    for (args, want) in [
        (
            vec!["--prominence-db", "nan"],
            "--prominence-db NaN: must be a finite number of dB ≥ 0",
        ),
        (
            vec!["--prominence-db", "-5"],
            "--prominence-db -5: must be a finite number of dB ≥ 0",
        ),
        (
            vec!["--orders", "1000000,2000000"],
            "--orders: order 1000000 is out of range",
        ),
        // a negative number reaches tyrefit's own check, not clap's `-- -5` tip
        (vec!["--band", "-5:100"], "-5"),
    ] {
        let a = tyrefit()
            .args(["fit", "--tyre", TYRE, MEAS])
            .args(&args)
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(e.contains(want), "{args:?}: {e}");
        assert!(!e.contains("tip:"), "{args:?}: {e}");
    }
    tyrefit()
        .args(["resonances", MEAS, "--prominence-db", "nan"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("prominence_db"));
}

#[test]
fn wrong_orders_are_reported_against_the_final_table() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("fit.json");
    tyrefit()
        .args(["fit", "--tyre", TYRE, MEAS, "--orders", "2,1", "--json"])
        .arg(&json)
        .assert()
        // the wrong orders used to leave the refinement unconverged (exit 2); the
        // global stage (issue 10) now converges from its other starts, but the
        // resonance table keeps the orders given and the note must name its worst row
        .success();
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // the worst row of the reported table ...
    let worst = doc["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            let m = r["measured_hz"].as_f64().unwrap();
            let x = r["model_hz"].as_f64().unwrap();
            (100.0 * (x / m - 1.0), m)
        })
        .max_by(|a, b| a.0.abs().total_cmp(&b.0.abs()))
        .unwrap();
    assert!(worst.0.abs() > 5.0, "{worst:?}");
    // ... is the one the note names, with its percentage
    let note = doc["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|n| n.as_str())
        .find(|n| n.starts_with("poor resonance match"))
        .expect("a poor-match note")
        .to_string();
    assert!(note.contains(&format!("{:.2} Hz", worst.1)), "{note}");
    assert!(note.contains(&format!("{:+.1} %", worst.0)), "{note}");
    assert!(note.contains("the `orders` option"), "{note}");
}

#[test]
fn negative_rim_mass_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(TYRE).unwrap();
    let bad = regex_free_replace(&text, "rim_mass_kg", "-8.0");
    let t = dir.path().join("t.toml");
    std::fs::write(&t, bad).unwrap();
    tyrefit()
        .args(["fit", "--model", "plate", "--tyre"])
        .arg(&t)
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/measurements/fe_165-70R13_smooth.csv"
        ))
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "[rig] rim_mass_kg: must be > 0 kg",
        ));
}

/// Replace the value of `key = …` on its line.
fn regex_free_replace(text: &str, key: &str, value: &str) -> String {
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .map(|l| {
            if l.trim_start().starts_with(key) && l.contains('=') {
                found = true;
                format!("{key} = {value}")
            } else {
                l.to_string()
            }
        })
        .collect();
    assert!(found, "{key} not in the tyre file");
    out.join("\n") + "\n"
}

const FE_SMOOTH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/measurements/fe_165-70R13_smooth.csv"
);

/// Issue 4's plate options reach the Appendix A steps: `--bx-by-ratio` splits Bxy and
/// `--high-band` is the band the bending step averages over.
#[test]
fn plate_high_band_and_bx_by_ratio_options() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("p.json");
    tyrefit()
        .args([
            "fit",
            "--model",
            "plate",
            "--tyre",
            TYRE,
            FE_SMOOTH,
            "--no-refine",
        ])
        .args(["--high-band", "1000:2000", "--bx-by-ratio", "3", "--json"])
        .arg(&json)
        .assert()
        .success();
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let p = &doc["parameters"];
    let (bx, by) = (p["bx_n_m"].as_f64().unwrap(), p["by_n_m"].as_f64().unwrap());
    assert!((bx / by - 3.0).abs() < 1e-12, "Bx/By = {}", bx / by);
    let bending = doc["steps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["step"] == "bending")
        .unwrap();
    assert_eq!(bending["high_band_hz"], serde_json::json!([1000.0, 2000.0]));
    assert_eq!(bending["bx_by_ratio"], 3.0);
    // √(Bx By) is what the mean of Re Y determines: the same for any ratio
    let json2 = dir.path().join("p2.json");
    tyrefit()
        .args([
            "fit",
            "--model",
            "plate",
            "--tyre",
            TYRE,
            FE_SMOOTH,
            "--no-refine",
        ])
        .args(["--high-band", "1000:2000", "--json"])
        .arg(&json2)
        .assert()
        .success();
    let d2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json2).unwrap()).unwrap();
    let (bx2, by2) = (
        d2["parameters"]["bx_n_m"].as_f64().unwrap(),
        d2["parameters"]["by_n_m"].as_f64().unwrap(),
    );
    assert!(((bx * by).sqrt() / (bx2 * by2).sqrt() - 1.0).abs() < 1e-12);
    assert!((bx2 / by2 - 2.0).abs() < 1e-12, "default ratio 2");
    // a high band outside the data is refused, naming the band
    tyrefit()
        .args(["fit", "--model", "plate", "--tyre", TYRE, FE_SMOOTH])
        .args(["--high-band", "5000:6000"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "--high-band 5000–6000 Hz: no data",
        ));
}

#[test]
fn fit_all_prints_the_best_model_per_band() {
    let out = tyrefit()
        .args(["fit", "--model", "all", "--tyre", TYRE, MEAS])
        .assert()
        .success();
    let text = String::from_utf8_lossy(&out.get_output().stdout).into_owned();
    let start = text
        .find("best model per one-third-octave band")
        .unwrap_or_else(|| panic!("no best-by-band table in\n{text}"));
    let rows: Vec<&str> = text[start..].lines().skip(2).collect();
    // 20 Hz … 800 Hz bands of the 10–810 Hz file, each naming its best model
    let row_100 = rows
        .iter()
        .find(|r| r.split_whitespace().next() == Some("100"))
        .unwrap();
    assert_eq!(row_100.split_whitespace().last(), Some("ring"), "{row_100}");
    assert!(rows.len() >= 10, "{rows:?}");
}

/// Parameter errors name the file they came from (tyre file with section and, for the
/// shared sections, the line; parameter file of simulate/modes).
#[test]
fn parameter_errors_name_their_file() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.toml");
    for (text, want) in [
        (
            "[ring]\nradius_m = -0.275\n",
            "t.toml: [ring] radius_m: must be > 0",
        ),
        (
            "[ring]\nradius_mm = 0.275\n",
            "t.toml:2: [ring] radius_mm: not a ring parameter",
        ),
        (
            "[rig]\npressure_pa = -2e5\n",
            "t.toml:2: [rig] pressure_pa: must be ≥ 0 Pa",
        ),
    ] {
        std::fs::write(&t, text).unwrap();
        let a = tyrefit()
            .args(["fit", "--model", "all", "--tyre"])
            .arg(&t)
            .arg(MEAS)
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(e.contains(want), "{text}: {e}");
    }
    let p = dir.path().join("partial.json");
    std::fs::write(&p, r#"{"model":"ring","parameters":{"radius_m":0.275}}"#).unwrap();
    for cmd in [
        vec!["simulate", "--freq", "10:20:1", "--out", "x.csv"],
        vec!["modes"],
    ] {
        let out = dir.path().join("x.csv");
        let a = tyrefit()
            .args(&cmd[..1])
            .arg("--params")
            .arg(&p)
            .args(cmd[1..].iter().map(|s| {
                if *s == "x.csv" {
                    out.to_string_lossy().into_owned()
                } else {
                    s.to_string()
                }
            }))
            .assert()
            .code(2);
        let e = stderr_of(&a);
        assert!(
            e.contains("partial.json: parameter `width_m`: missing"),
            "{cmd:?}: {e}"
        );
    }
}

/// `simulate --noise σ` multiplies each line by `1 + ε`, ε complex normal with
/// `E|ε|² = σ²` (real and imaginary parts σ/√2 each), independent of the level: over
/// 3801 lines the sample RMS of `Y_noisy/Y − 1` is σ within 5 % (3σ of its sampling
/// error), its mean is zero, the real and imaginary parts share the variance, and the
/// deviation is the same on the loudest and quietest halves of the curve (relative,
/// not absolute, noise). The seed reproduces the noise; `--noise 0` adds none. Values
/// outside [0, 1] are refused and nothing is written.
#[test]
fn simulate_noise_is_a_relative_deviation() {
    let dir = tempfile::tempdir().unwrap();
    let read = |p: &std::path::Path| -> Vec<(f64, num_complex::Complex64)> {
        std::fs::read_to_string(p)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                (v[0], num_complex::Complex64::new(v[1], v[2]))
            })
            .collect()
    };
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        tyrefit()
            .args(["simulate", "--params", TRUTH, "--freq", "20:400:0.1"])
            .args(extra)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        read(&out)
    };
    let clean = run("clean.csv", &[]);
    assert_eq!(clean.len(), 3801);
    let sigma = 0.02;
    let noisy = run("noisy.csv", &["--noise", "0.02", "--seed", "7"]);
    assert_eq!(noisy.len(), clean.len());
    let eps: Vec<num_complex::Complex64> = clean
        .iter()
        .zip(&noisy)
        .map(|(a, b)| {
            assert_eq!(a.0, b.0);
            b.1 / a.1 - 1.0
        })
        .collect();
    let n = eps.len() as f64;
    let rms = (eps.iter().map(|e| e.norm_sqr()).sum::<f64>() / n).sqrt();
    assert!(
        (rms / sigma - 1.0).abs() < 0.05,
        "RMS {rms} for σ = {sigma}"
    );
    let mean = eps.iter().sum::<num_complex::Complex64>() / n;
    assert!(mean.norm() < 4.0 * sigma / n.sqrt(), "mean {mean}");
    let var_re = eps.iter().map(|e| e.re * e.re).sum::<f64>() / n;
    let var_im = eps.iter().map(|e| e.im * e.im).sum::<f64>() / n;
    assert!((var_re / var_im - 1.0).abs() < 0.15, "{var_re} vs {var_im}");
    // relative: the same deviation where |Y| is large and where it is small
    let mut by_level: Vec<(f64, f64)> = clean
        .iter()
        .zip(&eps)
        .map(|(c, e)| (c.1.norm(), e.norm_sqr()))
        .collect();
    by_level.sort_by(|a, b| a.0.total_cmp(&b.0));
    let half = by_level.len() / 2;
    let rms_of = |s: &[(f64, f64)]| (s.iter().map(|x| x.1).sum::<f64>() / s.len() as f64).sqrt();
    let (quiet, loud) = (rms_of(&by_level[..half]), rms_of(&by_level[half..]));
    assert!(by_level[by_level.len() - 1].0 > 10.0 * by_level[0].0);
    assert!(
        (quiet / loud - 1.0).abs() < 0.1,
        "quiet {quiet}, loud {loud}"
    );
    // reproducible with its seed, different with another, none at σ = 0
    assert_eq!(run("again.csv", &["--noise", "0.02", "--seed", "7"]), noisy);
    assert_ne!(run("other.csv", &["--noise", "0.02", "--seed", "8"]), noisy);
    assert_eq!(run("zero.csv", &["--noise", "0"]), clean);

    let out = dir.path().join("x.csv");
    for bad in ["1e300", "-1", "2"] {
        tyrefit()
            .args([
                "simulate", "--params", TRUTH, "--freq", "10:20:1", "--noise", bad,
            ])
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(
                "a relative standard deviation in [0, 1]",
            ));
        assert!(!out.exists());
    }
}
