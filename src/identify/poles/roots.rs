//! Roots of the LSCF denominator `A(z) = Σ_{j=0..n} a_j z^j` (real
//! coefficients, `a_n ≠ 0`).
//!
//! Two solvers with the same contract (all `n` roots, in no particular order):
//!
//! - [`companion_roots`]: the eigenvalues of the companion matrix
//!   `C = [−a_{n−1}/a_n … −a_0/a_n; I_{n−1} 0]` (`det(zI − C) = A(z)/a_n`),
//!   by faer's real Schur decomposition (Hessenberg reduction + multishift QR,
//!   ~10 n³ flops). Backward stable for `C`; used for the first order of a
//!   sweep, as the fallback, and as the reference in the tests.
//! - [`aberth_roots`]: the Aberth–Ehrlich simultaneous iteration
//!   `z_i ← z_i − N_i / (1 − N_i Σ_{j≠i} 1/(z_i − z_j))`, `N_i = A(z_i)/A′(z_i)`
//!   (cubically convergent for simple roots; Bini 1996, as in MPSolve), O(n²)
//!   per sweep. An LSCF order sweep calls it with the previous order's roots as
//!   the start, so a handful of sweeps suffice and a whole stabilisation
//!   diagram costs O(N³) instead of the O(N⁴) of one eigenvalue problem per
//!   order. A root is frozen once its computed residual is at the rounding
//!   level of the evaluation, `|A(z)| ≤ 4(n+1) ε Σ|a_j||z|^j` (the bound of
//!   Horner's rule, so the root is exact for coefficients perturbed by a few
//!   ε relative, a backward error no worse than the companion matrix's).
//!   When that does not happen for every root within the sweep limit, the
//!   caller falls back to [`companion_roots`].
//!
//! For `|z| > 1` both `A` and `A′` are evaluated through the reversed
//! polynomial in `w = 1/z`, `A(z) = zⁿ Q(w)`, `Q(w) = Σ_m a_{n−m} w^m`, so
//! that `zⁿ` never overflows: `A/A′ = z Q / (n Q − w Q′)`.

use num_complex::Complex64;

use crate::error::{Error, Result};

/// Eigenvalues of the companion matrix of `A(z) = Σ a_j z^j` (faer real Schur).
/// `a` holds `a_0 … a_n`, `a_n ≠ 0`, all finite.
pub fn companion_roots(a: &[f64]) -> Result<Vec<Complex64>> {
    let n = a.len().saturating_sub(1);
    if n == 0 {
        return Ok(Vec::new());
    }
    let an = a[n];
    if !(an != 0.0 && a.iter().all(|v| v.is_finite())) {
        return Err(Error::fit(
            None,
            "LSCF denominator has a zero leading or a non-finite coefficient",
        ));
    }
    let c = faer::Mat::<f64>::from_fn(n, n, |i, j| {
        if i == 0 {
            -a[n - 1 - j] / an
        } else if i == j + 1 {
            1.0
        } else {
            0.0
        }
    });
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{evd_real, evd_scratch, ComputeEigenvectors};
    use faer::Par;
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    let mut mem = MemBuffer::new(evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        Par::Seq,
        Default::default(),
    ));
    evd_real(
        c.as_ref(),
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    )
    .map_err(|e| {
        Error::fit(
            None,
            format!("eigenvalues of the degree-{n} LSCF companion matrix did not converge ({e:?})"),
        )
    })?;
    Ok(s_re
        .column_vector()
        .iter()
        .zip(s_im.column_vector().iter())
        .map(|(re, im)| Complex64::new(*re, *im))
        .collect())
}

/// Newton ratios `A(z_k)/A′(z_k)` of a batch of points and whether each
/// residual is at the rounding level (see the module notes), the points given
/// as `(Re, Im)` arrays `x` (`z` itself for `|z| ≤ 1`, `w = 1/z` with
/// `reversed` for `|z| > 1`). Horner's rule runs across the batch so that the
/// points' evaluations overlap (one dependent chain per point is latency
/// bound).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn batch_ratios(
    a: &[f64],
    abs_a: &[f64],
    reversed: bool,
    xr: &[f64],
    xi: &[f64],
    gamma: f64,
    out_r: &mut [f64],
    out_i: &mut [f64],
    small: &mut [bool],
) {
    let n = a.len() - 1;
    let m = xr.len();
    let mut pr = vec![0.0; m];
    let mut pi = vec![0.0; m];
    let mut dr = vec![0.0; m];
    let mut di = vec![0.0; m];
    let mut bd = vec![0.0; m];
    let rad: Vec<f64> = xr
        .iter()
        .zip(xi)
        .map(|(r, i)| (r * r + i * i).sqrt())
        .collect();
    let coef = |j: usize| if reversed { j } else { n - j };
    let c0 = coef(0);
    pr.fill(a[c0]);
    bd.fill(abs_a[c0]);
    for j in 1..=n {
        let c = coef(j);
        let (aj, bj) = (a[c], abs_a[c]);
        for k in 0..m {
            let (x, y) = (xr[k], xi[k]);
            // dp = dp·x + p
            let ndr = dr[k] * x - di[k] * y + pr[k];
            let ndi = dr[k] * y + di[k] * x + pi[k];
            // p = p·x + a_j
            let npr = pr[k] * x - pi[k] * y + aj;
            let npi = pr[k] * y + pi[k] * x;
            dr[k] = ndr;
            di[k] = ndi;
            pr[k] = npr;
            pi[k] = npi;
            bd[k] = bd[k] * rad[k] + bj;
        }
    }
    for k in 0..m {
        let p = Complex64::new(pr[k], pi[k]);
        let dp = Complex64::new(dr[k], di[k]);
        let x = Complex64::new(xr[k], xi[k]);
        let ratio = if reversed {
            // A/A′ = z Q/(n Q − w Q′), z = 1/w
            p / (x * (p * n as f64 - x * dp))
        } else {
            p / dp
        };
        out_r[k] = ratio.re;
        out_i[k] = ratio.im;
        small[k] = p.norm_sqr() <= (gamma * bd[k]).powi(2);
    }
}

/// `Σ_j 1/(a − b_j)` for `a = ar + i ai` and the points `(br_j, bi_j)`, in
/// four interleaved partial sums (so that the loop vectorises).
#[inline(always)]
fn inverse_sum(ar: f64, ai: f64, br: &[f64], bi: &[f64]) -> (f64, f64) {
    let mut sr = [0.0; 4];
    let mut si = [0.0; 4];
    let cr = br.chunks_exact(4);
    let ci = bi.chunks_exact(4);
    let (tr, ti) = (cr.remainder(), ci.remainder());
    for (xr, xi) in cr.zip(ci) {
        for l in 0..4 {
            let (dr, di) = (ar - xr[l], ai - xi[l]);
            let inv = 1.0 / (dr * dr + di * di);
            sr[l] += dr * inv;
            si[l] -= di * inv;
        }
    }
    for (xr, xi) in tr.iter().zip(ti) {
        let (dr, di) = (ar - xr, ai - xi);
        let inv = 1.0 / (dr * dr + di * di);
        sr[0] += dr * inv;
        si[0] -= di * inv;
    }
    (
        (sr[0] + sr[1]) + (sr[2] + sr[3]),
        (si[0] + si[1]) + (si[2] + si[3]),
    )
}

/// A root whose Aberth step was below this (relative to the root) is taken as
/// converged: near a simple root the iteration is cubic, so the error after
/// the step is of the order of the step cubed.
const FINAL_STEP: f64 = 1e-6;

/// Refine `z` (one start per root, `z.len() == a.len() − 1`) to the roots of
/// `A(z) = Σ a_j z^j` by Aberth–Ehrlich sweeps (Jacobi form: every active
/// root is corrected with the approximations of the previous sweep). A root
/// leaves the active set when its residual is at the rounding level or its
/// step was below `FINAL_STEP` relative. Returns the number of sweeps, or
/// None when some root was still active after `max_sweeps`, a step was not
/// finite, or the roots do not sum to `−a_{n−1}/a_n` (to 1e-6 of `Σ|z_k|`).
pub fn aberth_roots(a: &[f64], z: &mut [Complex64], max_sweeps: usize) -> Option<usize> {
    struct Op<'a>(&'a [f64], &'a mut [Complex64], usize);
    impl pulp::WithSimd for Op<'_> {
        type Output = Option<usize>;
        #[inline(always)]
        fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
            aberth_impl(self.0, self.1, self.2)
        }
    }
    pulp::Arch::new().dispatch(Op(a, z, max_sweeps))
}

#[inline(always)]
fn aberth_impl(a: &[f64], z: &mut [Complex64], max_sweeps: usize) -> Option<usize> {
    let n = a.len().checked_sub(1)?;
    if z.len() != n || a[n] == 0.0 || !a.iter().all(|v| v.is_finite()) {
        return None;
    }
    if n == 0 {
        return Some(0);
    }
    let gamma = 4.0 * (n as f64 + 1.0) * f64::EPSILON;
    let abs_a: Vec<f64> = a.iter().map(|v| v.abs()).collect();
    let mut zr: Vec<f64> = z.iter().map(|v| v.re).collect();
    let mut zi: Vec<f64> = z.iter().map(|v| v.im).collect();
    let mut active: Vec<usize> = (0..n).collect();
    let mut steps: Vec<(usize, Complex64)> = Vec::with_capacity(n);
    let (mut xr, mut xi, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    let (mut nr, mut ni, mut small) = (Vec::new(), Vec::new(), Vec::new());
    for sweep in 1..=max_sweeps {
        steps.clear();
        for reversed in [false, true] {
            xr.clear();
            xi.clear();
            idx.clear();
            for &k in &active {
                let r2 = zr[k] * zr[k] + zi[k] * zi[k];
                if (r2 > 1.0) == reversed {
                    if reversed {
                        xr.push(zr[k] / r2);
                        xi.push(-zi[k] / r2);
                    } else {
                        xr.push(zr[k]);
                        xi.push(zi[k]);
                    }
                    idx.push(k);
                }
            }
            let m = idx.len();
            if m == 0 {
                continue;
            }
            nr.resize(m, 0.0);
            ni.resize(m, 0.0);
            small.resize(m, false);
            batch_ratios(
                a, &abs_a, reversed, &xr, &xi, gamma, &mut nr, &mut ni, &mut small,
            );
            for t in 0..m {
                let k = idx[t];
                if small[t] {
                    steps.push((k, Complex64::new(0.0, 0.0)));
                    continue;
                }
                let (ar, ai) = (zr[k], zi[k]);
                let (r0, i0) = inverse_sum(ar, ai, &zr[..k], &zi[..k]);
                let (r1, i1) = inverse_sum(ar, ai, &zr[k + 1..], &zi[k + 1..]);
                let ratio = Complex64::new(nr[t], ni[t]);
                let sum = Complex64::new(r0 + r1, i0 + i1);
                let step = ratio / (Complex64::new(1.0, 0.0) - ratio * sum);
                if !(step.re.is_finite() && step.im.is_finite()) {
                    return None;
                }
                steps.push((k, step));
            }
        }
        active.clear();
        for &(k, step) in &steps {
            if step.re == 0.0 && step.im == 0.0 {
                continue; // converged: residual at the rounding level
            }
            zr[k] -= step.re;
            zi[k] -= step.im;
            // cubic convergence: after a step below FINAL_STEP the error is
            // below its cube, i.e. at the rounding level
            if step.norm_sqr() > FINAL_STEP * FINAL_STEP * (zr[k] * zr[k] + zi[k] * zi[k]) {
                active.push(k);
            }
        }
        if active.is_empty() {
            // Vieta: Σ z_k = −a_{n−1}/a_n. Two approximations caught by one
            // root (and another root missed) would break it.
            let (sr, si) = (zr.iter().sum::<f64>(), zi.iter().sum::<f64>());
            let scale: f64 = zr.iter().zip(&zi).map(|(r, i)| r.hypot(*i)).sum();
            let target = -a[n - 1] / a[n];
            if (sr - target).hypot(si) > 1e-6 * scale.max(target.abs()) {
                return None;
            }
            for (k, v) in z.iter_mut().enumerate() {
                *v = Complex64::new(zr[k], zi[k]);
            }
            return Some(sweep);
        }
    }
    None
}

/// Starting points for the roots of a degree-`n` polynomial from the
/// `previous` order's roots (degree `n − 2`, or any fewer): the previous roots,
/// plus new pairs near the circle of the previous roots' median radius in the
/// middle of the widest angular gaps of the lower half plane (where the
/// positive-frequency poles `arg z ∈ (−π, 0)` live) and near its mirror image,
/// a real root for an odd remainder. Coincident starts are separated by a relative 1e-7.
pub fn warm_start(previous: &[Complex64], n: usize) -> Vec<Complex64> {
    let mut z: Vec<Complex64> = previous.iter().take(n).copied().collect();
    let mut radii: Vec<f64> = z.iter().map(|v| v.norm()).collect();
    radii.sort_by(f64::total_cmp);
    let radius = if radii.is_empty() {
        1.0
    } else {
        radii[radii.len() / 2].clamp(0.5, 2.0)
    };
    while z.len() + 2 <= n {
        // angles of the lower-half-plane roots, as positive numbers in [0, π]
        let mut ang: Vec<f64> = z
            .iter()
            .filter(|v| v.im <= 0.0)
            .map(|v| (-v.arg()).clamp(0.0, std::f64::consts::PI))
            .collect();
        ang.push(0.0);
        ang.push(std::f64::consts::PI);
        ang.sort_by(f64::total_cmp);
        let (mut best, mut at) = (-1.0, 0.5 * std::f64::consts::PI);
        for w in ang.windows(2) {
            if w[1] - w[0] > best {
                best = w[1] - w[0];
                at = 0.5 * (w[0] + w[1]);
            }
        }
        // a pair that is not exactly conjugate: a symmetric start stays
        // symmetric under Jacobi sweeps of a real polynomial, and could not
        // split into two real roots
        z.push(Complex64::from_polar(radius, -at));
        z.push(Complex64::from_polar(0.9 * radius, 0.9 * at));
    }
    if z.len() < n {
        z.push(Complex64::new(radius, 0.0));
    }
    // Aberth needs distinct starts (the previous roots are distinct already)
    let old = previous.len().min(n);
    for i in old.max(1)..z.len() {
        for j in 0..i {
            if (z[i] - z[j]).norm_sqr() <= 1e-24 * z[i].norm_sqr().max(1.0) {
                z[i] *= Complex64::from_polar(1.0 + 1e-7 * i as f64, 1e-7 * i as f64);
            }
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Coefficients (low → high) of Π (z − r_k) for conjugate-closed real roots.
    fn poly_from_roots(roots: &[Complex64]) -> Vec<f64> {
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for r in roots {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (j, cj) in c.iter().enumerate() {
                next[j + 1] += cj;
                next[j] -= cj * r;
            }
            c = next;
        }
        c.iter().map(|v| v.re).collect()
    }

    fn matched(a: &[Complex64], b: &[Complex64]) -> f64 {
        // largest distance from a root of `a` to the nearest of `b`
        a.iter()
            .map(|x| {
                b.iter()
                    .map(|y| (x - y).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn both_solvers_find_known_roots() {
        let mut roots = Vec::new();
        for k in 0..9 {
            let r = Complex64::from_polar(1.0 + 0.01 * k as f64, -0.3 - 0.3 * k as f64);
            roots.push(r);
            roots.push(r.conj());
        }
        roots.push(Complex64::new(-0.7, 0.0));
        let a = poly_from_roots(&roots);
        let c = companion_roots(&a).unwrap();
        assert!(matched(&roots, &c) < 1e-9, "{}", matched(&roots, &c));
        let mut z = warm_start(&[], roots.len());
        let sweeps = aberth_roots(&a, &mut z, 200).expect("converges");
        assert!(sweeps < 200);
        assert!(matched(&roots, &z) < 1e-9, "{}", matched(&roots, &z));
        assert!(matched(&z, &roots) < 1e-9);
    }

    #[test]
    fn warm_start_from_a_lower_degree_converges_fast() {
        let mut roots = Vec::new();
        for k in 0..20 {
            let r = Complex64::from_polar(1.02, -0.1 - 0.15 * k as f64);
            roots.push(r);
            roots.push(r.conj());
        }
        let a = poly_from_roots(&roots);
        // previous order: the same roots but two, slightly moved
        let prev: Vec<Complex64> = roots[2..]
            .iter()
            .map(|r| r * Complex64::from_polar(1.0 + 1e-3, 1e-3))
            .collect();
        let mut z = warm_start(&prev, roots.len());
        assert_eq!(z.len(), roots.len());
        let sweeps = aberth_roots(&a, &mut z, 100).expect("converges");
        assert!(sweeps <= 12, "{sweeps} sweeps");
        // the coefficients, expanded in floating point, hold the intended
        // roots to ~1e-8 only; both solvers agree on the roots they hold
        let c = companion_roots(&a).unwrap();
        assert!(
            matched(&c, &z) < 1e-12 && matched(&z, &c) < 1e-12,
            "{}",
            matched(&c, &z)
        );
        assert!(matched(&roots, &z) < 1e-6);
    }

    #[test]
    fn two_starts_on_one_root_are_refused() {
        let roots = [
            Complex64::new(0.5, -0.5),
            Complex64::new(0.5, 0.5),
            Complex64::new(-0.8, 0.0),
            Complex64::new(1.3, 0.0),
        ];
        let a = poly_from_roots(&roots);
        // both first starts sit on the root 0.5 − 0.5i: each has a rounding-level
        // residual at once, and the root 0.5 + 0.5i would be missed
        let mut z = vec![
            roots[0],
            roots[0] * (1.0 + 1e-16),
            Complex64::new(-1.0, 0.1),
            Complex64::new(1.0, 0.2),
        ];
        assert_eq!(aberth_roots(&a, &mut z, 100), None);
        let mut z = warm_start(&[], 4);
        assert!(aberth_roots(&a, &mut z, 100).is_some());
        assert!(matched(&roots, &z) < 1e-12);
    }

    #[test]
    fn huge_and_tiny_roots_do_not_overflow() {
        // roots 1e-3 and 1e3 in a degree-60 polynomial (1e3^60 = 1e180 fits; the
        // reversed evaluation keeps |Q| moderate)
        let mut roots = vec![Complex64::new(1e-3, 0.0), Complex64::new(1e3, 0.0)];
        for k in 0..29 {
            let r = Complex64::from_polar(1.0, -0.1 * (k + 1) as f64);
            roots.push(r);
            roots.push(r.conj());
        }
        let a = poly_from_roots(&roots);
        let mut z = warm_start(&[], roots.len());
        aberth_roots(&a, &mut z, 500).expect("converges");
        assert!(z.iter().all(|v| v.re.is_finite() && v.im.is_finite()));
        for r in [roots[0], roots[1]] {
            let d = z
                .iter()
                .map(|y| (r - y).norm() / r.norm())
                .fold(1.0, f64::min);
            assert!(d < 1e-10, "root {r}: {d}");
        }
        let c = companion_roots(&a).unwrap();
        let rel = |x: &[Complex64], y: &[Complex64]| {
            x.iter()
                .map(|p| {
                    y.iter()
                        .map(|q| (p - q).norm() / p.norm())
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
        };
        assert!(rel(&z, &c) < 1e-8 && rel(&c, &z) < 1e-8, "{}", rel(&z, &c));
    }
}
