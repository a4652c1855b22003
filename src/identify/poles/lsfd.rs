//! Least-squares frequency-domain (LSFD) estimate of the modal constants and
//! residual terms with the poles fixed (`docs/poles.md §7`).
//!
//! For an FRF of quantity `q` (the power of `iω` relative to receptance:
//! receptance 0, mobility 1, accelerance 2) the model is
//!
//! ```text
//! X(ω) = (iω)^q · [ Σ_m ( r_m/(iω − s_m) + r̄_m/(iω − s̄_m) ) + LR/ω² + UR ]
//! ```
//!
//! — the receptance partial fractions times `(iω)^q`, so the modal constants
//! `r_m` (m/(N s)), the lower residual `LR` (m/(N s²), the mass line of the
//! modes below the band: `LR ≈ −1/m_eff`) and the upper residual `UR` (m/N,
//! the stiffness line of the modes above it) are the same whichever quantity
//! the data hold. The unknowns `Re r_m, Im r_m, Re LR, Im LR, Re UR, Im UR`
//! enter linearly; stacking the real and imaginary parts of all K lines gives
//! a `2K × (2M + 4)` real least-squares problem whose matrix is the same for
//! every FRF, solved once by Householder QR (faer) after scaling every column
//! to unit norm.

use faer::{Conj, Mat, Par};
use num_complex::Complex64;

use crate::error::{Error, Result};

/// The LSFD estimate for a set of FRFs.
#[derive(Debug, Clone, PartialEq)]
pub struct LsfdFit {
    /// Modal constants `r[o][m]` (receptance form, m/(N s)), FRF o, mode m.
    pub modal_constants: Vec<Vec<Complex64>>,
    /// Lower residual `LR` per FRF (receptance form, `+LR/ω²`), m/(N s²); zero when not fitted.
    pub lower_residual: Vec<Complex64>,
    /// Upper residual `UR` per FRF (receptance form), m/N; zero when not fitted.
    pub upper_residual: Vec<Complex64>,
    /// Reconstructed FRFs in the fitted quantity, on the fitted lines.
    pub reconstructed: Vec<Vec<Complex64>>,
}

/// The complex basis functions of one line: modal pairs, then LR, then UR.
fn basis(omega: f64, q: i32, poles: &[Complex64], lower: bool, upper: bool) -> Vec<Complex64> {
    let iw = Complex64::new(0.0, omega);
    let g = iw.powi(q);
    let i = Complex64::new(0.0, 1.0);
    let mut c = Vec::with_capacity(2 * poles.len() + 4);
    for s in poles {
        let u = (iw - s).inv();
        let v = (iw - s.conj()).inv();
        c.push(g * (u + v));
        c.push(g * i * (u - v));
    }
    if lower {
        let w2 = g / (omega * omega);
        c.push(w2);
        c.push(i * w2);
    }
    if upper {
        c.push(g);
        c.push(i * g);
    }
    c
}

/// Fit the modal constants of `poles` (rad/s, one of each conjugate pair) and
/// the chosen residual terms to FRFs of quantity power `q` on the grid
/// `frequency_hz` (> 0).
pub fn fit(
    frequency_hz: &[f64],
    frfs: &[Vec<Complex64>],
    q: i32,
    poles: &[Complex64],
    lower: bool,
    upper: bool,
) -> Result<LsfdFit> {
    let k = frequency_hz.len();
    let no = frfs.len();
    let cols = 2 * poles.len() + 2 * lower as usize + 2 * upper as usize;
    let zero = Complex64::new(0.0, 0.0);
    if cols == 0 {
        return Ok(LsfdFit {
            modal_constants: vec![Vec::new(); no],
            lower_residual: vec![zero; no],
            upper_residual: vec![zero; no],
            reconstructed: vec![vec![zero; k]; no],
        });
    }
    if 2 * k < cols {
        return Err(Error::fit(
            None,
            format!(
                "LSFD: {k} lines cannot determine {} modal constants and residual terms",
                cols / 2
            ),
        ));
    }
    let two_pi = 2.0 * std::f64::consts::PI;
    let rows_c: Vec<Vec<Complex64>> = frequency_hz
        .iter()
        .map(|f| basis(two_pi * f, q, poles, lower, upper))
        .collect();
    let mut a = Mat::<f64>::from_fn(2 * k, cols, |r, c| {
        if r < k {
            rows_c[r][c].re
        } else {
            rows_c[r - k][c].im
        }
    });
    let mut colscale = vec![0.0; cols];
    for (c, sc) in colscale.iter_mut().enumerate() {
        let n = (0..2 * k).map(|r| a[(r, c)].powi(2)).sum::<f64>().sqrt();
        *sc = if n > 0.0 { 1.0 / n } else { 1.0 };
        for r in 0..2 * k {
            a[(r, c)] *= *sc;
        }
    }
    let b = Mat::<f64>::from_fn(2 * k, no, |r, o| {
        if r < k {
            frfs[o][r].re
        } else {
            frfs[o][r - k].im
        }
    });
    let x = lstsq(a, b);
    let mut modal_constants = Vec::with_capacity(no);
    let mut lower_residual = Vec::with_capacity(no);
    let mut upper_residual = Vec::with_capacity(no);
    let mut reconstructed = Vec::with_capacity(no);
    for o in 0..no {
        let coef: Vec<f64> = (0..cols).map(|c| x[(c, o)] * colscale[c]).collect();
        if !coef.iter().all(|v| v.is_finite()) {
            return Err(Error::fit(
                None,
                "LSFD: the least-squares problem is singular (two selected poles coincide?)",
            ));
        }
        let pair = |j: usize| Complex64::new(coef[2 * j], coef[2 * j + 1]);
        modal_constants.push((0..poles.len()).map(pair).collect());
        let mut j = poles.len();
        lower_residual.push(if lower {
            j += 1;
            pair(j - 1)
        } else {
            zero
        });
        upper_residual.push(if upper { pair(j) } else { zero });
        reconstructed.push(
            rows_c
                .iter()
                .map(|row| {
                    row.iter()
                        .zip(&coef)
                        .map(|(c, v)| c * *v)
                        .sum::<Complex64>()
                })
                .collect(),
        );
    }
    Ok(LsfdFit {
        modal_constants,
        lower_residual,
        upper_residual,
        reconstructed,
    })
}

/// Least-squares solution of `a x = b` (`a` tall, full column rank) by
/// Householder QR (faer, sequential); the first `a.ncols()` rows of the result.
fn lstsq(mut a: Mat<f64>, mut b: Mat<f64>) -> Mat<f64> {
    use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
    use faer::linalg::qr::no_pivoting::{factor, solve};
    let (m, n) = (a.nrows(), a.ncols());
    let bs = factor::recommended_block_size::<f64>(m, n);
    let mut q_coeff = Mat::<f64>::zeros(bs, n.min(m));
    let mut mem = MemBuffer::new(StackReq::any_of(&[
        factor::qr_in_place_scratch::<f64>(m, n, bs, Par::Seq, Default::default()),
        solve::solve_lstsq_in_place_scratch::<f64>(m, n, bs, b.ncols(), Par::Seq),
    ]));
    factor::qr_in_place(
        a.as_mut(),
        q_coeff.as_mut(),
        Par::Seq,
        MemStack::new(&mut mem),
        Default::default(),
    );
    solve::solve_lstsq_in_place_with_conj(
        a.as_ref(),
        q_coeff.as_ref(),
        a.as_ref(),
        Conj::No,
        b.as_mut(),
        Par::Seq,
        MemStack::new(&mut mem),
    );
    b.truncate(n, b.ncols());
    b
}

/// Relative RMS error `‖X̂ − X‖ / ‖X‖` over the lines.
pub fn relative_error(data: &[Complex64], model: &[Complex64]) -> f64 {
    let num: f64 = data
        .iter()
        .zip(model)
        .map(|(d, m)| (d - m).norm_sqr())
        .sum();
    let den: f64 = data.iter().map(|d| d.norm_sqr()).sum();
    (num / den).sqrt()
}

/// RMS level difference `sqrt(mean (20 log10 |X̂/X|)²)` in dB over the lines
/// where both are non-zero (the same in every quantity).
pub fn level_error_db(data: &[Complex64], model: &[Complex64]) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (d, m) in data.iter().zip(model) {
        let (a, b) = (d.norm(), m.norm());
        if a > 0.0 && b > 0.0 {
            s += (20.0 * (b / a).log10()).powi(2);
            n += 1;
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        (s / n as f64).sqrt()
    }
}
