//! Command-line behaviour found wanting by a day-one user review (session 3):
//! each test reproduces a finding and checks the fix.

use std::process::{Command as StdCommand, Stdio};

use assert_cmd::Command;

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

fn bin() -> std::path::PathBuf {
    assert_cmd::cargo::cargo_bin("tyrefit")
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

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

/// `tyrefit … | head -1`: the reader closes the pipe early; no panic (101).
#[test]
fn closed_stdout_pipe_is_not_a_panic() {
    for args in [
        vec![
            "modes",
            "--params",
            TRUTH,
            "--model",
            "ring",
            "--max-order",
            "10000",
        ],
        vec!["schema"],
        vec!["resonances", MEAS],
    ] {
        let mut child = StdCommand::new(bin())
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before anything is written
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_ne!(out.status.code(), Some(101), "{args:?}: {err}");
    }
}

/// A full disk on stdout is an error naming stdout, not a panic.
#[test]
fn full_stdout_is_an_error() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return; // not Linux
    };
    let out = StdCommand::new(bin())
        .args(["schema"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("stdout"), "{err}");
}

/// A foundation stiffness left out of `--free` keeps the tyre file's value
/// (it was replaced by the closed-form start and still labelled "given").
#[test]
fn fixed_kr_or_ktheta_keeps_the_tyre_value() {
    for (model, free, held, fitted) in [
        ("ring", "kr_n_m2", "ktheta_n_m2", "kr_n_m2"),
        ("ring", "ktheta_n_m2", "kr_n_m2", "ktheta_n_m2"),
        ("timoshenko", "kr_n_m2", "ktheta_n_m2", "kr_n_m2"),
    ] {
        let a = tyrefit()
            .args([
                "fit", "--model", model, "--tyre", TYRE, MEAS, "--free", free, "--json", "-",
            ])
            .assert()
            .success();
        let doc: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
        let p = &doc["parameters"];
        let tyre_value = if held == "kr_n_m2" { 1.244e6 } else { 9.455e5 };
        assert_eq!(p[held].as_f64().unwrap(), tyre_value, "{model} {held}: {p}");
        assert!(doc["given"].as_array().unwrap().iter().any(|g| g == held));
        if model == "ring" {
            // the synthetic file was made with the tyre file's ring: the fitted one is exact
            let truth = if fitted == "kr_n_m2" {
                1.244e6
            } else {
                9.455e5
            };
            let got = p[fitted].as_f64().unwrap();
            assert!((got / truth - 1.0).abs() < 2e-3, "{model} {fitted}: {got}");
        }
    }
}

/// `--orders` that cannot be used are said, and negative orders at rest refused.
#[test]
fn orders_not_used_are_said_and_negative_orders_at_rest_refused() {
    let a = tyrefit()
        .args([
            "fit", "--model", "ring", "--tyre", TYRE, MEAS, "--orders", "3,2",
        ])
        .assert()
        .success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    // the first resonance is the first pole's natural frequency (the default
    // takes the poles here: the peaks miss two modes), 123.28 Hz; its peak is at 122.05 Hz
    assert!(
        out.contains("--orders not used for 123.28 Hz (n = 3)"),
        "{out}"
    );
    let a = tyrefit()
        .args([
            "fit", "--model", "ring", "--tyre", TYRE, MEAS, "--orders", "-1,2",
        ])
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("order -1 is negative"),
        "{}",
        stderr_of(&a)
    );
}

/// A huge `--nodes` for the dense FD solvers is a usage error, not an allocation panic.
#[test]
fn huge_fd_node_count_is_refused_before_allocating() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fd.csv");
    let params = tmp.path().join("beam.json");
    std::fs::write(
        &params,
        r#"{"model":"timoshenko","parameters":{"radius_m":0.275,"width_m":0.165,"mass_per_length_kg_m":1.815,"ea_n":1.32e5,"ei_n_m2":1.1,"pressure_pa":2e5,"kr_n_m2":1.244e6,"ktheta_n_m2":9.455e5,"shear_stiffness_n":2e5,"rotary_inertia_kg_m":1e-4}}"#,
    )
    .unwrap();
    for method in ["fd", "fd-direct"] {
        let a = tyrefit()
            .args(["simulate", "--params"])
            .arg(&params)
            .args(["--method", method])
            .args(["--nodes", "100000", "--freq", "20:400:10", "--out"])
            .arg(&out)
            .assert()
            .code(2);
        let err = stderr_of(&a);
        assert!(
            err.contains("--nodes 100000") && err.contains("at most 4000"),
            "{err}"
        );
        assert!(!out.exists());
    }
}

/// One dropout line (|Y| = 0) is not a resonance and does not wreck the beam fit.
#[test]
fn a_zero_line_does_not_create_a_resonance() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(MEAS).unwrap();
    let changed: Vec<String> = text
        .lines()
        .map(|l| {
            if l.starts_with("134.5,") {
                "134.5,0,0".to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    let file = tmp.path().join("dropout.csv");
    std::fs::write(&file, changed.join("\n") + "\n").unwrap();
    let peaks = |f: &std::path::Path| -> Vec<f64> {
        let a = tyrefit()
            .args(["resonances"])
            .arg(f)
            .args(["--band", "100:200", "--json"])
            .assert()
            .success();
        let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
        v["resonances"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["frequency_hz"].as_f64().unwrap())
            .collect()
    };
    assert_eq!(peaks(&file).len(), peaks(std::path::Path::new(MEAS)).len());
    let a = tyrefit()
        .args(["fit", "--model", "timoshenko", "--tyre", TYRE])
        .arg(&file)
        .args(["--json", "-"])
        .assert()
        .success();
    let doc: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let rms = doc["residuals"]["rms_db"].as_f64().unwrap();
    assert!(rms < 1.0, "rms {rms} dB: {}", doc["notes"]);
}

/// Messages: the SDOF mass line beyond the band is not an inverted range; a
/// fit without --tyre says so; a report that cannot be written leaves nothing.
#[test]
fn clearer_messages_and_no_partial_report() {
    let sdof = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/measurements/sdof_mobility_canonical.csv"
    );
    let a = tyrefit()
        .args(["fit", "--model", "sdof", sdof, "--band", "10:30"])
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(err.contains("sdof_mobility_canonical.csv"), "{err}");
    let a = tyrefit()
        .args(["fit", "--model", "ring", MEAS])
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("give --tyre"), "{}", stderr_of(&a));
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("report.html")).unwrap();
    tyrefit()
        .args(["fit", "--model", "ring", "--tyre", TYRE, MEAS, "--out"])
        .arg(tmp.path())
        .assert()
        .code(2);
    assert!(!tmp.path().join("fit.json").exists());
    assert!(!tmp.path().join("curves.csv").exists());
}

/// Batch takes the peak options of `fit`. Wrong `--orders` (2, 1) used to leave
/// the refinement at its iteration limit (a `not converged` row); the global
/// stage (issue 10) now starts from the other assignments and the design as
/// well, so both rows converge to the fit with the right orders.
#[test]
fn batch_peak_options_and_not_converged_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let a = tmp.path().join("a_2.0bar.csv");
    let b = tmp.path().join("b_2.0bar.csv");
    std::fs::copy(MEAS, &a).unwrap();
    std::fs::copy(MEAS, &b).unwrap();
    let out = tmp.path().join("out");
    tyrefit()
        .args([
            "batch", "--model", "ring", "--tyre", TYRE, "--orders", "2,1", "--out",
        ])
        .arg(&out)
        .arg(&a)
        .arg(&b)
        .assert()
        .success();
    let right = tmp.path().join("right");
    tyrefit()
        .args(["batch", "--model", "ring", "--tyre", TYRE, "--out"])
        .arg(&right)
        .arg(&a)
        .assert()
        .success();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(right.join("summary.json")).unwrap())
            .unwrap();
    let kr = r["rows"][0]["parameters"]["kr_n_m2"].as_f64().unwrap();
    for row in s["rows"].as_array().unwrap() {
        assert_eq!(row["status"], "ok", "{row}");
        let k = row["parameters"]["kr_n_m2"].as_f64().unwrap();
        assert!((k / kr - 1.0).abs() < 1e-6, "{k} vs {kr}");
        assert_eq!(row["ambiguous"], serde_json::json!([]));
    }
    let a = tyrefit()
        .args([
            "batch",
            "--model",
            "ring",
            "--tyre",
            TYRE,
            "--prominence-db",
            "-1",
            "--out",
        ])
        .arg(&out)
        .arg(tmp.path().join("a_2.0bar.csv"))
        .assert()
        .code(2);
    assert!(stderr_of(&a).contains("--prominence-db"));
}

/// A tyre file the model cannot be set up from stops the batch once, before
/// any file is fitted (it had failed every file with the same error).
#[test]
fn batch_with_an_unusable_tyre_description_stops_once() {
    let tmp = tempfile::tempdir().unwrap();
    let tyre = tmp.path().join("t.toml");
    std::fs::write(
        &tyre,
        "[ring]\nradius_m = 0.275\nwidth_m = 0.165\nmass_per_length_kg_m = 1.815\nea_n = 1.32e5\nei_n_m2 = 1.1\n",
    )
    .unwrap();
    let a = tmp.path().join("a_2.0bar.csv");
    std::fs::copy(MEAS, &a).unwrap();
    let out = tmp.path().join("out");
    let r = tyrefit()
        .args(["batch", "--model", "timoshenko", "--tyre"])
        .arg(&tyre)
        .arg("--out")
        .arg(&out)
        .arg(&a)
        .assert()
        .code(2);
    let err = stderr_of(&r);
    assert!(
        err.contains("shear_stiffness_n") && err.contains("nothing was fitted"),
        "{err}"
    );
    assert_eq!(err.matches("shear_stiffness_n").count(), 1, "{err}");
    assert!(!out.exists());
}

// ---- review 5 (claims versus behaviour)

/// A misspelt key in the shared sections is an error with its line (it was
/// ignored and its default used).
#[test]
fn unknown_keys_in_shared_sections_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(TYRE).unwrap();
    assert!(text.contains("\nrim_mass_kg"));
    let bad = tmp.path().join("typo.toml");
    std::fs::write(&bad, text.replacen("\nrim_mass_kg", "\nrim_mas_kg", 1)).unwrap();
    let a = tyrefit()
        .args(["fit", "--model", "plate", "--tyre"])
        .arg(&bad)
        .arg(MEAS)
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(
        err.contains("[rig] rim_mas_kg: unknown key") && err.contains("typo.toml:"),
        "{err}"
    );
}

/// `fe`: the built-in section values used are said; `.uff` output is UFF58;
/// a `full` model too large to factorise is refused before assembly.
#[test]
fn fe_defaults_uff_output_and_full_size_guard() {
    let tmp = tempfile::tempdir().unwrap();
    let ring_only = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/measurements/pressure-series/tyre.toml"
    );
    let out = tmp.path().join("fe.uff");
    let a = tyrefit()
        .args([
            "fe",
            "--tyre",
            ring_only,
            "--method",
            "harmonic",
            "--freq",
            "100:200:100",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let err = stderr_of(&a);
    assert!(
        err.contains("built-in values") && err.contains("[geometry] tread_thickness_m"),
        "{err}"
    );
    let frf = tyrefit::io::load(&out, None, &tyrefit::io::LoadOptions::default()).unwrap();
    assert_eq!(frf.metadata().format, "uff58");
    assert_eq!(frf.len(), 2);
    let a = tyrefit()
        .args([
            "fe",
            "--tyre",
            TYRE,
            "--method",
            "full",
            "--sectors",
            "100000",
            "--freq",
            "100:200:100",
            "--out",
        ])
        .arg(tmp.path().join("full.csv"))
        .assert()
        .code(2);
    assert!(
        stderr_of(&a).contains("at most 80000 DOFs"),
        "{}",
        stderr_of(&a)
    );
}

/// `simulate --quantity receptance` from 0 Hz says that it drops the 0 Hz line.
#[test]
fn simulate_says_when_a_line_is_dropped() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("sd.json");
    std::fs::write(
        &p,
        r#"{"model":"sdof","parameters":{"mass_kg":10,"stiffness_n_m":1e6,"damping_n_s_m":50}}"#,
    )
    .unwrap();
    let a = tyrefit()
        .args(["simulate", "--params"])
        .arg(&p)
        .args(["--freq", "0:100:10", "--quantity", "receptance", "--out"])
        .arg(tmp.path().join("r.csv"))
        .assert()
        .success();
    assert!(
        stderr_of(&a).contains("0 Hz line was dropped"),
        "{}",
        stderr_of(&a)
    );
}

/// `modes --max-lateral-order` reaches the plate's higher lateral orders
/// (Eq. 17: Ω² m″ = Bx kx⁴ + 2Bxy kx² ky² + By ky⁴ + T0x kx² + T0y ky² + s).
#[test]
fn plate_modes_reach_higher_lateral_orders() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("plate.json");
    let (lx, ly, m, bx, by, t0x, t0y, s) = (1.7279, 0.165, 11.0, 10.1, 5.1, 5e4, 8.5e4, 3e4);
    std::fs::write(
        &p,
        format!(r#"{{"model":"plate","parameters":{{"lx_m":{lx},"ly_m":{ly},"mass_per_area_kg_m2":{m},"bx_n_m":{bx},"by_n_m":{by},"t0x_n_m":{t0x},"t0y_n_m":{t0y},"s_n_m3":{s}}}}}"#),
    )
    .unwrap();
    let a = tyrefit()
        .args(["modes", "--params"])
        .arg(&p)
        .args(["--max-order", "0", "--max-lateral-order", "6", "--json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_slice(&a.get_output().stdout).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 6);
    for md in modes {
        let n = md["lateral_order"].as_f64().unwrap();
        let ky = n * std::f64::consts::PI / ly;
        let w2 = (by * ky.powi(4) + t0y * ky * ky + s) / m;
        let f = w2.sqrt() / (2.0 * std::f64::consts::PI);
        let got = md["frequency_hz"].as_f64().unwrap();
        assert!((got / f - 1.0).abs() < 1e-9, "n = {n}: {got} vs {f}");
    }
}

// ---- review 6 (code review of the session's changes)

/// With --no-refine the half-power loss factors are identified by their
/// step (in `free`, no standard error: status `from step`), not `held`.
#[test]
fn no_refine_loss_factors_are_from_their_step() {
    let a = tyrefit()
        .args([
            "fit",
            "--model",
            "ring",
            "--tyre",
            TYRE,
            MEAS,
            "--no-refine",
        ])
        .assert()
        .success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    let line = out.lines().find(|l| l.contains(" eta_r ")).unwrap();
    assert!(line.contains("from step"), "{line}");
    // and a typo in --free without a tyre file is named as such
    let sdof = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/measurements/sdof_mobility_canonical.csv"
    );
    let a = tyrefit()
        .args(["fit", "--model", "sdof", sdof, "--free", "bogus"])
        .assert()
        .code(2);
    let err = stderr_of(&a);
    assert!(
        err.contains("not a sdof parameter") && !err.contains("--tyre"),
        "{err}"
    );
}
