//! Ring identification (docs/ring.md §2.1): round trips simulate → fit, the closed form as
//! oracle, robust mode assignment, the `--resonances` path and honest failures.

use std::f64::consts::PI;

use num_complex::Complex64;
use tyrefit::identify::assign::{self, Target};
use tyrefit::identify::ring::{fit, physical_two_resonance_roots};
use tyrefit::identify::FitOptions;
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};
use tyrefit::tyre::TyreDescription;
use tyrefit::{Frf, Quantity};

/// SplitMix64: a small seeded generator for reproducible noise.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Standard normal (Box–Muller).
    fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

fn given() -> Parameters {
    [
        ("radius_m", 0.275),
        ("width_m", 0.165),
        ("mass_per_length_kg_m", 1.815),
        ("ea_n", 1.32e5),
        ("ei_n_m2", 1.1),
        ("pressure_pa", 2e5),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect()
}

fn truth(eta: f64) -> RingModel {
    let mut p = given();
    p.insert("kr_n_m2".into(), 1.244e6);
    p.insert("ktheta_n_m2".into(), 9.455e5);
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        p.insert(k.into(), eta);
    }
    RingModel::from_parameters(&p, &ModelOptions::default()).unwrap()
}

fn tyre() -> TyreDescription {
    TyreDescription::from_sections(&[("ring", &given())])
}

fn synthetic(eta: f64, noise: f64, seed: u64) -> Frf {
    let f: Vec<f64> = (0..=980).map(|i| 10.0 + 0.5 * i as f64).collect();
    let mut y = truth(eta).mobility(&f);
    let mut rng = SplitMix(seed);
    for v in &mut y {
        // complex noise with relative standard deviation `noise`
        let e = Complex64::new(rng.normal(), rng.normal()) * (noise / 2f64.sqrt());
        *v *= Complex64::new(1.0, 0.0) + e;
    }
    Frf::new(f, y, Quantity::Mobility).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

#[test]
fn round_trip_noise_free_recovers_kr_ktheta() {
    let frf = synthetic(0.05, 0.0, 1);
    let out = fit(Some(&frf), &tyre(), &FitOptions::default()).unwrap();
    let p = &out.parameters;
    assert!(rel(p["kr_n_m2"], 1.244e6) < 1e-3, "{p:?}\n{:?}", out.notes);
    assert!(rel(p["ktheta_n_m2"], 9.455e5) < 1e-3, "{p:?}");
    assert!(out.convergence.converged, "{:?}", out.convergence);
    // the resonance estimate alone is biased by damping, the refinement removes it
    let est = &out.estimate.as_ref().unwrap().parameters;
    assert!(rel(est["kr_n_m2"], 1.244e6) < 0.1, "{est:?}");
    // ... and carries the half-power loss factors the refinement started from
    let lf = out
        .steps
        .iter()
        .find_map(|s| match s {
            tyrefit::identify::Step::LossFactors(l) => Some(l),
            _ => None,
        })
        .unwrap();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        assert_eq!(est[k], lf.used.unwrap(), "{k}");
        assert!(rel(est[k], 0.05) < 0.2, "{k}: {}", est[k]);
    }
    assert!(out.residuals.as_ref().unwrap().rms_db < 0.01);
    // the first matched resonances are the n = 1 and n = 2 lower branches
    let r = &out.resonances;
    assert_eq!((r[0].order, r[0].branch.as_str()), (1, "lower"), "{r:?}");
    assert_eq!((r[1].order, r[1].branch.as_str()), (2, "lower"), "{r:?}");
}

#[test]
fn round_trip_with_one_percent_complex_noise() {
    let frf = synthetic(0.05, 0.01, 42);
    let out = fit(Some(&frf), &tyre(), &FitOptions::default()).unwrap();
    let p = &out.parameters;
    assert!(rel(p["kr_n_m2"], 1.244e6) < 0.02, "{p:?}");
    assert!(rel(p["ktheta_n_m2"], 9.455e5) < 0.02, "{p:?}");
    let se = &out.std_error;
    assert!(
        se["kr_n_m2"] > 0.0 && se["kr_n_m2"] < 0.02 * 1.244e6,
        "{se:?}"
    );
}

/// With exact natural frequencies, the least squares reproduces the closed form (oracle).
#[test]
fn resonance_list_matches_closed_form_oracle() {
    let m = truth(0.0);
    let f1 = m.modes_of_order(1)[0].frequency_hz;
    let f2 = m.modes_of_order(2)[0].frequency_hz;
    let roots = physical_two_resonance_roots(&given(), (1, f1), (2, f2)).unwrap();
    assert_eq!(roots.len(), 1);
    let opts = FitOptions {
        resonances_hz: Some(vec![(f1, None), (f2, None)]),
        ..FitOptions::default()
    };
    let out = fit(None, &tyre(), &opts).unwrap();
    assert!(
        rel(out.parameters["kr_n_m2"], roots[0].0) < 1e-8,
        "{} vs {}",
        out.parameters["kr_n_m2"],
        roots[0].0
    );
    assert!(rel(out.parameters["ktheta_n_m2"], roots[0].1) < 1e-8);
    // an over-determined list from another modal tool
    let mut list: Vec<(f64, Option<i64>)> = Vec::new();
    for n in 1..=6 {
        list.push((m.modes_of_order(n)[0].frequency_hz, None));
    }
    list.push((
        m.modes_of_order(0)
            .iter()
            .find(|x| x.branch.as_deref() == Some("breathing"))
            .unwrap()
            .frequency_hz,
        None,
    ));
    let out = fit(
        None,
        &tyre(),
        &FitOptions {
            resonances_hz: Some(list.clone()),
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert!(
        rel(out.parameters["kr_n_m2"], 1.244e6) < 1e-7,
        "{:?}",
        out.parameters
    );
    assert!(rel(out.parameters["ktheta_n_m2"], 9.455e5) < 1e-7);
    assert_eq!(out.resonances.len(), list.len());
    assert!(out
        .resonances
        .iter()
        .all(|r| (r.model_hz / r.measured_hz - 1.0).abs() < 1e-7));
}

/// From a rough start, nearest matching shifts every peak by one order; the monotone
/// assignment with re-matching from the closed-form start does not.
#[test]
fn wrong_order_start_is_not_locked_in() {
    let m = truth(0.0);
    let lower: Vec<f64> = (1..=7)
        .map(|n| m.modes_of_order(n)[0].frequency_hz)
        .collect();
    let targets: Vec<Target> = lower
        .iter()
        .map(|f| Target {
            frequency_hz: *f,
            order: None,
        })
        .collect();
    // A soft start: kr, kθ 30 % low moves every mode down by about one order spacing.
    let mut p = m.parameters();
    p.insert("kr_n_m2".into(), 0.55 * 1.244e6);
    p.insert("ktheta_n_m2".into(), 0.55 * 9.455e5);
    let soft = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    let modes = assign::visible_modes(&soft, 400.0, 0.3);
    // naive nearest matching: each peak to the nearest visible mode
    let nearest: Vec<i64> = lower
        .iter()
        .map(|f| {
            modes
                .iter()
                .min_by(|a, b| {
                    (a.frequency_hz - f)
                        .abs()
                        .total_cmp(&(b.frequency_hz - f).abs())
                })
                .unwrap()
                .order
        })
        .collect();
    assert_ne!(
        nearest,
        vec![1, 2, 3, 4, 5, 6, 7],
        "the soft start should fool nearest matching"
    );
    // the full fit from the closed-form start assigns orders 1..7
    let opts = FitOptions {
        resonances_hz: Some(lower.iter().map(|f| (*f, None)).collect()),
        ..FitOptions::default()
    };
    let out = fit(None, &tyre(), &opts).unwrap();
    let orders: Vec<i64> = out.resonances.iter().map(|r| r.order).collect();
    assert_eq!(orders, vec![1, 2, 3, 4, 5, 6, 7]);
    assert!(rel(out.parameters["kr_n_m2"], 1.244e6) < 1e-7);
    let _ = targets;
}

#[test]
fn orders_override_is_used() {
    let m = truth(0.0);
    let f: Vec<f64> = [2, 3, 4]
        .iter()
        .map(|n| m.modes_of_order(*n)[0].frequency_hz)
        .collect();
    let opts = FitOptions {
        resonances_hz: Some(f.iter().map(|x| (*x, None)).collect()),
        orders: Some(vec![2, 3, 4]),
        ..FitOptions::default()
    };
    let out = fit(None, &tyre(), &opts).unwrap();
    assert_eq!(
        out.resonances.iter().map(|r| r.order).collect::<Vec<_>>(),
        vec![2, 3, 4]
    );
    assert!(rel(out.parameters["kr_n_m2"], 1.244e6) < 1e-7);
}

#[test]
fn failures_are_reported() {
    // one resonance for two parameters
    let opts = FitOptions {
        resonances_hz: Some(vec![(123.0, None)]),
        ..FitOptions::default()
    };
    let e = fit(None, &tyre(), &opts).unwrap_err().to_string();
    assert!(e.contains("at least 2"), "{e}");
    // impossible: the second resonance below the first order's frequency with fixed orders
    let opts = FitOptions {
        resonances_hz: Some(vec![(300.0, Some(1)), (20.0, Some(2))]),
        ..FitOptions::default()
    };
    let e = fit(None, &tyre(), &opts).unwrap_err().to_string();
    assert!(e.contains("no physical ring fits"), "{e}");
    // five resonances within 4 Hz: no ring has them; the divergence is reported
    let opts = FitOptions {
        resonances_hz: Some((0..5).map(|i| (123.0 + i as f64, None)).collect()),
        ..FitOptions::default()
    };
    let e = fit(None, &tyre(), &opts).unwrap_err().to_string();
    assert!(
        e.contains("no physical ring fits") && e.contains("diverged"),
        "{e}"
    );
    // unknown free parameter
    let opts = FitOptions {
        resonances_hz: Some(vec![(123.0, None), (139.0, None)]),
        free: Some(vec!["kr".into()]),
        ..FitOptions::default()
    };
    let e = fit(None, &tyre(), &opts).unwrap_err().to_string();
    assert!(e.contains("`kr`"), "{e}");
}

#[test]
fn undetermined_parameter_is_flagged() {
    // two resonances cannot determine three parameters
    let m = truth(0.0);
    let f: Vec<(f64, Option<i64>)> = [1, 2]
        .iter()
        .map(|n| (m.modes_of_order(*n)[0].frequency_hz, None))
        .collect();
    let opts = FitOptions {
        resonances_hz: Some(f),
        free: Some(vec![
            "kr_n_m2".into(),
            "ktheta_n_m2".into(),
            "ei_n_m2".into(),
        ]),
        ..FitOptions::default()
    };
    let e = fit(None, &tyre(), &opts).unwrap_err().to_string();
    assert!(e.contains("at least 3"), "{e}");
    // pressure and kr both shift the breathing/radial terms similarly but not identically;
    // with ea and kr free on lower branches only, the fit reports a condition number.
    let mut list = Vec::new();
    for n in 1..=6 {
        list.push((m.modes_of_order(n)[0].frequency_hz, None));
    }
    let out = fit(
        None,
        &tyre(),
        &FitOptions {
            resonances_hz: Some(list),
            free: Some(vec![
                "kr_n_m2".into(),
                "ktheta_n_m2".into(),
                "ei_n_m2".into(),
            ]),
            ..FitOptions::default()
        },
    )
    .unwrap();
    assert!(out.condition_number.unwrap() > 1.0);
    assert!(
        rel(out.parameters["ei_n_m2"], 1.1) < 1e-6,
        "{:?}",
        out.parameters
    );
}

/// A band that starts above the n = 1 resonance: the first two peaks are n = 2, 3; the
/// order hypotheses find it, and merged peaks (n = 4 with the n = 0 breathing mode,
/// n = 6 with the n = 1 upper branch) leave those modes unmatched instead of shifting orders.
#[test]
fn band_above_first_order_and_merged_peaks() {
    let frf = synthetic(0.05, 0.01, 7);
    let opts = FitOptions {
        band_hz: Some((130.0, 400.0)),
        ..FitOptions::default()
    };
    let out = fit(Some(&frf), &tyre(), &opts).unwrap();
    let orders: Vec<i64> = out.resonances.iter().map(|r| r.order).collect();
    assert_eq!(orders[0], 2, "{:?}", out.resonances);
    assert!(orders.windows(2).all(|w| w[1] == w[0] + 1), "{orders:?}");
    assert!(out.resonances.iter().all(|r| r.branch == "lower"));
    assert!(rel(out.parameters["kr_n_m2"], 1.244e6) < 0.02);
    assert!(rel(out.parameters["ktheta_n_m2"], 9.455e5) < 0.02);
}

/// An optimiser stopped by its iteration limit says so (convergence false, reason given).
#[test]
fn non_convergence_is_reported() {
    use tyrefit::identify::lsq::LsqSettings;
    let m = truth(0.0);
    let targets: Vec<Target> = (1..=6)
        .map(|n| Target {
            frequency_hz: m.modes_of_order(n)[0].frequency_hz,
            order: Some(n),
        })
        .collect();
    let mut p = m.parameters();
    p.insert("kr_n_m2".into(), 3.0e6);
    p.insert("ktheta_n_m2".into(), 3.0e5);
    let start = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    let free = vec!["kr_n_m2".to_string(), "ktheta_n_m2".to_string()];
    let settings = LsqSettings {
        max_iterations: 1,
        ..LsqSettings::default()
    };
    let o = assign::fit_with_rematching(&start, &free, &targets, 400.0, 0.3, &settings, 1).unwrap();
    assert!(!o.lsq.convergence.converged, "{:?}", o.lsq.convergence);
    assert!(
        o.lsq.convergence.reason.contains("iteration"),
        "{}",
        o.lsq.convergence.reason
    );
    // with the default settings the same start converges to the truth
    let o = assign::fit_with_rematching(
        &start,
        &free,
        &targets,
        400.0,
        0.3,
        &LsqSettings::default(),
        10,
    )
    .unwrap();
    assert!(o.lsq.convergence.converged && o.stable);
    assert!(rel(o.model.parameters()["kr_n_m2"], 1.244e6) < 1e-7);
}
