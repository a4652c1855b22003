//! Whole-curve refinement shared by every model: adjust the free parameters
//! (in log space: all are positive) so that the model's level
//! `20 log10 |Y_model|` matches the measured level over a band, weighted by
//! coherence when present.
//!
//! IN PROGRESS on main: the signature below is the contract.

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::lsq::{LsqResult, LsqSettings};
use crate::model::MobilityModel;

/// Refine `free` parameters of `model` against `measured` (any quantity; converted to
/// mobility) over `band_hz`. Returns the refined model and the optimiser's result
/// (x, std errors in log space: σ_p ≈ p·σ_ln p).
pub fn refine(
    model: &dyn MobilityModel,
    measured: &Frf,
    band_hz: (f64, f64),
    free: &[String],
    settings: &LsqSettings,
) -> Result<(Box<dyn MobilityModel>, LsqResult)> {
    let _ = (model, measured, band_hz, free, settings);
    Err(Error::Fit("curve refinement not built yet".into()))
}
