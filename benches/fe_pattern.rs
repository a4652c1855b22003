//! FE speed on a tread pattern (docs/materials.md §5.2): the periodic sweep
//! of the patterned 165/70R13 (`[fe.pattern]` of the shipped
//! `measurements/165-70R13.toml`: 60 pitches, lateral grooves cut from a
//! sector of 5 quadratic θ-elements per pitch, with the circumferential
//! grooves — `tyrefit fe --pattern --grooved`), 500 frequencies 20–2000 Hz,
//! modal solver, unstressed (the shipped `fe_165-70R13_patterned.csv`).
//!
//! One sweep takes minutes, so this is a bench binary, not a criterion
//! group (criterion's minimum of 10 samples would be half an hour): it runs
//! the sweep `--runs` times (default 1) and prints, per run, the wall time
//! and the process CPU time (user + system of every thread, from
//! `/proc/self/stat`) of the model construction and of the sweep, the DOF
//! count per sector (one pitch, after the Bloch condition ties its right
//! face to its left) and the machine load (`/proc/loadavg`) before and
//! after. Target (issue 14): < 3 min wall on 2 cores.
//!
//!     cargo bench --bench fe_pattern [-- --runs 3] [-- --frequencies 500]
//!         [-- --pitches 60] [-- --pressure-pa 2e5]
//!
//! `--pressure-pa P` adds the pitch's linear 3D inflation pre-stress
//! (docs/prestress.md §5.1) and times its static solve.

use std::path::Path;
use std::time::Instant;

use tyrefit::fe::config::{compute_sector_with, pitch_prestress};
use tyrefit::fe::{FeConfig, Method, PrestressMethod};
use tyrefit::tyre::TyreDescription;

/// Options from the command line (unknown ones, such as cargo's `--bench`,
/// are ignored).
struct Options {
    runs: usize,
    frequencies: usize,
    pitches: Option<usize>,
    pressure_pa: f64,
}

fn options() -> Options {
    let mut o = Options {
        runs: 1,
        frequencies: 500,
        pitches: None,
        pressure_pa: 0.0,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let value = || {
            args.get(i + 1)
                .unwrap_or_else(|| panic!("{} needs a value", args[i]))
                .clone()
        };
        match args[i].as_str() {
            "--runs" => o.runs = value().parse().expect("--runs: an integer"),
            "--frequencies" => o.frequencies = value().parse().expect("--frequencies: an integer"),
            "--pitches" => o.pitches = Some(value().parse().expect("--pitches: an integer")),
            "--pressure-pa" => o.pressure_pa = value().parse().expect("--pressure-pa: a number"),
            _ => {
                i += 1;
                continue;
            }
        }
        i += 2;
    }
    o
}

/// Process CPU time (user + system, all threads), s.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").expect("/proc/self/stat");
    // the fields after the command name in parentheses: state is field 3,
    // utime field 14 and stime field 15 (clock ticks)
    let rest = &stat[stat.rfind(')').expect("stat format") + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f[11].parse::<f64>().expect("utime") + f[12].parse::<f64>().expect("stime");
    ticks / clock_ticks_per_second()
}

fn clock_ticks_per_second() -> f64 {
    std::process::Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(100.0)
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

fn main() {
    let o = options();
    let tyre = TyreDescription::load(Path::new("measurements/165-70R13.toml")).expect("tyre file");
    let mut cfg = FeConfig::from_tyre(&tyre).expect("[fe] section");
    if let (Some(n), Some(p)) = (o.pitches, cfg.pattern.as_mut()) {
        p.pitches = n;
    }
    cfg.pressure_pa = o.pressure_pa;
    cfg.prestress.method = PrestressMethod::Linear;
    let nf = o.frequencies.max(2);
    let freqs: Vec<f64> = (0..nf)
        .map(|i| 20.0 + 1980.0 * i as f64 / (nf - 1) as f64)
        .collect();
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    for run in 1..=o.runs {
        let (load0, w0, c0) = (load(), Instant::now(), cpu_seconds());
        let (sm, _) = cfg.pattern_sector_mesh(true).expect("pitch mesh");
        let state = pitch_prestress(&cfg, &sm).expect("pre-stress");
        let (w1, c1) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
        let (n, dofs, elements) = (sm.sectors, sm.cell_dof_count(), sm.elements.len());
        let r = compute_sector_with(&cfg, sm, Method::Periodic, &freqs, &state).expect("sweep");
        let (w, c) = (w0.elapsed().as_secs_f64(), cpu_seconds() - c0);
        println!(
            "fe_pattern run {run}: patterned + grooved 165/70R13, N = {n} pitches, {elements} elements \
             (27-node) and {dofs} DOFs per sector ({} in the full ring), {} harmonics, {nf} frequencies \
             20–2000 Hz, pressure {} Pa: pitch mesh{} {w1:.2} s wall / {c1:.2} s CPU; total {w:.1} s wall, \
             {c:.1} s CPU ({cores} cores); load {load0} before, {} after",
            n * dofs,
            r.harmonics,
            cfg.pressure_pa,
            if cfg.pressure_pa > 0.0 {
                " + linear pre-stress"
            } else {
                ""
            },
            load()
        );
    }
}
