//! Identification of the Timoshenko beam's foundation stiffnesses kr, kθ (and
//! loss factors) with the ring's resonance machinery (docs/ring.md §2.1 applied to docs/timoshenko.md §3):
//! beam values from the tyre description ([`TimoshenkoModel::given_from_tyre`]),
//! then the flow shared with the ring ([`circumferential::fit`]), whose starts are
//! the ring's two-resonance closed form (the shear-rigid limit of the beam) and
//! whose refinement uses every line of the band.

use crate::identify::steps::{Step, TyreStep};

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::circumferential::{self, Circumferential};
use crate::identify::{FitOptions, FitOutcome};
use crate::model::timoshenko::{Method, TimoshenkoModel};
use crate::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// Default fit band, Hz (the beam, like the ring, is valid below about 400 Hz).
pub const DEFAULT_BAND_HZ: (f64, f64) = (20.0, 400.0);

/// The beam parameters a fit starts from ([`TimoshenkoModel::given_from_tyre`]),
/// with the shear stiffness and rotary inertia the fit cannot do without.
pub fn given_for_fit(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
    let (given, notes) = TimoshenkoModel::given_from_tyre(tyre)?;
    for k in [SHEAR_STIFFNESS_N, ROTARY_INERTIA_KG_M] {
        if !given.contains_key(k) {
            return Err(Error::NotInTyre {
                model: ModelKind::Timoshenko,
                key: k.into(),
                why: "not in [timoshenko] and cannot be derived from [geometry]/[material] (tread_thickness_m, young_pa, poisson, density_kg_m3)".into(),
            });
        }
    }
    Ok((given, notes))
}

/// Fit the Timoshenko beam to a mobility (any quantity) or to `options.resonances_hz`
/// (the shared circumferential flow, [`circumferential::fit`], on the whole band).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let (given, mut notes) = given_for_fit(tyre)?;
    let mut model_options = ModelOptions {
        tolerance: options.model_options.tolerance.max(1e-7),
        ..options.model_options.clone()
    };
    if model_options.method != Method::Harmonic {
        notes.push(format!(
            "identification uses the exact harmonic solution; the requested method `{}` applies to simulation only",
            model_options.method.name()
        ));
        model_options.method = Method::Harmonic;
    }
    let build = |p: &Parameters| -> Result<Box<dyn MobilityModel>> {
        Ok(Box::new(TimoshenkoModel::from_parameters(
            p,
            &model_options,
        )?))
    };
    let tyre_step = Step::Tyre(TyreStep {
        given: given.clone(),
        derived: Some(notes.clone()),
    });
    circumferential::fit(
        Circumferential {
            kind: ModelKind::Timoshenko,
            noun: "beam",
            given,
            notes,
            tyre_step,
            default_band_hz: DEFAULT_BAND_HZ,
            validity_hi_hz: DEFAULT_BAND_HZ.1,
            start_label: "ring closed form",
            refine_lines: usize::MAX,
            build: &build,
        },
        frf,
        options,
    )
    .map(|o| super::finish(ModelKind::Timoshenko, tyre, o))
}
