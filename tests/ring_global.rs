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

/// Prototype of the ring's global stage: `cargo test --release --test ring_global prototype -- --ignored --nocapture`.
#[test]
#[ignore]
fn prototype_ring() {
    use tyrefit::identify::search::{
        self, FreeParameter, LevelData, NamedStart, Problem, SearchOptions,
    };
    let n: usize = std::env::var("CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30);
    let noise: f64 = std::env::var("NOISE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.0);
    let starts: usize = std::env::var("STARTS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(32);
    let five = std::env::var("FIVE").is_ok();
    let mut rng = SplitMix(if five { 12 } else { 11 });
    let f = ring_grid();
    let mut free_keys: Vec<&str> = vec!["kr_n_m2", "ktheta_n_m2"];
    if five {
        free_keys.extend(["mass_per_length_kg_m", "ei_n_m2"]);
    }
    free_keys.extend(LOSS);
    let (mut bad, mut amb, mut total) = (0, 0, 0.0);
    for case in 0..n {
        let truth = random_ring(&mut rng);
        let data = mobility_with_noise(&ring_model(&truth), &f, noise, 500 + case as u64);
        let given = subset(&truth, &RING_GIVEN);
        let tyre = TyreDescription::from_sections(&[("ring", &given)]);
        let t0 = std::time::Instant::now();
        let opts = FitOptions {
            free: Some(
                free_keys
                    .iter()
                    .filter(|k| !k.starts_with("eta"))
                    .map(|s| s.to_string())
                    .collect(),
            ),
            band_hz: Some((5.0, 600.0)),
            refine: false,
            ..FitOptions::default()
        };
        let est = tyrefit::identify::fit(ModelKind::Ring, Some(&data), &tyre, &opts)
            .ok()
            .map(|o| o.estimate.unwrap().parameters);
        let t_est = t0.elapsed().as_secs_f64();
        let mut base = truth.clone();
        for k in &free_keys {
            base.insert(
                k.to_string(),
                est.as_ref()
                    .map_or(given.get(*k).copied().unwrap_or(1e6), |e| e[*k]),
            );
        }
        if est.is_none() {
            base.insert("kr_n_m2".into(), 1e6);
            base.insert("ktheta_n_m2".into(), 5e5);
            for k in LOSS {
                base.insert(k.into(), 0.05);
            }
        }
        let all = LevelData::new(&data.frequency_hz, &data.values, None);
        let fine = all.uniform(400);
        let screen = all.logarithmic(search::SCREEN_LINES);
        let free: Vec<FreeParameter> = free_keys
            .iter()
            .map(|k| {
                FreeParameter::new(k, Some(base[*k]))
                    .unwrap()
                    .around(base[*k], 10.0)
            })
            .collect();
        let named: Vec<NamedStart> = est
            .iter()
            .map(|_| NamedStart {
                label: "resonance estimate".into(),
                values: free_keys.iter().map(|k| base[*k]).collect(),
            })
            .collect();
        let model = ring_model(&base);
        let floor = search::noise::noise_floor_db(&all.level_db);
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
        let worst = free_keys
            .iter()
            .map(|k| rel(p[*k], truth[*k]) / if k.starts_with("eta") { 5.0 } else { 1.0 })
            .fold(0.0, f64::max);
        let rms = res.summary.minima[0].rms_db;
        let ok = if noise == 0.0 {
            rms < 0.05 && worst < 0.01
        } else {
            worst < 0.05
        };
        if !ok {
            bad += 1;
        }
        if !res.summary.ambiguous.is_empty() {
            amb += 1;
        }
        println!(
            "case {case:2}: {} rms {rms:.4} floor {:.4} worst {:.2e} t {dt:.2}s (est {t_est:.2}s) refined {} polished {} best `{}` minima {:?} amb {:?}",
            if ok { "ok " } else { "BAD" },
            floor.unwrap_or(f64::NAN),
            worst,
            res.summary.refined,
            res.summary.polished,
            res.summary.best_start,
            res.summary.minima.iter().map(|m| (m.rms_db * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
            res.summary.ambiguous.iter().map(|a| a.key.as_str()).collect::<Vec<_>>()
        );
    }
    println!(
        "{bad} of {n} bad, {amb} ambiguous, mean time {:.3}s",
        total / n as f64
    );
}

#[test]
#[ignore]
fn probe_slow_ring() {
    use tyrefit::identify::search::{sobol, FreeParameter};
    use tyrefit::model::MobilityModel;
    let mut rng = SplitMix(12);
    let mut truth = random_ring(&mut rng);
    for _ in 0..7 {
        truth = random_ring(&mut rng);
    }
    let f: Vec<f64> = ring_grid().into_iter().step_by(3).collect();
    let keys = [
        "kr_n_m2",
        "ktheta_n_m2",
        "mass_per_length_kg_m",
        "ei_n_m2",
        "eta_r",
        "eta_theta",
        "eta_belt",
    ];
    let free: Vec<FreeParameter> = keys
        .iter()
        .map(|k| {
            FreeParameter::new(k, Some(truth[*k]))
                .unwrap()
                .around(truth[*k], 10.0)
        })
        .collect();
    for (i, u) in sobol::sobol_points(7, 32, 1).unwrap().iter().enumerate() {
        let mut p = truth.clone();
        for (fp, u) in free.iter().zip(u) {
            p.insert(fp.key.clone(), fp.design_value(*u));
        }
        let m = ring_model(&p);
        let t = std::time::Instant::now();
        let y = m.mobility(&f);
        let cf = m.receptance_closed_form(&f).is_some();
        println!(
            "{i:2}: {:.1} ms closed form {cf} finite {} {:?}",
            t.elapsed().as_secs_f64() * 1e3,
            y.iter().all(|v| v.norm().is_finite()),
            keys.iter()
                .map(|k| format!("{:.3e}", p[*k]))
                .collect::<Vec<_>>()
        );
    }
}
