//! Issue 10: random plates inside the issue's ranges, fitted from the tyre's
//! geometry, m″ and s with the bending, tensions and loss factors free.

mod common;

use common::*;
use tyrefit::identify::FitOptions;
use tyrefit::model::ModelKind;
use tyrefit::tyre::TyreDescription;

/// Fit one random plate the issue's way; returns the worst relative errors
/// (stiffnesses/tensions, loss factors) and the rms.
fn fit_case(
    truth: &tyrefit::model::Parameters,
    noise: f64,
    seed: u64,
) -> (f64, f64, f64, tyrefit::identify::FitOutcome) {
    let data = mobility_with_noise(&plate_model(truth), &plate_grid(), noise, seed);
    let tyre = TyreDescription::from_sections(&[("plate", &subset(truth, &PLATE_GIVEN))]);
    let opts = FitOptions {
        free: Some(PLATE_FREE.iter().map(|s| s.to_string()).collect()),
        ..FitOptions::default()
    };
    let out = tyrefit::identify::fit(ModelKind::Plate, Some(&data), &tyre, &opts).unwrap();
    let (mut stiff, mut loss) = (0.0f64, 0.0f64);
    for k in PLATE_FREE {
        let e = rel(out.parameters[k], truth[k]);
        if k.starts_with("eta") {
            loss = loss.max(e);
        } else {
            stiff = stiff.max(e);
        }
    }
    let rms = out.residuals.as_ref().unwrap().rms_db;
    (stiff, loss, rms, out)
}

/// Issue 10's acceptance: 30 noise-free random plates (seeded), every free
/// parameter within 1 % (loss factors 5 %), rms < 0.05 dB, in every case.
#[test]
fn random_plates_noise_free_are_recovered() {
    let mut rng = SplitMix(10);
    let (mut ws, mut wl, mut wr) = (0.0f64, 0.0f64, 0.0f64);
    for case in 0..30 {
        let truth = random_plate(&mut rng);
        let (s, l, r, out) = fit_case(&truth, 0.0, 0);
        assert!(
            s < 0.01 && l < 0.05 && r < 0.05,
            "case {case}: stiffness {s:.2e}, loss {l:.2e}, rms {r:.3} dB\n{:?}\n{:?}",
            out.parameters,
            out.notes
        );
        assert!(
            out.convergence.converged,
            "case {case}: {:?}",
            out.convergence
        );
        let search = out.search.as_ref().expect("search record");
        assert!(
            search.ambiguous.is_empty(),
            "case {case}: {:?}",
            search.ambiguous
        );
        assert!(
            !out.notes.iter().any(|n| n.starts_with("suspect minimum")),
            "case {case}: {:?}",
            out.notes
        );
        (ws, wl, wr) = (ws.max(s), wl.max(l), wr.max(r));
    }
    println!("noise-free plates: worst stiffness/tension {ws:.2e}, loss factor {wl:.2e}, rms {wr:.2e} dB");
}

/// The same 30 plates with 2 % complex noise: within 5 % (loss factors 20 %),
/// and the residual at the data's own noise floor (no `suspect minimum`).
#[test]
fn random_plates_with_two_percent_noise_are_recovered() {
    let mut rng = SplitMix(10);
    let (mut ws, mut wl) = (0.0f64, 0.0f64);
    for case in 0..30 {
        let truth = random_plate(&mut rng);
        let (s, l, r, out) = fit_case(&truth, 0.02, 100 + case);
        assert!(
            s < 0.05 && l < 0.2,
            "case {case}: stiffness {s:.2e}, loss {l:.2e}, rms {r:.3} dB\n{:?}",
            out.notes
        );
        let floor = out.search.as_ref().unwrap().noise_floor_db.unwrap();
        // 2 % complex noise is 20/ln 10 · 0.02/√2 ≈ 0.12 dB of level scatter
        assert!(
            (floor / 0.123 - 1.0).abs() < 0.15,
            "case {case}: floor {floor}"
        );
        assert!(
            !out.notes.iter().any(|n| n.starts_with("suspect minimum")),
            "case {case}: {:?}",
            out.notes
        );
        (ws, wl) = (ws.max(s), wl.max(l));
    }
    println!("2 % noise plates: worst stiffness/tension {ws:.2e}, loss factor {wl:.2e}");
}

/// Reproduction (prints a table): `cargo test --release --test plate_global -- --ignored --nocapture`.
#[test]
#[ignore]
fn reproduce_issue_10() {
    let n: usize = std::env::var("CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let mut rng = SplitMix(seed);
    let f = plate_grid();
    let mut bad = 0;
    for case in 0..n {
        let truth = random_plate(&mut rng);
        let t0 = std::time::Instant::now();
        let data = mobility_with_noise(&plate_model(&truth), &f, 0.0, 0);
        let tgen = t0.elapsed().as_secs_f64();
        let tyre = TyreDescription::from_sections(&[("plate", &subset(&truth, &PLATE_GIVEN))]);
        let opts = FitOptions {
            free: Some(PLATE_FREE.iter().map(|s| s.to_string()).collect()),
            ..FitOptions::default()
        };
        let t1 = std::time::Instant::now();
        let out = tyrefit::identify::fit(ModelKind::Plate, Some(&data), &tyre, &opts).unwrap();
        let tfit = t1.elapsed().as_secs_f64();
        let rms = out.residuals.as_ref().unwrap().rms_db;
        let errs: Vec<String> = PLATE_FREE
            .iter()
            .map(|k| {
                format!(
                    "{k}={:+.1}%",
                    100.0 * (out.parameters[*k] / truth[*k] - 1.0)
                )
            })
            .collect();
        let worst = PLATE_FREE
            .iter()
            .map(|k| rel(out.parameters[*k], truth[*k]))
            .fold(0.0, f64::max);
        if rms > 0.05 || worst > 0.05 {
            bad += 1;
        }
        println!(
            "case {case:2}: rms {rms:.3} dB conv {} it {} ({}) gen {tgen:.2}s fit {tfit:.2}s {}",
            out.convergence.converged,
            out.convergence.iterations,
            out.convergence.reason,
            errs.join(" ")
        );
    }
    println!("{bad} of {n} fits wrong");
}
