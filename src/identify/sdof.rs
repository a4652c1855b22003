//! PLACEHOLDER: replaced by the sdof identification.

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::{FitOptions, FitOutcome};
use crate::tyre::TyreDescription;

/// Fit the sdof model (placeholder).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let _ = (frf, tyre, options);
    Err(Error::Usage(
        "fitting the sdof model is not built yet".into(),
    ))
}
