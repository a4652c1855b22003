//! Global fits (issue 10 targets, 2 cores): the plate from 2 981 lines
//! (20–3000 Hz, 1 Hz) with bending, tensions and loss factors free (< 2 s),
//! and the ring from the shipped 3 200-line measurement with the default
//! free set (< 0.5 s); both with the default `--starts`.
//!
//! On a shared machine the wall time depends on the load, so each benchmark
//! also prints the process CPU time (user + system, all threads, from
//! `/proc/self/stat`) per fit over every iteration criterion ran, warm-up
//! included: `cpu per fit: X s over N fits`.

use std::cell::Cell;
use std::f64::consts::PI;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use tyrefit::identify::{fit, FitOptions};
use tyrefit::model::plate::PlateModel;
use tyrefit::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use tyrefit::tyre::TyreDescription;
use tyrefit::{Frf, Quantity};

/// A plate inside issue 10's ranges whose peaks merge (the default
/// assignment is wrong for it: the global stage has to find the orders).
fn plate() -> Parameters {
    [
        ("lx_m", 2.0 * PI * 0.30),
        ("ly_m", 0.18),
        ("mass_per_area_kg_m2", 10.0),
        ("bx_n_m", 8.0),
        ("by_n_m", 4.0),
        ("t0x_n_m", 5e4),
        ("t0y_n_m", 7e4),
        ("s_n_m3", 1e5),
        ("eta_b", 0.2),
        ("eta_t", 0.05),
        ("eta_s", 0.02),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect()
}

/// CPU time (user + system, all threads) of this process in seconds, from
/// `/proc/self/stat` (clock ticks of 10 ms); None off Linux.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the command name (which is in parentheses)
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Runs `bench` (which counts its fits in the cell) and prints the CPU time per fit.
fn with_cpu(name: &str, bench: impl FnOnce(&Cell<u64>)) {
    let count = Cell::new(0u64);
    let t0 = cpu_seconds();
    bench(&count);
    if let (Some(a), Some(b)) = (t0, cpu_seconds()) {
        let n = count.get().max(1);
        println!(
            "{name}: cpu per fit: {:.3} s over {n} fits",
            (b - a) / n as f64
        );
    }
}

fn bench(c: &mut Criterion) {
    let truth = plate();
    let model = PlateModel::from_parameters(&truth, &ModelOptions::default()).expect("plate");
    let f: Vec<f64> = (20..=3000).map(|i| i as f64).collect();
    let y = model.mobility(&f);
    let frf = Frf::new(f, y, Quantity::Mobility).expect("frf");
    let given: Parameters = ["lx_m", "ly_m", "mass_per_area_kg_m2", "s_n_m3", "eta_s"]
        .iter()
        .map(|k| (k.to_string(), truth[*k]))
        .collect();
    let tyre = TyreDescription::from_sections(&[("plate", &given)]);
    let options = FitOptions {
        free: Some(
            ["t0x_n_m", "t0y_n_m", "bx_n_m", "by_n_m", "eta_b", "eta_t"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
        ),
        ..FitOptions::default()
    };
    let mut g = c.benchmark_group("search");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(10));
    let name = format!("plate_global_fit_{}_lines", frf.len());
    with_cpu(&name, |count| {
        g.bench_function(&name, |b| {
            b.iter(|| {
                count.set(count.get() + 1);
                black_box(fit(ModelKind::Plate, Some(&frf), &tyre, &options).expect("fit"))
            })
        });
    });
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ring = tyrefit::io::load(
        &root.join("measurements/ring_2.0bar_synthetic.csv"),
        None,
        &Default::default(),
    )
    .expect("measurement");
    let tyre = TyreDescription::load(&root.join("measurements/165-70R13.toml")).expect("tyre");
    let name = format!("ring_global_fit_{}_lines", ring.len());
    with_cpu(&name, |count| {
        g.bench_function(&name, |b| {
            b.iter(|| {
                count.set(count.get() + 1);
                black_box(
                    fit(ModelKind::Ring, Some(&ring), &tyre, &FitOptions::default()).expect("fit"),
                )
            })
        });
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
