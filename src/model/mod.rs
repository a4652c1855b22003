//! The tyre models: each computes a radial driving-point (or transfer)
//! mobility `Y(ω)` in m/(N s) from SI parameters, lists its natural
//! frequencies, and exposes its parameters by their JSON keys so that one
//! identification engine can fit any of them.

use std::collections::BTreeMap;
use std::fmt;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

pub mod mass_spring;
pub mod plate;
pub mod ring;
pub mod sdof;
pub mod timoshenko;

/// Parameters by JSON key (`kr_n_m2`, `radius_m`, ...), SI values.
pub type Parameters = BTreeMap<String, f64>;

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Ring on an elastic foundation (SPEC §2).
    Ring,
    /// Orthotropic plate on a Winkler foundation (SPEC §4).
    Plate,
    /// Timoshenko circular beam (SPEC §3).
    Timoshenko,
    /// Single degree of freedom (SPEC §1).
    Sdof,
}

impl ModelKind {
    /// All models, in the order reports list them.
    pub const ALL: [ModelKind; 4] = [
        ModelKind::Ring,
        ModelKind::Plate,
        ModelKind::Timoshenko,
        ModelKind::Sdof,
    ];

    /// Lower-case name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Ring => "ring",
            ModelKind::Plate => "plate",
            ModelKind::Timoshenko => "timoshenko",
            ModelKind::Sdof => "sdof",
        }
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ModelKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "ring" => Ok(ModelKind::Ring),
            "plate" => Ok(ModelKind::Plate),
            "timoshenko" | "beam" => Ok(ModelKind::Timoshenko),
            "sdof" => Ok(ModelKind::Sdof),
            other => Err(Error::Usage(format!(
                "unknown model `{other}` (expected ring, plate, timoshenko or sdof)"
            ))),
        }
    }
}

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
    /// Modal loss factor where defined (plate Eq. 18).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub loss_factor: Option<f64>,
}

/// Solver settings that are not physical parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelOptions {
    /// Harmonic truncation: fixed highest order (None: automatic to `tolerance`).
    pub max_harmonic: Option<usize>,
    /// Relative convergence tolerance for automatic truncation.
    pub tolerance: f64,
    /// Timoshenko solution method: `harmonic` (exact per-harmonic) or `fd` (finite differences).
    pub method: String,
    /// Number of finite-difference nodes for `fd`.
    pub nodes: usize,
}

impl Default for ModelOptions {
    fn default() -> Self {
        ModelOptions {
            max_harmonic: None,
            tolerance: 1e-8,
            method: "harmonic".into(),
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

/// Look up a required parameter.
pub fn require(parameters: &Parameters, key: &str) -> Result<f64> {
    parameters
        .get(key)
        .copied()
        .ok_or_else(|| Error::parameter(key, "missing"))
}

/// Reject keys a model does not know, naming the first unknown one and listing the known.
pub fn check_known_keys(parameters: &Parameters, known: &[&str], model: ModelKind) -> Result<()> {
    for k in parameters.keys() {
        if !known.contains(&k.as_str()) {
            return Err(Error::parameter(
                k.clone(),
                format!("not a {model} parameter (known: {})", known.join(", ")),
            ));
        }
    }
    Ok(())
}

/// Check a parameter value is finite (and, when `positive`, > 0; else ≥ 0 when `non_negative`).
pub fn check_value(key: &str, value: f64, positive: bool, non_negative: bool) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::parameter(
            key,
            format!("value {value} is not finite"),
        ));
    }
    if positive && value <= 0.0 {
        return Err(Error::parameter(key, format!("must be > 0 (got {value})")));
    }
    if non_negative && value < 0.0 {
        return Err(Error::parameter(key, format!("must be ≥ 0 (got {value})")));
    }
    Ok(())
}

/// SI unit of a model parameter key, as shown in tables (`""` for loss factors
/// and unknown keys). Keys name their unit (`_n_m2` = N/m², ...) but a few read
/// ambiguously (`bx_n_m` is a bending stiffness in N m, `eta_s` a loss factor),
/// so the table is explicit.
pub fn parameter_unit(key: &str) -> &'static str {
    match key {
        "kr_n_m2" | "ktheta_n_m2" => "N/m²",
        "ei_n_m2" => "N m²",
        "bx_n_m" | "by_n_m" | "bxy_n_m" => "N m",
        "t0x_n_m" | "t0y_n_m" | "stiffness_n_m" => "N/m",
        "s_n_m3" => "N/m³",
        "ea_n" | "shear_stiffness_n" => "N",
        "damping_n_s_m" => "N s/m",
        "mass_kg" => "kg",
        "mass_per_length_kg_m" => "kg/m",
        "rotary_inertia_kg_m" => "kg m",
        "mass_per_area_kg_m2" => "kg/m²",
        "pressure_pa" => "Pa",
        "rotation_rad_s" => "rad/s",
        "receiver_theta_rad" => "rad",
        "alpha_per_s" => "1/s",
        "beta_s" => "s",
        "radius_m" | "width_m" | "lx_m" | "ly_m" | "x0_m" | "y0_m" | "x_m" | "y_m" => "m",
        _ => "",
    }
}
