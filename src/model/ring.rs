//! Rotating ring on an elastic foundation (docs/ring.md §2, paper §2.2, Huang &
//! Soedel 1987), with the corrected tangential membrane term `n² EA/R²` in d2.
//!
//! For a harmonic `(u_r, u_θ) = (A_n, B_n) exp(i(nθ + ωt))` the equations of
//! motion per unit length are
//!
//! ```text
//! ρA · [ d3 − ω²          i (d1 − 2Ωω) ] [A_n]   [Q_r,n]
//!      [ −i (d1 − 2Ωω)    d2 − ω²      ] [B_n] = [Q_θ,n]
//! d1 = [ n³ EI/R⁴ + n EA/R² + 2n p b/R + 2n ρA Ω² ] / ρA
//! d2 = [ n² EI/R⁴ + n² EA/R² + (n²+1) p b/R + n² ρA Ω² + kθ ] / ρA
//! d3 = [ n⁴ EI/R⁴ + EA/R² + (n²+1) p b/R + n² ρA Ω² + kr ] / ρA
//! ```
//!
//! and the radial receptance at angle θ of a radial point force at θ = 0 is
//!
//! ```text
//! H(θ, ω) = 1/(2π R ρA) · Σ_n e^{inθ} (d2 − ω²) / [(d3 − ω²)(d2 − ω²) − (d1 − 2Ωω)²]
//! ```
//!
//! Damping: loss factors (kr·(1+iη_r), kθ·(1+iη_θ), the belt terms EA, EI and
//! p·b by (1+iη_belt)) and/or proportional damping (d → (1+iωβ)d,
//! −ω² → −ω² + iωα; the Coriolis term −2Ωω and the centrifugal terms ρAΩ²
//! are not damped by the loss factors).
//!
//! At rest the sum over all n has a closed form ([`RingModel::receptance_closed_form`]);
//! rotating, it is truncated automatically ([`RingModel::receptance_with_harmonics`]).

use std::f64::consts::PI;

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::model::{
    check_known_keys, check_value, require, MobilityModel, Mode, ModelKind, ModelOptions,
    Parameters,
};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// Every ring parameter key (SI units in the name).
pub const RING_KEYS: [&str; 15] = crate::params::RING_KEYS;

/// Keys that must be given; the others default to 0.
pub const RING_REQUIRED: [&str; 7] = [
    RADIUS_M,
    WIDTH_M,
    MASS_PER_LENGTH_KG_M,
    EA_N,
    EI_N_M2,
    KR_N_M2,
    KTHETA_N_M2,
];

/// Upper end of the ring's validity band (waves across the width cut on; paper §4.1), Hz.
pub const RING_VALIDITY_HI_HZ: f64 = 400.0;

/// Orders between two checks of the automatic truncation.
const CHECK_EVERY: usize = 4;

/// Hard cap on the number of harmonics of the automatic truncation.
const MAX_AUTO_HARMONIC: usize = 200_000;

/// The ring's physical parameters, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingParameters {
    /// Mean radius R, m.
    pub radius_m: f64,
    /// Tread width b, m.
    pub width_m: f64,
    /// Mass per unit circumferential length ρA, kg/m.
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
    /// Loss factor of the belt terms (EA, EI, p b).
    pub eta_belt: f64,
    /// Mass-proportional damping α, 1/s.
    pub alpha_per_s: f64,
    /// Stiffness-proportional damping β, s.
    pub beta_s: f64,
    /// Receiver angle θ from the driving point, rad (0: the driving-point mobility;
    /// the paper's position 2 is a transfer mobility). Not a property of the ring: a
    /// fit holds it (never fits it) and the natural frequencies ignore it.
    pub receiver_theta_rad: f64,
}

impl RingParameters {
    fn slot(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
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
            RECEIVER_THETA_RAD => &mut self.receiver_theta_rad,
            _ => return None,
        })
    }

    /// All parameters by JSON key.
    pub fn to_map(&self) -> Parameters {
        let mut c = *self;
        RING_KEYS
            .iter()
            .map(|k| (k.to_string(), *c.slot(k).expect("known key")))
            .collect()
    }

    /// Check one value for its key (finite; positive for geometry, mass and
    /// belt stiffnesses; non-negative for foundation, pressure and damping; any sign
    /// for the rotation speed and the receiver angle).
    pub fn check(key: &str, value: f64) -> Result<()> {
        match key {
            RADIUS_M | WIDTH_M | MASS_PER_LENGTH_KG_M | EA_N | EI_N_M2 => {
                check_value(key, value, true, false)
            }
            ROTATION_RAD_S | RECEIVER_THETA_RAD => check_value(key, value, false, false),
            _ => check_value(key, value, false, true),
        }
    }

    /// The undamped coefficients `(d1, d2, d3)` of order n (docs/ring.md §2, per unit mass, rad²/s²).
    pub fn coefficients(&self, n: i64) -> (f64, f64, f64) {
        let (b1, b2, b3) = self.belt_terms(n);
        let (c1, c2, c3) = self.centrifugal_terms(n);
        let m = self.mass_per_length_kg_m;
        (
            (b1 + c1) / m,
            (b2 + c2 + self.ktheta_n_m2) / m,
            (b3 + c3 + self.kr_n_m2) / m,
        )
    }

    /// Belt (EI, EA, p b) parts of d1, d2, d3 times ρA (N/m²).
    fn belt_terms(&self, n: i64) -> (f64, f64, f64) {
        let nf = n as f64;
        let r = self.radius_m;
        let ei = self.ei_n_m2 / r.powi(4);
        let ea = self.ea_n / (r * r);
        let p = self.pressure_pa * self.width_m / r;
        let n2 = nf * nf;
        (
            nf * n2 * ei + nf * ea + 2.0 * nf * p,
            n2 * ei + n2 * ea + (n2 + 1.0) * p,
            n2 * n2 * ei + ea + (n2 + 1.0) * p,
        )
    }

    /// Centrifugal (ρAΩ²) parts of d1, d2, d3 times ρA (N/m²).
    fn centrifugal_terms(&self, n: i64) -> (f64, f64, f64) {
        let nf = n as f64;
        let w = self.mass_per_length_kg_m * self.rotation_rad_s * self.rotation_rad_s;
        (2.0 * nf * w, nf * nf * w, nf * nf * w)
    }

    /// The loss-factor-damped coefficients `(d1, d2, d3)` of order n, complex, per unit mass.
    pub fn damped_coefficients(&self, n: i64) -> [Complex64; 3] {
        let (b1, b2, b3) = self.belt_terms(n);
        let (c1, c2, c3) = self.centrifugal_terms(n);
        let m = self.mass_per_length_kg_m;
        let gb = Complex64::new(1.0, self.eta_belt);
        let kt = Complex64::new(self.ktheta_n_m2, self.ktheta_n_m2 * self.eta_theta);
        let kr = Complex64::new(self.kr_n_m2, self.kr_n_m2 * self.eta_r);
        [
            (gb * b1 + c1) / m,
            (gb * b2 + c2 + kt) / m,
            (gb * b3 + c3 + kr) / m,
        ]
    }

    /// All real roots ω (rad/s, ascending, negative ones included) of Eq. 10 for order n,
    /// undamped: `ω⁴ − (4Ω² + d2 + d3) ω² + 4 d1 Ω ω + d2 d3 − d1² = 0`.
    pub fn natural_frequencies_rad_s(&self, n: i64) -> Vec<f64> {
        let (d1, d2, d3) = self.coefficients(n);
        let om = self.rotation_rad_s;
        let mut roots = Vec::with_capacity(4);
        if om == 0.0 {
            // ω² = [(d2 + d3) ∓ √((d2 − d3)² + 4 d1²)] / 2
            let s = ((d2 - d3).powi(2) + 4.0 * d1 * d1).sqrt();
            // A rigid-body root (ω² = 0 exactly, e.g. n = 0, 1 with kr = kθ = p = 0)
            // comes out of the subtraction as ±(rounding of d2 + d3): snap it to 0.
            let zero = 8.0 * f64::EPSILON * (d2.abs() + d3.abs());
            for w2 in [0.5 * (d2 + d3 - s), 0.5 * (d2 + d3 + s)] {
                let w2 = if w2.abs() <= zero { 0.0 } else { w2 };
                if w2 >= 0.0 {
                    let w = w2.sqrt();
                    roots.push(w);
                    roots.push(-w);
                }
            }
        } else {
            let c2 = -(4.0 * om * om + d2 + d3);
            let c1 = 4.0 * d1 * om;
            let c0 = d2 * d3 - d1 * d1;
            roots = real_roots_quartic(c2, c1, c0);
        }
        roots.sort_by(f64::total_cmp);
        roots
    }

    /// Modal loss factor of the undamped mode (n, ω > 0), first-order
    /// perturbation of its root: with the real form `D(ω) = [[d3 − ω², −c],
    /// [−c, d2 − ω²]]`, `c = d1 − 2Ωω`, of `u_r = a`, `u_θ = i b` and the mode
    /// v = (a, b), the damping adds `i Q` with `Q = D″ + ωβ D₀ + ωα I` (`D″`
    /// the imaginary part of the damped coefficients, `D₀` the undamped
    /// coefficient matrix), and `ω_c² = ω²(1 + iη)` gives
    /// `η = vᵀQv / (ω (ω vᵀv − 2Ω a b))` — at rest `vᵀD″v/(ω² vᵀv) + α/ω + βω`.
    /// Exactly η when η_r = η_θ = η_belt = η at rest; first order in the loss
    /// factors otherwise (Coriolis included). None at ω = 0.
    pub fn modal_loss_factor(&self, n: i64, omega: f64) -> Option<f64> {
        if !(omega > 0.0) {
            return None;
        }
        let (d1, d2, d3) = self.coefficients(n);
        let c = d1 - 2.0 * self.rotation_rad_s * omega;
        let (x2, x3) = (d2 - omega * omega, d3 - omega * omega);
        // the better-conditioned row, as in `radial_share`
        let (a, b) = if x3 * x3 + c * c >= x2 * x2 + c * c {
            (c, x3)
        } else {
            (x2, c)
        };
        let norm = a * a + b * b;
        let denom = omega * (omega * norm - 2.0 * self.rotation_rad_s * a * b);
        if norm == 0.0 || denom == 0.0 {
            return None;
        }
        let quad = |q1: f64, q2: f64, q3: f64| q3 * a * a - 2.0 * q1 * a * b + q2 * b * b;
        let [e1, e2, e3] = self.damped_coefficients(n).map(|z| z.im);
        let q = quad(e1, e2, e3)
            + omega * self.beta_s * quad(d1, d2, d3)
            + omega * self.alpha_per_s * norm;
        Some(q / denom)
    }

    /// Radial share `|A|²/(|A|²+|B|²)` of the undamped mode (n, ω) (docs/ring.md §2:
    /// `B/A = i (d3 − ω²)/(d1 − 2Ωω)`, taken from the better-conditioned row).
    pub fn radial_share(&self, n: i64, omega: f64) -> f64 {
        let (d1, d2, d3) = self.coefficients(n);
        let c = d1 - 2.0 * self.rotation_rad_s * omega;
        let x3 = d3 - omega * omega;
        let x2 = d2 - omega * omega;
        // Row 1 gives (A, B) ∝ (i c, −x3); row 2 gives (A, B) ∝ (x2, i c).
        let row1 = x3 * x3 + c * c;
        let row2 = x2 * x2 + c * c;
        if row1 == 0.0 && row2 == 0.0 {
            return 0.5;
        }
        if row1 >= row2 {
            c * c / row1
        } else {
            x2 * x2 / row2
        }
    }
}

/// Remainder `Σ_{k>N} T_k` of a sum whose terms behave like `c4/k⁴ + c6/k⁶`, with c4, c6
/// fitted to the last two terms `T_N`, `T_{N−1}`, and `Σ_{k>N} k⁻ˢ ≈ 1/((s−1)(N+½)^{s−1})`.
fn tail_two_terms(n: usize, t_n: Complex64, t_prev: Complex64) -> Complex64 {
    let nf = n as f64;
    let mf = nf - 1.0;
    let a = t_n * nf.powi(4);
    let b = t_prev * mf.powi(4);
    let c6 = (b - a) / (1.0 / (mf * mf) - 1.0 / (nf * nf));
    let c4 = a - c6 / (nf * nf);
    let x = nf + 0.5;
    c4 / (3.0 * x.powi(3)) + c6 / (5.0 * x.powi(5))
}

/// Coefficients `(c_s, c_{s+2})` of `T_k ≈ c_s/k^s + c_{s+2}/k^{s+2}` fitted to the
/// last two terms `T_N`, `T_{N−1}`.
fn fit_two_terms(n: usize, s: i32, t_n: Complex64, t_prev: Complex64) -> (Complex64, Complex64) {
    let nf = n as f64;
    let mf = nf - 1.0;
    let a = t_n * nf.powi(s);
    let b = t_prev * mf.powi(s);
    let c2 = (b - a) / (1.0 / (mf * mf) - 1.0 / (nf * nf));
    (a - c2 / (nf * nf), c2)
}

/// The remainder of the receptance sum off the driving point (receiver at θ ≠ 0).
///
/// The ±k terms of order k split into an even part `E_k = (T_k + T_−k)/2 ≈ a4/k⁴ + a6/k⁶`
/// and an odd part `O_k = (T_k − T_−k)/2 ≈ a5/k⁵ + a7/k⁷` (zero at rest), and the pair
/// with the receiver phase is `2 cos(kθ) E_k + 2i sin(kθ) O_k`. With the coefficients
/// fitted to the last two orders, the remainder is
/// `2 Σ_s a_s C_s + 2i Σ_s a_s S_s`, `C_s = Σ_{k>N} cos(kθ)/k^s`, `S_s = Σ_{k>N} sin(kθ)/k^s`,
/// each the closed form of the lattice sum over k ≥ 1 (Bernoulli polynomials, for
/// 0 ≤ θ ≤ 2π: e.g. `Σ cos(kθ)/k⁴ = π⁴/90 − π²θ²/12 + πθ³/12 − θ⁴/48`) minus the
/// partial sum accumulated along the summation.
#[derive(Debug, Clone, Copy)]
struct PhasedTail {
    /// θ reduced to [0, 2π).
    x: f64,
    /// `Σ_{k≤N} cos(kθ)/k⁴`, `cos(kθ)/k⁶`, `sin(kθ)/k⁵`, `sin(kθ)/k⁷`, compensated
    /// (Kahan–Babuška: sum and running correction).
    partial: [(f64, f64); 4],
    /// Taylor coefficients `g_j` of `1/(1 − e^{iθ} e^t)` (see [`PhasedTail::boole_rest`]).
    g: [Complex64; BOOLE_TERMS + 1],
}

/// Most terms of Boole's series in [`PhasedTail::boole_rest`].
const BOOLE_TERMS: usize = 40;

impl PhasedTail {
    fn new(theta: f64) -> Self {
        let x = theta.rem_euclid(2.0 * PI);
        let z = Complex64::from_polar(1.0, x);
        let one = Complex64::new(1.0, 0.0);
        let q = z / (one - z);
        let mut inv_fact = [1.0f64; BOOLE_TERMS + 1];
        for k in 1..=BOOLE_TERMS {
            inv_fact[k] = inv_fact[k - 1] / k as f64;
        }
        let mut g = [Complex64::new(0.0, 0.0); BOOLE_TERMS + 1];
        g[0] = one / (one - z);
        for j in 1..=BOOLE_TERMS {
            g[j] = q * (1..=j).map(|k| g[j - k] * inv_fact[k]).sum::<Complex64>();
        }
        PhasedTail {
            x,
            partial: [(0.0, 0.0); 4],
            g,
        }
    }

    /// `[Σ_{k≥1} cos(kθ)/k⁴, cos/k⁶, sin/k⁵, sin/k⁷]` in closed form, with the sum of
    /// the magnitudes of each polynomial's terms (its rounding scale). Beyond π the
    /// mirror angle 2π − θ is used (the cosine sums are even, the sine sums odd in it),
    /// so that the polynomials are evaluated where their terms cancel least.
    fn lattice(x: f64) -> ([f64; 4], [f64; 4]) {
        let (x, sign) = if x > PI {
            (2.0 * PI - x, -1.0)
        } else {
            (x, 1.0)
        };
        let (p2, p4, p6) = (PI * PI, PI.powi(4), PI.powi(6));
        let (x2, x3) = (x * x, x * x * x);
        let (x4, x5) = (x2 * x2, x2 * x3);
        let (x6, x7) = (x3 * x3, x3 * x4);
        let terms: [Vec<f64>; 4] = [
            vec![p4 / 90.0, -p2 * x2 / 12.0, PI * x3 / 12.0, -x4 / 48.0],
            vec![
                p6 / 945.0,
                -p4 * x2 / 180.0,
                p2 * x4 / 144.0,
                -PI * x5 / 240.0,
                x6 / 1440.0,
            ],
            vec![p4 * x / 90.0, -p2 * x3 / 36.0, PI * x4 / 48.0, -x5 / 240.0],
            vec![
                p6 * x / 945.0,
                -p4 * x3 / 540.0,
                p2 * x5 / 720.0,
                -PI * x6 / 1440.0,
                x7 / 10080.0,
            ],
        ];
        let mut value = [0.0; 4];
        let mut scale = [0.0; 4];
        for (i, t) in terms.iter().enumerate() {
            value[i] = t.iter().sum::<f64>() * if i >= 2 { sign } else { 1.0 };
            scale[i] = t.iter().map(|v| v.abs()).sum();
        }
        (value, scale)
    }

    /// Add order k to the partial sums.
    fn add(&mut self, k: usize) {
        let kf = k as f64;
        let (s, c) = (kf * self.x).sin_cos();
        let k2 = kf * kf;
        let k4 = k2 * k2;
        for (slot, v) in
            self.partial
                .iter_mut()
                .zip([c / k4, c / (k4 * k2), s / (k4 * kf), s / (k4 * k2 * kf)])
        {
            let t = slot.0 + v;
            slot.1 += if slot.0.abs() >= v.abs() {
                (slot.0 - t) + v
            } else {
                (v - t) + slot.0
            };
            slot.0 = t;
        }
    }

    /// `Σ_{k>N} e^{ikθ}/k^s` from its operator form (Boole summation):
    /// `Σ_{k≥0} z^{M+k} f(M+k) = z^M (1 − z e^D)⁻¹ f(M) = z^M Σ_j g_j f^{(j)}(M)`,
    /// z = e^{iθ}, M = N + 1, f(k) = k^{−s}, `f^{(j)}(M) = (−1)^j (s)_j M^{−s−j}`, and
    /// `g_j` the Taylor coefficients of `1/(1 − z e^t)`: `g_0 = 1/(1 − z)`,
    /// `g_j = z/(1 − z) Σ_{m=1..j} g_{j−m}/m!`. The series is asymptotic: with φ the
    /// distance of θ from 0 mod 2π (the radius of the Taylor series) its terms fall by
    /// about `(s + j)/(M φ)` down to the smallest, ~`e^{−Mφ}` relative, where it is cut
    /// (returned as the error estimate, with the rounding). Every term is relative to
    /// the remainder itself, so it keeps full precision where `closed form − partial sum`
    /// cancels (far from the driving point the remainder is many orders of magnitude below
    /// the terms' scale).
    fn boole_rest(&self, n: usize, s: i32) -> (Complex64, f64) {
        let g = &self.g;
        let m = (n + 1) as f64;
        let mut deriv = m.powi(-s);
        let mut sum = g[0] * deriv;
        let mut last = sum.norm();
        let mut error = last;
        for (j, gj) in g.iter().enumerate().skip(1) {
            deriv *= -(s as f64 + j as f64 - 1.0) / m;
            let term = gj * deriv;
            error = term.norm();
            // asymptotic: stop at the smallest term (its size is the error)
            if error >= last || error <= 1e-17 * sum.norm() {
                break;
            }
            last = error;
            sum += term;
        }
        (
            Complex64::from_polar(1.0, (m * self.x).rem_euclid(2.0 * PI)) * sum,
            error.min(last) + 4.0 * f64::EPSILON * sum.norm(),
        )
    }

    /// The remainder after order N from the even and odd parts of orders N and N − 1.
    fn tail(
        &self,
        n: usize,
        (even, even_prev): (Complex64, Complex64),
        (odd, odd_prev): (Complex64, Complex64),
    ) -> Complex64 {
        let phi = self.x.min(2.0 * PI - self.x);
        let (all, all_scale) = Self::lattice(self.x);
        let rest: Vec<f64> = [(4, false), (6, false), (5, true), (7, true)]
            .iter()
            .enumerate()
            .map(|(i, &(s, odd))| {
                // Boole's series where (4×) its cut-off error is below the rounding error
                // of closed form − partial sum (near the driving point the remainder
                // is not far below the terms' scale and the difference is accurate)
                let (sum, comp) = self.partial[i];
                let difference = all[i] - sum - comp;
                let rounding = 8.0 * f64::EPSILON * (all_scale[i] + sum.abs());
                let (boole, cut) = if (n + 1) as f64 * phi >= 4.0 {
                    self.boole_rest(n, s)
                } else {
                    (Complex64::new(0.0, 0.0), f64::INFINITY)
                };
                match (4.0 * cut < rounding, odd) {
                    (true, true) => boole.im,
                    (true, false) => boole.re,
                    (false, _) => difference,
                }
            })
            .collect();
        let (a4, a6) = fit_two_terms(n, 4, even, even_prev);
        let (a5, a7) = fit_two_terms(n, 5, odd, odd_prev);
        let i = Complex64::new(0.0, 1.0);
        (a4 * rest[0] + a6 * rest[1]) * 2.0 + i * (a5 * rest[2] + a7 * rest[3]) * 2.0
    }
}

/// `Σ_{n∈ℤ} e^{inθ}/(n² − z) = −π cos((π − θ)s)/(s sin(πs))`, s = √z taken with Im s ≥ 0
/// (the sum is even in s) and written with decaying exponentials only:
/// `−(π/s) · i (e^{i(2π−θ)s} + e^{iθs}) / (e^{2iπs} − 1)`, 0 ≤ θ < 2π.
pub(crate) fn lattice_sum(z: Complex64, theta: f64) -> Complex64 {
    let mut s = z.sqrt();
    if s.im < 0.0 {
        s = -s;
    }
    let i = Complex64::new(0.0, 1.0);
    let num = (i * (2.0 * PI - theta) * s).exp() + (i * theta * s).exp();
    let den = (i * 2.0 * PI * s).exp() - 1.0;
    -(PI / s) * i * num / den
}

/// The three roots of `c3 m³ + c2 m² + c1 m + c0` (complex coefficients): Cardano on the
/// depressed cubic, then Newton polishing.
pub(crate) fn cubic_roots(
    c3: Complex64,
    c2: Complex64,
    c1: Complex64,
    c0: Complex64,
) -> [Complex64; 3] {
    let a = c2 / c3;
    let b = c1 / c3;
    let c = c0 / c3;
    let p = b - a * a / 3.0;
    let q = 2.0 * a * a * a / 27.0 - a * b / 3.0 + c;
    let d = (q * q / 4.0 + p * p * p / 27.0).sqrt();
    let u1 = -q / 2.0 + d;
    let u2 = -q / 2.0 - d;
    let u3 = if u1.norm() >= u2.norm() { u1 } else { u2 };
    let u = if u3.norm() == 0.0 {
        Complex64::new(0.0, 0.0)
    } else {
        Complex64::from_polar(u3.norm().cbrt(), u3.arg() / 3.0)
    };
    let rot = Complex64::from_polar(1.0, 2.0 * PI / 3.0);
    let mut roots = [Complex64::new(0.0, 0.0); 3];
    let mut uk = u;
    for r in roots.iter_mut() {
        let t = if uk.norm() == 0.0 {
            Complex64::new(0.0, 0.0)
        } else {
            uk - p / (3.0 * uk)
        };
        *r = t - a / 3.0;
        uk *= rot;
    }
    for r in roots.iter_mut() {
        for _ in 0..3 {
            let f = ((*r + a) * *r + b) * *r + c;
            let df = (3.0 * *r + 2.0 * a) * *r + b;
            if df.norm() == 0.0 {
                break;
            }
            let step = f / df;
            *r -= step;
            if step.norm() <= 1e-16 * r.norm() {
                break;
            }
        }
    }
    roots
}

/// Real roots of the monic quartic `x⁴ + c2 x² + c1 x + c0`: the critical points
/// (roots of the depressed cubic derivative) split the line into monotone pieces,
/// each sign change is bisected to machine precision.
fn real_roots_quartic(c2: f64, c1: f64, c0: f64) -> Vec<f64> {
    let p = |x: f64| ((x * x + c2) * x + c1) * x + c0;
    // p'(x) = 4x³ + 2 c2 x + c1 = 0  ⇔  x³ + (c2/2) x + c1/4 = 0.
    let mut crit = depressed_cubic_roots(0.5 * c2, 0.25 * c1);
    crit.sort_by(f64::total_cmp);
    let bound = 1.0 + c2.abs().max(c1.abs()).max(c0.abs());
    let mut knots = vec![-bound];
    knots.extend(crit.iter().copied().filter(|x| x.abs() < bound));
    knots.push(bound);
    let mut roots = Vec::new();
    for w in knots.windows(2) {
        let (mut a, mut b) = (w[0], w[1]);
        let (mut pa, pb) = (p(a), p(b));
        if pa == 0.0 {
            if roots.last().is_none_or(|r: &f64| *r != a) {
                roots.push(a);
            }
            continue;
        }
        if pb == 0.0 {
            roots.push(b);
            continue;
        }
        if pa.signum() == pb.signum() {
            continue;
        }
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            let pm = p(m);
            if pm == 0.0 {
                a = m;
                b = m;
                break;
            }
            if pm.signum() == pa.signum() {
                a = m;
                pa = pm;
            } else {
                b = m;
            }
        }
        roots.push(0.5 * (a + b));
    }
    roots
}

/// Real roots of `x³ + p x + q = 0` (trigonometric form for three roots, Cardano for one).
fn depressed_cubic_roots(p: f64, q: f64) -> Vec<f64> {
    if p == 0.0 {
        return vec![(-q).cbrt()];
    }
    let disc = -(4.0 * p * p * p + 27.0 * q * q);
    if disc > 0.0 {
        let m = 2.0 * (-p / 3.0).sqrt();
        let arg = (3.0 * q / (p * m)).clamp(-1.0, 1.0);
        let t = arg.acos() / 3.0;
        (0..3)
            .map(|k| m * (t - 2.0 * PI * k as f64 / 3.0).cos())
            .collect()
    } else {
        let s = (q * q / 4.0 + p * p * p / 27.0).max(0.0).sqrt();
        vec![(-q / 2.0 + s).cbrt() + (-q / 2.0 - s).cbrt()]
    }
}

/// The ring model with its solver settings (the receiver angle is
/// `params.receiver_theta_rad`).
#[derive(Debug, Clone)]
pub struct RingModel {
    /// Physical parameters and the receiver angle.
    pub params: RingParameters,
    /// Truncation settings (`max_harmonic`: fixed N, else automatic to `tolerance`).
    pub options: ModelOptions,
}

/// Per-harmonic data of one order n, precomputed once per mobility call.
#[derive(Clone, Copy)]
struct Harmonic {
    d: [Complex64; 3],
    /// Same for −n (differs from n only in the sign of d1).
    dm1: Complex64,
    /// Undamped lower-branch ω² at Ω = 0 (for the automatic truncation's start).
    lower_w2: f64,
}

impl RingModel {
    /// Build from parameters by JSON key: unknown keys are errors; `radius_m`, `width_m`,
    /// `mass_per_length_kg_m`, `ea_n`, `ei_n_m2`, `kr_n_m2`, `ktheta_n_m2` are required,
    /// the others default to 0.
    pub fn from_parameters(parameters: &Parameters, options: &ModelOptions) -> Result<Self> {
        check_known_keys(parameters, ModelKind::Ring)?;
        for k in RING_REQUIRED {
            require(parameters, ModelKind::Ring, k)?;
        }
        let mut params = RingParameters {
            radius_m: 0.0,
            width_m: 0.0,
            mass_per_length_kg_m: 0.0,
            ea_n: 0.0,
            ei_n_m2: 0.0,
            pressure_pa: 0.0,
            rotation_rad_s: 0.0,
            kr_n_m2: 0.0,
            ktheta_n_m2: 0.0,
            eta_r: 0.0,
            eta_theta: 0.0,
            eta_belt: 0.0,
            alpha_per_s: 0.0,
            beta_s: 0.0,
            receiver_theta_rad: 0.0,
        };
        for (k, v) in parameters {
            RingParameters::check(k, *v)?;
            *params.slot(k).expect("checked key") = *v;
        }
        check_options(options)?;
        Ok(RingModel {
            params,
            options: options.clone(),
        })
    }

    /// Ring parameters from a tyre description (docs/ring.md §2). Keys of the `[ring]` section are
    /// used as given; missing ones are derived: `R = rim_radius + sidewall_height − h/2`,
    /// `A = b h`, `I = b h³/12`, `ρA = density·A`, `EA = E A`, `EI = E I` (h the tread
    /// thickness, b the section width, E `young_pa`), `width_m = b`, `pressure_pa` from
    /// `[rig]`, and `receiver_theta_rad` from `[rig]` when given there (a transfer
    /// measurement; absent: the driving point). kr, kθ are left out when not given (they
    /// are what a fit identifies).
    /// Returns the parameters and notes saying what was derived.
    pub fn from_tyre(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
        let mut p = tyre.section_numbers("ring")?;
        check_known_keys(&p, ModelKind::Ring).map_err(|e| tyre.locate("ring", e))?;
        for (k, v) in &p {
            RingParameters::check(k, *v).map_err(|e| tyre.locate("ring", e))?;
        }
        let geo = tyre.section_numbers("geometry")?;
        let mat = tyre.section_numbers("material")?;
        let rig = tyre.section_numbers("rig")?;
        let mut notes = Vec::new();
        let where_ = tyre.label();
        let need = |sec: &Parameters, s: &str, k: &str, what: &str| -> Result<f64> {
            sec.get(k).copied().ok_or_else(|| Error::NotInTyre {
                model: ModelKind::Ring,
                key: what.into(),
                why: format!("{where_}: not in [ring] and cannot be derived: [{s}] {k} is missing"),
            })
        };
        if !p.contains_key(WIDTH_M) {
            let b = need(&geo, "geometry", SECTION_WIDTH_M, WIDTH_M)?;
            p.insert(WIDTH_M.into(), b);
            notes.push(format!("width_m = {b} m from [geometry] section_width_m"));
        }
        if !p.contains_key(RADIUS_M) {
            let rim = need(&geo, "geometry", RIM_RADIUS_M, RADIUS_M)?;
            let side = need(&geo, "geometry", SIDEWALL_HEIGHT_M, RADIUS_M)?;
            let h = need(&geo, "geometry", TREAD_THICKNESS_M, RADIUS_M)?;
            let r = rim + side - 0.5 * h;
            p.insert(RADIUS_M.into(), r);
            notes.push(format!(
                "radius_m = {r:.6} m = rim radius + sidewall height − h/2 ([geometry])"
            ));
        }
        let b = require(&p, ModelKind::Ring, WIDTH_M)?;
        let area = |what: &str| -> Result<(f64, f64)> {
            let h = need(&geo, "geometry", TREAD_THICKNESS_M, what)?;
            let bg = geo.get(SECTION_WIDTH_M).copied().unwrap_or(b);
            Ok((bg * h, bg * h.powi(3) / 12.0))
        };
        if !p.contains_key(MASS_PER_LENGTH_KG_M) {
            let rho = need(&mat, "material", DENSITY_KG_M3, MASS_PER_LENGTH_KG_M)?;
            let (a, _) = area(MASS_PER_LENGTH_KG_M)?;
            p.insert(MASS_PER_LENGTH_KG_M.into(), rho * a);
            notes.push(format!(
                "mass_per_length_kg_m = {:.6} kg/m = density · b h",
                rho * a
            ));
        }
        if !p.contains_key(EA_N) {
            let e = need(&mat, "material", YOUNG_PA, EA_N)?;
            let (a, _) = area(EA_N)?;
            p.insert(EA_N.into(), e * a);
            notes.push(format!("ea_n = {:.6e} N = E · b h", e * a));
        }
        if !p.contains_key(EI_N_M2) {
            let e = need(&mat, "material", YOUNG_PA, EI_N_M2)?;
            let (_, i) = area(EI_N_M2)?;
            p.insert(EI_N_M2.into(), e * i);
            notes.push(format!("ei_n_m2 = {:.6e} N m² = E · b h³/12", e * i));
        }
        if !p.contains_key(PRESSURE_PA) {
            match rig.get(PRESSURE_PA) {
                Some(v) => {
                    RingParameters::check(PRESSURE_PA, *v)?;
                    p.insert(PRESSURE_PA.into(), *v);
                    notes.push(format!("pressure_pa = {v} Pa from [rig]"));
                }
                None => {
                    p.insert(PRESSURE_PA.into(), 0.0);
                    notes.push("pressure_pa not given: 0 Pa assumed".into());
                }
            }
        }
        if !p.contains_key(RECEIVER_THETA_RAD) {
            if let Some(theta) = rig.get(RECEIVER_THETA_RAD) {
                RingParameters::check(RECEIVER_THETA_RAD, *theta)
                    .map_err(|e| tyre.locate("rig", e))?;
                p.insert(RECEIVER_THETA_RAD.into(), *theta);
                notes.push(format!(
                    "receiver_theta_rad = {theta} rad from [rig]: the transfer mobility to a receiver {theta} rad from the drive"
                ));
            }
        }
        for (k, v) in &p {
            RingParameters::check(k, *v)?;
        }
        Ok((p, notes))
    }

    /// The same model with another receiver angle θ (rad from the driving point,
    /// the `receiver_theta_rad` parameter).
    pub fn with_receiver_angle(mut self, theta_rad: f64) -> Self {
        self.params.receiver_theta_rad = theta_rad;
        self
    }

    /// Mass of the whole ring `2π R ρA`, kg.
    pub fn ring_mass_kg(&self) -> f64 {
        2.0 * PI * self.params.radius_m * self.params.mass_per_length_kg_m
    }

    /// Receptance `H(θ, ω)` in m/N at each frequency (docs/ring.md §2 sum), with the number
    /// of harmonics N used at each frequency (|n| ≤ N).
    ///
    /// With `options.max_harmonic = Some(N)` the sum is the exact truncated sum over
    /// |n| ≤ N. Otherwise the truncation is automatic: harmonics are added past the
    /// last resonant order (n ≥ 8 and lower-branch ω_n > 2ω) and, at the driving point,
    /// the remainder is estimated from the asymptotic decay of the terms,
    /// `T_n ≈ c4/n⁴ + c6/n⁶` (c4, c6 from the last two terms,
    /// `Σ_{k>N} k⁻ˢ ≈ 1/((s−1)(N+½)^{s−1})`) and added; the sum stops when N times the
    /// change of that estimate from one order to the next is below `tolerance · |H|`
    /// (measured: the error is then 5–10× below the tolerance, N ≈ 120–260 for 1e-6–1e-8
    /// on the paper's tyre).
    ///
    /// Off the driving point (θ ≠ 0) the pair of orders ±n is
    /// `2 cos(nθ) E_n + 2i sin(nθ) O_n` (E, O the even and odd parts of the ±n terms;
    /// O ≠ 0 only when rotating), and the terms oscillate: a bound on |T_N| alone stops
    /// wherever cos(nθ) ≈ 0 (it did: 1.6e-2 off at θ = π/6 for a 1e-6 tolerance), and the
    /// remainder after N decays like the driving point's near θ = 0 but is many orders of
    /// magnitude below the terms' scale far from it. So the remainder of the fitted
    /// asymptotic terms `E ≈ a4/n⁴ + a6/n⁶`, `O ≈ a5/n⁵ + a7/n⁷` is added with the lattice
    /// sums `Σ_{k>N} e^{ikθ}/k^s` (`PhasedTail`: closed form minus a compensated
    /// partial sum near the driving point, Boole's asymptotic series far from it, each
    /// where it is the more accurate), the estimate is formed at every order, and the
    /// sum stops when twice the largest change over the last four orders times
    /// `min(N, 1/|e^{iθ} − 1|)` is below `tolerance · |H|`. Measured against a
    /// 100 000-harmonic sum (θ from 1e-6 to 2π − 0.013, Ω = 0 and 60 rad/s, 50–1000 Hz):
    /// at most 0.6× the tolerance for 1e-6 and 1.2× for 1e-8 with N = 28–380, fewer
    /// harmonics than at θ = 0; at 1e-10 the error stalls near the sum's rounding floor
    /// (up to 2e-9 close to the driving point at 1 kHz).
    pub fn receptance_with_harmonics(&self, frequency_hz: &[f64]) -> (Vec<Complex64>, Vec<usize>) {
        let mut table = self.harmonic_table(64);
        let mut out = Vec::with_capacity(frequency_hz.len());
        let mut used = Vec::with_capacity(frequency_hz.len());
        for &f in frequency_hz {
            let (h, n) = self.receptance_one(2.0 * PI * f, &mut table);
            out.push(h);
            used.push(n);
        }
        (out, used)
    }

    /// Receptance `H = u/F` (m/N) at each frequency. Without a fixed `max_harmonic`:
    /// at rest the exact closed form over all harmonics ([`Self::receptance_closed_form`]),
    /// rotating the Kummer-accelerated sum ([`Self::receptance_rotating`]).
    /// `max_harmonic = Some(N)` uses the plain harmonic sum
    /// ([`Self::receptance_with_harmonics`]).
    pub fn receptance(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        if self.uses_closed_form() {
            if let Some(h) = self.receptance_closed_form(frequency_hz) {
                return h;
            }
        }
        if self.options.max_harmonic.is_none() && self.params.rotation_rad_s != 0.0 {
            return self.receptance_rotating(frequency_hz).0;
        }
        self.receptance_with_harmonics(frequency_hz).0
    }

    /// True when [`Self::receptance`] uses the closed form.
    pub fn uses_closed_form(&self) -> bool {
        self.options.max_harmonic.is_none() && self.params.rotation_rad_s == 0.0
    }

    /// The sum over every integer n in closed form, for a ring at rest (Ω = 0); None
    /// when rotating. With m = n², every coefficient is a polynomial in m
    /// (d1² = m (E m + H)², d2 = A m + B, d3 = E m² + F m + G, damping included), so
    /// each term is a rational function `T(m) = (d2 − ω²)/Q(m)` with Q cubic. Its partial
    /// fractions `Σ_k r_k/(m − m_k)` (roots m_k of Q, residues `r_k = P(m_k)/Q′(m_k)`) and
    /// `Σ_{n∈ℤ} e^{inθ}/(n² − z) = −π cos((π − θ)√z) / (√z sin(π√z))` (0 ≤ θ < 2π) give
    /// `H = 1/(2πRρA) Σ_k r_k S(m_k, θ)` with no truncation at all.
    pub fn receptance_closed_form(&self, frequency_hz: &[f64]) -> Option<Vec<Complex64>> {
        let p = &self.params;
        if p.rotation_rad_s != 0.0 {
            return None;
        }
        let theta = self.params.receiver_theta_rad.rem_euclid(2.0 * PI);
        let scale = 1.0 / (2.0 * PI * p.radius_m * p.mass_per_length_kg_m);
        let out: Vec<Complex64> = frequency_hz
            .iter()
            .map(|&f| self.closed_form_sum(2.0 * PI * f, theta) * scale)
            .collect();
        if out.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
            Some(out)
        } else {
            None
        }
    }

    /// `Σ_{n∈ℤ} e^{inθ} T⁰_n(ω)` in closed form, where T⁰ is the per-harmonic term
    /// without the Coriolis coupling −2Ωω (centrifugal terms kept): the whole sum at
    /// rest, the Kummer reference of the rotating sum.
    fn closed_form_sum(&self, om: f64, theta: f64) -> Complex64 {
        let p = &self.params;
        let rho_a = p.mass_per_length_kg_m;
        let r = p.radius_m;
        let ei = p.ei_n_m2 / r.powi(4) / rho_a;
        let ea = p.ea_n / (r * r) / rho_a;
        let pp = p.pressure_pa * p.width_m / r / rho_a;
        let o2 = p.rotation_rad_s * p.rotation_rad_s;
        let gb = Complex64::new(1.0, p.eta_belt);
        let kt = Complex64::new(p.ktheta_n_m2, p.ktheta_n_m2 * p.eta_theta) / rho_a;
        let kr = Complex64::new(p.kr_n_m2, p.kr_n_m2 * p.eta_r) / rho_a;
        let g = Complex64::new(1.0, om * p.beta_s);
        let w = Complex64::new(om * om, -om * p.alpha_per_s);
        // d1 = n (E1 m + H), d2 = A2 m + B2, d3 = E3 m² + F3 m + G3 (m = n², −ω² included)
        let e1 = g * gb * ei;
        let h = g * (gb * (ea + 2.0 * pp) + 2.0 * o2);
        let a2 = g * (gb * (ei + ea + pp) + o2);
        let b2 = g * (gb * pp + kt) - w;
        let e3 = g * gb * ei;
        let f3 = g * (gb * pp + o2);
        let g3 = g * (gb * (ea + pp) + kr) - w;
        let q3 = e3 * a2 - e1 * e1;
        let q2 = e3 * b2 + f3 * a2 - 2.0 * e1 * h;
        let q1 = f3 * b2 + g3 * a2 - h * h;
        let q0 = g3 * b2;
        let mut sum = Complex64::new(0.0, 0.0);
        for m in cubic_roots(q3, q2, q1, q0) {
            let dq = (3.0 * q3 * m + 2.0 * q2) * m + q1;
            let res = (a2 * m + b2) / dq;
            sum += res * lattice_sum(m, theta);
        }
        sum
    }

    /// Rotating ring: the sum accelerated by Kummer's transformation,
    /// `H = Σ T⁰_n (closed form) + Σ_n (T_n − T⁰_n)`, with T⁰ the term without the
    /// Coriolis coupling. The differences decay like n⁻⁸ (pairs ±n), so the second sum
    /// stops past the last resonant order once `|ΔT_N| N/3 ≤ tolerance · |H|` (off the
    /// driving point the odd part decays like n⁻⁷ only; the bound is conservative).
    /// Returns H (m/N) and the N used per frequency.
    pub fn receptance_rotating(&self, frequency_hz: &[f64]) -> (Vec<Complex64>, Vec<usize>) {
        let p = &self.params;
        let scale = 1.0 / (2.0 * PI * p.radius_m * p.mass_per_length_kg_m);
        let theta = self.params.receiver_theta_rad;
        let tol = self.options.tolerance;
        let mut table = self.harmonic_table(64);
        let mut out = Vec::with_capacity(frequency_hz.len());
        let mut used = Vec::with_capacity(frequency_hz.len());
        for &f in frequency_hz {
            let om = 2.0 * PI * f;
            let base = self.closed_form_sum(om, theta.rem_euclid(2.0 * PI));
            let g = Complex64::new(1.0, om * p.beta_s);
            let w = Complex64::new(om * om, -om * p.alpha_per_s);
            let cor = 2.0 * p.rotation_rad_s * om;
            let term = |d1: Complex64, d2: Complex64, d3: Complex64, k: f64| -> Complex64 {
                let x2 = g * d2 - w;
                let x3 = g * d3 - w;
                let c = g * d1 - k;
                x2 / (x3 * x2 - c * c)
            };
            let h0 = table[0];
            let mut diff =
                term(h0.d[0], h0.d[1], h0.d[2], cor) - term(h0.d[0], h0.d[1], h0.d[2], 0.0);
            let mut n = 1usize;
            loop {
                if n >= table.len() {
                    let next = table.len();
                    table.extend((next..2 * next).map(|k| self.harmonic(k)));
                }
                let h = table[n];
                let t0 = term(h.d[0], h.d[1], h.d[2], 0.0);
                let tp = term(h.d[0], h.d[1], h.d[2], cor) - t0;
                let tm = term(h.dm1, h.d[1], h.d[2], cor) - t0;
                let e = Complex64::from_polar(1.0, n as f64 * theta);
                let dt = e * tp + e.conj() * tm;
                diff += dt;
                let past = n >= 8 && h.lower_w2 > 4.0 * om * om;
                // envelope of the pair (off the driving point e^{±inθ} can make dt vanish)
                let size = if theta == 0.0 {
                    dt.norm()
                } else {
                    tp.norm() + tm.norm()
                };
                if (past && size * n as f64 / 3.0 <= tol * (base + diff).norm())
                    || n >= MAX_AUTO_HARMONIC
                {
                    break;
                }
                n += 1;
            }
            out.push((base + diff) * scale);
            used.push(n);
        }
        (out, used)
    }

    fn harmonic(&self, n: usize) -> Harmonic {
        let d = self.params.damped_coefficients(n as i64);
        let dm1 = self.params.damped_coefficients(-(n as i64))[0];
        let (d1, d2, d3) = self.params.coefficients(n as i64);
        let s = ((d2 - d3).powi(2) + 4.0 * d1 * d1).sqrt();
        Harmonic {
            d,
            dm1,
            lower_w2: 0.5 * (d2 + d3 - s),
        }
    }

    fn harmonic_table(&self, n: usize) -> Vec<Harmonic> {
        let n = match self.options.max_harmonic {
            Some(m) => m,
            None => n,
        };
        (0..=n).map(|k| self.harmonic(k)).collect()
    }

    /// One frequency: returns `H` and the N used.
    fn receptance_one(&self, omega: f64, table: &mut Vec<Harmonic>) -> (Complex64, usize) {
        let p = &self.params;
        let scale = 1.0 / (2.0 * PI * p.radius_m * p.mass_per_length_kg_m);
        let g = Complex64::new(1.0, omega * p.beta_s);
        let w = Complex64::new(omega * omega, -omega * p.alpha_per_s);
        let cor = 2.0 * p.rotation_rad_s * omega;
        let rotating = p.rotation_rad_s != 0.0;
        let theta = self.params.receiver_theta_rad;
        let driving = theta == 0.0;
        let proportional = p.beta_s != 0.0;
        let term = |d1: Complex64, d2: Complex64, d3: Complex64| -> Complex64 {
            let (d1, d2, d3) = if proportional {
                (g * d1, g * d2, g * d3)
            } else {
                (d1, d2, d3)
            };
            let x2 = d2 - w;
            let x3 = d3 - w;
            let c = d1 - cor;
            x2 / (x3 * x2 - c * c)
        };
        // The terms of orders +n and −n (n ≥ 1).
        let halves = |h: &Harmonic| -> (Complex64, Complex64) {
            let tp = term(h.d[0], h.d[1], h.d[2]);
            let tm = if rotating {
                term(h.dm1, h.d[1], h.d[2])
            } else {
                tp
            };
            (tp, tm)
        };
        // Sum of the ±n pair at order n ≥ 1 (with the receiver phase).
        let with_phase = |(tp, tm): (Complex64, Complex64), n: usize| -> Complex64 {
            if driving {
                tp + tm
            } else {
                let e = Complex64::from_polar(1.0, n as f64 * theta);
                e * tp + e.conj() * tm
            }
        };
        let pair = |h: &Harmonic, n: usize| with_phase(halves(h), n);
        let h0 = &table[0];
        let mut sum = term(h0.d[0], h0.d[1], h0.d[2]);
        if let Some(nmax) = self.options.max_harmonic {
            for (n, h) in table.iter().enumerate().take(nmax + 1).skip(1) {
                sum += pair(h, n);
            }
            return (sum * scale, nmax);
        }
        let tol = self.options.tolerance;
        let w2 = omega * omega;
        let mut n = 1usize;
        let mut prev_tail = Complex64::new(0.0, 0.0);
        let mut prev_t = Complex64::new(0.0, 0.0);
        let mut since_check = Complex64::new(0.0, 0.0);
        let mut phased = PhasedTail::new(theta);
        let (mut prev_even, mut prev_odd) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        let mut prev_estimate = Complex64::new(0.0, 0.0);
        // (orders in the window, largest change in it)
        let mut window = (0usize, 0.0f64);
        loop {
            if n >= table.len() {
                let next = table.len();
                let extra = next.max(64);
                table.extend((next..next + extra).map(|k| self.harmonic(k)));
            }
            let h = table[n];
            let (tp, tm) = halves(&h);
            let t = with_phase((tp, tm), n);
            sum += t;
            let past_resonances = n >= 8 && h.lower_w2 > 4.0 * w2;
            if driving {
                // the remainder estimate is checked every CHECK_EVERY orders: its change
                // over that span, per order, times N bounds the error (see the docs)
                if past_resonances && n.is_multiple_of(CHECK_EVERY) {
                    let tail = tail_two_terms(n, t, prev_t);
                    let change = (prev_tail - (since_check + t) - tail).norm() / CHECK_EVERY as f64;
                    prev_tail = tail;
                    since_check = Complex64::new(0.0, 0.0);
                    if change * n as f64 <= tol * (sum + tail).norm() {
                        return ((sum + tail) * scale, n);
                    }
                } else {
                    since_check += t;
                }
                prev_t = t;
            } else {
                // Off the driving point the remainder estimate (`PhasedTail`) is formed
                // at every order. If the asymptotic fit misses the terms by δ_k (smooth in
                // k), the estimate S_N + R_N changes from order to order by ~δ_N and is
                // itself off by `Σ_{k>N} e^{ikθ} δ_k` ≲ δ_N·min(N, 1/|e^{iθ} − 1|) (a
                // smooth sum near the driving point, an oscillating one far from it). So
                // the largest change over the last CHECK_EVERY orders times that factor
                // bounds the error (single steps: a longer stride is blind when it spans
                // whole periods of e^{ikθ}).
                phased.add(n);
                let (even, odd) = ((tp + tm) * 0.5, (tp - tm) * 0.5);
                if past_resonances {
                    let estimate = sum + phased.tail(n, (even, prev_even), (odd, prev_odd));
                    let change = (estimate - prev_estimate).norm();
                    prev_estimate = estimate;
                    window = if window.0 == 0 {
                        (1, 0.0)
                    } else {
                        (window.0 + 1, window.1.max(change))
                    };
                    let nf = n as f64;
                    let gap = (Complex64::from_polar(1.0, theta) - 1.0).norm();
                    let bound = 2.0 * window.1 * nf.min(1.0 / gap);
                    if window.0 > CHECK_EVERY && bound <= tol * estimate.norm() {
                        return (estimate * scale, n);
                    }
                    if window.0 > CHECK_EVERY {
                        // slide: keep only the last CHECK_EVERY changes' maximum (restart)
                        window = (1, change);
                    }
                }
                (prev_even, prev_odd) = (even, odd);
            }
            if n >= MAX_AUTO_HARMONIC {
                return (sum * scale, n);
            }
            n += 1;
        }
    }

    /// Receptance by modal superposition (paper Eq. 7) for proportional damping at Ω = 0,
    /// over |n| ≤ N: per harmonic, the Hermitian stiffness `[[d3, i d1], [−i d1, d2]]`
    /// has modes ω_j² with radial shares s_j, and
    /// `H = 1/(2πRρA) Σ_n Σ_j s_j / ((1 + iωβ)(1 + iη) ω_j² − ω² + iωα)`.
    /// Needs Ω = 0 and equal loss factors η_r = η_θ = η_belt = η (uniform structural
    /// damping, which is proportional too).
    pub fn receptance_modal(&self, frequency_hz: &[f64], nmax: usize) -> Result<Vec<Complex64>> {
        let p = &self.params;
        if p.rotation_rad_s != 0.0 {
            return Err(Error::parameter(
                ROTATION_RAD_S,
                "the modal form is for a ring at rest (Ω = 0)",
            ));
        }
        if p.eta_r != p.eta_belt || p.eta_theta != p.eta_belt {
            return Err(Error::parameter(
                ETA_R,
                "the modal form needs equal loss factors (proportional damping)",
            ));
        }
        let eta = p.eta_belt;
        let mut modes: Vec<(f64, f64, f64)> = Vec::new(); // (ω², share, multiplicity)
        for n in 0..=nmax {
            let mult = if n == 0 { 1.0 } else { 2.0 };
            let (d1, d2, d3) = p.coefficients(n as i64);
            let s = ((d2 - d3).powi(2) + 4.0 * d1 * d1).sqrt();
            for w2 in [0.5 * (d2 + d3 - s), 0.5 * (d2 + d3 + s)] {
                let share = p.radial_share(n as i64, w2.max(0.0).sqrt());
                // radial_share uses ω; for a negative ω² (unstable) use the row formula directly.
                let share = if w2 < 0.0 {
                    let x3 = d3 - w2;
                    d1 * d1 / (x3 * x3 + d1 * d1)
                } else {
                    share
                };
                modes.push((w2, share, mult));
            }
        }
        let scale = 1.0 / (2.0 * PI * p.radius_m * p.mass_per_length_kg_m);
        Ok(frequency_hz
            .iter()
            .map(|&f| {
                let om = 2.0 * PI * f;
                let g = Complex64::new(1.0, om * p.beta_s) * Complex64::new(1.0, eta);
                let w = Complex64::new(om * om, -om * p.alpha_per_s);
                let mut s = Complex64::new(0.0, 0.0);
                for &(w2, share, mult) in &modes {
                    s += mult * share / (g * w2 - w);
                }
                s * scale
            })
            .collect())
    }

    /// Natural frequencies with branch and radial share for order n (the
    /// non-negative roots of Eq. 10, ascending; a rigid-body root ω = 0, a
    /// double root ±0, is listed once). Branch: `lower`/`upper` for n ≠ 0; at
    /// n = 0 `breathing` (radial share > ½) or `rotation`.
    pub fn modes_of_order(&self, n: i64) -> Vec<Mode> {
        let mut roots: Vec<f64> = self
            .params
            .natural_frequencies_rad_s(n)
            .into_iter()
            .filter(|w| *w >= 0.0)
            .map(f64::abs)
            .collect();
        roots.sort_by(f64::total_cmp);
        roots.dedup_by(|a, b| *a == 0.0 && *b == 0.0);
        let count = roots.len();
        roots
            .iter()
            .enumerate()
            .map(|(i, &w)| {
                let share = self.params.radial_share(n, w);
                let branch = if n == 0 {
                    if share > 0.5 {
                        "breathing".to_string()
                    } else {
                        "rotation".to_string()
                    }
                } else if count == 2 {
                    if i == 0 { "lower" } else { "upper" }.to_string()
                } else {
                    format!("root {}", i + 1)
                };
                Mode {
                    order: n,
                    lateral_order: None,
                    branch: Some(branch),
                    frequency_hz: w / (2.0 * PI),
                    radial_share: Some(share),
                    loss_factor: self.params.modal_loss_factor(n, w),
                }
            })
            .collect()
    }
}

fn check_options(options: &ModelOptions) -> Result<()> {
    if !(options.tolerance.is_finite() && options.tolerance > 0.0 && options.tolerance < 1.0) {
        return Err(Error::option(
            "tolerance",
            options.tolerance,
            "must be in (0, 1)",
        ));
    }
    if let Some(n) = options.max_harmonic {
        if n > MAX_AUTO_HARMONIC {
            return Err(Error::option(
                "max_harmonic",
                n,
                format!("at most {MAX_AUTO_HARMONIC}"),
            ));
        }
    }
    Ok(())
}

impl MobilityModel for RingModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Ring
    }

    /// `Y = iω H` (m/(N s)).
    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        self.receptance(frequency_hz)
            .into_iter()
            .zip(frequency_hz)
            .map(|(h, f)| Complex64::new(0.0, 2.0 * PI * f) * h)
            .collect()
    }

    fn parameters(&self) -> Parameters {
        self.params.to_map()
    }

    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
        if !RING_KEYS.contains(&key) {
            return Err(Error::UnknownParameter {
                model: ModelKind::Ring,
                key: key.to_string(),
            });
        }
        RingParameters::check(key, value)?;
        *self.params.slot(key).expect("known key") = value;
        Ok(())
    }

    fn validity_band_hz(&self) -> (f64, f64) {
        (0.0, RING_VALIDITY_HI_HZ)
    }

    /// `|cos nθ|` at rest (standing ±n waves), 1 rotating or at the driving point.
    fn receiver_visibility(&self, mode: &Mode) -> f64 {
        let theta = self.params.receiver_theta_rad;
        if theta == 0.0 || self.params.rotation_rad_s != 0.0 {
            1.0
        } else {
            (mode.order as f64 * theta).cos().abs()
        }
    }

    /// Positive natural frequencies for |n| ≤ `max_order` (n ≥ 0 only at Ω = 0, where
    /// ±n coincide; both signs when rotating), sorted by frequency.
    fn modes(&self, max_order: usize) -> Vec<Mode> {
        let lo = if self.params.rotation_rad_s == 0.0 {
            0
        } else {
            -(max_order as i64)
        };
        let mut all: Vec<Mode> = (lo..=max_order as i64)
            .flat_map(|n| self.modes_of_order(n))
            .collect();
        all.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        all
    }

    fn clone_box(&self) -> Box<dyn MobilityModel> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec_params() -> Parameters {
        [
            (RADIUS_M, 0.275),
            (WIDTH_M, 0.165),
            (MASS_PER_LENGTH_KG_M, 1.815),
            (EA_N, 1.32e5),
            (EI_N_M2, 1.1),
            (PRESSURE_PA, 2e5),
            (KR_N_M2, 1.244e6),
            (KTHETA_N_M2, 9.455e5),
        ]
        .iter()
        .map(|(k, v)| (k.to_string(), *v))
        .collect()
    }

    #[test]
    fn quartic_roots_of_known_polynomial() {
        // (x−1)(x+2)(x−3)(x+2.5) = x⁴ + 0.5x³ ... not depressed; use (x²−1)(x²−4) = x⁴ −5x² + 4.
        let r = real_roots_quartic(-5.0, 0.0, 4.0);
        let mut r = r;
        r.sort_by(f64::total_cmp);
        let want = [-2.0, -1.0, 1.0, 2.0];
        assert_eq!(r.len(), 4);
        for (a, b) in r.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{r:?}");
        }
        // x⁴ + 1 has no real roots.
        assert!(real_roots_quartic(0.0, 0.0, 1.0).is_empty());
    }

    /// The lattice sums' closed forms (Bernoulli polynomials, mirrored beyond π) and
    /// Boole's series for their remainders against direct sums.
    #[test]
    fn lattice_sums_and_their_remainders() {
        for x in [0.01, 0.52, 1.1, 3.0, 3.5, 5.9, 6.27] {
            let tail = PhasedTail::new(x);
            let (closed, _) = PhasedTail::lattice(tail.x);
            let direct = |n0: usize, n1: usize| {
                let mut d = [0.0; 4];
                for k in n0..n1 {
                    let kf = k as f64;
                    let (s, c) = (kf * x).sin_cos();
                    d[0] += c / kf.powi(4);
                    d[1] += c / kf.powi(6);
                    d[2] += s / kf.powi(5);
                    d[3] += s / kf.powi(7);
                }
                d
            };
            let all = direct(1, 200_000);
            for i in 0..4 {
                assert!((closed[i] - all[i]).abs() < 1e-14, "x={x} i={i}");
            }
            // remainders after N: Boole's series within its own error estimate (the
            // smallest term, ~ j^{s−1} e^{−j} at j ≈ Mφ), which is small for M φ ≥ 60
            let phi = x.min(2.0 * PI - x);
            for n in [(20.0 / phi) as usize + 1, (60.0 / phi) as usize + 1, 2000] {
                // R(N) = Σ_{N<k<K} + R(K − 1), K = 400 000
                let rest = direct(n + 1, 400_000);
                for (i, s) in [4, 6, 5, 7].into_iter().enumerate() {
                    let (b, err) = tail.boole_rest(n, s);
                    let (far, _) = tail.boole_rest(399_999, s);
                    let part = |z: Complex64| if i >= 2 { z.im } else { z.re };
                    let got = part(b) - part(far);
                    let scale = (n as f64).powi(-s) / phi;
                    let m_phi = (n + 1) as f64 * phi;
                    // (the direct sum of ~4e5 oscillating terms rounds to ~1e-11 · scale)
                    assert!(
                        (got - rest[i]).abs() <= 4.0 * err + 1e-11 * scale,
                        "x={x} N={n} s={s}: {got} vs {}, error estimate {err:e}",
                        rest[i]
                    );
                    if m_phi >= 60.0 {
                        assert!(err <= 1e-13 * scale, "x={x} N={n} s={s}: {err:e}");
                    }
                }
            }
        }
    }

    #[test]
    fn spec_mode_list() {
        let m = RingModel::from_parameters(&spec_params(), &ModelOptions::default()).unwrap();
        let modes = m.modes(3);
        let find = |n: i64, f: f64| {
            modes
                .iter()
                .find(|x| x.order == n && (x.frequency_hz - f).abs() < 0.06)
                .unwrap_or_else(|| panic!("no mode n={n} near {f} in {modes:?}"))
                .radial_share
                .unwrap()
        };
        assert!(find(0, 121.9) < 1e-12);
        assert!((find(1, 123.3) - 0.46).abs() < 0.005);
        assert!((find(1, 266.0) - 0.54).abs() < 0.005);
        assert!((find(2, 139.0) - 0.76).abs() < 0.005);
        find(3, 165.7);
        assert!((find(0, 208.3) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn modal_loss_factor_identities() {
        let base = RingModel::from_parameters(&spec_params(), &ModelOptions::default())
            .unwrap()
            .params;
        // Equal loss factors at rest: every mode has exactly η.
        let mut p = base;
        (p.eta_r, p.eta_theta, p.eta_belt) = (0.05, 0.05, 0.05);
        for n in 0..8 {
            for w in p
                .natural_frequencies_rad_s(n)
                .into_iter()
                .filter(|w| *w > 0.0)
            {
                let e = p.modal_loss_factor(n, w).unwrap();
                assert!((e - 0.05).abs() < 1e-12, "n={n}: {e}");
            }
        }
        // Proportional damping alone: α/ω + βω.
        let mut p = base;
        (p.eta_r, p.eta_theta, p.eta_belt) = (0.0, 0.0, 0.0);
        (p.alpha_per_s, p.beta_s) = (14.4, 8e-5);
        let w = p.natural_frequencies_rad_s(3)[2];
        let e = p.modal_loss_factor(3, w).unwrap();
        assert!((e - (14.4 / w + 8e-5 * w)).abs() < 1e-14, "{e}");
        // Mixed small loss factors: the complex eigenvalue of the damped 2×2
        // (ω_c² = ω²(1 + iη) to first order) agrees to O(η²).
        let mut p = base;
        (p.eta_r, p.eta_theta, p.eta_belt) = (1e-3, 4e-3, 2e-3);
        for n in 1..6 {
            let [d1, d2, d3] = p.damped_coefficients(n);
            let tr = d2 + d3;
            let disc = ((d2 - d3) * (d2 - d3) + d1 * d1 * 4.0).sqrt();
            for (k, lam) in [(tr - disc) * 0.5, (tr + disc) * 0.5]
                .into_iter()
                .enumerate()
            {
                let w = p
                    .natural_frequencies_rad_s(n)
                    .into_iter()
                    .filter(|w| *w > 0.0)
                    .nth(k)
                    .unwrap();
                let e = p.modal_loss_factor(n, w).unwrap();
                let exact = lam.im / lam.re;
                assert!(
                    (e - exact).abs() < 1e-2 * exact,
                    "n={n} k={k}: {e} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn modal_loss_factor_of_a_rotating_ring_matches_the_damped_root() {
        // Ω = 150 rad/s, unequal loss factors and proportional damping: the
        // first-order formula against the complex root of the damped Eq. 10,
        // ω_c² = ω²(1 + iη) → η = Im ω_c² / Re ω_c².
        let mut p = RingModel::from_parameters(&spec_params(), &ModelOptions::default())
            .unwrap()
            .params;
        p.rotation_rad_s = 150.0;
        (p.eta_r, p.eta_theta, p.eta_belt) = (0.03, 0.06, 0.04);
        (p.alpha_per_s, p.beta_s) = (5.0, 2e-5);
        let om = p.rotation_rad_s;
        let mut checked = 0;
        for n in -4i64..=4 {
            let [d1, d2, d3] = p.damped_coefficients(n);
            let f = |w: Complex64| {
                let g = Complex64::new(1.0, 0.0) + Complex64::new(0.0, p.beta_s) * w;
                let ww = w * w - Complex64::new(0.0, p.alpha_per_s) * w;
                let c = g * d1 - 2.0 * om * w;
                (g * d2 - ww) * (g * d3 - ww) - c * c
            };
            for w0 in p
                .natural_frequencies_rad_s(n)
                .into_iter()
                .filter(|w| *w > 1.0)
            {
                let mut w = Complex64::new(w0, 0.0);
                for _ in 0..50 {
                    let h = 1e-6 * w.norm();
                    let df = (f(w + h) - f(w - h)) / (2.0 * h);
                    w -= f(w) / df;
                }
                let exact = (w * w).im / (w * w).re;
                let e = p.modal_loss_factor(n, w0).unwrap();
                assert!(
                    (e - exact).abs() < 0.03 * exact,
                    "n={n} ω={w0}: {e} vs {exact}"
                );
                checked += 1;
            }
        }
        assert!(checked >= 12, "{checked}");
    }
}
