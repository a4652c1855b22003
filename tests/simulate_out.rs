//! `tyrefit simulate --out` picks the format by extension like `convert`
//! (review 3.8): `.uff`/`.unv` write UFF58 that loads back to the same values
//! as the canonical CSV; an unknown extension is a one-line error and nothing
//! is written.

use std::path::{Path, PathBuf};

use tyrefit::io::{self, LoadOptions};
use tyrefit::{Frf, Quantity};

/// The example ring of docs/ring.md §2.
const EXAMPLE_RING: &str = r#"{"model":"ring","parameters":{"radius_m":0.275,"width_m":0.165,"mass_per_length_kg_m":1.815,"ea_n":1.32e5,"ei_n_m2":1.1,"pressure_pa":2e5,"kr_n_m2":1.244e6,"ktheta_n_m2":9.455e5,"eta_r":0.05,"eta_theta":0.05,"eta_belt":0.05}}"#;

fn simulate(params: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["simulate", "--params"])
        .arg(params)
        .args(["--freq", "20:400:0.5", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn load(path: &Path) -> Frf {
    io::load(path, None, &LoadOptions::default()).unwrap()
}

fn setup() -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().unwrap();
    let params = tmp.path().join("spec.json");
    std::fs::write(&params, EXAMPLE_RING).unwrap();
    (tmp, params)
}

fn assert_same(a: &Frf, b: &Frf) {
    assert_eq!(a.quantity(), b.quantity());
    assert_eq!(a.len(), b.len());
    for i in 0..a.len() {
        assert!(
            (a.frequency_hz()[i] - b.frequency_hz()[i]).abs() <= 1e-12 * a.frequency_hz()[i],
            "line {i}: {} vs {}",
            a.frequency_hz()[i],
            b.frequency_hz()[i]
        );
        // UFF58 ASCII holds 12 significant digits per component.
        let d = (a.values()[i] - b.values()[i]).norm() / a.values()[i].norm();
        assert!(
            d < 2e-11,
            "line {i}: {} vs {} ({d:e})",
            a.values()[i],
            b.values()[i]
        );
    }
}

#[test]
fn uff_output_is_uff58_with_the_csv_values() {
    let (tmp, params) = setup();
    let csv = tmp.path().join("x.csv");
    let uff = tmp.path().join("x.uff");
    assert!(simulate(&params, &csv, &[]).status.success());
    let run = simulate(&params, &uff, &[]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read_to_string(&uff).unwrap();
    // UFF58 ASCII: datasets delimited by `    -1`, not a CSV preamble.
    assert_eq!(text.lines().next().unwrap().trim(), "-1");
    assert!(text.lines().any(|l| l.trim() == "58"));
    assert!(!text.contains("# quantity="));
    let bytes = std::fs::read(&uff).unwrap();
    assert_eq!(io::detect(&uff, &bytes), io::Format::Uff);
    let from_csv = load(&csv);
    let from_uff = load(&uff);
    assert_eq!(from_uff.quantity(), Quantity::Mobility);
    assert_eq!(from_uff.len(), 761);
    assert_eq!(from_uff.frequency_hz()[0], 20.0);
    assert_same(&from_csv, &from_uff);
}

#[test]
fn unv_output_keeps_the_requested_quantity() {
    let (tmp, params) = setup();
    let csv = tmp.path().join("a.csv");
    let unv = tmp.path().join("a.UNV");
    let q = ["--quantity", "accelerance"];
    assert!(simulate(&params, &csv, &q).status.success());
    assert!(simulate(&params, &unv, &q).status.success());
    // The extension is matched in any case.
    let bytes = std::fs::read(&unv).unwrap();
    assert_eq!(io::detect(&unv, &bytes), io::Format::Uff);
    let from_unv = load(&unv);
    assert_eq!(from_unv.quantity(), Quantity::Accelerance);
    assert_same(&load(&csv), &from_unv);
}

#[test]
fn unknown_output_extension_is_refused_and_nothing_is_written() {
    let (tmp, params) = setup();
    for name in ["x.dat", "noext"] {
        let out = tmp.path().join(name);
        let run = simulate(&params, &out, &[]);
        assert_eq!(run.status.code(), Some(2));
        let e = String::from_utf8_lossy(&run.stderr);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains(&out.display().to_string()) && e.contains("output extension"),
            "{e}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn tolerance_changes_the_ring_and_is_checked() {
    // A loose tolerance stops the rotating ring's harmonic sum earlier: a
    // different (less accurate) curve; at rest the ring's closed form is exact
    // and the option says it changes nothing; outside (0, 1) it is refused.
    let (tmp, params) = setup();
    let out = simulate(
        &params,
        &tmp.path().join("rest.csv"),
        &["--tolerance", "1e-3"],
    );
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("closed form"));
    let params = tmp.path().join("rotating.json");
    std::fs::write(
        &params,
        EXAMPLE_RING.replace(
            "\"eta_belt\":0.05",
            "\"eta_belt\":0.05,\"rotation_rad_s\":30.0",
        ),
    )
    .unwrap();
    let (a, b) = (tmp.path().join("a.csv"), tmp.path().join("b.csv"));
    assert!(simulate(&params, &a, &[]).status.success());
    assert!(simulate(&params, &b, &["--tolerance", "1e-2"])
        .status
        .success());
    let (ya, yb) = (load(&a), load(&b));
    let max = (0..ya.len())
        .map(|i| (ya.values()[i] - yb.values()[i]).norm() / ya.values()[i].norm())
        .fold(0.0, f64::max);
    assert!(max > 1e-6 && max < 5e-2, "{max:e}");
    let out = simulate(&params, &tmp.path().join("c.csv"), &["--tolerance", "-1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--tolerance -1"), "{err}");
    assert!(!tmp.path().join("c.csv").exists());
}
