//! `tyrefit poles` on a CSV with several FRF column groups: every group is one
//! FRF of the poly-reference estimate, so the measured beam's three FRFs
//! written as one CSV give the same modes as the UFF file they came from.

use std::path::Path;

use assert_cmd::Command;
use tyrefit::io::{load_all, LoadOptions};

fn poles_json(file: &Path, extra: &[&str]) -> serde_json::Value {
    let out = Command::cargo_bin("tyrefit")
        .unwrap()
        .arg("poles")
        .arg(file)
        .args(["--band", "10:999", "--max-order", "60", "--json", "-"])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn multi_group_csv_gives_the_poles_of_the_same_data_as_uff() {
    let uff = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("measurements/pyuff_hist_measurement_uff58_frf.uff");
    let frfs = load_all(&uff, &LoadOptions::default()).unwrap();
    assert_eq!(frfs.len(), 3);
    // the three accelerances as one CSV: f64 written in shortest round-trip form
    let unit = frfs[0].quantity().si_unit();
    let mut text = format!("# quantity={}\nfrequency [Hz]", frfs[0].quantity().name());
    for k in 1..=3 {
        text += &format!(",Re A{k}1 [{unit}],Im A{k}1 [{unit}]");
    }
    text += "\n";
    for (i, f) in frfs[0].frequency_hz().iter().enumerate() {
        text += &format!("{f:?}");
        for frf in &frfs {
            assert_eq!(frf.frequency_hz()[i], *f);
            let v = frf.values()[i];
            text += &format!(",{:?},{:?}", v.re, v.im);
        }
        text += "\n";
    }
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("beam.csv");
    std::fs::write(&csv, text).unwrap();
    let back = load_all(&csv, &LoadOptions::default()).unwrap();
    assert_eq!(back.len(), 3);
    for (a, b) in frfs.iter().zip(&back) {
        assert_eq!(a.values(), b.values(), "the CSV holds the same numbers");
        assert_eq!(a.quantity(), b.quantity());
    }

    let from_uff = poles_json(&uff, &[]);
    let from_csv = poles_json(&csv, &[]);
    assert_eq!(from_csv["datasets"].as_array().unwrap().len(), 3);
    assert!(from_uff["modes"].as_array().unwrap().len() >= 6);
    for key in ["modes", "band_hz", "lines", "sampling_time_s", "min_count"] {
        assert_eq!(from_uff[key], from_csv[key], "{key}");
    }
    // a choice of groups, as of UFF datasets
    let a = poles_json(&uff, &["--datasets", "0,2"]);
    let b = poles_json(&csv, &["--datasets", "0,2"]);
    assert_eq!(b["datasets"].as_array().unwrap().len(), 2);
    assert_eq!(a["modes"], b["modes"]);
}
