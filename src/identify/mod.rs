//! Identification: from a measured mobility (or a list of natural
//! frequencies) to model parameters, with honest residuals.
//!
//! Shared machinery lives here — peak picking ([`resonances`]), a
//! Levenberg–Marquardt solver for argmin ([`lsq`]), the whole-curve
//! refinement every model uses ([`curve`]) and the residual measures
//! ([`residuals`]); each model adds its own start estimate (closed forms,
//! Appendix A steps) in its own module.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::model::{ModelKind, ModelOptions, Parameters};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

pub mod assign;
pub mod circumferential;
pub mod curve;
pub mod lsq;
pub mod plate;
pub mod poles;
pub mod receiver;
pub mod residuals;
pub mod resonances;
pub mod ring;
pub mod sdof;
pub mod search;
pub mod steps;
pub mod timoshenko;
pub mod two_resonance;

pub use residuals::Residuals;
pub use steps::Step;

/// Options shared by every model's `fit`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitOptions {
    /// Fit band in Hz (None: the model's default, e.g. 20–400 Hz for the ring).
    pub band_hz: Option<(f64, f64)>,
    /// Circumferential orders to assign to the measured resonances, in order.
    pub orders: Option<Vec<i64>>,
    /// Parameters to identify (None: the model's default free set).
    pub free: Option<Vec<String>>,
    /// Refine against the whole curve after the resonance/procedure estimate.
    pub refine: bool,
    /// High band for the plate's bending estimate (None: top octave of the data).
    pub high_band_hz: Option<(f64, f64)>,
    /// Assumed Bx/By ratio for the plate.
    pub bx_by_ratio: f64,
    /// Natural frequencies (Hz) with optional order, to fit without a mobility file.
    pub resonances_hz: Option<Vec<(f64, Option<i64>)>>,
    /// Peak-picking prominence threshold in dB.
    pub prominence_db: f64,
    /// Where the first stage takes the measured resonances from: the poles
    /// of an LSCF estimate, the peaks of |Y|, or (default) the poles when
    /// they find a mode the peaks miss ([`resonances::fit_resonances`]).
    #[serde(default)]
    pub resonance_source: resonances::ResonanceSource,
    /// Radial share above which a ring/beam mode is taken as visible in a radial mobility.
    pub radial_share_threshold: f64,
    /// Solver settings for the model.
    pub model_options: ModelOptions,
    /// The global stage: space-filling starts, seed, ambiguity threshold
    /// (`--starts`, `--seed`, `--ambiguity-db`; [`search`]).
    #[serde(default)]
    pub search: search::SearchOptions,
    /// Receiver angle of the fitted response, rad from the drive (0: the driving
    /// point), overriding the tyre file and the data file ([`receiver::resolve`]).
    pub receiver_theta_rad: Option<f64>,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            band_hz: None,
            orders: None,
            free: None,
            refine: true,
            high_band_hz: None,
            bx_by_ratio: 2.0,
            resonances_hz: None,
            prominence_db: 1.0,
            resonance_source: resonances::ResonanceSource::Auto,
            radial_share_threshold: 0.3,
            model_options: ModelOptions::default(),
            search: search::SearchOptions::default(),
            receiver_theta_rad: None,
        }
    }
}

impl FitOptions {
    /// Check the options' values (in the library's terms: `prominence_db`,
    /// `radial_share_threshold`, `bx_by_ratio`, `free`, `orders`):
    /// [`Error::InvalidOption`] naming the first wrong one.
    pub fn check(&self) -> Result<()> {
        if !(self.prominence_db.is_finite() && self.prominence_db >= 0.0) {
            return Err(Error::option(
                "prominence_db",
                self.prominence_db,
                "must be a finite number of dB ≥ 0",
            ));
        }
        if !(self.radial_share_threshold >= 0.0 && self.radial_share_threshold <= 1.0) {
            return Err(Error::option(
                "radial_share_threshold",
                self.radial_share_threshold,
                "must be in [0, 1]",
            ));
        }
        if !(self.bx_by_ratio.is_finite() && self.bx_by_ratio > 0.0) {
            return Err(Error::option(
                "bx_by_ratio",
                self.bx_by_ratio,
                "must be a positive number",
            ));
        }
        if self.free.as_ref().is_some_and(|f| f.is_empty()) {
            return Err(Error::InvalidOption {
                option: "free",
                value: None,
                why: "no parameters given".into(),
            });
        }
        if let Some(orders) = &self.orders {
            check_orders(orders)?;
        }
        if let Some(theta) = self.receiver_theta_rad {
            if !theta.is_finite() {
                return Err(Error::option(
                    "receiver_theta_rad",
                    theta,
                    "expected a finite angle in rad",
                ));
            }
        }
        Ok(())
    }
}

/// Check circumferential orders: at least one, each |n| ≤ [`crate::model::MAX_ORDER`].
fn check_orders(orders: &[i64]) -> Result<()> {
    let max = crate::model::MAX_ORDER as u64;
    if orders.is_empty() {
        return Err(Error::InvalidOption {
            option: "orders",
            value: None,
            why: "no orders given".into(),
        });
    }
    if let Some(n) = orders.iter().find(|n| n.unsigned_abs() > max) {
        return Err(Error::InvalidOption {
            option: "orders",
            value: None,
            why: format!("order {n} is out of range (|n| ≤ {max})"),
        });
    }
    Ok(())
}

/// Parse circumferential orders `1,2,3` (integers, |n| ≤ [`crate::model::MAX_ORDER`]),
/// as the option `orders` takes them.
pub fn parse_orders(text: &str) -> Result<Vec<i64>> {
    let mut v = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        v.push(item.parse::<i64>().map_err(|_| Error::InvalidOption {
            option: "orders",
            value: None,
            why: format!("`{item}` is not an integer order"),
        })?);
    }
    check_orders(&v)?;
    Ok(v)
}

/// Parse a comma-separated list of parameter names (`kr_n_m2,ktheta_n_m2`),
/// as the option `free` takes them (checked against the model by the fit).
pub fn parse_free(text: &str) -> Result<Vec<String>> {
    let v: Vec<String> = text
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect();
    if v.is_empty() {
        return Err(Error::InvalidOption {
            option: "free",
            value: None,
            why: "no parameters given".into(),
        });
    }
    Ok(v)
}

/// A measured resonance matched to a model mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatchedResonance {
    /// Measured peak (or given natural frequency), Hz.
    pub measured_hz: f64,
    /// The fitted model's natural frequency of the assigned mode, Hz.
    pub model_hz: f64,
    /// Circumferential order of the assigned mode.
    pub order: i64,
    /// Lateral order (plate).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_order: Option<i64>,
    /// `lower`/`upper` branch (ring, beam) or another label.
    pub branch: String,
    /// Half-power loss factor of the measured peak, when measured.
    pub loss_factor: Option<f64>,
}

/// How an optimiser run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct Convergence {
    /// True when a convergence criterion (not the iteration limit) stopped it.
    pub converged: bool,
    /// Iterations used.
    pub iterations: u64,
    /// Why it stopped, in words.
    pub reason: String,
    /// Final cost `½ Σ r²`.
    pub cost: f64,
}

/// The result of fitting one model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitOutcome {
    /// Which model.
    pub model: ModelKind,
    /// Every parameter of the fitted model (fitted and given), SI, by JSON key.
    pub parameters: Parameters,
    /// Names of the parameters that were identified.
    pub free: Vec<String>,
    /// Standard errors of the identified parameters (same units), from the
    /// Jacobian and the residual variance.
    pub std_error: Parameters,
    /// Condition number of the scaled Jacobian at the solution.
    pub condition_number: Option<f64>,
    /// Parameters the data do not determine (rank deficiency or huge condition number).
    pub undetermined: Vec<String>,
    /// Parameters held at the value given in the tyre description's model
    /// section (`[ring]`, `[plate]`, …; for the Timoshenko beam also the
    /// `[ring]` values it takes); the others that are neither free nor
    /// given come from the geometry and material or a model default. Filled
    /// by [`fit`] (the model-generic entry).
    #[serde(default)]
    pub given: Vec<String>,
    /// Measured resonances matched to model modes.
    pub resonances: Vec<MatchedResonance>,
    /// The estimate before whole-curve refinement, with its name
    /// (`resonance_estimate` for ring/beam, `procedure_estimate` for the plate).
    pub estimate: Option<NamedEstimate>,
    /// Residuals of the final model against the data over the fit band.
    pub residuals: Option<Residuals>,
    /// Optimiser status of the last stage.
    pub convergence: Convergence,
    /// Steps of the procedure with what each used and found, for the engineer to check.
    pub steps: Vec<Step>,
    /// Remarks: validity limits, skipped steps, assumptions.
    pub notes: Vec<String>,
    /// The global stage's record (starts, seed, the distinct minima best
    /// first, ambiguous parameters); None when no whole-curve stage ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<search::SearchSummary>,
}

impl FitOutcome {
    /// Where the measured resonances of the first stage came from, as its
    /// `resonances` step says: [`resonances::ResonanceSource::Poles`] or
    /// `Peaks`; None for a given list of natural frequencies (or no such step).
    pub fn resonance_source(&self) -> Option<resonances::ResonanceSource> {
        use resonances::ResonanceSource;
        self.steps.iter().find_map(|s| match s {
            Step::Resonances(steps::ResonancesStep::Peaks { .. }) => Some(ResonanceSource::Peaks),
            Step::Resonances(steps::ResonancesStep::Poles { .. }) => Some(ResonanceSource::Poles),
            _ => None,
        })
    }

    /// How the value of parameter `key` was obtained, for tables:
    /// `undetermined` (free, but the data do not determine it), `fitted`
    /// (identified, with a standard error; `fitted, σ > 100 %` when that error
    /// exceeds the value), `from step` (identified by a
    /// procedure step without a standard error: the plate's s and η_s from the
    /// rim anti-resonance, held in the refinement, or any step's value with
    /// `--no-refine`),
    /// `ambiguous` (free, but another minimum within the ambiguity threshold
    /// puts it more than 10 % away: [`FitOutcome::search`] has its range),
    /// `given` (the tyre file's model section), `derived` (the plate's
    /// `bxy_n_m = √(Bx By)` when not given) or `held` (from the geometry and
    /// material, or a model default; the notes say which steps were skipped).
    pub fn parameter_status(&self, key: &str) -> &'static str {
        let has = |v: &[String]| v.iter().any(|k| k == key);
        if has(&self.undetermined) {
            "undetermined"
        } else if self
            .search
            .as_ref()
            .is_some_and(|s| s.ambiguity(key).is_some())
        {
            "ambiguous"
        } else if has(&self.free) {
            let v = self.parameters.get(key).copied().unwrap_or(f64::NAN);
            match self.std_error.get(key).copied().filter(|e| e.is_finite()) {
                Some(e) if e > v.abs() => "fitted, σ > 100 %",
                Some(_) => "fitted",
                None => "from step",
            }
        } else if has(&self.given) {
            "given"
        } else if self.model == ModelKind::Plate && key == BXY_N_M {
            "derived"
        } else {
            "held"
        }
    }
}

/// A named intermediate estimate.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct NamedEstimate {
    /// `resonance_estimate` or `procedure_estimate`.
    pub name: String,
    /// Parameter values of the estimate.
    pub parameters: Parameters,
}

/// Fit `kind` to the data: a mobility `frf` (any quantity, converted) or,
/// with `options.resonances_hz`, a list of natural frequencies. The ring, beam and
/// plate are fitted to the response the data file holds — the driving point or a
/// receiver ([`receiver::resolve`]: the option, the data file's own statement, the
/// tyre file), said in the notes when it is not simply the tyre file's.
pub fn fit(
    kind: ModelKind,
    frf: Option<&Frf>,
    tyre: &TyreDescription,
    options: &FitOptions,
) -> Result<FitOutcome> {
    if frf.is_none() && options.resonances_hz.is_none() {
        return Err(Error::InvalidOption {
            option: "resonances",
            value: None,
            why: "no data: give a mobility or a list of natural frequencies".into(),
        });
    }
    if kind == ModelKind::Sdof {
        return sdof::fit(frf, tyre, options);
    }
    // the receiver of the fitted response (driving point or transfer)
    let (tyre, receiver_notes) = receiver::resolve(frf, tyre, options.receiver_theta_rad)?;
    let fit_with = |options: &FitOptions| match kind {
        ModelKind::Ring => ring::fit(frf, &tyre, options),
        ModelKind::Plate => plate::fit(frf, &tyre, options),
        _ => timoshenko::fit(frf, &tyre, options),
    };
    let mut outcome = match fit_with(options) {
        // The default takes the poles when they find modes the peaks miss; a
        // model that cannot be fitted to them (an FE curve whose peaks are
        // groups of modes, more than the model has) is fitted to the peaks.
        Err(e)
            if options.resonance_source == resonances::ResonanceSource::Auto
                && frf.is_some()
                && options.resonances_hz.is_none() =>
        {
            let peaks = FitOptions {
                resonance_source: resonances::ResonanceSource::Peaks,
                ..options.clone()
            };
            let why = e.to_string();
            let mut o = fit_with(&peaks).map_err(|_| e)?;
            o.notes.insert(
                0,
                format!("resonances from the peaks of |Y|: the fit to the poles failed ({why})"),
            );
            o
        }
        // With the poles fitted, the fit to the peaks is the check: a minimum
        // of the whole curve lower by more than 0.001 dB rms wins (the poles'
        // extra targets can lead the first stage into another basin). A fit
        // already down to the data's noise floor (no "suspect minimum") is in
        // no wrong basin, and the second fit is not run.
        Ok(o)
            if options.resonance_source == resonances::ResonanceSource::Auto
                && o.resonance_source() == Some(resonances::ResonanceSource::Poles)
                && !at_noise_floor(&o) =>
        {
            let peaks = FitOptions {
                resonance_source: resonances::ResonanceSource::Peaks,
                ..options.clone()
            };
            let rms = |o: &FitOutcome| o.residuals.as_ref().map_or(f64::INFINITY, |r| r.rms_db);
            match fit_with(&peaks) {
                Ok(mut p) if rms(&p) < rms(&o) - 1e-3 => {
                    p.notes.insert(
                        0,
                        format!(
                            "resonances from the peaks of |Y|: the fit to the poles ended at {:.3} dB rms, to the peaks at {:.3} dB",
                            rms(&o),
                            rms(&p)
                        ),
                    );
                    p
                }
                _ => o,
            }
        }
        r => r?,
    };
    outcome.notes.splice(0..0, receiver_notes);
    Ok(outcome)
}

/// True when the fit's residual is down to the data's own noise floor
/// (`search::noise::is_suspect` false): a minimum no other start can improve on
/// by more than the noise.
fn at_noise_floor(o: &FitOutcome) -> bool {
    let floor = o.search.as_ref().and_then(|s| s.noise_floor_db);
    match (o.residuals.as_ref(), floor) {
        (Some(r), Some(f)) => !search::noise::is_suspect(r.rms_db, f),
        _ => false,
    }
}

/// What every model's `fit` does last, so that a caller of
/// [`ring::fit`] gets what [`fit`] gives: the poor-fit note (RMS > 6 dB or
/// FRAC < 0.5 over the fit band) and [`FitOutcome::given`] (the parameters
/// held at the tyre description's model section; the beam also takes the
/// `[ring]` values, `docs/timoshenko.md` §3).
pub(crate) fn finish(
    kind: ModelKind,
    tyre: &TyreDescription,
    mut outcome: FitOutcome,
) -> FitOutcome {
    if let Some(r) = &outcome.residuals {
        if r.frac < 0.5 || r.rms_db > 6.0 {
            outcome.notes.push(format!(
                "poor fit: RMS {:.1} dB, FRAC {:.3} over {:.0}–{:.0} Hz — the fitted {kind} does not describe these data there (check the band, the resonances found and the given parameters)",
                r.rms_db, r.frac, r.band_hz.0, r.band_hz.1
            ));
        }
    }
    let mut section = tyre.section_numbers(kind.name()).unwrap_or_default();
    if kind == ModelKind::Timoshenko {
        for (k, v) in tyre.section_numbers("ring").unwrap_or_default() {
            section.entry(k).or_insert(v);
        }
    }
    outcome.given = outcome
        .parameters
        .keys()
        .filter(|k| section.contains_key(*k) && !outcome.free.contains(k))
        .cloned()
        .collect();
    outcome
}

/// Check that `kind` can be set up for a fit from `tyre` (the parameters a
/// fit cannot identify are given or derivable), without any data: what every
/// fit would fail on first.
pub fn check_tyre(kind: ModelKind, tyre: &TyreDescription) -> Result<()> {
    match kind {
        ModelKind::Ring => crate::model::ring::RingModel::from_tyre(tyre).map(|_| ()),
        ModelKind::Plate => plate::given_for_fit(tyre).map(|_| ()),
        ModelKind::Timoshenko => timoshenko::given_for_fit(tyre).map(|_| ()),
        ModelKind::Sdof => Ok(()),
    }
}

/// Parse a list of natural frequencies `114,137:2,165` (Hz, optional
/// `:order`), as the option `resonances` takes them.
pub fn parse_resonance_list(text: &str) -> Result<Vec<(f64, Option<i64>)>> {
    let bad = |item: &str, why: &str| Error::option("resonances", item, why);
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (f, o) = match item.split_once(':') {
            Some((f, o)) => (f, Some(o)),
            None => (item, None),
        };
        let fv: f64 = f
            .trim()
            .parse()
            .map_err(|_| bad(item, "not a frequency in Hz"))?;
        if !(fv.is_finite() && fv > 0.0) {
            return Err(bad(item, "must be a positive frequency"));
        }
        let ov = match o {
            Some(o) => Some(
                o.trim()
                    .parse::<i64>()
                    .map_err(|_| bad(item, "the order is not an integer"))?,
            ),
            None => None,
        };
        out.push((fv, ov));
    }
    if out.is_empty() {
        return Err(Error::InvalidOption {
            option: "resonances",
            value: None,
            why: "no frequencies given".into(),
        });
    }
    Ok(out)
}

/// Parameters by key with their standard errors, for tables.
pub fn parameter_table(outcome: &FitOutcome) -> BTreeMap<String, (f64, Option<f64>)> {
    outcome
        .parameters
        .iter()
        .map(|(k, v)| (k.clone(), (*v, outcome.std_error.get(k).copied())))
        .collect()
}
