//! Bench binary for `benches/poles_vs_sdypy.py`: the LSCF sweep and the
//! whole estimate of `tyrefit poles` on the measured beam
//! (`measurements/pyuff_hist_measurement_uff58_frf.uff`, 3 accelerance FRFs,
//! lines 10…999 Hz, orders 2…120 — sdypy-EMA's `pol_order_high=60`), best of
//! N runs of each, wall clock, one thread.
//!
//! `cargo run --release --example poles_bench [N]` prints one line per case:
//! `<case> <best seconds>`.

use std::path::Path;
use std::time::Instant;

use tyrefit::identify::poles::lscf::{sweep, LscfOptions};
use tyrefit::identify::poles::{estimate, Denominator, PoleSettings, RootSolver};
use tyrefit::io::{load_all, LoadOptions};

fn best(reps: usize, mut f: impl FnMut()) -> f64 {
    (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("measurements/pyuff_hist_measurement_uff58_frf.uff");
    let frfs = load_all(&path, &LoadOptions::default()).expect("the beam file loads");
    let idx: Vec<usize> = (10..1000).collect();
    let freq = frfs[0].select(&idx).frequency_hz().to_vec();
    let values: Vec<_> = frfs
        .iter()
        .map(|f| {
            f.select(&idx)
                .mobility()
                .expect("no 0 Hz line")
                .values()
                .to_vec()
        })
        .collect();
    for (name, denominator) in [("lscf_tls", Denominator::Tls), ("lscf_ls", Denominator::Ls)] {
        let options = LscfOptions {
            max_order: 120,
            roots: RootSolver::Aberth,
            denominator,
        };
        let t = best(reps, || {
            std::hint::black_box(sweep(&freq, &values, &options).expect("sweep"));
        });
        println!("{name} {t:.6e}");
    }
    let settings = PoleSettings {
        band_hz: Some((10.0, 999.0)),
        max_order: 120,
        ..PoleSettings::default()
    };
    let t = best(reps, || {
        std::hint::black_box(estimate(&frfs, &settings).expect("estimate"));
    });
    println!("estimate {t:.6e}");
    let t = best(reps, || {
        std::hint::black_box(load_all(&path, &LoadOptions::default()).expect("load"));
    });
    println!("load {t:.6e}");
}
