//! Identification of the ring's foundation stiffnesses kr, kθ (and loss factors)
//! from resonances and the whole mobility curve (SPEC §2.1).

use std::f64::consts::PI;

use serde_json::json;

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::assign::{self, Target};
use crate::identify::lsq::{LsqResult, LsqSettings};
use crate::identify::resonances::{find_peaks, PeakSettings};
use crate::identify::{
    curve, residuals, Convergence, FitOptions, FitOutcome, MatchedResonance, NamedEstimate,
};
use crate::model::ring::{RingModel, RING_KEYS, RING_VALIDITY_HI_HZ};
use crate::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use crate::tyre::TyreDescription;

/// Default fit band of the ring, Hz (its validity, SPEC §2).
pub const DEFAULT_BAND_HZ: (f64, f64) = (20.0, RING_VALIDITY_HI_HZ);

/// Most lines used by the whole-curve refinement (the band is thinned to this).
const REFINE_LINES: usize = 400;

/// Loss factor assumed when no peak gives a half-power bandwidth.
const DEFAULT_LOSS_FACTOR: f64 = 0.03;

/// Orders tried for the first two peaks when no order is given (lower branches).
const START_ORDERS: [(i64, i64); 6] = [(1, 2), (2, 3), (1, 3), (3, 4), (2, 4), (0, 1)];

/// The paper's two-resonance closed form (SPEC §2.1). With `u = kr/ρA`, `v = kθ/ρA` and,
/// for each resonance j (order n_j, frequency ω_j assumed on the lower branch),
/// `X_j = a3_j − ω_j²`, `Y_j = a2_j − ω_j²` (a2, a3 = d2, d3 without the foundation), the
/// natural-frequency equation at Ω = 0 is `(X_j + u)(Y_j + v) = d1_j²`. Eliminating
/// `v = d1_1²/(X_1 + u) − Y_1` gives the quadratic
/// `(Y2−Y1) u² + [d1_1² + (Y2−Y1)(X1+X2) − d1_2²] u + X2 d1_1² + (Y2−Y1) X1 X2 − d1_2² X1 = 0`.
/// Returns every real root `(kr_n_m2, ktheta_n_m2)`, physical or not; `first`, `second`
/// are `(order, frequency_hz)`. `given` holds the other ring parameters (kr, kθ ignored).
pub fn closed_form_two_resonances(
    given: &Parameters,
    first: (i64, f64),
    second: (i64, f64),
) -> Result<Vec<(f64, f64)>> {
    let mut p = given.clone();
    p.insert("kr_n_m2".into(), 0.0);
    p.insert("ktheta_n_m2".into(), 0.0);
    p.insert("rotation_rad_s".into(), 0.0);
    let ring = RingModel::from_parameters(&p, &ModelOptions::default())?;
    if first.0 == second.0 {
        return Err(Error::Fit(format!(
            "the two-resonance closed form needs two different orders (both are n = {})",
            first.0
        )));
    }
    for (n, f) in [first, second] {
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::Fit(format!(
                "resonance of order {n}: {f} Hz is not positive"
            )));
        }
    }
    let rho_a = ring.params.mass_per_length_kg_m;
    let term = |(n, f): (i64, f64)| {
        let (d1, a2, a3) = ring.params.coefficients(n);
        let w2 = (2.0 * PI * f).powi(2);
        (a3 - w2, a2 - w2, d1 * d1)
    };
    let (x1, y1, q1) = term(first);
    let (x2, y2, q2) = term(second);
    let a = y2 - y1;
    let b = q1 + (y2 - y1) * (x1 + x2) - q2;
    let c = x2 * q1 + (y2 - y1) * x1 * x2 - q2 * x1;
    let mut us = Vec::new();
    let scale = b.abs().max((a * c).abs().sqrt());
    if a.abs() <= 1e-14 * scale / x1.abs().max(x2.abs()).max(1.0) {
        if b != 0.0 {
            us.push(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // numerically stable pair of roots
            let s = disc.sqrt();
            let qq = -0.5 * (b + b.signum() * s);
            if qq != 0.0 {
                us.push(qq / a);
                us.push(c / qq);
            } else {
                us.push(0.0);
            }
        }
    }
    let mut roots = Vec::new();
    for u in us {
        if (x1 + u) == 0.0 {
            continue;
        }
        let v = q1 / (x1 + u) - y1;
        roots.push((u * rho_a, v * rho_a));
    }
    Ok(roots)
}

/// Physical (kr, kθ > 0) closed-form roots for which both resonances are indeed the
/// lower branch of their order (SPEC §2.1).
pub fn physical_two_resonance_roots(
    given: &Parameters,
    first: (i64, f64),
    second: (i64, f64),
) -> Result<Vec<(f64, f64)>> {
    let roots = closed_form_two_resonances(given, first, second)?;
    let mut out = Vec::new();
    for (kr, kt) in roots {
        if !(kr > 0.0 && kt > 0.0) {
            continue;
        }
        let mut p = given.clone();
        p.insert("kr_n_m2".into(), kr);
        p.insert("ktheta_n_m2".into(), kt);
        p.insert("rotation_rad_s".into(), 0.0);
        let m = RingModel::from_parameters(&p, &ModelOptions::default())?;
        let on_lower = [first, second].iter().all(|&(n, f)| {
            m.modes_of_order(n)
                .iter()
                .find(|x| x.branch.as_deref() == Some(if n == 0 { "breathing" } else { "lower" }))
                .is_some_and(|x| (x.frequency_hz / f - 1.0).abs() < 1e-6)
        });
        if on_lower {
            out.push((kr, kt));
        }
    }
    Ok(out)
}

fn given_parameters(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
    let (mut p, notes) = RingModel::from_tyre(tyre)?;
    for k in ["kr_n_m2", "ktheta_n_m2"] {
        p.entry(k.to_string()).or_insert(f64::NAN);
    }
    Ok((p, notes))
}

fn model_with(given: &Parameters, kr: f64, kt: f64, options: &ModelOptions) -> Result<RingModel> {
    let mut p = given.clone();
    p.insert("kr_n_m2".into(), kr);
    p.insert("ktheta_n_m2".into(), kt);
    RingModel::from_parameters(&p, options)
}

fn lsq_std_errors(free: &[String], res: &LsqResult) -> Parameters {
    free.iter()
        .zip(&res.std_error)
        .filter(|(_, s)| s.is_finite())
        .map(|(k, s)| (k.clone(), *s))
        .collect()
}

/// Fit the ring (SPEC §2.1) to a mobility `frf` (any quantity) or to
/// `options.resonances_hz`:
/// 1. ring parameters from the tyre description (`RingModel::from_tyre`);
/// 2. resonance peaks in the band (default 20–400 Hz) with half-power loss factors;
/// 3. start values from the paper's two-resonance closed form on the first two peaks
///    (orders as given, else each of several order hypotheses), plus the tyre's kr, kθ
///    when it gives them;
/// 4. for each start: assignment to the visible modes (radial share ≥ threshold) in
///    frequency order, least squares on `ln(f_model/f_meas)` over log-parameters,
///    re-matched until stable; the best start (most peaks matched, then least cost) wins:
///    the `resonance_estimate`;
/// 5. loss factors from the median half-power bandwidth, then (mobility input, unless
///    `refine` is off) whole-curve refinement of the free parameters and the three loss
///    factors over the band.
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let (given, mut notes) = given_parameters(tyre)?;
    let model_options = ModelOptions {
        tolerance: options.model_options.tolerance.max(1e-6),
        ..options.model_options.clone()
    };
    let free: Vec<String> = options
        .free
        .clone()
        .unwrap_or_else(|| vec!["kr_n_m2".into(), "ktheta_n_m2".into()]);
    for k in &free {
        if !RING_KEYS.contains(&k.as_str()) {
            return Err(Error::parameter(
                k.clone(),
                format!(
                    "--free: not a ring parameter (known: {})",
                    RING_KEYS.join(", ")
                ),
            ));
        }
    }
    if free.is_empty() {
        return Err(Error::Usage("--free: no parameters given".into()));
    }
    if given.get("rotation_rad_s").is_some_and(|w| *w != 0.0) {
        notes.push("rotation_rad_s ≠ 0: the closed-form start assumes a ring at rest".into());
    }
    let mut steps = vec![
        json!({"step": "tyre", "given": given.iter().filter(|(_, v)| v.is_finite()).map(|(k, v)| (k.clone(), *v)).collect::<Parameters>()}),
    ];

    // -- data: resonances and (optionally) the mobility curve
    let mobility = match frf {
        Some(f) if options.resonances_hz.is_none() => Some(f.mobility()?),
        _ => None,
    };
    let mut band = options.band_hz.unwrap_or(DEFAULT_BAND_HZ);
    if let Some(y) = &mobility {
        let (lo, hi) = (y.frequency_hz[0], y.frequency_hz[y.len() - 1]);
        band = (band.0.max(lo), band.1.min(hi));
        if band.0 >= band.1 {
            return Err(Error::Input(format!(
                "the fit band does not overlap the data ({lo}–{hi} Hz)"
            )));
        }
    }
    if band.1 > RING_VALIDITY_HI_HZ {
        notes.push(format!(
            "band reaches {} Hz: the ring is valid below about {RING_VALIDITY_HI_HZ} Hz (waves across the width)",
            band.1
        ));
    }
    let mut targets: Vec<Target> = Vec::new();
    let mut peak_eta: Vec<Option<f64>> = Vec::new();
    if let Some(list) = &options.resonances_hz {
        for (f, o) in list {
            targets.push(Target {
                frequency_hz: *f,
                order: *o,
            });
            peak_eta.push(None);
        }
        steps.push(json!({"step": "resonances", "source": "list", "frequencies_hz": list.iter().map(|x| x.0).collect::<Vec<_>>()}));
    } else if let Some(y) = &mobility {
        let peaks = find_peaks(
            y,
            &PeakSettings {
                band_hz: Some(band),
                prominence_db: options.prominence_db,
            },
        )?;
        steps.push(json!({"step": "resonances", "source": "peaks", "band_hz": [band.0, band.1], "prominence_db": options.prominence_db, "peaks": peaks}));
        for p in &peaks {
            targets.push(Target {
                frequency_hz: p.frequency_hz,
                order: None,
            });
            peak_eta.push(p.loss_factor);
        }
    }
    if let Some(orders) = &options.orders {
        if orders.len() > targets.len() {
            return Err(Error::Usage(format!(
                "--orders gives {} orders but only {} resonances were found ({})",
                orders.len(),
                targets.len(),
                targets
                    .iter()
                    .map(|t| format!("{:.1} Hz", t.frequency_hz))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        let mut sorted: Vec<usize> = (0..targets.len()).collect();
        sorted.sort_by(|a, b| {
            targets[*a]
                .frequency_hz
                .total_cmp(&targets[*b].frequency_hz)
        });
        for (o, &i) in orders.iter().zip(&sorted) {
            targets[i].order = Some(*o);
        }
    }
    if targets.len() < free.len().max(2) {
        return Err(Error::Fit(format!(
            "{} resonance{} found in {}–{} Hz; the ring fit needs at least {} (lower the prominence threshold or widen --band)",
            targets.len(),
            if targets.len() == 1 { "" } else { "s" },
            band.0,
            band.1,
            free.len().max(2)
        )));
    }

    // -- start values
    let mut sorted: Vec<&Target> = targets.iter().collect();
    sorted.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let (t1, t2) = (sorted[0], sorted[1]);
    let hypotheses: Vec<(i64, i64)> = match (t1.order, t2.order) {
        (Some(a), Some(b)) => vec![(a, b)],
        (Some(a), None) => vec![(a, a + 1), (a, a + 2)],
        (None, Some(b)) => vec![(b - 1, b), (b - 2, b)],
        (None, None) => START_ORDERS.to_vec(),
    };
    let mut starts: Vec<(String, f64, f64)> = Vec::new();
    for (n1, n2) in &hypotheses {
        if *n1 < 0 || *n2 < 0 || n1 == n2 {
            continue;
        }
        if let Ok(roots) = physical_two_resonance_roots(
            &given_finite(&given),
            (*n1, t1.frequency_hz),
            (*n2, t2.frequency_hz),
        ) {
            for (kr, kt) in roots {
                starts.push((format!("closed form, n = {n1}, {n2}"), kr, kt));
            }
        }
    }
    if let (Some(kr), Some(kt)) = (given.get("kr_n_m2"), given.get("ktheta_n_m2")) {
        if kr.is_finite() && kt.is_finite() && *kr > 0.0 && *kt > 0.0 {
            starts.push(("tyre description".into(), *kr, *kt));
        }
    }
    if starts.is_empty() {
        return Err(Error::Fit(format!(
            "no physical ring fits the resonances (no physical start): the two-resonance closed form on {:.2} and {:.2} Hz has no root with kr, kθ > 0 for orders {:?}, and the tyre gives no kr, kθ",
            t1.frequency_hz, t2.frequency_hz, hypotheses
        )));
    }
    steps.push(json!({"step": "start", "candidates": starts.iter().map(|(w, kr, kt)| json!({"from": w, "kr_n_m2": kr, "ktheta_n_m2": kt})).collect::<Vec<_>>()}));

    // -- assignment + frequency least squares from each start
    let settings = LsqSettings::default();
    let mut best: Option<(usize, f64, String, assign::RematchOutcome)> = None;
    let mut failures = Vec::new();
    for (what, kr, kt) in &starts {
        let start = model_with(&given_finite(&given), *kr, *kt, &model_options)?;
        let start: Box<dyn MobilityModel> = Box::new(start);
        match assign::fit_with_rematching(
            start.as_ref(),
            &free,
            &targets,
            band.1,
            options.radial_share_threshold,
            &settings,
            10,
        ) {
            Ok(o) => {
                // a free parameter driven to 0 or ∞ is not a solution
                let fitted = o.model.parameters();
                let start_p = start.parameters();
                if let Some(k) = free.iter().find(|k| {
                    let (a, b) = (fitted[k.as_str()], start_p[k.as_str()]);
                    !(a.is_finite() && a > 1e-6 * b && a < 1e6 * b)
                }) {
                    failures.push(format!("{what}: diverged ({k} → {:e})", fitted[k.as_str()]));
                    continue;
                }
                let matched = o.assignment.iter().filter(|a| a.is_some()).count();
                let cost = o.lsq.convergence.cost;
                let better = match &best {
                    None => true,
                    // earlier hypotheses (the paper's n = 1, 2 first) win ties
                    Some((bm, bc, _, _)) => {
                        matched > *bm || (matched == *bm && cost < 0.5 * *bc - 1e-12)
                    }
                };
                if better {
                    best = Some((matched, cost, what.clone(), o));
                }
            }
            Err(e) => failures.push(format!("{what}: {e}")),
        }
    }
    let Some((matched, _, start_name, outcome)) = best else {
        return Err(Error::Fit(format!(
            "no physical ring fits the resonances {} (impossible assignment or inconsistent given parameters); tried: {}",
            targets
                .iter()
                .map(|t| match t.order {
                    Some(o) => format!("{:.2} Hz (n = {o})", t.frequency_hz),
                    None => format!("{:.2} Hz", t.frequency_hz),
                })
                .collect::<Vec<_>>()
                .join(", "),
            failures.join("; ")
        )));
    };
    if matched < targets.len() {
        notes.push(format!(
            "{} of {} resonances could not be matched to a visible ring mode",
            targets.len() - matched,
            targets.len()
        ));
    }
    if !outcome.stable {
        notes.push(format!(
            "the mode assignment had not settled after {} rounds",
            outcome.rounds
        ));
    }
    if !outcome.lsq.convergence.converged {
        notes.push(format!(
            "frequency least squares did not converge: {}",
            outcome.lsq.convergence.reason
        ));
    }
    let worst = outcome
        .lsq
        .residuals
        .iter()
        .fold(0.0f64, |m, r| m.max(r.abs()));
    if worst > 0.05 {
        notes.push(format!(
            "poor resonance fit: a model natural frequency is {:.1} % from its measured resonance; check the assignment (--orders) and the given ring parameters",
            100.0 * worst.exp_m1()
        ));
    }
    let estimate_params = outcome.model.parameters();
    steps.push(json!({
        "step": "resonance_fit",
        "start": start_name,
        "rounds": outcome.rounds,
        "stable": outcome.stable,
        "rms_log_residual": rms(&outcome.lsq.residuals),
        "condition_number": finite_or_null(outcome.lsq.condition_number),
        "convergence": outcome.lsq.convergence,
    }));

    let mut std_error = lsq_std_errors(&free, &outcome.lsq);
    let mut condition = Some(outcome.lsq.condition_number).filter(|c| c.is_finite());
    let mut undetermined: Vec<String> = outcome
        .lsq
        .undetermined
        .iter()
        .map(|i| free[*i].clone())
        .collect();
    let mut convergence: Convergence = outcome.lsq.convergence.clone();
    let mut all_free = free.clone();
    let mut final_model: Box<dyn MobilityModel> = outcome.model.clone_box();

    // -- loss factors from half-power bandwidths
    let mut etas: Vec<f64> = outcome
        .assignment
        .iter()
        .zip(&peak_eta)
        .filter_map(|(a, e)| a.as_ref().and(*e))
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    etas.sort_by(f64::total_cmp);
    let eta0 = if etas.is_empty() {
        None
    } else {
        Some(etas[etas.len() / 2])
    };
    if mobility.is_some() {
        let eta = eta0.unwrap_or_else(|| {
            notes.push(format!(
                "no half-power bandwidth measured: loss factors start at {DEFAULT_LOSS_FACTOR}"
            ));
            DEFAULT_LOSS_FACTOR
        });
        for k in ["eta_r", "eta_theta", "eta_belt"] {
            if tyre_gives(&given, k) && !free.contains(&k.to_string()) {
                continue;
            }
            final_model.set_parameter(k, eta)?;
        }
        steps
            .push(json!({"step": "loss_factors", "half_power": etas, "median": eta0, "used": eta}));
    }

    // -- whole-curve refinement
    if let (Some(y), true) = (&mobility, options.refine) {
        let mut rfree = free.clone();
        for k in ["eta_r", "eta_theta", "eta_belt"] {
            if !rfree.iter().any(|x| x == k) && !tyre_gives(&given, k) {
                rfree.push(k.into());
            }
        }
        // The level fit uses at most REFINE_LINES lines of the band (every k-th line):
        // the curve is smooth on that scale and it keeps a fit of a long file fast.
        let yb = y.band(band.0, band.1)?;
        let step = yb.len().div_ceil(REFINE_LINES).max(1);
        let keep: Vec<usize> = (0..yb.len()).step_by(step).collect();
        let thin = Frf {
            frequency_hz: keep.iter().map(|&i| yb.frequency_hz[i]).collect(),
            values: keep.iter().map(|&i| yb.values[i]).collect(),
            quantity: yb.quantity,
            coherence: yb
                .coherence
                .as_ref()
                .map(|c| keep.iter().map(|&i| c[i]).collect()),
            metadata: yb.metadata.clone(),
        };
        match curve::refine(final_model.as_ref(), &thin, band, &rfree, &settings) {
            Ok((m, res)) => {
                std_error = lsq_std_errors(&rfree, &res);
                condition = Some(res.condition_number).filter(|c| c.is_finite());
                undetermined = res.undetermined.iter().map(|i| rfree[*i].clone()).collect();
                steps.push(json!({
                    "step": "curve_refinement",
                    "band_hz": [band.0, band.1],
                    "free": rfree,
                    "lines": thin.len(),
                    "rms_db": rms(&res.residuals),
                    "condition_number": finite_or_null(res.condition_number),
                    "convergence": res.convergence,
                }));
                if !res.convergence.converged {
                    notes.push(format!(
                        "curve refinement did not converge: {}",
                        res.convergence.reason
                    ));
                }
                convergence = res.convergence;
                final_model = m;
                all_free = rfree;
            }
            Err(e) => {
                notes.push(format!(
                    "curve refinement failed ({e}); the resonance estimate is reported"
                ));
                convergence.converged = false;
            }
        }
    } else if mobility.is_some() {
        notes.push("curve refinement off (--no-refine): peaks of a damped mobility are not natural frequencies, so kr, kθ may be biased by a few per cent".into());
    }
    if !undetermined.is_empty() {
        notes.push(format!(
            "not determined by the data: {}",
            undetermined.join(", ")
        ));
    }

    // -- matched resonances with the final model
    let hi = targets
        .iter()
        .map(|t| t.frequency_hz)
        .fold(band.1, f64::max)
        * 1.5;
    let final_modes = final_model.modes(assign::order_limit(final_model.as_ref(), hi));
    let mut resonances = Vec::new();
    for ((t, a), eta) in targets.iter().zip(&outcome.assignment).zip(&peak_eta) {
        if let Some(m) = a {
            let key = assign::mode_key(m);
            let model_hz = final_modes
                .iter()
                .find(|x| assign::mode_key(x) == key)
                .map(|x| x.frequency_hz)
                .unwrap_or(m.frequency_hz);
            resonances.push(MatchedResonance {
                measured_hz: t.frequency_hz,
                model_hz,
                order: m.order,
                lateral_order: None,
                branch: m.branch.clone().unwrap_or_default(),
                loss_factor: *eta,
            });
        }
    }
    resonances.sort_by(|a, b| a.measured_hz.total_cmp(&b.measured_hz));

    let residuals = mobility.as_ref().and_then(|y| {
        let yb = y.band(band.0, band.1).ok()?;
        let model_y = final_model.mobility(&yb.frequency_hz);
        Some(residuals::compute(
            &yb.frequency_hz,
            &yb.values,
            &model_y,
            band,
        ))
    });
    if frf.is_some() && options.resonances_hz.is_some() {
        notes.push("--resonances given: the mobility file was not used".into());
    }
    Ok(FitOutcome {
        model: ModelKind::Ring,
        parameters: final_model.parameters(),
        free: all_free,
        std_error,
        condition_number: condition,
        undetermined,
        resonances,
        estimate: Some(NamedEstimate {
            name: "resonance_estimate".into(),
            parameters: estimate_params,
        }),
        residuals,
        convergence,
        steps,
        notes,
    })
}

fn tyre_gives(given: &Parameters, key: &str) -> bool {
    given.get(key).is_some_and(|v| v.is_finite())
}

fn given_finite(given: &Parameters) -> Parameters {
    given
        .iter()
        .filter(|(_, v)| v.is_finite())
        .map(|(k, v)| (k.clone(), *v))
        .collect()
}

fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        return 0.0;
    }
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}
