//! Identification of the orthotropic plate (docs/plate.md §4.1, paper Appendix A after
//! Andersson et al. 2001), then a whole-curve refinement.
//!
//! Steps, each recorded in `FitOutcome::steps` with what it used:
//!
//! 1. **Foundation s** from the rim–tyre anti-resonance f₁ (mass–spring–mass,
//!    Eq. 22–23): `s = (2πf₁)² m_rim / (lx ly)`, `m_rim = rig.rim_mass_kg`; η_s
//!    from the half-power width of 1/|Y| around f₁. The anti-resonance is sought
//!    below the first resonance peak of the data.
//! 2. **Bending**: `Y∞ = 1/(8 √(m″ Bxy))` (Eq. 24) fitted to the mean of Re Y over
//!    the high band (default: the top octave of the data):
//!    `Bxy = 1/(64 m″ ⟨Re Y⟩²)`, `Bx = √r Bxy`, `By = Bxy/√r` with `r = Bx/By`
//!    (`FitOptions::bx_by_ratio`, default 2); η_b from the half-power widths of
//!    peaks in the high band when there are any.
//! 3. **Tensions**: each resonance f_j below 1.9× the first one is taken as
//!    lateral order 1, circumferential order m_j (frequency order, or
//!    `FitOptions::orders`), giving
//!    `kx² T0x + ky₁² T0y = m″(2πf_j)² − (Bx kx⁴ + 2 Bxy kx² ky₁² + By ky₁⁴) − s`;
//!    solved by non-negative least squares (rows scaled by `m″(2πf_j)²`).
//! 4. **η_t** from the resonances' half-power loss factors:
//!    `η_j D = η_t D_T + η_b D_B + η_s s` per resonance (D_T, D_B the tension and
//!    bending parts of D_{1,m}), median over the resonances.
//! 5. **Refinement** of the free parameters against the whole level curve
//!    ([`crate::identify::curve::refine`], on by default).
//!
//! Parameters given in the tyre file's `plate` section are held fixed unless
//! named in `FitOptions::free`; the default free set is what steps 1–4 could
//! determine from the data at hand.
//!
//! One file per step (`foundation`, `bending`, `tension` for steps 3
//! and 4, `refine`); each writes what it determined into the working
//! estimate and hands on a typed result the later steps need (the
//! anti-resonance, the resonances used with their orders, the refined model).

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::resonances::{find_peaks, PeakSettings};
use crate::identify::steps::Step;
use crate::identify::{residuals, search};
use crate::identify::{FitOptions, FitOutcome, MatchedResonance, NamedEstimate};
use crate::model::plate::PlateModel;
use crate::model::{MobilityModel, ModelKind, Parameters};
use crate::params::keys::*;
use crate::params::require;
use crate::tyre::TyreDescription;

mod bending;
mod foundation;
mod refine;
mod tension;

pub use bending::{bx_by_from_bxy, bxy_from_mean_real_mobility};
pub use foundation::{foundation_step, FoundationEstimate};
pub use tension::nnls_tensions;

/// Most lines passed to the whole-curve refinement (every k-th line of the band is kept).
pub const MAX_REFINE_LINES: usize = 800;

/// Resonances above this multiple of the first one are not taken as lateral order 1.
pub const LATERAL_ONE_SPAN: f64 = 1.9;

pub(super) fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// The plate parameters a fit starts from ([`PlateModel::from_tyre`]), with
/// the dimensions and surface mass it cannot do without.
pub fn given_for_fit(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
    let (given, derived) = PlateModel::from_tyre(tyre)?;
    for key in [LX_M, LY_M, MASS_PER_AREA_KG_M2] {
        if !given.contains_key(key) {
            return Err(Error::NotInTyre {
                model: ModelKind::Plate,
                key: key.into(),
                why: "needed to fit the plate: give it in the [plate] section, or give a [ring] section \
                 (radius_m, width_m, mass_per_length_kg_m) or geometry + material"
                    .into(),
            });
        }
    }
    Ok((given, derived))
}

/// Fit the plate model (docs/plate.md §4.1): `frf` is a measured mobility (any quantity;
/// converted), or `None` with `options.resonances_hz` (tension step only).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    fit_procedure(frf, tyre, options).map(|o| super::finish(ModelKind::Plate, tyre, o))
}

/// What every step reads: the options, the tyre's fixed values and the data.
pub(super) struct Setup<'a> {
    /// The file fitted (its path names the input in errors).
    frf: Option<&'a Frf>,
    /// The fit options.
    options: &'a FitOptions,
    /// The plate's own section of the tyre description (values held unless named free).
    plate_section: Parameters,
    /// `rig.rim_mass_kg`, kg.
    rim_mass_kg: Option<f64>,
    /// Circumference lx, m.
    lx_m: f64,
    /// Width ly, m.
    ly_m: f64,
    /// Surface mass m″, kg/m².
    mass_per_area_kg_m2: f64,
    /// The data as mobility, m/(N s).
    mobility: Option<Frf>,
    /// First and last line of the data, Hz ((0, 0) without data).
    data_band_hz: (f64, f64),
    /// The first resonance peak of the data, Hz.
    first_peak_hz: Option<f64>,
}

impl Setup<'_> {
    /// True when the tyre's plate section gives `key` and it is not named free.
    fn is_fixed(&self, key: &str) -> bool {
        self.plate_section.contains_key(key) && !self.named_free(key)
    }

    /// True when `FitOptions::free` names `key`.
    fn named_free(&self, key: &str) -> bool {
        self.options
            .free
            .as_ref()
            .is_some_and(|f| f.iter().any(|x| x == key))
    }
}

/// The working estimate the steps fill in, with the fit log.
pub(super) struct Working {
    /// Given values, then the steps' results.
    est: Parameters,
    /// What the steps determined from the data (the default free set).
    determined: Vec<&'static str>,
    /// Notes for the fit document.
    notes: Vec<String>,
    /// One record per step.
    steps: Vec<Step>,
}

impl Working {
    /// Set `key` to `value` unless the tyre file fixes it.
    fn put(&mut self, setup: &Setup<'_>, key: &str, value: f64) {
        if !setup.is_fixed(key) {
            self.est.insert(key.to_string(), value);
        }
    }
}

/// Check the options and the tyre, convert the data to mobility: what the
/// steps start from.
fn set_up<'a>(
    frf: Option<&'a Frf>,
    tyre: &TyreDescription,
    options: &'a FitOptions,
) -> Result<(Setup<'a>, Working)> {
    let (given, derived) = given_for_fit(tyre)?;
    let notes: Vec<String> = derived
        .iter()
        .map(|d| format!("derived from the tyre description: {d}"))
        .collect();
    if !(options.bx_by_ratio.is_finite() && options.bx_by_ratio > 0.0) {
        return Err(Error::option(
            "bx_by_ratio",
            options.bx_by_ratio,
            "must be a positive number",
        ));
    }
    let lx_m = require(&given, ModelKind::Plate, LX_M)?;
    let ly_m = require(&given, ModelKind::Plate, LY_M)?;
    let mass_per_area_kg_m2 = require(&given, ModelKind::Plate, MASS_PER_AREA_KG_M2)?;
    // Keys the tyre file fixed (its own plate section, and derived dimensions).
    let plate_section = tyre.section_numbers("plate")?;
    let rim_mass_kg = tyre.number("rig", RIM_MASS_KG)?;
    if let Some(m) = rim_mass_kg {
        if !(m.is_finite() && m > 0.0) {
            return Err(tyre.locate(
                "rig",
                Error::parameter(RIM_MASS_KG, format!("must be > 0 kg (got {m})")),
            ));
        }
    }
    let mobility = match frf {
        Some(f) => Some(f.mobility()?),
        None => None,
    };
    let data_band_hz = match &mobility {
        Some(y) => (y.frequency_hz()[0], y.frequency_hz()[y.len() - 1]),
        None => (0.0, 0.0),
    };
    let first_peak_hz = mobility.as_ref().and_then(|y| {
        find_peaks(
            y,
            &PeakSettings {
                band_hz: None,
                prominence_db: options.prominence_db,
            },
        )
        .ok()
        .and_then(|p| p.first().map(|r| r.frequency_hz))
    });
    let setup = Setup {
        frf,
        options,
        plate_section,
        rim_mass_kg,
        lx_m,
        ly_m,
        mass_per_area_kg_m2,
        mobility,
        data_band_hz,
        first_peak_hz,
    };
    let work = Working {
        est: given,
        determined: Vec::new(),
        notes,
        steps: Vec::new(),
    };
    Ok((setup, work))
}

/// Fit band: the option, or the data above the plate's lower validity limit
/// (50 Hz) and above the rim–tyre mass–spring–mass region (3× the anti-resonance).
fn fit_band(setup: &Setup<'_>, antiresonance_hz: Option<f64>) -> (f64, f64) {
    let (data_lo, data_hi) = setup.data_band_hz;
    match (setup.options.band_hz, &setup.mobility) {
        (Some(b), _) => b,
        (None, Some(_)) => {
            let mut lo = data_lo.max(50.0);
            if let Some(fa) = antiresonance_hz {
                lo = lo.max(3.0 * fa);
            }
            (lo.min(data_hi), data_hi)
        }
        (None, None) => (0.0, f64::INFINITY),
    }
}

/// The parameters refined: `FitOptions::free`, or what the steps determined
/// and the tyre does not give; every other value of the plate section is
/// restored in the working estimate.
fn free_set(setup: &Setup<'_>, work: &mut Working) -> Result<Vec<String>> {
    let free: Vec<String> = match &setup.options.free {
        Some(f) => f.clone(),
        None => work
            .determined
            .iter()
            .filter(|k| !setup.plate_section.contains_key(**k))
            .map(|k| k.to_string())
            .collect(),
    };
    for (k, v) in &setup.plate_section {
        if !free.iter().any(|f| f == k) {
            work.est.insert(k.clone(), *v);
        }
    }
    crate::params::check_free(&free, ModelKind::Plate)?;
    Ok(free)
}

/// Matched resonances against the final model (lateral order 1), with a note
/// when the nearest n = 1 mode of the fitted model is another order.
fn matched_resonances(
    model: &PlateModel,
    used: &[tension::Lateral1],
    notes: &mut Vec<String>,
) -> Vec<MatchedResonance> {
    let modes = model.modes_with_lateral(60, 1);
    let mut matched = Vec::new();
    for (r, m) in used {
        let (fm, _) = model.eigenfrequency((*m).max(0) as usize, 1);
        if let Some(near) = modes.iter().min_by(|a, b| {
            (a.frequency_hz - r.frequency_hz)
                .abs()
                .total_cmp(&(b.frequency_hz - r.frequency_hz).abs())
        }) {
            if near.order != *m {
                notes.push(format!(
                    "resonance at {:.1} Hz was assigned m = {m}; the fitted model's nearest n = 1 mode is m = {} at {:.1} Hz \
                     (modes closer than their bandwidth merge into one peak)",
                    r.frequency_hz, near.order, near.frequency_hz
                ));
            }
        }
        matched.push(MatchedResonance {
            measured_hz: r.frequency_hz,
            model_hz: fm,
            order: *m,
            lateral_order: Some(1),
            branch: "lateral n=1".into(),
            loss_factor: r.loss_factor,
        });
    }
    matched
}

fn fit_procedure(
    frf: Option<&Frf>,
    tyre: &TyreDescription,
    options: &FitOptions,
) -> Result<FitOutcome> {
    let (setup, mut work) = set_up(frf, tyre, options)?;
    // Step 1: foundation s from the rim anti-resonance.
    let foundation = foundation::run(&setup, &mut work);
    let band = fit_band(&setup, foundation.antiresonance_hz);
    // Step 2: bending from the high-band mean of Re Y.
    bending::run(&setup, &mut work)?;
    // Step 3: tensions from resonances taken as lateral order 1; step 4: η_t.
    let mut tensions = tension::run(&setup, &mut work, band)?;
    if !tensions.used.is_empty() {
        tension::eta_t(&setup, &mut work, &tensions.used);
    }
    // Given values win for parameters not named free.
    let free = free_set(&setup, &mut work)?;
    let model = PlateModel::from_parameters(&work.est, &options.model_options)?;
    let procedure = NamedEstimate {
        name: "procedure_estimate".into(),
        parameters: model.parameters(),
    };
    // Step 5: whole-curve refinement.
    let refined = refine::run(
        &setup,
        &mut work,
        model,
        &free,
        band,
        foundation,
        &mut tensions.used,
    )?;
    let model = refined.model;
    let mut notes = work.notes;
    let resonances = matched_resonances(&model, &tensions.used, &mut notes);

    let residuals = setup.mobility.as_ref().and_then(|y| {
        let data = y.band(band.0, band.1).ok()?;
        let model_y: Vec<Complex64> = model.mobility(data.frequency_hz());
        Some(residuals::compute(
            data.frequency_hz(),
            data.values(),
            &model_y,
            band,
        ))
    });
    if let (Some(r), Some(s)) = (&residuals, &refined.search) {
        notes.extend(search::stage::suspect_note(r.rms_db, s.noise_floor_db));
    }
    let (vlo, vhi) = model.validity_band_hz();
    if band.0 < vlo || band.1 > vhi {
        notes.push(format!(
            "fit band {:.0}–{:.0} Hz extends beyond the plate model's validity ({vlo:.0}–{vhi:.0} Hz)",
            band.0, band.1
        ));
    }

    Ok(FitOutcome {
        given: Vec::new(),
        model: ModelKind::Plate,
        parameters: model.parameters(),
        free,
        std_error: refined.std_error,
        condition_number: refined.condition_number,
        undetermined: refined.undetermined,
        resonances,
        estimate: Some(procedure),
        residuals,
        convergence: refined.convergence,
        steps: work.steps,
        notes,
        search: refined.search,
    })
}
