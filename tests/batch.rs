//! Batch identification across pressures: the manifest path, the file-name
//! path, a bad file among good ones (others finish, summary lists the error,
//! exit status non-zero), the trend slope on data with a known slope, and
//! the summary against its schema. Also the (ignored) generator of the
//! shipped synthetic pressure series in `measurements/pressure-series/`.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use num_complex::Complex64;
use serde_json::Value;
use tyrefit::batch::BatchSummary;
use tyrefit::io::csv::write_canonical;
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};
use tyrefit::report::schema::{fit_schema, params_schema, summary_schema, validate};
use tyrefit::{Frf, Quantity};

/// Radial foundation stiffness of the synthetic tyre at `p` bar, N/m²
/// (rises like the paper's Figure 11: 6.2e5 at 0 bar, 1.40e6 at 3 bar).
fn kr_at(p_bar: f64) -> f64 {
    6.2e5 + 2.6e5 * p_bar
}

/// Tangential foundation stiffness at `p` bar, N/m².
fn ktheta_at(p_bar: f64) -> f64 {
    5.5e5 + 2.0e5 * p_bar
}

/// The ring given in the tyre description (docs/ring.md §2 example ring, no pressure:
/// the batch sets it per file).
fn ring_section() -> &'static str {
    "name = \"synthetic 165/70R13-like ring (tyrefit pressure series)\"\n\
     notes = \"kr = 6.2e5 + 2.6e5 p, ktheta = 5.5e5 + 2.0e5 p (N/m2, p in bar); eta 0.05\"\n\
     [ring]\nradius_m = 0.275\nwidth_m = 0.165\nmass_per_length_kg_m = 1.815\nea_n = 1.32e5\nei_n_m2 = 1.1\n"
}

/// SplitMix64 + Box–Muller: reproducible noise.
struct Rng(u64);
impl Rng {
    fn u(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let a = self.u().max(1e-300);
        let b = self.u();
        (-2.0 * a.ln()).sqrt() * (2.0 * PI * b).cos()
    }
}

/// The project's ring model at `p_bar` (kr, kθ from the lines above, loss
/// factors 0.05), on `f`, with complex relative noise of standard deviation `noise`.
fn synthetic(p_bar: f64, f: &[f64], noise: f64, seed: u64) -> Frf {
    let mut p: Parameters = [
        ("radius_m", 0.275),
        ("width_m", 0.165),
        ("mass_per_length_kg_m", 1.815),
        ("ea_n", 1.32e5),
        ("ei_n_m2", 1.1),
        ("pressure_pa", p_bar * 1e5),
        ("kr_n_m2", kr_at(p_bar)),
        ("ktheta_n_m2", ktheta_at(p_bar)),
        ("eta_r", 0.05),
        ("eta_theta", 0.05),
        ("eta_belt", 0.05),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect();
    p.retain(|_, v| v.is_finite());
    let model = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    let mut y = model.mobility(f);
    let mut rng = Rng(seed);
    for v in &mut y {
        let e = Complex64::new(rng.normal(), rng.normal()) * (noise / 2f64.sqrt());
        *v *= Complex64::new(1.0, 0.0) + e;
    }
    Frf::new(f.to_vec(), y, Quantity::Mobility).unwrap()
}

fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let n = ((hi - lo) / step).round() as usize;
    (0..=n).map(|i| lo + step * i as f64).collect()
}

fn write_series(dir: &Path, pressures: &[f64], noise: f64, f: &[f64]) -> Vec<PathBuf> {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("tyre.toml"), ring_section()).unwrap();
    pressures
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let path = dir.join(format!("smooth_{p:.1}bar.csv"));
            write_canonical(&path, &synthetic(*p, f, noise, 1000 + i as u64)).unwrap();
            path
        })
        .collect()
}

fn tyrefit() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("tyrefit").unwrap()
}

fn read_summary(dir: &Path) -> (Value, BatchSummary) {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let errs = validate(&summary_schema(), &v);
    assert!(errs.is_empty(), "{errs:?}");
    (v.clone(), serde_json::from_value(v).unwrap())
}

#[test]
fn manifest_batch_recovers_the_pressure_trend() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    let pressures = [1.0, 2.0, 3.0];
    let f = grid(20.0, 450.0, 1.0);
    write_series(&data, &pressures, 0.0, &f);
    // Relative paths in the manifest are resolved against its directory.
    std::fs::write(
        data.join("series.csv"),
        "# synthetic series\nfile,pressure_bar,label\nsmooth_1.0bar.csv,1.0,p1 bar\nsmooth_2.0bar.csv,2.0,\nsmooth_3.0bar.csv,3.0,p3\n",
    )
    .unwrap();
    let out = tmp.path().join("out");
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(data.join("tyre.toml"))
        .arg("--manifest")
        .arg(data.join("series.csv"))
        .arg("--out")
        .arg(&out)
        .current_dir(tmp.path())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let (v, s) = read_summary(&out);
    assert_eq!(s.failed, 0);
    // The summary keeps the labels as written; the directories are made safe.
    let labels: Vec<&str> = s.rows.iter().map(|r| r.label.as_str()).collect();
    assert_eq!(labels, ["p1 bar", "smooth_2.0bar", "p3"]);
    let dirs: Vec<&str> = s
        .rows
        .iter()
        .map(|r| r.output_dir.as_deref().unwrap())
        .collect();
    assert_eq!(dirs, ["p1_bar", "smooth_2.0bar", "p3"]);
    for (r, p) in s.rows.iter().zip(pressures) {
        assert_eq!(r.status.as_str(), "ok", "{:?}", r.error);
        assert_eq!(r.pressure_pa, p * 1e5);
        // The pressure reached the model.
        assert_eq!(r.parameters["pressure_pa"], p * 1e5);
        assert!(
            (r.parameters["kr_n_m2"] / kr_at(p) - 1.0).abs() < 2e-3,
            "{r:?}"
        );
        assert!((r.parameters["ktheta_n_m2"] / ktheta_at(p) - 1.0).abs() < 2e-3);
        assert!(r.rms_db < 0.05);
        // Each row is a `params` document for `simulate`.
        let row = &v["rows"][s.rows.iter().position(|x| x.label == r.label).unwrap()];
        assert!(validate(&params_schema(), row).is_empty());
        // Each file has its full report, whose fit.json is a valid fit document.
        let dir = out.join(r.output_dir.as_ref().unwrap());
        let fit: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("fit.json")).unwrap()).unwrap();
        assert!(validate(&fit_schema(), &fit).is_empty());
        assert_eq!(fit["parameters"]["pressure_pa"], p * 1e5);
        assert!(dir.join("report.html").is_file() && dir.join("level.svg").is_file());
    }
    // Known slopes: 2.6e5 and 2.0e5 N/m² per bar.
    let t = |k: &str| s.trends.iter().find(|t| t.parameter == k).unwrap().clone();
    let kr = t("kr_n_m2");
    assert_eq!(kr.points, 3);
    assert!((kr.slope_per_bar / 2.6e5 - 1.0).abs() < 0.01, "{kr:?}");
    assert!((kr.slope_per_pa * 1e5 / kr.slope_per_bar - 1.0).abs() < 1e-12);
    assert!((kr.intercept / 6.2e5 - 1.0).abs() < 0.01);
    assert!(kr.r_squared > 0.999);
    assert!((t("ktheta_n_m2").slope_per_bar / 2.0e5 - 1.0).abs() < 0.01);
    // summary.csv: one row per file, the fitted columns and their std errors.
    let mut rd = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    for c in [
        "label",
        "file",
        "output_dir",
        "pressure_bar",
        "status",
        "rms_db",
        "kr_n_m2",
        "kr_n_m2_std_error",
        "ktheta_n_m2",
        "error",
    ] {
        assert!(h.contains(&c.to_string()), "{c} not in {h:?}");
    }
    let recs: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(recs.len(), 3);
    assert_eq!(&recs[0][0], "p1 bar");
    assert_eq!(&recs[0][2], "p1_bar");
    let kc = h.iter().position(|c| c == "kr_n_m2").unwrap();
    let kr_csv: f64 = recs[2][kc].parse().unwrap();
    assert_eq!(kr_csv, s.rows[2].parameters["kr_n_m2"]);
    // trend.svg: one panel per fitted parameter, three dots each, one line each.
    let svg = std::fs::read_to_string(out.join("trend.svg")).unwrap();
    assert_eq!(svg.matches("class=\"trend\"").count(), s.trends.len());
    assert!(svg.matches("data-points=\"3\"").count() >= 2);
    assert_eq!(svg.matches("<svg").count(), svg.matches("</svg>").count());
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("href=\"p3/report.html\""));
    assert!(index.contains("kr_n_m2"));
}

#[test]
fn bad_file_fails_alone_and_exit_status_is_non_zero() {
    let tmp = tempfile::tempdir().unwrap();
    let f = grid(20.0, 450.0, 1.0);
    let mut files = write_series(tmp.path(), &[1.5, 2.5], 0.005, &f);
    let bad = tmp.path().join("broken_2.0bar.csv");
    std::fs::write(&bad, "frequency_hz,re,im\n10,1,0\n9,oops,0\n").unwrap();
    files.insert(1, bad);
    let out = tmp.path().join("out");
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(tmp.path().join("tyre.toml"))
        .arg("--out")
        .arg(&out)
        .args(&files)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("1 of 3 files failed"), "{stderr}");
    let (_, s) = read_summary(&out);
    assert_eq!(s.failed, 1);
    assert_eq!(s.rows.len(), 3);
    assert_eq!(s.rows[1].status.as_str(), "failed");
    assert_eq!(s.rows[1].pressure_bar, 2.0);
    let err = s.rows[1].error.as_deref().unwrap();
    assert!(err.contains("broken_2.0bar.csv"), "{err}");
    assert!(s.rows[1].output_dir.is_none());
    for i in [0, 2] {
        assert_eq!(s.rows[i].status.as_str(), "ok", "{:?}", s.rows[i].error);
        assert!(out.join(&s.rows[i].label).join("fit.json").is_file());
    }
    // Trends use the two good files only.
    assert!(s.trends.iter().all(|t| t.points == 2));
    let csv = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(csv.lines().nth(2).unwrap().contains("failed"));
    assert!(csv.contains("broken_2.0bar.csv"));
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("1 failed") && index.contains("class=\"failed\""));
    // No temporary files are left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.contains(".tmp-"), "{n}");
    }
}

#[test]
fn usage_errors_are_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("tyre.toml"), ring_section()).unwrap();
    std::fs::write(tmp.path().join("m.csv"), "file,pressure\na.csv,1\n").unwrap();
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(tmp.path().join("tyre.toml"))
        .arg("--manifest")
        .arg(tmp.path().join("m.csv"))
        .arg("--out")
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let e = String::from_utf8_lossy(&run.stderr);
    assert!(e.contains("m.csv:1") && e.contains("pressure_bar"), "{e}");
    std::fs::write(tmp.path().join("m.csv"), "file,pressure_bar\na.csv,high\n").unwrap();
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(tmp.path().join("tyre.toml"))
        .arg("--manifest")
        .arg(tmp.path().join("m.csv"))
        .arg("--out")
        .arg(tmp.path().join("out"))
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&run.stderr);
    assert!(e.contains("m.csv:2") && e.contains("`high`"), "{e}");
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(tmp.path().join("tyre.toml"))
        .arg("--out")
        .arg(tmp.path().join("out"))
        .arg("nopressure.csv")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&run.stderr);
    assert!(e.contains("no pressure in the file name"), "{e}");
}

/// Review 3.9 / 3.10 / units: with file arguments, a name without a pressure
/// is a failed row (pressure `null`) instead of aborting the batch; every
/// failed file is named on stderr, one per line; the stdout slopes carry units.
#[test]
fn file_without_pressure_fails_alone_and_every_failure_is_listed() {
    let tmp = tempfile::tempdir().unwrap();
    let f = grid(20.0, 450.0, 1.0);
    let good = write_series(tmp.path(), &[1.5, 2.5], 0.0, &f);
    // Valid data: only its name lacks a pressure.
    let nameless = tmp.path().join("nopressure.csv");
    std::fs::copy(&good[0], &nameless).unwrap();
    let broken = tmp.path().join("broken_2.0bar.csv");
    std::fs::write(&broken, "frequency_hz,re,im\n10,1,0\n9,oops,0\n").unwrap();
    let gone = tmp.path().join("gone_3.0bar.csv");
    let files = [
        good[0].clone(),
        nameless.clone(),
        broken.clone(),
        good[1].clone(),
        gone.clone(),
    ];
    let out = tmp.path().join("out");
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(tmp.path().join("tyre.toml"))
        .arg("--out")
        .arg(&out)
        .args(&files)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    // One line per failed file, then the one-line error.
    let failed: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("tyrefit: failed: "))
        .collect();
    assert_eq!(failed.len(), 3, "{stderr}");
    assert!(
        failed[0].contains("nopressure.csv") && failed[0].contains("no pressure in the file name")
    );
    assert!(failed[1].contains("broken_2.0bar.csv"), "{stderr}");
    assert!(failed[2].contains("gone_3.0bar.csv"), "{stderr}");
    let last = stderr.lines().last().unwrap();
    assert!(
        last.starts_with("tyrefit: error: ") && last.contains("3 of 5 files failed"),
        "{stderr}"
    );
    assert!(
        last.contains("summary.csv") && !last.contains("first:"),
        "{last}"
    );
    // The good files were fitted; the slopes on stdout carry the parameter's unit.
    let stdout = String::from_utf8_lossy(&run.stdout);
    let kr = stdout
        .lines()
        .find(|l| l.starts_with("kr_n_m2: slope "))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(kr.contains(" N/m² per bar over 2 files"), "{kr}");
    let eta = stdout
        .lines()
        .find(|l| l.starts_with("eta_r: slope "))
        .unwrap();
    let slope = eta["eta_r: slope ".len()..].split(' ').collect::<Vec<_>>();
    assert!(
        slope[0].parse::<f64>().is_ok() && slope[1] == "per",
        "{eta}"
    );
    assert!(stdout.contains("2 of 5 files fitted"), "{stdout}");
    // The summary: every file a row, in input order; the nameless one failed with no pressure.
    let (v, s) = read_summary(&out);
    assert_eq!(s.rows.len(), 5);
    assert_eq!(s.failed, 3);
    let row = &s.rows[1];
    assert_eq!(row.label, "nopressure");
    assert_eq!(row.status.as_str(), "failed");
    assert!(row.pressure_bar.is_nan() && row.pressure_pa.is_nan());
    assert!(v["rows"][1]["pressure_bar"].is_null() && v["rows"][1]["pressure_pa"].is_null());
    let err = row.error.as_deref().unwrap();
    assert!(
        err.contains("nopressure.csv") && err.contains("no pressure in the file name"),
        "{err}"
    );
    assert!(row.output_dir.is_none() && !out.join("nopressure").exists());
    for i in [0, 3] {
        assert_eq!(s.rows[i].status.as_str(), "ok", "{:?}", s.rows[i].error);
        assert!(out.join(&s.rows[i].label).join("fit.json").is_file());
    }
    assert!(s.trends.iter().all(|t| t.points == 2));
    // summary.csv: empty pressure cell and the error; index.html: the failed row and its error.
    let mut rd = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let recs: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    assert_eq!(&recs[1][col("label")], "nopressure");
    assert_eq!(&recs[1][col("pressure_bar")], "");
    assert_eq!(&recs[1][col("status")], "failed");
    assert!(recs[1][col("error")].contains("no pressure in the file name"));
    assert_eq!(&recs[0][col("pressure_bar")], "1.5");
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(index.contains("3 failed"));
    assert_eq!(index.matches("<tr class=\"failed\">").count(), 3);
    assert!(index.contains("no pressure in the file name"));
    // The trend table carries the unit too.
    assert!(index.contains(" N/m²</td>"), "trend table without unit");
}

/// Review 3.10: at most 20 failed files are listed, then how many more.
#[test]
fn failure_list_is_capped() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("tyre.toml"), ring_section()).unwrap();
    let files: Vec<PathBuf> = (0..23)
        .map(|i| tmp.path().join(format!("gone{i:02}_1.0bar.csv")))
        .collect();
    let out = tmp.path().join("out");
    let run = tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(tmp.path().join("tyre.toml"))
        .arg("--out")
        .arg(&out)
        .args(&files)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    let failed: Vec<&&str> = lines
        .iter()
        .filter(|l| l.starts_with("tyrefit: failed: "))
        .collect();
    assert_eq!(failed.len(), 20, "{stderr}");
    assert!(failed[0].contains("gone00_1.0bar.csv") && failed[19].contains("gone19_1.0bar.csv"));
    assert!(!stderr.contains("gone20_1.0bar.csv"), "{stderr}");
    let more = lines
        .iter()
        .find(|l| l.contains("… and 3 more; see "))
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(more.contains("summary.csv"));
    assert!(stderr.contains("23 of 23 files failed"));
    let (_, s) = read_summary(&out);
    assert_eq!(s.rows.len(), 23);
}

/// Review polish: a manifest row with a missing field names the field, the
/// manifest and its line. Review 4.6: the row fails alone (pressure `null`).
#[test]
fn manifest_missing_fields_are_named() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("tyre.toml"), ring_section()).unwrap();
    let cases = [
        (
            "file,pressure_bar\na.csv,1.0\nb.csv,\n",
            "m.csv:3: missing pressure_bar",
        ),
        (
            "file,pressure_bar,label\na.csv\n",
            "m.csv:2: missing pressure_bar",
        ),
        ("file,pressure_bar\n,2.0\n", "m.csv:2: missing file"),
    ];
    for (text, want) in cases {
        std::fs::write(tmp.path().join("m.csv"), text).unwrap();
        let run = tyrefit()
            .args(["batch", "--model", "ring", "--tyre"])
            .arg(tmp.path().join("tyre.toml"))
            .arg("--manifest")
            .arg(tmp.path().join("m.csv"))
            .arg("--out")
            .arg(tmp.path().join("out"))
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2));
        let e = String::from_utf8_lossy(&run.stderr);
        let failed: Vec<&str> = e
            .lines()
            .filter(|l| l.starts_with("tyrefit: failed: ") && l.contains(want))
            .collect();
        assert_eq!(failed.len(), 1, "{text:?}: {e}");
        assert!(!e.contains("is not a number"), "{e}");
        let (v, s) = read_summary(&tmp.path().join("out"));
        let i = s
            .rows
            .iter()
            .position(|r| r.error.as_deref().is_some_and(|e| e.contains(want)))
            .unwrap();
        assert!(v["rows"][i]["pressure_bar"].is_null(), "{text:?}");
        assert!(s.rows[i].output_dir.is_none());
    }
}

/// Review 3.11: `--out` naming an existing file (or a path under one) is
/// refused before anything is fitted, and the file is left alone.
#[test]
fn out_that_is_a_file_is_refused_up_front() {
    let tmp = tempfile::tempdir().unwrap();
    let f = grid(20.0, 450.0, 5.0);
    let files = write_series(tmp.path(), &[1.5], 0.0, &f);
    let target = tmp.path().join("a.json");
    std::fs::write(&target, "keep me").unwrap();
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
        let run = tyrefit()
            .args(["batch", "--model", "ring", "--tyre"])
            .arg(tmp.path().join("tyre.toml"))
            .arg("--out")
            .arg(&out)
            .args(&files)
            .output()
            .unwrap();
        assert_eq!(run.status.code(), Some(2));
        let e = String::from_utf8_lossy(&run.stderr);
        assert_eq!(e.trim_end(), format!("tyrefit: error: {want}"));
        assert!(run.stdout.is_empty(), "fitted before checking --out");
    }
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
}

/// Writes the shipped synthetic series `measurements/pressure-series/`
/// (1.0 to 3.0 bar in 0.5 bar steps, 10–800 Hz at 0.5 Hz, 1 % complex noise).
/// Run with `cargo test --release --test batch -- --ignored generate_pressure_series`.
#[test]
#[ignore]
fn generate_pressure_series() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("measurements/pressure-series");
    let pressures = [1.0, 1.5, 2.0, 2.5, 3.0];
    let files = write_series(&dir, &pressures, 0.01, &grid(10.0, 800.0, 0.5));
    let mut manifest = String::from(
        "# SYNTHETIC pressure series made by tyrefit's ring model + 1 % complex noise\n\
         # (tests/batch.rs, generate_pressure_series); kr = 6.2e5 + 2.6e5 p, ktheta = 5.5e5 + 2.0e5 p N/m2\n\
         file,pressure_bar,label\n",
    );
    for (f, p) in files.iter().zip(pressures) {
        let name = f.file_name().unwrap().to_string_lossy();
        manifest.push_str(&format!("{name},{p:.1},smooth_{p:.1}bar\n"));
    }
    std::fs::write(dir.join("manifest.csv"), manifest).unwrap();
}
