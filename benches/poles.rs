//! Pole estimation on the measured beam (`measurements/pyuff_hist_measurement_uff58_frf.uff`,
//! 3 accelerance FRFs, lines 10…999 Hz): the LSCF sweep over orders 2…120 alone
//! (what sdypy-EMA's `get_poles(method="lscf")` with `pol_order_high=60` does;
//! issue 13 target: at least 10× faster, measured side by side by
//! `benches/poles_vs_sdypy.sh`), with least squares and with total least
//! squares, with the Aberth and the companion-matrix root solver, and the whole
//! estimate (sweep, stabilisation, selection, LSFD).

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use tyrefit::identify::poles::lscf::{sweep, LscfOptions};
use tyrefit::identify::poles::{estimate, Denominator, PoleSettings, RootSolver};
use tyrefit::io::{load_all, LoadOptions};

fn bench(c: &mut Criterion) {
    let frfs = load_all(
        Path::new("measurements/pyuff_hist_measurement_uff58_frf.uff"),
        &LoadOptions::default(),
    )
    .unwrap();
    let idx: Vec<usize> = (10..1000).collect();
    let freq = frfs[0].select(&idx).frequency_hz().to_vec();
    let values: Vec<_> = frfs
        .iter()
        .map(|f| f.select(&idx).mobility().unwrap().values().to_vec())
        .collect();
    let mut g = c.benchmark_group("poles_beam_3x990");
    g.sample_size(20);
    g.measurement_time(Duration::from_secs(4));
    for (name, roots, denominator) in [
        (
            "lscf_order120_tls_aberth",
            RootSolver::Aberth,
            Denominator::Tls,
        ),
        (
            "lscf_order120_ls_aberth",
            RootSolver::Aberth,
            Denominator::Ls,
        ),
        (
            "lscf_order120_ls_companion",
            RootSolver::Companion,
            Denominator::Ls,
        ),
    ] {
        let options = LscfOptions {
            max_order: 120,
            roots,
            denominator,
        };
        g.bench_function(name, |b| {
            b.iter(|| sweep(std::hint::black_box(&freq), &values, &options).unwrap())
        });
    }
    let settings = PoleSettings {
        band_hz: Some((10.0, 999.0)),
        max_order: 120,
        ..PoleSettings::default()
    };
    g.bench_function("estimate_order120", |b| {
        b.iter(|| estimate(std::hint::black_box(&frfs), &settings).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
