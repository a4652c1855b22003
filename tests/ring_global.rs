//! Issue 10: random rings inside the ranges (5–600 Hz), fitted with
//! kr, kθ and the loss factors free, and with ρA and EI free as well.

mod common;

use common::*;
use tyrefit::identify::FitOptions;
use tyrefit::model::ModelKind;
use tyrefit::tyre::TyreDescription;

const RING_GIVEN: [&str; 6] = [
    "radius_m",
    "width_m",
    "mass_per_length_kg_m",
    "ea_n",
    "ei_n_m2",
    "pressure_pa",
];
const LOSS: [&str; 3] = ["eta_r", "eta_theta", "eta_belt"];

fn run_cases(free: &[&str], noise: f64, n: usize, seed: u64) {
    let mut rng = SplitMix(seed);
    let f = ring_grid();
    let mut bad = 0;
    for case in 0..n {
        let truth = random_ring(&mut rng);
        let data = mobility_with_noise(&ring_model(&truth), &f, noise, 500 + case as u64);
        let tyre = TyreDescription::from_sections(&[("ring", &subset(&truth, &RING_GIVEN))]);
        let mut all: Vec<String> = free.iter().map(|s| s.to_string()).collect();
        all.extend(LOSS.iter().map(|s| s.to_string()));
        let opts = FitOptions {
            free: Some(free.iter().map(|s| s.to_string()).collect()),
            band_hz: Some((5.0, 600.0)),
            ..FitOptions::default()
        };
        let t = std::time::Instant::now();
        let out = tyrefit::identify::fit(ModelKind::Ring, Some(&data), &tyre, &opts);
        let dt = t.elapsed().as_secs_f64();
        let out = match out {
            Ok(o) => o,
            Err(e) => {
                bad += 1;
                println!("case {case:2}: ERROR {e}");
                continue;
            }
        };
        let rms = out.residuals.as_ref().unwrap().rms_db;
        let errs: Vec<String> = all
            .iter()
            .map(|k| format!("{k}={:+.2}%", 100.0 * (out.parameters[k] / truth[k] - 1.0)))
            .collect();
        let worst = all
            .iter()
            .map(|k| {
                rel(out.parameters[k], truth[k]) / if k.starts_with("eta") { 5.0 } else { 1.0 }
            })
            .fold(0.0, f64::max);
        let ok = if noise == 0.0 {
            rms < 0.05 && worst < 0.01
        } else {
            worst < 0.05
        };
        if !ok {
            bad += 1;
        }
        println!(
            "case {case:2}: {} rms {rms:.4} t {dt:.2}s {}",
            if ok { "ok " } else { "BAD" },
            errs.join(" ")
        );
    }
    println!("{bad} of {n} wrong");
}

/// `cargo test --release --test ring_global reproduce -- --ignored --nocapture`
#[test]
#[ignore]
fn reproduce_ring() {
    let n: usize = std::env::var("CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let noise: f64 = std::env::var("NOISE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    println!("kr, kθ, η free");
    run_cases(&["kr_n_m2", "ktheta_n_m2"], noise, n, 11);
    println!("kr, kθ, ρA, EI, η free");
    run_cases(
        &["kr_n_m2", "ktheta_n_m2", "mass_per_length_kg_m", "ei_n_m2"],
        noise,
        n,
        12,
    );
}
