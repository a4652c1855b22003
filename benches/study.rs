//! Study speed, as a bench binary (`cargo bench --bench study`; each case
//! takes minutes, too long for criterion's ten samples):
//!
//! * `study`: the harmonic study of the shipped smooth 165/70R13
//!   (`measurements/165-70R13.toml`) at the paper's 7 pressures (0–3 bar)
//!   × 500 frequencies (20–2016 Hz), the ring and the plate fitted at each
//!   pressure with their reports — the target is < 3 min on 2 cores;
//! * `prestress`: one periodic sweep (N = the file's 240 sectors, 500
//!   frequencies) unstressed and inflated to 2 bar (nonlinear static solve,
//!   K + K_σ − L; model construction in both), alternating, `--runs` times
//!   each — the target is < 30 % overhead.
//!
//! `cargo bench --bench study -- study` or `-- prestress` runs one case;
//! `--runs N` (default 3) the prestress repetitions. Prints wall and CPU
//! time (user + system of the whole process, from /proc/self/stat; the
//! machine may be shared: note its load, printed from /proc/loadavg).

use std::path::Path;
use std::time::Instant;

use tyrefit::fe::config::compute_with;
use tyrefit::fe::{FeConfig, Method, PrestressMethod};
use tyrefit::study::{StudyRequest, PAPER_PRESSURES_BAR};
use tyrefit::tyre::TyreDescription;

const TYRE: &str = "measurements/165-70R13.toml";

/// CPU seconds (user + system) of this process so far, all threads; None
/// where /proc is not available. Clock ticks of 1/100 s (Linux's USER_HZ).
fn cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the `(comm)`: state is field 3, utime 14, stime 15
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// Wall and CPU seconds of `f`.
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let c0 = cpu_seconds().unwrap_or(f64::NAN);
    let t0 = Instant::now();
    let r = f();
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds().unwrap_or(f64::NAN) - c0;
    (r, wall, cpu)
}

fn frequencies() -> Vec<f64> {
    (0..500).map(|i| 20.0 + 4.0 * i as f64).collect()
}

fn study_case() {
    let tyre = TyreDescription::load(Path::new(TYRE)).expect("tyre file");
    let dir = tempfile::tempdir().expect("temporary directory");
    let req = StudyRequest::new(tyre, PAPER_PRESSURES_BAR.to_vec(), dir.path())
        .method(Method::Harmonic)
        .frequency_hz(frequencies());
    println!("study: load before {}", load());
    let (r, wall, cpu) = timed(|| req.run(&|_| {}).expect("study"));
    for p in &r.points {
        println!(
            "  {:>4} bar: FE {:6.2} s (static {:.2} s), fits {:6.2} s, {}",
            p.pressure_bar,
            p.fe_seconds,
            p.prestress_seconds,
            p.fit_seconds,
            p.status.as_str()
        );
    }
    println!(
        "study harmonic 7 pressures × 500 frequencies, ring + plate: {wall:.1} s wall, {cpu:.1} s CPU (target < 180 s); load after {}",
        load()
    );
}

fn prestress_case(runs: usize) {
    let tyre = TyreDescription::load(Path::new(TYRE)).expect("tyre file");
    let mut config = FeConfig::from_tyre(&tyre).expect("[fe]");
    config.receiver = None;
    config.prestress.method = PrestressMethod::Nonlinear;
    let mesh = config.mesh(false).expect("mesh");
    let f = frequencies();
    println!(
        "prestress: periodic N = {}, 500 frequencies; load before {}",
        config.sectors,
        load()
    );
    let mut plain = Vec::new();
    let mut inflated = Vec::new();
    for run in 0..runs {
        for pressure_pa in [0.0, 2.0e5] {
            let mut c = config.clone();
            c.pressure_pa = pressure_pa;
            let (_, wall, cpu) = timed(|| {
                let state = c.prestress_state(&mesh).expect("static solve");
                compute_with(&c, &mesh, Method::Periodic, &f, state.as_ref()).expect("sweep")
            });
            println!(
                "  run {run}: {} bar: {wall:.1} s wall, {cpu:.1} s CPU",
                pressure_pa / 1e5
            );
            if pressure_pa == 0.0 {
                plain.push((wall, cpu));
            } else {
                inflated.push((wall, cpu));
            }
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (mut pw, mut pc): (Vec<f64>, Vec<f64>) = plain.into_iter().unzip();
    let (mut iw, mut ic): (Vec<f64>, Vec<f64>) = inflated.into_iter().unzip();
    let (pw, pc, iw, ic) = (
        median(&mut pw),
        median(&mut pc),
        median(&mut iw),
        median(&mut ic),
    );
    println!(
        "prestress overhead (medians of {runs}): wall {pw:.1} → {iw:.1} s ({:+.0} %), CPU {pc:.1} → {ic:.1} s ({:+.0} %) (target < 30 %); load after {}",
        100.0 * (iw / pw - 1.0),
        100.0 * (ic / pc - 1.0),
        load()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let runs = args
        .iter()
        .position(|a| a == "--runs")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let named: Vec<&str> = args
        .iter()
        .map(String::as_str)
        .filter(|a| *a == "study" || *a == "prestress")
        .collect();
    if named.is_empty() || named.contains(&"study") {
        study_case();
    }
    if named.is_empty() || named.contains(&"prestress") {
        prestress_case(runs);
    }
}
