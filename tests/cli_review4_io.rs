//! Input and batch findings of the day-one user review 4 (findings 2, 5 (loader
//! part), 6, 11 (batch error prefix, 1-column warning), 13 and 14), each
//! reproduced at the command line: the frequency grid of a single complex
//! column, quoted CSV fields, negative magnitudes, |Y| = 0 lines, bad
//! manifest rows, labels kept as written, the batch error's prefix.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;
use tyrefit::report::schema::{summary_schema, validate};

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

const MEAS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/measurements/ring_2.0bar_synthetic.csv"
);
const SERIES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/measurements/pressure-series");

fn series(p: &str) -> String {
    format!("{SERIES}/smooth_{p}bar.csv")
}

struct Run {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn run(cmd: &mut Command) -> Run {
    let o = cmd.output().unwrap();
    Run {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

fn inspect(path: &Path) -> Run {
    run(tyrefit().arg("inspect").arg(path))
}

/// The measurement with line 501 (134.5 Hz) replaced by a dropout `134.5,0,0`.
fn zero_line_file(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(MEAS).unwrap();
    let mut lines: Vec<&str> = text.split('\n').collect();
    assert!(lines[500].starts_with("134.5,"), "{}", lines[500]);
    lines[500] = "134.5,0,0";
    let p = dir.join("zline.csv");
    std::fs::write(&p, lines.join("\n")).unwrap();
    p
}

/// Finding 2: `# f0=20Hz df=0.5` gave a grid from 0 Hz, `# f0=abc` too.
#[test]
fn single_column_grid_with_a_unit_or_garbage() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("cplx.txt");
    let body = "(1+2j)\n(2+3j)\n(3+1j)\n";
    for pre in [
        "# f0=20Hz df=0.5",
        "# f0=20 df=0.5Hz",
        "# f0=20 Hz df=0.5 Hz",
    ] {
        std::fs::write(&p, format!("{pre}\n{body}")).unwrap();
        let r = inspect(&p);
        assert_eq!(r.code, Some(0), "{pre}: {}", r.stderr);
        assert!(
            r.stdout
                .contains("points: 3, 20 to 21 Hz, resolution 0.5 Hz"),
            "{pre}: {}",
            r.stdout
        );
        assert!(
            r.stdout
                .contains("warning: no frequency column: frequencies set to 20 + k·0.5 Hz"),
            "{pre}: {}",
            r.stdout
        );
        // Finding 11: the warning says what is read.
        assert!(
            r.stdout.contains(
                "warning: headerless 1-column file read as one column of complex mobility values in m/(N s), frequencies from f0/df"
            ),
            "{}",
            r.stdout
        );
        assert!(
            !r.stdout.contains("frequency, complex value"),
            "{}",
            r.stdout
        );
    }
    for (pre, want) in [
        (
            "# f0=abc df=1",
            "cplx.txt:1: f0 = `abc` is not a number in Hz (write e.g. f0=0)",
        ),
        (
            "# exported\n# f0=20 df=0.5 Hertz",
            "cplx.txt:2: df = `0.5 Hertz` is not a number in Hz (a unit after the number that tyrefit does not know: give the value in Hz (Hz, kHz, … as the frequency column accepts))",
        ),
        (
            "# f0=20 df=0",
            "cplx.txt:1: df = `0`: the frequency step must be greater than 0 Hz",
        ),
        (
            "# f0=-20 df=1",
            "cplx.txt:1: f0 = `-20`: the start frequency must not be negative",
        ),
    ] {
        std::fs::write(&p, format!("{pre}\n{body}")).unwrap();
        let r = inspect(&p);
        assert_eq!(r.code, Some(2), "{pre}: {}", r.stdout);
        let line = r.stderr.trim_end();
        assert!(
            line.starts_with("tyrefit: error: ") && line.ends_with(want),
            "{pre}: {line}"
        );
        assert_eq!(line.lines().count(), 1, "{line}");
    }
}

/// Finding 14: `"f","re","im"` / `"10","1","2"` was "no numeric data rows found".
#[test]
fn quoted_fields_are_read() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("quoted.csv");
    std::fs::write(
        &p,
        "\"f\",\"re\",\"im\"\n\"10\",\"1\",\"2\"\n\"11\",\"1\",\"2\"\n",
    )
    .unwrap();
    let r = inspect(&p);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(r.stdout.contains("points: 2, 10 to 11 Hz"), "{}", r.stdout);
    assert!(
        r.stdout.contains("header: line 1: f | re | im"),
        "{}",
        r.stdout
    );
    // The whole measurement written by pandas with QUOTE_ALL: the same peaks.
    let text = std::fs::read_to_string(MEAS).unwrap();
    let quoted: String = text
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("{l}\n")
            } else {
                let f: Vec<String> = l.split(',').map(|c| format!("\"{c}\"")).collect();
                f.join(",") + "\n"
            }
        })
        .collect();
    let q = tmp.path().join("ring_quoted.csv");
    std::fs::write(&q, quoted).unwrap();
    let plain = run(tyrefit().args(["resonances", MEAS]));
    let from_quoted = run(tyrefit().arg("resonances").arg(&q));
    assert_eq!(plain.code, Some(0));
    assert_eq!(from_quoted.code, Some(0), "{}", from_quoted.stderr);
    assert_eq!(plain.stdout, from_quoted.stdout);
}

/// Finding 14: a negative magnitude was accepted without a warning.
#[test]
fn negative_magnitude_is_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("neg.csv");
    std::fs::write(&p, "f,mag [m/(N s)],phase\n10,-1,0\n11,1,0\n").unwrap();
    let r = inspect(&p);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout.contains(
            "warning: line 2: magnitude -1 is negative; read as |Y| = 1 with the phase turned by 180°"
        ),
        "{}",
        r.stdout
    );
}

/// Finding 5 (loader): one `134.5,0,0` line gave no warning in `inspect`,
/// `resonances` or `fit`; it does now, in CSV and UFF alike, naming the file,
/// the count and the first line.
#[test]
fn zero_value_line_is_a_warning_in_every_format() {
    let tmp = tempfile::tempdir().unwrap();
    let z = zero_line_file(tmp.path());
    let name = z.display().to_string();
    let want = format!(
        "{name}: 1 line with |Y| = 0 (line 501, 134.5 Hz): it has no level and is skipped by the peak finder and the dB residuals"
    );
    let r = inspect(&z);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    assert!(
        r.stdout.contains(&format!("warning: {want}")),
        "{}",
        r.stdout
    );
    // The clean file has no such warning.
    assert!(!run(tyrefit().args(["inspect", MEAS]))
        .stdout
        .contains("|Y| = 0"));
    // resonances: on stderr, the file named once
    let r = run(tyrefit()
        .arg("resonances")
        .arg(&z)
        .args(["--band", "100:200"]));
    assert!(
        r.stderr.lines().any(|l| l == format!("warning: {want}")),
        "{}",
        r.stderr
    );
    // fit: in the notes
    let r = run(tyrefit()
        .args(["fit", "--model", "sdof", "--json", "-"])
        .arg(&z));
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    let doc: Value = serde_json::from_str(&r.stdout).unwrap();
    let notes: Vec<&str> = doc["notes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_str)
        .collect();
    assert!(
        notes.contains(&format!("input: {want}").as_str()),
        "{notes:?}"
    );
    // UFF58 (ASCII): the same line, named by its data line in the UFF file
    let u = tmp.path().join("zline.uff");
    let c = run(tyrefit().arg("convert").arg(&z).arg(&u));
    assert_eq!(c.code, Some(0), "{}", c.stderr);
    let r = inspect(&u);
    let w = r
        .stdout
        .lines()
        .find(|l| l.contains("|Y| = 0"))
        .unwrap_or_else(|| panic!("{}", r.stdout));
    assert!(
        w.contains(&format!("{}: 1 line with |Y| = 0 (line ", u.display()))
            && w.contains(", 134.5 Hz)"),
        "{w}"
    );
    let uff = std::fs::read_to_string(&u).unwrap();
    let l: usize = w
        .split("(line ")
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let data_line = uff.lines().nth(l - 1).unwrap();
    // the real and imaginary part of the dropout start that line
    assert!(
        data_line
            .split_whitespace()
            .take(2)
            .all(|v| v.parse::<f64>() == Ok(0.0)),
        "line {l}: {data_line}"
    );
}

fn read_summary(out: &Path) -> (Value, Vec<csv::StringRecord>, Vec<String>) {
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let errs = validate(&summary_schema(), &v);
    assert!(errs.is_empty(), "{errs:?}");
    let mut rd = csv::Reader::from_path(out.join("summary.csv")).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let recs = rd.records().map(|r| r.unwrap()).collect();
    (v, recs, h)
}

fn batch(manifest: &Path, out: &Path) -> Run {
    run(tyrefit()
        .args(["batch", "--model", "ring", "--tyre"])
        .arg(format!("{SERIES}/tyre.toml"))
        .arg("--manifest")
        .arg(manifest)
        .arg("--out")
        .arg(out))
}

/// Findings 6 and 11: a bad pressure cell (`abc`, `-1`, empty, 150) aborted the
/// whole batch; now each is a failed row (pressure `null`), the others are
/// fitted, and the final error reads `batch: K of N files failed`, not
/// `identification: …`.
#[test]
fn bad_manifest_rows_fail_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("manifest.csv");
    std::fs::write(
        &m,
        format!(
            "file,pressure_bar\n{},1.0\n{},abc\n{},-1\n{},\n{},150\n,2.0\n{},3.0\n",
            series("1.0"),
            series("1.5"),
            series("2.0"),
            series("2.5"),
            series("2.5"),
            series("3.0")
        ),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let r = batch(&m, &out);
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    let mf = m.display().to_string();
    let errors = [
        (3, format!("{mf}:3: pressure_bar `abc` is not a number")),
        (
            4,
            format!("{mf}:4: pressure -1 bar is not between 0 and 100 bar"),
        ),
        (5, format!("{mf}:5: missing pressure_bar")),
        (
            6,
            format!("{mf}:6: pressure 150 bar is not between 0 and 100 bar"),
        ),
        (7, format!("{mf}:7: missing file")),
    ];
    for (_, e) in &errors {
        assert!(
            r.stderr
                .lines()
                .any(|l| l.starts_with("tyrefit: failed: ") && l.ends_with(e.as_str())),
            "{e}: {}",
            r.stderr
        );
    }
    let last = r.stderr.lines().last().unwrap();
    assert!(
        last.starts_with("tyrefit: error: batch: 5 of 7 files failed; see ")
            && last.ends_with("summary.csv"),
        "{last}"
    );
    assert!(!r.stderr.contains("identification:"), "{}", r.stderr);
    assert!(r.stdout.contains("2 of 7 files fitted"), "{}", r.stdout);
    let (v, recs, h) = read_summary(&out);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 7);
    for i in [0, 6] {
        assert_eq!(rows[i]["status"], "ok", "{}", rows[i]);
    }
    for (k, (line, e)) in errors.iter().enumerate() {
        let row = &rows[line - 2];
        assert_eq!(row["status"], "failed", "{k}");
        assert!(
            row["pressure_bar"].is_null() && row["pressure_pa"].is_null(),
            "{row}"
        );
        assert_eq!(row["error"].as_str(), Some(e.as_str()));
        assert!(row["output_dir"].is_null());
        let col = |n: &str| h.iter().position(|c| c == n).unwrap();
        assert_eq!(&recs[line - 2][col("pressure_bar")], "");
        assert_eq!(&recs[line - 2][col("error")], e);
    }
    // The trend uses the two good files (1 and 3 bar).
    assert!(v["trends"]
        .as_array()
        .unwrap()
        .iter()
        .all(|t| t["points"] == 2));
}

/// Structural manifest errors still stop the batch before anything is fitted.
#[test]
fn structural_manifest_errors_stay_fatal() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let m = tmp.path().join("m.csv");
    std::fs::write(&m, format!("path,pressure_bar\n{},1.0\n", series("1.0"))).unwrap();
    for (manifest, want) in [
        (
            m.clone(),
            format!(
                "{}:1: the header must name the columns `file` and `pressure_bar`",
                m.display()
            ),
        ),
        (
            tmp.path().join("absent.csv"),
            format!("{}: ", tmp.path().join("absent.csv").display()),
        ),
    ] {
        let r = batch(&manifest, &out);
        assert_eq!(r.code, Some(2));
        assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
        assert!(
            r.stderr.starts_with(&format!("tyrefit: error: {want}")),
            "{}",
            r.stderr
        );
        assert!(!out.exists());
    }
}

/// Finding 13: the summary kept the sanitised label, `../../escaped` became a
/// hidden directory, a repeated label was renamed silently.
#[test]
fn labels_are_kept_as_written() {
    let tmp = tempfile::tempdir().unwrap();
    let m = tmp.path().join("manifest.csv");
    let labels = [
        "<b>one</b>&amp",
        "../../escaped",
        ".hidden",
        "dup",
        "dup",
        "a, \"quoted\" label",
    ];
    let pressures = ["1.0", "1.5", "2.0", "2.5", "3.0", "3.0"];
    let mut text = String::from("file,pressure_bar,label\n");
    for (l, p) in labels.iter().zip(pressures) {
        text.push_str(&format!(
            "{},{p},\"{}\"\n",
            series(p),
            l.replace('"', "\"\"")
        ));
    }
    std::fs::write(&m, text).unwrap();
    let out = tmp.path().join("out");
    let r = batch(&m, &out);
    assert_eq!(r.code, Some(0), "{}", r.stderr);
    // The repeated label: a warning naming both manifest rows.
    let mf = m.display().to_string();
    let warn: Vec<&str> = r
        .stderr
        .lines()
        .filter(|l| l.starts_with("tyrefit: warning: "))
        .collect();
    assert_eq!(warn.len(), 1, "{}", r.stderr);
    assert!(
        warn[0].starts_with(&format!(
            "tyrefit: warning: {mf}:6: label `dup` repeats the label of {mf}:5; its report goes to `dup-2/`"
        )),
        "{}",
        warn[0]
    );
    let dirs = [
        "_b_one__b__amp",
        "_.._.._escaped",
        "_.hidden",
        "dup",
        "dup-2",
        "a___quoted__label",
    ];
    let (v, recs, h) = read_summary(&out);
    let rows = v["rows"].as_array().unwrap();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    for (i, (l, d)) in labels.iter().zip(dirs).enumerate() {
        assert_eq!(rows[i]["label"].as_str(), Some(*l));
        assert_eq!(rows[i]["output_dir"].as_str(), Some(d));
        assert_eq!(&recs[i][col("label")], *l);
        assert_eq!(&recs[i][col("output_dir")], d);
        // each directory holds that row's fit: its file, its parameters
        let fit: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(d).join("fit.json")).unwrap())
                .unwrap();
        let path = fit["source"]["path"].as_str().unwrap();
        assert!(
            path.ends_with(&format!("smooth_{}bar.csv", pressures[i])),
            "{d}: {path}"
        );
        assert_eq!(
            fit["parameters"]["kr_n_m2"], rows[i]["parameters"]["kr_n_m2"],
            "{d}"
        );
        assert!(fit["residuals"]["rms_db"].as_f64().unwrap() < 0.5, "{d}");
    }
    // No hidden directory, nothing outside the batch directory.
    for e in std::fs::read_dir(&out).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.starts_with('.'), "{n}");
    }
    assert!(!tmp.path().join("escaped").exists());
    // index.html escapes the label and links the directory.
    let index = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        index.contains("<a href=\"_b_one__b__amp/report.html\">&lt;b&gt;one&lt;/b&gt;&amp;amp</a>")
    );
    assert!(!index.contains("<b>one</b>"));
    // simulate/modes find a row by the label as written, or by its directory.
    let summary = out.join("summary.json");
    let sim = |label: &str, to: &str| {
        run(tyrefit()
            .arg("simulate")
            .arg("--params")
            .arg(&summary)
            .args(["--label", label, "--freq", "20:400:5", "--out"])
            .arg(tmp.path().join(to)))
    };
    let a = sim("<b>one</b>&amp", "a.csv");
    assert_eq!(a.code, Some(0), "{}", a.stderr);
    let b = sim("_b_one__b__amp", "b.csv");
    assert_eq!(b.code, Some(0), "{}", b.stderr);
    assert_eq!(
        std::fs::read(tmp.path().join("a.csv")).unwrap(),
        std::fs::read(tmp.path().join("b.csv")).unwrap()
    );
    assert_eq!(sim("a, \"quoted\" label", "c.csv").code, Some(0));
    let d = sim("dup", "d.csv");
    assert_eq!(d.code, Some(2));
    assert!(
        d.stderr.contains(
            "2 rows have the label `dup`; choose one by its output directory (dup, dup-2)"
        ),
        "{}",
        d.stderr
    );
    assert_eq!(sim("dup-2", "d.csv").code, Some(0));
    let modes = run(tyrefit().arg("modes").arg("--params").arg(&summary).args([
        "--label",
        "../../escaped",
        "--max-order",
        "2",
    ]));
    assert_eq!(modes.code, Some(0), "{}", modes.stderr);
}
