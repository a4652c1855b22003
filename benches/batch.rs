//! A batch of 100 files × 3 200 lines with `--model ring` (issue 6 target:
//! under 3 s wall on 2 cores). Setup (not timed): 100 synthetic ring
//! mobilities made by the project's ring model at pressures 1.0–3.0 bar
//! (kr = 6.2e5 + 2.6e5 p, kθ = 5.5e5 + 2.0e5 p N/m², η = 0.05, the
//! `measurements/pressure-series` tyre), 10–809.75 Hz in 0.25 Hz lines, 1 %
//! complex noise, as canonical CSV named `tyreNNN_<p>bar.csv`. Timed:
//! `tyrefit::batch::run` (no progress reported) — load, fit, every per-file
//! report, summary, trend and index written.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use num_complex::Complex64;
use tyrefit::batch::{run, BatchSettings};
use tyrefit::identify::FitOptions;
use tyrefit::io::csv::write_canonical;
use tyrefit::io::LoadOptions;
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use tyrefit::{Frf, Quantity};

fn synthetic(p_bar: f64, seed: u64) -> Frf {
    let p: Parameters = [
        ("radius_m", 0.275),
        ("width_m", 0.165),
        ("mass_per_length_kg_m", 1.815),
        ("ea_n", 1.32e5),
        ("ei_n_m2", 1.1),
        ("pressure_pa", p_bar * 1e5),
        ("kr_n_m2", 6.2e5 + 2.6e5 * p_bar),
        ("ktheta_n_m2", 5.5e5 + 2.0e5 * p_bar),
        ("eta_r", 0.05),
        ("eta_theta", 0.05),
        ("eta_belt", 0.05),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect();
    let model = RingModel::from_parameters(&p, &ModelOptions::default()).expect("ring");
    let f: Vec<f64> = (0..3200).map(|i| 10.0 + 0.25 * i as f64).collect();
    let mut y = model.mobility(&f);
    let mut s = seed;
    let mut u = || {
        s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    for v in &mut y {
        let (a, b) = (u().max(1e-300), u());
        let (c, d) = (u().max(1e-300), u());
        let n1 = (-2.0 * a.ln()).sqrt() * (2.0 * PI * b).cos();
        let n2 = (-2.0 * c.ln()).sqrt() * (2.0 * PI * d).cos();
        *v *= Complex64::new(1.0, 0.0) + Complex64::new(n1, n2) * (0.01 / 2f64.sqrt());
    }
    Frf::new(f, y, Quantity::Mobility).expect("frf")
}

fn bench_batch(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().expect("temp dir");
    let files: Vec<PathBuf> = (0..100)
        .map(|i| {
            let p = 1.0 + 2.0 * i as f64 / 99.0;
            let f = tmp.path().join(format!("tyre{i:03}_{p:.3}bar.csv"));
            write_canonical(&f, &synthetic(p, 7 + i as u64)).expect("write sample");
            f
        })
        .collect();
    let settings = BatchSettings {
        model: ModelKind::Ring,
        tyre: root.join("measurements/pressure-series/tyre.toml"),
        manifest: None,
        files,
        out: tmp.path().join("out"),
        fit: FitOptions::default(),
        load: LoadOptions::default(),
    };
    let s = run(&settings).expect("batch runs");
    assert_eq!(
        s.failed,
        0,
        "{:?}",
        s.rows.iter().find(|r| r.error.is_some())
    );
    let mut g = c.benchmark_group("batch");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(40));
    g.bench_function("ring_100_files_x_3200_lines", |b| {
        b.iter(|| run(&settings).expect("batch runs"))
    });
    g.finish();
}

criterion_group!(benches, bench_batch);
criterion_main!(benches);
