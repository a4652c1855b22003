//! Least-squares complex-frequency (LSCF) sweep over model orders: the
//! common-denominator rational model of several FRFs on one frequency grid,
//! its poles at every order `n = 2, 4, …, N`, and each pole's modal vector
//! (its residue in every FRF) for the stabilisation test.
//!
//! Model (`docs/poles.md §7`): with `Δt = 1/(2 f_max)` (`f_max` the highest
//! line used), `θ_k = ω_k Δt ∈ (0, π]` and `z_k = exp(−iθ_k)`,
//!
//! ```text
//! H̃_o(ω_k) ≈ B_o(z_k) / A(z_k),   A(z) = Σ_{j=0..n} a_j z^j,   B_o(z) = Σ_j b_{o,j} z^j
//! ```
//!
//! with real coefficients (the model of the two-sided spectrum `H(−ω) = H̄(ω)`,
//! whose lines fill the arc `θ ∈ [θ_lo, 2π − θ_lo]` of the unit circle without
//! a gap at `θ = π`; the basis `z^j` is orthogonal on the full circle, which is
//! what makes the z-domain well conditioned where powers of `iω` are not).
//! `H̃_o = H_o/ρ_o` is each FRF divided by its RMS over the band, so every FRF
//! has the same say in the common denominator whatever its level.
//!
//! The linearised equation error `ε_{o,k} = B_o(z_k) − H̃_{o,k} A(z_k)` gives
//! `Σ_k |ε_{o,k}|² = b_oᵀ R b_o + 2 b_oᵀ S_o a + aᵀ T_o a` with the Toeplitz
//! matrices (indices `i, j = 0..n`)
//!
//! ```text
//! R_ij   = Σ_k cos((j−i) θ_k)
//! S_o,ij = −Σ_k [Re H̃_{o,k} cos((j−i) θ_k) + Im H̃_{o,k} sin((j−i) θ_k)]
//! T_ij   = Σ_o Σ_k |H̃_{o,k}|² cos((j−i) θ_k)
//! ```
//!
//! Eliminating `b_o = −R⁻¹ S_o a` leaves the reduced normal equations
//! `M a = 0`, `M = T − Σ_o S_oᵀ R⁻¹ S_o`; with `a_n = 1` the first `n` rows
//! give the least-squares solution `M[0..n, 0..n] a_{0..n−1} = −M[0..n, n]`,
//! which the total-least-squares option refines towards the smallest
//! eigenvector of `M a = λ T a` ([`Denominator`]). The poles are the roots
//! `z_r` of `A`, `s_r = −ln(z_r)/Δt` (`|z_r| > 1` ⇔ `Re s_r < 0`); a pole's
//! residue in FRF o is `ρ_o · B_o(z_r) / (A′(z_r) · dz/ds) `, `dz/ds = −Δt z`.
//!
//! Cost. All orders use the leading `(n+1)`-blocks of the order-N matrices.
//! With `R_N = L Lᵀ` (one Cholesky) the leading block of `L` factors `R_n`, and
//! `X_o = L⁻¹ S_o` (one triangular solve per FRF) gives
//! `S_{o,n}ᵀ R_n⁻¹ S_{o,n} = X_{o,n}ᵀ X_{o,n}` with `X_{o,n}` the leading block of
//! `X_o` — so `Σ_o X_{o,n}ᵀ X_{o,n}` grows by rank-one updates (rows `n−1`, `n`)
//! from one order to the next. The generators of the Toeplitz matrices are
//! `O(K N)` sums over the K lines; the whole sweep is `O(K N + N³)` plus the
//! roots ([`super::roots`]).

use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Mat, Par};
use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::roots::{aberth_roots, companion_roots, warm_start};
use crate::error::{Error, Result};

/// How the roots of the denominator are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum RootSolver {
    /// Aberth–Ehrlich iteration started from the previous order's roots, with
    /// the companion-matrix eigenvalues for the first order and as the
    /// fallback ([`super::roots`]).
    #[default]
    Aberth,
    /// Eigenvalues of the companion matrix (faer) at every order.
    Companion,
}

/// Inverse-iteration steps of the total-least-squares denominator: the
/// components of the least-squares solution along well-determined directions
/// (large `λ` of `M a = λ T a`) shrink by `λ_min/λ` per step, so a few steps
/// remove the noise bias (measured on the tests' two modes 0.5 % apart with
/// 2 % noise: the damping error of the weaker mode goes from −12 % to −4 %
/// in 3 steps and to −3 % in 8).
pub const TLS_STEPS: usize = 8;

/// How the denominator coefficients are taken from the reduced normal
/// equations `M a ≈ 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Denominator {
    /// Least squares with `a_n = 1`: `M[0..n, 0..n] a = −M[0..n, n]` (as
    /// PolyMAX and sdypy-EMA). Noise biases it: `E|H̃|² = |H|² (1 + σ²)` for
    /// noise of relative rms σ adds `σ² T` to `M`, which pulls the poles
    /// towards the unit circle (damping too low, most for close modes).
    Ls,
    /// Generalised total least squares: `a` minimises `aᵀMa / aᵀTa`, the
    /// eigenvector of the smallest eigenvalue of `M a = λ T a` — unbiased for
    /// noise proportional to the FRF (`E M = M₀ + σ² T`). Computed by inverse
    /// iteration `a ← M⁻¹ T a` from the least-squares solution ([`TLS_STEPS`]
    /// steps at most, to a relative change of 1e-10; at high orders the smallest
    /// eigenvalues cluster at the noise level and any vector of the cluster
    /// has the same physical poles), then scaled to `a_n = 1`.
    #[default]
    Tls,
}

/// Settings of an LSCF sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LscfOptions {
    /// Highest model order N (even); orders 2, 4, …, N are fitted.
    pub max_order: usize,
    /// Root solver.
    pub roots: RootSolver,
    /// Least squares or total least squares for the denominator.
    pub denominator: Denominator,
}

/// One pole of one model order, as the LSCF gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct LscfPole {
    /// Pole `s = −σ + iω_d` in rad/s (the one with `Im s > 0` of a conjugate pair).
    pub s: Complex64,
    /// Residue of the pole in each FRF (the unit of the FRF times rad/s), from
    /// the rational model's numerator; empty for an undamped or growing pole
    /// (`Re s ≥ 0`), which cannot be stable.
    pub residues: Vec<Complex64>,
}

/// The poles of one model order.
#[derive(Debug, Clone, PartialEq)]
pub struct LscfOrder {
    /// Model order n (degree of the denominator).
    pub order: usize,
    /// Poles with `Im s > 0` whose natural frequency `|s|/2π` lies in the band.
    pub poles: Vec<LscfPole>,
    /// Aberth sweeps used, or None when the companion matrix gave the roots.
    pub aberth_sweeps: Option<usize>,
}

/// The result of a sweep over model orders.
#[derive(Debug, Clone, PartialEq)]
pub struct LscfSweep {
    /// `Δt = 1/(2 f_max)`, s.
    pub sampling_time_s: f64,
    /// Orders 2, 4, …, N (an order whose normal equations could not be solved is left out).
    pub orders: Vec<LscfOrder>,
    /// Orders where the Aberth iteration did not converge and the companion
    /// matrix gave the roots.
    pub companion_fallbacks: usize,
    /// Orders left out because their reduced normal equations were singular.
    pub singular_orders: Vec<usize>,
}

/// Run the LSCF at orders 2, 4, …, `max_order` on FRFs sharing the grid
/// `frequency_hz` (strictly increasing, > 0). `frfs[o][k]` is FRF o at line k.
/// Poles are kept when `Im s > 0` and `f_lo ≤ |s|/2π ≤ f_hi` (the first and
/// last line). The arithmetic runs in the widest SIMD instruction set the
/// processor has (pulp's runtime dispatch; no reassociation, so the results
/// are the same on every path).
pub fn sweep(
    frequency_hz: &[f64],
    frfs: &[Vec<Complex64>],
    options: &LscfOptions,
) -> Result<LscfSweep> {
    struct Op<'a>(&'a [f64], &'a [Vec<Complex64>], &'a LscfOptions);
    impl pulp::WithSimd for Op<'_> {
        type Output = Result<LscfSweep>;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
            sweep_impl(self.0, self.1, self.2)
        }
    }
    pulp::Arch::new().dispatch(Op(frequency_hz, frfs, options))
}

/// The Toeplitz generators of `R`, `T` and every `S_o`, lags `m = 0..=n_max`.
struct Generators {
    /// `r_m = Σ_k cos mθ_k`.
    r: Vec<f64>,
    /// `t_m = Σ_o Σ_k |H̃_{o,k}|² cos mθ_k`.
    t: Vec<f64>,
    /// `c_{o,m} = Σ_k Re H̃_{o,k} cos mθ_k`.
    cc: Vec<Vec<f64>>,
    /// `s_{o,m} = Σ_k Im H̃_{o,k} sin mθ_k`.
    ss: Vec<Vec<f64>>,
}

#[inline(always)]
fn generators(
    frequency_hz: &[f64],
    frfs: &[Vec<Complex64>],
    scale: &[f64],
    dim: usize,
) -> Generators {
    let no = frfs.len();
    let f_hi = frequency_hz[frequency_hz.len() - 1];
    let mut r = vec![0.0; dim];
    let mut t = vec![0.0; dim];
    let mut cc = vec![vec![0.0; dim]; no];
    let mut ss = vec![vec![0.0; dim]; no];
    let mut cosm = vec![0.0; dim];
    let mut sinm = vec![0.0; dim];
    for (k, &f) in frequency_hz.iter().enumerate() {
        let step = Complex64::from_polar(1.0, std::f64::consts::PI * f / f_hi);
        let mut e = Complex64::new(1.0, 0.0);
        for m in 0..dim {
            cosm[m] = e.re;
            sinm[m] = e.im;
            e *= step;
        }
        let mut w = 0.0;
        for o in 0..no {
            w += (frfs[o][k] / scale[o]).norm_sqr();
        }
        for m in 0..dim {
            r[m] += cosm[m];
            t[m] += w * cosm[m];
        }
        for o in 0..no {
            let h = frfs[o][k] / scale[o];
            for (c, v) in cc[o].iter_mut().zip(&cosm) {
                *c += h.re * v;
            }
            for (s, v) in ss[o].iter_mut().zip(&sinm) {
                *s += h.im * v;
            }
        }
    }
    Generators { r, t, cc, ss }
}

#[inline(always)]
fn sweep_impl(
    frequency_hz: &[f64],
    frfs: &[Vec<Complex64>],
    options: &LscfOptions,
) -> Result<LscfSweep> {
    let (max_order, solver) = (options.max_order, options.roots);
    use faer::linalg::matmul::matmul;
    use faer::linalg::triangular_solve::solve_upper_triangular_in_place;
    use faer::reborrow::ReborrowMut;
    use faer::Accum;

    let k_lines = frequency_hz.len();
    let n_max = max_order;
    let no = frfs.len();
    assert!(no > 0 && frfs.iter().all(|h| h.len() == k_lines));
    assert!(n_max >= 2);
    let f_lo = frequency_hz[0];
    let f_hi = frequency_hz[k_lines - 1];
    let dt = 1.0 / (2.0 * f_hi);
    let dim = n_max + 1;

    // RMS scaling per FRF
    let scale: Vec<f64> = frfs
        .iter()
        .map(|h| (h.iter().map(|v| v.norm_sqr()).sum::<f64>() / k_lines as f64).sqrt())
        .collect();
    if let Some(o) = scale.iter().position(|s| !(*s > 0.0 && s.is_finite())) {
        return Err(Error::Data(format!(
            "FRF {o} is zero (or not finite) over the band: no poles can be estimated from it"
        )));
    }
    let Generators { r, t, cc, ss } = generators(frequency_hz, frfs, &scale, dim);

    let mut stack = faer::dyn_stack::MemBuffer::new(cholesky_in_place_scratch::<f64>(
        dim,
        Par::Seq,
        Default::default(),
    ));
    let mut l = Mat::<f64>::from_fn(dim, dim, |i, j| r[i.abs_diff(j)]);
    cholesky_in_place(
        l.as_mut(),
        Default::default(),
        Par::Seq,
        faer::dyn_stack::MemStack::new(&mut stack),
        Default::default(),
    )
    .map_err(|_| {
        Error::option(
            "max_order",
            n_max,
            format!(
                "the LSCF normal equations are singular: {k_lines} lines in the band are too few for this model order (lower it or widen the band)"
            ),
        )
    })?;
    let l = Mat::<f64>::from_fn(dim, dim, |i, j| if j <= i { l[(i, j)] } else { 0.0 });
    // X_o = L⁻¹ S_o (column-major, for the numerators) and its rows (for the updates)
    let mut xs: Vec<Mat<f64>> = Vec::with_capacity(no);
    let mut xrows: Vec<Vec<f64>> = Vec::with_capacity(no);
    for o in 0..no {
        let sigma = |m: isize| -> f64 {
            let u = m.unsigned_abs();
            if m >= 0 {
                -(cc[o][u] + ss[o][u])
            } else {
                -(cc[o][u] - ss[o][u])
            }
        };
        let mut x = Mat::<f64>::from_fn(dim, dim, |i, j| sigma(j as isize - i as isize));
        solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
        let mut rows = vec![0.0; dim * dim];
        for j in 0..dim {
            for i in 0..dim {
                rows[i * dim + j] = x[(i, j)];
            }
        }
        xs.push(x);
        xrows.push(rows);
    }

    // G = Σ_o Σ_{i ≤ n} x_{o,i} x_{o,i}ᵀ, upper triangle, row-major
    let mut g = vec![0.0; dim * dim];
    let add_row = |g: &mut [f64], i: usize| {
        for x in &xrows {
            let row = &x[i * dim..(i + 1) * dim];
            for p in 0..dim {
                let v = row[p];
                for (gq, xq) in g[p * dim + p..(p + 1) * dim].iter_mut().zip(&row[p..]) {
                    *gq += v * xq;
                }
            }
        }
    };
    add_row(&mut g, 0);

    let mut orders = Vec::new();
    let mut singular_orders = Vec::new();
    let mut fallbacks = 0;
    let mut previous_roots: Vec<Complex64> = Vec::new();
    let mut y = Mat::<f64>::zeros(dim, no);
    let mut mbuf = Mat::<f64>::zeros(dim, dim);
    let tmat = Mat::<f64>::from_fn(dim, dim, |i, j| t[i.abs_diff(j)]);
    let mut bz = vec![Complex64::new(0.0, 0.0); no];
    for n in (2..=n_max).step_by(2) {
        add_row(&mut g, n - 1);
        add_row(&mut g, n);
        // M = T − G on the leading (n+1) block; the first n rows with a_n = 1
        let m = |p: usize, q: usize| t[q - p] - g[p * dim + q]; // p ≤ q
        let Some(a) = solve_reduced(
            n,
            m,
            options.denominator,
            tmat.as_ref(),
            &mut mbuf,
            &mut stack,
        ) else {
            singular_orders.push(n);
            continue;
        };

        let mut aberth_sweeps = None;
        let roots = match solver {
            RootSolver::Aberth if !previous_roots.is_empty() => {
                let mut z = warm_start(&previous_roots, n);
                match aberth_roots(&a, &mut z, 60) {
                    Some(sw) => {
                        aberth_sweeps = Some(sw);
                        z
                    }
                    None => {
                        fallbacks += 1;
                        companion_roots(&a)?
                    }
                }
            }
            _ => companion_roots(&a)?,
        };

        // numerators b_o = −L_n⁻ᵀ (X_{o,n} a), one column per FRF
        let acol = Mat::<f64>::from_fn(n + 1, 1, |i, _| a[i]);
        let mut yn = y.as_mut().submatrix_mut(0, 0, n + 1, no);
        for (o, x) in xs.iter().enumerate() {
            matmul(
                yn.rb_mut().col_mut(o).as_mat_mut(),
                Accum::Replace,
                x.as_ref().submatrix(0, 0, n + 1, n + 1),
                acol.as_ref(),
                -1.0,
                Par::Seq,
            );
        }
        solve_upper_triangular_in_place(
            l.as_ref().submatrix(0, 0, n + 1, n + 1).transpose(),
            yn.rb_mut(),
            Par::Seq,
        );
        let numerators: Vec<Vec<f64>> = (0..no)
            .map(|o| (0..=n).map(|i| yn[(i, o)]).collect())
            .collect();

        let mut poles = Vec::new();
        for &z in &roots {
            if !(z.im < 0.0) {
                continue; // Im s = −arg(z)/Δt > 0 needs arg z ∈ (−π, 0)
            }
            // |s| = |ln z|/Δt, ln z = ln|z| + i arg z: test the band first
            let log_r = 0.5 * z.norm_sqr().ln();
            let angle = z.im.atan2(z.re);
            let f = (log_r * log_r + angle * angle).sqrt() / (dt * 2.0 * std::f64::consts::PI);
            if !(f >= f_lo && f <= f_hi) {
                continue;
            }
            let s = Complex64::new(-log_r, -angle) / dt;
            // residue ρ_o B_o(z)/(A′(z) dz/ds), dz/ds = −Δt z; only a damped
            // pole (|z| > 1) can be stable, so only its modal vector is needed
            let residues = if log_r > 0.0 {
                let da = numerators_and_derivative(&numerators, &a, z, &mut bz);
                let c = -(dt * z * da).inv();
                bz.iter().zip(&scale).map(|(b, sc)| b * c * *sc).collect()
            } else {
                Vec::new()
            };
            poles.push(LscfPole { s, residues });
        }
        poles.sort_by(|p, q| p.s.norm_sqr().total_cmp(&q.s.norm_sqr()));
        orders.push(LscfOrder {
            order: n,
            poles,
            aberth_sweeps,
        });
        previous_roots = roots;
    }
    if orders.is_empty() {
        return Err(Error::fit(
            None,
            format!("the LSCF reduced normal equations were singular at every order up to {n_max}"),
        ));
    }
    Ok(LscfSweep {
        sampling_time_s: dt,
        orders,
        companion_fallbacks: fallbacks,
        singular_orders,
    })
}

/// The denominator of order n from the reduced normal equations, `M` given
/// by its upper triangle `m(p, q)`, `p ≤ q ≤ n`; `a` with `a_n = 1`
/// ([`Denominator`]). The Cholesky factor `M = L Lᵀ` (faer, sequential: the
/// matrices are small; in the buffer `work`, at least (n+1) × (n+1)) serves
/// both: its leading block and last row give the least-squares solution
/// `a_{0..n} = −L_n⁻ᵀ ℓ` (`ℓ` the first n entries of L's last row), and the
/// inverse iteration solves with L. When the last pivot is not positive (the
/// least-squares residual `aᵀMa` is zero to rounding: exactly rational data)
/// the least-squares solution is exact and kept; when an earlier pivot is not
/// positive, LU with partial pivoting solves the least-squares system.
/// `stack` holds [`cholesky_in_place_scratch`] for at least n + 1. None when
/// the solution is not finite.
#[inline(always)]
fn solve_reduced(
    n: usize,
    m: impl Fn(usize, usize) -> f64,
    denominator: Denominator,
    t: faer::MatRef<'_, f64>,
    work: &mut Mat<f64>,
    stack: &mut faer::dyn_stack::MemBuffer,
) -> Option<Vec<f64>> {
    use faer::linalg::cholesky::llt::factor::LltError;
    use faer::linalg::solvers::Solve;
    use faer::linalg::triangular_solve::solve_upper_triangular_in_place;
    let factor = |l: faer::MatMut<'_, f64>, stack: &mut faer::dyn_stack::MemBuffer| {
        cholesky_in_place(
            l,
            Default::default(),
            Par::Seq,
            faer::dyn_stack::MemStack::new(stack),
            Default::default(),
        )
    };
    fill_lower(work, n + 1, &m);
    let full = factor(work.as_mut().submatrix_mut(0, 0, n + 1, n + 1), stack);
    let mut a = Mat::<f64>::zeros(n + 1, 1);
    match full {
        Ok(_) => {
            let l = work.as_ref().submatrix(0, 0, n + 1, n + 1);
            for i in 0..n {
                a[(i, 0)] = -l[(n, i)];
            }
            solve_upper_triangular_in_place(
                l.submatrix(0, 0, n, n).transpose(),
                a.as_mut().submatrix_mut(0, 0, n, 1),
                Par::Seq,
            );
            a[(n, 0)] = 1.0;
            if denominator == Denominator::Tls {
                inverse_iteration(l, t.submatrix(0, 0, n + 1, n + 1), &mut a);
            }
        }
        Err(LltError::NonPositivePivot { index }) if index == n => {
            fill_lower(work, n, &m);
            factor(work.as_mut().submatrix_mut(0, 0, n, n), stack).ok()?;
            let l = work.as_ref().submatrix(0, 0, n, n);
            for p in 0..n {
                a[(p, 0)] = -m(p, n);
            }
            let mut head = a.as_mut().submatrix_mut(0, 0, n, 1);
            solve_lower_triangular_in_place(l, head.as_mut(), Par::Seq);
            solve_upper_triangular_in_place(l.transpose(), head.as_mut(), Par::Seq);
            a[(n, 0)] = 1.0;
        }
        Err(_) => {
            let full = Mat::<f64>::from_fn(n, n, |p, q| if p <= q { m(p, q) } else { m(q, p) });
            let rhs = Mat::<f64>::from_fn(n, 1, |p, _| -m(p, n));
            let x = full.partial_piv_lu().solve(&rhs);
            for i in 0..n {
                a[(i, 0)] = x[(i, 0)];
            }
            a[(n, 0)] = 1.0;
        }
    }
    let v: Vec<f64> = (0..=n).map(|i| a[(i, 0)]).collect();
    v.iter().all(|x| x.is_finite()).then_some(v)
}

/// The lower triangle of `M[0..size, 0..size]` into `work` from `m(p, q)`, `p ≤ q`.
#[inline(always)]
fn fill_lower(work: &mut Mat<f64>, size: usize, m: &impl Fn(usize, usize) -> f64) {
    for q in 0..size {
        for p in q..size {
            work[(p, q)] = m(q, p);
        }
    }
}

/// At most [`TLS_STEPS`] steps of `a ← M⁻¹ T a` (scaled to `a_n = 1`) with
/// `M = L Lᵀ`, stopping early at a relative change of 1e-10
/// ([`Denominator::Tls`]).
#[inline(always)]
fn inverse_iteration(l: faer::MatRef<'_, f64>, t: faer::MatRef<'_, f64>, a: &mut Mat<f64>) {
    use faer::linalg::matmul::matmul;
    use faer::linalg::triangular_solve::solve_upper_triangular_in_place;
    let n1 = l.nrows();
    let mut x = Mat::<f64>::zeros(n1, 1);
    for _ in 0..TLS_STEPS {
        matmul(
            x.as_mut(),
            faer::Accum::Replace,
            t,
            a.as_ref(),
            1.0,
            Par::Seq,
        );
        solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
        solve_upper_triangular_in_place(l.transpose(), x.as_mut(), Par::Seq);
        let scale = x[(n1 - 1, 0)];
        if !(scale.is_finite() && scale != 0.0) {
            return;
        }
        let (mut change, mut norm) = (0.0, 0.0);
        for i in 0..n1 {
            let v = x[(i, 0)] / scale;
            change += (v - a[(i, 0)]).powi(2);
            norm += v * v;
            a[(i, 0)] = v;
        }
        if change <= 1e-20 * norm {
            return;
        }
    }
}

/// Evaluate the numerators `B_o` (into `b_out`) and the derivative `A′` at
/// `z`, all scaled by `z^{−n}` when `|z| > 1` (through the reversed
/// polynomials in `w = 1/z`: `z^{−n} B(z) = B̂(w)`, `z^{−n} A′(z) = w (n Q(w) −
/// w Q′(w))`), so that ratios `B_o/A′` are exact and `zⁿ` never overflows.
#[inline(always)]
fn numerators_and_derivative(
    b: &[Vec<f64>],
    a: &[f64],
    z: Complex64,
    b_out: &mut [Complex64],
) -> Complex64 {
    let n = a.len() - 1;
    if z.norm_sqr() <= 1.0 {
        let mut p = Complex64::new(a[n], 0.0);
        let mut dp = Complex64::new(0.0, 0.0);
        for (o, bo) in b_out.iter_mut().enumerate() {
            *bo = Complex64::new(b[o][n], 0.0);
        }
        for j in (0..n).rev() {
            dp = dp * z + p;
            p = p * z + a[j];
            for (o, bo) in b_out.iter_mut().enumerate() {
                *bo = *bo * z + b[o][j];
            }
        }
        dp
    } else {
        let w = z.inv();
        let mut q = Complex64::new(a[0], 0.0);
        let mut dq = Complex64::new(0.0, 0.0);
        for (o, bo) in b_out.iter_mut().enumerate() {
            *bo = Complex64::new(b[o][0], 0.0);
        }
        for j in 1..=n {
            dq = dq * w + q;
            q = q * w + a[j];
            for (o, bo) in b_out.iter_mut().enumerate() {
                *bo = *bo * w + b[o][j];
            }
        }
        w * (q * n as f64 - w * dq)
    }
}
