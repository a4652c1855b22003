//! The harmonic method: the exact per-harmonic 3×3 solve of the beam, its sum over
//! the circumferential orders (automatic truncation with an Euler–Maclaurin tail at
//! the driving point; closed form and Kummer's transformation off it), and the
//! natural frequencies of each order (also with the finite-difference symbols).
//! See the module documentation of [`super`] for the equations.

use std::f64::consts::PI;
use std::sync::OnceLock;

use nalgebra::{Matrix3, Vector3};
use num_complex::Complex64;

use super::TimoshenkoModel;
use crate::model::ring::{cubic_roots, lattice_sum};

/// Complex coefficients of the transformed (complex-symmetric) per-harmonic
/// matrix at one frequency: with `X = diag(1, i, i) y` the system
/// `(S − ω²M) X = Q` becomes `A y = Q` with
/// `A11 = c11_0 + c11_2 n², A12 = −c12_1 n + cor, A13 = −c13_1 n,
///  A22 = c22_0 + c22_2 n², A23 = c23, A33 = c33_0 + c33_2 n²`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Coef {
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
    pub(super) fn g11(&self, n1: f64, n2: f64) -> Complex64 {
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

    /// `Σ_{n∈ℤ} e^{inθ} P(n²)/Q(n²)` in closed form, 0 ≤ θ < 2π: the partial fractions
    /// `Σ_k r_k/(u − u_k)` over the roots u_k of Q (cubic; quadratic when EI = 0),
    /// `r_k = P(u_k)/Q′(u_k)`, and `Σ_n e^{inθ}/(n² − z) = −π cos((π − θ)√z)/(√z sin π√z)`
    /// (the ring's closed form, [`lattice_sum`]). Exact: no truncation.
    fn lattice(&self, theta: f64) -> Complex64 {
        let [q0, q1, q2, q3] = self.q;
        let zero = Complex64::new(0.0, 0.0);
        let roots: Vec<Complex64> = if q3 != zero {
            cubic_roots(q3, q2, q1, q0).to_vec()
        } else if q2 != zero {
            // stable quadratic formula
            let d = (q1 * q1 - q2 * q0 * 4.0).sqrt();
            let t = if (q1.conj() * d).re >= 0.0 {
                -(q1 + d) * 0.5
            } else {
                -(q1 - d) * 0.5
            };
            vec![t / q2, q0 / t]
        } else {
            vec![-q0 / q1]
        };
        roots
            .into_iter()
            .map(|u| {
                let dq = (q3 * u * 3.0 + q2 * 2.0) * u + q1;
                let num = self.p[0] + (self.p[1] + self.p[2] * u) * u;
                num / dq * lattice_sum(u, theta)
            })
            .sum()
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
    /// Per-frequency coefficients of the transformed per-harmonic matrix.
    pub(super) fn coef(&self, omega: f64, damped: bool) -> Coef {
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

    /// The dynamic stiffness `S(n) − ω²M` (damped, docs/timoshenko.md §3 form, Hermitian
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
    pub(super) fn modal_loss_factor(&self, n: f64, omega: f64, y: &Vector3<f64>) -> Option<f64> {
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
        self.truncation_orders_with(omegas, true)
    }

    /// [`Self::truncation_orders`], optionally without the shear/bending bound (which
    /// only keeps the transition's poles away from the tail quadrature).
    fn truncation_orders_with(&self, omegas: &[f64], shear_bound: bool) -> Vec<usize> {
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
        let n_shear = if shear_bound && self.ei_n_m2 > 0.0 {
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
        if self.receiver_theta_rad != 0.0 {
            return self.receptance_harmonic_transfer(frequency_hz);
        }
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

    /// Transfer receptance `H(θ) = 1/(2πR) Σ_n e^{inθ} [A(n)⁻¹]₁₁` to the receiver
    /// θ = `receiver_theta_rad` ≠ 0, where the terms oscillate (`e^{inθ}`) and decay
    /// only like n⁻² (shear), so neither a plain sum nor the driving point's
    /// Euler–Maclaurin tail serves. At rest the sum is exact in closed form
    /// ([`Rational::lattice`]: partial fractions in u = n² and the lattice sum of the
    /// ring). Rotating, Kummer's transformation keeps that closed form for the terms
    /// without the Coriolis coupling and sums the differences `e^{inθ}(T_n − T⁰_n)`
    /// explicitly, from the dispersion-based order of the driving point on, until
    /// their envelope `(|ΔT_N| + |ΔT_−N|) N/2` is below `tolerance · |H|` (the
    /// differences decay like n⁻³ or faster, so this bounds the remainder). A fixed
    /// `max_harmonic` gives the plain truncated sum `n = −N..N`.
    fn receptance_harmonic_transfer(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        let theta = self.receiver_theta_rad;
        let x = theta.rem_euclid(2.0 * PI);
        let scale = 1.0 / (2.0 * PI * self.radius_m);
        let omegas: Vec<f64> = frequency_hz.iter().map(|f| 2.0 * PI * f).collect();
        let phase = |n: usize| Complex64::from_polar(1.0, n as f64 * theta);
        if let Some(nmax) = self.options.max_harmonic {
            return omegas
                .iter()
                .map(|&w| {
                    let c = self.coef(w, true);
                    let mut s = c.g11(0.0, 0.0);
                    for n in 1..=nmax {
                        let (e, nf) = (phase(n), n as f64);
                        s += e * c.g11(nf, nf * nf) + e.conj() * c.g11(-nf, nf * nf);
                    }
                    s * scale
                })
                .collect();
        }
        let orders = self.truncation_orders_with(&omegas, false);
        let tol = self.options.tolerance;
        omegas
            .iter()
            .zip(orders)
            .map(|(&w, start)| {
                let c = self.coef(w, true);
                let mut c0 = c;
                c0.cor = Complex64::new(0.0, 0.0);
                let r0 = c0.rational().expect("no Coriolis term");
                let base = r0.lattice(x);
                if c.cor == Complex64::new(0.0, 0.0) {
                    return base * scale;
                }
                let mut diff = c.g11(0.0, 0.0) - r0.at(0.0);
                let mut n = 1usize;
                loop {
                    let nf = n as f64;
                    let t0 = r0.at(nf * nf);
                    let dp = c.g11(nf, nf * nf) - t0;
                    let dm = c.g11(-nf, nf * nf) - t0;
                    let e = phase(n);
                    diff += e * dp + e.conj() * dm;
                    let envelope = (dp.norm() + dm.norm()) * nf / 2.0;
                    if (n >= start && envelope <= tol * (base + diff).norm()) || n >= 1_000_000 {
                        break;
                    }
                    n += 1;
                }
                (base + diff) * scale
            })
            .collect()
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

    /// Natural frequencies (rad/s, ascending) with transformed eigenvectors
    /// `(a, b, c)`, `X = (a, i b, i c)`, of harmonic order `n` (any sign), with
    /// the difference symbols when `fd_nodes` is given. Ω ≠ 0: the positive
    /// real roots of `det(K + ωG − ω²M) = 0` (companion linearisation).
    pub(super) fn order_modes(&self, n: i64, fd_nodes: Option<usize>) -> Vec<(f64, Vector3<f64>)> {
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

    pub(super) fn branch_label(n: i64, index: usize, share: f64) -> &'static str {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{ModelOptions, Parameters};
    use crate::params::keys::*;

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
