//! The mass–spring–mass model of a freely suspended tyre on its rim (paper
//! Eq. 22, docs/plate.md §4.1): at low frequency the rim (mass `m_rim`) and the tyre
//! (mass `m_tyre`, driven) are joined by the foundation's total stiffness
//! `k = s lx ly` (complex `k (1 + iη)`). The driving-point mobility on the tyre is
//!
//! `Y = iω (k − ω² m_rim) / (ω² [ω² m_rim m_tyre − k (m_rim + m_tyre)])`,
//!
//! with an anti-resonance at `ω₁² = k / m_rim` (so `k = ω₁² m_rim`, Eq. 23:
//! `s = ω₁² m_rim / (lx ly)`) and a resonance at
//! `ω² = k (m_rim + m_tyre)/(m_rim m_tyre)`. Below both, `Y → 1/(iω (m_rim + m_tyre))`
//! (the whole wheel as one mass); above, `Y → 1/(iω m_tyre)`.

use std::f64::consts::PI;

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::check_value;
use crate::params::keys::*;

/// Rim mass, tyre mass and the spring between them (Eq. 22).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassSpringMass {
    /// Rim mass m_rim, kg.
    pub rim_mass_kg: f64,
    /// Tyre (belt) mass m_tyre, kg (the driven mass).
    pub tyre_mass_kg: f64,
    /// Spring stiffness k, N/m.
    pub stiffness_n_m: f64,
    /// Loss factor of the spring (k → k(1 + iη)).
    pub loss_factor: f64,
}

impl MassSpringMass {
    /// Build and check (masses and stiffness > 0, loss factor ≥ 0).
    pub fn new(
        rim_mass_kg: f64,
        tyre_mass_kg: f64,
        stiffness_n_m: f64,
        loss_factor: f64,
    ) -> Result<Self> {
        check_value(RIM_MASS_KG, rim_mass_kg, true, false)?;
        check_value(TYRE_MASS_KG, tyre_mass_kg, true, false)?;
        check_value(STIFFNESS_N_M, stiffness_n_m, true, false)?;
        check_value("loss_factor", loss_factor, false, true)?;
        Ok(MassSpringMass {
            rim_mass_kg,
            tyre_mass_kg,
            stiffness_n_m,
            loss_factor,
        })
    }

    /// The model whose spring is the plate foundation: `k = s lx ly` (Eq. 23 inverted).
    pub fn from_foundation(
        rim_mass_kg: f64,
        tyre_mass_kg: f64,
        s_n_m3: f64,
        lx_m: f64,
        ly_m: f64,
        eta_s: f64,
    ) -> Result<Self> {
        Self::new(rim_mass_kg, tyre_mass_kg, s_n_m3 * lx_m * ly_m, eta_s)
    }

    /// Driving-point mobility on the tyre mass, Eq. 22, m/(N s).
    pub fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        let k = Complex64::new(self.stiffness_n_m, self.stiffness_n_m * self.loss_factor);
        let (mr, mt) = (self.rim_mass_kg, self.tyre_mass_kg);
        frequency_hz
            .iter()
            .map(|f| {
                let w = 2.0 * PI * f;
                let w2 = w * w;
                Complex64::new(0.0, w) * (k - w2 * mr) / (w2 * (w2 * mr * mt - k * (mr + mt)))
            })
            .collect()
    }

    /// Anti-resonance `f₁ = √(k/m_rim)/(2π)`, Hz.
    pub fn antiresonance_hz(&self) -> f64 {
        (self.stiffness_n_m / self.rim_mass_kg).sqrt() / (2.0 * PI)
    }

    /// Resonance `f = √(k (m_rim + m_tyre)/(m_rim m_tyre))/(2π)`, Hz.
    pub fn resonance_hz(&self) -> f64 {
        let (mr, mt) = (self.rim_mass_kg, self.tyre_mass_kg);
        (self.stiffness_n_m * (mr + mt) / (mr * mt)).sqrt() / (2.0 * PI)
    }
}

/// Spring stiffness from the anti-resonance: `k = ω₁² m_rim` (Eq. 22), N/m.
pub fn stiffness_from_antiresonance(antiresonance_hz: f64, rim_mass_kg: f64) -> f64 {
    let w = 2.0 * PI * antiresonance_hz;
    w * w * rim_mass_kg
}

/// Foundation stiffness of the plate from the anti-resonance, Eq. 23:
/// `s = ω₁² m_rim / (lx ly)`, N/m³.
pub fn foundation_from_antiresonance(
    antiresonance_hz: f64,
    rim_mass_kg: f64,
    lx_m: f64,
    ly_m: f64,
) -> Result<f64> {
    if !(antiresonance_hz > 0.0 && rim_mass_kg > 0.0 && lx_m > 0.0 && ly_m > 0.0) {
        return Err(Error::fit(None, format!(
            "foundation from anti-resonance: need f1 > 0, m_rim > 0, lx, ly > 0 (got {antiresonance_hz} Hz, {rim_mass_kg} kg, {lx_m} m, {ly_m} m)"
        )));
    }
    Ok(stiffness_from_antiresonance(antiresonance_hz, rim_mass_kg) / (lx_m * ly_m))
}
