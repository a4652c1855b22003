//! Timoshenko circular beam on an elastic foundation (SPEC §3, paper §2.3,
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

use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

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
pub const KEYS: [&str; 16] = crate::params::TIMOSHENKO_KEYS;

/// Keys that default to 0 when absent.
pub const OPTIONAL_ZERO: [&str; 6] = [
    ROTATION_RAD_S,
    ETA_R,
    ETA_THETA,
    ETA_BELT,
    ALPHA_PER_S,
    BETA_S,
];

/// Shift σ (rad²/s², = (2π·50 Hz)²) of the shift-invert FD eigen-decomposition.
const SHIFT_RAD2_S2: f64 = 4.0 * PI * PI * 2500.0;

/// Shear correction factor of a rectangular section used by [`TimoshenkoModel::from_tyre`].
pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;

pub use super::Method;

/// The Timoshenko circular beam. Fields in SI units, named by their JSON keys.
#[derive(Debug, Clone)]
pub struct TimoshenkoModel {
    /// Mean radius R, m.
    pub radius_m: f64,
    /// Tread width b, m.
    pub width_m: f64,
    /// Mass per unit length ρA, kg/m.
    pub mass_per_length_kg_m: f64,
    /// Membrane stiffness EA, N.
    pub ea_n: f64,
    /// Bending stiffness EI, N m².
    pub ei_n_m2: f64,
    /// Inflation pressure p, Pa.
    pub pressure_pa: f64,
    /// Rotation speed Ω, rad/s.
    pub rotation_rad_s: f64,
    /// Radial foundation stiffness kr, N/m².
    pub kr_n_m2: f64,
    /// Tangential foundation stiffness kθ, N/m².
    pub ktheta_n_m2: f64,
    /// Loss factor of kr.
    pub eta_r: f64,
    /// Loss factor of kθ.
    pub eta_theta: f64,
    /// Loss factor of the belt terms EA, EI, K_s, p·b.
    pub eta_belt: f64,
    /// Mass-proportional damping α, 1/s.
    pub alpha_per_s: f64,
    /// Stiffness-proportional damping β, s.
    pub beta_s: f64,
    /// Shear stiffness K_s = κ_s G A, N.
    pub shear_stiffness_n: f64,
    /// Rotary inertia per unit length ρI, kg m.
    pub rotary_inertia_kg_m: f64,
    /// Solver settings (method, nodes, truncation).
    pub options: ModelOptions,
    method: Method,
    fd_cache: OnceLock<Arc<FdModalBasis>>,
}

/// Most finite-difference nodes the dense `fd` / `fd-direct` solvers take:
/// their 3N × 3N matrices (real for the modal basis, complex for the direct
/// solve) would need more than ≈2 GB beyond it. (`modes` evaluates the FD
/// beam through its circulant symbol and has no such limit.)
pub const MAX_DENSE_FD_NODES: usize = 4000;

/// Check a node count for the dense FD solvers: 6 ≤ N ≤ [`MAX_DENSE_FD_NODES`].
pub fn check_fd_nodes(nodes: usize, method: Method) -> Result<()> {
    match fd_nodes_problem(nodes, method) {
        Some(why) => Err(Error::InvalidOption {
            option: "nodes",
            value: None,
            why,
        }),
        None => Ok(()),
    }
}

/// What is wrong with `nodes` for the dense FD solver `method`, if anything.
pub fn fd_nodes_problem(nodes: usize, method: Method) -> Option<String> {
    if nodes < 6 {
        return Some(format!(
            "the finite-difference beam needs at least 6 nodes (got {nodes})"
        ));
    }
    if nodes > MAX_DENSE_FD_NODES {
        let n = 3.0 * nodes as f64;
        let bytes = n
            * n
            * if method == Method::FdDirect {
                16.0
            } else {
                8.0
            };
        return Some(format!(
                "{nodes} nodes: the dense {} solve needs a {}×{} matrix ({:.1} GB); at most {MAX_DENSE_FD_NODES} nodes (use the harmonic method for the converged beam)",
                if method == Method::FdDirect { "fd-direct" } else { "fd (modal)" },
                3 * nodes,
                3 * nodes,
                bytes / 1e9
        ));
    }
    None
}

/// Complex coefficients of the transformed (complex-symmetric) per-harmonic
/// matrix at one frequency: with `X = diag(1, i, i) y` the system
/// `(S − ω²M) X = Q` becomes `A y = Q` with
/// `A11 = c11_0 + c11_2 n², A12 = −c12_1 n + cor, A13 = −c13_1 n,
///  A22 = c22_0 + c22_2 n², A23 = c23, A33 = c33_0 + c33_2 n²`.
#[derive(Debug, Clone, Copy)]
struct Coef {
    c11_0: Complex64,
    c11_2: Complex64,
    c12_1: Complex64,
    cor: Complex64,
    c13_1: Complex64,
    c22_0: Complex64,
    c22_2: Complex64,
    c23: Complex64,
    c33_0: Complex64,
    c33_2: Complex64,
    // The same matrix split into its shear part and the rest (see `g11`):
    // B11 = b11_0 + b11_2 n², B12 = cor − b12_1 n, B22 = b22_0 + b22_2 n²,
    // d = d_0 + d_2 n², shear κ = K_s (damped), 1/R.
    b11_0: Complex64,
    b11_2: Complex64,
    b12_1: Complex64,
    b22_0: Complex64,
    b22_2: Complex64,
    d_0: Complex64,
    d_2: Complex64,
    kappa: Complex64,
    inv_r: f64,
}

impl Coef {
    /// `[A⁻¹]₁₁` with `n1` standing for each factor `n` and `n2` for each `n²`
    /// (exact: n1 = n, n2 = n²; finite differences: the difference symbols).
    ///
    /// Shear-split form, free of the `K_s²` cancellation of the plain cofactor
    /// expansion: `A = B̂ + κ v vᵀ + d e₃e₃ᵀ` with `v = (−n/R, 1/R, 1)`, B̂ the
    /// non-shear (u_r, u_θ) block and `d = ρI(−ω²+iωα) + EI n²/R²`. With
    /// `y = T z`, `T = [e₁ + (n/R)e₃, e₂ − e₃/R, e₃]` (z₃ is the shear strain),
    /// `Tᵀ v = e₃`, `Tᵀ e₁ = e₁` and `Tᵀ A T = B̂ + κ e₃e₃ᵀ + d w wᵀ`,
    /// `w = (n/R, −1/R, 1)`; eliminating z₃ leaves the 2×2
    /// `E = B + e w̃ w̃ᵀ`, `e = dκ/(d + κ)` (bending/rotary inertia in series
    /// with shear), and `[A⁻¹]₁₁ = E22/(E11 E22 − E12²)`. For finite
    /// differences (`n2 ≠ n1²`) B11 keeps the extra `κ (n2 − n1²)/R²` of the
    /// difference symbols.
    #[inline(always)]
    fn g11(&self, n1: f64, n2: f64) -> Complex64 {
        let ir = self.inv_r;
        let b11 = self.b11_0 + self.b11_2 * n2 + self.kappa * ((n2 - n1 * n1) * ir * ir);
        let b12 = self.cor - self.b12_1 * n1;
        let b22 = self.b22_0 + self.b22_2 * n2;
        let d = self.d_0 + self.d_2 * n2;
        let e = if d == Complex64::new(0.0, 0.0) {
            d
        } else {
            d * self.kappa / (d + self.kappa)
        };
        let (w1, w2) = (n1 * ir, -ir);
        let e11 = b11 + e * (w1 * w1);
        let e12 = b12 + e * (w1 * w2);
        let e22 = b22 + e * (w2 * w2);
        e22 / (e11 * e22 - e12 * e12)
    }

    /// One real part (`part` = re or im) of the transformed matrix A with `n1`
    /// for each factor n, `n2` for each n², and the Coriolis term `cor` in A12.
    fn part_matrix(&self, n1: f64, n2: f64, cor: f64, part: fn(Complex64) -> f64) -> Matrix3<f64> {
        let a12 = cor - part(self.c12_1) * n1;
        let a13 = -part(self.c13_1) * n1;
        Matrix3::new(
            part(self.c11_0) + part(self.c11_2) * n2,
            a12,
            a13,
            a12,
            part(self.c22_0) + part(self.c22_2) * n2,
            part(self.c23),
            a13,
            part(self.c23),
            part(self.c33_0) + part(self.c33_2) * n2,
        )
    }

    /// The plain cofactor form of `[A⁻¹]₁₁` (loses `ε K_s` relative precision;
    /// the oracle `g11` is tested against at moderate `K_s`).
    #[cfg(test)]
    fn g11_cofactor(&self, n1: f64, n2: f64) -> Complex64 {
        let a11 = self.c11_0 + self.c11_2 * n2;
        let a12 = self.cor - self.c12_1 * n1;
        let a13 = -self.c13_1 * n1;
        let a22 = self.c22_0 + self.c22_2 * n2;
        let a23 = self.c23;
        let a33 = self.c33_0 + self.c33_2 * n2;
        let cof11 = a22 * a33 - a23 * a23;
        let cof12 = a12 * a33 - a23 * a13;
        let cof13 = a12 * a23 - a22 * a13;
        let det = a11 * cof11 - a12 * cof12 + a13 * cof13;
        cof11 / det
    }

    /// `g(x) = [A⁻¹]₁₁(n = x) + [A⁻¹]₁₁(n = −x)`.
    #[inline(always)]
    fn pair(&self, x: f64) -> Complex64 {
        let x2 = x * x;
        if self.cor == Complex64::new(0.0, 0.0) {
            self.g11(x, x2) * 2.0
        } else {
            self.g11(x, x2) + self.g11(-x, x2)
        }
    }

    /// Without Coriolis (`cor = 0`) `[A⁻¹]₁₁` is a rational function of
    /// `u = n²`, from the shear-split form of [`Coef::g11`] multiplied through
    /// by `s = d + κ`: numerator `B22 s + dκ/R²`, denominator
    /// `(B11 B22 − u b12²) s + dκ (B11 + u B22 − 2u b12)/R²` (the `d²κ²` terms
    /// cancel analytically, so no `K_s²` term is formed). Precomputed once per frequency.
    fn rational(&self) -> Option<Rational> {
        if self.cor != Complex64::new(0.0, 0.0) {
            return None;
        }
        let ir2 = self.inv_r * self.inv_r;
        let (a0, a1) = (self.b11_0, self.b11_2);
        let (b0, b1) = (self.b22_0, self.b22_2);
        let g = self.b12_1;
        let k = self.kappa;
        let (s0, s1) = (self.d_0 + k, self.d_2);
        let (dk0, dk1) = (self.d_0 * k * ir2, self.d_2 * k * ir2);
        // P(u) = B11 B22 − g² u, L(u) = B11 + (B22 − 2g) u.
        let pp = [a0 * b0, a0 * b1 + a1 * b0 - g * g, a1 * b1];
        let l = [a0, a1 + b0 - g * 2.0, b1];
        let p = [b0 * s0 + dk0, b0 * s1 + b1 * s0 + dk1, b1 * s1];
        let q = [
            pp[0] * s0 + dk0 * l[0],
            pp[1] * s0 + pp[0] * s1 + dk0 * l[1] + dk1 * l[0],
            pp[2] * s0 + pp[1] * s1 + dk0 * l[2] + dk1 * l[1],
            pp[2] * s1 + dk1 * l[2],
        ];
        Some(Rational { p, q })
    }

    /// The plain cofactor expansion of [`Coef::rational`] (test oracle).
    #[cfg(test)]
    fn rational_cofactor(&self) -> Option<Rational> {
        if self.cor != Complex64::new(0.0, 0.0) {
            return None;
        }
        let (a0, a1) = (self.c11_0, self.c11_2);
        let (b0, b1) = (self.c22_0, self.c22_2);
        let (d0, d1) = (self.c33_0, self.c33_2);
        let (c12, c13, c23) = (self.c12_1, self.c13_1, self.c23);
        let p = [b0 * d0 - c23 * c23, b0 * d1 + b1 * d0, b1 * d1];
        let c12s = c12 * c12;
        let c13s = c13 * c13;
        let q = [
            a0 * p[0],
            a0 * p[1] + a1 * p[0] - c12s * d0 + c12 * c13 * c23 * 2.0 - c13s * b0,
            a0 * p[2] + a1 * p[1] - c12s * d1 - c13s * b1,
            a1 * p[2],
        ];
        Some(Rational { p, q })
    }
}

/// `[A⁻¹]₁₁` as `P(u)/Q(u)`, `u = n²` (no Coriolis term).
#[derive(Debug, Clone, Copy)]
struct Rational {
    p: [Complex64; 3],
    q: [Complex64; 4],
}

impl Rational {
    #[inline(always)]
    fn at(&self, u: f64) -> Complex64 {
        let num = self.p[0] + (self.p[1] + self.p[2] * u) * u;
        let den = self.q[0] + (self.q[1] + (self.q[2] + self.q[3] * u) * u) * u;
        num / den
    }

    /// `g(x) = 2 [A⁻¹]₁₁(n = x)`.
    #[inline(always)]
    fn pair(&self, x: f64) -> Complex64 {
        self.at(x * x) * 2.0
    }
}

/// Gauss–Legendre nodes and weights on [0, 1] (16 points).
fn gauss_legendre_01() -> &'static [(f64, f64); 16] {
    static GL: OnceLock<[(f64, f64); 16]> = OnceLock::new();
    GL.get_or_init(|| {
        let n = 16usize;
        let mut out = [(0.0, 0.0); 16];
        for (i, slot) in out.iter_mut().enumerate() {
            // Newton on P_n from the Chebyshev-like initial guess.
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            *slot = (0.5 * (x + 1.0), 0.5 * w);
        }
        out
    })
}

/// The finite-difference matrices of the beam (3N DOFs, node-major:
/// DOF `3i + 0` = u_r, `3i + 1` = u_θ, `3i + 2` = ψ at node i), as triplets.
#[derive(Debug, Clone)]
pub struct FdMatrices {
    /// Number of nodes N.
    pub nodes: usize,
    /// Node spacing h = 2π/N, rad.
    pub spacing_rad: f64,
    /// Belt part (EA, EI, K_s, p·b), real, symmetric, triplets (row, col, value).
    pub k_belt: Vec<(usize, usize, f64)>,
    /// Radial foundation part (kr), diagonal.
    pub k_radial: Vec<(usize, usize, f64)>,
    /// Tangential foundation part (kθ), diagonal.
    pub k_tangential: Vec<(usize, usize, f64)>,
    /// Centrifugal part (ρAΩ² terms), symmetric.
    pub k_rotation: Vec<(usize, usize, f64)>,
    /// Gyroscopic matrix G (skew): the Coriolis term enters as `iωG`.
    pub gyroscopic: Vec<(usize, usize, f64)>,
    /// Diagonal mass matrix (ρA, ρA, ρI per node).
    pub mass: Vec<f64>,
}

impl FdMatrices {
    /// Undamped stiffness K = K_belt + K_r + K_θ + K_Ω as triplets.
    pub fn stiffness(&self) -> Vec<(usize, usize, f64)> {
        let mut k = self.k_belt.clone();
        k.extend_from_slice(&self.k_radial);
        k.extend_from_slice(&self.k_tangential);
        k.extend_from_slice(&self.k_rotation);
        k
    }
}

/// Modal basis of the finite-difference beam (undamped, mass-normalised).
#[derive(Debug, Clone)]
pub struct FdModalBasis {
    /// Number of nodes.
    pub nodes: usize,
    /// Eigenvalues λ_m = ω_m² (rad²/s²), non-decreasing.
    pub eigenvalues: Vec<f64>,
    /// `φ_m(u_r at node 0)²` of the mass-normalised modes, 1/kg·m.
    pub drive_point_sq: Vec<f64>,
    /// Modal loss stiffness `μ_m = φ_mᵀ K_η φ_m` (rad²/s²).
    pub modal_loss: Vec<f64>,
    /// Share of each mode's (mass-weighted) energy in the odd–even pattern `(−1)^i`.
    pub alternating_share: Vec<f64>,
    /// Share of each mode's (mass-weighted) norm in the radial DOFs.
    pub radial_share: Vec<f64>,
}

/// A mode of the finite-difference beam with the odd–even (Nyquist) pattern.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NyquistMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Share of the mode in the pattern `(−1)^i` (1 = pure odd–even).
    pub alternating_share: f64,
    /// Share of the radial DOFs in the mode.
    pub radial_share: f64,
}

impl FdModalBasis {
    /// Natural frequencies `√λ_m / 2π`, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * PI))
            .collect()
    }

    /// Modes whose shape is the odd–even pattern `(−1)^i` (the Nyquist
    /// harmonic n = N/2, where the central first difference `i sin(nh)/h`
    /// vanishes) to within `threshold` (e.g. 0.99).
    pub fn nyquist_modes(&self, threshold: f64) -> Vec<NyquistMode> {
        (0..self.eigenvalues.len())
            .filter(|&m| self.alternating_share[m] >= threshold)
            .map(|m| NyquistMode {
                frequency_hz: self.eigenvalues[m].max(0.0).sqrt() / (2.0 * PI),
                alternating_share: self.alternating_share[m],
                radial_share: self.radial_share[m],
            })
            .collect()
    }
}

/// Which circumferential harmonics a finite-difference beam resolves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FdResolution {
    /// Number of nodes N.
    pub nodes: usize,
    /// The Nyquist harmonic N/2 (odd–even pattern), where the first-difference
    /// symbol `sin(nh)/h` vanishes and the couplings S12, S13 disappear.
    pub nyquist_harmonic: usize,
    /// Relative natural-frequency tolerance used.
    pub tolerance: f64,
    /// Largest K such that every branch of every harmonic 0..=K has its FD
    /// natural frequency within `tolerance` of the exact one.
    pub max_resolved_harmonic: usize,
    /// Below this frequency (Hz) every FD mode belongs to a resolved harmonic.
    pub resolved_below_hz: f64,
    /// FD natural frequencies (Hz) of the Nyquist harmonic, ascending.
    pub nyquist_frequencies_hz: Vec<f64>,
}

/// Natural frequencies (rad/s, ascending) and eigenvectors `(a, b, c)` of the
/// real symmetric transformed problem `K y = ω² M y` (`X = (a, i b, i c)`).
fn sym3_modes(k: &Matrix3<f64>, mass: [f64; 3]) -> Vec<(f64, Vector3<f64>)> {
    if mass[2] > 0.0 {
        let s = Vector3::new(
            1.0 / mass[0].sqrt(),
            1.0 / mass[1].sqrt(),
            1.0 / mass[2].sqrt(),
        );
        let mut kt = *k;
        for i in 0..3 {
            for j in 0..3 {
                kt[(i, j)] *= s[i] * s[j];
            }
        }
        let eig = kt.symmetric_eigen();
        let mut out: Vec<(f64, Vector3<f64>)> = (0..3)
            .map(|m| {
                let v = eig.eigenvectors.column(m).into_owned();
                let y = Vector3::new(v[0] * s[0], v[1] * s[1], v[2] * s[2]);
                (eig.eigenvalues[m].max(0.0).sqrt(), y)
            })
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    } else {
        // Massless rotation: condense ψ statically, then a 2×2 problem.
        let c = [
            k[(0, 0)] - k[(0, 2)] * k[(2, 0)] / k[(2, 2)],
            k[(0, 1)] - k[(0, 2)] * k[(2, 1)] / k[(2, 2)],
            k[(1, 1)] - k[(1, 2)] * k[(2, 1)] / k[(2, 2)],
        ];
        let k2 = nalgebra::Matrix2::new(
            c[0] / mass[0],
            c[1] / (mass[0] * mass[1]).sqrt(),
            c[1] / (mass[0] * mass[1]).sqrt(),
            c[2] / mass[1],
        );
        let eig = k2.symmetric_eigen();
        let mut out: Vec<(f64, Vector3<f64>)> = (0..2)
            .map(|m| {
                let v = eig.eigenvectors.column(m);
                let a = v[0] / mass[0].sqrt();
                let b = v[1] / mass[1].sqrt();
                let cc = -(k[(2, 0)] * a + k[(2, 1)] * b) / k[(2, 2)];
                (eig.eigenvalues[m].max(0.0).sqrt(), Vector3::new(a, b, cc))
            })
            .collect();
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }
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

    /// Per-frequency coefficients of the transformed per-harmonic matrix.
    fn coef(&self, omega: f64, damped: bool) -> Coef {
        let one = Complex64::new(1.0, 0.0);
        let (lb, lr, lt) = if damped {
            (
                Complex64::new(1.0, self.eta_belt),
                Complex64::new(1.0, self.eta_r),
                Complex64::new(1.0, self.eta_theta),
            )
        } else {
            (one, one, one)
        };
        let (sb, mw) = if damped {
            (
                Complex64::new(1.0, omega * self.beta_s),
                Complex64::new(-omega * omega, omega * self.alpha_per_s),
            )
        } else {
            (one, Complex64::new(-omega * omega, 0.0))
        };
        let r = self.radius_m;
        let r2 = r * r;
        let ea = lb * self.ea_n;
        let ei = lb * self.ei_n_m2;
        let ks = lb * self.shear_stiffness_n;
        let p = lb * self.pb_r();
        let kr = lr * self.kr_n_m2;
        let kt = lt * self.ktheta_n_m2;
        let rho_a = self.mass_per_length_kg_m;
        let cent = Complex64::new(rho_a * self.rotation_rad_s * self.rotation_rad_s, 0.0);
        Coef {
            c11_0: sb * (ea / r2 + kr + p) + mw * rho_a,
            c11_2: sb * (ks / r2 + p + cent),
            c12_1: sb * ((ea + ks) / r2 + p * 2.0 + cent * 2.0),
            cor: Complex64::new(2.0 * rho_a * self.rotation_rad_s * omega, 0.0),
            c13_1: sb * ks / r,
            c22_0: sb * (ks / r2 + kt + p) + mw * rho_a,
            c22_2: sb * (ea / r2 + p + cent),
            c23: sb * ks / r,
            c33_0: sb * ks + mw * self.rotary_inertia_kg_m,
            c33_2: sb * ei / r2,
            b11_0: sb * (ea / r2 + kr + p) + mw * rho_a,
            b11_2: sb * (p + cent),
            b12_1: sb * (ea / r2 + p * 2.0 + cent * 2.0),
            b22_0: sb * (kt + p) + mw * rho_a,
            b22_2: sb * (ea / r2 + p + cent),
            d_0: mw * self.rotary_inertia_kg_m,
            d_2: sb * ei / r2,
            kappa: sb * ks,
            inv_r: 1.0 / r,
        }
    }

    /// The dynamic stiffness `S(n) − ω²M` (damped, SPEC §3 form, Hermitian
    /// for real moduli) per unit length at harmonic `n` and frequency `frequency_hz`.
    pub fn harmonic_matrix(&self, n: f64, frequency_hz: f64) -> Matrix3<Complex64> {
        let w = 2.0 * PI * frequency_hz;
        let c = self.coef(w, true);
        let i = Complex64::new(0.0, 1.0);
        // Undo the transform X = diag(1, i, i) y: S12 = −i A12, S13 = −i A13, S21 = i A21 ...
        let a12 = c.cor - c.c12_1 * n;
        let a13 = -c.c13_1 * n;
        let s12 = -i * a12;
        let s13 = -i * a13;
        Matrix3::new(
            c.c11_0 + c.c11_2 * n * n,
            s12,
            s13,
            -s12,
            c.c22_0 + c.c22_2 * n * n,
            c.c23,
            -s13,
            c.c23,
            c.c33_0 + c.c33_2 * n * n,
        )
    }

    /// Modal loss factor of the undamped harmonic mode (n, ω > 0) with shape `y`
    /// (transformed coordinates, as `order_modes` gives it), first-order
    /// perturbation of its root as the ring's: `η = yᵀQy / (ω (ω yᵀMy − 2ρAΩ y₀y₁))`
    /// with `Q = K″ + ωβ K₀ + ωα M` (`K″` the imaginary part of the loss-factor
    /// stiffness, `K₀` the undamped stiffness; the Coriolis term `2ρAΩω` in A12
    /// gives the second part of the denominator). Exactly η for equal loss
    /// factors at rest.
    fn modal_loss_factor(&self, n: f64, omega: f64, y: &Vector3<f64>) -> Option<f64> {
        if !(omega > 0.0) {
            return None;
        }
        let k = self.coef(0.0, true).part_matrix(n, n * n, 0.0, |z| z.im);
        let m = self.mass_diag();
        let mass: f64 = (0..3).map(|i| m[i] * y[i] * y[i]).sum();
        let denom = omega
            * (omega * mass - 2.0 * self.mass_per_length_kg_m * self.rotation_rad_s * y[0] * y[1]);
        if !(mass > 0.0) || denom == 0.0 {
            return None;
        }
        let k0 = self.real_matrix_sym(n, n * n, 0.0);
        let q = (y.transpose() * k * y)[(0, 0)]
            + omega * self.beta_s * (y.transpose() * k0 * y)[(0, 0)]
            + omega * self.alpha_per_s * mass;
        Some(q / denom)
    }

    /// Lowest undamped natural frequency (rad/s) of harmonic order n (Coriolis
    /// neglected), used to choose the truncation.
    fn lowest_omega(&self, n: f64) -> f64 {
        let k = self.real_matrix(n, 0.0, 0.0);
        sym3_modes(&k, self.mass_diag())[0].0
    }

    fn mass_diag(&self) -> [f64; 3] {
        [
            self.mass_per_length_kg_m,
            self.mass_per_length_kg_m,
            self.rotary_inertia_kg_m,
        ]
    }

    /// Real symmetric transformed stiffness (undamped) `K + ωG` at harmonic
    /// n (n1 for factors n, n2 for n²), with the Coriolis term at `omega`.
    fn real_matrix_sym(&self, n1: f64, n2: f64, omega: f64) -> Matrix3<f64> {
        let cor = 2.0 * self.mass_per_length_kg_m * self.rotation_rad_s * omega;
        self.coef(0.0, false).part_matrix(n1, n2, cor, |z| z.re)
    }

    fn real_matrix(&self, n: f64, _unused: f64, omega: f64) -> Matrix3<f64> {
        self.real_matrix_sym(n, n * n, omega)
    }

    /// Explicit truncation order for each frequency (automatic truncation):
    /// the smallest N ≥ max(16, ½R√(K_s/EI)) such that the lowest natural
    /// frequency of every order n ≥ N is at least 2ω.
    fn truncation_orders(&self, omegas: &[f64]) -> Vec<usize> {
        const N_MIN: usize = 16;
        let w_max = omegas.iter().cloned().fold(0.0, f64::max);
        let mut table = Vec::new();
        let mut n = 0usize;
        loop {
            let w1 = self.lowest_omega(n as f64);
            table.push(w1);
            if (n >= N_MIN && w1 >= 2.0 * w_max && w1 > table[n - 1]) || n >= 100_000 {
                break;
            }
            n += 1;
        }
        // Suffix minimum: beyond the table the branch grows monotonically.
        let mut suffix = table.clone();
        for i in (0..suffix.len().saturating_sub(1)).rev() {
            suffix[i] = suffix[i].min(suffix[i + 1]);
        }
        // The shear/bending transition puts poles of the summand near
        // n = ±i R √(K_s/EI); summing explicitly to |n| = ½R √(K_s/EI) keeps them
        // away from the tail quadrature (capped for a nearly shear-rigid beam,
        // whose tail is then negligible).
        let n_shear = if self.ei_n_m2 > 0.0 {
            (0.5 * self.radius_m * (self.shear_stiffness_n / self.ei_n_m2).sqrt()).ceil()
        } else {
            0.0
        };
        let n_shear = n_shear.min(20_000.0) as usize;
        omegas
            .iter()
            .map(|&w| {
                let k = suffix.partition_point(|&s| s < 2.0 * w);
                k.clamp(N_MIN, table.len().max(N_MIN)).max(n_shear)
            })
            .collect()
    }

    /// Harmonic-sum receptance `H = 1/(2πR) Σ_n [(S − ω²M)⁻¹]₁₁` (m/N) at each
    /// frequency, with the automatic truncation and tail correction, or a
    /// fixed `max_harmonic` (plain sum n = −N..N).
    pub fn receptance_harmonic(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        let omegas: Vec<f64> = frequency_hz.iter().map(|f| 2.0 * PI * f).collect();
        let scale = 1.0 / (2.0 * PI * self.radius_m);
        match self.options.max_harmonic {
            Some(nmax) => omegas
                .iter()
                .map(|&w| {
                    let c = self.coef(w, true);
                    let mut s = c.g11(0.0, 0.0);
                    match c.rational() {
                        Some(r) => {
                            for n in 1..=nmax {
                                s += r.pair(n as f64);
                            }
                        }
                        None => {
                            for n in 1..=nmax {
                                s += c.pair(n as f64);
                            }
                        }
                    }
                    s * scale
                })
                .collect(),
            None => {
                let orders = self.truncation_orders(&omegas);
                let gl = gauss_legendre_01();
                omegas
                    .iter()
                    .zip(orders)
                    .map(|(&w, nmax)| {
                        let c = self.coef(w, true);
                        let s = match c.rational() {
                            Some(r) => Self::sum_with_tail(|x| r.pair(x), r.at(0.0), nmax, gl),
                            None => Self::sum_with_tail(|x| c.pair(x), c.g11(0.0, 0.0), nmax, gl),
                        };
                        s * scale
                    })
                    .collect()
            }
        }
    }

    /// `g0 + Σ_{n=1}^{N} g(n)` plus the tail `Σ_{n>N} g(n) = ∫_{N+½}^∞ g dx + g′(N+½)/24 + O(g‴)`,
    /// the integral by Gauss–Legendre in `t = (N+½)/x`, `g′(N+½) ≈ g(N+1) − g(N)`.
    #[inline(always)]
    fn sum_with_tail(
        g: impl Fn(f64) -> Complex64,
        g0: Complex64,
        nmax: usize,
        gl: &[(f64, f64); 16],
    ) -> Complex64 {
        let mut s = g0;
        for n in 1..=nmax {
            s += g(n as f64);
        }
        let b = nmax as f64 + 0.5;
        let mut integral = Complex64::new(0.0, 0.0);
        for &(t, wt) in gl.iter() {
            integral += g(b / t) * (wt * b / (t * t));
        }
        let deriv = g(nmax as f64 + 1.0) - g(nmax as f64);
        s + integral + deriv / 24.0
    }

    /// The explicit harmonic orders the automatic truncation uses at each frequency.
    pub fn truncation_order(&self, frequency_hz: &[f64]) -> Vec<usize> {
        match self.options.max_harmonic {
            Some(n) => vec![n; frequency_hz.len()],
            None => {
                let omegas: Vec<f64> = frequency_hz.iter().map(|f| 2.0 * PI * f).collect();
                self.truncation_orders(&omegas)
            }
        }
    }

    /// Receptance of the N-node finite-difference beam evaluated exactly through
    /// its circulant structure: `H = 1/(2πR) Σ_k [A_FD(k)⁻¹]₁₁` over N consecutive
    /// harmonics k, with `n → sin(kh)/h` in the first-difference terms and
    /// `n² → (2 sin(kh/2)/h)²` in the second-difference terms. Equals the FD
    /// matrix solve to rounding (a test oracle and a fast FD evaluator).
    pub fn receptance_fd_symbol(&self, frequency_hz: &[f64], nodes: usize) -> Vec<Complex64> {
        let h = 2.0 * PI / nodes as f64;
        let scale = 1.0 / (2.0 * PI * self.radius_m);
        let ks: Vec<i64> = (0..nodes as i64)
            .map(|k| k - (nodes as i64 - 1) / 2)
            .collect();
        frequency_hz
            .iter()
            .map(|&f| {
                let c = self.coef(2.0 * PI * f, true);
                let mut s = Complex64::new(0.0, 0.0);
                for &k in &ks {
                    let n1 = (k as f64 * h).sin() / h;
                    let n2 = (2.0 * (0.5 * k as f64 * h).sin() / h).powi(2);
                    s += c.g11(n1, n2);
                }
                s * scale
            })
            .collect()
    }

    /// Assemble the finite-difference matrices of SPEC §3 on `nodes` nodes:
    /// `d/dθ → (u_{i+1} − u_{i−1})/(2h)`, `d²/dθ² → (u_{i+1} − 2u_i + u_{i−1})/h²`
    /// (periodic), each `i n` of S one first difference and each `n²` one
    /// negative second difference. Undamped parts; damping is applied by the solvers.
    pub fn fd_matrices(&self, nodes: usize) -> Result<FdMatrices> {
        if nodes < 6 {
            return Err(Error::parameter(
                "nodes",
                format!("the finite-difference beam needs at least 6 nodes (got {nodes})"),
            ));
        }
        let h = 2.0 * PI / nodes as f64;
        let r = self.radius_m;
        let r2 = r * r;
        let (ea, ei, ks, p) = (self.ea_n, self.ei_n_m2, self.shear_stiffness_n, self.pb_r());
        let rho_a = self.mass_per_length_kg_m;
        let cent = rho_a * self.rotation_rad_s * self.rotation_rad_s;
        let idx = |i: usize, c: usize| 3 * (i % nodes) + c;
        let d1 = 1.0 / (2.0 * h);
        let d2 = 1.0 / (h * h);
        let mut belt = Vec::new();
        let mut rot = Vec::new();
        let mut kr = Vec::new();
        let mut kt = Vec::new();
        let mut gyro = Vec::new();
        // −a D2 at (row dof, col dof component)
        let neg_d2 = |t: &mut Vec<(usize, usize, f64)>, i: usize, c: usize, a: f64| {
            t.push((idx(i, c), idx(i, c), 2.0 * a * d2));
            t.push((idx(i, c), idx(i + 1, c), -a * d2));
            t.push((idx(i, c), idx(i + nodes - 1, c), -a * d2));
        };
        // a D1 from row (i, cr) on column component cc
        let first = |t: &mut Vec<(usize, usize, f64)>, i: usize, cr: usize, cc: usize, a: f64| {
            t.push((idx(i, cr), idx(i + 1, cc), a * d1));
            t.push((idx(i, cr), idx(i + nodes - 1, cc), -a * d1));
        };
        for i in 0..nodes {
            // Radial row: S11 = EA/R² + kr + P + (K_s/R² + P + ρAΩ²) n²,
            // S12 = i n ((EA+K_s)/R² + 2P + 2ρAΩ²) − 2iρAΩω, S13 = i n K_s/R.
            belt.push((idx(i, 0), idx(i, 0), ea / r2 + p));
            kr.push((idx(i, 0), idx(i, 0), self.kr_n_m2));
            neg_d2(&mut belt, i, 0, ks / r2 + p);
            neg_d2(&mut rot, i, 0, cent);
            first(&mut belt, i, 0, 1, (ea + ks) / r2 + 2.0 * p);
            first(&mut rot, i, 0, 1, 2.0 * cent);
            first(&mut belt, i, 0, 2, ks / r);
            gyro.push((idx(i, 0), idx(i, 1), -2.0 * rho_a * self.rotation_rad_s));
            // Tangential row: S21 = −S12, S22 = K_s/R² + kθ + P + (EA/R² + P + ρAΩ²) n², S23 = K_s/R.
            first(&mut belt, i, 1, 0, -((ea + ks) / r2 + 2.0 * p));
            first(&mut rot, i, 1, 0, -2.0 * cent);
            belt.push((idx(i, 1), idx(i, 1), ks / r2 + p));
            kt.push((idx(i, 1), idx(i, 1), self.ktheta_n_m2));
            neg_d2(&mut belt, i, 1, ea / r2 + p);
            neg_d2(&mut rot, i, 1, cent);
            belt.push((idx(i, 1), idx(i, 2), ks / r));
            gyro.push((idx(i, 1), idx(i, 0), 2.0 * rho_a * self.rotation_rad_s));
            // Rotation row: S31 = −S13, S32 = K_s/R, S33 = K_s + EI n²/R².
            first(&mut belt, i, 2, 0, -ks / r);
            belt.push((idx(i, 2), idx(i, 1), ks / r));
            belt.push((idx(i, 2), idx(i, 2), ks));
            neg_d2(&mut belt, i, 2, ei / r2);
        }
        let mut mass = vec![0.0; 3 * nodes];
        for i in 0..nodes {
            mass[3 * i] = rho_a;
            mass[3 * i + 1] = rho_a;
            mass[3 * i + 2] = self.rotary_inertia_kg_m;
        }
        Ok(FdMatrices {
            nodes,
            spacing_rad: h,
            k_belt: belt,
            k_radial: kr,
            k_tangential: kt,
            k_rotation: rot,
            gyroscopic: gyro,
            mass,
        })
    }

    /// Modal basis of the FD beam: eigen-decomposition (faer, self-adjoint) of
    /// `M^{-1/2} K M^{-1/2}`; mass-normalised modes `φ = M^{-1/2} v`.
    pub fn fd_modal_basis(&self, nodes: usize) -> Result<FdModalBasis> {
        if self.rotary_inertia_kg_m <= 0.0 {
            return Err(Error::parameter(
                ROTARY_INERTIA_KG_M,
                "fd modal superposition needs ρI > 0 (a positive definite mass matrix)",
            ));
        }
        let fd = self.fd_matrices(nodes)?;
        let n = 3 * nodes;
        let s: Vec<f64> = fd.mass.iter().map(|m| 1.0 / m.sqrt()).collect();
        // Shift-invert: decompose (K̃ + σI)⁻¹, whose largest eigenvalues are the
        // low modes, so that they come out to working precision relative to
        // themselves (decomposing K̃ itself leaves the low modes with an error
        // relative to the stiff rotation modes, ~1e-5 here).
        let sigma = SHIFT_RAD2_S2;
        let mut k = faer::Mat::<f64>::zeros(n, n);
        for (i, j, v) in fd.stiffness() {
            k[(i, j)] += v * s[i] * s[j];
        }
        for i in 0..n {
            k[(i, i)] += sigma;
        }
        let llt = k.llt(faer::Side::Lower).map_err(|e| {
            Error::fit(
                None,
                format!(
                "FD stiffness is not positive definite after the shift ({e:?}): check kr, kθ, p"
            ),
            )
        })?;
        let kinv = faer::linalg::solvers::DenseSolveCore::inverse(&llt);
        let evd = kinv
            .self_adjoint_eigen(faer::Side::Lower)
            .map_err(|e| Error::fit(None, format!("FD eigen-decomposition failed: {e:?}")))?;
        let u_inv = evd.U();
        let mu_inv = evd.S().column_vector();
        // Ascending λ = 1/μ − σ ↔ descending μ.
        let order: Vec<usize> = (0..n).rev().collect();
        let u = faer::Mat::<f64>::from_fn(n, n, |i, m| u_inv[(i, order[m])]);
        let eigenvalues: Vec<f64> = order.iter().map(|&m| 1.0 / mu_inv[m] - sigma).collect();
        let drive_point_sq: Vec<f64> = (0..n).map(|m| (u[(0, m)] * s[0]).powi(2)).collect();
        // Loss stiffness K_η = η_b K_belt + η_r K_r + η_θ K_θ, scaled by M^{-1/2}.
        let mut loss: Vec<(usize, usize, f64)> = Vec::new();
        for &(i, j, v) in &fd.k_belt {
            loss.push((i, j, self.eta_belt * v * s[i] * s[j]));
        }
        for &(i, j, v) in &fd.k_radial {
            loss.push((i, j, self.eta_r * v * s[i] * s[j]));
        }
        for &(i, j, v) in &fd.k_tangential {
            loss.push((i, j, self.eta_theta * v * s[i] * s[j]));
        }
        let mut modal_loss = vec![0.0; n];
        let mut alternating_share = vec![0.0; n];
        let mut radial_share = vec![0.0; n];
        for m in 0..n {
            let col = u.col(m);
            let mut mu = 0.0;
            for &(i, j, v) in &loss {
                mu += col[i] * v * col[j];
            }
            modal_loss[m] = mu;
            let mut total = 0.0;
            let mut radial = 0.0;
            let mut alt = [0.0f64; 3];
            for i in 0..nodes {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                for (c, a) in alt.iter_mut().enumerate() {
                    let x = col[3 * i + c];
                    *a += sign * x;
                    total += x * x;
                    if c == 0 {
                        radial += x * x;
                    }
                }
            }
            let alt_energy: f64 = alt.iter().map(|a| a * a).sum::<f64>() / nodes as f64;
            alternating_share[m] = if total > 0.0 { alt_energy / total } else { 0.0 };
            radial_share[m] = if total > 0.0 { radial / total } else { 0.0 };
        }
        Ok(FdModalBasis {
            nodes,
            eigenvalues,
            drive_point_sq,
            modal_loss,
            alternating_share,
            radial_share,
        })
    }

    /// FD receptance by modal superposition over every mode of `basis`:
    /// `H = 1/(R h) Σ_m φ_m(0)² / [(1+iωβ)(λ_m + iμ_m) − ω² + iωα]`.
    pub fn receptance_fd_modal(
        &self,
        basis: &FdModalBasis,
        frequency_hz: &[f64],
    ) -> Vec<Complex64> {
        let h = 2.0 * PI / basis.nodes as f64;
        let scale = 1.0 / (self.radius_m * h);
        frequency_hz
            .iter()
            .map(|&f| {
                let w = 2.0 * PI * f;
                let sb = Complex64::new(1.0, w * self.beta_s);
                let mw = Complex64::new(-w * w, w * self.alpha_per_s);
                let mut s = Complex64::new(0.0, 0.0);
                for m in 0..basis.eigenvalues.len() {
                    let d = sb * Complex64::new(basis.eigenvalues[m], basis.modal_loss[m]) + mw;
                    s += basis.drive_point_sq[m] / d;
                }
                s * scale
            })
            .collect()
    }

    /// FD receptance by a dense complex LU solve (faer) per frequency of
    /// `[(1+iωβ)K_c + iωG − (ω² − iωα)M] u = F/(R h) e_0`, with
    /// `K_c = (1+iη_belt)K_belt + (1+iη_r)K_r + (1+iη_θ)K_θ + K_Ω` (exact for every damping).
    pub fn receptance_fd_direct(
        &self,
        frequency_hz: &[f64],
        nodes: usize,
    ) -> Result<Vec<Complex64>> {
        use faer::prelude::Solve;
        let fd = self.fd_matrices(nodes)?;
        let n = 3 * nodes;
        let h = fd.spacing_rad;
        let mut out = Vec::with_capacity(frequency_hz.len());
        for &f in frequency_hz {
            let w = 2.0 * PI * f;
            let sb = Complex64::new(1.0, w * self.beta_s);
            let mut z = faer::Mat::<faer::c64>::zeros(n, n);
            let mut add = |t: &[(usize, usize, f64)], factor: Complex64| {
                for &(i, j, v) in t {
                    z[(i, j)] += factor * v;
                }
            };
            add(&fd.k_belt, sb * Complex64::new(1.0, self.eta_belt));
            add(&fd.k_radial, sb * Complex64::new(1.0, self.eta_r));
            add(&fd.k_tangential, sb * Complex64::new(1.0, self.eta_theta));
            add(&fd.k_rotation, sb);
            add(&fd.gyroscopic, Complex64::new(0.0, w));
            for (i, m) in fd.mass.iter().enumerate() {
                z[(i, i)] += Complex64::new(-w * w, w * self.alpha_per_s) * *m;
            }
            let mut rhs = faer::Mat::<faer::c64>::zeros(n, 1);
            rhs[(0, 0)] = Complex64::new(1.0 / (self.radius_m * h), 0.0);
            let x = z.partial_piv_lu().solve(&rhs);
            out.push(x[(0, 0)]);
        }
        Ok(out)
    }

    fn fd_basis_cached(&self) -> Result<Arc<FdModalBasis>> {
        if let Some(b) = self.fd_cache.get() {
            return Ok(b.clone());
        }
        let b = Arc::new(self.fd_modal_basis(self.options.nodes)?);
        let _ = self.fd_cache.set(b.clone());
        Ok(b)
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

    /// Natural frequencies (rad/s, ascending) with transformed eigenvectors
    /// `(a, b, c)`, `X = (a, i b, i c)`, of harmonic order `n` (any sign), with
    /// the difference symbols when `fd_nodes` is given. Ω ≠ 0: the positive
    /// real roots of `det(K + ωG − ω²M) = 0` (companion linearisation).
    fn order_modes(&self, n: i64, fd_nodes: Option<usize>) -> Vec<(f64, Vector3<f64>)> {
        let (n1, n2) = match fd_nodes {
            Some(nodes) => {
                let h = 2.0 * PI / nodes as f64;
                (
                    (n as f64 * h).sin() / h,
                    (2.0 * (0.5 * n as f64 * h).sin() / h).powi(2),
                )
            }
            None => (n as f64, (n * n) as f64),
        };
        let mass = self.mass_diag();
        if self.rotation_rad_s == 0.0 {
            return sym3_modes(&self.real_matrix_sym(n1, n2, 0.0), mass);
        }
        // K + ωG − ω²M with G(0,1) = G(1,0) = 2ρAΩ.
        let k = self.real_matrix_sym(n1, n2, 0.0);
        let gcoef = 2.0 * self.mass_per_length_kg_m * self.rotation_rad_s;
        let roots = polynomial_roots_det(&k, gcoef, mass);
        // Polish each root by Newton on the eigenvalue of D(ω) = K + ωG − ω²M
        // nearest zero (dλ/dω = vᵀ(G − 2ωM)v): the polynomial's roots alone are
        // only accurate to ~1e-4 because its coefficients span many decades.
        let d_of = |w: f64| {
            let mut d = k;
            d[(0, 1)] += w * gcoef;
            d[(1, 0)] += w * gcoef;
            for i in 0..3 {
                d[(i, i)] -= w * w * mass[i];
            }
            d
        };
        let mut out: Vec<(f64, Vector3<f64>)> = Vec::new();
        for w0 in roots.into_iter().filter(|w| *w > 0.0) {
            let mut w = w0;
            let mut v = Vector3::new(1.0, 0.0, 0.0);
            for _ in 0..30 {
                let eig = d_of(w).symmetric_eigen();
                let j = (0..3)
                    .min_by(|&a, &b| {
                        eig.eigenvalues[a]
                            .abs()
                            .total_cmp(&eig.eigenvalues[b].abs())
                    })
                    .unwrap_or(0);
                v = eig.eigenvectors.column(j).into_owned();
                let mut dd = Matrix3::<f64>::zeros();
                dd[(0, 1)] = gcoef;
                dd[(1, 0)] = gcoef;
                for i in 0..3 {
                    dd[(i, i)] = -2.0 * w * mass[i];
                }
                let slope = (v.transpose() * dd * v)[0];
                if slope == 0.0 || !slope.is_finite() {
                    break;
                }
                let step = eig.eigenvalues[j] / slope;
                w -= step;
                if step.abs() <= 1e-14 * w.abs() {
                    break;
                }
            }
            if w > 0.0 && w.is_finite() && !out.iter().any(|(x, _)| (x - w).abs() <= 1e-9 * w) {
                out.push((w, v));
            }
        }
        out.sort_by(|a, b| a.0.total_cmp(&b.0));
        out
    }

    /// FD resolution: which harmonics the `nodes`-node FD beam reproduces to
    /// `tolerance` (relative natural frequency, every branch), and the odd–even
    /// (Nyquist) harmonic N/2 where `sin(nh)/h = 0` decouples u_r from (u_θ, ψ).
    /// (`nodes` below 6 is taken as 6, the smallest FD beam built.)
    pub fn fd_resolution(&self, nodes: usize, tolerance: f64) -> FdResolution {
        let nodes = nodes.max(6);
        let nyq = nodes / 2;
        let mut max_resolved = 0usize;
        let mut resolved = true;
        let mut below = f64::INFINITY;
        for k in 0..=nyq {
            let exact = self.order_modes(k as i64, None);
            let fd = self.order_modes(k as i64, Some(nodes));
            let ok = exact.len() == fd.len()
                && exact
                    .iter()
                    .zip(&fd)
                    .all(|(e, f)| (f.0 - e.0).abs() <= tolerance * e.0.max(1e-12));
            if resolved && ok {
                max_resolved = k;
            } else {
                resolved = false;
                let lowest = fd
                    .first()
                    .map(|m| m.0)
                    .unwrap_or(f64::INFINITY)
                    .min(exact.first().map(|m| m.0).unwrap_or(f64::INFINITY));
                below = below.min(lowest / (2.0 * PI));
            }
        }
        let nyquist_frequencies_hz = self
            .order_modes(nyq as i64, Some(nodes))
            .iter()
            .map(|m| m.0 / (2.0 * PI))
            .collect();
        FdResolution {
            nodes,
            nyquist_harmonic: nyq,
            tolerance,
            max_resolved_harmonic: max_resolved,
            resolved_below_hz: below,
            nyquist_frequencies_hz,
        }
    }

    fn branch_label(n: i64, index: usize, share: f64) -> &'static str {
        if n == 0 {
            if share > 0.5 {
                "breathing"
            } else if index <= 1 {
                "rotation"
            } else {
                "shear"
            }
        } else {
            match index {
                0 => "lower",
                1 => "upper",
                _ => "shear",
            }
        }
    }
}

/// Real roots ω of `det(K + ωG − ω²M) = 0` where G has `g` at (0,1) and (1,0):
/// a polynomial of degree ≤ 6 in ω, solved through its companion matrix.
fn polynomial_roots_det(k: &Matrix3<f64>, g: f64, mass: [f64; 3]) -> Vec<f64> {
    // Entries as polynomials in ω (coefficients low → high).
    type P = Vec<f64>;
    fn mul(a: &P, b: &P) -> P {
        let mut out = vec![0.0; a.len() + b.len() - 1];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] += x * y;
            }
        }
        out
    }
    fn add(a: &P, b: &P, s: f64) -> P {
        let n = a.len().max(b.len());
        (0..n)
            .map(|i| a.get(i).copied().unwrap_or(0.0) + s * b.get(i).copied().unwrap_or(0.0))
            .collect()
    }
    let e = |i: usize, j: usize| -> P {
        let mut p = vec![k[(i, j)], 0.0, 0.0];
        if (i, j) == (0, 1) || (i, j) == (1, 0) {
            p[1] = g;
        }
        if i == j {
            p[2] = -mass[i];
        }
        p
    };
    let cof11 = add(&mul(&e(1, 1), &e(2, 2)), &mul(&e(1, 2), &e(2, 1)), -1.0);
    let cof12 = add(&mul(&e(1, 0), &e(2, 2)), &mul(&e(1, 2), &e(2, 0)), -1.0);
    let cof13 = add(&mul(&e(1, 0), &e(2, 1)), &mul(&e(1, 1), &e(2, 0)), -1.0);
    let det = add(
        &add(&mul(&e(0, 0), &cof11), &mul(&e(0, 1), &cof12), -1.0),
        &mul(&e(0, 2), &cof13),
        1.0,
    );
    let mut coeffs = det;
    let scale = coeffs.iter().fold(0.0f64, |m, c| m.max(c.abs()));
    while coeffs.len() > 1 && coeffs.last().map(|c| c.abs() <= 1e-14 * scale) == Some(true) {
        coeffs.pop();
    }
    let deg = coeffs.len() - 1;
    if deg == 0 {
        return Vec::new();
    }
    // ω = s x with s = |c0/c_deg|^(1/deg) balances the coefficients (they span
    // many decades for a stiff shear term), which the companion matrix's QR
    // iteration needs to converge; it is also bounded, so that a hard case
    // returns no roots (the caller then lists fewer modes) instead of hanging.
    let s = {
        let r = (coeffs[0] / coeffs[deg]).abs();
        if r.is_finite() && r > 0.0 {
            r.powf(1.0 / deg as f64)
        } else {
            1.0
        }
    };
    let scaled: Vec<f64> = coeffs
        .iter()
        .enumerate()
        .map(|(i, c)| c * s.powi(i as i32))
        .collect();
    let lead = scaled[deg];
    let mut comp = nalgebra::DMatrix::<f64>::zeros(deg, deg);
    for i in 1..deg {
        comp[(i, i - 1)] = 1.0;
    }
    for i in 0..deg {
        comp[(i, deg - 1)] = -scaled[i] / lead;
    }
    let Some(schur) = comp.try_schur(f64::EPSILON, 10_000) else {
        return Vec::new();
    };
    schur
        .complex_eigenvalues()
        .iter()
        .filter(|z| z.im.abs() <= 1e-7 * z.re.abs().max(1.0))
        .map(|z| z.re * s)
        .collect()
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
    /// −max_order..=max_order (Ω ≠ 0, positive roots; negative orders are
    /// backward waves); three branches per order (`lower`, `upper`, `shear`;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn reference_params() -> Parameters {
        [
            (RADIUS_M, 0.275),
            (WIDTH_M, 0.165),
            (MASS_PER_LENGTH_KG_M, 1.815),
            (EA_N, 132000.0),
            (EI_N_M2, 1.1),
            (PRESSURE_PA, 200000.0),
            (KR_N_M2, 1244000.0),
            (KTHETA_N_M2, 945500.0),
            (ETA_R, 0.05),
            (ETA_THETA, 0.03),
            (ETA_BELT, 0.02),
            (SHEAR_STIFFNESS_N, 200000.0),
            (ROTARY_INERTIA_KG_M, 1.5125e-05),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect()
    }

    #[test]
    fn cofactor_path_equals_nalgebra_lu_of_the_hermitian_matrix() {
        let m = TimoshenkoModel::from_parameters(&reference_params(), &ModelOptions::default())
            .unwrap();
        for &(n, f) in &[(0.0, 80.0), (1.0, 123.0), (3.0, 300.0), (-7.0, 950.0)] {
            let a = m.harmonic_matrix(n, f);
            let x = a
                .lu()
                .solve(&Vector3::new(
                    Complex64::new(1.0, 0.0),
                    Complex64::new(0.0, 0.0),
                    Complex64::new(0.0, 0.0),
                ))
                .unwrap();
            let c = m.coef(2.0 * PI * f, true);
            let g = c.g11(n, n * n);
            assert!((g - x[0]).norm() <= 1e-12 * x[0].norm(), "n={n} f={f}");
        }
    }

    #[test]
    fn rational_form_equals_the_cofactor_form() {
        let m = TimoshenkoModel::from_parameters(&reference_params(), &ModelOptions::default())
            .unwrap();
        for f in [10.0, 123.0, 700.0, 1900.0] {
            let c = m.coef(2.0 * PI * f, true);
            let r = c.rational().unwrap();
            let r0 = c.rational_cofactor().unwrap();
            for n in [0.0, 1.0, 2.0, 7.0, 40.0, 300.0, 5000.0] {
                let a = c.g11(n, n * n);
                assert!((r.at(n * n) - a).norm() <= 1e-12 * a.norm(), "f={f} n={n}");
                // the shear-split forms are the plain cofactor forms, rearranged
                let b = c.g11_cofactor(n, n * n);
                assert!((a - b).norm() <= 1e-11 * b.norm(), "f={f} n={n}: {a} {b}");
                assert!((r0.at(n * n) - b).norm() <= 1e-11 * b.norm(), "f={f} n={n}");
            }
            // finite-difference symbols (n2 ≠ n1²)
            for (n1, n2) in [(0.9, 1.1), (3.0, 9.7), (0.2, 40.0)] {
                let (a, b) = (c.g11(n1, n2), c.g11_cofactor(n1, n2));
                assert!(
                    (a - b).norm() <= 1e-11 * b.norm(),
                    "f={f} {n1},{n2}: {a} {b}"
                );
            }
        }
        // and with the Coriolis term (rotating beam)
        let mut p = reference_params();
        p.insert(ROTATION_RAD_S.into(), 40.0);
        let m = TimoshenkoModel::from_parameters(&p, &ModelOptions::default()).unwrap();
        let c = m.coef(2.0 * PI * 150.0, true);
        assert!(c.rational().is_none());
        for n in [-9.0, -1.0, 0.0, 2.0, 30.0] {
            let (a, b) = (c.g11(n, n * n), c.g11_cofactor(n, n * n));
            assert!((a - b).norm() <= 1e-11 * b.norm(), "n={n}: {a} {b}");
        }
    }

    #[test]
    fn hermitian_for_real_moduli() {
        let mut p = reference_params();
        for k in [ETA_R, ETA_THETA, ETA_BELT] {
            p.insert(k.into(), 0.0);
        }
        let m = TimoshenkoModel::from_parameters(&p, &ModelOptions::default()).unwrap();
        let a = m.harmonic_matrix(4.0, 0.0);
        assert!((a - a.adjoint()).norm() <= 1e-12 * a.norm());
    }

    #[test]
    fn gauss_legendre_integrates_polynomials() {
        let gl = gauss_legendre_01();
        let s: f64 = gl.iter().map(|(t, w)| w * t.powi(30)).sum();
        assert!((s - 1.0 / 31.0).abs() < 1e-14);
    }
}
