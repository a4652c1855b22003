//! `tyrefit fe` end to end on a coarse tyre (fast), and its error messages.

use assert_cmd::Command;
use predicates::prelude::*;

const COARSE: &str = r#"
name = "coarse test tyre"
[geometry]
rim_radius_m = 0.1651
section_width_m = 0.165
sidewall_height_m = 0.1155
tread_thickness_m = 0.010
[material]
young_pa = 80e6
poisson = 0.49
density_kg_m3 = 1100.0
[fe]
tread_element_m = 0.03
sidewall_elements = 3
groove_positions_m = [-0.05, 0.05]
groove_width_m = 0.012
groove_depth_m = 0.005
sectors = 12
max_order = 12
harmonic_tolerance = 0.0
patch_radius_m = 0.012
receiver_theta_rad = 0.5
"#;

#[test]
fn fe_writes_mobility_receiver_and_modes() {
    let dir = tempfile::tempdir().unwrap();
    let tyre = dir.path().join("t.toml");
    std::fs::write(&tyre, COARSE).unwrap();
    let out = dir.path().join("fe.csv");
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args([
            "fe",
            "--tyre",
            tyre.to_str().unwrap(),
            "--method",
            "harmonic",
        ])
        .args([
            "--freq",
            "50:450:100",
            "--grooved",
            "--modes",
            "--modes-max-order",
            "2",
        ])
        .args(["--out", out.to_str().unwrap()])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("# source: computed by tyrefit"));
    assert!(text.contains("# command: tyrefit fe --tyre"));
    assert!(text.contains("# tread: grooved"));
    assert!(text.contains("# quantity=mobility unit=m/(N s)"));
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .collect();
    assert_eq!(rows.len(), 5);
    for r in rows {
        let v: Vec<f64> = r.split(',').map(|x| x.parse().unwrap()).collect();
        // a driving-point mobility has a non-negative real part (passivity)
        assert!(v[1] > 0.0 && v[2].is_finite(), "{r}");
    }
    // The receiver file holds the receiver's response (θ = 0.5 rad, tread centre) on the
    // same grid: the library's FE receiver curve, not the driving point's.
    let rec = std::fs::read_to_string(dir.path().join("fe.receiver.csv")).unwrap();
    assert!(
        rec.contains("# response: receiver (θ = 0.5 rad, z = 0 m)"),
        "{rec}"
    );
    let values = |text: &str| -> Vec<(f64, num_complex::Complex64)> {
        text.lines()
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                (v[0], num_complex::Complex64::new(v[1], v[2]))
            })
            .collect()
    };
    let (drive, receiver) = (values(&text), values(&rec));
    let f: Vec<f64> = drive.iter().map(|r| r.0).collect();
    assert_eq!(receiver.iter().map(|r| r.0).collect::<Vec<_>>(), f);
    let t = tyrefit::tyre::TyreDescription::load(&tyre).unwrap();
    let config = tyrefit::fe::FeConfig::from_tyre(&t).unwrap();
    let mesh = config.mesh(true).unwrap();
    let resp =
        tyrefit::fe::config::compute(&config, &mesh, tyrefit::fe::Method::Harmonic, &f).unwrap();
    for (i, (fi, y)) in receiver.iter().enumerate() {
        let want = resp.mobility(1)[i];
        assert!(
            (y - want).norm() <= 1e-12 * want.norm(),
            "{fi} Hz: {y} vs {want}"
        );
        assert!(
            (y - drive[i].1).norm() > 0.05 * drive[i].1.norm(),
            "{fi} Hz: receiver = drive"
        );
    }
    let modes = std::fs::read_to_string(dir.path().join("fe.modes.csv")).unwrap();
    assert!(modes.starts_with("order,index,frequency_hz"));
    assert_eq!(modes.lines().count(), 1 + 3 * 8);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("fe.modes.json")).unwrap())
            .unwrap();
    assert_eq!(json["modes"].as_array().unwrap().len(), 24);
}

#[test]
fn fe_periodic_and_full_agree_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let tyre = dir.path().join("t.toml");
    std::fs::write(&tyre, COARSE.replace("sectors = 12", "sectors = 4")).unwrap();
    let mut vals = Vec::new();
    for (m, s) in [
        ("periodic", "direct"),
        ("periodic", "modal"),
        ("full", "direct"),
    ] {
        let out = dir.path().join(format!("{m}-{s}.csv"));
        Command::cargo_bin("tyrefit")
            .unwrap()
            .args([
                "fe",
                "--tyre",
                tyre.to_str().unwrap(),
                "--method",
                m,
                "--solver",
                s,
            ])
            .args(["--freq", "100:300:200", "--out", out.to_str().unwrap()])
            .assert()
            .success();
        let text = std::fs::read_to_string(&out).unwrap();
        let v: Vec<f64> = text
            .lines()
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
            .flat_map(|l| {
                l.split(',')
                    .skip(1)
                    .map(|x| x.parse::<f64>().unwrap())
                    .collect::<Vec<_>>()
            })
            .collect();
        vals.push(v);
    }
    for i in 0..vals[0].len() {
        let scale = vals[2].iter().map(|x| x.abs()).fold(0.0, f64::max);
        assert!(
            (vals[0][i] - vals[2][i]).abs() < 1e-8 * scale,
            "periodic vs full"
        );
        assert!(
            (vals[1][i] - vals[2][i]).abs() < 1e-6 * scale,
            "modal vs full"
        );
    }
}

#[test]
fn fe_rejects_bad_settings_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let tyre = dir.path().join("t.toml");
    std::fs::write(&tyre, COARSE.replace("sectors = 12", "sector_count = 12")).unwrap();
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["fe", "--tyre", tyre.to_str().unwrap(), "--out", "x.csv"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown key `sector_count`"));
    std::fs::write(
        &tyre,
        COARSE.replace("groove_depth_m = 0.005", "groove_depth_m = 0.02"),
    )
    .unwrap();
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args([
            "fe",
            "--tyre",
            tyre.to_str().unwrap(),
            "--grooved",
            "--out",
            "x.csv",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("groove_depth_m"));
    std::fs::write(&tyre, COARSE).unwrap();
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args([
            "fe",
            "--tyre",
            tyre.to_str().unwrap(),
            "--patch-radius-m",
            "0.2",
            "--out",
            "x.csv",
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("patch"));
    // a bead wider than the tread, and a modal cut-off below the highest frequency
    for (extra, want) in [
        ("bead_half_width_m = 0.5\n", "bead_half_width_m"),
        (
            "modal_cutoff_factor = 0\n",
            "modal_cutoff_factor: must be ≥ 1",
        ),
    ] {
        std::fs::write(&tyre, COARSE.replace("[fe]\n", &format!("[fe]\n{extra}"))).unwrap();
        Command::cargo_bin("tyrefit")
            .unwrap()
            .args(["fe", "--tyre", tyre.to_str().unwrap(), "--out", "x.csv"])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(want));
    }
}

#[test]
fn fe_refuses_an_empty_dispersion_table() {
    let dir = tempfile::tempdir().unwrap();
    let tyre = dir.path().join("t.toml");
    std::fs::write(&tyre, COARSE).unwrap();
    let out = dir.path().join("fe.csv");
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args([
            "fe",
            "--tyre",
            tyre.to_str().unwrap(),
            "--method",
            "harmonic",
        ])
        .args([
            "--modes",
            "--modes-count",
            "0",
            "--out",
            out.to_str().unwrap(),
        ])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--modes-count 0"));
    assert!(!out.exists());
}

/// The FE's receiver defaults to the rig's: a tyre file with `[rig]
/// receiver_theta_rad` and no `[fe]` receiver gets its `.receiver.csv` there; `[fe]`
/// overrides it; neither: no receiver file.
#[test]
fn fe_receiver_defaults_to_the_rig() {
    let dir = tempfile::tempdir().unwrap();
    let base = COARSE.replace("receiver_theta_rad = 0.5\n", "");
    let run = |name: &str, text: &str| {
        let tyre = dir.path().join(format!("{name}.toml"));
        std::fs::write(&tyre, text).unwrap();
        let out = dir.path().join(format!("{name}.csv"));
        Command::cargo_bin("tyrefit")
            .unwrap()
            .args([
                "fe",
                "--tyre",
                tyre.to_str().unwrap(),
                "--method",
                "harmonic",
            ])
            .args(["--freq", "100:200:100", "--out", out.to_str().unwrap()])
            .assert()
            .success();
        std::fs::read_to_string(dir.path().join(format!("{name}.receiver.csv"))).ok()
    };
    assert!(run("none", &base).is_none());
    let rig = format!("{base}[rig]\nreceiver_theta_rad = 0.8\n");
    let rec = run("rig", &rig).expect("a receiver file from [rig]");
    assert!(
        rec.contains("# response: receiver (θ = 0.8 rad, z = 0 m)"),
        "{rec}"
    );
    let both = rig.replace("[fe]\n", "[fe]\nreceiver_theta_rad = 0.3\n");
    let rec = run("both", &both).expect("a receiver file from [fe]");
    assert!(
        rec.contains("# response: receiver (θ = 0.3 rad, z = 0 m)"),
        "{rec}"
    );
}
