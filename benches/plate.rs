//! Plate driving-point mobility at 2 000 frequencies (automatic lateral sum,
//! converged to the default tolerance; docs/plate.md §4).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use tyrefit::model::plate::PlateModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};

fn table3() -> Parameters {
    [
        ("lx_m", 2.0 * std::f64::consts::PI * 0.28),
        ("ly_m", 0.165),
        ("mass_per_area_kg_m2", 11.0),
        ("bx_n_m", 10.1),
        ("by_n_m", 5.1),
        ("bxy_n_m", 7.1),
        ("t0x_n_m", 5e4),
        ("t0y_n_m", 8.5e4),
        ("s_n_m3", 3e4),
        ("eta_b", 0.3),
        ("eta_t", 0.09),
        ("eta_s", 0.01),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

fn bench(c: &mut Criterion) {
    let model = PlateModel::from_parameters(&table3(), &ModelOptions::default()).expect("model");
    let f: Vec<f64> = (1..=2000).map(|i| i as f64 * 1.25).collect();
    let mut g = c.benchmark_group("plate");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(2));
    g.bench_function("driving_point_2000_freqs_to_2500_hz", |b| {
        b.iter(|| black_box(model.mobility(black_box(&f))))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
