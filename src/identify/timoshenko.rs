//! Identification of the Timoshenko beam's foundation stiffnesses kr, kθ (and
//! loss factors) with the ring's resonance machinery (SPEC §2.1 applied to §3):
//!
//! 1. beam values from the tyre description ([`TimoshenkoModel::given_from_tyre`]);
//! 2. resonance peaks in the band (default 20–400 Hz) with half-power loss factors
//!    ([`find_peaks`]), or a given list of natural frequencies;
//! 3. start values: the ring's two-resonance closed form
//!    ([`ring::physical_two_resonance_roots`], the shear-rigid limit of the beam) on
//!    the first two peaks for several order hypotheses, plus the tyre's kr, kθ;
//! 4. for each start: assignment of the peaks to the beam's visible modes and
//!    least squares on `ln(f_model/f_meas)`, re-matched until stable
//!    ([`assign::fit_with_rematching`], model-agnostic); the best start wins
//!    (most peaks matched, then least cost): the `resonance_estimate`;
//! 5. loss factors from the median half-power bandwidth, then whole-curve
//!    refinement ([`curve::refine`]) of the free parameters and loss factors;
//!    residuals ([`residuals::compute`]).

use serde_json::json;

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::assign::{self, Target};
use crate::identify::lsq::{LsqResult, LsqSettings};
use crate::identify::resonances::{find_peaks, PeakSettings};
use crate::identify::{
    curve, residuals, ring, Convergence, FitOptions, FitOutcome, MatchedResonance, NamedEstimate,
};
use crate::model::ring::RING_KEYS;
use crate::model::timoshenko::{Method, TimoshenkoModel, KEYS};
use crate::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use crate::tyre::TyreDescription;

/// Default fit band, Hz (the beam, like the ring, is valid below about 400 Hz).
pub const DEFAULT_BAND_HZ: (f64, f64) = (20.0, 400.0);

/// Loss factor assumed when no peak gives a half-power bandwidth.
const DEFAULT_LOSS_FACTOR: f64 = 0.03;

/// Order hypotheses for the first two peaks (lower branches), tried when no order is given.
const START_ORDERS: [(i64, i64); 6] = [(1, 2), (2, 3), (1, 3), (3, 4), (2, 4), (0, 1)];

const LOSS_KEYS: [&str; 3] = ["eta_r", "eta_theta", "eta_belt"];

fn std_errors(free: &[String], res: &LsqResult) -> Parameters {
    free.iter()
        .zip(&res.std_error)
        .filter(|(_, s)| s.is_finite())
        .map(|(k, s)| (k.clone(), *s))
        .collect()
}

fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        0.0
    } else {
        (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
    }
}

/// Fit the Timoshenko beam to a mobility (any quantity) or to `options.resonances_hz`.
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let (given, mut notes) = TimoshenkoModel::given_from_tyre(tyre)?;
    for k in ["shear_stiffness_n", "rotary_inertia_kg_m"] {
        if !given.contains_key(k) {
            return Err(Error::parameter(
                k,
                "not in [timoshenko] and cannot be derived from [geometry]/[material] (tread_thickness_m, young_pa, poisson, density_kg_m3)",
            ));
        }
    }
    let mut model_options = ModelOptions {
        tolerance: options.model_options.tolerance.max(1e-7),
        ..options.model_options.clone()
    };
    if Method::parse(&model_options.method)? != Method::Harmonic {
        notes.push(format!(
            "identification uses the exact harmonic solution; the requested method `{}` applies to simulation only",
            model_options.method
        ));
        model_options.method = "harmonic".into();
    }
    let free: Vec<String> = options
        .free
        .clone()
        .unwrap_or_else(|| vec!["kr_n_m2".into(), "ktheta_n_m2".into()]);
    if free.is_empty() {
        return Err(Error::Usage("--free: no parameters given".into()));
    }
    for k in &free {
        if !KEYS.contains(&k.as_str()) {
            return Err(Error::parameter(
                k.clone(),
                format!(
                    "--free: not a timoshenko parameter (known: {})",
                    KEYS.join(", ")
                ),
            ));
        }
    }
    let mut steps = vec![json!({"step": "tyre", "given": given, "derived": notes.clone()})];

    // -- data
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
    if band.1 > DEFAULT_BAND_HZ.1 {
        notes.push(format!(
            "band reaches {} Hz: the beam is valid below about 400 Hz (waves across the width)",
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
                "--orders gives {} orders but only {} resonances were found",
                orders.len(),
                targets.len()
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
            "{} resonance(s) found in {}–{} Hz; the beam fit needs at least {} (lower the prominence threshold or widen --band)",
            targets.len(),
            band.0,
            band.1,
            free.len().max(2)
        )));
    }

    // -- start values: the ring's closed form (shear-rigid limit) and the tyre's kr, kθ
    let ring_given: Parameters = given
        .iter()
        .filter(|(k, _)| RING_KEYS.contains(&k.as_str()))
        .map(|(k, v)| (k.clone(), *v))
        .collect();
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
    for &(n1, n2) in &hypotheses {
        if n1 < 0 || n2 < 0 || n1 == n2 {
            continue;
        }
        if let Ok(roots) = ring::physical_two_resonance_roots(
            &ring_given,
            (n1, t1.frequency_hz),
            (n2, t2.frequency_hz),
        ) {
            for (kr, kt) in roots {
                starts.push((format!("ring closed form, n = {n1}, {n2}"), kr, kt));
            }
        }
    }
    if let (Some(kr), Some(kt)) = (given.get("kr_n_m2"), given.get("ktheta_n_m2")) {
        if *kr > 0.0 && *kt > 0.0 {
            starts.push(("tyre description".into(), *kr, *kt));
        }
    }
    if starts.is_empty() {
        return Err(Error::Fit(format!(
            "no physical start: the two-resonance closed form on {:.2} and {:.2} Hz has no root with kr, kθ > 0 for orders {hypotheses:?}, and the tyre gives no kr, kθ",
            t1.frequency_hz, t2.frequency_hz
        )));
    }
    steps.push(json!({"step": "start", "candidates": starts.iter().map(|(w, kr, kt)| json!({"from": w, "kr_n_m2": kr, "ktheta_n_m2": kt})).collect::<Vec<_>>()}));

    // -- assignment + frequency least squares from each start (shared engine)
    let settings = LsqSettings::default();
    let mut best: Option<(usize, f64, String, assign::RematchOutcome)> = None;
    let mut failures = Vec::new();
    for (what, kr, kt) in &starts {
        let mut p = given.clone();
        p.insert("kr_n_m2".into(), *kr);
        p.insert("ktheta_n_m2".into(), *kt);
        let start = TimoshenkoModel::from_parameters(&p, &model_options)?;
        match assign::fit_with_rematching(
            &start,
            &free,
            &targets,
            band.1,
            options.radial_share_threshold,
            &settings,
            10,
        ) {
            Ok(o) => {
                let matched = o.assignment.iter().filter(|a| a.is_some()).count();
                let cost = o.lsq.convergence.cost;
                let better = match &best {
                    None => true,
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
            "no start led to a solution: {}",
            failures.join("; ")
        )));
    };
    if matched < targets.len() {
        notes.push(format!(
            "{} of {} resonances could not be matched to a visible beam mode",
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
    let estimate_params = outcome.model.parameters();
    steps.push(json!({
        "step": "resonance_fit",
        "start": start_name,
        "rounds": outcome.rounds,
        "stable": outcome.stable,
        "rms_log_residual": rms(&outcome.lsq.residuals),
        "convergence": outcome.lsq.convergence,
    }));
    let mut std_error = std_errors(&free, &outcome.lsq);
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
    let tyre_gives = |k: &str| {
        tyre.number("timoshenko", k).ok().flatten().is_some()
            || tyre.number("ring", k).ok().flatten().is_some()
    };

    // -- loss factors from the half-power bandwidths of the matched peaks
    let mut etas: Vec<f64> = outcome
        .assignment
        .iter()
        .zip(&peak_eta)
        .filter_map(|(a, e)| a.as_ref().and(*e))
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    etas.sort_by(f64::total_cmp);
    let eta0 = etas.get(etas.len() / 2).copied();
    if mobility.is_some() {
        let eta = eta0.unwrap_or_else(|| {
            notes.push(format!(
                "no half-power bandwidth measured: loss factors start at {DEFAULT_LOSS_FACTOR}"
            ));
            DEFAULT_LOSS_FACTOR
        });
        for k in LOSS_KEYS {
            if tyre_gives(k) && !free.iter().any(|f| f == k) {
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
        for k in LOSS_KEYS {
            if !rfree.iter().any(|x| x == k) && !tyre_gives(k) {
                rfree.push(k.into());
            }
        }
        match curve::refine(final_model.as_ref(), y, band, &rfree, &settings) {
            Ok((m, res)) => {
                std_error = std_errors(&rfree, &res);
                condition = Some(res.condition_number).filter(|c| c.is_finite());
                undetermined = res.undetermined.iter().map(|i| rfree[*i].clone()).collect();
                steps.push(json!({
                    "step": "curve_refinement",
                    "band_hz": [band.0, band.1],
                    "free": rfree,
                    "rms_db": rms(&res.residuals),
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
        notes.push("curve refinement off: peaks of a damped mobility are not natural frequencies, so kr, kθ may be biased by a few per cent".into());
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
    let residuals = match &mobility {
        Some(y) => {
            let yb = y.band(band.0, band.1)?;
            let model_y = final_model.mobility(&yb.frequency_hz);
            Some(residuals::compute(
                &yb.frequency_hz,
                &yb.values,
                &model_y,
                band,
            ))
        }
        None => None,
    };
    if frf.is_some() && options.resonances_hz.is_some() {
        notes.push("--resonances given: the mobility file was not used".into());
    }
    Ok(FitOutcome {
        model: ModelKind::Timoshenko,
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
