//! The identification flow shared by the circumferential models (ring, docs/ring.md §2.1, and
//! Timoshenko beam, docs/ring.md §2.1 applied to docs/timoshenko.md §3): both have foundation stiffnesses kr, kθ,
//! three loss factors and resonances of circumferential order n.
//!
//! 1. resonance peaks in the band with half-power loss factors, or the LSCF poles
//!    ([`fit_resonances`], `options.resonance_source`), or a
//!    given list of natural frequencies; `--orders` assigned in frequency order;
//! 2. start values from the ring's two-resonance closed form
//!    ([`two_resonance::physical_two_resonance_roots`]; for the beam its shear-rigid limit) on
//!    the first two peaks, for the given orders or each of [`START_ORDERS`], plus the
//!    tyre's kr, kθ when it gives them;
//! 3. for each start: assignment to the visible modes and least squares on
//!    `ln(f_model/f_meas)`, re-matched until stable ([`assign::fit_with_rematching`]);
//!    a start that drives a free parameter to 0 or ∞ is rejected; the best start
//!    (most peaks matched, then least cost) wins: the `resonance_estimate`;
//! 4. loss factors from the median half-power bandwidth, then the global
//!    whole-curve stage ([`search::stage::refine_globally`]: the resonance
//!    estimate, every other start's frequency solution and a space-filling design,
//!    each refined by least squares on the level curve) over the free parameters
//!    and the loss factors the tyre does not give; residuals ([`residuals::compute`]),
//!    and the `suspect minimum` note when they stay far above the data's noise floor.
//!
//! The models supply only what differs: their parameter keys, the values the tyre
//! gives, the model builder and the number of lines the refinement uses.
//!
//! [`fit`] runs these as stage functions, each handing on a typed result:
//! `Data` (mobility and band), `Targets` (resonances with their orders and
//! half-power loss factors), the start list, `ResonanceEstimate` (the best
//! start's frequency solution), the loss-factor step's model, and
//! `Refinement` (the whole-curve stage).

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::assign::{self, RematchOutcome, Target};
use crate::identify::lsq::{LsqResult, LsqSettings};
use crate::identify::resonances::{fit_resonances, ResonanceSource};
use crate::identify::steps::{
    finite, CurveRefinementStep, LossFactorsStep, ResonanceFitStep, ResonancesStep, StartCandidate,
    StartStep, Step,
};
use crate::identify::{
    residuals, search, two_resonance, Convergence, FitOptions, FitOutcome, MatchedResonance,
    NamedEstimate,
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

/// Peaks of a transfer mobility this far (dB) below its highest are not resonances
/// the fit uses (see [`fit`]).
pub const TRANSFER_PEAK_DROP_DB: f64 = 20.0;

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
pub(crate) fn std_errors(free: &[String], res: &LsqResult) -> Parameters {
    free.iter()
        .zip(&res.std_error)
        .filter(|(_, s)| s.is_finite())
        .map(|(k, s)| (k.clone(), *s))
        .collect()
}

/// Root mean square of `r` (0 for none).
pub(crate) fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        return 0.0;
    }
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

fn tyre_gives(given: &Parameters, key: &str) -> bool {
    given.get(key).is_some_and(|v| v.is_finite())
}

/// The fixed inputs of every stage: the model's description, the free
/// parameters asked for, the options.
struct Context<'s, 'a> {
    kind: ModelKind,
    noun: &'a str,
    given: &'s Parameters,
    start_label: &'a str,
    build: &'a dyn Fn(&Parameters) -> Result<Box<dyn MobilityModel>>,
    free: &'s [String],
    options: &'s FitOptions,
}

/// The notes and step records of a fit, in the order the stages write them.
struct Log {
    notes: Vec<String>,
    steps: Vec<Step>,
}

/// The data a fit works on: the mobility (absent when fitting to a list of
/// resonances) and the fit band within it.
struct Data {
    /// The measured mobility, m/(N s).
    mobility: Option<Frf>,
    /// Fit band, Hz.
    band_hz: (f64, f64),
}

/// The resonances the frequency fit matches, with their half-power loss factors.
struct Targets {
    /// Frequencies with the orders given for them.
    targets: Vec<Target>,
    /// Per target: the half-power loss factor of its peak, when measured.
    peak_eta: Vec<Option<f64>>,
}

/// A start of the frequency fit: where it comes from, kr, kθ (N/m²).
type Start = (String, f64, f64);

/// The best start's frequency solution: the `resonance_estimate`.
struct ResonanceEstimate {
    /// The winning start's assignment and least squares.
    outcome: RematchOutcome,
    /// The parameters the frequency fit freed (kr, kθ only when the full set found no start).
    freq_free: Vec<String>,
    /// Every successful start's solution, the global stage's other starts.
    alternatives: Vec<(String, Parameters)>,
}

/// What the whole-curve stage changes (the resonance estimate's values when
/// it is off or fails).
struct Refinement {
    model: Box<dyn MobilityModel>,
    free: Vec<String>,
    std_error: Parameters,
    condition_number: Option<f64>,
    undetermined: Vec<String>,
    convergence: Convergence,
    search: Option<search::SearchSummary>,
}

/// The mobility of `frf` (unless resonances are given) and the fit band:
/// the option or the model's default, within the data.
fn data_stage(
    cx: &Context<'_, '_>,
    frf: Option<&Frf>,
    default_band_hz: (f64, f64),
    validity_hi_hz: f64,
    log: &mut Log,
) -> Result<Data> {
    let noun = cx.noun;
    let mobility = match frf {
        Some(f) if cx.options.resonances_hz.is_none() => Some(f.mobility()?),
        _ => None,
    };
    let mut band = cx.options.band_hz.unwrap_or(default_band_hz);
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
        log.notes.push(format!(
            "band reaches {} Hz: the {noun} is valid below about {validity_hi_hz} Hz (waves across the width)",
            band.1
        ));
    }
    Ok(Data {
        mobility,
        band_hz: band,
    })
}

/// Step 1: the resonances (a given list, or the peaks of the mobility in the
/// band; the weak maxima of a transfer mobility left out), the given orders
/// assigned in frequency order, and at least as many as there are free parameters.
fn targets_stage(cx: &Context<'_, '_>, data: &Data, log: &mut Log) -> Result<Targets> {
    let (options, given, noun) = (cx.options, cx.given, cx.noun);
    let band = data.band_hz;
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
        log.steps.push(Step::Resonances(ResonancesStep::List {
            frequencies_hz: list.iter().map(|x| x.0).collect(),
        }));
    } else if let Some(y) = &data.mobility {
        // peaks of |Y| or poles (options.resonance_source; docs/poles.md §7)
        let found = fit_resonances(y, band, options.prominence_db, options.resonance_source)?;
        log.steps.push(found.step(band, options.prominence_db));
        if found.used == ResonanceSource::Poles {
            log.notes.push(found.note.clone());
        }
        let peaks = found.resonances;
        // A transfer mobility (receiver θ ≠ 0) dips into antiresonances between modes of
        // opposite sign at the receiver, and the maxima between two dips need not be
        // resonances: peaks more than TRANSFER_PEAK_DROP_DB below the highest one are
        // not used (a mode that weak at the receiver is not a visible one either).
        let transfer = given.get(RECEIVER_THETA_RAD).is_some_and(|t| *t != 0.0);
        let top = peaks
            .iter()
            .map(|p| p.level_db)
            .fold(f64::NEG_INFINITY, f64::max);
        for p in &peaks {
            if transfer && p.level_db < top - TRANSFER_PEAK_DROP_DB {
                log.notes.push(format!(
                    "peak at {:.2} Hz not used: {:.1} dB below the highest of this transfer mobility (a maximum between antiresonances)",
                    p.frequency_hz,
                    top - p.level_db
                ));
                continue;
            }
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
                     coincide: give n ≥ 0 (negative orders name the forward waves of a {noun} rotating at Ω > 0)"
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
    let needed = cx.free.len().max(2);
    if targets.len() < needed {
        return Err(Error::TooFewResonances {
            model: cx.kind,
            input: None,
            found: targets.len(),
            needed,
            band_hz: band,
        });
    }
    Ok(Targets { targets, peak_eta })
}

/// Step 2: the starts — the ring's two-resonance closed form on the two
/// lowest resonances for each order hypothesis, and the tyre's kr, kθ.
fn starts_stage(cx: &Context<'_, '_>, targets: &[Target], log: &mut Log) -> Result<Vec<Start>> {
    let given = cx.given;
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
    let mut starts: Vec<Start> = Vec::new();
    for &(n1, n2) in &hypotheses {
        if n1 < 0 || n2 < 0 || n1 == n2 {
            continue;
        }
        if let Ok(roots) = two_resonance::physical_two_resonance_roots(
            &ring_given,
            (n1, t1.frequency_hz),
            (n2, t2.frequency_hz),
        ) {
            for (kr, kt) in roots {
                starts.push((format!("{}, n = {n1}, {n2}", cx.start_label), kr, kt));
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
            "no physical {} fits the resonances (no physical start): the two-resonance closed form on {:.2} and {:.2} Hz has no root with kr, kθ > 0 for orders {:?}, and the tyre gives no kr, kθ",
            cx.noun, t1.frequency_hz, t2.frequency_hz, hypotheses
        )));
    }
    log.steps.push(Step::Start(StartStep {
        candidates: starts
            .iter()
            .map(|(w, kr, kt)| StartCandidate {
                from: w.clone(),
                kr_n_m2: *kr,
                ktheta_n_m2: *kt,
            })
            .collect(),
    }));
    Ok(starts)
}

/// The best of the starts and every start's solution (see `resonance_stage`).
type StartsRun = (
    Option<(usize, f64, String, RematchOutcome)>,
    Vec<String>,
    Vec<(String, Parameters)>,
);

/// Assignment and frequency least squares of `free` from every start; a start
/// driving a free parameter to 0 or ∞ is rejected.
fn run_starts(
    cx: &Context<'_, '_>,
    starts: &[Start],
    targets: &[Target],
    band_hi_hz: f64,
    held_given: &dyn Fn(&str) -> bool,
    free: &[String],
) -> StartsRun {
    let settings = LsqSettings::default();
    let mut best: Option<(usize, f64, String, RematchOutcome)> = None;
    let mut failures = Vec::new();
    // every start's frequency solution: the alternative assignments the
    // whole-curve stage starts from as well
    let mut alternatives: Vec<(String, Parameters)> = Vec::new();
    for (what, kr, kt) in starts {
        let mut p = cx.given.clone();
        for (k, v) in [(KR_N_M2, *kr), (KTHETA_N_M2, *kt)] {
            if !held_given(k) {
                p.insert(k.into(), v);
            }
        }
        let start = match (cx.build)(&p) {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{what}: {e}"));
                continue;
            }
        };
        match assign::fit_with_rematching(
            start.as_ref(),
            free,
            targets,
            band_hi_hz,
            cx.options.radial_share_threshold,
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
                alternatives.push((
                    what.clone(),
                    free.iter()
                        .map(|k| (k.clone(), fitted[k.as_str()]))
                        .collect(),
                ));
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
    (best, failures, alternatives)
}

/// Step 3: the frequency fit from every start, the best one the
/// `resonance_estimate` (with kr, kθ only free when the full set fits no start
/// and the whole-curve stage follows), and notes on what it left unmatched.
fn resonance_stage(
    cx: &Context<'_, '_>,
    starts: &[Start],
    targets: &Targets,
    data: &Data,
    log: &mut Log,
) -> Result<ResonanceEstimate> {
    let (free, given, noun) = (cx.free, cx.given, cx.noun);
    let targets = &targets.targets;
    // A start seeds kr, kθ only where they are free (or not given at all): a
    // foundation stiffness left out of --free keeps the tyre file's value.
    let held_given =
        |k: &str| !free.iter().any(|f| f == k) && tyre_gives(given, k) && given[k] > 0.0;
    for k in [KR_N_M2, KTHETA_N_M2] {
        if !free.iter().any(|f| f == k) && !held_given(k) {
            log.notes.push(format!(
                "{k} is neither free nor given: held at each start's closed-form value"
            ));
        }
    }
    let band_hi = data.band_hz.1;
    let (mut best, mut failures, mut alternatives) =
        run_starts(cx, starts, targets, band_hi, &held_given, free);
    // With more than kr, kθ free, the resonances alone may not fix a start; the
    // estimate is then made with kr, kθ only (the rest at the tyre's values) and
    // the whole-curve stage frees them all.
    let mut freq_free = free.to_vec();
    if best.is_none() && data.mobility.is_some() && cx.options.refine {
        let reduced: Vec<String> = free
            .iter()
            .filter(|k| *k == KR_N_M2 || *k == KTHETA_N_M2)
            .cloned()
            .collect();
        if !reduced.is_empty() && reduced.len() < free.len() {
            let (b, f, a) = run_starts(cx, starts, targets, band_hi, &held_given, &reduced);
            if b.is_some() {
                log.notes.push(format!(
                    "resonance estimate with only {} free (the others at the tyre's values): with {} free no start fitted the resonances ({})",
                    reduced.join(", "),
                    free.join(", "),
                    failures.join("; ")
                ));
                freq_free = reduced;
                best = b;
                alternatives = a;
            }
            failures.extend(f);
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
        log.notes.push(format!(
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
            log.notes.push(format!(
                "the `orders` option not used for {}: resonances are matched to modes in frequency order, \
                 and the {noun} has no such mode there (are the orders in the order of the \
                 resonances' frequencies?)",
                dropped.join(", ")
            ));
        }
    }
    if !outcome.stable {
        log.notes.push(format!(
            "the mode assignment had not settled after {} rounds",
            outcome.rounds
        ));
    }
    if !outcome.lsq.convergence.converged {
        log.notes.push(format!(
            "frequency least squares did not converge: {}",
            outcome.lsq.convergence.reason
        ));
    }
    log.steps.push(Step::ResonanceFit(ResonanceFitStep {
        start: start_name,
        rounds: outcome.rounds,
        stable: outcome.stable,
        rms_log_residual: rms(&outcome.lsq.residuals),
        condition_number: finite(outcome.lsq.condition_number),
        convergence: outcome.lsq.convergence.clone(),
    }));
    Ok(ResonanceEstimate {
        outcome,
        freq_free,
        alternatives,
    })
}

/// Step 4a: the loss factors the tyre does not give set to the median
/// half-power loss factor of the matched peaks (or [`DEFAULT_LOSS_FACTOR`]).
/// Returns the model the refinement starts from and the parameters counted
/// as identified so far.
fn loss_factor_stage(
    cx: &Context<'_, '_>,
    estimate: &ResonanceEstimate,
    targets: &Targets,
    data: &Data,
    log: &mut Log,
) -> Result<(Box<dyn MobilityModel>, Vec<String>)> {
    let (free, given) = (cx.free, cx.given);
    let mut all_free = free.to_vec();
    let mut model: Box<dyn MobilityModel> = estimate.outcome.model.clone_box();
    let mut etas: Vec<f64> = estimate
        .outcome
        .assignment
        .iter()
        .zip(&targets.peak_eta)
        .filter_map(|(a, e)| a.as_ref().and(*e))
        .filter(|e| e.is_finite() && *e > 0.0)
        .collect();
    etas.sort_by(f64::total_cmp);
    let eta0 = etas.get(etas.len() / 2).copied();
    if data.mobility.is_some() {
        let eta = eta0.unwrap_or_else(|| {
            log.notes.push(format!(
                "no half-power bandwidth measured: loss factors start at {DEFAULT_LOSS_FACTOR}"
            ));
            DEFAULT_LOSS_FACTOR
        });
        let mut set = Vec::new();
        let mut held = Vec::new();
        for k in LOSS_KEYS {
            if tyre_gives(given, k) && !free.iter().any(|f| f == k) {
                held.push(k);
                continue;
            }
            model.set_parameter(k, eta)?;
            set.push(k);
            // identified by this step (status `from step` unless refined)
            if eta0.is_some() && !all_free.iter().any(|f| f == k) {
                all_free.push(k.to_string());
            }
        }
        log.steps.push(Step::LossFactors(LossFactorsStep {
            half_power: etas.clone(),
            median: eta0,
            used: if set.is_empty() { None } else { Some(eta) },
            set: set.iter().map(|k| k.to_string()).collect(),
            held_as_given: held.iter().map(|k| k.to_string()).collect(),
        }));
    }
    Ok((model, all_free))
}

/// Step 4b: the global whole-curve stage over the free parameters and the loss
/// factors the tyre does not give, from `model` and the other starts'
/// solutions; the resonance estimate stays when it is off or fails.
fn refinement_stage(
    cx: &Context<'_, '_>,
    estimate: &ResonanceEstimate,
    start: (Box<dyn MobilityModel>, Vec<String>),
    data: &Data,
    refine_lines: usize,
    log: &mut Log,
) -> Result<Refinement> {
    let (options, given) = (cx.options, cx.given);
    let band = data.band_hz;
    let lsq = &estimate.outcome.lsq;
    let mut r = Refinement {
        model: start.0,
        free: start.1,
        std_error: std_errors(&estimate.freq_free, lsq),
        condition_number: Some(lsq.condition_number).filter(|c| c.is_finite()),
        undetermined: lsq
            .undetermined
            .iter()
            .map(|i| estimate.freq_free[*i].clone())
            .collect(),
        convergence: lsq.convergence.clone(),
        search: None,
    };
    if let (Some(y), true) = (&data.mobility, options.refine) {
        let mut rfree = cx.free.to_vec();
        for k in LOSS_KEYS {
            if !rfree.iter().any(|x| x == k) && !tyre_gives(given, k) {
                rfree.push(k.into());
            }
        }
        // The level fit uses at most `refine_lines` lines of the band (every k-th line):
        // the curve is smooth on that scale and it keeps a fit of a long file fast.
        // Global stage (docs/identification.md): the resonance estimate, every other
        // start's frequency solution, and the space-filling design.
        let yb = y.band(band.0, band.1)?;
        match search::stage::refine_globally(
            r.model.as_ref(),
            &yb,
            &rfree,
            &estimate.alternatives,
            refine_lines,
            &options.search,
        ) {
            Ok(st) => {
                r.std_error = st.std_error;
                r.condition_number = st.condition_number;
                r.undetermined = st.undetermined;
                log.steps.push(Step::CurveRefinement(CurveRefinementStep {
                    band_hz: band,
                    free: rfree.clone(),
                    lines: st.lines,
                    rms_db: st.rms_db,
                    condition_number: r.condition_number,
                    convergence: st.convergence.clone(),
                }));
                if !st.convergence.converged {
                    log.notes.push(format!(
                        "curve refinement did not converge: {}",
                        st.convergence.reason
                    ));
                }
                log.notes.extend(st.notes);
                r.convergence = st.convergence;
                r.model = st.model;
                r.free = rfree;
                r.search = Some(st.summary);
            }
            Err(e) => {
                log.notes.push(format!(
                    "curve refinement failed ({e}); the resonance estimate is reported"
                ));
                r.convergence.converged = false;
            }
        }
    } else if data.mobility.is_some() {
        let from_poles = log
            .steps
            .iter()
            .any(|s| matches!(s, Step::Resonances(ResonancesStep::Poles { .. })));
        log.notes.push(if from_poles {
            "curve refinement off (the `refine` option off): the resonance estimate from the poles is reported".into()
        } else {
            "curve refinement off (the `refine` option off): peaks of a damped mobility are not natural frequencies, so kr, kθ may be biased by a few per cent".into()
        });
    }
    if !r.undetermined.is_empty() {
        log.notes.push(format!(
            "not determined by the data: {}",
            r.undetermined.join(", ")
        ));
    }
    Ok(r)
}

/// The matched resonances with the final model's frequencies, and the
/// `poor resonance match` note when one is more than 5 % off.
fn matched_stage(
    cx: &Context<'_, '_>,
    model: &dyn MobilityModel,
    targets: &Targets,
    outcome: &RematchOutcome,
    band: (f64, f64),
    log: &mut Log,
) -> Vec<MatchedResonance> {
    let noun = cx.noun;
    let hi = targets
        .targets
        .iter()
        .map(|t| t.frequency_hz)
        .fold(band.1, f64::max)
        * 1.5;
    let final_modes = model.modes(assign::order_limit(model, hi));
    let mut resonances = Vec::new();
    for ((t, a), eta) in targets
        .targets
        .iter()
        .zip(&outcome.assignment)
        .zip(&targets.peak_eta)
    {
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
            log.notes.push(format!(
                "poor resonance match: the resonance at {:.2} Hz is assigned to n = {} ({}), which the fitted {noun} has at {:.2} Hz ({:+.1} %); check {} and the given {noun} parameters",
                w.measured_hz,
                w.order,
                w.branch,
                w.model_hz,
                100.0 * dev,
                if cx.options.orders.is_some() {
                    "the orders given with the `orders` option"
                } else {
                    "the assignment (the `orders` option)"
                }
            ));
        }
    }
    resonances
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
        notes,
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
    let mut log = Log {
        notes,
        steps: vec![tyre_step],
    };
    if given.get(ROTATION_RAD_S).is_some_and(|w| *w != 0.0) {
        log.notes
            .push("rotation_rad_s ≠ 0: the closed-form start assumes a ring at rest".into());
    }
    let cx = Context {
        kind,
        noun,
        given: &given,
        start_label,
        build,
        free: &free,
        options,
    };

    let data = data_stage(&cx, frf, default_band_hz, validity_hi_hz, &mut log)?;
    let targets = targets_stage(&cx, &data, &mut log)?;
    let starts = starts_stage(&cx, &targets.targets, &mut log)?;
    let estimate = resonance_stage(&cx, &starts, &targets, &data, &mut log)?;
    let start = loss_factor_stage(&cx, &estimate, &targets, &data, &mut log)?;
    // The estimate before refinement: the resonance solution with the
    // half-power loss factors the refinement starts from.
    let estimate_params = start.0.parameters();
    let refined = refinement_stage(&cx, &estimate, start, &data, refine_lines, &mut log)?;
    let band = data.band_hz;
    let resonances = matched_stage(
        &cx,
        refined.model.as_ref(),
        &targets,
        &estimate.outcome,
        band,
        &mut log,
    );

    let residuals = data.mobility.as_ref().and_then(|y| {
        let yb = y.band(band.0, band.1).ok()?;
        let model_y = refined.model.mobility(yb.frequency_hz());
        Some(residuals::compute(
            yb.frequency_hz(),
            yb.values(),
            &model_y,
            band,
        ))
    });
    let mut notes = log.notes;
    if let (Some(r), Some(s)) = (&residuals, &refined.search) {
        notes.extend(search::stage::suspect_note(r.rms_db, s.noise_floor_db));
    }
    if frf.is_some() && options.resonances_hz.is_some() {
        notes.push(
            "resonances given (the `resonances` option): the mobility file was not used".into(),
        );
    }
    Ok(FitOutcome {
        given: Vec::new(),
        model: kind,
        parameters: refined.model.parameters(),
        free: refined.free,
        std_error: refined.std_error,
        condition_number: refined.condition_number,
        undetermined: refined.undetermined,
        resonances,
        estimate: Some(NamedEstimate {
            name: "resonance_estimate".into(),
            parameters: estimate_params,
        }),
        residuals,
        convergence: refined.convergence,
        steps: log.steps,
        notes,
        search: refined.search,
    })
}
