//! FE speed: the smooth 165/70R13 (shipped `measurements/165-70R13.toml`)
//! with the periodic model over 500 frequencies (20–2000 Hz), the periodic
//! model's per-frequency direct cost, and the full model on the same
//! cross-section at small N (its cost per frequency grows with N; the report
//! extrapolates to the periodic model's N). The inflation pre-stress
//! (docs/prestress.md §5.1, the tyre file's 2 bar): the static solve alone,
//! and one periodic sweep with and without it, model construction included
//! in both.

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use tyrefit::fe::full::FullModel;
use tyrefit::fe::periodic::PeriodicModel;
use tyrefit::fe::{
    FeConfig, PrestressMethod, PrestressOptions, PrestressState, SolveOptions, Solver,
};
use tyrefit::tyre::TyreDescription;

fn config() -> FeConfig {
    let tyre = TyreDescription::load(Path::new("measurements/165-70R13.toml")).expect("tyre file");
    FeConfig::from_tyre(&tyre).expect("[fe] section")
}

fn bench(c: &mut Criterion) {
    let cfg = config();
    let mesh = cfg.mesh(false).expect("mesh");
    let (drive, rec) = cfg.patches();
    let rec = &rec[..1];
    let freqs: Vec<f64> = (0..500).map(|i| 20.0 + 1980.0 * i as f64 / 499.0).collect();
    let mut g = c.benchmark_group("fe_smooth_165_70R13");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(1));
    g.measurement_time(Duration::from_secs(1));
    let p = PeriodicModel::new(&mesh, cfg.sectors, 2).expect("periodic");
    let nsec = cfg.sectors;
    g.bench_function(format!("periodic_modal_N{nsec}_500_frequencies"), |b| {
        b.iter(|| {
            p.receptance(&freqs, &drive, rec, &cfg.damping, &cfg.solve)
                .expect("solve")
        })
    });
    let nsec2 = nsec;
    g.bench_function(
        format!("periodic_modal_N{nsec2}_500_frequencies_with_assembly"),
        |b| {
            b.iter(|| {
                PeriodicModel::new(&mesh, nsec2, 2)
                    .expect("periodic")
                    .receptance(&freqs, &drive, rec, &cfg.damping, &cfg.solve)
                    .expect("solve")
            })
        },
    );
    for method in [PrestressMethod::Nonlinear, PrestressMethod::Linear] {
        let opts = PrestressOptions {
            method,
            ..cfg.prestress
        };
        let bar = cfg.pressure_pa / 1e5;
        g.bench_function(
            format!("prestress_{}_{bar}bar_static_solve", method.name()),
            |b| b.iter(|| PrestressState::solve(&mesh, cfg.pressure_pa, &opts).expect("static")),
        );
        g.bench_function(
            format!(
                "periodic_modal_N{nsec2}_500_frequencies_with_assembly_prestress_{}_{bar}bar",
                method.name()
            ),
            |b| {
                b.iter(|| {
                    let s = PrestressState::solve(&mesh, cfg.pressure_pa, &opts).expect("static");
                    PeriodicModel::new_prestressed(&mesh, nsec2, 2, Some(&s))
                        .expect("periodic")
                        .receptance(&freqs, &drive, rec, &cfg.damping, &cfg.solve)
                        .expect("solve")
                })
            },
        );
    }
    let direct = SolveOptions {
        solver: Solver::Direct,
        ..cfg.solve
    };
    g.bench_function(format!("periodic_direct_N{nsec}_1_frequency"), |b| {
        b.iter(|| {
            p.receptance(&[1000.0], &drive, rec, &cfg.damping, &direct)
                .expect("solve")
        })
    });
    for n in [8usize, 16] {
        let full = FullModel::new(&mesh, n, 2).expect("full");
        g.bench_function(format!("full_N{n}_1_frequency"), |b| {
            b.iter(|| {
                full.receptance(&[1000.0], &drive, rec, &cfg.damping)
                    .expect("solve")
            })
        });
        let pn = PeriodicModel::new(&mesh, n, 2).expect("periodic");
        g.bench_function(format!("periodic_direct_N{n}_1_frequency"), |b| {
            b.iter(|| {
                pn.receptance(&[1000.0], &drive, rec, &cfg.damping, &direct)
                    .expect("solve")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
