//! Input findings of the day-one user review 4 (findings 2, 5 (loader part),
//! 11 (1-column warning) and 14), each reproduced at the command line: the
//! frequency grid of a single complex column, quoted CSV fields, negative
//! magnitudes, |Y| = 0 lines.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

const MEAS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/measurements/ring_2.0bar_synthetic.csv"
);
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
            "cplx.txt:2: df = `0.5 Hertz` is not a number in Hz (write df=0.5)",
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
