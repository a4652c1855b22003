//! Modal superposition per circumferential harmonic, from a load-started
//! Lanczos basis, with a second-order static residual.
//!
//! For Hermitian positive definite K, M (one harmonic) and proportional
//! damping `D = c_K K + c_M M` (`c_K = 1 + iη + iωβ`, `c_M = iωα − ω²`):
//!
//! ```text
//! rᴴ D⁻¹ f = Σ_i a_i / (c_K λ_i + c_M) + s₁ / c_K − s₂ c_M / c_K²,
//! a_i = (rᴴφ_i)(φ_iᴴ f),   s₁ = rᴴK⁻¹f − Σ a_i/λ_i,   s₂ = rᴴK⁻¹MK⁻¹f − Σ a_i/λ_i²,
//! ```
//!
//! exact for the kept (M-normalised) Ritz pairs (λ_i, φ_i) and correct to
//! second order in ω²/λ for everything else (the static and the first mass
//! correction of the remainder). The Ritz pairs come from Lanczos on
//! `K⁻¹M` (M-inner product, full re-orthogonalisation) started at `K⁻¹f`,
//! grown until every Ritz value below the cut-off `λ_cut = (2π f_cut)²` has
//! converged (or the Krylov space is invariant, which makes the result exact).
//! One sparse Cholesky of K per harmonic replaces one LU per frequency.

use crate::fe::assembly::SymbolicLlt;
use faer::{Col, ColRef, MatRef};
use num_complex::Complex64;

use crate::error::Result;
use crate::fe::assembly::{generalized_eigen_real, solve_llt, Damping, Pattern};

/// Modal data of one harmonic for one drive and several receivers.
#[derive(Debug, Clone)]
pub struct ModalTerms {
    /// Ritz eigenvalues λ_i = ω_i² (rad²/s²).
    pub lambda: Vec<f64>,
    /// Per receiver: modal coefficients a_i = (rᴴφ_i)(φ_iᴴf).
    pub coeff: Vec<Vec<Complex64>>,
    /// Per receiver: static residual s₁.
    pub s1: Vec<Complex64>,
    /// Per receiver: mass-corrected residual s₂.
    pub s2: Vec<Complex64>,
}

impl ModalTerms {
    /// `rᴴ D(ω)⁻¹ f` for receiver `ri` (see the module docs). With `paired`,
    /// the sum with the conjugate-partner harmonic (coefficients → 2 Re).
    pub fn evaluate(&self, ri: usize, omega: f64, damping: &Damping, paired: bool) -> Complex64 {
        let (ck, cm) = damping.coefficients(omega);
        let f = |a: Complex64| {
            if paired {
                Complex64::new(2.0 * a.re, 0.0)
            } else {
                a
            }
        };
        let mut h = Complex64::new(0.0, 0.0);
        for (l, a) in self.lambda.iter().zip(&self.coeff[ri]) {
            h += f(*a) / (ck * l + cm);
        }
        h + f(self.s1[ri]) / ck - f(self.s2[ri]) * cm / (ck * ck)
    }
}

fn dot(a: &[Complex64], b: &[Complex64]) -> Complex64 {
    a.iter().zip(b).map(|(x, y)| x.conj() * y).sum()
}

/// Lanczos modal data of the Hermitian pencil (K, M) given on `pattern`.
#[allow(clippy::too_many_arguments)]
pub fn modal_terms(
    pattern: &Pattern,
    sym: &SymbolicLlt,
    k: &[Complex64],
    m: &[Complex64],
    drive: &[Complex64],
    receivers: &[Vec<Complex64>],
    lambda_cut: f64,
) -> Result<ModalTerms> {
    let n = pattern.n;
    let t0 = std::time::Instant::now();
    let llt = pattern.factor_llt(sym, k)?;
    let t_factor = t0.elapsed().as_secs_f64();
    let kinv = |x: &[Complex64]| {
        let mut y = x.to_vec();
        solve_llt(&llt, &mut y);
        y
    };
    let mv = |x: &[Complex64]| pattern.matvec(m, x);
    let x0 = kinv(drive);
    let mx0 = mv(&x0);
    let b0 = dot(&x0, &mx0).re.sqrt();
    let static_r: Vec<(Vec<Complex64>, Complex64, Complex64)> = receivers
        .iter()
        .map(|r| {
            // rᴴK⁻¹f and rᴴK⁻¹MK⁻¹f = (K⁻¹r)ᴴ M (K⁻¹f) (K Hermitian)
            let s1 = dot(r, &x0);
            let yr = kinv(r);
            let s2 = dot(&yr, &mx0);
            (r.clone(), s1, s2)
        })
        .collect();
    if b0 == 0.0 || !b0.is_finite() {
        return Ok(ModalTerms {
            lambda: vec![],
            coeff: vec![vec![]; receivers.len()],
            s1: static_r.iter().map(|s| s.1).collect(),
            s2: static_r.iter().map(|s| s.2).collect(),
        });
    }
    // Lanczos vectors V and M·V, column-major n × j
    let mut v: Vec<Complex64> = x0.iter().map(|x| x / b0).collect();
    let mut mvs: Vec<Complex64> = mx0.iter().map(|x| x / b0).collect();
    let (mut alpha, mut beta): (Vec<f64>, Vec<f64>) = (vec![], vec![]);
    let max_steps = n.min(600);
    let mut step_target = 24usize.min(max_steps);
    let (mut t_solve, mut t_orth) = (0.0, 0.0);
    loop {
        while alpha.len() < step_target {
            let j = alpha.len();
            let ts = std::time::Instant::now();
            let mut w = kinv(&mvs[j * n..(j + 1) * n]);
            t_solve += ts.elapsed().as_secs_f64();
            let ts = std::time::Instant::now();
            let a = dot(&mvs[j * n..(j + 1) * n], &w).re;
            // full re-orthogonalisation in the M-inner product, twice
            let cols = v.len() / n;
            let vm = MatRef::from_column_major_slice(&v, n, cols);
            let mvm = MatRef::from_column_major_slice(&mvs, n, cols);
            // (classical Gram–Schmidt, repeated only when the first pass removed
            // most of w: the DGKS criterion, with Euclidean norms)
            for pass in 0..2 {
                let before: f64 = w.iter().map(|x| x.norm_sqr()).sum();
                let wc = ColRef::from_slice(&w);
                let c: Col<Complex64> = mvm.adjoint() * wc;
                let corr: Col<Complex64> = vm * &c;
                for (wk, ck) in w.iter_mut().zip(corr.iter()) {
                    *wk -= ck;
                }
                let after: f64 = w.iter().map(|x| x.norm_sqr()).sum();
                if pass == 0 && after > 0.5 * before {
                    break;
                }
            }
            t_orth += ts.elapsed().as_secs_f64();
            alpha.push(a);
            let mw = mv(&w);
            let b = dot(&w, &mw).re.max(0.0).sqrt();
            if b <= 1e-13 * a.abs() || cols == n {
                beta.push(0.0);
                break;
            }
            beta.push(b);
            v.extend(w.iter().map(|x| x / b));
            mvs.extend(mw.iter().map(|x| x / b));
        }
        // Ritz values of the tridiagonal T (θ = 1/λ)
        let mlen = alpha.len();
        let mut t = vec![0.0; mlen * mlen];
        let mut id = vec![0.0; mlen * mlen];
        for i in 0..mlen {
            t[i * mlen + i] = alpha[i];
            id[i * mlen + i] = 1.0;
            if i + 1 < mlen {
                t[i * mlen + i + 1] = beta[i];
                t[(i + 1) * mlen + i] = beta[i];
            }
        }
        let (theta, s) = generalized_eigen_real(&t, &id, mlen, pattern.parallelism())?;
        let blast = *beta.last().unwrap_or(&0.0);
        let invariant = blast == 0.0;
        let tmax = theta.iter().cloned().fold(0.0, f64::max);
        let mut all_converged = true;
        for (i, &th) in theta.iter().enumerate() {
            if th <= 1e-14 * tmax {
                continue;
            }
            let lam = 1.0 / th;
            let err = (blast * s[i * mlen + mlen - 1]).abs() / th;
            if lam < lambda_cut && err > 1e-8 {
                all_converged = false;
            }
        }
        if invariant || all_converged || mlen >= max_steps {
            if std::env::var_os("TYREFIT_FE_DEBUG").is_some() {
                eprintln!(
                    "modal: n = {n}, Lanczos steps {mlen}, invariant {invariant}, converged {all_converged}, factor {t_factor:.3} s, solves {t_solve:.3} s, orth {t_orth:.3} s, total {:.3} s",
                    t0.elapsed().as_secs_f64()
                );
            }
            // Ritz vectors φ_i = V s_i; coefficients via projections
            let mut lambda = Vec::new();
            let mut coeff = vec![Vec::new(); receivers.len()];
            // V basis projections: φ_iᴴ f = Σ_j s_ji v_jᴴ f
            let vf: Vec<Complex64> = v.chunks(n).take(mlen).map(|vj| dot(vj, drive)).collect();
            let vr: Vec<Vec<Complex64>> = receivers
                .iter()
                .map(|r| v.chunks(n).take(mlen).map(|vj| dot(vj, r)).collect())
                .collect();
            for (i, &th) in theta.iter().enumerate() {
                if th <= 1e-14 * tmax {
                    continue;
                }
                let col = &s[i * mlen..(i + 1) * mlen];
                let pf: Complex64 = col.iter().zip(&vf).map(|(c, x)| x * *c).sum();
                lambda.push(1.0 / th);
                for (ri, vrr) in vr.iter().enumerate() {
                    let pr: Complex64 = col.iter().zip(vrr).map(|(c, x)| x * *c).sum();
                    coeff[ri].push(pr.conj() * pf);
                }
            }
            let s1 = static_r
                .iter()
                .enumerate()
                .map(|(ri, st)| {
                    st.1 - lambda
                        .iter()
                        .zip(&coeff[ri])
                        .map(|(l, a)| a / *l)
                        .sum::<Complex64>()
                })
                .collect();
            let s2 = static_r
                .iter()
                .enumerate()
                .map(|(ri, st)| {
                    st.2 - lambda
                        .iter()
                        .zip(&coeff[ri])
                        .map(|(l, a)| a / (l * l))
                        .sum::<Complex64>()
                })
                .collect();
            return Ok(ModalTerms {
                lambda,
                coeff,
                s1,
                s2,
            });
        }
        step_target = (step_target * 3 / 2 + 8).min(max_steps);
    }
}
