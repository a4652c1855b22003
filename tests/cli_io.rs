//! `tyrefit inspect` and `tyrefit convert` end to end: every shipped
//! measurement, every conversion, exit status 2 with a one-line error on bad input.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use num_complex::Complex64;
use predicates::prelude::*;
use tyrefit::io::{self, LoadOptions};
use tyrefit::Quantity;

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

fn sdof(f: f64) -> Complex64 {
    let w = 2.0 * PI * f;
    let iw = Complex64::new(0.0, w);
    iw / (Complex64::new(1e6 - w * w * 10.0, 0.0) + iw * 50.0)
}

#[test]
fn inspect_every_measurement() {
    let mut n = 0;
    for e in std::fs::read_dir(root("measurements")).unwrap() {
        let p = e.unwrap().path();
        // measurement files only (the directory also holds tyre descriptions, parameter
        // files and FE dispersion tables `*.modes.csv`)
        let ext = p
            .extension()
            .map(|x| x.to_string_lossy().to_ascii_lowercase());
        let is_modes_table = p.to_string_lossy().contains(".modes.");
        if !p.is_file()
            || is_modes_table
            || !matches!(ext.as_deref(), Some("csv" | "tsv" | "txt" | "uff" | "unv"))
        {
            continue;
        }
        n += 1;
        let out = tyrefit().arg("inspect").arg(&p).assert().success();
        let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
        assert!(text.contains("dataset 0: FRF"), "{}: {text}", p.display());
        let out = tyrefit()
            .arg("inspect")
            .arg("--json")
            .arg(&p)
            .assert()
            .success();
        let j: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
        assert!(j["frf_datasets"].as_u64().unwrap() >= 1);
        assert!(j["datasets"][0]["points"].as_u64().unwrap() > 100);
    }
    assert!(n >= 6);
}

#[test]
fn inspect_reports_what_was_understood() {
    let out = tyrefit()
        .args(["inspect", "--json"])
        .arg(root("tests/data/pyuff_hist_measurement_uff58_frf.uff"))
        .assert()
        .success();
    let j: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(j["format"], "uff58");
    assert_eq!(j["datasets"].as_array().unwrap().len(), 3);
    let d = &j["datasets"][2];
    assert_eq!(d["function_type"], 4);
    assert_eq!(d["reference_node"], 3);
    assert_eq!(d["quantity"], "accelerance");
    assert_eq!(d["points"], 1001);
    assert_eq!(d["frequency_max_hz"], 1000.0);
    assert_eq!(d["resolution_hz"], 1.0);
    assert_eq!(d["coherence"], false);
    // text form: non-FRF datasets listed as such
    tyrefit()
        .arg("inspect")
        .arg(root("tests/data/pyuff_sample_dataset58_psd.uff"))
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "not an FRF (power spectral density)",
        ))
        .stdout(predicate::str::contains("uneven"));
    // headerless file: the assumption is stated
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("h.txt");
    std::fs::write(&p, "10 1e-5 2e-5\n20 3e-5 4e-5\n").unwrap();
    tyrefit()
        .arg("inspect")
        .arg(&p)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "headerless 3-column file read as frequency, real, imaginary mobility",
        ));
}

fn load(p: &Path) -> tyrefit::Frf {
    io::load(p, None, &LoadOptions::default()).unwrap()
}

#[test]
fn convert_uff_to_csv_and_back_in_every_quantity() {
    let dir = tempfile::tempdir().unwrap();
    let input = root("measurements/sdof_mobility_58b.uff");
    let y = load(&input);
    for q in ["mobility", "accelerance", "receptance"] {
        let csv = dir.path().join(format!("{q}.csv"));
        tyrefit()
            .arg("convert")
            .arg(&input)
            .arg(&csv)
            .args(["--to", q])
            .assert()
            .success()
            .stdout(predicate::str::contains(q));
        let text = std::fs::read_to_string(&csv).unwrap();
        let qq: Quantity = q.parse().unwrap();
        assert!(text.starts_with(&format!(
            "# quantity={q} unit={}\nfrequency_hz,re,im\n",
            qq.si_unit()
        )));
        let c = load(&csv);
        assert_eq!(c.quantity(), qq);
        assert_eq!(c.frequency_hz(), y.frequency_hz());
        for ((v, f), y0) in c.values().iter().zip(c.frequency_hz()).zip(y.values()) {
            let iw = Complex64::new(0.0, 2.0 * PI * f);
            let exact = match qq {
                Quantity::Mobility => *y0,
                Quantity::Accelerance => y0 * iw,
                Quantity::Receptance => y0 / iw,
            };
            assert!((v - exact).norm() <= 1e-15 * exact.norm());
        }
        // and back to UFF58, then mobility again
        let uff = dir.path().join(format!("{q}.uff"));
        tyrefit()
            .arg("convert")
            .arg(&csv)
            .arg(&uff)
            .assert()
            .success();
        let u = load(&uff);
        assert_eq!(u.quantity(), qq);
        let back = dir.path().join(format!("{q}_back.csv"));
        tyrefit()
            .arg("convert")
            .arg(&uff)
            .arg(&back)
            .args(["--to", "mobility"])
            .assert()
            .success();
        let b = load(&back);
        for ((v, f), y0) in b.values().iter().zip(b.frequency_hz()).zip(y.values()) {
            assert!((v - y0).norm() <= 1e-11 * y0.norm(), "{q} {f}");
            assert!((y0 - sdof(*f)).norm() <= 1e-13 * y0.norm());
        }
    }
}

#[test]
fn convert_dataset_selection_and_multi_dataset_uff() {
    let dir = tempfile::tempdir().unwrap();
    let input = root("measurements/pyuff_hist_measurement_uff58_frf.uff");
    let out = dir.path().join("d1.csv");
    tyrefit()
        .arg("convert")
        .arg(&input)
        .arg(&out)
        .args(["--dataset", "1"])
        .assert()
        .success();
    let d1 = io::load(&input, Some(1), &LoadOptions::default()).unwrap();
    assert_eq!(load(&out).values(), d1.values());
    // all three FRFs to one UFF, as mobility (the DC line is dropped with a warning)
    let uff = dir.path().join("all.uff");
    tyrefit()
        .arg("convert")
        .arg(&input)
        .arg(&uff)
        .args(["--to", "mobility"])
        .assert()
        .success()
        .stdout(predicate::str::contains("3 datasets"))
        .stderr(predicate::str::contains("0 Hz line was dropped"));
    let all = io::load_all(&uff, &LoadOptions::default()).unwrap();
    assert_eq!(all.len(), 3);
    assert_eq!(all[2].metadata().reference_node, Some(3));
    assert_eq!(all[2].quantity(), Quantity::Mobility);
    assert_eq!(all[2].len(), 1000);
    // CSV output from a multi-dataset file needs --dataset
    tyrefit()
        .arg("convert")
        .arg(&input)
        .arg(dir.path().join("x.csv"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--dataset"));
}

#[test]
fn convert_with_quantity_and_unit_flags() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("g.txt");
    std::fs::write(&p, "100 0.5 -0.25\n200 0.75 0.125\n").unwrap();
    let out = dir.path().join("a.csv");
    tyrefit()
        .arg("convert")
        .arg(&p)
        .arg(&out)
        .args(["--quantity", "accelerance", "--unit", "g/N"])
        .assert()
        .success();
    let a = load(&out);
    assert_eq!(a.quantity(), Quantity::Accelerance);
    assert_eq!(a.values()[0], Complex64::new(0.5, -0.25) * 9.80665);
    assert_eq!(a.metadata().original_unit.as_deref(), Some("(m/s^2)/N"));
}

fn fails(args: &[&str], needle: &str) {
    let out = tyrefit().args(args).assert().code(2);
    let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
    assert!(err.starts_with("tyrefit: error: "), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "expected `{needle}` in {err}");
}

#[test]
fn bad_input_exits_2_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = |n: &str| root(&format!("tests/data/{n}")).display().to_string();
    let tmp = |n: &str, content: &str| {
        let p = dir.path().join(n);
        std::fs::write(&p, content).unwrap();
        p.display().to_string()
    };
    let out_csv = dir.path().join("o.csv").display().to_string();
    fails(
        &["inspect", &d("pyuff_dataset_milestone_in_header.uff")],
        "truncated",
    );
    fails(&["inspect", &tmp("empty.csv", "")], "empty file");
    fails(
        &["inspect", &tmp("nan.csv", "f,re,im\n1,2,3\n2,nan,1\n")],
        "nan.csv:3:",
    );
    fails(
        &["inspect", &tmp("dup.csv", "f,re,im\n1,2,3\n1,2,1\n")],
        "dup.csv:3:",
    );
    fails(
        &["inspect", &tmp("amb.csv", "f,re,re,im\n1,2,3,4\n")],
        "ambiguous",
    );
    fails(
        &["inspect", &tmp("miss.csv", "f,re\n1,2\n")],
        "missing column",
    );
    fails(
        &[
            "inspect",
            &tmp("unit.csv", "f,re [parsec/N],im [parsec/N]\n1,2,3\n"),
        ],
        "unknown unit",
    );
    fails(
        &["inspect", &tmp("u.txt", "1 2 3\n"), "--unit", "parsec/N"],
        "unknown unit",
    );
    fails(
        &["inspect", &root("no/such/file.csv").display().to_string()],
        "file.csv",
    );
    let uff = d("pyuff_hist_measurement_uff58_frf.uff");
    fails(
        &["convert", &uff, &out_csv, "--dataset", "7"],
        "dataset 7 out of range",
    );
    fails(
        &["convert", &d("pyuff_Sample_UFF58_ascii.uff"), &out_csv],
        "no FRF dataset",
    );
    fails(
        &[
            "convert",
            &d("pyuff_binary8byte.uff"),
            &out_csv,
            "--dataset",
            "0",
        ],
        "not a frequency response function",
    );
    fails(
        &[
            "convert",
            &uff,
            &dir.path().join("o.xlsx").display().to_string(),
        ],
        "extension",
    );
    // clap's own usage errors also exit 2
    tyrefit()
        .args(["convert", &uff, &out_csv, "--to", "stiffness"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("unknown quantity `stiffness`"));
    assert!(!dir.path().join("o.csv").exists());
}

#[test]
fn shipped_samples_hold_what_their_readme_says() {
    // synthetic SDOF samples in every dialect agree with the closed form
    for (name, tol) in [
        ("sdof_mobility_ascii.uff", 1e-11),
        ("sdof_mobility_58b.uff", 1e-14),
        ("sdof_mobility_canonical.csv", 1e-11),
        ("sdof_mobility_magphase.tsv", 1e-9),
        ("sdof_mobility_db_semicolon.csv", 1e-7),
    ] {
        let f = load(&root(&format!("measurements/{name}")));
        assert_eq!(f.quantity(), Quantity::Mobility, "{name}");
        assert_eq!(f.frequency_hz()[0], 20.0);
        assert_eq!(*f.frequency_hz().last().unwrap(), 2000.0);
        for (fr, v) in f.frequency_hz().iter().zip(f.values()) {
            let y = sdof(*fr);
            assert!(
                (v - y).norm() <= tol * y.norm(),
                "{name} {fr} Hz: {v} vs {y}"
            );
        }
    }
    // the real beam FRF: CSV and numpy text hold the same numbers, and agree with the UFF (DC aside)
    let csv = load(&root("measurements/beam_accelerance_reim.csv"));
    let txt = load(&root("measurements/beam_accelerance_numpy_complex.txt"));
    let uff = load(&root("measurements/pyuff_hist_measurement_uff58_frf.uff"));
    assert_eq!(csv.values(), txt.values());
    assert_eq!(csv.frequency_hz(), txt.frequency_hz());
    assert_eq!(csv.quantity(), Quantity::Accelerance);
    assert_eq!(txt.quantity(), Quantity::Accelerance);
    for ((a, b), f) in csv
        .values()
        .iter()
        .zip(uff.values())
        .zip(uff.frequency_hz())
        .skip(1)
    {
        assert!((a - b).norm() <= 1e-11 * a.norm() + 1e-14, "{f} Hz");
    }
}

#[test]
fn review_s2_quantity_truncation_and_tyre_nan() {
    let dir = tempfile::tempdir().unwrap();
    let canonical =
        std::fs::read_to_string(root("measurements/sdof_mobility_canonical.csv")).unwrap();
    let body = canonical.split_once('\n').unwrap().1;
    // an unknown quantity is an error naming the file and line, as an unknown unit is
    let banana = dir.path().join("banana.csv");
    std::fs::write(&banana, format!("# quantity=banana unit=m/(N s)\n{body}")).unwrap();
    fails(
        &["inspect", &banana.display().to_string()],
        "banana.csv:1: unknown quantity `banana`",
    );
    // the mismatch warning quotes what the file says
    let velocity = dir.path().join("velocity.csv");
    std::fs::write(&velocity, format!("# quantity=velocity unit=g/N\n{body}")).unwrap();
    tyrefit()
        .args(["inspect", &velocity.display().to_string()])
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "the file names the quantity `velocity` (mobility) but its unit `g/N` is an accelerance unit",
        ));
    // a file cut mid-number on its last line: read, with a warning `inspect` prints
    let cut = dir.path().join("cut.csv");
    std::fs::write(&cut, &canonical.as_bytes()[..3000]).unwrap();
    let n = canonical[..3000].split('\n').count();
    tyrefit()
        .args(["inspect", &cut.display().to_string()])
        .assert()
        .success()
        .stdout(predicate::str::contains(format!(
            "warning: last line {n} has no line ending: the file may be truncated"
        )));
    tyrefit()
        .args([
            "inspect",
            &root("measurements/sdof_mobility_canonical.csv")
                .display()
                .to_string(),
        ])
        .assert()
        .success()
        .stdout(predicate::str::contains("line ending").not());
    // --unit and --quantity in conflict: grammar
    fails(
        &[
            "inspect",
            &cut.display().to_string(),
            "--unit",
            "g/N",
            "--quantity",
            "mobility",
        ],
        "is an accelerance unit",
    );
    // tyre TOML: nan and inf are named as written, not as JSON's null
    let tyre = std::fs::read_to_string(root("measurements/165-70R13.toml")).unwrap();
    for (v, shown) in [("nan", "got nan"), ("inf", "got inf")] {
        let t = dir.path().join(format!("{v}.toml"));
        let text = format!("{tyre}\n[sdof]\nmass_kg = {v}\n");
        std::fs::write(&t, text).unwrap();
        let out = tyrefit()
            .args([
                "fit",
                &root("measurements/sdof_mobility_canonical.csv")
                    .display()
                    .to_string(),
                "--model",
                "sdof",
                "--tyre",
                &t.display().to_string(),
                "--json",
                &dir.path().join("f.json").display().to_string(),
            ])
            .assert()
            .code(2);
        let err = String::from_utf8(out.get_output().stderr.clone()).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains(&format!("{v}.toml:"))
                && err.contains("[sdof] mass_kg: expected a finite number")
                && err.trim_end().ends_with(shown),
            "{err}"
        );
        assert!(!dir.path().join("f.json").exists());
    }
}
