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

/// Per case of [`run_cases`]: worst relative errors (stiffnesses/masses, loss
/// factors), rms (dB), and the ambiguous keys with whether the truth lies in
/// their reported ranges.
struct CaseResult {
    stiff: f64,
    loss: f64,
    rms: f64,
    ambiguous: Vec<(String, bool)>,
    notes: Vec<String>,
}

fn fit_ring(
    truth: &tyrefit::model::Parameters,
    free: &[&str],
    noise: f64,
    seed: u64,
) -> CaseResult {
    let data = mobility_with_noise(&ring_model(truth), &ring_grid(), noise, seed);
    let tyre = TyreDescription::from_sections(&[("ring", &subset(truth, &RING_GIVEN))]);
    let opts = FitOptions {
        free: Some(free.iter().map(|s| s.to_string()).collect()),
        band_hz: Some((5.0, 600.0)),
        ..FitOptions::default()
    };
    let out = tyrefit::identify::fit(ModelKind::Ring, Some(&data), &tyre, &opts).unwrap();
    let (mut stiff, mut loss) = (0.0f64, 0.0f64);
    for k in free.iter().chain(LOSS.iter()) {
        let e = rel(out.parameters[*k], truth[*k]);
        if k.starts_with("eta") {
            loss = loss.max(e);
        } else {
            stiff = stiff.max(e);
        }
    }
    let s = out.search.as_ref().expect("search record");
    let ambiguous = s
        .ambiguous
        .iter()
        .map(|a| {
            let t = truth[&a.key];
            (
                a.key.clone(),
                a.range.0 * 0.99 <= t && t <= a.range.1 * 1.01,
            )
        })
        .collect();
    CaseResult {
        stiff,
        loss,
        rms: out.residuals.as_ref().unwrap().rms_db,
        ambiguous,
        notes: out.notes,
    }
}

const KR_KT: [&str; 2] = ["kr_n_m2", "ktheta_n_m2"];
const FOUR: [&str; 4] = ["kr_n_m2", "ktheta_n_m2", "mass_per_length_kg_m", "ei_n_m2"];

/// Issue 10's acceptance for the ring: 30 seeded rings, kr, kθ and the three
/// loss factors free, noise-free (1 %, 5 %, rms < 0.05 dB) and with 2 % complex
/// noise (5 %, 20 %).
#[test]
fn random_rings_kr_ktheta_eta_are_recovered() {
    for (noise, tol_s, tol_l) in [(0.0, 0.01, 0.05), (0.02, 0.05, 0.2)] {
        let mut rng = SplitMix(11);
        let (mut ws, mut wl) = (0.0f64, 0.0f64);
        for case in 0..30 {
            let truth = random_ring(&mut rng);
            let r = fit_ring(&truth, &KR_KT, noise, 500 + case);
            assert!(
                r.stiff < tol_s && r.loss < tol_l && (noise > 0.0 || r.rms < 0.05),
                "noise {noise}, case {case}: {:.2e} {:.2e} rms {:.3}\n{:?}",
                r.stiff,
                r.loss,
                r.rms,
                r.notes
            );
            assert!(r.ambiguous.is_empty(), "case {case}: {:?}", r.ambiguous);
            (ws, wl) = (ws.max(r.stiff), wl.max(r.loss));
        }
        println!("rings kr, kθ, η, noise {noise}: worst stiffness {ws:.2e}, loss factor {wl:.2e}");
    }
}

/// With ρA and EI free as well: every case is recovered within the tolerances
/// or flagged ambiguous with the true value inside the reported range — never
/// silently wrong. Prints how often it is ambiguous.
#[test]
fn random_rings_with_mass_and_bending_free_are_recovered_or_flagged() {
    for (noise, tol_s, tol_l) in [(0.0, 0.01, 0.05), (0.02, 0.05, 0.2)] {
        let mut rng = SplitMix(12);
        let (mut ws, mut wl, mut amb) = (0.0f64, 0.0f64, 0);
        for case in 0..30 {
            let truth = random_ring(&mut rng);
            let r = fit_ring(&truth, &FOUR, noise, 900 + case);
            if !r.ambiguous.is_empty() {
                amb += 1;
                assert!(
                    r.ambiguous.iter().all(|(_, inside)| *inside),
                    "noise {noise}, case {case}: truth outside the ambiguity range {:?}",
                    r.ambiguous
                );
                continue;
            }
            assert!(
                r.stiff < tol_s && r.loss < tol_l && (noise > 0.0 || r.rms < 0.05),
                "noise {noise}, case {case}: {:.2e} {:.2e} rms {:.3}, not flagged\n{:?}",
                r.stiff,
                r.loss,
                r.rms,
                r.notes
            );
            (ws, wl) = (ws.max(r.stiff), wl.max(r.loss));
        }
        println!(
            "rings kr, kθ, ρA, EI, η, noise {noise}: {amb} of 30 ambiguous; the others: worst stiffness/mass {ws:.2e}, loss factor {wl:.2e}"
        );
    }
}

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
