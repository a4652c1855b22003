//! Timoshenko circular beam on an elastic foundation (docs/timoshenko.md §3, paper §2.3,
//! after Vu et al. 2017).
//!
//! DOFs per unit arc length: radial `u_r`, tangential `u_θ`, cross-section
//! rotation `ψ`. Strains `ε = (u_r + u_θ′)/R`, `γ = (u_r′ − u_θ)/R − ψ`,
//! `κ = ψ′/R`; energy `½(EA ε² + K_s γ² + EI κ²)` with `K_s = κ_s G A`,
//! foundation `½(kr u_r² + kθ u_θ²)`, kinetic `½ρ(A u̇_r² + A u̇_θ² + I ψ̇²)`,
//! the ring's pressure terms (`P = p b / R`) and the ring's rotation terms in
//! the `(u_r, u_θ)` block. For the harmonic `e^{i(nθ + ωt)}` the Hermitian
//! stiffness per unit length is
//!
//! ```text
//! S11 = EA/R² + K_s n²/R² + kr + (1+n²)P + n²ρAΩ²   S12 = i n (EA + K_s)/R² + 2inP + 2inρAΩ² − 2iρAΩω
//! S13 = i n K_s / R                                   S22 = n² EA/R² + K_s/R² + kθ + (1+n²)P + n²ρAΩ²
//! S23 = K_s / R                                       S33 = K_s + n² EI/R²
//! S21 = −S12, S31 = −S13, S32 = S23,   M = diag(ρA, ρA, ρI)
//! ```
//!
//! and the radial point receptance is `H = 1/(2πR) Σ_n [(S − ω²M)⁻¹]₁₁`.
//!
//! Damping as for the ring: `kr → kr(1+iη_r)`, `kθ → kθ(1+iη_θ)`, the belt
//! terms EA, EI, K_s and p·b by `(1+iη_belt)`; proportional damping replaces
//! every stiffness part by `(1+iωβ)·` and `−ω²` by `−ω² + iωα` (the Coriolis
//! term is not damped).
//!
//! Two solution methods (`ModelOptions::method`):
//! - `harmonic` (default): the exact per-harmonic 3×3 solve. Because shear
//!   makes the terms decay only like `n⁻²` (not `n⁻⁴` as for the ring), the
//!   automatic truncation sums harmonics explicitly up to an order `N(ω)`
//!   chosen from the dispersion curve (lowest natural frequency of every
//!   order `n ≥ N` at least twice ω, and `N ≥ ½R√(K_s/EI)`, near the
//!   shear/bending transition) and adds the remainder by the midpoint
//!   Euler–Maclaurin formula `Σ_{n>N} g(n) = ∫_{N+½}^∞ g dx + g′(N+½)/24 + …`
//!   with the integral by 16-point Gauss–Legendre in `t = (N+½)/x`. A fixed
//!   `max_harmonic` gives the plain truncated sum `n = −N..N` (as the reference file).
//!   `ModelOptions::tolerance` is not used: the tail-corrected sum agrees with
//!   the extrapolated infinite sum to ≈1e-9 as is.
//!
//!   The per-harmonic solve uses the shear-split form of `Coef::g11`
//!   (the shear strain as third unknown, bending in series with shear): the
//!   plain cofactor expansion of `S − ω²M` holds `K_s²` terms that cancel
//!   exactly and loses `ε K_s` of relative precision (0.2 at `K_s` = 1e12 N),
//!   the split form does not. Against the ring (the shear-rigid limit) the
//!   difference then falls like `1/K_s` all the way: 3.9e-5, 3.9e-6, …,
//!   3.9e-10 for `K_s` = 1e9 … 1e14 N on the reference ring. The FD matrices
//!   (`fd`, `fd-direct`) are assembled in the plain (u_r, u_θ, ψ) unknowns and
//!   keep the `ε K_s` limit (a tyre's `κ_s G A` is ~1e4–1e5 N).
//! - `fd` / `fd-modal`, `fd-direct`: the finite-difference ring of the paper
//!   (Eq. 12) on `nodes` equally spaced nodes (see [`TimoshenkoModel::fd_matrices`]),
//!   FRF by modal superposition (faer self-adjoint eigen-decomposition of
//!   `M^{-1/2} K M^{-1/2}`) or by a dense complex LU solve per frequency.
//!   Modal superposition uses the undamped modes with modal damping
//!   `(1+iωβ)(λ_m + i μ_m) − ω² + iωα`, `μ_m = φ_mᵀ K_η φ_m` (the modal
//!   projection of the loss-factor stiffness `K_η = Σ η_j K_j`): exact when all
//!   loss factors are equal (then `K_η = η K`) and for proportional damping;
//!   otherwise the off-diagonal modal coupling of the loss factors is neglected.
//!   The Coriolis coupling is not diagonal in the modal basis, so `fd-modal`
//!   refuses Ω ≠ 0 (use `fd-direct` or `harmonic`).
//!
//! A receiver away from the drive (`receiver_theta_rad` = θ ≠ 0, a transfer
//! mobility `H(θ) = 1/(2πR) Σ_n e^{inθ} [A(n)⁻¹]₁₁`): the harmonic method sums it
//! in closed form at rest and by Kummer's transformation rotating
//! ([`TimoshenkoModel::receptance_harmonic`]); the FD methods take the receiver at
//! its node or linearly interpolated between the two around it
//! ([`TimoshenkoModel::fd_receiver`]).
//!
//! Files: this one holds the model (its private values, construction, checked
//! setters, the [`MobilityModel`] implementation); `harmonic.rs` the per-harmonic
//! solve, its sums and the natural frequencies of each order; `fd.rs` the
//! finite-difference beam (matrices, modal basis, FRF, resolution).

mod fd;
mod harmonic;

pub use fd::{
    check_fd_nodes, fd_nodes_problem, FdMatrices, FdModalBasis, FdResolution, NyquistMode,
    MAX_DENSE_FD_NODES,
};

use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::ring::{RingModel, RingParameters, RING_KEYS};
use crate::model::{
    check_known_keys, check_value, require, MobilityModel, Mode, ModelKind, ModelOptions,
    Parameters,
};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// JSON keys of the Timoshenko beam parameters: the ring's ([`RING_KEYS`]) plus shear
/// stiffness and rotary inertia.
pub const KEYS: [&str; crate::params::TIMOSHENKO_KEYS.len()] = crate::params::TIMOSHENKO_KEYS;

/// Keys that default to 0 when absent.
pub const OPTIONAL_ZERO: [&str; 7] = [
    ROTATION_RAD_S,
    ETA_R,
    ETA_THETA,
    ETA_BELT,
    ALPHA_PER_S,
    BETA_S,
    RECEIVER_THETA_RAD,
];

/// Shear correction factor of a rectangular section used by [`TimoshenkoModel::from_tyre`].
pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;

pub use super::Method;

/// The Timoshenko circular beam. Its values (SI, named by their JSON keys) are
/// private: build it with [`TimoshenkoModel::from_parameters`] or
/// [`TimoshenkoModel::from_tyre`], read them with [`TimoshenkoModel::parameter`] or
/// [`MobilityModel::parameters`], change them with [`MobilityModel::set_parameter`],
/// [`TimoshenkoModel::with_parameter`] or [`TimoshenkoModel::set_options`] — each of
/// which checks the value and drops the cached FD modal basis, so a cached basis is
/// always the one of the current values.
#[derive(Debug, Clone)]
pub struct TimoshenkoModel {
    /// Mean radius R, m.
    radius_m: f64,
    /// Tread width b, m.
    width_m: f64,
    /// Mass per unit length ρA, kg/m.
    mass_per_length_kg_m: f64,
    /// Membrane stiffness EA, N.
    ea_n: f64,
    /// Bending stiffness EI, N m².
    ei_n_m2: f64,
    /// Inflation pressure p, Pa.
    pressure_pa: f64,
    /// Rotation speed Ω, rad/s.
    rotation_rad_s: f64,
    /// Radial foundation stiffness kr, N/m².
    kr_n_m2: f64,
    /// Tangential foundation stiffness kθ, N/m².
    ktheta_n_m2: f64,
    /// Loss factor of kr.
    eta_r: f64,
    /// Loss factor of kθ.
    eta_theta: f64,
    /// Loss factor of the belt terms EA, EI, K_s, p·b.
    eta_belt: f64,
    /// Mass-proportional damping α, 1/s.
    alpha_per_s: f64,
    /// Stiffness-proportional damping β, s.
    beta_s: f64,
    /// Shear stiffness K_s = κ_s G A, N.
    shear_stiffness_n: f64,
    /// Rotary inertia per unit length ρI, kg m.
    rotary_inertia_kg_m: f64,
    /// Receiver angle θ from the driving point, rad (0: driving point).
    receiver_theta_rad: f64,
    /// Solver settings (method, nodes, truncation).
    options: ModelOptions,
    method: Method,
    fd_cache: OnceLock<Arc<FdModalBasis>>,
}

impl TimoshenkoModel {
    /// Build from parameters by JSON key. Required: `radius_m`, `width_m`,
    /// `mass_per_length_kg_m`, `ea_n`, `ei_n_m2`, `pressure_pa`, `kr_n_m2`,
    /// `ktheta_n_m2`, `shear_stiffness_n`, `rotary_inertia_kg_m`; the rotation
    /// speed, loss factors and proportional damping default to 0.
    pub fn from_parameters(parameters: &Parameters, options: &ModelOptions) -> Result<Self> {
        check_known_keys(parameters, ModelKind::Timoshenko)?;
        let method = options.method;
        let mut m = TimoshenkoModel {
            radius_m: 1.0,
            width_m: 1.0,
            mass_per_length_kg_m: 1.0,
            ea_n: 1.0,
            ei_n_m2: 1.0,
            pressure_pa: 0.0,
            rotation_rad_s: 0.0,
            kr_n_m2: 0.0,
            ktheta_n_m2: 0.0,
            eta_r: 0.0,
            eta_theta: 0.0,
            eta_belt: 0.0,
            alpha_per_s: 0.0,
            beta_s: 0.0,
            shear_stiffness_n: 1.0,
            rotary_inertia_kg_m: 0.0,
            receiver_theta_rad: 0.0,
            options: options.clone(),
            method: Method::Harmonic,
            fd_cache: OnceLock::new(),
        };
        for key in KEYS {
            let v = if OPTIONAL_ZERO.contains(&key) {
                parameters.get(key).copied().unwrap_or(0.0)
            } else {
                require(parameters, ModelKind::Timoshenko, key)?
            };
            m.set_parameter(key, v)?;
        }
        m.method = method;
        m.check_method()?;
        if matches!(method, Method::FdModal | Method::FdDirect) {
            check_fd_nodes(options.nodes, method)?;
        }
        Ok(m)
    }

    /// Every beam value a tyre description gives or implies, with notes on
    /// what was derived (kr, kθ may be absent: they are what a fit identifies).
    /// Priority: the `timoshenko` section, then the ring values of
    /// [`RingModel::from_tyre`](crate::model::ring::RingModel::from_tyre) (the
    /// `ring` section, else `geometry`/`material`/`rig`), then for the two beam
    /// keys `K_s = κ_s G A` (`κ_s = 5/6`, `G = E/(2(1+ν))`, `A = b h`) and
    /// `ρI = ρ b h³/12` (or `ρA h²/12` when ρ is not given), h = tread thickness.
    pub fn given_from_tyre(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
        let own = tyre.section_numbers("timoshenko")?;
        check_known_keys(&own, ModelKind::Timoshenko).map_err(|e| tyre.locate("timoshenko", e))?;
        // The ring values: [timoshenko] entries override [ring] ones.
        let mut ring_view = tyre.clone();
        for (k, v) in &own {
            if RING_KEYS.contains(&k.as_str()) {
                ring_view.set_number("ring", k, *v);
            }
        }
        let (mut p, mut notes) = RingModel::from_tyre(&ring_view)?;
        let geometry = tyre.section_numbers("geometry")?;
        let material = tyre.section_numbers("material")?;
        let h = geometry.get(TREAD_THICKNESS_M).copied();
        let b = geometry
            .get(SECTION_WIDTH_M)
            .copied()
            .or(p.get(WIDTH_M).copied());
        if let Some(v) = own.get(SHEAR_STIFFNESS_N) {
            p.insert(SHEAR_STIFFNESS_N.into(), *v);
        } else if let (Some(b), Some(h), Some(e), Some(nu)) = (
            b,
            h,
            material.get(YOUNG_PA).copied(),
            material.get(POISSON).copied(),
        ) {
            let g = e / (2.0 * (1.0 + nu));
            let ks = SHEAR_CORRECTION * g * b * h;
            p.insert(SHEAR_STIFFNESS_N.into(), ks);
            notes.push(format!(
                "shear_stiffness_n = {ks:.6e} N = κ_s G b h, κ_s = 5/6, G = E/(2(1+ν)) = {g:.6e} Pa"
            ));
        }
        if let Some(v) = own.get(ROTARY_INERTIA_KG_M) {
            p.insert(ROTARY_INERTIA_KG_M.into(), *v);
        } else if let Some(h) = h {
            let (rho_i, how) = match (material.get(DENSITY_KG_M3), b) {
                (Some(rho), Some(b)) => (rho * b * h.powi(3) / 12.0, "density · b h³/12"),
                _ => match p.get(MASS_PER_LENGTH_KG_M) {
                    Some(rho_a) => (rho_a * h * h / 12.0, "ρA h²/12"),
                    None => (f64::NAN, ""),
                },
            };
            if rho_i.is_finite() {
                p.insert(ROTARY_INERTIA_KG_M.into(), rho_i);
                notes.push(format!("rotary_inertia_kg_m = {rho_i:.6e} kg m = {how}"));
            }
        }
        for (k, v) in own {
            p.insert(k, v);
        }
        Ok((p, notes))
    }

    /// Build from a tyre description (values as in [`TimoshenkoModel::given_from_tyre`];
    /// kr and kθ must be given there).
    pub fn from_tyre(tyre: &TyreDescription, options: &ModelOptions) -> Result<Self> {
        let (p, _) = Self::given_from_tyre(tyre)?;
        let where_ = tyre.label();
        Self::from_parameters(&p, options).map_err(|e| match e {
            Error::MissingParameter { model, key } => Error::NotInTyre {
                model,
                key,
                why: format!(
                    "missing ({where_}: give it in [timoshenko], or the geometry/material it is derived from)"
                ),
            },
            Error::InvalidParameter { key, why } => Error::InvalidParameter {
                key,
                why: format!(
                    "{why} ({where_}: give it in [timoshenko], or the geometry/material it is derived from)"
                ),
            },
            e => e,
        })
    }

    /// The value of the parameter `key` (its JSON key, SI units), or
    /// [`Error::UnknownParameter`].
    pub fn parameter(&self, key: &str) -> Result<f64> {
        self.parameters()
            .get(key)
            .copied()
            .ok_or_else(|| Error::UnknownParameter {
                model: ModelKind::Timoshenko,
                key: key.to_string(),
            })
    }

    /// The same model with parameter `key` set to `value` (checked as by
    /// [`MobilityModel::set_parameter`]).
    pub fn with_parameter(mut self, key: &str, value: f64) -> Result<Self> {
        self.set_parameter(key, value)?;
        Ok(self)
    }

    /// The solver settings (method, nodes, truncation).
    pub fn options(&self) -> &ModelOptions {
        &self.options
    }

    /// Change the solver settings, checked as [`TimoshenkoModel::from_parameters`]
    /// checks them (the method against Ω and ρI, the node count of the dense FD
    /// solvers); on error the model is unchanged. The cached FD basis is dropped.
    pub fn set_options(&mut self, options: &ModelOptions) -> Result<()> {
        let mut next = self.clone();
        next.options = options.clone();
        next.method = options.method;
        next.check_method()?;
        if matches!(next.method, Method::FdModal | Method::FdDirect) {
            check_fd_nodes(options.nodes, next.method)?;
        }
        next.fd_cache = OnceLock::new();
        *self = next;
        Ok(())
    }

    /// The solution method in use.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Check one value for its key: the ring's rules ([`RingParameters::check`]: finite;
    /// R, b, ρA, EA, EI positive; Ω any sign; the rest non-negative), except that the beam
    /// accepts EI = 0 (EI ≥ 0) and adds K_s > 0, ρI ≥ 0.
    pub fn check(key: &str, value: f64) -> Result<()> {
        match key {
            SHEAR_STIFFNESS_N => check_value(key, value, true, false),
            EI_N_M2 | ROTARY_INERTIA_KG_M => check_value(key, value, false, true),
            _ => RingParameters::check(key, value),
        }
    }

    fn check_method(&self) -> Result<()> {
        if self.method == Method::FdModal {
            if self.rotation_rad_s != 0.0 {
                return Err(Error::parameter(
                    ROTATION_RAD_S,
                    "fd modal superposition neglects the Coriolis coupling: use method fd-direct or harmonic for Ω ≠ 0",
                ));
            }
            if self.rotary_inertia_kg_m <= 0.0 {
                return Err(Error::parameter(
                    ROTARY_INERTIA_KG_M,
                    "fd modal superposition needs ρI > 0 (a positive definite mass matrix)",
                ));
            }
        }
        Ok(())
    }

    /// Pressure term P = p b / R, N/m².
    fn pb_r(&self) -> f64 {
        self.pressure_pa * self.width_m / self.radius_m
    }

    fn mass_diag(&self) -> [f64; 3] {
        [
            self.mass_per_length_kg_m,
            self.mass_per_length_kg_m,
            self.rotary_inertia_kg_m,
        ]
    }

    /// Receptance (m/N) by the configured method.
    pub fn receptance(&self, frequency_hz: &[f64]) -> Result<Vec<Complex64>> {
        match self.method {
            Method::Harmonic => Ok(self.receptance_harmonic(frequency_hz)),
            Method::FdModal => {
                let b = self.fd_basis_cached()?;
                Ok(self.receptance_fd_modal(&b, frequency_hz))
            }
            Method::FdDirect => self.receptance_fd_direct(frequency_hz, self.options.nodes),
        }
    }
}

impl MobilityModel for TimoshenkoModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Timoshenko
    }

    /// `Y = iωH` by the configured method. An FD failure (which parameter
    /// checks rule out) gives NaN values rather than a panic.
    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        match self.receptance(frequency_hz) {
            Ok(h) => h
                .into_iter()
                .zip(frequency_hz)
                .map(|(h, f)| Complex64::new(0.0, 2.0 * PI * f) * h)
                .collect(),
            Err(_) => vec![Complex64::new(f64::NAN, f64::NAN); frequency_hz.len()],
        }
    }

    fn parameters(&self) -> Parameters {
        let vals = [
            self.radius_m,
            self.width_m,
            self.mass_per_length_kg_m,
            self.ea_n,
            self.ei_n_m2,
            self.pressure_pa,
            self.rotation_rad_s,
            self.kr_n_m2,
            self.ktheta_n_m2,
            self.eta_r,
            self.eta_theta,
            self.eta_belt,
            self.alpha_per_s,
            self.beta_s,
            self.receiver_theta_rad,
            self.shear_stiffness_n,
            self.rotary_inertia_kg_m,
        ];
        KEYS.iter()
            .zip(vals)
            .map(|(k, v)| (k.to_string(), v))
            .collect()
    }

    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
        if !KEYS.contains(&key) {
            return Err(Error::UnknownParameter {
                model: ModelKind::Timoshenko,
                key: key.to_string(),
            });
        }
        Self::check(key, value)?;
        let slot = match key {
            RADIUS_M => &mut self.radius_m,
            WIDTH_M => &mut self.width_m,
            MASS_PER_LENGTH_KG_M => &mut self.mass_per_length_kg_m,
            EA_N => &mut self.ea_n,
            EI_N_M2 => &mut self.ei_n_m2,
            PRESSURE_PA => &mut self.pressure_pa,
            ROTATION_RAD_S => &mut self.rotation_rad_s,
            KR_N_M2 => &mut self.kr_n_m2,
            KTHETA_N_M2 => &mut self.ktheta_n_m2,
            ETA_R => &mut self.eta_r,
            ETA_THETA => &mut self.eta_theta,
            ETA_BELT => &mut self.eta_belt,
            ALPHA_PER_S => &mut self.alpha_per_s,
            BETA_S => &mut self.beta_s,
            SHEAR_STIFFNESS_N => &mut self.shear_stiffness_n,
            RECEIVER_THETA_RAD => &mut self.receiver_theta_rad,
            _ => &mut self.rotary_inertia_kg_m,
        };
        let old = *slot;
        *slot = value;
        if let Err(e) = self.check_method() {
            // Restore the previous value: the model stays valid.
            let restore = match key {
                ROTATION_RAD_S => &mut self.rotation_rad_s,
                _ => &mut self.rotary_inertia_kg_m,
            };
            *restore = old;
            return Err(e);
        }
        self.fd_cache = OnceLock::new();
        Ok(())
    }

    /// `|cos nθ|` at rest (standing ±n waves), 1 rotating or at the driving point.
    fn receiver_visibility(&self, mode: &Mode) -> f64 {
        let theta = self.receiver_theta_rad;
        if theta == 0.0 || self.rotation_rad_s != 0.0 {
            1.0
        } else {
            (mode.order as f64 * theta).cos().abs()
        }
    }

    /// Below 400 Hz (waves across the width cut on; paper §4.1), and for the
    /// FD methods also below the lowest mode of an unresolved harmonic (1 %).
    fn validity_band_hz(&self) -> (f64, f64) {
        let mut hi: f64 = 400.0;
        if self.method != Method::Harmonic {
            hi = hi.min(
                self.fd_resolution(self.options.nodes, 0.01)
                    .resolved_below_hz,
            );
        }
        (0.0, hi)
    }

    /// Natural frequencies for orders 0..=max_order (Ω = 0) or
    /// −max_order..=max_order (Ω ≠ 0, positive roots; for Ω > 0 negative orders are
    /// the forward waves, see [`Mode::order`]); three branches per order (`lower`, `upper`, `shear`;
    /// order 0: `breathing`, `rotation`, `shear`), radial share `a²/(a² + b²)`.
    /// The FD methods report the FD beam's own frequencies (orders ≤ N/2).
    fn modes(&self, max_order: usize) -> Vec<Mode> {
        let fd_nodes = match self.method {
            Method::Harmonic => None,
            _ => Some(self.options.nodes),
        };
        let top = match fd_nodes {
            Some(nodes) => max_order.min(nodes / 2) as i64,
            None => max_order as i64,
        };
        let lo = if self.rotation_rad_s == 0.0 { 0 } else { -top };
        let mut out = Vec::new();
        for n in lo..=top {
            for (index, (w, y)) in self.order_modes(n, fd_nodes).into_iter().enumerate() {
                let share = y[0] * y[0] / (y[0] * y[0] + y[1] * y[1]).max(1e-300);
                out.push(Mode {
                    order: n,
                    lateral_order: None,
                    branch: Some(Self::branch_label(n, index, share).into()),
                    frequency_hz: w / (2.0 * PI),
                    radial_share: Some(share),
                    loss_factor: match fd_nodes {
                        None => self.modal_loss_factor(n as f64, w, &y),
                        Some(_) => None,
                    },
                });
            }
        }
        out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        out
    }

    fn clone_box(&self) -> Box<dyn MobilityModel> {
        Box::new(self.clone())
    }
}
