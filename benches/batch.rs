//! A batch of 100 files × 3 200 lines with `--model ring` (issue 6 target:
//! under 3 s wall on 2 cores): the shipped 3 200-line synthetic ring mobility
//! (`measurements/ring_2.0bar_synthetic.csv`) copied under 100 names carrying
//! pressures 1.0–3.0 bar, fitted and reported by `tyrefit::batch::run`
//! (progress bar off; every report, summary, trend and index written).

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use tyrefit::batch::{run, BatchSettings};
use tyrefit::identify::FitOptions;
use tyrefit::io::LoadOptions;
use tyrefit::model::ModelKind;

fn bench_batch(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = root.join("measurements/ring_2.0bar_synthetic.csv");
    let tmp = tempfile::tempdir().expect("temp dir");
    let files: Vec<PathBuf> = (0..100)
        .map(|i| {
            let p = 1.0 + 2.0 * i as f64 / 99.0;
            let f = tmp.path().join(format!("tyre{i:03}_{p:.3}bar.csv"));
            std::fs::copy(&src, &f).expect("copy sample");
            f
        })
        .collect();
    let settings = BatchSettings {
        model: ModelKind::Ring,
        tyre: root.join("measurements/165-70R13.toml"),
        manifest: None,
        files,
        out: tmp.path().join("out"),
        fit: FitOptions::default(),
        load: LoadOptions::default(),
        progress: false,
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
        .measurement_time(Duration::from_secs(30));
    g.bench_function("ring_100_files_x_3200_lines", |b| {
        b.iter(|| run(&settings).expect("batch runs"))
    });
    g.finish();
}

criterion_group!(benches, bench_batch);
criterion_main!(benches);
