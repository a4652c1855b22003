//! CSV files with several FRF column groups (`Re Y11, Im Y11, Re Y21, Im Y21`,
//! magnitude/phase pairs, level/phase pairs): one dataset per group, equal to
//! the single-group files of the same columns; `--dataset` chooses one; the
//! layouts that cannot be read one way only are refused naming file and line.

use std::f64::consts::PI;
use std::path::Path;

use assert_cmd::Command;
use num_complex::Complex64;
use tyrefit::io::{self, csv, LoadOptions};
use tyrefit::Frf;

/// Two SDOF mobilities `Y = iω/(k − ω²m + iωc)` standing for a driving point
/// and a transfer (m = 10 kg, k = 1e6 N/m, c = 50 N s/m; the second with
/// k = 2.5e6 N/m, c = 80 N s/m and a factor −0.4).
fn y(j: usize, f: f64) -> Complex64 {
    let (k, c, a) = [(1e6, 50.0, 1.0), (2.5e6, 80.0, -0.4)][j];
    let w = 2.0 * PI * f;
    let iw = Complex64::new(0.0, w);
    a * iw / (Complex64::new(k - w * w * 10.0, 0.0) + iw * c)
}

/// A smooth coherence in [0.5, 1] per FRF.
fn coh(j: usize, f: f64) -> f64 {
    0.75 + 0.25 * (f / (40.0 + 10.0 * j as f64)).sin()
}

fn freqs() -> Vec<f64> {
    (0..40).map(|i| 50.0 + 7.5 * i as f64).collect()
}

fn parse_all(text: &str) -> tyrefit::Result<Vec<Frf>> {
    csv::parse_all(text.as_bytes(), Path::new("t.csv"), &LoadOptions::default())
}

fn err(text: &str) -> String {
    let e = parse_all(text).expect_err("should fail").to_string();
    assert!(!e.contains('\n'), "one line: {e}");
    e
}

/// `header` then one line per frequency of `cells(f)`.
fn file(header: &str, cells: impl Fn(f64) -> Vec<String>) -> String {
    let mut s = format!("{header}\n");
    for f in freqs() {
        s += &format!("{f:?},{}\n", cells(f).join(","));
    }
    s
}

/// Same grid, values (bit for bit), quantity, unit and coherence.
fn same_data(a: &Frf, b: &Frf) {
    assert_eq!(a.frequency_hz(), b.frequency_hz());
    assert_eq!(a.values(), b.values());
    assert_eq!(a.quantity(), b.quantity());
    assert_eq!(a.coherence(), b.coherence());
    assert_eq!(a.metadata().original_unit, b.metadata().original_unit);
}

fn single(text: &str) -> Frf {
    let all = parse_all(text).unwrap();
    assert_eq!(all.len(), 1, "one group");
    all.into_iter().next().unwrap()
}

#[test]
fn two_re_im_groups_are_the_two_single_group_files() {
    let u = "[m/(N s)]";
    let two = file(
        &format!("frequency [Hz],Re Y11 {u},Im Y11 {u},Coh 11,Re Y21 {u},Im Y21 {u},Coh 21"),
        |f| {
            let (a, b) = (y(0, f), y(1, f));
            [a.re, a.im, coh(0, f), b.re, b.im, coh(1, f)]
                .iter()
                .map(|v| format!("{v:e}"))
                .collect()
        },
    );
    let all = parse_all(&two).unwrap();
    assert_eq!(all.len(), 2);
    for (j, frf) in all.iter().enumerate() {
        let one = single(&file(
            &format!("frequency [Hz],re {u},im {u},coherence"),
            |f| {
                let a = y(j, f);
                [a.re, a.im, coh(j, f)]
                    .iter()
                    .map(|v| format!("{v:e}"))
                    .collect()
            },
        ));
        same_data(frf, &one);
        assert!(frf.coherence().is_some());
        let m = frf.metadata();
        assert_eq!(m.dataset_index, Some(j));
        let name = ["Y11", "Y21"][j];
        let g = &m.labels["group"];
        assert!(
            g.starts_with(&format!("{name}: group {} of 2", j + 1)),
            "{g}"
        );
        assert!(g.contains(&format!("`Re {name} {u}`")), "{g}");
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
        // the values are those of the model
        for (f, v) in frf.frequency_hz().iter().zip(frf.values()) {
            assert!((v - y(j, *f)).norm() <= 1e-15 * y(j, *f).norm());
        }
    }
    // the single-dataset reader and the file loader's default: the first group
    let first = csv::parse(two.as_bytes(), Path::new("t.csv"), &LoadOptions::default()).unwrap();
    same_data(&first, &all[0]);
}

#[test]
fn groups_pair_by_name_in_any_column_order() {
    // imaginary parts before real parts, in the other order of FRFs
    let two = file("f,Im(H21),Im(H11),Re(H11),Re(H21)", |f| {
        let (a, b) = (y(0, f), y(1, f));
        [b.im, a.im, a.re, b.re]
            .iter()
            .map(|v| format!("{v:e}"))
            .collect()
    });
    let all = parse_all(&two).unwrap();
    assert_eq!(all.len(), 2);
    // in the order of the real parts: H11 first
    for (j, name) in [(0, "H11"), (1, "H21")] {
        assert!(all[j].metadata().labels["group"].starts_with(name));
        for (f, v) in all[j].frequency_hz().iter().zip(all[j].values()) {
            assert!((v - y(j, *f)).norm() <= 1e-15 * y(j, *f).norm());
        }
    }
    // indices glued to the role words: re1/im1, and unnamed adjacent pairs
    for header in ["f,re1,im1,re2,im2", "f,re,im,re,im", "f,Im,Re,Im,Re"] {
        let swap = header.starts_with("f,Im");
        let all = parse_all(&file(header, |f| {
            let (a, b) = (y(0, f), y(1, f));
            let v = if swap {
                [a.im, a.re, b.im, b.re]
            } else {
                [a.re, a.im, b.re, b.im]
            };
            v.iter().map(|v| format!("{v:e}")).collect()
        }))
        .unwrap();
        assert_eq!(all.len(), 2, "{header}");
        for (j, frf) in all.iter().enumerate() {
            for (f, v) in frf.frequency_hz().iter().zip(frf.values()) {
                assert!((v - y(j, *f)).norm() <= 1e-15 * y(j, *f).norm(), "{header}");
            }
        }
    }
}

#[test]
fn magnitude_phase_and_level_phase_groups() {
    let mp = file(
        "freq [Hz],mag_1 [m/(N s)],phase_1 [deg],mag_2 [m/(N s)],phase_2 [deg]",
        |f| {
            let (a, b) = (y(0, f), y(1, f));
            [
                a.norm(),
                a.arg().to_degrees(),
                b.norm(),
                b.arg().to_degrees(),
            ]
            .iter()
            .map(|v| format!("{v:e}"))
            .collect()
        },
    );
    let db = file(
        "freq [Hz],Y11 level [dB re 1 m/(N s)],Y11 phase [rad],Y21 level [dB re 1 m/(N s)],Y21 phase [rad]",
        |f| {
            let (a, b) = (y(0, f), y(1, f));
            [
                20.0 * a.norm().log10(),
                a.arg(),
                20.0 * b.norm().log10(),
                b.arg(),
            ]
            .iter()
            .map(|v| format!("{v:e}"))
            .collect()
        },
    );
    for (text, single_header, cells) in [
        (
            &mp,
            "freq [Hz],mag [m/(N s)],phase [deg]",
            (|j, f| {
                let a = y(j, f);
                vec![a.norm(), a.arg().to_degrees()]
            }) as fn(usize, f64) -> Vec<f64>,
        ),
        (
            &db,
            "freq [Hz],level [dB re 1 m/(N s)],phase [rad]",
            |j, f| {
                let a = y(j, f);
                vec![20.0 * a.norm().log10(), a.arg()]
            },
        ),
    ] {
        let all = parse_all(text).unwrap();
        assert_eq!(all.len(), 2);
        for (j, frf) in all.iter().enumerate() {
            let one = single(&file(single_header, |f| {
                cells(j, f).iter().map(|v| format!("{v:e}")).collect()
            }));
            same_data(frf, &one);
            for (f, v) in frf.frequency_hz().iter().zip(frf.values()) {
                assert!((v - y(j, *f)).norm() <= 1e-12 * y(j, *f).norm());
            }
        }
    }
}

#[test]
fn ambiguous_layouts_are_refused_naming_file_and_line() {
    let row = |n: usize| -> String {
        (0..2)
            .map(|k| {
                (0..n)
                    .map(|i| format!("{}", 10 * k + i + 1))
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n"
    };
    let preamble = "# rig 3\nunit: m/(N s)\n";
    for (header, n, says) in [
        // a real part more than imaginary parts
        ("f,re,re,im", 4, "2 real-part columns"),
        ("f,re,im,re", 4, "1 imaginary-part column"),
        ("f,re,re", 3, "0 imaginary-part columns"),
        // names that do not pair
        (
            "f,Re Y11,Re Y21,Im Y11,Im Y31",
            5,
            "`Re Y21` has no imaginary-part column of the same name",
        ),
        // unnamed and not side by side
        (
            "f,re,re,im,im",
            5,
            "cannot tell which real-part column goes with which imaginary-part",
        ),
        (
            "f,mag,mag,phase,phase",
            5,
            "cannot tell which magnitude column",
        ),
        // one coherence for two FRFs
        (
            "f,Re Y11,Im Y11,Re Y21,Im Y21,coh",
            6,
            "1 coherence column (`coh`) for 2 FRF column groups",
        ),
        // two representations, two frequencies
        ("f,re,im,mag", 4, "keep one representation"),
        ("f,freq,re,im", 4, "look like frequency"),
    ] {
        let e = err(&format!("{preamble}{header}\n{}", row(n)));
        assert!(e.starts_with("t.csv:3: ambiguous columns"), "{header}: {e}");
        assert!(e.contains(says), "{header}: {e}");
    }
}

#[test]
fn dataset_chooses_a_group_in_the_commands() {
    let dir = tempfile::tempdir().unwrap();
    let two = dir.path().join("two.csv");
    let text = file("frequency_hz,Re Y11,Im Y11,Re Y21,Im Y21", |f| {
        let (a, b) = (y(0, f), y(1, f));
        [a.re, a.im, b.re, b.im]
            .iter()
            .map(|v| format!("{v:?}"))
            .collect()
    });
    std::fs::write(&two, format!("# quantity=mobility unit=m/(N s)\n{text}")).unwrap();
    let all = io::load_all(&two, &LoadOptions::default()).unwrap();
    assert_eq!(all.len(), 2);
    let second = io::load(&two, Some(1), &LoadOptions::default()).unwrap();
    same_data(&second, &all[1]);
    let e = io::load(&two, Some(2), &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("dataset 2 out of range") && e.contains("2 datasets"),
        "{e}"
    );

    // convert --dataset 1: the canonical CSV of the second group
    let out = dir.path().join("y21.csv");
    Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["convert", two.to_str().unwrap(), out.to_str().unwrap()])
        .args(["--dataset", "1"])
        .assert()
        .success();
    let back = io::load(&out, None, &LoadOptions::default()).unwrap();
    same_data(&back, &all[1]);
    // without --dataset a CSV output cannot take both
    let out2 = dir.path().join("both.csv");
    let o = Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["convert", two.to_str().unwrap(), out2.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("2 FRF datasets"), "{stderr}");
    // inspect lists both, with their columns
    let o = Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["inspect", two.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("2 datasets, 2 FRF"), "{stdout}");
    assert!(stdout.contains("Y21: group 2 of 2"), "{stdout}");
}
