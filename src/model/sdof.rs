//! Single-degree-of-freedom model (docs/sdof.md §1, paper §2.1).
//!
//! Receptance `H(ω) = 1 / (K − ω² M + i ω C)`, mobility `Y = iωH`.
//! Keys: `mass_kg` (M), `stiffness_n_m` (K), `damping_n_s_m` (C).
//! One mode: `f0 = √(K/M) / 2π`, modal loss factor `η = C/√(KM) = 2ξ`.
//! The model describes a tyre only near its first resonance; its validity
//! band is `[f0/2, 2 f0]`.

use std::f64::consts::PI;

use num_complex::Complex64;

use crate::error::Result;
use crate::model::{
    check_known_keys, check_value, require, MobilityModel, Mode, ModelKind, ModelOptions,
    Parameters,
};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// JSON keys of the SDOF parameters.
pub const KEYS: [&str; 3] = crate::params::SDOF_KEYS;

/// Mass–spring–damper `H = 1/(K − ω²M + iωC)`.
#[derive(Debug, Clone, PartialEq)]
pub struct SdofModel {
    /// Mass M, kg.
    pub mass_kg: f64,
    /// Stiffness K, N/m.
    pub stiffness_n_m: f64,
    /// Viscous damping C, N s/m.
    pub damping_n_s_m: f64,
}

impl SdofModel {
    /// Build from `mass_kg`, `stiffness_n_m` (both > 0) and `damping_n_s_m`
    /// (≥ 0, default 0). Unknown keys are errors.
    pub fn from_parameters(parameters: &Parameters, _options: &ModelOptions) -> Result<Self> {
        check_known_keys(parameters, ModelKind::Sdof)?;
        let mut m = SdofModel {
            mass_kg: require(parameters, ModelKind::Sdof, MASS_KG)?,
            stiffness_n_m: require(parameters, ModelKind::Sdof, STIFFNESS_N_M)?,
            damping_n_s_m: parameters.get(DAMPING_N_S_M).copied().unwrap_or(0.0),
        };
        for k in KEYS {
            let v = m.parameters()[k];
            m.set_parameter(k, v)?;
        }
        Ok(m)
    }

    /// Build from the `sdof` section of a tyre description.
    pub fn from_tyre(tyre: &TyreDescription, options: &ModelOptions) -> Result<Self> {
        let p = tyre.section_numbers("sdof")?;
        Self::from_parameters(&p, options)
    }

    /// Undamped natural frequency `f0 = √(K/M)/2π`, Hz.
    pub fn natural_frequency_hz(&self) -> f64 {
        (self.stiffness_n_m / self.mass_kg).sqrt() / (2.0 * PI)
    }

    /// Damping ratio `ξ = C / (2√(KM))`.
    pub fn damping_ratio(&self) -> f64 {
        self.damping_n_s_m / (2.0 * (self.stiffness_n_m * self.mass_kg).sqrt())
    }

    /// Receptance `H = 1/(K − ω²M + iωC)` in m/N at `frequency_hz`.
    pub fn receptance(&self, frequency_hz: f64) -> Complex64 {
        let w = 2.0 * PI * frequency_hz;
        Complex64::new(1.0, 0.0)
            / Complex64::new(
                self.stiffness_n_m - w * w * self.mass_kg,
                w * self.damping_n_s_m,
            )
    }
}

impl MobilityModel for SdofModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Sdof
    }

    /// `Y = iω / (K − ω²M + iωC)`.
    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        frequency_hz
            .iter()
            .map(|&f| Complex64::new(0.0, 2.0 * PI * f) * self.receptance(f))
            .collect()
    }

    fn parameters(&self) -> Parameters {
        let mut p = Parameters::new();
        p.insert(MASS_KG.into(), self.mass_kg);
        p.insert(STIFFNESS_N_M.into(), self.stiffness_n_m);
        p.insert(DAMPING_N_S_M.into(), self.damping_n_s_m);
        p
    }

    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
        match key {
            MASS_KG => {
                check_value(key, value, true, false)?;
                self.mass_kg = value;
            }
            STIFFNESS_N_M => {
                check_value(key, value, true, false)?;
                self.stiffness_n_m = value;
            }
            DAMPING_N_S_M => {
                check_value(key, value, false, true)?;
                self.damping_n_s_m = value;
            }
            other => {
                return Err(crate::error::Error::UnknownParameter {
                    model: ModelKind::Sdof,
                    key: other.to_string(),
                })
            }
        }
        Ok(())
    }

    /// `[f0/2, 2 f0]`: the SDOF model is valid only near the first resonance.
    fn validity_band_hz(&self) -> (f64, f64) {
        let f0 = self.natural_frequency_hz();
        (0.5 * f0, 2.0 * f0)
    }

    /// The single mode (order 0, branch `sdof`) with loss factor `C/√(KM)`.
    fn modes(&self, _max_order: usize) -> Vec<Mode> {
        vec![Mode {
            order: 0,
            lateral_order: None,
            branch: Some("sdof".into()),
            frequency_hz: self.natural_frequency_hz(),
            radial_share: Some(1.0),
            loss_factor: Some(2.0 * self.damping_ratio()),
        }]
    }

    fn clone_box(&self) -> Box<dyn MobilityModel> {
        Box::new(self.clone())
    }
}
