//! Property tests: the CSV and UFF parsers never panic on arbitrary bytes
//! or on mutated/truncated valid files; they return a value or an error.

use std::path::Path;

use proptest::prelude::*;
use tyrefit::io::{self, csv, uff, LoadOptions};

const UFF: &[u8] = include_bytes!("data/pyuff_non_ascii_header.uff");
const UFF_B: &[u8] = include_bytes!("data/pyuff_binary8byte.uff");
const UFF_PSD: &[u8] = include_bytes!("data/pyuff_time-history-not-all-columns-filled.uff");
const CSV: &str = "# quantity=mobility unit=m/(N s)\nfrequency_hz,re,im,coherence\n1,2e-3,3e-4,0.9\n2,1e-3,-4e-4,0.8\n3,5e-4,1e-4,0.95\n";
const UFF_58B: &[u8] = include_bytes!("data/sdof_mobility_58b.uff");
const CSV_CPLX: &str = "f [kHz]\tH [g/N]\n0.1\t(1+2j)\n0.2\t(2-1e-3j)\n0.3\t-1.5+0.5i\n";
const CSV_WS: &str = "% comment\n  Frequency [Hz]  Magnitude [m/(N s)]  Phase [rad]  coh\n 1  1e-3  0.1 0.9\n 2  2e-3 -0.2 0.5\n";
const CSV_EU: &str =
    "Date: today\nf [Hz];Level [dB re 1 m/(N s)];Phase [deg]\n1,5;-60,2;10,5\n2,5;-61,0;12,0\n";

fn fuzz_cases() -> u32 {
    std::env::var("TYREFIT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256)
}

fn all_parsers(bytes: &[u8]) {
    let p = Path::new("fuzz.dat");
    let o = LoadOptions::default();
    let _ = csv::parse(bytes, p, &o);
    let _ = uff::parse(bytes, p, &o);
    let _ = io::parse_all(bytes, p, &o);
    let _ = csv::parse_with_grid(bytes, p, &o, Some((0.0, 1.0)));
}

fn mutate(base: &[u8], cut: usize, edits: &[(usize, u8)]) -> Vec<u8> {
    let mut v = base.to_vec();
    for &(i, b) in edits {
        if !v.is_empty() {
            let k = i % v.len();
            v[k] = b;
        }
    }
    v.truncate(cut % (v.len() + 1));
    v
}

proptest! {
    // 256 cases per property by default (well under a second); set TYREFIT_FUZZ_CASES for a longer run.
    #![proptest_config(ProptestConfig { cases: fuzz_cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        all_parsers(&bytes);
    }

    #[test]
    fn uff_prefix_then_noise(noise in proptest::collection::vec(any::<u8>(), 0..200), cut in 0usize..2000) {
        let mut v = UFF[..cut.min(UFF.len())].to_vec();
        v.extend(noise);
        all_parsers(&v);
    }

    #[test]
    fn mutated_valid_files(cut in 0usize..40000, edits in proptest::collection::vec((0usize..40000, any::<u8>()), 0..6), which in 0usize..8) {
        let base: &[u8] = match which {
            0 => UFF,
            1 => UFF_B,
            2 => UFF_PSD,
            3 => CSV.as_bytes(),
            4 => UFF_58B,
            5 => CSV_CPLX.as_bytes(),
            6 => CSV_WS.as_bytes(),
            _ => CSV_EU.as_bytes(),
        };
        all_parsers(&mutate(base, cut.max(base.len() / 2), &edits));
        all_parsers(&mutate(base, cut, &edits));
    }

    #[test]
    fn text_like_lines(lines in proptest::collection::vec("[-+0-9eE.,;:\\t ()ji#%a-z\\[\\]/]{0,30}", 0..12)) {
        let t = lines.join("\n");
        all_parsers(t.as_bytes());
        let u = format!("    -1\n    58\n{t}\n    -1\n");
        all_parsers(u.as_bytes());
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: fuzz_cases() * 8, failure_persistence: None, ..ProptestConfig::default() })]

    /// The CSV fast float path gives the same bits as `str::parse` whenever it answers.
    #[test]
    fn fast_float_path_is_bit_exact(
        sign in "[-+]?",
        int in "[0-9]{0,12}",
        frac in proptest::option::of("[0-9]{0,12}"),
        exp in proptest::option::of(-40i32..40),
    ) {
        let mut s = format!("{sign}{int}");
        if let Some(f) = &frac {
            s.push('.');
            s.push_str(f);
        }
        if let Some(e) = exp {
            s.push_str(&format!("e{e}"));
        }
        if let Some(v) = csv::fast_f64(s.as_bytes()) {
            let std: f64 = s.parse().expect("fast path accepted what std rejects");
            prop_assert_eq!(v.to_bits(), std.to_bits(), "{}", s);
        }
    }

    #[test]
    fn fast_float_path_on_printed_doubles(x in any::<f64>().prop_filter("finite", |x| x.is_finite()), prec in 0usize..18) {
        for s in [format!("{x:e}"), format!("{x:.prec$e}"), format!("{x:?}"), format!("{:.prec$}", x / 1e300)] {
            if let Some(v) = csv::fast_f64(s.as_bytes()) {
                prop_assert_eq!(v.to_bits(), s.parse::<f64>().unwrap().to_bits(), "{}", s);
            }
        }
    }
}
