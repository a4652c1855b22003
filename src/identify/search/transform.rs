//! Free parameters of a fit as the optimiser sees them: positive stiffnesses,
//! tensions and masses as `x = ln p` (so `p = eˣ > 0`), loss factors in
//! `[0, 2]` through the logistic map `η = 2/(1 + e^{−x})` (`x = ln(η/(2 − η))`),
//! and the physical ranges over which the space-filling starts are spread.
//!
//! Standard errors map as `σ_p = |dp/dx| σ_x`: `p σ_x` for the log map,
//! `η (1 − η/2) σ_x` for the logistic one.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Largest loss factor a fit accepts (the logistic map's upper bound).
pub const LOSS_FACTOR_MAX: f64 = 2.0;

/// |x| beyond which a logistic parameter is at a bound (within 1e-4 of it, relatively).
const LOGISTIC_AT_BOUND: f64 = 9.21; // ln 1e4

/// A log parameter this many times below (above) its physical range is at its bound 0 (∞).
const LOG_AT_BOUND_FACTOR: f64 = 1e3;

/// The search does not evaluate a log parameter this many times beyond its
/// physical range (the wall; the model's series may not converge out there).
const LOG_WALL_FACTOR: f64 = 1e4;

/// How the optimiser's variable maps to the parameter.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Transform {
    /// `p = eˣ`, p > 0.
    Log,
    /// `p = hi/(1 + e^{−x})`, 0 < p < hi.
    Logistic {
        /// Upper bound.
        hi: f64,
    },
}

impl Transform {
    /// The optimiser's variable for the value `p` (clamped inside the open range).
    pub fn to_x(self, p: f64) -> f64 {
        match self {
            Transform::Log => p.max(f64::MIN_POSITIVE).ln(),
            Transform::Logistic { hi } => {
                let q = (p / hi).clamp(1e-12, 1.0 - 1e-12);
                (q / (1.0 - q)).ln()
            }
        }
    }

    /// The parameter value for the optimiser's variable `x`.
    pub fn to_p(self, x: f64) -> f64 {
        match self {
            Transform::Log => x.exp(),
            Transform::Logistic { hi } => hi / (1.0 + (-x).exp()),
        }
    }

    /// `dp/dx` at `x`.
    pub fn derivative(self, x: f64) -> f64 {
        match self {
            Transform::Log => x.exp(),
            Transform::Logistic { hi } => {
                let p = self.to_p(x);
                p * (1.0 - p / hi)
            }
        }
    }
}

/// Physical bounds of a parameter and the range spread by the space-filling starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FreeParameter {
    /// JSON key (`kr_n_m2`, `eta_b`, …).
    pub key: String,
    /// Map of the optimiser's variable.
    pub transform: Transform,
    /// Physical range of plausible values, SI (the design spreads over it in log space).
    pub physical_range: (f64, f64),
    /// Range of the space-filling starts (the physical range, or a window of it
    /// around the procedure's estimate; see [`FreeParameter::around`]).
    pub design_range: (f64, f64),
}

/// Physical range (SI) of a parameter by key: where tyre values lie with a
/// wide margin (e.g. kr 1e4–1e7 N/m², plate tensions 1e3–3e5 N/m, loss factors
/// 0.005–1). `None` for keys with no such range (geometry, positions, rotation).
pub fn physical_range(key: &str) -> Option<(f64, f64)> {
    Some(match key {
        "kr_n_m2" | "ktheta_n_m2" => (1e4, 1e7),
        "mass_per_length_kg_m" => (0.3, 10.0),
        "ea_n" => (1e3, 1e8),
        "ei_n_m2" => (0.01, 100.0),
        "pressure_pa" => (1e4, 5e5),
        "alpha_per_s" => (0.1, 200.0),
        "beta_s" => (1e-7, 1e-3),
        "shear_stiffness_n" => (1e3, 1e8),
        "rotary_inertia_kg_m" => (1e-8, 1e-2),
        "mass_per_area_kg_m2" => (1.0, 50.0),
        "bx_n_m" | "by_n_m" | "bxy_n_m" => (0.1, 100.0),
        "t0x_n_m" | "t0y_n_m" => (1e3, 3e5),
        "s_n_m3" => (1e3, 1e7),
        "mass_kg" => (0.05, 200.0),
        "stiffness_n_m" => (1e3, 1e9),
        "damping_n_s_m" => (0.1, 1e5),
        k if is_loss_factor(k) => (0.005, 1.0),
        _ => return None,
    })
}

/// True for the loss factors (`eta_*`), which live in `[0, 2]`.
pub fn is_loss_factor(key: &str) -> bool {
    key.starts_with("eta_")
}

impl FreeParameter {
    /// The free parameter `key` with its physical range (or, for a key without
    /// one, a range of ×/÷ 10 around `value`) and the logistic map for loss
    /// factors, the log map otherwise; the design range is the physical one.
    /// Errors for a key without a range and no positive `value`.
    pub fn new(key: &str, value: Option<f64>) -> Result<Self> {
        let range = match (physical_range(key), value) {
            (Some(r), _) => r,
            (None, Some(v)) if v.is_finite() && v > 0.0 => (v / 10.0, v * 10.0),
            _ => return Err(Error::parameter(
                key,
                "cannot be searched: it has no physical range and no positive value to start from",
            )),
        };
        Ok(FreeParameter {
            key: key.to_string(),
            transform: if is_loss_factor(key) {
                Transform::Logistic {
                    hi: LOSS_FACTOR_MAX,
                }
            } else {
                Transform::Log
            },
            physical_range: range,
            design_range: range,
        })
    }

    /// Narrow the design range to `estimate ×/÷ factor` inside the physical range
    /// (kept when the window would leave it); loss factors keep their full range.
    pub fn around(mut self, estimate: f64, factor: f64) -> Self {
        if is_loss_factor(&self.key) || !(estimate.is_finite() && estimate > 0.0) {
            return self;
        }
        let (lo, hi) = self.physical_range;
        let (a, b) = ((estimate / factor).max(lo), (estimate * factor).min(hi));
        if b > a * 1.5 {
            self.design_range = (a, b);
        }
        self
    }

    /// The value at `u ∈ [0, 1)` of the design range, log-uniformly.
    pub fn design_value(&self, u: f64) -> f64 {
        let (lo, hi) = self.design_range;
        (lo.ln() + u * (hi / lo).ln()).exp()
    }

    /// The bound a value has run to, if any: 0 or `LOSS_FACTOR_MAX` for a loss
    /// factor within 1e-4 of it; 0 (∞) for a log parameter 1000× below (above)
    /// its physical range.
    pub fn at_bound(&self, value: f64) -> Option<f64> {
        match self.transform {
            Transform::Logistic { hi } => {
                let x = self.transform.to_x(value);
                if x < -LOGISTIC_AT_BOUND {
                    Some(0.0)
                } else if x > LOGISTIC_AT_BOUND {
                    Some(hi)
                } else {
                    None
                }
            }
            Transform::Log => {
                let (lo, hi) = self.physical_range;
                if value < lo / LOG_AT_BOUND_FACTOR {
                    Some(0.0)
                } else if value > hi * LOG_AT_BOUND_FACTOR {
                    Some(f64::INFINITY)
                } else {
                    None
                }
            }
        }
    }

    /// The value the search evaluates the model at: a log parameter no more than
    /// 1e4× beyond its physical range (beyond that wall the model's series may
    /// not converge, and the level is taken as flat); loss factors as they are.
    pub fn clamp_to_wall(&self, value: f64) -> f64 {
        match self.transform {
            Transform::Logistic { .. } => value,
            Transform::Log => {
                let (lo, hi) = self.physical_range;
                value.clamp(lo / LOG_WALL_FACTOR, hi * LOG_WALL_FACTOR)
            }
        }
    }

    /// Floor of the value in the clustering's log space (a value driven to 0 is
    /// taken there).
    pub fn log_floor(&self) -> f64 {
        match self.transform {
            Transform::Logistic { hi } => hi * 1e-4,
            Transform::Log => self.physical_range.0 / LOG_AT_BOUND_FACTOR,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_round_trip_and_derivatives() {
        for t in [Transform::Log, Transform::Logistic { hi: 2.0 }] {
            for p in [1e-3, 0.05, 0.3, 1.7] {
                let x = t.to_x(p);
                assert!((t.to_p(x) / p - 1.0).abs() < 1e-12, "{t:?} {p}");
                let h = 1e-6;
                let fd = (t.to_p(x + h) - t.to_p(x - h)) / (2.0 * h);
                assert!((t.derivative(x) / fd - 1.0).abs() < 1e-6);
            }
        }
        // the logistic map never leaves [0, 2]
        let t = Transform::Logistic { hi: 2.0 };
        assert!(t.to_p(800.0) <= 2.0 && t.to_p(-800.0) >= 0.0);
    }

    #[test]
    fn ranges_windows_and_bounds() {
        let eta = FreeParameter::new("eta_b", None).unwrap();
        assert_eq!(eta.transform, Transform::Logistic { hi: 2.0 });
        assert_eq!(eta.at_bound(1.99999), Some(2.0));
        assert_eq!(eta.at_bound(1e-5), Some(0.0));
        assert_eq!(eta.at_bound(0.3), None);
        let t = FreeParameter::new("t0x_n_m", Some(5e4))
            .unwrap()
            .around(5e4, 10.0);
        assert_eq!(t.design_range, (5e3, 3e5));
        assert_eq!(t.at_bound(0.5), Some(0.0));
        assert_eq!(t.at_bound(4e4), None);
        assert_eq!(t.clamp_to_wall(0.5), 0.5);
        assert_eq!(t.clamp_to_wall(0.05), 0.1);
        assert_eq!(t.clamp_to_wall(4e9), 3e9);
        assert!((t.design_value(0.0) - 5e3).abs() < 1e-6);
        // a key without a physical range: ×/÷ 10 around its value, or an error
        let x = FreeParameter::new("width_m", Some(0.2)).unwrap();
        assert!((x.physical_range.0 - 0.02).abs() < 1e-15);
        assert!(FreeParameter::new("width_m", None).is_err());
        // the window is not applied to loss factors
        let e = FreeParameter::new("eta_t", None).unwrap().around(0.05, 2.0);
        assert_eq!(e.design_range, (0.005, 1.0));
    }
}
