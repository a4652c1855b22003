//! Ring benchmarks: forward mobility at 2 000 frequencies (target < 5 ms), at the
//! driving point and at a receiver θ = π/6 away, and a full fit of a 3 200-line file
//! (target < 100 ms).

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use tyrefit::identify::{fit, FitOptions};
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use tyrefit::tyre::TyreDescription;

fn params() -> Parameters {
    [
        ("radius_m", 0.275),
        ("width_m", 0.165),
        ("mass_per_length_kg_m", 1.815),
        ("ea_n", 1.32e5),
        ("ei_n_m2", 1.1),
        ("pressure_pa", 2e5),
        ("kr_n_m2", 1.244e6),
        ("ktheta_n_m2", 9.455e5),
        ("eta_r", 0.05),
        ("eta_theta", 0.05),
        ("eta_belt", 0.05),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect()
}

fn bench(c: &mut Criterion) {
    let model = RingModel::from_parameters(&params(), &ModelOptions::default()).unwrap();
    let f: Vec<f64> = (0..2000).map(|i| 20.0 + i as f64 * 0.19).collect();
    let mut g = c.benchmark_group("ring");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(3));
    // at rest: the closed form over all harmonics
    g.bench_function("mobility_2000_freqs_static_closed_form", |b| {
        b.iter(|| black_box(model.mobility(black_box(&f))))
    });
    // rotating: the Kummer-accelerated sum (tolerance 1e-8)
    let mut rp = params();
    rp.insert("rotation_rad_s".into(), 60.0);
    let rotating = RingModel::from_parameters(&rp, &ModelOptions::default()).unwrap();
    g.bench_function("mobility_2000_freqs_rotating_kummer_tol1e-8", |b| {
        b.iter(|| black_box(rotating.mobility(black_box(&f))))
    });
    // a transfer mobility (receiver at θ = π/6, the paper's position 2) against the
    // driving point: the closed form at rest, the Kummer sum rotating, and the plain
    // automatic sum (remainder through the lattice sums off the driving point)
    let theta = std::f64::consts::FRAC_PI_6;
    let static_transfer = model.clone().with_receiver_angle(theta);
    g.bench_function("mobility_2000_freqs_static_closed_form_theta_pi6", |b| {
        b.iter(|| black_box(static_transfer.mobility(black_box(&f))))
    });
    let rotating_transfer = rotating.clone().with_receiver_angle(theta);
    g.bench_function(
        "mobility_2000_freqs_rotating_kummer_tol1e-8_theta_pi6",
        |b| b.iter(|| black_box(rotating_transfer.mobility(black_box(&f)))),
    );
    // the plain automatic sum (tolerance 1e-8), the check path
    let plain = model.clone();
    g.bench_function("mobility_2000_freqs_plain_sum_tol1e-8_theta_0", |b| {
        b.iter(|| black_box(plain.receptance_with_harmonics(black_box(&f))))
    });
    let plain_transfer = plain.clone().with_receiver_angle(theta);
    g.bench_function("mobility_2000_freqs_plain_sum_tol1e-8_theta_pi6", |b| {
        b.iter(|| black_box(plain_transfer.receptance_with_harmonics(black_box(&f))))
    });
    // fixed N = 400 harmonics (the reference's truncation)
    let fixed = RingModel::from_parameters(
        &params(),
        &ModelOptions {
            max_harmonic: Some(400),
            ..ModelOptions::default()
        },
    )
    .unwrap();
    g.bench_function("mobility_2000_freqs_sum_n400", |b| {
        b.iter(|| black_box(fixed.mobility(black_box(&f))))
    });
    // a 3 200-line measurement: 0.25 Hz lines from 10 Hz, 1 % complex noise
    let root = env!("CARGO_MANIFEST_DIR");
    let frf = tyrefit::io::load(
        &Path::new(root).join("measurements/ring_2.0bar_synthetic.csv"),
        None,
        &Default::default(),
    )
    .unwrap();
    let tyre = TyreDescription::load(&Path::new(root).join("measurements/165-70R13.toml")).unwrap();
    g.bench_function(format!("fit_{}_lines", frf.len()), |b| {
        b.iter(|| {
            black_box(fit(ModelKind::Ring, Some(&frf), &tyre, &FitOptions::default()).unwrap())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
