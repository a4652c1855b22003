//! Resonance peaks of a mobility: located between frequency lines, with a
//! half-power loss factor and a prominence threshold.
//!
//! IN PROGRESS on main: the signatures below are the contract.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frf::Frf;

/// One peak of |Y|.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resonance {
    /// Peak frequency, interpolated between lines, Hz.
    pub frequency_hz: f64,
    /// Peak level, dB re 1 m/(N s).
    pub level_db: f64,
    /// Half-power loss factor `η = Δf/f0` when both −3 dB points are in the data.
    pub loss_factor: Option<f64>,
    /// Prominence above the higher of the two neighbouring minima, dB.
    pub prominence_db: f64,
}

/// Peak-picking settings.
#[derive(Debug, Clone)]
pub struct PeakSettings {
    /// Band (Hz) to search (None: all data).
    pub band_hz: Option<(f64, f64)>,
    /// Minimum prominence in dB.
    pub prominence_db: f64,
}

impl Default for PeakSettings {
    fn default() -> Self {
        PeakSettings {
            band_hz: None,
            prominence_db: 1.0,
        }
    }
}

/// Peaks of |Y| (the FRF is converted to mobility), in frequency order.
pub fn find_peaks(frf: &Frf, settings: &PeakSettings) -> Result<Vec<Resonance>> {
    let _ = (frf, settings);
    Err(Error::Fit("resonance finder not built yet".into()))
}

/// Anti-resonances: peaks of 1/|Y| (minima of the mobility), same fields
/// (level is that of Y at the minimum; loss factor from the half-power width of 1/|Y|).
pub fn find_antiresonances(frf: &Frf, settings: &PeakSettings) -> Result<Vec<Resonance>> {
    let _ = (frf, settings);
    Err(Error::Fit("anti-resonance finder not built yet".into()))
}
