//! Loader throughput: a 200 000-line CSV (canonical, comma) and the same in
//! the `;` + decimal-comma dialect, and a 100 000-point ASCII UFF58 (complex
//! double). Files are generated in a temporary directory; throughput is
//! reported in MB/s (decimal).

use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use num_complex::Complex64;
use tyrefit::io::{self, LoadOptions};
use tyrefit::{Frf, Quantity};

fn sdof(f: f64) -> Complex64 {
    let w = 2.0 * PI * f;
    let iw = Complex64::new(0.0, w);
    iw / (Complex64::new(1e6 - w * w * 10.0, 0.0) + iw * 50.0)
}

fn frf(n: usize) -> Frf {
    let f: Vec<f64> = (0..n).map(|i| 1.0 + i as f64 * 0.01).collect();
    let v = f.iter().map(|&x| sdof(x)).collect();
    Frf::new(f, v, Quantity::Mobility).expect("valid")
}

fn bench(c: &mut Criterion) {
    let dir = tempfile::tempdir().expect("temp dir");
    let opts = LoadOptions::default();

    let csv_path = dir.path().join("big.csv");
    let text = io::csv::to_canonical_string(&frf(200_000));
    std::fs::write(&csv_path, &text).expect("write csv");
    let eu_path = dir.path().join("big_eu.csv");
    let eu: String = text
        .lines()
        .skip(1)
        .map(|l| l.replace(',', ";").replace('.', ",") + "\n")
        .collect();
    let eu = format!("# unit=m/(N s)\n{eu}");
    std::fs::write(&eu_path, &eu).expect("write csv");
    let uff_path = dir.path().join("big.uff");
    let uff = io::uff::to_uff58_string(&[frf(100_000)]);
    std::fs::write(&uff_path, &uff).expect("write uff");

    let mut g = c.benchmark_group("load");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::BytesDecimal(text.len() as u64));
    g.bench_function("csv_200k_lines", |b| {
        b.iter(|| black_box(io::load(&csv_path, None, &opts).expect("load")))
    });
    g.throughput(Throughput::BytesDecimal(eu.len() as u64));
    g.bench_function("csv_200k_lines_semicolon_decimal_comma", |b| {
        b.iter(|| black_box(io::load(&eu_path, None, &opts).expect("load")))
    });
    g.throughput(Throughput::BytesDecimal(uff.len() as u64));
    g.bench_function("uff58_ascii_100k_points", |b| {
        b.iter(|| black_box(io::load(&uff_path, None, &opts).expect("load")))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
