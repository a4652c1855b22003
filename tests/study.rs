//! `tyrefit study` end to end on a coarse tyre (harmonic FE, 20–400 Hz in
//! 5 Hz lines: seconds in release): the files it writes, the physics of the
//! pressure series, a pressure that fails among good ones, bad input.

use assert_cmd::Command;
use predicates::prelude::*;

/// A coarse 165/70R13-like section (the geometry and material of paper
/// Table 1, 3 sidewall elements, 30 mm tread elements).
const COARSE: &str = r#"
name = "coarse <test> tyre & co"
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
"#;

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

fn study(dir: &std::path::Path, pressures: &str, extra: &[&str]) -> assert_cmd::assert::Assert {
    let tyre = dir.join("t.toml");
    std::fs::write(&tyre, COARSE).unwrap();
    tyrefit()
        .args(["study", "--tyre", tyre.to_str().unwrap()])
        .args(["--pressures", pressures])
        .args(["--out", dir.join("out").to_str().unwrap()])
        .args(["--method", "harmonic", "--freq", "20:400:5"])
        .args(extra)
        .assert()
}

fn summary(dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("out/summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Values of column `key` of summary.csv, by pressure.
fn column(dir: &std::path::Path, key: &str) -> Vec<(f64, Option<f64>)> {
    let mut r = csv::Reader::from_path(dir.join("out/summary.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let i = h
        .iter()
        .position(|c| c == key)
        .unwrap_or_else(|| panic!("{key} in {h:?}"));
    let p = h.iter().position(|c| c == "pressure_bar").unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[p].parse().unwrap(), rec[i].parse().ok())
        })
        .collect()
}

/// Every output is written: per pressure the FE CSV with its provenance
/// and the fit (the full report at the reference pressure, only fit.json
/// elsewhere with --brief), the summary files, the plots, the page; text
/// from the tyre file is escaped in the page.
#[test]
fn study_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    study(dir.path(), "2,0", &["--brief", "--compare-prestress"])
        .success()
        .stdout(predicate::str::contains("2 of 2 pressures ok"))
        .stdout(predicate::str::contains(
            "linear against nonlinear pre-stress at 2 bar",
        ));
    let out = dir.path().join("out");
    for f in [
        "index.html",
        "summary.csv",
        "summary.json",
        "mobility.svg",
        "stiffness.svg",
        "plate.svg",
        "comparison.svg",
        "0.0bar/fe.csv",
        "0.0bar/fit.json",
        "2.0bar/fe.csv",
        "2.0bar/fe_linear.csv",
        "2.0bar/fit.json",
        "2.0bar/report.html",
        "2.0bar/level.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // --brief: no HTML report away from the reference pressure
    assert!(!out.join("0.0bar/report.html").exists());
    let fe = std::fs::read_to_string(out.join("2.0bar/fe.csv")).unwrap();
    for line in [
        "# response: driving point",
        "# source: computed by tyrefit (finite-element model)",
        "# command: tyrefit study --tyre",
        "# method: harmonic",
        "# tread: smooth",
        "# pressure_pa: 200000",
        "# pressure_source: study",
        "# prestress: nonlinear (neo-Hookean",
        "# quantity=mobility unit=m/(N s)",
        "frequency_hz,re,im",
    ] {
        assert!(fe.contains(line), "fe.csv lacks {line:?}:\n{fe}");
    }
    let fe0 = std::fs::read_to_string(out.join("0.0bar/fe.csv")).unwrap();
    assert!(fe0.contains("# prestress: none (0 Pa)"));
    let lin = std::fs::read_to_string(out.join("2.0bar/fe_linear.csv")).unwrap();
    assert!(lin.contains("# prestress: linear"));
    // the FE CSV reads back as a mobility (77 lines) with tyrefit inspect
    tyrefit()
        .args(["inspect", out.join("2.0bar/fe.csv").to_str().unwrap()])
        .assert()
        .success()
        .stdout(predicate::str::contains("77"));
    let s = summary(dir.path());
    assert_eq!(s["schema"], "tyrefit.study/1");
    assert_eq!(s["failed"], 0);
    assert_eq!(s["reference_bar"], 2.0);
    let pts = s["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    assert_eq!(pts[0]["pressure_bar"], 0.0, "points ascending");
    assert_eq!(pts[1]["report_file"], "2.0bar/report.html");
    assert!(pts[0]["report_file"].is_null());
    let c = &s["prestress_comparison"];
    let rms = c["rms_db"].as_f64().unwrap();
    assert!(rms > 0.0 && rms < 10.0, "linear vs nonlinear {rms} dB rms");
    assert!(c["max_abs_db"].as_f64().unwrap() >= rms);
    // the paper's tables, the smooth tyre's values
    assert_eq!(s["paper"]["kr_n_m2"], 1.244e6);
    let models: Vec<&str> = s["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["model"].as_str().unwrap())
        .collect();
    assert_eq!(models, ["ring", "plate"]);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("coarse &lt;test&gt; tyre &amp; co"));
    assert!(!html.contains("<test>"));
    for section in [
        "Fig. 10",
        "Fig. 11",
        "Fig. 8",
        "Tables 2 and 3",
        "one-third-octave",
    ] {
        assert!(html.contains(section), "index.html lacks {section}");
    }
    let svg = std::fs::read_to_string(out.join("mobility.svg")).unwrap();
    assert_eq!(
        svg.matches("class=\"series\"").count(),
        2,
        "one curve per pressure"
    );
    let cmp = std::fs::read_to_string(out.join("comparison.svg")).unwrap();
    assert_eq!(
        cmp.matches("class=\"series\"").count(),
        3,
        "FE, ring, plate"
    );
}

/// The pressure series (paper Figs 10, 11) and a pressure that fails: 30 bar
/// is past the inflation limit point of this neo-Hookean section (the
/// nonlinear static solve finds no equilibrium beyond ≈ 25 bar), so its FE
/// fails, and the other pressures still finish, are written and reported;
/// the exit status is 2, the failure named on stderr.
///
/// The ring is fitted without its own pressure term (`--no-model-pressure`),
/// so that its kr has to carry the FE's pressure stiffening: it must rise
/// with pressure. (With the paper's term the ring already stiffens by
/// (n² + 1) p b/R and the fitted kr need not rise; the committed studies
/// under reports/ show both.)
#[test]
fn study_pressure_series_survives_a_failed_pressure() {
    let dir = tempfile::tempdir().unwrap();
    study(
        dir.path(),
        "0,1,30,2,3",
        &["--models", "ring", "--no-model-pressure", "--brief"],
    )
    .code(2)
    .stderr(predicate::str::contains(
        "failed: 30 bar: FE: FE pre-stress",
    ))
    .stderr(predicate::str::contains("study: 1 of 5 pressures failed"));
    let out = dir.path().join("out");
    for p in ["0.0bar", "1.0bar", "2.0bar", "3.0bar"] {
        assert!(out.join(p).join("fe.csv").is_file(), "{p}");
        assert!(out.join(p).join("fit.json").is_file(), "{p}");
    }
    assert!(!out.join("30.0bar/fe.csv").exists());
    let s = summary(dir.path());
    assert_eq!(s["failed"], 1);
    let status: Vec<&str> = s["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["status"].as_str().unwrap())
        .collect();
    assert_eq!(status, ["ok", "ok", "ok", "ok", "fe_failed"]);
    let err = s["points"][4]["error"].as_str().unwrap();
    assert!(err.contains("did not converge"), "{err}");
    // kr rises with pressure, point by point, and its trend has a positive slope
    let kr: Vec<f64> = column(dir.path(), "ring_kr_n_m2")
        .into_iter()
        .filter_map(|(_, v)| v)
        .collect();
    assert_eq!(kr.len(), 4);
    assert!(kr.windows(2).all(|w| w[1] > w[0]), "kr {kr:?}");
    let trends = s["models"][0]["fitted"]["trends"].as_array().unwrap();
    let t = trends.iter().find(|t| t["parameter"] == "kr_n_m2").unwrap();
    assert_eq!(t["points"], 4);
    assert!(t["slope_per_bar"].as_f64().unwrap() > 0.0);
    // the FE stiffens: the lowest peak of |Y| moves up, the level below it drops
    let first_peak = |p: &str| {
        let frf = tyrefit::io::load(
            &out.join(p).join("fe.csv"),
            None,
            &tyrefit::io::LoadOptions::default(),
        )
        .unwrap();
        let y = frf.values();
        let i = (1..y.len() - 1)
            .find(|&i| y[i].norm() > y[i - 1].norm() && y[i].norm() > y[i + 1].norm())
            .unwrap();
        (frf.frequency_hz()[i], y[1].norm())
    };
    let (f0, y0) = first_peak("0.0bar");
    let (f3, y3) = first_peak("3.0bar");
    assert!(f3 > f0 * 1.05, "first peak {f0} → {f3} Hz");
    assert!(y3 < y0, "level at 25 Hz {y0} → {y3}");
    // the page says which pressure failed, and why
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("1 of 5 pressures failed"));
    assert!(html.contains("FE failed"));
}

/// Bad input: a clear error naming the option and a non-zero exit, before
/// any FE solve.
#[test]
fn study_rejects_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    for (pressures, says) in [
        (
            "0,abc,2",
            "--pressures 0,abc,2: item 2 `abc` is not a number of bar",
        ),
        ("0,,2", "item 2 is empty"),
        ("0,-1", "between 0 and 100 bar"),
        ("1,2,1", "pressure 3 repeats an earlier one"),
        ("150", "between 0 and 100 bar"),
    ] {
        study(dir.path(), pressures, &[])
            .code(2)
            .stderr(predicate::str::contains(says));
    }
    tyrefit()
        .args([
            "study",
            "--tyre",
            dir.path().join("t.toml").to_str().unwrap(),
        ])
        .args(["--pressures", "0,2", "--method", "full"])
        .args(["--out", dir.path().join("out").to_str().unwrap()])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--method full: a study runs"));
    study(dir.path(), "0,2", &["--models", "ring,bogus"])
        .code(2)
        .stderr(predicate::str::contains("`bogus` is not a model"));
    assert!(!dir.path().join("out").exists(), "nothing was written");
    tyrefit()
        .args(["study", "--help"])
        .assert()
        .success()
        .stdout(predicate::str::contains("bar"))
        .stdout(predicate::str::contains("Hz"));
}
