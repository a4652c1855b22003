//! Residual measures of a model against a measured mobility: RMS and max
//! |ΔL| in dB, per one-third-octave band, and the frequency response
//! assurance criterion `FRAC = |Σ Y_m* Y_a|² / (Σ|Y_m|² Σ|Y_a|²)`.
//!
//! IN PROGRESS on main: the signatures below are the contract.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// Residuals in one band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandResidual {
    /// Band centre (Hz; nominal one-third-octave centre for the table rows).
    pub centre_hz: f64,
    /// Lower band edge, Hz.
    pub lo_hz: f64,
    /// Upper band edge, Hz.
    pub hi_hz: f64,
    /// Number of frequency lines in the band.
    pub points: usize,
    /// RMS of `L_model − L_measured`, dB.
    pub rms_db: f64,
    /// Max |L_model − L_measured|, dB.
    pub max_abs_db: f64,
    /// Mean `L_model − L_measured` (bias), dB.
    pub mean_db: f64,
    /// FRAC over the band, in [0, 1].
    pub frac: f64,
}

/// Residuals over the fit band and per one-third-octave band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residuals {
    /// Fit band `[lo, hi]` in Hz.
    pub band_hz: (f64, f64),
    /// RMS level difference over the band, dB.
    pub rms_db: f64,
    /// Max absolute level difference over the band, dB.
    pub max_abs_db: f64,
    /// FRAC over the band.
    pub frac: f64,
    /// Points used.
    pub points: usize,
    /// One-third-octave table (bands that hold at least one line).
    pub third_octave: Vec<BandResidual>,
}

/// Residuals of `model` (mobility at `frequency_hz`) against `measured` mobility, over `band_hz`.
pub fn compute(
    frequency_hz: &[f64],
    measured: &[Complex64],
    model: &[Complex64],
    band_hz: (f64, f64),
) -> Residuals {
    let _ = (frequency_hz, measured, model);
    Residuals {
        band_hz,
        rms_db: f64::NAN,
        max_abs_db: f64::NAN,
        frac: f64::NAN,
        points: 0,
        third_octave: Vec::new(),
    }
}
