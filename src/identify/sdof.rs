//! SDOF identification (docs/sdof.md §1): the first resonance f0 of |Y|, its
//! half-power loss factor `η = Δf/f0` (for a mobility exactly `2ξ`), the
//! mass M from the mass line above f0 or given (`sdof.mass_kg` in the tyre
//! file), then `K = M (2π f0)²`, `C = η M 2π f0 = 2ξ√(KM)`; optionally
//! refined against the whole curve over the model's validity band.
//!
//! Mass line: `1/Y = C + i(ωM − K/ω)` exactly for an SDOF, so with
//! `K = M ω0²`, `Im(1/Y) = M (ω − ω0²/ω)`; M is the least-squares slope of
//! `Im(1/Y)` against `ω − ω0²/ω` over `[2 f0, 10 f0]` (which tends to the
//! mass line `|Y| → 1/(ωM)` well above f0 and corrects it nearer f0).
//!
//! The SDOF model is valid only near the first resonance; the outcome says so.

use std::f64::consts::PI;

use crate::identify::steps::{
    FirstResonanceStep, MassStep, SdofClosedFormStep, SdofFrequencyStep, SdofRefinementStep, Step,
};

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::resonances::{fit_resonances, ResonanceSource};
use crate::identify::{residuals, search};
use crate::identify::{Convergence, FitOptions, FitOutcome, MatchedResonance, NamedEstimate};
use crate::model::sdof::SdofModel;
use crate::model::{MobilityModel, ModelKind, Parameters};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// Mass (kg) from the mass line: least-squares slope of `Im(1/Y)` against
/// `ω − ω0²/ω` over the lines with `lo_hz ≤ f ≤ hi_hz`. None without usable lines.
pub fn mass_from_mass_line(
    mobility: &Frf,
    f0_hz: f64,
    lo_hz: f64,
    hi_hz: f64,
) -> Option<(f64, usize)> {
    let w0 = 2.0 * PI * f0_hz;
    let mut sxy = 0.0;
    let mut sxx = 0.0;
    let mut count = 0usize;
    for (f, y) in mobility.frequency_hz().iter().zip(mobility.values()) {
        if *f < lo_hz || *f > hi_hz || *f <= 0.0 || y.norm() == 0.0 {
            continue;
        }
        let w = 2.0 * PI * f;
        let x = w - w0 * w0 / w;
        let inv = y.inv();
        sxy += x * inv.im;
        sxx += x * x;
        count += 1;
    }
    if count == 0 || sxx <= 0.0 {
        return None;
    }
    let m = sxy / sxx;
    (m.is_finite() && m > 0.0).then_some((m, count))
}

/// Half-width factor of the default SDOF refinement band around the first peak.
const LOCAL_BAND_FACTOR: f64 = 1.25;

/// Fit the SDOF model to a mobility (or to a given first natural frequency
/// with a given mass).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    fit_data(frf, tyre, options).map(|o| super::finish(ModelKind::Sdof, tyre, o))
}

fn fit_data(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let given_mass = tyre.number("sdof", MASS_KG)?;
    if let Some(m) = given_mass {
        if !(m.is_finite() && m > 0.0) {
            return Err(tyre.locate(
                "sdof",
                Error::parameter(MASS_KG, format!("must be > 0 kg (got {m})")),
            ));
        }
    }
    let mut steps = Vec::new();
    let mut notes = Vec::new();

    let Some(frf) = frf else {
        return fit_from_frequency(given_mass, options);
    };

    let mobility = frf.mobility()?;
    let band = options.band_hz.unwrap_or((
        mobility.frequency_hz()[0],
        mobility.frequency_hz()[mobility.len() - 1],
    ));
    let data = mobility.band(band.0, band.1)?;

    // 1. First resonance and its loss factor: a peak with its half-power
    // bandwidth, or a pole (`options.resonance_source`).
    let found = fit_resonances(&data, band, options.prominence_db, options.resonance_source)?;
    if found.used == ResonanceSource::Poles {
        notes.push(found.note.clone());
    }
    steps.push(found.step(band, options.prominence_db));
    let peaks = found.resonances;
    let first = peaks.first().ok_or(Error::TooFewResonances {
        model: ModelKind::Sdof,
        input: None,
        found: 0,
        needed: 1,
        band_hz: band,
    })?;
    let f0 = first.frequency_hz;
    let eta = match first.loss_factor {
        Some(eta) => eta,
        None => {
            notes.push(format!(
                "the half-power bandwidth of the {f0:.2} Hz peak is not in the data: damping set to 0 before refinement"
            ));
            0.0
        }
    };
    steps.push(Step::FirstResonance(FirstResonanceStep {
        frequency_hz: f0,
        level_db: first.level_db,
        prominence_db: first.prominence_db,
        half_power_loss_factor: first.loss_factor,
        peaks_found: peaks.len(),
    }));

    // 2. Mass: given, or from the mass line above f0.
    let mass = match given_mass {
        Some(m) => {
            steps.push(Step::Mass(MassStep {
                source: "given ([sdof] mass_kg)".into(),
                band_hz: None,
                points: None,
                mass_kg: m,
            }));
            m
        }
        None => {
            let (lo, hi) = (2.0 * f0, (10.0 * f0).min(band.1));
            let (m, used) = mass_from_mass_line(&data, f0, lo, hi).ok_or_else(|| {
                if hi <= lo {
                    Error::fit(None, format!(
                        "no data on the mass line above the first resonance: it starts at 2 f0 = {lo:.1} Hz, above the band's top {:.1} Hz; give [sdof] mass_kg in the tyre file or widen the band",
                        band.1
                    ))
                } else {
                    Error::fit(None, format!(
                        "no data on the mass line above the first resonance ({lo:.1}–{hi:.1} Hz): give [sdof] mass_kg in the tyre file or widen the band"
                    ))
                }
            })?;
            steps.push(Step::Mass(MassStep {
                source: "mass line: least squares of Im(1/Y) = M (ω − ω0²/ω)".into(),
                band_hz: Some((lo, hi)),
                points: Some(used),
                mass_kg: m,
            }));
            m
        }
    };

    // 3. Closed forms.
    let w0 = 2.0 * PI * f0;
    let k = mass * w0 * w0;
    let c = eta * mass * w0;
    steps.push(Step::SdofClosedForm(SdofClosedFormStep {
        stiffness_n_m: k,
        damping_n_s_m: c,
        equations: "K = M (2π f0)², C = η M 2π f0 = 2ξ √(K M)".into(),
    }));
    let mut estimate = Parameters::new();
    estimate.insert(MASS_KG.into(), mass);
    estimate.insert(STIFFNESS_N_M.into(), k);
    estimate.insert(DAMPING_N_S_M.into(), c);
    let start = SdofModel::from_parameters(&estimate, &options.model_options)?;

    // 4. Optional whole-curve refinement. The SDOF describes only the first
    // resonance, so by default it is refined on a local band around the
    // measured peak, f0/1.25 … 1.25 f0 (∩ validity band ∩ data); a given
    // `--band` is used as is.
    let (vlo, vhi) = start.validity_band_hz();
    let fit_band = match options.band_hz {
        Some(b) => b,
        None => (
            (f0 / LOCAL_BAND_FACTOR).max(vlo).max(band.0),
            (f0 * LOCAL_BAND_FACTOR).min(vhi).min(band.1),
        ),
    };
    let default_free: Vec<String> = if given_mass.is_some() {
        vec![STIFFNESS_N_M.into(), DAMPING_N_S_M.into()]
    } else {
        vec![MASS_KG.into(), STIFFNESS_N_M.into(), DAMPING_N_S_M.into()]
    };
    let free = options.free.clone().unwrap_or(default_free);
    crate::params::check_free(&free, ModelKind::Sdof)?;
    let mut model: Box<dyn MobilityModel> = Box::new(start.clone());
    let mut std_error = Parameters::new();
    let mut condition_number = None;
    let mut undetermined = Vec::new();
    let mut convergence = Convergence {
        converged: true,
        iterations: 0,
        reason: "closed-form resonance estimate (no optimisation)".into(),
        cost: f64::NAN,
    };
    let refine_free: Vec<String> = free
        .iter()
        .filter(|n| start.parameters()[n.as_str()] > 0.0)
        .cloned()
        .collect();
    let mut search_summary = None;
    if options.refine && !refine_free.is_empty() {
        // Global stage (docs/identification.md): the closed-form estimate and a
        // space-filling design around it, every line of the local band.
        let stage = data.band(fit_band.0, fit_band.1).and_then(|b| {
            search::stage::refine_globally(
                &start,
                &b,
                &refine_free,
                &[],
                usize::MAX,
                &options.search,
            )
        });
        match stage {
            Ok(st) => {
                std_error = st.std_error;
                undetermined = st.undetermined;
                condition_number = st.condition_number;
                convergence = st.convergence.clone();
                steps.push(Step::SdofRefinement(SdofRefinementStep {
                    band_hz: fit_band,
                    free: refine_free.clone(),
                    iterations: st.convergence.iterations,
                    converged: st.convergence.converged,
                }));
                notes.extend(st.notes);
                model = st.model;
                search_summary = Some(st.summary);
            }
            Err(e) => {
                notes.push(format!(
                    "whole-curve refinement failed ({e}); the resonance estimate is reported"
                ));
                convergence.converged = false;
                convergence.reason = format!("refinement failed: {e}");
            }
        }
    }

    let fitted = model.parameters();
    let f0_model = model.modes(0)[0].frequency_hz;
    // A refined loss factor far from the peak's half-power one means the peak is
    // not a single mode (a tyre's first peak is often a group of close modes).
    let modal_eta = model.modes(0)[0].loss_factor;
    if let (Some(m), Some(h)) = (modal_eta, first.loss_factor) {
        if m > 2.0 * h || m < 0.5 * h {
            notes.push(format!(
                "the refined SDOF loss factor C/√(KM) = {m:.3} differs from the peak's half-power η = {h:.3} by more than 2×: the first peak is probably several close modes, which one SDOF cannot represent"
            ));
        }
    }
    let (blo, bhi) = model.validity_band_hz();
    notes.push(format!(
        "the SDOF model is valid only near the first resonance (f0 = {f0_model:.2} Hz; validity band {blo:.1}–{bhi:.1} Hz); it does not describe the tyre's higher modes"
    ));

    // 5. Residuals over the fit band.
    let fit_data = data.band(fit_band.0, fit_band.1)?;
    let res = residuals::compute(
        fit_data.frequency_hz(),
        fit_data.values(),
        &model.mobility(fit_data.frequency_hz()),
        fit_band,
    );
    if let Some(s) = &search_summary {
        notes.extend(search::stage::suspect_note(res.rms_db, s.noise_floor_db));
    }

    Ok(FitOutcome {
        given: Vec::new(),
        model: ModelKind::Sdof,
        parameters: fitted,
        free,
        std_error,
        condition_number,
        undetermined,
        resonances: vec![MatchedResonance {
            measured_hz: f0,
            model_hz: f0_model,
            order: 0,
            lateral_order: None,
            branch: "sdof".into(),
            loss_factor: first.loss_factor,
        }],
        estimate: Some(NamedEstimate {
            name: "resonance_estimate".into(),
            parameters: estimate,
        }),
        residuals: Some(res),
        convergence,
        steps,
        notes,
        search: search_summary,
    })
}

/// `--resonances` without a mobility: f0 is the first given frequency; the
/// mass must be given; damping is not determined (0).
fn fit_from_frequency(given_mass: Option<f64>, options: &FitOptions) -> Result<FitOutcome> {
    let list = options
        .resonances_hz
        .as_ref()
        .ok_or_else(|| Error::InvalidOption {
            option: "resonances",
            value: None,
            why: "no data: give a mobility or a list of natural frequencies".into(),
        })?;
    let f0 = list.iter().map(|(f, _)| *f).fold(f64::INFINITY, f64::min);
    let mass = given_mass.ok_or_else(|| {
        Error::NotInTyre {
            model: ModelKind::Sdof,
            key: MASS_KG.into(),
            why: "fitting the SDOF model to natural frequencies alone needs [sdof] mass_kg in the tyre file".into(),
        }
    })?;
    let w0 = 2.0 * PI * f0;
    let mut p = Parameters::new();
    p.insert(MASS_KG.into(), mass);
    p.insert(STIFFNESS_N_M.into(), mass * w0 * w0);
    p.insert(DAMPING_N_S_M.into(), 0.0);
    let model = SdofModel::from_parameters(&p, &options.model_options)?;
    let (blo, bhi) = model.validity_band_hz();
    Ok(FitOutcome {
        given: Vec::new(),
        model: ModelKind::Sdof,
        parameters: p.clone(),
        free: vec![STIFFNESS_N_M.into()],
        std_error: Parameters::new(),
        condition_number: None,
        undetermined: vec![DAMPING_N_S_M.into()],
        resonances: vec![MatchedResonance {
            measured_hz: f0,
            model_hz: model.natural_frequency_hz(),
            order: 0,
            lateral_order: None,
            branch: "sdof".into(),
            loss_factor: None,
        }],
        estimate: Some(NamedEstimate {
            name: "resonance_estimate".into(),
            parameters: p,
        }),
        residuals: None,
        convergence: Convergence {
            converged: true,
            iterations: 0,
            reason: "closed form K = M (2π f0)²".into(),
            cost: f64::NAN,
        },
        search: None,
        steps: vec![Step::SdofFrequency(SdofFrequencyStep {
            frequency_hz: f0,
            mass_kg: mass,
            source: "given natural frequency (lowest of the `resonances` option) and [sdof] mass_kg".into(),
        })],
        notes: vec![
            "damping is not determined by natural frequencies alone (set to 0)".into(),
            format!(
                "the SDOF model is valid only near the first resonance (f0 = {f0:.2} Hz; validity band {blo:.1}–{bhi:.1} Hz)"
            ),
        ],
    })
}
