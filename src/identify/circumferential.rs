//! The identification flow shared by the circumferential models (ring, SPEC §2.1, and
//! Timoshenko beam, SPEC §2.1 applied to §3): both have foundation stiffnesses kr, kθ,
//! three loss factors and resonances of circumferential order n.
//!
//! 1. resonance peaks in the band with half-power loss factors ([`find_peaks`]), or a
//!    given list of natural frequencies; `--orders` assigned in frequency order;
//! 2. start values from the ring's two-resonance closed form
//!    ([`ring::physical_two_resonance_roots`]; for the beam its shear-rigid limit) on
//!    the first two peaks, for the given orders or each of [`START_ORDERS`], plus the
//!    tyre's kr, kθ when it gives them;
//! 3. for each start: assignment to the visible modes and least squares on
//!    `ln(f_model/f_meas)`, re-matched until stable ([`assign::fit_with_rematching`]);
//!    a start that drives a free parameter to 0 or ∞ is rejected; the best start
//!    (most peaks matched, then least cost) wins: the `resonance_estimate`;
//! 4. loss factors from the median half-power bandwidth, then whole-curve
//!    refinement ([`curve::refine`]) of the free parameters and the loss factors the
//!    tyre does not give; residuals ([`residuals::compute`]).
//!
//! The models supply only what differs: their parameter keys, the values the tyre
//! gives, the model builder and the number of lines the refinement uses.

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::assign::{self, Target};
use crate::identify::lsq::{LsqResult, LsqSettings};
use crate::identify::resonances::{find_peaks, PeakSettings};
use crate::identify::steps::{
    finite, CurveRefinementStep, LossFactorsStep, ResonanceFitStep, ResonancesStep, StartCandidate,
    StartStep, Step,
};
use crate::identify::{
    curve, residuals, ring, Convergence, FitOptions, FitOutcome, MatchedResonance, NamedEstimate,
};
use crate::model::ring::RING_KEYS;
use crate::model::{MobilityModel, ModelKind, Parameters};
use crate::params::keys::*;

/// Loss factor assumed when no peak gives a half-power bandwidth.
pub const DEFAULT_LOSS_FACTOR: f64 = 0.03;

/// Orders tried for the first two peaks when no order is given (lower branches).
pub const START_ORDERS: [(i64, i64); 6] = [(1, 2), (2, 3), (1, 3), (3, 4), (2, 4), (0, 1)];

/// The three loss factors, refined when the tyre does not give them.
pub const LOSS_KEYS: [&str; 3] = [ETA_R, ETA_THETA, ETA_BELT];

/// Rounds of assignment and least squares per start.
const MAX_ROUNDS: usize = 10;

/// What a circumferential model brings to [`fit`].
pub struct Circumferential<'a> {
    /// The model fitted.
    pub kind: ModelKind,
    /// The model's name in messages ("ring", "beam").
    pub noun: &'a str,
    /// The values the tyre description gives or implies (kr, kθ absent unless given).
    pub given: Parameters,
    /// Notes so far (what was derived from the tyre, ...).
    pub notes: Vec<String>,
    /// The `tyre` step of the fit log.
    pub tyre_step: Step,
    /// Default fit band, Hz.
    pub default_band_hz: (f64, f64),
    /// Upper end of the model's validity, Hz (a band beyond it gets a note).
    pub validity_hi_hz: f64,
    /// Name of the closed-form starts in the log ("closed form", "ring closed form").
    pub start_label: &'a str,
    /// Most band lines the whole-curve refinement uses (the band is thinned to this).
    pub refine_lines: usize,
    /// Builds the model from a full parameter set (`given` with kr, kθ).
    pub build: &'a dyn Fn(&Parameters) -> Result<Box<dyn MobilityModel>>,
}

/// Standard errors of `free` from a least-squares result (finite ones only).
pub fn std_errors(free: &[String], res: &LsqResult) -> Parameters {
    free.iter()
        .zip(&res.std_error)
        .filter(|(_, s)| s.is_finite())
        .map(|(k, s)| (k.clone(), *s))
        .collect()
}

/// Root mean square of `r` (0 for none).
pub fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        return 0.0;
    }
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

fn tyre_gives(given: &Parameters, key: &str) -> bool {
    given.get(key).is_some_and(|v| v.is_finite())
}

/// Fit a circumferential model `spec` to a mobility `frf` (any quantity) or to
/// `options.resonances_hz` (steps in the module documentation).
pub fn fit(
    spec: Circumferential<'_>,
    frf: Option<&Frf>,
    options: &FitOptions,
) -> Result<FitOutcome> {
    let Circumferential {
        kind,
        noun,
        given,
        mut notes,
        tyre_step,
        default_band_hz,
        validity_hi_hz,
        start_label,
        refine_lines,
        build,
    } = spec;
    let free: Vec<String> = options
        .free
        .clone()
        .unwrap_or_else(|| vec![KR_N_M2.into(), KTHETA_N_M2.into()]);
    crate::params::check_free(&free, kind)?;
    if given.get(ROTATION_RAD_S).is_some_and(|w| *w != 0.0) {
        notes.push("rotation_rad_s ≠ 0: the closed-form start assumes a ring at rest".into());
    }
    let mut steps = vec![tyre_step];

    // -- data: resonances and (optionally) the mobility curve
    let mobility = match frf {
        Some(f) if options.resonances_hz.is_none() => Some(f.mobility()?),
        _ => None,
    };
    let mut band = options.band_hz.unwrap_or(default_band_hz);
    if let Some(y) = &mobility {
        let (lo, hi) = (y.frequency_hz()[0], y.frequency_hz()[y.len() - 1]);
        band = (band.0.max(lo), band.1.min(hi));
        if band.0 >= band.1 {
            return Err(Error::Data(format!(
                "the fit band does not overlap the data ({lo}–{hi} Hz)"
            )));
        }
    }
    if band.1 > validity_hi_hz {
        notes.push(format!(
            "band reaches {} Hz: the {noun} is valid below about {validity_hi_hz} Hz (waves across the width)",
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
        steps.push(Step::Resonances(ResonancesStep::List {
            frequencies_hz: list.iter().map(|x| x.0).collect(),
        }));
    } else if let Some(y) = &mobility {
        let peaks = find_peaks(
            y,
            &PeakSettings {
                band_hz: Some(band),
                prominence_db: options.prominence_db,
            },
        )?;
        steps.push(Step::Resonances(ResonancesStep::Peaks {
            band_hz: band,
            prominence_db: options.prominence_db,
            peaks: peaks.clone(),
        }));
        for p in &peaks {
            targets.push(Target {
                frequency_hz: p.frequency_hz,
                order: None,
            });
            peak_eta.push(p.loss_factor);
        }
    }
    if let Some(orders) = &options.orders {
        let at_rest = given.get(ROTATION_RAD_S).is_none_or(|w| *w == 0.0);
        if let Some(o) = orders.iter().find(|o| **o < 0).filter(|_| at_rest) {
            return Err(Error::InvalidOption {
                option: "orders",
                value: None,
                why: format!(
                    "order {o} is negative, but the {noun} is at rest, where the ±n modes \
                     coincide: give n ≥ 0 (negative orders name the backward waves of a rotating {noun})"
                ),
            });
        }
        if orders.len() > targets.len() {
            return Err(Error::InvalidOption {
                option: "orders",
                value: None,
                why: format!(
                    "{} orders given but only {} resonances were found ({})",
                    orders.len(),
                    targets.len(),
                    targets
                        .iter()
                        .map(|t| format!("{:.1} Hz", t.frequency_hz))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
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
        return Err(Error::TooFewResonances {
            model: kind,
            input: None,
            found: targets.len(),
            needed: free.len().max(2),
            band_hz: band,
        });
    }

    // -- start values: the ring's closed form and the tyre's kr, kθ
    let ring_given: Parameters = given
        .iter()
        .filter(|(k, v)| RING_KEYS.contains(&k.as_str()) && v.is_finite())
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
                starts.push((format!("{start_label}, n = {n1}, {n2}"), kr, kt));
            }
        }
    }
    if let (Some(kr), Some(kt)) = (given.get(KR_N_M2), given.get(KTHETA_N_M2)) {
        if kr.is_finite() && kt.is_finite() && *kr > 0.0 && *kt > 0.0 {
            starts.push(("tyre description".into(), *kr, *kt));
        }
    }
    if starts.is_empty() {
        return Err(Error::fit(None, format!(
            "no physical {noun} fits the resonances (no physical start): the two-resonance closed form on {:.2} and {:.2} Hz has no root with kr, kθ > 0 for orders {:?}, and the tyre gives no kr, kθ",
            t1.frequency_hz, t2.frequency_hz, hypotheses
        )));
    }
    steps.push(Step::Start(StartStep {
        candidates: starts
            .iter()
            .map(|(w, kr, kt)| StartCandidate {
                from: w.clone(),
                kr_n_m2: *kr,
                ktheta_n_m2: *kt,
            })
            .collect(),
    }));

    // -- assignment + frequency least squares from each start
    let settings = LsqSettings::default();
    let mut best: Option<(usize, f64, String, assign::RematchOutcome)> = None;
    let mut failures = Vec::new();
    // A start seeds kr, kθ only where they are free (or not given at all): a
    // foundation stiffness left out of --free keeps the tyre file's value.
    let held_given =
        |k: &str| !free.iter().any(|f| f == k) && tyre_gives(&given, k) && given[k] > 0.0;
    for k in [KR_N_M2, KTHETA_N_M2] {
        if !free.iter().any(|f| f == k) && !held_given(k) {
            notes.push(format!(
                "{k} is neither free nor given: held at each start's closed-form value"
            ));
        }
    }
    for (what, kr, kt) in &starts {
        let mut p = given.clone();
        for (k, v) in [(KR_N_M2, *kr), (KTHETA_N_M2, *kt)] {
            if !held_given(k) {
                p.insert(k.into(), v);
            }
        }
        let start = build(&p)?;
        match assign::fit_with_rematching(
            start.as_ref(),
            &free,
            &targets,
            band.1,
            options.radial_share_threshold,
            &settings,
            MAX_ROUNDS,
        ) {
            Ok(o) => {
                // a free parameter driven to 0 or ∞ is not a solution
                let fitted = o.model.parameters();
                let start_p = start.parameters();
                if let Some(k) = free.iter().find(|k| {
                    let (a, b) = (fitted[k.as_str()], start_p[k.as_str()]);
                    !(a.is_finite() && a > 1e-6 * b && a < 1e6 * b)
                }) {
                    failures.push(format!(
                        "{what}: diverged ({k} → {:.3e})",
                        fitted[k.as_str()]
                    ));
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
            Err(Error::Fit { message, .. }) => failures.push(format!("{what}: {message}")),
            Err(e) => failures.push(format!("{what}: {e}")),
        }
    }
    let Some((matched, _, start_name, outcome)) = best else {
        return Err(Error::fit(None, format!(
            "no physical {noun} fits the resonances {} (impossible assignment or inconsistent given parameters); tried: {}",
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
            "{} of {} resonances could not be matched to a visible {noun} mode",
            targets.len() - matched,
            targets.len()
        ));
        let dropped: Vec<String> = targets
            .iter()
            .zip(&outcome.assignment)
            .filter_map(|(t, a)| match (t.order, a) {
                (Some(o), None) => Some(format!("{:.2} Hz (n = {o})", t.frequency_hz)),
                _ => None,
            })
            .collect();
        if !dropped.is_empty() {
            notes.push(format!(
                "--orders not used for {}: resonances are matched to modes in frequency order, \
                 and the {noun} has no such mode there (are the orders in the order of the \
                 resonances' frequencies?)",
                dropped.join(", ")
            ));
        }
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
    steps.push(Step::ResonanceFit(ResonanceFitStep {
        start: start_name.clone(),
        rounds: outcome.rounds,
        stable: outcome.stable,
        rms_log_residual: rms(&outcome.lsq.residuals),
        condition_number: finite(outcome.lsq.condition_number),
        convergence: outcome.lsq.convergence.clone(),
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
        let mut set = Vec::new();
        let mut held = Vec::new();
        for k in LOSS_KEYS {
            if tyre_gives(&given, k) && !free.iter().any(|f| f == k) {
                held.push(k);
                continue;
            }
            final_model.set_parameter(k, eta)?;
            set.push(k);
            // identified by this step (status `from step` unless refined)
            if eta0.is_some() && !all_free.iter().any(|f| f == k) {
                all_free.push(k.to_string());
            }
        }
        steps.push(Step::LossFactors(LossFactorsStep {
            half_power: etas.clone(),
            median: eta0,
            used: if set.is_empty() { None } else { Some(eta) },
            set: set.iter().map(|k| k.to_string()).collect(),
            held_as_given: held.iter().map(|k| k.to_string()).collect(),
        }));
    }
    // The estimate before refinement: the resonance solution with the
    // half-power loss factors the refinement starts from.
    let estimate_params = final_model.parameters();

    // -- whole-curve refinement
    if let (Some(y), true) = (&mobility, options.refine) {
        let mut rfree = free.clone();
        for k in LOSS_KEYS {
            if !rfree.iter().any(|x| x == k) && !tyre_gives(&given, k) {
                rfree.push(k.into());
            }
        }
        // The level fit uses at most `refine_lines` lines of the band (every k-th line):
        // the curve is smooth on that scale and it keeps a fit of a long file fast.
        let thin = y.band(band.0, band.1)?.thin(refine_lines);
        match curve::refine(final_model.as_ref(), &thin, band, &rfree, &settings) {
            Ok((m, res)) => {
                std_error = std_errors(&rfree, &res);
                condition = Some(res.condition_number).filter(|c| c.is_finite());
                undetermined = res.undetermined.iter().map(|i| rfree[*i].clone()).collect();
                steps.push(Step::CurveRefinement(CurveRefinementStep {
                    band_hz: band,
                    free: rfree.clone(),
                    lines: thin.len(),
                    rms_db: rms(&res.residuals),
                    condition_number: finite(res.condition_number),
                    convergence: res.convergence.clone(),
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
    // Judge the assignment on the final model, the one whose table is reported.
    if let Some(w) = resonances.iter().max_by(|a, b| {
        (a.model_hz / a.measured_hz)
            .ln()
            .abs()
            .total_cmp(&(b.model_hz / b.measured_hz).ln().abs())
    }) {
        let dev = w.model_hz / w.measured_hz - 1.0;
        if dev.abs() > 0.05 {
            notes.push(format!(
                "poor resonance match: the resonance at {:.2} Hz is assigned to n = {} ({}), which the fitted {noun} has at {:.2} Hz ({:+.1} %); check {} and the given {noun} parameters",
                w.measured_hz,
                w.order,
                w.branch,
                w.model_hz,
                100.0 * dev,
                if options.orders.is_some() {
                    "the orders given with --orders"
                } else {
                    "the assignment (--orders)"
                }
            ));
        }
    }

    let residuals = mobility.as_ref().and_then(|y| {
        let yb = y.band(band.0, band.1).ok()?;
        let model_y = final_model.mobility(yb.frequency_hz());
        Some(residuals::compute(
            yb.frequency_hz(),
            yb.values(),
            &model_y,
            band,
        ))
    });
    if frf.is_some() && options.resonances_hz.is_some() {
        notes.push("--resonances given: the mobility file was not used".into());
    }
    Ok(FitOutcome {
        given: Vec::new(),
        model: kind,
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
