//! Orthotropic plate on a Winkler foundation (docs/plate.md §4, paper §2.4 after Kropp 1989).
//!
//! The belt is a plate of length `lx = 2πR` (periodic in x) and width `ly`
//! (simply supported at y = 0 and y = ly), mass per unit area m″, under
//! tensions T0x, T0y, with bending stiffnesses Bx, By, Bxy, on a foundation of
//! stiffness s (N/m³):
//!
//! `[−T0x ∂x² − T0y ∂y² + Bx ∂x⁴ + 2 Bxy ∂x²∂y² + By ∂y⁴ + s + m″ ∂t²] u = F`.
//!
//! Loss: Bx, By, Bxy carry `1 + iη_b`, T0x, T0y carry `1 + iη_t`, s carries
//! `1 + iη_s`. With `kx = 2πm/lx` (m ≥ 0) and `ky = πn/ly` (n ≥ 1),
//!
//! `D_nm = Bx kx⁴ + 2 Bxy kx² ky² + By ky⁴ + T0x kx² + T0y ky² + s` (complex) and
//!
//! `G = 4/(lx ly) Σ_{n≥1} Σ_{m≥0} ε_m sin(ky y0) sin(ky y) cos(kx (x − x0)) / (D_nm − m″ω²)`,
//! `ε_0 = ½`, `ε_m = 1`, `Y = iωG`.
//!
//! **Circumferential sum in closed form.** For each n, `D − m″ω²` is the
//! quadratic `A q² + B q + C` in `q = m²` (`A = Bx c²`, `B = c (2 Bxy ky² + T0x)`,
//! `C = By ky⁴ + T0y ky² + s − m″ω²`, `c = (2π/lx)²`). With its roots
//! `q_j = −z_j²` the partial fractions and
//! `Σ_{m∈ℤ} cos(m a)/(m² + z²) = π cosh(z(π − a)) / (z sinh(πz))` (0 ≤ a ≤ 2π)
//! give the m-sum exactly; it is evaluated in the overflow-free form
//! `(e^{−za} + e^{−z(2π−a)}) / (1 − e^{−2πz})` with Re z ≥ 0, and with the
//! derivative form when the two roots nearly coincide (Bxy = √(Bx By) makes the
//! bending operator a perfect square, so the roots approach each other as n grows).
//!
//! **Lateral sum.** With `ModelOptions::max_harmonic = Some(N)` the n-sum is
//! truncated at N. Otherwise (the default) the first `N_head` orders — those up
//! to where `|By| ky⁴ ≥ 200 m″ ω_max²` — are summed exactly at every frequency,
//! and the remaining orders `n > N_head` (far from resonance at every
//! requested frequency, hence an analytic, almost linear function of ω²) are
//! summed once at 7 Chebyshev nodes in ω² over `[0, ω_max²]` up to `N_tail`
//! (see `tail_order`), plus an analytic remainder beyond `N_tail`
//! (Euler–Maclaurin for the non-oscillating lateral component, summation by
//! parts for the oscillating ones), then interpolated. This converges to the
//! stated tolerance
//! (`ModelOptions::tolerance`) at a cost of a few tens of terms per frequency.

use std::f64::consts::PI;

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::model::{
    check_known_keys, check_value, require, MobilityModel, Mode, ModelKind, ModelOptions,
    Parameters,
};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// JSON keys of the plate model.
pub const KEYS: [&str; 16] = crate::params::PLATE_KEYS;

/// Default number of lateral orders listed by [`MobilityModel::modes`].
pub const DEFAULT_LATERAL_ORDERS: usize = 3;

/// Mobility of an infinite orthotropic plate, paper Eq. 24:
/// `Y∞ = 1 / (8 √(m″ Bxy))` in m/(N s), `Bxy = √(Bx By)` (N m), m″ in kg/m².
pub fn infinite_plate_mobility(mass_per_area_kg_m2: f64, bxy_n_m: f64) -> f64 {
    1.0 / (8.0 * (mass_per_area_kg_m2 * bxy_n_m).sqrt())
}

/// Complex infinite-plate mobility with the bending loss factor,
/// `Y∞ = 1 / (8 √(m″ Bxy (1 + iη_b)))` (Eq. 24 with complex bending stiffness).
pub fn infinite_plate_mobility_damped(
    mass_per_area_kg_m2: f64,
    bxy_n_m: f64,
    eta_b: f64,
) -> Complex64 {
    let b = Complex64::new(bxy_n_m, bxy_n_m * eta_b);
    1.0 / (8.0 * (mass_per_area_kg_m2 * b).sqrt())
}

/// The plate model (docs/plate.md §4). Build with [`PlateModel::from_parameters`].
#[derive(Debug, Clone)]
pub struct PlateModel {
    /// Circumferential length lx = 2πR, m.
    pub lx_m: f64,
    /// Width ly, m.
    pub ly_m: f64,
    /// Mass per unit area m″, kg/m².
    pub mass_per_area_kg_m2: f64,
    /// Circumferential bending stiffness Bx, N m.
    pub bx_n_m: f64,
    /// Lateral bending stiffness By, N m.
    pub by_n_m: f64,
    /// Twisting/coupling stiffness Bxy, N m; `None`: √(Bx By).
    pub bxy_n_m: Option<f64>,
    /// Circumferential tension T0x, N/m.
    pub t0x_n_m: f64,
    /// Lateral tension T0y, N/m.
    pub t0y_n_m: f64,
    /// Foundation stiffness s, N/m³.
    pub s_n_m3: f64,
    /// Bending loss factor η_b.
    pub eta_b: f64,
    /// Tension loss factor η_t.
    pub eta_t: f64,
    /// Foundation loss factor η_s.
    pub eta_s: f64,
    /// Excitation x0, m (default 0).
    pub x0_m: f64,
    /// Excitation y0, m (`None`: ly/2).
    pub y0_m: Option<f64>,
    /// Receiver x, m (`None`: x0).
    pub x_m: Option<f64>,
    /// Receiver y, m (`None`: y0).
    pub y_m: Option<f64>,
    /// Fixed lateral truncation (None: automatic to `tolerance`).
    pub max_lateral_order: Option<usize>,
    /// Relative tolerance of the automatic lateral sum.
    pub tolerance: f64,
}

/// Complex coefficients of one lateral order: `D − m″ω² = A m⁴ + B m² + C`.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    bx: Complex64,
    by: Complex64,
    bxy: Complex64,
    t0x: Complex64,
    t0y: Complex64,
    s: Complex64,
    c: f64,
}

fn expm1c(w: Complex64) -> Complex64 {
    // e^w − 1 accurate for small |w|.
    let (sy, cy) = w.im.sin_cos();
    let em1 = w.re.exp_m1();
    let half = (0.5 * w.im).sin();
    Complex64::new(em1 * cy - 2.0 * half * half, (em1 + 1.0) * sy)
}

/// `S(z) = Σ_{m≥0} ε_m cos(m a)/(m² + z²) = (π/2) cosh(z(π−a)) / (z sinh(πz))`
/// and its derivative, for Re z ≥ 0, 0 ≤ a < 2π, in overflow-free form.
fn s_and_ds(z: Complex64, a: f64, want_derivative: bool) -> (Complex64, Complex64) {
    let em = expm1c(-2.0 * PI * z);
    let den = -em; // 1 − e^{−2πz}
    let (e1, e2) = if a == 0.0 {
        (Complex64::new(1.0, 0.0), em + 1.0)
    } else {
        ((-z * a).exp(), (-z * (2.0 * PI - a)).exp())
    };
    let g = (e1 + e2) / den;
    let s = 0.5 * PI * g / z;
    if !want_derivative {
        return (s, Complex64::new(0.0, 0.0));
    }
    let u = PI - a;
    let sh = (e1 - e2) / den; // sinh(zu)/sinh(πz)
    let coth = (2.0 - den) / den; // (1 + e^{−2πz})/(1 − e^{−2πz})
    let dg = u * sh - PI * g * coth;
    let ds = 0.5 * PI * (dg / z - g / (z * z));
    (s, ds)
}

/// `Σ_{m≥0} ε_m cos(m a) / (A m⁴ + B m² + C)` in closed form (partial fractions).
fn circumferential_sum(a_: Complex64, b_: Complex64, c_: Complex64, a: f64) -> Complex64 {
    let disc = (b_ * b_ - 4.0 * a_ * c_).sqrt();
    let sgn = if (b_.conj() * disc).re >= 0.0 {
        1.0
    } else {
        -1.0
    };
    let w = -0.5 * (b_ + sgn * disc);
    let q1 = w / a_;
    let q2 = c_ / w;
    let dq = -sgn * disc / a_; // q1 − q2
    let z1 = (-q1).sqrt();
    let mut z2 = (-q2).sqrt();
    if (z1 - z2).norm() > (z1 + z2).norm() {
        z2 = -z2; // S is even in z; pick the representative closest to z1
    }
    let za = if z2.re < 0.0 { -z2 } else { z2 };
    if a == 0.0 && 2.0 * PI * z1.re.min(za.re) > 40.0 {
        // e^{−2πz} < 1e-17 for both roots: S(z) = π/(2z) to machine precision and
        // (S(z1) − S(z2))/(A(q1 − q2)) = π / (2 A z1 z2 (z1 + z2)) without cancellation.
        return 0.5 * PI / (a_ * z1 * za * (z1 + za));
    }
    let mut zm = 0.5 * (z1 + z2);
    let h = 0.5 * (z1 - z2);
    if h.norm() < 1e-5 * zm.norm() {
        // Near-double root: (S(z1) − S(z2))/(A(q1 − q2)) → −S'(zm)/(2 A zm) + O(h²).
        if zm.re < 0.0 {
            zm = -zm; // the expression is even in zm
        }
        let (_, ds) = s_and_ds(zm, a, true);
        -ds / (2.0 * a_ * zm)
    } else {
        let (s1, _) = s_and_ds(z1, a, false);
        let (s2, _) = s_and_ds(za, a, false);
        (s1 - s2) / (a_ * dq)
    }
}

impl Coefficients {
    /// Lateral-order term `T_n(ω²) = Σ_m ε_m cos(m a)/(D − m″ω²)` at `ky`.
    fn term(&self, ky: f64, m_w2: f64, a: f64) -> Complex64 {
        let ky2 = ky * ky;
        let a_ = self.bx * (self.c * self.c);
        let b_ = self.c * (2.0 * ky2 * self.bxy + self.t0x);
        let c_ = self.by * (ky2 * ky2) + self.t0y * ky2 + self.s - m_w2;
        circumferential_sum(a_, b_, c_, a)
    }

    /// `D_nm` of docs/plate.md §4 (complex).
    fn d(&self, kx: f64, ky: f64) -> Complex64 {
        let (kx2, ky2) = (kx * kx, ky * ky);
        self.bx * (kx2 * kx2)
            + 2.0 * kx2 * ky2 * self.bxy
            + self.by * (ky2 * ky2)
            + self.t0x * kx2
            + self.t0y * ky2
            + self.s
    }
}

/// 8-point Gauss–Legendre nodes and weights on [−1, 1].
const GAUSS8: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// Chebyshev nodes on [0, 1] (first kind), count `K`.
const CHEB_NODES: usize = 7;

impl PlateModel {
    /// Build from parameters by JSON key (see [`KEYS`]); `lx_m`, `ly_m`,
    /// `mass_per_area_kg_m2`, `bx_n_m`, `by_n_m` are required, tensions,
    /// foundation and loss factors default to 0, `bxy_n_m` to √(Bx By), the
    /// excitation to (0, ly/2) and the receiver to the excitation point.
    pub fn from_parameters(parameters: &Parameters, options: &ModelOptions) -> Result<Self> {
        check_known_keys(parameters, ModelKind::Plate)?;
        let get0 = |k: &str| parameters.get(k).copied().unwrap_or(0.0);
        let mut model = PlateModel {
            lx_m: require(parameters, ModelKind::Plate, LX_M)?,
            ly_m: require(parameters, ModelKind::Plate, LY_M)?,
            mass_per_area_kg_m2: require(parameters, ModelKind::Plate, MASS_PER_AREA_KG_M2)?,
            bx_n_m: require(parameters, ModelKind::Plate, BX_N_M)?,
            by_n_m: require(parameters, ModelKind::Plate, BY_N_M)?,
            bxy_n_m: parameters.get(BXY_N_M).copied(),
            t0x_n_m: get0(T0X_N_M),
            t0y_n_m: get0(T0Y_N_M),
            s_n_m3: get0(S_N_M3),
            eta_b: get0(ETA_B),
            eta_t: get0(ETA_T),
            eta_s: get0(ETA_S),
            x0_m: get0(X0_M),
            y0_m: parameters.get(Y0_M).copied(),
            x_m: parameters.get(X_M).copied(),
            y_m: parameters.get(Y_M).copied(),
            max_lateral_order: options.max_harmonic,
            tolerance: options.tolerance,
        };
        if let Some(n) = options.max_harmonic {
            if n == 0 {
                return Err(Error::option(
                    "max_harmonic",
                    n,
                    "the plate's lateral truncation must be ≥ 1",
                ));
            }
        }
        if !(options.tolerance.is_finite() && options.tolerance > 0.0) {
            return Err(Error::option(
                "tolerance",
                options.tolerance,
                "the plate's tolerance must be > 0",
            ));
        }
        model.model_tolerance_clamp();
        model.validate()?;
        Ok(model)
    }

    fn model_tolerance_clamp(&mut self) {
        self.tolerance = self.tolerance.clamp(1e-14, 1e-2);
    }

    /// Check every parameter (finite; lengths, mass and bending stiffnesses > 0;
    /// tensions, foundation and loss factors ≥ 0; points inside the plate width).
    pub fn validate(&self) -> Result<()> {
        for (k, v) in [
            (LX_M, self.lx_m),
            (LY_M, self.ly_m),
            (MASS_PER_AREA_KG_M2, self.mass_per_area_kg_m2),
            (BX_N_M, self.bx_n_m),
            (BY_N_M, self.by_n_m),
        ] {
            check_value(k, v, true, false)?;
        }
        if let Some(b) = self.bxy_n_m {
            check_value(BXY_N_M, b, true, false)?;
        }
        for (k, v) in [
            (T0X_N_M, self.t0x_n_m),
            (T0Y_N_M, self.t0y_n_m),
            (S_N_M3, self.s_n_m3),
            (ETA_B, self.eta_b),
            (ETA_T, self.eta_t),
            (ETA_S, self.eta_s),
        ] {
            check_value(k, v, false, true)?;
        }
        check_value(X0_M, self.x0_m, false, false)?;
        if let Some(x) = self.x_m {
            check_value(X_M, x, false, false)?;
        }
        for (k, v) in [(Y0_M, self.y0()), (Y_M, self.y())] {
            check_value(k, v, false, false)?;
            if v < 0.0 || v > self.ly_m {
                return Err(Error::parameter(
                    k,
                    format!("must lie in [0, ly_m = {}] (got {v})", self.ly_m),
                ));
            }
        }
        Ok(())
    }

    /// Effective Bxy (N m): the given value or √(Bx By).
    pub fn bxy(&self) -> f64 {
        self.bxy_n_m
            .unwrap_or_else(|| (self.bx_n_m * self.by_n_m).sqrt())
    }

    /// Excitation y0 (m).
    pub fn y0(&self) -> f64 {
        self.y0_m.unwrap_or(0.5 * self.ly_m)
    }

    /// Receiver x (m).
    pub fn x(&self) -> f64 {
        self.x_m.unwrap_or(self.x0_m)
    }

    /// Receiver y (m).
    pub fn y(&self) -> f64 {
        self.y_m.unwrap_or_else(|| self.y0())
    }

    /// Infinite-plate mobility of this plate, Eq. 24 (real, lossless form).
    pub fn infinite_plate_mobility(&self) -> f64 {
        infinite_plate_mobility(self.mass_per_area_kg_m2, self.bxy())
    }

    fn coefficients(&self) -> Coefficients {
        let cb = Complex64::new(1.0, self.eta_b);
        let ct = Complex64::new(1.0, self.eta_t);
        let cs = Complex64::new(1.0, self.eta_s);
        let k1 = 2.0 * PI / self.lx_m;
        Coefficients {
            bx: self.bx_n_m * cb,
            by: self.by_n_m * cb,
            bxy: self.bxy() * cb,
            t0x: self.t0x_n_m * ct,
            t0y: self.t0y_n_m * ct,
            s: self.s_n_m3 * cs,
            c: k1 * k1,
        }
    }

    /// Circumferential phase `a = 2π ((x − x0)/lx mod 1)` ∈ [0, 2π).
    fn phase(&self) -> f64 {
        let r = ((self.x() - self.x0_m) / self.lx_m).rem_euclid(1.0);
        let a = 2.0 * PI * r;
        if a >= 2.0 * PI {
            0.0
        } else {
            a
        }
    }

    fn lateral_weight(&self, n: f64) -> f64 {
        let ky = PI * n / self.ly_m;
        let w = (ky * self.y0()).sin() * (ky * self.y()).sin();
        // sin(nπ/2) for even n is ~1e-16, not 0: drop such nodal orders exactly.
        if w.abs() < 1e-13 {
            0.0
        } else {
            w
        }
    }

    /// Lateral order where the automatic sum switches from per-frequency
    /// terms to the interpolated tail: first n with `|By| ky⁴ ≥ 200 m″ ω_max²` (≥ 8).
    fn head_order(&self, omega_max: f64) -> usize {
        let target = 200.0 * self.mass_per_area_kg_m2 * omega_max * omega_max / self.by_n_m;
        let ky = target.powf(0.25);
        let n = (ky * self.ly_m / PI).ceil();
        if n.is_finite() {
            (n as usize).clamp(8, 1_000_000)
        } else {
            8
        }
    }

    /// Last lateral order summed term by term in the automatic mode: at least
    /// `8 N_head`, `2 tol^{−1/4}` and 64; for a receiver at the excitation's x
    /// (a = 0) far enough that the summation-by-parts remainder of every
    /// oscillating lateral component converges (`N |1 − e^{iθ}| ≥ 60`); for
    /// a ≠ 0 far enough that the terms have decayed like `e^{−Re z · a} < e^{−45}`.
    fn tail_order(&self, n_head: usize, a: f64) -> usize {
        let mut n = (8 * n_head)
            .max((2.0 * self.tolerance.powf(-0.25)).ceil() as usize)
            .max(64) as f64;
        if a == 0.0 {
            for theta in self.lateral_angles() {
                let gap = 2.0 * (0.5 * theta).sin().abs();
                if gap > 1e-12 {
                    n = n.max(60.0 / gap);
                }
            }
        } else {
            let a_min = a.min(2.0 * PI - a);
            let ratio = (self.by_n_m / self.bx_n_m).powf(0.25);
            let k1 = 2.0 * PI / self.lx_m;
            let ky = 45.0 * k1 / (a_min * ratio);
            n = n.max(ky * self.ly_m / PI);
        }
        n.min(200_000.0).ceil() as usize
    }

    /// The two lateral angles of `sin(ky y0) sin(ky y) = ½cos(nθ1) − ½cos(nθ2)`,
    /// `θ1 = π(y − y0)/ly`, `θ2 = π(y + y0)/ly`.
    fn lateral_angles(&self) -> [f64; 2] {
        [
            PI * (self.y() - self.y0()) / self.ly_m,
            PI * (self.y() + self.y0()) / self.ly_m,
        ]
    }

    /// `Σ_{n>N} sin(ky y0) sin(ky y) T_n` for a = 0. Per component `½cos(nθ)`:
    /// θ ≡ 0 — Euler–Maclaurin with the midpoint rule,
    /// `Σ_{n>N} f(n) ≈ ∫_{N+½}^∞ f + f′(N+½)/24`, the integral by 8-point
    /// Gauss–Legendre in `t = (N+½)/n`; otherwise summation by parts,
    /// `Σ_{n≥M} rⁿ f(n) ≈ Σ_{k<3} r^{M+k} Δᵏf(M)/(1 − r)^{k+1}`, r = e^{±iθ}.
    fn tail_remainder(&self, co: &Coefficients, n_tail: usize, xw: f64) -> Complex64 {
        let f = |n: f64| co.term(PI * n / self.ly_m, xw, 0.0);
        let nn = n_tail as f64;
        let f0 = f(nn);
        let f1 = f(nn + 1.0);
        let f2 = f(nn + 2.0);
        let f3 = f(nn + 3.0);
        let mut total = Complex64::new(0.0, 0.0);
        for (coef, theta) in [
            (0.5, self.lateral_angles()[0]),
            (-0.5, self.lateral_angles()[1]),
        ] {
            let th = theta.rem_euclid(2.0 * PI);
            if th.min(2.0 * PI - th) < 1e-12 {
                let m = nn + 0.5;
                let mut integral = Complex64::new(0.0, 0.0);
                for (x, w) in GAUSS8 {
                    let t = 0.5 * (1.0 + x);
                    integral += 0.5 * w * f(m / t) * (m / (t * t));
                }
                total += coef * (integral + (f1 - f0) / 24.0);
            } else {
                let d1 = f2 - f1;
                let d2 = f3 - 2.0 * f2 + f1;
                let mut s = Complex64::new(0.0, 0.0);
                for sign in [1.0, -1.0] {
                    let r = Complex64::from_polar(1.0, sign * theta);
                    let om = 1.0 - r;
                    let rm = r.powf(nn + 1.0);
                    s += rm * (f1 / om + r * d1 / (om * om) + r * r * d2 / (om * om * om));
                }
                total += coef * 0.5 * s;
            }
        }
        total
    }

    /// Receptance `H = G` (m/N) at each frequency (Hz), docs/plate.md §4.
    pub fn receptance(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        let co = self.coefficients();
        let a = self.phase();
        let pref = 4.0 / (self.lx_m * self.ly_m);
        let mpp = self.mass_per_area_kg_m2;
        if let Some(nmax) = self.max_lateral_order {
            let w: Vec<(f64, f64)> = (1..=nmax)
                .map(|n| (PI * n as f64 / self.ly_m, self.lateral_weight(n as f64)))
                .filter(|(_, w)| *w != 0.0)
                .collect();
            return frequency_hz
                .iter()
                .map(|f| {
                    let om = 2.0 * PI * f;
                    let mw2 = mpp * om * om;
                    let s: Complex64 = w.iter().map(|(ky, wn)| *wn * co.term(*ky, mw2, a)).sum();
                    pref * s
                })
                .collect();
        }
        let omega_max = frequency_hz
            .iter()
            .fold(0.0f64, |m, f| m.max((2.0 * PI * f).abs()));
        let n_head = self.head_order(omega_max);
        let n_tail = self.tail_order(n_head, a);
        let head: Vec<(f64, f64)> = (1..=n_head)
            .map(|n| (PI * n as f64 / self.ly_m, self.lateral_weight(n as f64)))
            .filter(|(_, w)| *w != 0.0)
            .collect();
        let tail_terms: Vec<(f64, f64)> = (n_head + 1..=n_tail)
            .map(|n| (PI * n as f64 / self.ly_m, self.lateral_weight(n as f64)))
            .filter(|(_, w)| *w != 0.0)
            .collect();
        // Tail at Chebyshev nodes in X = m″ω² ∈ [0, X_max].
        let x_max = (mpp * omega_max * omega_max).max(1e-300);
        let nodes: Vec<f64> = (0..CHEB_NODES)
            .map(|j| {
                let t = ((2 * j + 1) as f64 * PI / (2 * CHEB_NODES) as f64).cos();
                0.5 * x_max * (1.0 + t)
            })
            .collect();
        let tail_at: Vec<Complex64> = nodes
            .par_iter()
            .map(|&xw| {
                let mut s: Complex64 = tail_terms
                    .iter()
                    .map(|(ky, wn)| *wn * co.term(*ky, xw, a))
                    .sum();
                if a == 0.0 {
                    s += self.tail_remainder(&co, n_tail, xw);
                }
                s
            })
            .collect();
        frequency_hz
            .par_iter()
            .with_min_len(128)
            .map(|f| {
                let om = 2.0 * PI * f;
                let mw2 = mpp * om * om;
                let s: Complex64 = head.iter().map(|(ky, wn)| *wn * co.term(*ky, mw2, a)).sum();
                pref * (s + barycentric_chebyshev(&nodes, &tail_at, mw2))
            })
            .collect()
    }

    /// Plain truncated double sum of docs/plate.md §4 (n = 1..=n_max, m = 0..=m_max),
    /// the test oracle for the closed-form circumferential sum. Mobility m/(N s).
    pub fn mobility_double_sum(
        &self,
        frequency_hz: &[f64],
        n_max: usize,
        m_max: usize,
    ) -> Vec<Complex64> {
        let co = self.coefficients();
        let pref = 4.0 / (self.lx_m * self.ly_m);
        let dx = self.x() - self.x0_m;
        frequency_hz
            .iter()
            .map(|f| {
                let om = 2.0 * PI * f;
                let mw2 = self.mass_per_area_kg_m2 * om * om;
                let mut s = Complex64::new(0.0, 0.0);
                for n in 1..=n_max {
                    let ky = PI * n as f64 / self.ly_m;
                    let wn = self.lateral_weight(n as f64);
                    if wn == 0.0 {
                        continue;
                    }
                    for m in 0..=m_max {
                        let kx = 2.0 * PI * m as f64 / self.lx_m;
                        let eps = if m == 0 { 0.5 } else { 1.0 };
                        s += eps * wn * (kx * dx).cos() / (co.d(kx, ky) - mw2);
                    }
                }
                Complex64::new(0.0, om) * pref * s
            })
            .collect()
    }

    /// Natural frequency (Hz) and modal loss factor of mode (m, n), Eq. 17–18:
    /// `Ω = Re √(D_nm/m″)`, `η = Im √(D_nm/m″) / Ω`. With `D = D′(1 + iη_D)`
    /// this η is `tan(½ arctan η_D) ≈ η_D/2`, about half the true loss factor
    /// a half-power width measures (`docs/plate.md` §4; the ring's and the
    /// beam's modal loss factors are true loss factors).
    pub fn eigenfrequency(&self, m: usize, n: usize) -> (f64, f64) {
        let co = self.coefficients();
        let kx = 2.0 * PI * m as f64 / self.lx_m;
        let ky = PI * n as f64 / self.ly_m;
        let r = (co.d(kx, ky) / self.mass_per_area_kg_m2).sqrt();
        (r.re / (2.0 * PI), r.im / r.re)
    }

    /// Modes for circumferential orders 0..=max_order and lateral orders
    /// 1..=lateral_order, sorted by frequency (Eq. 17–18).
    pub fn modes_with_lateral(&self, max_order: usize, lateral_order: usize) -> Vec<Mode> {
        let mut out = Vec::new();
        for n in 1..=lateral_order {
            for m in 0..=max_order {
                let (f, eta) = self.eigenfrequency(m, n);
                out.push(Mode {
                    order: m as i64,
                    lateral_order: Some(n as i64),
                    branch: None,
                    frequency_hz: f,
                    radial_share: None,
                    loss_factor: Some(eta),
                });
            }
        }
        out.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
        out
    }

    /// Plate parameters from a tyre description: the `plate` section, with
    /// `lx_m`, `ly_m` and `mass_per_area_kg_m2` derived when absent — from a
    /// `ring` section (`lx = 2π radius_m`, `ly = width_m`,
    /// `m″ = mass_per_length_kg_m / width_m`) or else from `geometry`/`material`
    /// (`R = rim_radius_m + sidewall_height_m − h/2`, `ly = section_width_m`,
    /// `m″ = density_kg_m3 · h`, h = `tread_thickness_m`), and the receiver `x_m`,
    /// `y_m` from `[rig] receiver_theta_rad`, `receiver_z_m` (a transfer measurement)
    /// when the `plate` section does not give them. Returns the parameters and one line
    /// per derived value saying from what it came.
    pub fn from_tyre(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
        let mut p = tyre.section_numbers("plate")?;
        check_known_keys(&p, ModelKind::Plate).map_err(|e| tyre.locate("plate", e))?;
        let mut derived = Vec::new();
        let ring = tyre.section_numbers("ring")?;
        let geo = tyre.section_numbers("geometry")?;
        let mat = tyre.section_numbers("material")?;
        let h = geo.get(TREAD_THICKNESS_M).copied();
        let geo_radius = match (geo.get(RIM_RADIUS_M), geo.get(SIDEWALL_HEIGHT_M), h) {
            (Some(r), Some(sw), Some(h)) => Some(r + sw - 0.5 * h),
            _ => None,
        };
        if !p.contains_key(LX_M) {
            if let Some(r) = ring.get(RADIUS_M) {
                p.insert(LX_M.into(), 2.0 * PI * r);
                derived.push(format!("lx_m = 2π·ring.radius_m = {}", 2.0 * PI * r));
            } else if let Some(r) = geo_radius {
                p.insert(LX_M.into(), 2.0 * PI * r);
                derived.push(format!(
                    "lx_m = 2π(geometry.rim_radius_m + sidewall_height_m − tread_thickness_m/2) = {}",
                    2.0 * PI * r
                ));
            }
        }
        if !p.contains_key(LY_M) {
            if let Some(b) = ring.get(WIDTH_M) {
                p.insert(LY_M.into(), *b);
                derived.push(format!("ly_m = ring.width_m = {b}"));
            } else if let Some(b) = geo.get(SECTION_WIDTH_M) {
                p.insert(LY_M.into(), *b);
                derived.push(format!("ly_m = geometry.section_width_m = {b}"));
            }
        }
        if !p.contains_key(MASS_PER_AREA_KG_M2) {
            let ring_width = ring.get(WIDTH_M).or(geo.get(SECTION_WIDTH_M));
            if let (Some(ra), Some(b)) = (ring.get(MASS_PER_LENGTH_KG_M), ring_width) {
                p.insert(MASS_PER_AREA_KG_M2.into(), ra / b);
                derived.push(format!(
                    "mass_per_area_kg_m2 = ring.mass_per_length_kg_m / width = {}",
                    ra / b
                ));
            } else if let (Some(rho), Some(h)) = (mat.get(DENSITY_KG_M3), h) {
                p.insert(MASS_PER_AREA_KG_M2.into(), rho * h);
                derived.push(format!(
                    "mass_per_area_kg_m2 = material.density_kg_m3 · geometry.tread_thickness_m = {}",
                    rho * h
                ));
            }
        }
        // The receiver of a transfer measurement (the paper's position 2), as for the
        // ring and the beam: [rig] receiver_theta_rad along the unrolled circumference
        // (x = x0 + θ lx/2π), [rig] receiver_z_m across the tread from the drive's y.
        let rig = tyre.section_numbers("rig")?;
        if !p.contains_key("x_m") {
            if let (Some(theta), Some(lx)) = (rig.get("receiver_theta_rad"), p.get("lx_m")) {
                let x0 = p.get("x0_m").copied().unwrap_or(0.0);
                let x = x0 + theta * lx / (2.0 * PI);
                p.insert("x_m".into(), x);
                derived.push(format!(
                    "x_m = x0_m + [rig] receiver_theta_rad · lx/2π = {x} (the receiver)"
                ));
            }
        }
        if !p.contains_key("y_m") {
            if let (Some(z), Some(ly)) = (rig.get("receiver_z_m"), p.get("ly_m")) {
                let y0 = p.get("y0_m").copied().unwrap_or(0.5 * ly);
                p.insert("y_m".into(), y0 + z);
                derived.push(format!(
                    "y_m = y0_m + [rig] receiver_z_m = {} (the receiver)",
                    y0 + z
                ));
            }
        }
        Ok((p, derived))
    }
}

/// Barycentric interpolation at Chebyshev points of the first kind
/// (weights `(−1)^j sin((2j+1)π/(2K))`).
fn barycentric_chebyshev(nodes: &[f64], values: &[Complex64], x: f64) -> Complex64 {
    let k = nodes.len();
    let mut num = Complex64::new(0.0, 0.0);
    let mut den = 0.0;
    for j in 0..k {
        let d = x - nodes[j];
        let wj =
            if j % 2 == 0 { 1.0 } else { -1.0 } * ((2 * j + 1) as f64 * PI / (2 * k) as f64).sin();
        if d == 0.0 {
            return values[j];
        }
        num += values[j] * (wj / d);
        den += wj / d;
    }
    num / den
}

impl MobilityModel for PlateModel {
    fn kind(&self) -> ModelKind {
        ModelKind::Plate
    }

    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        self.receptance(frequency_hz)
            .into_iter()
            .zip(frequency_hz)
            .map(|(h, f)| Complex64::new(0.0, 2.0 * PI * f) * h)
            .collect()
    }

    fn parameters(&self) -> Parameters {
        let mut p = Parameters::new();
        for (k, v) in [
            (LX_M, self.lx_m),
            (LY_M, self.ly_m),
            (MASS_PER_AREA_KG_M2, self.mass_per_area_kg_m2),
            (BX_N_M, self.bx_n_m),
            (BY_N_M, self.by_n_m),
            (BXY_N_M, self.bxy()),
            (T0X_N_M, self.t0x_n_m),
            (T0Y_N_M, self.t0y_n_m),
            (S_N_M3, self.s_n_m3),
            (ETA_B, self.eta_b),
            (ETA_T, self.eta_t),
            (ETA_S, self.eta_s),
            (X0_M, self.x0_m),
            (Y0_M, self.y0()),
            (X_M, self.x()),
            (Y_M, self.y()),
        ] {
            p.insert(k.into(), v);
        }
        p
    }

    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
        let mut next = self.clone();
        match key {
            LX_M => next.lx_m = value,
            LY_M => next.ly_m = value,
            MASS_PER_AREA_KG_M2 => next.mass_per_area_kg_m2 = value,
            BX_N_M => next.bx_n_m = value,
            BY_N_M => next.by_n_m = value,
            BXY_N_M => next.bxy_n_m = Some(value),
            T0X_N_M => next.t0x_n_m = value,
            T0Y_N_M => next.t0y_n_m = value,
            S_N_M3 => next.s_n_m3 = value,
            ETA_B => next.eta_b = value,
            ETA_T => next.eta_t = value,
            ETA_S => next.eta_s = value,
            X0_M => next.x0_m = value,
            Y0_M => next.y0_m = Some(value),
            X_M => next.x_m = Some(value),
            Y_M => next.y_m = Some(value),
            other => {
                return Err(Error::UnknownParameter {
                    model: ModelKind::Plate,
                    key: other.to_string(),
                })
            }
        }
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// The plate describes the belt's waves: from about the first lateral
    /// cut-on region (50 Hz) to 2.5 kHz (paper Figures, reference data).
    fn validity_band_hz(&self) -> (f64, f64) {
        (50.0, 2500.0)
    }

    fn modes(&self, max_order: usize) -> Vec<Mode> {
        self.modes_with_lateral(max_order, DEFAULT_LATERAL_ORDERS)
    }

    fn clone_box(&self) -> Box<dyn MobilityModel> {
        Box::new(self.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_circumferential_sum_matches_direct_sum() {
        // Σ_{m≥0} ε_m cos(m a)/(A m⁴ + B m² + C) for arbitrary complex coefficients.
        let a_ = Complex64::new(2.0, 0.3);
        let b_ = Complex64::new(5.0, -1.0);
        let c_ = Complex64::new(-3.0, 0.7);
        for a in [0.0, 0.3, 2.0, PI, 5.9] {
            let mut direct = Complex64::new(0.0, 0.0);
            for m in 0..200_000 {
                let m2 = (m as f64) * (m as f64);
                let e = if m == 0 { 0.5 } else { 1.0 };
                direct += e * (m as f64 * a).cos() / (a_ * m2 * m2 + b_ * m2 + c_);
            }
            let closed = circumferential_sum(a_, b_, c_, a);
            assert!(
                (closed - direct).norm() < 1e-12 * direct.norm(),
                "a={a} {closed} {direct}"
            );
        }
    }

    #[test]
    fn near_double_root_branch_is_continuous() {
        // B² = 4AC exactly (double root) and slightly off it.
        let a_ = Complex64::new(1.0, 0.1);
        let q0 = Complex64::new(-4.0, -0.5);
        let b_ = -2.0 * a_ * q0;
        let c_ = a_ * q0 * q0;
        let exact = circumferential_sum(a_, b_, c_, 0.0);
        let mut direct = Complex64::new(0.0, 0.0);
        for m in 0..100_000 {
            let m2 = (m as f64) * (m as f64);
            let e = if m == 0 { 0.5 } else { 1.0 };
            direct += e / (a_ * m2 * m2 + b_ * m2 + c_);
        }
        assert!((exact - direct).norm() < 1e-10 * direct.norm());
        for d in [1e-12, 1e-9, 1e-6, 1e-3] {
            let c2 = c_ * (1.0 + d);
            let v = circumferential_sum(a_, b_, c2, 0.0);
            assert!((v - exact).norm() < 10.0 * d * exact.norm() + 1e-9 * exact.norm());
        }
    }
}
