//! The tyre models: each computes a radial driving-point (or transfer)
//! mobility `Y(ω)` in m/(N s) from SI parameters, lists its natural
//! frequencies, and exposes its parameters by their JSON keys so that one
//! identification engine can fit any of them.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub mod mass_spring;
pub mod plate;
pub mod ring;
pub mod sdof;
pub mod timoshenko;

pub use crate::params::{
    check_known_keys, check_value, parameter_unit, require, ModelKind, Parameters,
};

/// One natural frequency of a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// Circumferential order n (ring, beam) or m (plate). For a rotating ring or
    /// beam (`e^{i(nθ + ωt)}`, ω > 0) the wave of order n travels towards −θ: against
    /// the rotation (backward) when nΩ > 0, with it (forward) when nΩ < 0.
    pub order: i64,
    /// Lateral order (plate `n ≥ 1`), absent for the one-dimensional models.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lateral_order: Option<i64>,
    /// `lower`/`upper` branch of the ring dispersion, or another label.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub branch: Option<String>,
    /// Natural frequency in Hz.
    pub frequency_hz: f64,
    /// Radial share of the mode shape `|A|²/(|A|²+|B|²)` where defined.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radial_share: Option<f64>,
    /// Modal loss factor where defined: for the ring, the beam and the SDOF the
    /// true loss factor `Im ω_c²/Re ω_c²` (to first order); for the plate the
    /// paper's Eq. 18, `Im √(D/m″)/Re √(D/m″) ≈ η_D/2` with `η_D = Im D/Re D`
    /// (a damping-ratio-like quantity, `docs/plate.md` §4).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
}

/// Highest circumferential order the tools list or accept (`orders`, `max_order`).
pub const MAX_ORDER: usize = 10_000;

/// How the Timoshenko beam's mobility is computed (`docs/timoshenko.md` §3);
/// the other models have one method each. Serialised as `harmonic`,
/// `fd-modal`, `fd-direct`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Exact per-harmonic 3×3 solve.
    #[default]
    Harmonic,
    /// Finite differences, FRF by modal superposition.
    FdModal,
    /// Finite differences, FRF by a dense LU solve per frequency.
    FdDirect,
}

impl Method {
    /// Parse `harmonic`, `fd` (= `fd-modal`), `fd-modal` or `fd-direct`.
    pub fn parse(text: &str) -> Result<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "harmonic" | "" => Ok(Method::Harmonic),
            "fd" | "fd-modal" | "fd_modal" => Ok(Method::FdModal),
            "fd-direct" | "fd_direct" => Ok(Method::FdDirect),
            other => Err(Error::InvalidOption {
                option: "method",
                value: None,
                why: format!(
                    "unknown Timoshenko method `{other}` (expected harmonic, fd, fd-modal or fd-direct)"
                ),
            }),
        }
    }

    /// The name as [`Method::parse`] reads it and documents write it.
    pub fn name(self) -> &'static str {
        match self {
            Method::Harmonic => "harmonic",
            Method::FdModal => "fd-modal",
            Method::FdDirect => "fd-direct",
        }
    }
}

impl std::str::FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Method::parse(s)
    }
}

/// Solver settings that are not physical parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelOptions {
    /// Harmonic truncation: fixed highest order (None: automatic to `tolerance`).
    pub max_harmonic: Option<usize>,
    /// Relative convergence tolerance for automatic truncation.
    pub tolerance: f64,
    /// Timoshenko solution method (the other models ignore it).
    pub method: Method,
    /// Number of finite-difference nodes for `fd`.
    pub nodes: usize,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            max_harmonic: None,
            tolerance: 1e-8,
            method: Method::Harmonic,
            nodes: 360,
        }
    }
}

/// What every tyre model offers the identification engine and the reports.
pub trait MobilityModel: Send + Sync {
    /// Which model this is.
    fn kind(&self) -> ModelKind;

    /// Mobility `Y = iωH` in m/(N s) at each frequency (Hz) for the model's
    /// excitation and receiver points.
    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64>;

    /// Every parameter by JSON key, SI units (given and fitted alike).
    fn parameters(&self) -> Parameters;

    /// Set one parameter by JSON key; unknown keys and invalid values are errors.
    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()>;

    /// Frequency band (Hz) in which the model is physically meaningful.
    fn validity_band_hz(&self) -> (f64, f64);

    /// Natural frequencies up to circumferential order `max_order` (independent of the
    /// receiver: a transfer mobility has the driving point's natural frequencies).
    fn modes(&self, max_order: usize) -> Vec<Mode>;

    /// How much of `mode`'s driving-point amplitude the model's receiver sees, in
    /// [0, 1]: 1 at the driving point; for the ring and the beam at rest `|cos nθ|`
    /// (the ±n waves stand, with nodes where cos nθ = 0: the n = 3 mode is invisible
    /// at θ = π/6), 1 when rotating (each wave travels: |e^{inθ}| = 1). The
    /// identification's visible modes weigh the radial share by it.
    fn receiver_visibility(&self, mode: &Mode) -> f64 {
        let _ = mode;
        1.0
    }

    /// A boxed copy.
    fn clone_box(&self) -> Box<dyn MobilityModel>;
}

impl Clone for Box<dyn MobilityModel> {
    fn clone(&self) -> Self {
        self.clone_box()
    }
}

/// Build a model from its parameters (e.g. a fit JSON's `parameters`).
pub fn build_model(
    kind: ModelKind,
    parameters: &Parameters,
    options: &ModelOptions,
) -> Result<Box<dyn MobilityModel>> {
    match kind {
        ModelKind::Ring => Ok(Box::new(ring::RingModel::from_parameters(
            parameters, options,
        )?)),
        ModelKind::Plate => Ok(Box::new(plate::PlateModel::from_parameters(
            parameters, options,
        )?)),
        ModelKind::Timoshenko => Ok(Box::new(timoshenko::TimoshenkoModel::from_parameters(
            parameters, options,
        )?)),
        ModelKind::Sdof => Ok(Box::new(sdof::SdofModel::from_parameters(
            parameters, options,
        )?)),
    }
}
