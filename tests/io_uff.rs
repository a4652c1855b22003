//! UFF58 / 58b reader and writer: every variant in tests/data, synthetic
//! variants (endianness, precision, uneven abscissa, Fortran number forms),
//! agreement with the analytic SDOF mobility, ASCII vs binary, bad input.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use num_complex::Complex64;
use tyrefit::io::{self, uff, LoadOptions};
use tyrefit::{Error, Frf, Quantity};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn opts() -> LoadOptions {
    LoadOptions::default()
}

/// SDOF driving-point mobility `Y = iω/(k − ω²m + iωc)`, m = 10 kg, k = 1e6 N/m, c = 50 N s/m.
fn sdof(f: f64) -> Complex64 {
    let w = 2.0 * PI * f;
    let iw = Complex64::new(0.0, w);
    iw / (Complex64::new(1e6 - w * w * 10.0, 0.0) + iw * 50.0)
}

fn max_rel_err(a: &[Complex64], b: &[Complex64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm() / y.norm())
        .fold(0.0, f64::max)
}

#[test]
fn sdof_ascii_and_binary_match_analytic_mobility() {
    for (name, tol, fmt) in [
        ("sdof_mobility_ascii.uff", 1e-11, "uff58"),
        ("sdof_mobility_58b.uff", 1e-14, "uff58b"),
    ] {
        let frf = io::load(&data(name), None, &opts()).unwrap();
        assert_eq!(frf.quantity(), Quantity::Mobility);
        assert_eq!(frf.metadata().format, fmt);
        assert_eq!(frf.len(), 1981);
        assert_eq!(frf.frequency_hz()[0], 20.0);
        assert_eq!(frf.frequency_hz()[1980], 2000.0);
        for (i, f) in frf.frequency_hz().iter().enumerate() {
            assert_eq!(*f, 20.0 + i as f64);
        }
        let exact: Vec<Complex64> = frf.frequency_hz().iter().map(|&f| sdof(f)).collect();
        let e = max_rel_err(frf.values(), &exact);
        assert!(e < tol, "{name}: max relative error {e:e}");
        assert_eq!(frf.metadata().response_node, Some(1));
        assert_eq!(frf.metadata().response_direction, Some(3));
        assert_eq!(frf.metadata().reference_node, Some(1));
        assert_eq!(frf.metadata().reference_direction, Some(3));
        assert_eq!(frf.metadata().dataset_index, Some(0));
        assert_eq!(
            frf.metadata().labels["id1"],
            "SDOF mobility m=10kg k=1e6N/m c=50Ns/m"
        );
        assert_eq!(frf.metadata().original_unit.as_deref(), Some("m/s/N"));
    }
    // the 58b file's n_bytes is wrong (15 848 for 31 696): read by the point count, with a warning
    let b = io::load(&data("sdof_mobility_58b.uff"), None, &opts()).unwrap();
    assert!(b.metadata().warnings.iter().any(|w| w.contains("15848")));
}

#[test]
fn sdof_ascii_and_binary_agree() {
    let a = io::load(&data("sdof_mobility_ascii.uff"), None, &opts()).unwrap();
    let b = io::load(&data("sdof_mobility_58b.uff"), None, &opts()).unwrap();
    assert_eq!(a.frequency_hz(), b.frequency_hz());
    assert!(max_rel_err(a.values(), b.values()) < 1e-11);
}

#[test]
fn mic_time_signal_ascii_and_binary_agree() {
    let a = io::load_all(&data("pyuff_Sample_UFF58_ascii.uff"), &opts()).unwrap();
    let b = io::load_all(&data("pyuff_Sample_UFF58b_bin.uff"), &opts()).unwrap();
    assert_eq!((a.len(), b.len()), (1, 1));
    let (a, b) = (&a[0], &b[0]);
    assert_eq!(a.len(), 79292);
    assert_eq!(b.len(), 79292);
    assert_eq!(a.metadata().format, "uff58");
    assert_eq!(b.metadata().format, "uff58b");
    assert!(!io::is_frf(a) && !io::is_frf(b));
    assert_eq!(a.metadata().labels["kind"], "time response");
    assert_eq!(a.metadata().labels["function_type"], "1");
    assert_eq!(a.frequency_hz(), b.frequency_hz());
    assert!((a.frequency_hz()[1] - 1.52588e-5).abs() < 1e-20);
    // E13.5 keeps 6 significant digits; float32 keeps ~7
    let scale = a.values().iter().map(|v| v.norm()).fold(0.0, f64::max);
    for (x, y) in a.values().iter().zip(b.values()) {
        assert!(
            (x - y).norm() <= 5e-6 * x.norm() + 1e-7 * scale,
            "{x} vs {y}"
        );
    }
    assert!((a.values()[0].re - -1.47553e-2).abs() < 1e-12);
    // sound pressure is not an FRF quantity: values kept as written, load refuses it
    let err = io::load(&data("pyuff_Sample_UFF58_ascii.uff"), None, &opts()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("no FRF dataset") && msg.contains("time response"),
        "{msg}"
    );
    let err = io::load(&data("pyuff_Sample_UFF58_ascii.uff"), Some(0), &opts()).unwrap_err();
    assert!(err
        .to_string()
        .contains("not a frequency response function"));
}

#[test]
fn measured_frfs_three_datasets() {
    let all = io::load_all(&data("pyuff_hist_measurement_uff58_frf.uff"), &opts()).unwrap();
    assert_eq!(all.len(), 3);
    for (i, f) in all.iter().enumerate() {
        assert!(io::is_frf(f));
        assert_eq!(f.quantity(), Quantity::Accelerance);
        assert_eq!(f.len(), 1001);
        assert_eq!(f.frequency_hz()[0], 0.0);
        assert_eq!(f.frequency_hz()[1000], 1000.0);
        assert_eq!(f.metadata().dataset_index, Some(i));
        assert_eq!(f.metadata().response_node, Some(1));
        assert_eq!(f.metadata().response_direction, Some(1));
        assert_eq!(f.metadata().reference_node, Some(i as i64 + 1));
        assert_eq!(f.metadata().labels["axis_codes"], "18/12/13");
        assert!(f.metadata().warnings.iter().any(|w| w.contains("SI")));
    }
    assert!(
        (all[0].values()[1] - Complex64::new(-1.75151154918e-1, -1.20423720701e-1)).norm() < 1e-15
    );
    let d2 = io::load(
        &data("pyuff_hist_measurement_uff58_frf.uff"),
        Some(2),
        &opts(),
    )
    .unwrap();
    assert_eq!(d2.metadata().reference_node, Some(3));
    // out of range
    let e = io::load(
        &data("pyuff_hist_measurement_uff58_frf.uff"),
        Some(3),
        &opts(),
    )
    .unwrap_err();
    let m = e.to_string();
    assert!(
        m.contains("dataset 3 out of range") && m.contains("3 datasets"),
        "{m}"
    );
}

#[test]
fn numpy_text_matches_uff_of_the_same_frf() {
    let bytes = std::fs::read(data("pyuff_meas_point_1.txt")).unwrap();
    let o = LoadOptions {
        quantity: Some(Quantity::Accelerance),
        unit: None,
    };
    let txt = io::csv::parse_with_grid(
        &bytes,
        &data("pyuff_meas_point_1.txt"),
        &o,
        Some((0.0, 1.0)),
    )
    .unwrap();
    let uff = io::load(
        &data("pyuff_hist_measurement_uff58_frf.uff"),
        Some(0),
        &opts(),
    )
    .unwrap();
    assert_eq!(txt.len(), 1001);
    assert_eq!(txt.frequency_hz(), uff.frequency_hz());
    assert_eq!(txt.quantity(), uff.quantity());
    let scale = uff.values().iter().map(|v| v.norm()).fold(0.0, f64::max);
    // pyuff wrote the DC line of the UFF as 0 + 0i; every other line agrees
    assert_eq!(uff.values()[0], Complex64::new(0.0, 0.0));
    for (a, b) in txt.values().iter().zip(uff.values()).skip(1) {
        // 12 significant digits in the UFF
        assert!(
            (a - b).norm() <= 1e-11 * a.norm() + 1e-13 * scale,
            "{a} vs {b}"
        );
    }
    // without a grid, the single complex column is refused with a clear message
    let e = io::load(&data("pyuff_meas_point_1.txt"), None, &opts()).unwrap_err();
    assert!(e.to_string().contains("no frequency column"), "{e}");
}

#[test]
fn latin1_label_and_complex_single() {
    let f = io::load(&data("pyuff_non_ascii_header.uff"), None, &opts()).unwrap();
    assert_eq!(f.quantity(), Quantity::Accelerance);
    assert_eq!(f.metadata().original_unit.as_deref(), Some("(1/N)*(m/s²)"));
    assert_eq!(f.metadata().labels["ordinate_type"], "complex single");
    assert_eq!(f.len(), 6);
    assert!((f.frequency_hz()[1] - 0.195313).abs() < 1e-15);
    assert!((f.frequency_hz()[5] - 5.0 * 0.195313).abs() < 1e-12);
    assert!((f.values()[0] - Complex64::new(0.407994, 0.0)).norm() < 1e-15);
    assert!((f.values()[5] - Complex64::new(3.75037, 2.93363)).norm() < 1e-12);
    assert_eq!(f.metadata().labels["id5"], "H1 : #  2 / #  1");
}

#[test]
fn psd_uneven_is_read_but_not_an_frf() {
    let all = io::load_all(&data("pyuff_sample_dataset58_psd.uff"), &opts()).unwrap();
    assert_eq!(all.len(), 1);
    let p = &all[0];
    assert!(!io::is_frf(p));
    assert_eq!(p.metadata().labels["kind"], "power spectral density");
    assert_eq!(p.metadata().labels["abscissa_spacing"], "uneven");
    assert_eq!(p.len(), 3201);
    assert_eq!(p.frequency_hz()[1], 1.0);
    assert_eq!(p.frequency_hz()[3200], 3200.0);
    assert!((p.values()[1].re - 1.255863e-6).abs() < 1e-18);
    assert_eq!(p.metadata().original_unit.as_deref(), Some("g²/Hz"));
    let e = io::load(&data("pyuff_sample_dataset58_psd.uff"), Some(0), &opts()).unwrap_err();
    assert!(e.to_string().contains("power spectral density"), "{e}");
}

#[test]
fn binary_real_double_acceleration_in_g() {
    let all = io::load_all(&data("pyuff_binary8byte.uff"), &opts()).unwrap();
    let s = &all[0];
    assert_eq!(s.metadata().format, "uff58b");
    assert_eq!(s.len(), 250);
    assert_eq!(s.quantity(), Quantity::Accelerance);
    assert!(!io::is_frf(s));
    // the raw float64 samples, read independently: 13 ASCII lines, then 250 × 8 bytes LE
    let bytes = std::fs::read(data("pyuff_binary8byte.uff")).unwrap();
    let mut start = 0;
    for _ in 0..13 {
        start += bytes[start..].iter().position(|&b| b == b'\n').unwrap() + 1;
    }
    for (k, v) in s.values().iter().enumerate() {
        let raw = f64::from_le_bytes(bytes[start + 8 * k..start + 8 * k + 8].try_into().unwrap());
        assert_eq!(v.re, raw * 9.80665, "g converted to m/s² exactly");
        assert_eq!(v.im, 0.0);
    }
    // ... and they are a 5 Hz sine of 1 g (stored to about 5 digits)
    for (t, v) in s.frequency_hz().iter().zip(s.values()) {
        let expect = 9.80665 * (2.0 * PI * 5.0 * t).sin();
        assert!(
            (v.re - expect).abs() < 1e-4 * 9.80665,
            "t={t}: {} vs {expect}",
            v.re
        );
    }
}

#[test]
fn short_last_line_and_three_digit_exponents() {
    let all = io::load_all(
        &data("pyuff_time-history-not-all-columns-filled.uff"),
        &opts(),
    )
    .unwrap();
    let s = &all[0];
    assert_eq!(s.len(), 13);
    assert_eq!(s.values()[12].re, -5.84096);
    assert!((s.frequency_hz()[12] - 12.0 * 5e-5).abs() < 1e-18);
    assert_eq!(s.metadata().labels["id1"], "1x : m/s²");
    assert_eq!(s.quantity(), Quantity::Accelerance);
}

#[test]
fn truncated_record_is_rejected() {
    let e = io::load_all(&data("pyuff_dataset_milestone_in_header.uff"), &opts()).unwrap_err();
    let m = e.to_string();
    assert!(matches!(e, Error::Parse { .. }));
    assert!(
        m.contains("pyuff_dataset_milestone_in_header.uff:1:"),
        "{m}"
    );
    assert!(m.contains("truncated") && m.contains("2508876"), "{m}");
    assert!(!m.contains('\n'));
}

// ---- synthetic variants ------------------------------------------------------

struct Ds {
    function_type: i64,
    ord_type: i64,
    even: bool,
    x: Vec<f64>,
    y: Vec<Complex64>,
    codes: (i64, i64, i64),
    units: (&'static str, &'static str, &'static str),
}

fn header(d: &Ds, first: &str) -> String {
    let mut s = String::new();
    s.push_str("    -1\n");
    s.push_str(first);
    s.push('\n');
    for id in ["synthetic", "NONE", "NONE", "NONE", "NONE"] {
        s.push_str(&format!("{id:<80}\n"));
    }
    s.push_str(&format!(
        "{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}\n",
        d.function_type, 0, 0, 0, "pt", 7, 3, "pt", 7, 3
    ));
    let (x0, dx) = if d.even {
        (d.x[0], d.x[1] - d.x[0])
    } else {
        (0.0, 0.0)
    };
    s.push_str(&format!(
        "{:>10}{:>10}{:>10}{:>13.5e}{:>13.5e}{:>13.5e}\n",
        d.ord_type,
        d.x.len(),
        i32::from(d.even),
        x0,
        dx,
        0.0
    ));
    for (c, u) in [
        (18, d.units.0),
        (d.codes.1, d.units.1),
        (d.codes.2, d.units.2),
        (0, "NONE"),
    ] {
        let c = if c == 18 { d.codes.0 } else { c };
        s.push_str(&format!(
            "{c:>10}{:>5}{:>5}{:>5} {:<20} {u:<20}\n",
            0, 0, 0, "label"
        ));
    }
    s
}

fn flat(d: &Ds) -> Vec<f64> {
    let complex = matches!(d.ord_type, 5 | 6);
    let mut v = Vec::new();
    for (x, y) in d.x.iter().zip(&d.y) {
        if !d.even {
            v.push(*x);
        }
        v.push(y.re);
        if complex {
            v.push(y.im);
        }
    }
    v
}

fn ascii(d: &Ds, fmt: impl Fn(f64) -> String, per_line: usize) -> String {
    let mut s = header(d, "    58");
    for (k, v) in flat(d).iter().enumerate() {
        s.push_str(&fmt(*v));
        if (k + 1) % per_line == 0 {
            s.push('\n');
        }
    }
    s.push_str("\n    -1\n");
    s
}

fn binary(d: &Ds, big_endian: bool, n_bytes_override: Option<usize>, padding: usize) -> Vec<u8> {
    let single = matches!(d.ord_type, 2 | 5);
    let vals = flat(d);
    let mut bin = Vec::new();
    for v in &vals {
        if single {
            let b = if big_endian {
                (*v as f32).to_be_bytes()
            } else {
                (*v as f32).to_le_bytes()
            };
            bin.extend_from_slice(&b);
        } else {
            let b = if big_endian {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            bin.extend_from_slice(&b);
        }
    }
    let nb = n_bytes_override.unwrap_or(bin.len());
    let first = format!(
        "{:>6}{:>6}{:>6}{:>12}{:>12}{:>6}{:>6}{:>12}{:>12}",
        "58b",
        if big_endian { 2 } else { 1 },
        2,
        11,
        nb,
        0,
        0,
        0,
        0
    );
    let mut out = header(d, &first).into_bytes();
    out.extend_from_slice(&bin);
    out.extend(std::iter::repeat_n(0u8, padding));
    out.extend_from_slice(b"    -1\n");
    out
}

fn sdof_ds(ord_type: i64, even: bool) -> Ds {
    let x: Vec<f64> = if even {
        (0..50).map(|i| 100.0 + 2.0 * i as f64).collect()
    } else {
        (0..50)
            .map(|i| 100.0 + 2.0 * i as f64 + 0.25 * ((i * 7) % 3) as f64)
            .collect()
    };
    let y = x.iter().map(|&f| sdof(f)).collect();
    Ds {
        function_type: 4,
        ord_type,
        even,
        x,
        y,
        codes: (18, 11, 13),
        units: ("Hz", "m/s", "N"),
    }
}

fn parse(bytes: &[u8]) -> tyrefit::Result<Vec<Frf>> {
    uff::parse(bytes, Path::new("synthetic.uff"), &opts())
}

fn check_sdof(f: &Frf, d: &Ds, tol: f64) {
    assert!(io::is_frf(f));
    assert_eq!(f.quantity(), Quantity::Mobility);
    assert_eq!(f.len(), d.x.len());
    for (a, b) in f.frequency_hz().iter().zip(&d.x) {
        assert!((a - b).abs() <= 1e-5 * b, "{a} vs {b}");
    }
    let exact: Vec<Complex64> = f.frequency_hz().iter().map(|&x| sdof(x)).collect();
    let e = max_rel_err(f.values(), &exact);
    assert!(e < tol, "error {e:e}");
}

#[test]
fn binary_variants_endianness_precision_spacing() {
    for big in [false, true] {
        for ord in [5, 6] {
            for even in [true, false] {
                let d = sdof_ds(ord, even);
                let b = binary(&d, big, None, 0);
                let f = &parse(&b).unwrap()[0];
                check_sdof(f, &d, if ord == 5 { 1e-6 } else { 1e-13 });
                assert_eq!(f.metadata().format, "uff58b");
                assert_eq!(
                    f.metadata().labels["binary"],
                    format!(
                        "{}, {}",
                        if big { "big-endian" } else { "little-endian" },
                        if ord == 5 { "float32" } else { "float64" }
                    )
                );
                if !even {
                    assert_eq!(f.frequency_hz(), d.x);
                }
            }
        }
    }
    // real ordinates (types 2, 4)
    for ord in [2, 4] {
        let mut d = sdof_ds(ord, true);
        for v in &mut d.y {
            v.im = 0.0;
        }
        let f = &parse(&binary(&d, false, None, 0)).unwrap()[0];
        for (a, b) in f.values().iter().zip(&d.y) {
            assert!((a - b).norm() <= 1e-6 * b.norm());
            assert_eq!(a.im, 0.0);
        }
    }
}

#[test]
fn binary_wrong_n_bytes_and_padding_trust_point_count() {
    let d = sdof_ds(6, true);
    let b = binary(&d, false, Some(123), 16);
    let all = parse(&b).unwrap();
    check_sdof(&all[0], &d, 1e-13);
    let w = &all[0].metadata().warnings;
    assert!(w.iter().any(|w| w.contains("123")), "{w:?}");
    assert!(w.iter().any(|w| w.contains("padding")), "{w:?}");
    // two binary datasets back to back
    let mut two = binary(&d, false, None, 0);
    two.extend(binary(&sdof_ds(5, false), true, None, 0));
    let all = parse(&two).unwrap();
    assert_eq!(all.len(), 2);
    assert_eq!(all[1].metadata().dataset_index, Some(1));
    // truncated binary
    let cut = &b[..b.len() - 500];
    let e = parse(cut).unwrap_err().to_string();
    assert!(
        e.contains("truncated") && e.contains("synthetic.uff"),
        "{e}"
    );
}

#[test]
fn ascii_variants_fortran_forms() {
    // standard 4E20.12 complex double, even
    let d = sdof_ds(6, true);
    let std_fmt = |v: f64| {
        let s = format!("{v:.11e}");
        let (m, e) = s.split_once('e').unwrap();
        let e: i32 = e.parse().unwrap();
        format!(
            "{:>20}",
            format!("{m}E{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
        )
    };
    check_sdof(
        &parse(ascii(&d, std_fmt, 4).as_bytes()).unwrap()[0],
        &d,
        1e-11,
    );
    // D exponents, three-digit exponents
    let dfmt = |v: f64| {
        let s = format!("{v:.11e}");
        let (m, e) = s.split_once('e').unwrap();
        let e: i32 = e.parse().unwrap();
        format!(
            "{:>21}",
            format!("{m}D{}{:03}", if e < 0 { '-' } else { '+' }, e.abs())
        )
    };
    check_sdof(&parse(ascii(&d, dfmt, 4).as_bytes()).unwrap()[0], &d, 1e-11);
    // fields that run together (no separating blanks)
    let run = |v: f64| format!("{v:.11e}");
    let text = ascii(
        &d,
        |v| {
            if v < 0.0 {
                run(v)
            } else {
                format!("+{}", run(v))
            }
        },
        4,
    );
    check_sdof(&parse(text.as_bytes()).unwrap()[0], &d, 1e-11);
    // CRLF line ends, blanks around -1, short lines (3 values per line)
    let text = ascii(&d, std_fmt, 3)
        .replace('\n', "\r\n")
        .replace("    -1\r\n", "\r\n  -1  \r\n\r\n");
    check_sdof(&parse(text.as_bytes()).unwrap()[0], &d, 1e-11);
    // uneven complex single, x re im triplets
    let du = sdof_ds(5, false);
    let f = &parse(ascii(&du, |v| format!("{v:>13.5e}"), 6).as_bytes()).unwrap()[0];
    check_sdof(f, &du, 2e-5);
    assert_eq!(f.metadata().labels["abscissa_spacing"], "uneven");
}

#[test]
fn coherence_dataset_is_attached() {
    let d = sdof_ds(6, true);
    let c = Ds {
        function_type: 6,
        ord_type: 4,
        even: true,
        x: d.x.clone(),
        y: d.x
            .iter()
            .map(|&f| Complex64::new(1.0 - f * 1e-4, 0.0))
            .collect(),
        codes: (18, 0, 0),
        units: ("Hz", "NONE", "NONE"),
    };
    let text = ascii(&d, |v| format!("{v:>20.11e}"), 4) + &ascii(&c, |v| format!("{v:>20.11e}"), 4);
    let all = parse(text.as_bytes()).unwrap();
    assert_eq!(all.len(), 2);
    let coh = all[0].coherence().expect("coherence attached");
    assert!((coh[0] - (1.0 - 100.0 * 1e-4)).abs() < 1e-12);
    assert_eq!(all[1].metadata().labels["kind"], "coherence");
}

#[test]
fn quantity_from_codes_labels_and_options() {
    // accelerance in g over N from labels only (codes 1/0)
    let mut d = sdof_ds(6, true);
    d.codes = (18, 1, 0);
    d.units = ("Hz", "g", "N");
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert_eq!(f.quantity(), Quantity::Accelerance);
    assert!((f.values()[0] - sdof(100.0) * 9.80665).norm() < 1e-11 * sdof(100.0).norm() * 9.80665);
    // receptance in mm/N by code 8 and label mm
    d.codes = (18, 8, 13);
    d.units = ("Hz", "mm", "N");
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert_eq!(f.quantity(), Quantity::Receptance);
    assert!((f.values()[0] - sdof(100.0) * 1e-3).norm() < 1e-11 * sdof(100.0).norm() * 1e-3);
    // unknown label, no codes: an error naming the unit
    d.codes = (18, 0, 0);
    d.units = ("Hz", "furlong", "N");
    let e = parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes())
        .unwrap_err()
        .to_string();
    assert!(e.contains("unknown unit") && e.contains("furlong"), "{e}");
    // ... unless --unit says
    let o = LoadOptions {
        quantity: None,
        unit: Some("m/s/N".into()),
    };
    let f = &uff::parse(
        ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes(),
        Path::new("x.uff"),
        &o,
    )
    .unwrap()[0];
    assert_eq!(f.quantity(), Quantity::Mobility);
    // nothing at all: mobility with a warning
    d.units = ("Hz", "NONE", "NONE");
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert_eq!(f.quantity(), Quantity::Mobility);
    assert!(f
        .metadata()
        .warnings
        .iter()
        .any(|w| w.contains("read as mobility")));
}

#[test]
fn bad_records_give_clear_errors() {
    let d = sdof_ds(6, true);
    let good = ascii(&d, |v| format!("{v:>20.11e}"), 4);
    // NaN value
    let bad = good.replacen("  1.", "     NaN", 1);
    let bad = {
        // replace the first data value with NaN, keeping the layout
        let lines: Vec<&str> = good.lines().collect();
        let mut l = lines.clone();
        let nan_line = format!("{:>20}{}", "NaN", &lines[13][20..]);
        l[13] = &nan_line;
        let _ = bad;
        l.join("\n")
    };
    let e = parse(bad.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("NaN") && e.contains("point 1"), "{e}");
    // non-increasing uneven abscissa
    let mut du = sdof_ds(6, false);
    du.x[10] = du.x[9];
    let e = parse(ascii(&du, |v| format!("{v:>20.11e}"), 3).as_bytes())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("strictly increasing") && e.contains("point 11"),
        "{e}"
    );
    // header cut short
    let e = parse(
        good.lines()
            .take(6)
            .collect::<Vec<_>>()
            .join("\n")
            .as_bytes(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("truncated"), "{e}");
    // unsupported ordinate type
    let e = parse(
        good.replacen("         6        50", "         3        50", 1)
            .as_bytes(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("ordinate data type 3"), "{e}");
    // garbage in data
    let e = parse(good.replacen("e-6", "x-6", 1).as_bytes())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not a number") && e.contains("synthetic.uff:14"),
        "{e}"
    );
    // not a UFF at all
    assert!(parse(b"hello\n").is_err());
    assert!(parse(b"").is_err());
    assert!(parse(b"    -1\n").is_err());
}

#[test]
fn writer_round_trips() {
    for name in ["sdof_mobility_58b.uff", "pyuff_non_ascii_header.uff"] {
        let f = io::load(&data(name), None, &opts()).unwrap();
        let text = uff::to_uff58_string(std::slice::from_ref(&f));
        let back = &parse(text.as_bytes()).unwrap()[0];
        assert_eq!(back.quantity(), f.quantity());
        assert_eq!(back.metadata().response_node, f.metadata().response_node);
        assert_eq!(
            back.metadata().reference_direction,
            f.metadata().reference_direction
        );
        assert_eq!(back.metadata().labels["ordinate_type"], "complex double");
        for (a, b) in back.frequency_hz().iter().zip(f.frequency_hz()) {
            assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0), "{a} vs {b}");
        }
        assert!(max_rel_err(back.values(), f.values()) < 1e-11);
        assert!(
            back.metadata().warnings.is_empty(),
            "{:?}",
            back.metadata().warnings
        );
    }
    // an uneven grid is written as x, re, im triplets and comes back exactly to 12 digits
    let x = vec![1.0, 1.5, 2.75, 10.0, 1000.125];
    let y: Vec<Complex64> = x.iter().map(|&f| sdof(f)).collect();
    let f = Frf::new(x.clone(), y, Quantity::Accelerance).unwrap();
    let back = &parse(uff::to_uff58_string(&[f.clone(), f.clone()]).as_bytes()).unwrap();
    assert_eq!(back.len(), 2);
    assert_eq!(back[1].metadata().labels["abscissa_spacing"], "uneven");
    assert_eq!(back[1].frequency_hz(), x);
    assert_eq!(back[1].quantity(), Quantity::Accelerance);
    assert!(max_rel_err(back[1].values(), f.values()) < 1e-11);
    // atomic file write
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("out.uff");
    uff::write_uff58(&p, &[f]).unwrap();
    assert_eq!(io::load_all(&p, &opts()).unwrap().len(), 1);
}

#[test]
fn coherence_round_trips_through_the_writer() {
    for step in [0.5, 0.0] {
        // step 0: an uneven grid
        let x: Vec<f64> = (0..30)
            .map(|i| {
                10.0 + if step > 0.0 {
                    step * i as f64
                } else {
                    (i * i) as f64 * 0.3
                }
            })
            .collect();
        let y = x.iter().map(|&f| sdof(f)).collect();
        let c: Vec<f64> = x.iter().map(|f| 0.9 - f * 1e-3).collect();
        let f = Frf::new(x.clone(), y, Quantity::Mobility)
            .unwrap()
            .with_coherence(c.clone())
            .unwrap();
        let all = parse(uff::to_uff58_string(&[f]).as_bytes()).unwrap();
        assert_eq!(all.len(), 2);
        assert_eq!(all[1].metadata().labels["kind"], "coherence");
        let back = all[0].coherence().expect("coherence attached");
        for (a, b) in back.iter().zip(&c) {
            assert!((a - b).abs() < 1e-12);
        }
        assert_eq!(all[0].frequency_hz().len(), x.len());
    }
}

#[test]
fn even_abscissa_with_non_positive_increment_is_rejected() {
    let d = sdof_ds(6, true);
    let good = ascii(&d, |v| format!("{v:>20.11e}"), 4);
    for bad in ["-2.00000e0", "0.00000e0"] {
        let e = parse(good.replacen("2.00000e0", bad, 1).as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("increment")
                && e.contains("strictly increasing")
                && e.contains("synthetic.uff:"),
            "{e}"
        );
    }
}

// ---- dataset 164 (units) -------------------------------------------------------

/// A dataset 164 as pyuff writes it: `I10,20A1,I10` then `3D25.17` and `D25.17`.
fn ds164(code: i64, description: &str, length: f64, force: f64) -> String {
    format!(
        "    -1\n   164\n{code:>10}{description:<20}{:>10}\n{:>25}{:>25}{:>25}\n{:>25}\n    -1\n",
        2,
        format!("{length:.16e}"),
        format!("{force:.16e}"),
        "1.0000000000000000e+00",
        "2.7315000000000000e+02"
    )
}

/// Relative agreement to the 11 significant digits the synthetic text carries.
fn close(a: f64, b: f64) -> bool {
    (a / b - 1.0).abs() < 1e-10
}

fn mobility_ratio(f: &Frf) -> f64 {
    // values / exact SDOF, the same complex factor at every line
    let r = f.values()[0] / sdof(f.frequency_hz()[0]);
    for (v, x) in f.values().iter().zip(f.frequency_hz()) {
        let q = v / sdof(*x);
        assert!((q - r).norm() < 1e-10 * r.norm(), "{q} vs {r}");
    }
    assert!(r.im.abs() < 1e-12 * r.re.abs());
    r.re
}

#[test]
fn dataset_164_si_is_read_not_skipped() {
    let d = sdof_ds(6, true);
    let text = ds164(1, "SI: Meter (newton)", 1.0, 1.0) + &ascii(&d, |v| format!("{v:>20.11e}"), 4);
    let f = &parse(text.as_bytes()).unwrap()[0];
    check_sdof(f, &d, 1e-10);
    assert!(f.metadata().labels["unit_system"].contains("units code 1"));
    assert!(
        f.metadata().warnings.is_empty(),
        "an SI 164 with matching labels needs no warning: {:?}",
        f.metadata().warnings
    );
}

#[test]
fn dataset_164_factors_convert_label_less_values_to_si() {
    // mobility by axis codes 11/13, no unit labels: the 164 gives the unit system
    let mut d = sdof_ds(6, true);
    d.units = ("Hz", "NONE", "NONE");
    let body = ascii(&d, |v| format!("{v:>20.11e}"), 4);
    // mm and N: 1 mm/(N s) = 1e-3 m/(N s)
    let f = &parse((ds164(9, "mm (newton)", 1000.0, 1.0) + &body).as_bytes()).unwrap()[0];
    assert_eq!(f.quantity(), Quantity::Mobility);
    assert!(close(mobility_ratio(f), 1e-3));
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.contains("dataset 164")),
        "{:?}",
        f.metadata().warnings
    );
    // inch and pound-force: 1 in/(lbf s) = 0.0254 / 4.4482216152605 m/(N s)
    let lf = 1.0 / 0.0254;
    let ff = 1.0 / 4.4482216152605;
    let f = &parse((ds164(7, "IN: Inch (pound f)", lf, ff) + &body).as_bytes()).unwrap()[0];
    let expected = 0.0254 / 4.4482216152605;
    assert!(close(mobility_ratio(f), expected));
    // mm and mN (code 5): length and force factors cancel for a mobility
    let f =
        &parse((ds164(5, "MM: mm (milli newton)", 1000.0, 1000.0) + &body).as_bytes()).unwrap()[0];
    assert!(close(mobility_ratio(f), 1.0));
    // without a 164 the values are taken as SI, and the warning says it was assumed
    let f = &parse(body.as_bytes()).unwrap()[0];
    assert!(close(mobility_ratio(f), 1.0));
    assert!(f.metadata().warnings.iter().any(|w| w.contains("assumed")));
}

#[test]
fn dataset_164_applies_to_the_datasets_after_it() {
    let mut d = sdof_ds(6, true);
    d.units = ("Hz", "NONE", "NONE");
    let body = ascii(&d, |v| format!("{v:>20.11e}"), 4);
    let text = body.clone()
        + &ds164(9, "mm (newton)", 1000.0, 1.0)
        + &body
        + &ds164(1, "SI", 1.0, 1.0)
        + &body;
    let all = parse(text.as_bytes()).unwrap();
    assert_eq!(all.len(), 3);
    assert!(close(mobility_ratio(&all[0]), 1.0));
    assert!(close(mobility_ratio(&all[1]), 1e-3));
    assert!(close(mobility_ratio(&all[2]), 1.0));
}

#[test]
fn understood_labels_win_over_a_disagreeing_164_with_a_warning() {
    let d = sdof_ds(6, true); // labels m/s over N
    let text = ds164(9, "mm (newton)", 1000.0, 1.0) + &ascii(&d, |v| format!("{v:>20.11e}"), 4);
    let f = &parse(text.as_bytes()).unwrap()[0];
    assert!(close(mobility_ratio(f), 1.0));
    assert!(
        f.metadata().warnings.iter().any(|w| w.contains("disagree")),
        "{:?}",
        f.metadata().warnings
    );
}

#[test]
fn dataset_164_converts_a_motion_that_is_not_an_frf() {
    // a velocity spectrum (function type 12), code 11, no labels, in mm/s
    let mut d = sdof_ds(6, true);
    d.function_type = 12;
    d.codes = (18, 11, 0);
    d.units = ("Hz", "NONE", "NONE");
    let text = ds164(9, "mm (newton)", 1000.0, 1.0) + &ascii(&d, |v| format!("{v:>20.11e}"), 4);
    let f = &parse(text.as_bytes()).unwrap()[0];
    assert!(!io::is_frf(f));
    assert!(close(mobility_ratio(f), 1e-3));
}

#[test]
fn malformed_164_is_an_error_naming_the_line() {
    let d = sdof_ds(6, true);
    let body = ascii(&d, |v| format!("{v:>20.11e}"), 4);
    // record 2 missing
    let e = parse(
        format!("    -1\n   164\n         1SI                           2\n    -1\n{body}")
            .as_bytes(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("164") && e.contains("record 2") && e.starts_with("synthetic.uff:3:"),
        "{e}"
    );
    // a zero length factor
    let e = parse((ds164(1, "SI", 0.0, 1.0) + &body).as_bytes())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("length factor") && e.starts_with("synthetic.uff:4:"),
        "{e}"
    );
    assert!(!e.contains('\n'));
}

#[test]
fn written_uff_declares_si_units_and_reads_back_without_warnings() {
    let f = io::load(&data("sdof_mobility_ascii.uff"), None, &opts()).unwrap();
    let text = uff::to_uff58_string(std::slice::from_ref(&f));
    assert!(
        text.starts_with("    -1\n   164\n         1SI: Meter (newton)"),
        "{}",
        &text[..120]
    );
    let back = &parse(text.as_bytes()).unwrap()[0];
    assert!(back.metadata().labels["unit_system"].contains("units code 1"));
    assert!(
        back.metadata().warnings.is_empty(),
        "{:?}",
        back.metadata().warnings
    );
}

// ---- review s2: NaN line, unknown axis codes ------------------------------------

#[test]
fn nan_is_reported_at_its_data_line() {
    // 11 header lines after `-1` and `58`: data from line 14, 4 values (2 complex points) a line
    let d = sdof_ds(6, true);
    let good = ascii(&d, |v| format!("{v:>20.11e}"), 4);
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    // point 3 is the first point of the second data line (line 15)
    lines[14] = format!("{:>20}{}", "NaN", &lines[14][20..]);
    let e = parse(lines.join("\n").as_bytes()).unwrap_err().to_string();
    assert!(
        e.starts_with("synthetic.uff:15: dataset 0: point 3 ") && e.contains("NaN"),
        "{e}"
    );
    // point 6: the second point of line 16
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    lines[15] = format!("{}{:>20}{}", &lines[15][..40], "inf", &lines[15][60..]);
    let e = parse(lines.join("\n").as_bytes()).unwrap_err().to_string();
    assert!(
        e.starts_with("synthetic.uff:16: dataset 0: point 6 "),
        "{e}"
    );
    // one point on two lines (uneven, 3 values a point, 2 a line): point 2 is x on line 15,
    // re and im on line 16
    let du = sdof_ds(6, false);
    let text = ascii(&du, |v| format!("{v:>20.11e}"), 2);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[15] = format!("{:>20}{}", "NaN", &lines[15][20..]);
    let e = parse(lines.join("\n").as_bytes()).unwrap_err().to_string();
    assert!(
        e.starts_with("synthetic.uff:16: dataset 0: point 2 "),
        "{e}"
    );
    // 58b: the record's line
    let mut db = sdof_ds(6, true);
    db.y[2] = Complex64::new(f64::NAN, 0.0);
    let e = parse(&binary(&db, false, None, 0)).unwrap_err().to_string();
    assert!(e.starts_with("synthetic.uff:1: dataset 0: point 3 "), "{e}");
}

#[test]
fn unknown_axis_code_is_a_warning() {
    let mut d = sdof_ds(6, true);
    d.codes = (18, 99, 13);
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert_eq!(
        f.quantity(),
        Quantity::Mobility,
        "the unit label m/s over N"
    );
    assert!(
        f.metadata().warnings.iter().any(|w| w
            == "record 9 (ordinate numerator): unknown UFF data type code 99 ignored (unit label `m/s`)"),
        "{:?}",
        f.metadata().warnings
    );
    d.codes = (18, 11, 77);
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.contains("record 10 (ordinate denominator): unknown UFF data type code 77")),
        "{:?}",
        f.metadata().warnings
    );
    // known codes: no such warning
    let d = sdof_ds(6, true);
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert!(
        !f.metadata()
            .warnings
            .iter()
            .any(|w| w.contains("data type code")),
        "{:?}",
        f.metadata().warnings
    );
}

#[test]
fn non_frf_dataset_message_uses_the_right_article() {
    let dir = tempfile::tempdir().unwrap();
    let mut d = sdof_ds(6, true);
    for (ft, needle) in [
        (
            2,
            "dataset 0 is an auto spectrum (function type 2), not a frequency response",
        ),
        (
            3,
            "dataset 0 is a cross spectrum (function type 3), not a frequency response",
        ),
    ] {
        d.function_type = ft;
        let p = dir.path().join(format!("ft{ft}.uff"));
        std::fs::write(&p, ascii(&d, |v| format!("{v:>20.11e}"), 4)).unwrap();
        let e = io::load(&p, Some(0), &opts()).unwrap_err().to_string();
        assert!(e.contains(needle), "{e}");
    }
}

/// ASCII 58 data under a `58b` header are refused (they were read as IEEE garbage).
#[test]
fn ascii_data_under_a_binary_header_is_an_error() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/measurements/sdof_mobility_ascii.uff"
    ))
    .unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let i = lines.iter().position(|l| l.trim() == "58").unwrap();
    lines[i] =
        "    58b     1     2          11        2048     0     0           0           0".into();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("mislabelled.uff");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    let err = io::load(&p, None, &opts()).unwrap_err().to_string();
    assert!(
        err.contains("ASCII numbers") && err.contains("mislabelled.uff"),
        "{err}"
    );
}

/// Review 4.5: a dataset with |Y| = 0 lines (a dropout) loads with a warning that
/// names the file, how many lines, and the first one's data line (ASCII) or
/// point (58b) and frequency; a dataset without one has no such warning.
#[test]
fn zero_value_lines_are_a_warning() {
    let mut d = sdof_ds(6, true);
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    assert!(
        !f.metadata().warnings.iter().any(|w| w.contains("= 0")),
        "{:?}",
        f.metadata().warnings
    );
    d.y[10] = Complex64::new(0.0, 0.0);
    d.y[20] = Complex64::new(0.0, 0.0);
    // 13 header lines, then 4 values (2 complex points) per line: point 10 is on line 19
    let f = &parse(ascii(&d, |v| format!("{v:>20.11e}"), 4).as_bytes()).unwrap()[0];
    let w: Vec<&String> = f
        .metadata()
        .warnings
        .iter()
        .filter(|w| w.contains("|Y| = 0"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", f.metadata().warnings);
    assert_eq!(
        w[0],
        "synthetic.uff: 2 lines with |Y| = 0 (first: line 19, 120 Hz): they have no level and are skipped by the peak finder and the dB residuals"
    );
    assert_eq!(f.values()[10], Complex64::new(0.0, 0.0), "the line is kept");
    let f = &parse(&binary(&d, false, None, 0)).unwrap()[0];
    assert!(
        f.metadata()
            .warnings
            .iter()
            .any(|w| w.starts_with("synthetic.uff: 2 lines with |Y| = 0 (first: point 11, 120 Hz)")),
        "{:?}",
        f.metadata().warnings
    );
}
