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

/// Timing probe: `cargo test --release --test plate_global probe -- --ignored --nocapture`.
#[test]
#[ignore]
fn probe_evaluation_cost() {
    use tyrefit::model::MobilityModel;
    let mut rng = SplitMix(10);
    let truth = random_plate(&mut rng);
    let m = plate_model(&truth);
    for step in [1usize, 4, 8, 16] {
        let f: Vec<f64> = (50..=3000).step_by(step).map(|i| i as f64).collect();
        let t = std::time::Instant::now();
        for _ in 0..20 {
            std::hint::black_box(m.mobility(&f));
        }
        println!(
            "{} lines: {:.2} ms",
            f.len(),
            t.elapsed().as_secs_f64() * 1e3 / 20.0
        );
    }
    let f: Vec<f64> = (50..=2000).step_by(4).map(|i| i as f64).collect();
    let t = std::time::Instant::now();
    for _ in 0..20 {
        std::hint::black_box(m.mobility(&f));
    }
    println!(
        "{} lines to 2 kHz: {:.2} ms",
        f.len(),
        t.elapsed().as_secs_f64() * 1e3 / 20.0
    );
}

/// Which order assignments reach the truth: `cargo test --release --test plate_global orders_probe -- --ignored --nocapture`.
#[test]
#[ignore]
fn orders_probe() {
    let mut rng = SplitMix(10);
    let f = plate_grid();
    for case in 0..4 {
        let truth = random_plate(&mut rng);
        if case == 0 {
            continue;
        }
        let data = mobility_with_noise(&plate_model(&truth), &f, 0.0, 0);
        let tyre = TyreDescription::from_sections(&[("plate", &subset(&truth, &PLATE_GIVEN))]);
        let base = FitOptions {
            free: Some(PLATE_FREE.iter().map(|s| s.to_string()).collect()),
            ..FitOptions::default()
        };
        let out = tyrefit::identify::fit(ModelKind::Plate, Some(&data), &tyre, &base).unwrap();
        let t = out.steps.iter().find(|s| s["step"] == "tensions").unwrap();
        println!(
            "case {case}: peaks {} orders {}",
            t["resonances_hz"], t["orders"]
        );
        let m = plate_model(&truth);
        let modes: Vec<String> = (0..8)
            .map(|k| format!("{:.1}", m.eigenfrequency(k, 1).0))
            .collect();
        println!("   true n=1 modes m=0..7: {}", modes.join(" "));
        let npk = t["orders"].as_array().unwrap().len();
        let mut variants: Vec<Vec<i64>> = Vec::new();
        for k in 0..3 {
            variants.push((0..npk as i64).map(|i| i + k).collect());
        }
        for j in 0..npk {
            variants.push(
                (0..npk as i64)
                    .map(|i| if i as usize > j { i + 1 } else { i })
                    .collect(),
            );
        }
        for v in variants {
            let opts = FitOptions {
                orders: Some(v.clone()),
                ..base.clone()
            };
            let o = tyrefit::identify::fit(ModelKind::Plate, Some(&data), &tyre, &opts).unwrap();
            let est = &o.estimate.as_ref().unwrap().parameters;
            println!(
                "   orders {v:?}: est T0x {:+.1}% T0y {:+.1}% -> rms {:.3} T0x {:+.1}%",
                100.0 * (est["t0x_n_m"] / truth["t0x_n_m"] - 1.0),
                100.0 * (est["t0y_n_m"] / truth["t0y_n_m"] - 1.0),
                o.residuals.as_ref().unwrap().rms_db,
                100.0 * (o.parameters["t0x_n_m"] / truth["t0x_n_m"] - 1.0)
            );
        }
    }
}

/// Alternative order lists for `k` peaks whose default assignment is 0, 1, 2, …
fn order_variants(k: usize) -> Vec<Vec<i64>> {
    let mut v: Vec<Vec<i64>> = Vec::new();
    let k = k as i64;
    for m0 in 0..3 {
        for g in 1..5 {
            v.push(
                (0..k)
                    .map(|i| if i == 0 { m0 } else { m0 + g + i - 1 })
                    .collect(),
            );
        }
    }
    for j in 1..k {
        for extra in 1..3 {
            v.push((0..k).map(|i| if i >= j { i + extra } else { i }).collect());
        }
    }
    let mut out: Vec<Vec<i64>> = Vec::new();
    for o in v {
        if !out.contains(&o) {
            out.push(o);
        }
    }
    out
}

fn tension_start(est: &tyrefit::model::Parameters, peaks: &[f64], orders: &[i64]) -> (f64, f64) {
    use std::f64::consts::PI;
    let (lx, ly, mpp) = (est["lx_m"], est["ly_m"], est["mass_per_area_kg_m2"]);
    let (bx, by) = (est["bx_n_m"], est["by_n_m"]);
    let bxy = (bx * by).sqrt();
    let ky = PI / ly;
    let rows: Vec<(f64, f64, f64)> = peaks
        .iter()
        .zip(orders)
        .map(|(f, m)| {
            let w = 2.0 * PI * f;
            let scale = mpp * w * w;
            let kx = 2.0 * PI * *m as f64 / lx;
            let (kx2, ky2) = (kx * kx, ky * ky);
            let bend = bx * kx2 * kx2 + 2.0 * bxy * kx2 * ky2 + by * ky2 * ky2;
            (
                kx2 / scale,
                ky2 / scale,
                (scale - bend - est["s_n_m3"]) / scale,
            )
        })
        .collect();
    let (t0x, t0y, rank) = tyrefit::identify::plate::nnls_tensions(&rows, est["t0y_n_m"]);
    if rank == 1 {
        (t0y, t0y)
    } else {
        (t0x, t0y)
    }
}

/// Prototype of the global stage on the plate: `cargo test --release --test plate_global prototype -- --ignored --nocapture`.
#[test]
#[ignore]
fn prototype_global() {
    use tyrefit::identify::search::{
        self, FreeParameter, LevelData, NamedStart, Problem, SearchOptions,
    };
    let n: usize = std::env::var("CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let seed: u64 = std::env::var("SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10);
    let starts: usize = std::env::var("STARTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(16);
    let fine_lines: usize = std::env::var("FINE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(800);
    let noise: f64 = std::env::var("NOISE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let mut rng = SplitMix(seed);
    let f = plate_grid();
    let mut bad = 0;
    let mut total = 0.0;
    for case in 0..n {
        let truth = random_plate(&mut rng);
        let data = mobility_with_noise(&plate_model(&truth), &f, noise, 1000 + case as u64);
        let tyre = TyreDescription::from_sections(&[("plate", &subset(&truth, &PLATE_GIVEN))]);
        let opts = FitOptions {
            free: Some(PLATE_FREE.iter().map(|s| s.to_string()).collect()),
            refine: false,
            ..FitOptions::default()
        };
        let t0 = std::time::Instant::now();
        let out = tyrefit::identify::fit(ModelKind::Plate, Some(&data), &tyre, &opts).unwrap();
        let est = out.estimate.as_ref().unwrap().parameters.clone();
        let t = out.steps.iter().find(|s| s["step"] == "tensions").unwrap();
        let peaks: Vec<f64> = t["resonances_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let band = (50.0, 3000.0);
        let yb = data.band(band.0, band.1).unwrap();
        let all = LevelData::new(&yb.frequency_hz, &yb.values, None);
        let fine = all.uniform(fine_lines);
        let screen = all.logarithmic(search::SCREEN_LINES);
        let free: Vec<FreeParameter> = PLATE_FREE
            .iter()
            .map(|k| {
                FreeParameter::new(k, Some(est[*k]))
                    .unwrap()
                    .around(est[*k], 10.0)
            })
            .collect();
        let mut named = vec![NamedStart {
            label: "procedure estimate".into(),
            values: PLATE_FREE.iter().map(|k| est[*k]).collect(),
        }];
        for o in order_variants(peaks.len()) {
            let (tx, ty) = tension_start(&est, &peaks, &o);
            let mut p = est.clone();
            p.insert("t0x_n_m".into(), tx.max(1e3));
            p.insert("t0y_n_m".into(), ty.max(1e3));
            named.push(NamedStart {
                label: format!("orders {o:?}"),
                values: PLATE_FREE.iter().map(|k| p[*k]).collect(),
            });
        }
        let mut e = est.clone();
        e.remove("bxy_n_m");
        let model = plate_model(&e);
        let floor = tyrefit::identify::search::noise::noise_floor_db(&all.level_db);
        let problem = Problem {
            model: &model,
            free: &free,
            screen: &screen,
            fine: &fine,
            noise_floor_db: floor,
        };
        let res = search::run(
            &problem,
            &named,
            &SearchOptions {
                starts,
                seed: 1,
                ambiguity_db: 0.1,
            },
        )
        .unwrap();
        let dt = t0.elapsed().as_secs_f64();
        total += dt;
        let p = res.model.parameters();
        let worst = PLATE_FREE
            .iter()
            .map(|k| rel(p[*k], truth[*k]))
            .fold(0.0, f64::max);
        let rms = res.summary.minima[0].rms_db;
        let ok = if noise == 0.0 {
            rms < 0.05 && worst < 0.01
        } else {
            worst < 0.2
        };
        if !ok {
            bad += 1;
        }
        println!("   conv {:?}", res.lsq.convergence);
        println!(
            "case {case:2}: {} rms {rms:.4} worst {:.2e} t {dt:.2}s named {} refined {} polished {} best `{}` minima {:?} amb {:?}",
            if ok { "ok " } else { "BAD" },
            worst,
            res.summary.named_starts,
            res.summary.refined,
            res.summary.polished,
            res.summary.best_start,
            res.summary.minima.iter().map(|m| (m.rms_db * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
            res.summary.ambiguous.iter().map(|a| a.key.as_str()).collect::<Vec<_>>()
        );
    }
    println!("{bad} of {n} bad, mean time {:.2}s", total / n as f64);
}
