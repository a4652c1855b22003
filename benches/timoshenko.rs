//! Timoshenko beam (docs/timoshenko.md §3): exact harmonic mobility at 2 000 frequencies
//! (automatic truncation with tail correction), and the N = 360 finite-difference
//! beam by modal superposition including its eigen-decomposition.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use tyrefit::model::timoshenko::TimoshenkoModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};

/// The case of `reference/timoshenko.json`.
fn parameters() -> Parameters {
    [
        ("radius_m", 0.275),
        ("width_m", 0.165),
        ("mass_per_length_kg_m", 1.815),
        ("ea_n", 132000.0),
        ("ei_n_m2", 1.1),
        ("pressure_pa", 200000.0),
        ("kr_n_m2", 1244000.0),
        ("ktheta_n_m2", 945500.0),
        ("eta_r", 0.05),
        ("eta_theta", 0.05),
        ("eta_belt", 0.05),
        ("shear_stiffness_n", 200000.0),
        ("rotary_inertia_kg_m", 1.5125e-05),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

fn bench(c: &mut Criterion) {
    let grid: Vec<f64> = (0..2000).map(|i| 1.0 + i as f64).collect();
    let harmonic =
        TimoshenkoModel::from_parameters(&parameters(), &ModelOptions::default()).expect("model");
    let mut g = c.benchmark_group("timoshenko");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("harmonic_2000_frequencies", |b| {
        b.iter(|| black_box(harmonic.mobility(black_box(&grid))))
    });
    let fd_options = ModelOptions {
        method: tyrefit::model::Method::FdModal,
        nodes: 360,
        ..ModelOptions::default()
    };
    g.bench_function("fd_modal_n360_2000_frequencies_incl_eigen", |b| {
        b.iter(|| {
            // A fresh model each time: the eigen-decomposition is not cached across iterations.
            let m = TimoshenkoModel::from_parameters(&parameters(), &fd_options).expect("model");
            black_box(m.mobility(black_box(&grid)))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
