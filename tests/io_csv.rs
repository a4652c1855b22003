//! CSV reader: every dialect (delimiters, decimal comma, comments, preamble,
//! column layouts, units) against the analytic SDOF mobility; canonical
//! writer round trip; every bad-input case.

use std::f64::consts::PI;
use std::path::Path;

use num_complex::Complex64;
use tyrefit::io::{self, csv, LoadOptions};
use tyrefit::{Frf, Quantity};

/// SDOF driving-point mobility `Y = iω/(k − ω²m + iωc)`, m = 10 kg, k = 1e6 N/m, c = 50 N s/m.
fn sdof(f: f64) -> Complex64 {
    let w = 2.0 * PI * f;
    let iw = Complex64::new(0.0, w);
    iw / (Complex64::new(1e6 - w * w * 10.0, 0.0) + iw * 50.0)
}

fn freqs() -> Vec<f64> {
    (0..40).map(|i| 50.0 + 7.5 * i as f64).collect()
}

fn parse(text: &str) -> tyrefit::Result<Frf> {
    csv::parse(text.as_bytes(), Path::new("t.csv"), &LoadOptions::default())
}

fn parse_opt(text: &str, q: Option<Quantity>, u: Option<&str>) -> tyrefit::Result<Frf> {
    let o = LoadOptions {
        quantity: q,
        unit: u.map(str::to_string),
    };
    csv::parse(text.as_bytes(), Path::new("t.csv"), &o)
}

fn err(text: &str) -> String {
    let e = parse(text).expect_err("should fail").to_string();
    assert!(e.starts_with("t.csv"), "message names the file: {e}");
    assert!(!e.contains('\n'), "one line: {e}");
    e
}

/// Check an FRF against `scale_back · Y_sdof` (the SI value of the quantity).
fn check(f: &Frf, q: Quantity, tol: f64) {
    assert_eq!(f.quantity(), q);
    assert_eq!(f.frequency_hz(), freqs());
    for (fr, v) in f.frequency_hz().iter().zip(f.values()) {
        let y = sdof(*fr);
        let iw = Complex64::new(0.0, 2.0 * PI * fr);
        let exact = match q {
            Quantity::Mobility => y,
            Quantity::Accelerance => y * iw,
            Quantity::Receptance => y / iw,
        };
        assert!(
            (v - exact).norm() <= tol * exact.norm(),
            "{fr} Hz: {v} vs {exact}"
        );
    }
    assert_eq!(f.metadata().format, "csv");
    assert_eq!(f.metadata().source_path.as_deref(), Some("t.csv"));
}

fn rows(f: impl Fn(f64, Complex64) -> String) -> String {
    freqs().iter().map(|&x| f(x, sdof(x)) + "\n").collect()
}

#[test]
fn comma_re_im_with_units() {
    let t = format!(
        "frequency [Hz],re [m/(N s)],im [m/(N s)]\n{}",
        rows(|f, y| format!("{f:?},{:e},{:e}", y.re, y.im))
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Mobility, 1e-15);
    assert_eq!(f.metadata().labels["delimiter"], "comma");
    assert_eq!(f.metadata().original_unit.as_deref(), Some("m/(N s)"));
    assert!(
        f.metadata().warnings.is_empty(),
        "{:?}",
        f.metadata().warnings
    );
}

#[test]
fn semicolon_decimal_comma() {
    let t = format!(
        "Freq (Hz);Real (m/s/N);Imag (m/s/N)\n{}",
        rows(|f, y| format!("{f:?};{:.15e};{:.15e}", y.re, y.im).replace('.', ","))
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Mobility, 1e-14);
    assert_eq!(f.metadata().labels["delimiter"], "semicolon");
    assert_eq!(f.metadata().labels["decimal"], "comma");
}

#[test]
fn tab_and_whitespace_with_bracketed_units() {
    let t = format!(
        "f [Hz]\tRe [(m/s^2)/N]\tIm [(m/s^2)/N]\n{}",
        rows(|f, y| {
            let a = y * Complex64::new(0.0, 2.0 * PI * f);
            format!("{f:?}\t{:e}\t{:e}", a.re, a.im)
        })
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Accelerance, 1e-15);
    assert_eq!(f.metadata().labels["delimiter"], "tab");
    // whitespace, units with spaces inside brackets, aligned columns
    let t = format!(
        "  Frequency [Hz]    Re [m/(N s)]    Im [m/(N s)]\n{}",
        rows(|f, y| format!("  {f:>10.3}  {:>22e}  {:>22e}", y.re, y.im))
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Mobility, 1e-15);
    assert_eq!(f.metadata().labels["delimiter"], "whitespace");
}

#[test]
fn comments_and_preamble_are_kept() {
    let t = format!(
        "# exported by rig 3\n% matlab style\n// c style\nDate: 2024-05-01\nOperator;J. Doe\nunit: g/N\n\nfrequency,real,imag\n# a comment among the data\n{}",
        rows(|f, y| {
            let a = y * Complex64::new(0.0, 2.0 * PI * f) / 9.80665;
            format!("{f:?},{:e},{:e}", a.re, a.im)
        })
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Accelerance, 1e-14);
    let l = &f.metadata().labels;
    assert_eq!(l["Date"], "2024-05-01");
    assert_eq!(l["Operator"], "J. Doe");
    assert!(l["comment"].contains("exported by rig 3") && l["comment"].contains("c style"));
    assert_eq!(f.metadata().original_unit.as_deref(), Some("g/N"));
}

#[test]
fn magnitude_phase_degrees_and_radians() {
    let t = format!(
        "freq,mag [m/(N s)],phase [deg]\n{}",
        rows(|f, y| format!("{f:?},{:e},{:?}", y.norm(), y.arg().to_degrees()))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-14);
    let t = format!(
        "Hz,Magnitude (mm/N),Phase (rad)\n{}",
        rows(|f, y| {
            let h = y / Complex64::new(0.0, 2.0 * PI * f) * 1e3;
            format!("{f:?},{:e},{:?}", h.norm(), h.arg())
        })
    );
    check(&parse(&t).unwrap(), Quantity::Receptance, 1e-14);
    // `abs` and `phase_rad`
    let t = format!(
        "f,abs,phase_rad\n{}",
        rows(|f, y| format!("{f:?},{:e},{:?}", y.norm(), y.arg()))
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Mobility, 1e-14);
    assert!(f
        .metadata()
        .warnings
        .iter()
        .any(|w| w.contains("read as mobility")));
}

#[test]
fn level_db_and_phase() {
    // dB re 1 m/(N s) in the unit
    let t = format!(
        "frequency [Hz],level [dB re 1 m/(N s)],phase [deg]\n{}",
        rows(|f, y| format!(
            "{f:?},{:?},{:?}",
            20.0 * y.norm().log10(),
            y.arg().to_degrees()
        ))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-13);
    // `dB` column; the reference is 1 unit given by --unit
    let t = format!(
        "f,dB,phase\n{}",
        rows(|f, y| {
            let a = y * Complex64::new(0.0, 2.0 * PI * f) / 9.80665;
            format!(
                "{f:?},{:?},{:?}",
                20.0 * a.norm().log10(),
                a.arg().to_degrees()
            )
        })
    );
    check(
        &parse_opt(&t, None, Some("g/N")).unwrap(),
        Quantity::Accelerance,
        1e-13,
    );
    // semicolon + decimal comma + dB
    let t = format!(
        "Frequenz [Hz];Pegel [dB re 1 m/(N s)];Phase [deg]\n{}",
        rows(|f, y| format!(
            "{f:?};{:.12};{:.12}",
            20.0 * y.norm().log10(),
            y.arg().to_degrees()
        )
        .replace('.', ","))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-10);
}

#[test]
fn complex_column_forms() {
    for form in ["({:e}{:+e}j)", "{:e}{:+e}j", "{:e}{:+e}i"] {
        let t = format!(
            "frequency_hz,mobility [m/(N s)]\n{}",
            rows(|f, y| {
                let s = form.replacen("{:e}", &format!("{:e}", y.re), 1).replacen(
                    "{:+e}",
                    &format!("{:+e}", y.im),
                    1,
                );
                format!("{f:?},{s}")
            })
        );
        let f = parse(&t).unwrap();
        check(&f, Quantity::Mobility, 1e-15);
        assert_eq!(f.metadata().labels["columns"], "complex");
    }
    // headerless frequency + complex
    let t = rows(|f, y| format!("{f:?} ({:e}{:+e}j)", y.re, y.im));
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-15);
    // single complex column with the grid in a comment
    let t = format!(
        "# f0=50 df=7.5 quantity=mobility\n{}",
        rows(|_, y| format!("({:e}{:+e}j)", y.re, y.im))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-15);
}

#[test]
fn coherence_column() {
    let t = format!(
        "f [Hz],re,im,coh\n{}",
        rows(|f, y| format!("{f:?},{:e},{:e},{}", y.re, y.im, 1.0 - f * 1e-4))
    );
    let f = parse_opt(&t, Some(Quantity::Mobility), None).unwrap();
    check(&f, Quantity::Mobility, 1e-15);
    let c = f.coherence().unwrap();
    assert!((c[0] - (1.0 - 50.0e-4)).abs() < 1e-15);
}

#[test]
fn headerless_three_columns_default_and_flags() {
    let body = rows(|f, y| format!("{f:?} {:e} {:e}", y.re, y.im));
    let f = parse(&body).unwrap();
    check(&f, Quantity::Mobility, 1e-15);
    assert!(f.metadata().warnings.iter().any(
        |w| w.contains("headerless 3-column file read as frequency, real, imaginary mobility")
    ));
    // --quantity accelerance: the same numbers are accelerance
    let f = parse_opt(&body, Some(Quantity::Accelerance), None).unwrap();
    assert_eq!(f.quantity(), Quantity::Accelerance);
    assert_eq!(f.values()[0], sdof(50.0));
    // --unit mm/s/N scales
    let f = parse_opt(&body, None, Some("mm/s/N")).unwrap();
    assert_eq!(f.quantity(), Quantity::Mobility);
    assert!((f.values()[0] - sdof(50.0) * 1e-3).norm() < 1e-18);
    // --unit overrides a header unit, with a warning
    let t = format!(
        "f,re [m/(N s)],im [m/(N s)]\n{}",
        rows(|f, y| format!("{f:?},{:e},{:e}", y.re, y.im))
    );
    let f = parse_opt(&t, None, Some("mm/s/N")).unwrap();
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.contains("overrides")),
        "{:?}",
        f.metadata().warnings
    );
    // kHz frequency column
    let t = format!(
        "f [kHz],re,im\n{}",
        rows(|f, y| format!("{:?},{:e},{:e}", f / 1e3, y.re, y.im))
    );
    let f = parse_opt(&t, Some(Quantity::Mobility), None).unwrap();
    for (a, b) in f.frequency_hz().iter().zip(freqs()) {
        assert!((a - b).abs() < 1e-12 * b);
    }
}

#[test]
fn canonical_round_trip_is_exact() {
    let x: Vec<f64> = (0..300)
        .map(|i| 0.1 + (i as f64) * 0.37 + 1e-9 * (i as f64).sin())
        .collect();
    let v: Vec<Complex64> = x
        .iter()
        .map(|&f| sdof(f) * (1.0 + 1e-7 * f.cos()))
        .collect();
    let c: Vec<f64> = x.iter().map(|f| 0.5 + 0.5 * f.sin().abs()).collect();
    for q in [
        Quantity::Mobility,
        Quantity::Accelerance,
        Quantity::Receptance,
    ] {
        let f = Frf::new(x.clone(), v.clone(), q)
            .unwrap()
            .with_coherence(c.clone())
            .unwrap();
        let s = csv::to_canonical_string(&f);
        assert_eq!(
            s.lines().next().unwrap(),
            format!("# quantity={} unit={}", q.name(), q.si_unit())
        );
        assert_eq!(s.lines().nth(1).unwrap(), "frequency_hz,re,im,coherence");
        let back = parse(&s).unwrap();
        assert_eq!(back.quantity(), q);
        assert_eq!(
            back.frequency_hz(),
            f.frequency_hz(),
            "bit-exact frequencies"
        );
        assert_eq!(back.values(), f.values(), "bit-exact values");
        assert_eq!(back.coherence(), f.coherence());
        assert!(
            back.metadata().warnings.is_empty(),
            "{:?}",
            back.metadata().warnings
        );
    }
    let f = Frf::new(x.clone(), v.clone(), Quantity::Mobility).unwrap();
    assert_eq!(
        csv::to_canonical_string(&f).lines().nth(1).unwrap(),
        "frequency_hz,re,im"
    );
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("c.csv");
    csv::write_canonical(&p, &f).unwrap();
    assert_eq!(
        io::load(&p, None, &LoadOptions::default())
            .unwrap()
            .values(),
        f.values()
    );
}

#[test]
fn latin1_bytes_in_preamble() {
    let mut b: Vec<u8> = b"Sensor: B\xfcel\nf,re [m/(N s)],im [m/(N s)]\n".to_vec();
    b.extend(rows(|f, y| format!("{f:?},{:e},{:e}", y.re, y.im)).bytes());
    let f = csv::parse(&b, Path::new("t.csv"), &LoadOptions::default()).unwrap();
    assert_eq!(f.metadata().labels["Sensor"], "Büel");
}

// ---- bad input -----------------------------------------------------------------

#[test]
fn empty_and_comment_only() {
    assert!(err("").contains("empty file"));
    assert!(err("# only\n\n% comments\n").contains("no data rows"));
    assert!(err("f,re,im\n").contains("no numeric data"));
    // the dispatcher
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("e.csv");
    std::fs::write(&p, "\n\n").unwrap();
    let e = io::load_all(&p, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("e.csv:1: empty file"), "{e}");
}

#[test]
fn missing_and_ambiguous_columns() {
    let body = "1,2,3\n2,3,4\n";
    let e = err(&format!("f,re,x\n{body}"));
    assert!(
        e.contains("t.csv:1:") && e.contains("missing column") && e.contains("imaginary"),
        "{e}"
    );
    let e = err(&format!("a,re,im\n{body}"));
    assert!(e.contains("no frequency column"), "{e}");
    let e = err(&format!("f,re,re\n{body}"));
    assert!(e.contains("ambiguous"), "{e}");
    let e = err(&format!("f,freq,re\n{body}"));
    assert!(e.contains("ambiguous") && e.contains("frequency"), "{e}");
    let e = err("f,re,im,mag\n1,2,3,4\n2,3,4,5\n");
    assert!(
        e.contains("ambiguous") && e.contains("representation"),
        "{e}"
    );
    let e = err(&format!("f,mag,x\n{body}"));
    assert!(e.contains("no phase"), "{e}");
    let e = err(&format!("f,x,y\n{body}"));
    assert!(e.contains("missing columns"), "{e}");
    let e = err("f,re,im,coh\n1,2,3\n");
    assert!(
        e.contains("header has 4 columns") && e.contains("data (line 2) has 3"),
        "{e}"
    );
    let e = err("1,2,3,4\n2,3,4,5\n");
    assert!(e.contains("no header row and 4"), "{e}");
    let e = err("f,re,im\n1,2,3\n2,3\n");
    assert!(
        e.contains("t.csv:3:") && e.contains("2 fields, expected 3"),
        "{e}"
    );
    let e = err("f,re,im\n1,2,3\n2,x,4\n");
    assert!(
        e.contains("t.csv:3:") && e.contains("column 2") && e.contains("not a number"),
        "{e}"
    );
    let e = err("f,re,im\n1,2,3\n2,,4\n");
    assert!(e.contains("t.csv:3:") && e.contains("empty field"), "{e}");
    let e = err("(1+2j)\n(2+3j)\n");
    assert!(e.contains("no frequency column"), "{e}");
}

#[test]
fn nan_inf_and_bad_frequencies() {
    for (bad, what) in [
        ("NaN", "NaN"),
        ("inf", "NaN or infinite"),
        ("-Infinity", "NaN or infinite"),
    ] {
        let e = err(&format!("f,re,im\n1,2,3\n2,{bad},4\n"));
        assert!(e.contains("t.csv:3:") && e.contains(what), "{e}");
    }
    let e = err("f,re,im\n1,2,3\nnan,2,3\n");
    assert!(e.contains("t.csv:3:") && e.contains("NaN"), "{e}");
    let e = err("f,c\n1,(nan+1j)\n2,(1+1j)\n");
    assert!(e.contains("t.csv:2:") && e.contains("NaN"), "{e}");
    let e = err("f,re,im\n1,2,3\n2,3,4\n2,3,4\n");
    assert!(
        e.contains("t.csv:4:") && e.contains("duplicate") && e.contains("strictly increasing"),
        "{e}"
    );
    let e = err("f,re,im\n1,2,3\n3,3,4\n2,3,4\n");
    assert!(e.contains("t.csv:4:") && e.contains("below"), "{e}");
    let e = err("f,re,im\n-1,2,3\n");
    assert!(e.contains("negative"), "{e}");
}

#[test]
fn unknown_units() {
    let e = err("f,re [furlong/N],im [furlong/N]\n1,2,3\n");
    assert!(
        e.contains("t.csv:1:") && e.contains("unknown unit `furlong/N`"),
        "{e}"
    );
    let e = err("f [rpm],re,im\n1,2,3\n");
    assert!(e.contains("unknown unit `rpm`"), "{e}");
    let e = err("unit: m/s\nf,re,im\n1,2,3\n");
    assert!(
        e.contains("t.csv:1:") && e.contains("not a receptance"),
        "{e}"
    );
    let e = err("f,mag,phase [grads]\n1,2,3\n");
    assert!(e.contains("unknown unit"), "{e}");
    let e = parse_opt("1 2 3\n", None, Some("bananas/N"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown unit `bananas/N`"), "{e}");
    let e = parse_opt("1 2 3\n", Some(Quantity::Receptance), Some("g/N"))
        .unwrap_err()
        .to_string();
    // the library names its options (the command line names the flags)
    assert!(e.contains("unit: `g/N`") && e.contains("quantity"), "{e}");
}

#[test]
fn units_in_a_row_under_the_names() {
    let t = format!(
        "Channel: 3\nFrequency,Real,Imag\nHz,g/N,g/N\n{}",
        rows(|f, y| {
            let a = y * Complex64::new(0.0, 2.0 * PI * f) / 9.80665;
            format!("{f:?},{:e},{:e}", a.re, a.im)
        })
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Accelerance, 1e-14);
    assert_eq!(f.metadata().labels["Channel"], "3");
    assert!(f.metadata().labels["header"].starts_with("line 2:"));
    let t = format!(
        "f;mag;phase\n[Hz];[mm/N];[deg]\n{}",
        rows(|f, y| {
            let h = y / Complex64::new(0.0, 2.0 * PI * f) * 1e3;
            format!("{f:?};{:.15e};{:.15e}", h.norm(), h.arg().to_degrees()).replace('.', ",")
        })
    );
    check(&parse(&t).unwrap(), Quantity::Receptance, 1e-13);
}

#[test]
fn coherence_out_of_range_is_flagged_and_format_comes_from_content() {
    let f = parse("f,re,im,coherence\n1,2,3,0.5\n2,3,4,1.7\n").unwrap();
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.contains("line 3: coherence 1.7 is outside [0, 1]")),
        "{:?}",
        f.metadata().warnings
    );
    // a CSV named .uff is read as CSV; a UFF named .csv is read as UFF
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("really_csv.uff");
    std::fs::write(&p, "f,re,im\n1,2,3\n").unwrap();
    assert_eq!(io::detect(&p, &std::fs::read(&p).unwrap()), io::Format::Csv);
    assert_eq!(
        io::load(&p, None, &LoadOptions::default())
            .unwrap()
            .metadata()
            .format,
        "csv"
    );
    let q = dir.path().join("really_uff.csv");
    let uff = std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/sdof_mobility_ascii.uff"),
    )
    .unwrap();
    std::fs::write(&q, &uff).unwrap();
    assert_eq!(io::detect(&q, &uff), io::Format::Uff);
    assert_eq!(
        io::load(&q, None, &LoadOptions::default())
            .unwrap()
            .metadata()
            .format,
        "uff58"
    );
}

// ---- review s2: quantity names, final newline, grammar ------------------------

#[test]
fn unknown_quantity_is_an_error_naming_the_line() {
    let rows = "frequency_hz,re,im\n1,2,3\n2,2,3\n";
    // with a unit, as an unknown unit is
    let e = err(&format!("# quantity=banana unit=m/(N s)\n{rows}"));
    assert!(e.starts_with("t.csv:1: unknown quantity `banana`"), "{e}");
    assert!(e.contains("mobility") && e.contains("accelerance"), "{e}");
    // without a unit: the error, not the warning "no quantity or unit in the header"
    let e = err(&format!("# a comment\n# quantity=banana\n{rows}"));
    assert!(e.starts_with("t.csv:2: unknown quantity `banana`"), "{e}");
    // a `key: value` preamble line with nothing else to say what the values are
    let e = err(&format!("Quantity: banana\n{rows}"));
    assert!(e.starts_with("t.csv:1: unknown quantity `banana`"), "{e}");
    // ... but vendor metadata such as `Quantity: FRF` beside a unit is only a warning:
    // the unit says what the values are
    let f = parse("Quantity: FRF\nfrequency [Hz],re [(m/s^2)/N],im [(m/s^2)/N]\n1,2,3\n2,2,3\n")
        .unwrap();
    assert_eq!(f.quantity(), Quantity::Accelerance);
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.contains("line 1: quantity `FRF` names no known quantity; ignored")),
        "{:?}",
        f.metadata().warnings
    );
    // names and synonyms tyrefit knows are accepted
    for (said, q) in [
        ("mobility", Quantity::Mobility),
        ("Velocity", Quantity::Mobility),
        ("admittance", Quantity::Mobility),
        ("driving-point mobility", Quantity::Mobility),
        ("accelerance", Quantity::Accelerance),
        ("inertance", Quantity::Accelerance),
        ("acceleration", Quantity::Accelerance),
        ("receptance", Quantity::Receptance),
        ("compliance", Quantity::Receptance),
        ("displacement", Quantity::Receptance),
    ] {
        let f =
            parse(&format!("# quantity={said}\n{rows}")).unwrap_or_else(|e| panic!("{said}: {e}"));
        assert_eq!(f.quantity(), q, "{said}");
        assert!(
            f.metadata()
                .warnings
                .iter()
                .any(|w| w.contains("no unit given")),
            "{said}: {:?}",
            f.metadata().warnings
        );
    }
}

#[test]
fn quantity_unit_mismatch_warning_quotes_the_file() {
    let rows = "frequency_hz,re,im\n1,2,3\n2,2,3\n";
    let f = parse(&format!("# quantity=velocity unit=g/N\n{rows}")).unwrap();
    assert_eq!(f.quantity(), Quantity::Accelerance);
    let w = f
        .metadata()
        .warnings
        .iter()
        .find(|w| w.contains("the unit wins"))
        .expect("mismatch warning");
    assert!(
        w.contains("`velocity` (mobility)") && w.contains("`g/N` is an accelerance unit"),
        "{w}"
    );
    let f = parse(&format!("# quantity=mobility unit=m/N\n{rows}")).unwrap();
    let w = f
        .metadata()
        .warnings
        .iter()
        .find(|w| w.contains("the unit wins"))
        .expect("mismatch warning");
    assert!(
        w.contains("quantity `mobility` but its unit `m/N` is a receptance unit"),
        "{w}"
    );
}

#[test]
fn unit_quantity_conflict_uses_the_right_article() {
    let text = "frequency_hz,re,im\n1,2,3\n";
    let e = parse_opt(text, Some(Quantity::Mobility), Some("g/N"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`g/N` is an accelerance unit"), "{e}");
    let e = parse_opt(text, Some(Quantity::Mobility), Some("mm/N"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`mm/N` is a receptance unit"), "{e}");
}

#[test]
fn missing_final_newline_is_a_warning() {
    let cut = "# quantity=mobility unit=m/(N s)\nfrequency_hz,re,im\n1,2,3\n2,2.1,-2.373239415";
    let f = parse(cut).expect("not an error");
    assert_eq!(f.len(), 2);
    assert!(
        f.metadata()
            .warnings
            .contains(&"last line 4 has no line ending: the file may be truncated".to_string()),
        "{:?}",
        f.metadata().warnings
    );
    for whole in [
        format!("{cut}\n"),
        cut.replace('\n', "\r\n") + "\r\n",
        format!("{cut}\n\n"),
    ] {
        let f = parse(&whole).unwrap();
        assert!(
            !f.metadata()
                .warnings
                .iter()
                .any(|w| w.contains("line ending")),
            "{:?}",
            f.metadata().warnings
        );
    }
}

/// Review 4.2: the grid of a single complex column. A value with a frequency unit
/// is read (`20Hz`, `0.5 Hz`, `1kHz`); a value that is not a number in Hz, and a
/// start below 0 or a step that is not above 0, is an error naming the file, the
/// line and the text (never a grid silently starting at 0 Hz).
#[test]
fn single_complex_column_grid_values_are_checked() {
    let body = "(1+2j)\n(2+3j)\n(3+1j)\n";
    let grid = |pre: &str| {
        let f = parse(&format!("{pre}\n{body}")).unwrap();
        (
            f.frequency_hz()[0],
            f.frequency_hz()[1] - f.frequency_hz()[0],
        )
    };
    assert_eq!(grid("# f0=20 df=0.5"), (20.0, 0.5));
    assert_eq!(grid("# f0=20Hz df=0.5"), (20.0, 0.5));
    assert_eq!(grid("# f0=20 df=0.5Hz"), (20.0, 0.5));
    assert_eq!(grid("# f0=20 Hz df=0.5 hz"), (20.0, 0.5));
    assert_eq!(grid("# f0=1kHz df=2"), (1000.0, 2.0));
    assert_eq!(grid("# df=2"), (0.0, 2.0));
    assert_eq!(grid("f0_hz: 30\ndf_hz: 1.5"), (30.0, 1.5));
    for (pre, want) in [
        (
            "# f0=abc df=1",
            "t.csv:1: f0 = `abc` is not a number in Hz (write e.g. f0=0)",
        ),
        (
            "# f0=20 Hertz df=1",
            "t.csv:1: f0 = `20 Hertz` is not a number in Hz (a unit after the number that tyrefit does not know",
        ),
        (
            "# f0=20,5 df=1",
            "t.csv:1: f0 = `20,5` is not a number in Hz (write f0=20.5 with a decimal point)",
        ),
        (
            "# comment\n# f0=20 df=x",
            "t.csv:2: df = `x` is not a number in Hz (write e.g. df=1)",
        ),
        (
            "# f0=20 df=0",
            "t.csv:1: df = `0`: the frequency step must be greater than 0 Hz",
        ),
        (
            "# f0=20 df=-1Hz",
            "t.csv:1: df = `-1Hz`: the frequency step must be greater than 0 Hz",
        ),
        (
            "# f0=-5 df=1",
            "t.csv:1: f0 = `-5`: the start frequency must not be negative",
        ),
        (
            "# f0=inf df=1",
            "t.csv:1: f0 = `inf` is not a finite number of Hz",
        ),
        ("# df=NaN", "t.csv:1: df = `NaN` is not a finite number of Hz"),
        ("# f0=20", "t.csv:1: a single column of complex values and no frequency column: `f0` gives the start but no step"),
        ("", "t.csv:2: a single column of complex values and no frequency column: add a frequency column, or `# f0=0 df=1`"),
    ] {
        let e = err(&format!("{pre}\n{body}"));
        assert!(e.starts_with(want), "{pre:?}: {e}");
    }
    // A vendor preamble's `fmin` that is not a number does not matter when the
    // file has a frequency column.
    let t = format!(
        "fmin: twenty\nf,re,im\n{}",
        rows(|f, y| format!("{f:?},{:e},{:e}", y.re, y.im))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-15);
}

/// Review 4.11: the warning for a headerless single complex column says what
/// is read (one complex column, frequencies from f0/df).
#[test]
fn single_complex_column_warning_says_what_is_read() {
    let f = parse("# f0=20 df=0.5\n(1+2j)\n(2+3j)\n").unwrap();
    let w = &f.metadata().warnings;
    assert!(
        w.iter().any(|w| w.starts_with(
            "headerless 1-column file read as one column of complex mobility values in m/(N s), frequencies from f0/df"
        )),
        "{w:?}"
    );
    assert!(
        !w.iter().any(|w| w.contains("frequency, complex value")),
        "{w:?}"
    );
}

/// Review 4.14: fields in double quotes (Excel, pandas `QUOTE_ALL`) are read, in
/// the header and the data, also with a delimiter inside the quotes; a
/// preamble line's quotes are not part of its label.
#[test]
fn quoted_fields_are_read() {
    let t = format!(
        "\"f\",\"re\",\"im\"\n{}",
        rows(|f, y| format!("\"{f:?}\",\"{:e}\",\"{:e}\"", y.re, y.im))
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Mobility, 1e-15);
    assert_eq!(f.metadata().labels["columns"], "re/im");
    // semicolons, decimal comma, a preamble line, units in the quoted names
    let t = format!(
        "\"Title\";\"rig 3, run 1\"\n\"Frequency [Hz]\";\"Re [m/(N s)]\";\"Im [m/(N s)]\"\n{}",
        rows(|f, y| format!("\"{f:?}\";\"{:.15e}\";\"{:.15e}\"", y.re, y.im).replace('.', ","))
    );
    let f = parse(&t).unwrap();
    check(&f, Quantity::Mobility, 1e-14);
    assert_eq!(f.metadata().labels["Title"], "rig 3, run 1");
    assert!(
        f.metadata().warnings.is_empty(),
        "{:?}",
        f.metadata().warnings
    );
    // a comma inside a quoted header name does not split it
    let t = format!(
        "\"frequency, Hz\",\"re\",\"im\"\n{}",
        rows(|f, y| format!("{f:?},{:e},{:e}", y.re, y.im))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-15);
    // whitespace-delimited with quotes
    let t = format!(
        "\"f\" \"re\" \"im\"\n{}",
        rows(|f, y| format!("\"{f:?}\" \"{:e}\" \"{:e}\"", y.re, y.im))
    );
    check(&parse(&t).unwrap(), Quantity::Mobility, 1e-15);
    // a quoted text in a number column still names the line and the value
    let e = err("\"f\",\"re\",\"im\"\n\"10\",\"1\",\"2\"\n\"11\",\"x\",\"2\"\n");
    assert!(
        e.starts_with("t.csv:3: column 2: `x` is not a number"),
        "{e}"
    );
}

/// Review 4.14: a negative magnitude is read (as a 180° phase turn) with one
/// warning naming the first line.
#[test]
fn negative_magnitude_is_a_warning() {
    let f = parse("f,mag,phase\n10,-1,0\n11,1,0\n").unwrap();
    assert_eq!(f.values()[0], Complex64::new(-1.0, 0.0));
    let w: Vec<&String> = f
        .metadata()
        .warnings
        .iter()
        .filter(|w| w.contains("negative"))
        .collect();
    assert_eq!(
        w,
        ["line 2: magnitude -1 is negative; read as |Y| = 1 with the phase turned by 180°"]
    );
    let f = parse("f,mag [m/N],phase\n10,1,0\n11,-2,0\n12,-3,0\n").unwrap();
    let w: Vec<&String> = f
        .metadata()
        .warnings
        .iter()
        .filter(|w| w.contains("negative"))
        .collect();
    assert_eq!(
        w,
        ["2 lines have a negative magnitude (first: line 3, -2); each is read as |H| = −magnitude with the phase turned by 180°"]
    );
    let f = parse("f,mag,phase\n10,1,0\n11,0,0\n").unwrap();
    assert!(!f.metadata().warnings.iter().any(|w| w.contains("negative")));
}

/// Review 4.5: lines with |Y| = 0 (a dropout) are a warning naming the file,
/// how many there are and the first one's file line and frequency, for every
/// representation; the lines are kept.
#[test]
fn zero_value_lines_are_a_warning() {
    let mut lines: Vec<String> = freqs()
        .iter()
        .map(|&f| {
            let y = sdof(f);
            format!("{f:?},{:e},{:e}", y.re, y.im)
        })
        .collect();
    let f = parse(&format!("f,re,im\n{}\n", lines.join("\n"))).unwrap();
    assert!(!f.metadata().warnings.iter().any(|w| w.contains("= 0")));
    lines[5] = format!("{:?},0,0", freqs()[5]);
    lines[9] = format!("{:?},0.0,-0.0", freqs()[9]);
    lines[30] = format!("{:?},0,0", freqs()[30]);
    let f = parse(&format!("# a comment\nf,re,im\n{}\n", lines.join("\n"))).unwrap();
    let w: Vec<&String> = f
        .metadata()
        .warnings
        .iter()
        .filter(|w| w.contains("= 0"))
        .collect();
    assert_eq!(
        w,
        ["t.csv: 3 lines with |Y| = 0 (first: line 8, 87.5 Hz): they have no level and are skipped by the peak finder and the dB residuals"]
    );
    assert_eq!(f.len(), freqs().len(), "the lines are kept");
    // one line, in an accelerance level/phase file (the level underflows) and a complex column
    let f = parse("f,level [dB re 1 (m/s^2)/N],phase\n10,-20,0\n11,-9999,0\n12,-20,0\n").unwrap();
    assert!(
        f.metadata().warnings.iter().any(|w| w
            == "t.csv: 1 line with |A| = 0 (line 3, 11 Hz): it has no level and is skipped by the peak finder and the dB residuals"),
        "{:?}",
        f.metadata().warnings
    );
    let f = parse("# f0=5 df=1\n(1+1j)\n(0+0j)\n").unwrap();
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.starts_with("t.csv: 1 line with |Y| = 0 (line 3, 6 Hz)")),
        "{:?}",
        f.metadata().warnings
    );
}
