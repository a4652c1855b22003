//! Identification of the ring's foundation stiffnesses kr, kθ (and loss factors)
//! from resonances and the whole mobility curve (docs/ring.md §2.1).

use crate::identify::steps::{Step, TyreStep};

use crate::error::Result;
use crate::frf::Frf;
use crate::identify::circumferential::{self, Circumferential};
use crate::identify::{FitOptions, FitOutcome};
use crate::model::ring::{RingModel, RING_VALIDITY_HI_HZ};
use crate::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use crate::tyre::TyreDescription;

/// Default fit band of the ring, Hz (its validity, docs/ring.md §2).
pub const DEFAULT_BAND_HZ: (f64, f64) = (20.0, RING_VALIDITY_HI_HZ);

/// Most lines used by the whole-curve refinement (the band is thinned to this).
const REFINE_LINES: usize = 400;

pub use crate::identify::two_resonance::{
    closed_form_two_resonances, physical_two_resonance_roots,
};

/// Fit the ring (docs/ring.md §2.1) to a mobility `frf` (any quantity) or to
/// `options.resonances_hz`: ring parameters from the tyre description
/// (`RingModel::from_tyre`), then the shared circumferential flow
/// ([`circumferential::fit`]: peaks in the band, default 20–400 Hz; closed-form starts
/// for the given orders or several order hypotheses, plus the tyre's kr, kθ;
/// assignment and frequency least squares from each start, the best one being the
/// `resonance_estimate`; half-power loss factors; whole-curve refinement of the free
/// parameters and the three loss factors over the band, thinned to 400 lines).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let (given, notes) = RingModel::from_tyre(tyre)?;
    let model_options = ModelOptions {
        tolerance: options.model_options.tolerance.max(1e-6),
        ..options.model_options.clone()
    };
    let build = |p: &Parameters| -> Result<Box<dyn MobilityModel>> {
        Ok(Box::new(RingModel::from_parameters(p, &model_options)?))
    };
    let tyre_step = Step::Tyre(TyreStep {
        given: given.clone(),
        derived: None,
    });
    circumferential::fit(
        Circumferential {
            kind: ModelKind::Ring,
            noun: "ring",
            given,
            notes,
            tyre_step,
            default_band_hz: DEFAULT_BAND_HZ,
            validity_hi_hz: RING_VALIDITY_HI_HZ,
            start_label: "closed form",
            refine_lines: REFINE_LINES,
            build: &build,
        },
        frf,
        options,
    )
    .map(|o| super::finish(ModelKind::Ring, tyre, o))
}
