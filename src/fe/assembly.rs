//! Degree-of-freedom numbering, sparse patterns and the complex sparse LU
//! shared by the three solvers.
//!
//! Matrices are assembled into a fixed compressed-column pattern (duplicates
//! summed), so that one symbolic LU factorisation (faer `SymbolicLu`) serves
//! every frequency and every circumferential harmonic.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::Mat;
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::fe::mesh::Mesh2d;

/// Free DOF numbers of the cross-section nodes: `dof[node][c]` for the
/// components c = 0 (r), 1 (θ), 2 (z); `None` when clamped.
#[derive(Debug, Clone)]
pub struct DofMap {
    /// Per node, per component.
    pub dof: Vec<[Option<usize>; 3]>,
    /// Number of free DOFs.
    pub count: usize,
}

impl DofMap {
    /// Number the unclamped node components in node order.
    pub fn new(mesh: &Mesh2d) -> Self {
        let mut count = 0;
        let dof = mesh
            .clamped
            .iter()
            .map(|&c| {
                if c {
                    [None; 3]
                } else {
                    let d = [Some(count), Some(count + 1), Some(count + 2)];
                    count += 3;
                    d
                }
            })
            .collect();
        DofMap { dof, count }
    }
}

/// A square compressed-column sparsity pattern.
#[derive(Debug, Clone)]
pub struct Pattern {
    /// Dimension.
    pub n: usize,
    symbolic: SymbolicSparseColMat<usize>,
}

impl Pattern {
    /// Pattern holding every `(row, col)` pair given (duplicates merged).
    pub fn new(n: usize, mut pairs: Vec<(usize, usize)>) -> Result<Self> {
        // sort by column, then row
        pairs.sort_unstable_by_key(|&(r, c)| (c, r));
        pairs.dedup();
        let mut col_ptr = vec![0usize; n + 1];
        for &(_, c) in &pairs {
            col_ptr[c + 1] += 1;
        }
        for j in 0..n {
            col_ptr[j + 1] += col_ptr[j];
        }
        let row_idx: Vec<usize> = pairs.iter().map(|&(r, _)| r).collect();
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        Ok(Pattern { n, symbolic })
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// Storage position of entry (row, col); panics only on a programming
    /// error (an entry outside the pattern).
    pub fn position(&self, row: usize, col: usize) -> usize {
        let cp = self.symbolic.col_ptr();
        let rows = &self.symbolic.row_idx()[cp[col]..cp[col + 1]];
        match rows.binary_search(&row) {
            Ok(i) => cp[col] + i,
            Err(_) => panic!("entry ({row}, {col}) outside the assembled pattern"),
        }
    }

    /// The symbolic LU of this pattern (computed once, reused).
    pub fn symbolic_lu(&self) -> Result<SymbolicLu<usize>> {
        SymbolicLu::try_new(self.symbolic.as_ref())
            .map_err(|e| Error::fe_solver(format!("sparse LU (symbolic) failed: {e:?}")))
    }

    /// Matrix–vector product `y = A x` for values on this pattern.
    pub fn matvec(&self, values: &[Complex64], x: &[Complex64]) -> Vec<Complex64> {
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        let mut y = vec![Complex64::new(0.0, 0.0); self.n];
        for j in 0..self.n {
            for p in cp[j]..cp[j + 1] {
                y[ri[p]] += values[p] * x[j];
            }
        }
        y
    }

    /// Dense copy of real values on this pattern (row-major), for small
    /// eigenproblems.
    pub fn to_dense(&self, values: &[f64]) -> Vec<f64> {
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        let mut d = vec![0.0; self.n * self.n];
        for j in 0..self.n {
            for p in cp[j]..cp[j + 1] {
                d[ri[p] * self.n + j] += values[p];
            }
        }
        d
    }

    /// Dense copy of complex values (row-major).
    pub fn to_dense_complex(&self, values: &[Complex64]) -> Vec<Complex64> {
        let cp = self.symbolic.col_ptr();
        let ri = self.symbolic.row_idx();
        let mut d = vec![Complex64::new(0.0, 0.0); self.n * self.n];
        for j in 0..self.n {
            for p in cp[j]..cp[j + 1] {
                d[ri[p] * self.n + j] += values[p];
            }
        }
        d
    }

    /// The symbolic Cholesky of this pattern (lower triangle, AMD ordering).
    pub fn symbolic_llt(&self) -> Result<SymbolicLlt<usize>> {
        SymbolicLlt::try_new(self.symbolic.as_ref(), faer::Side::Lower)
            .map_err(|e| Error::fe_solver(format!("sparse Cholesky (symbolic) failed: {e:?}")))
    }

    /// Cholesky `LLᴴ` of Hermitian positive definite `values` on this pattern.
    pub fn factor_llt(
        &self,
        sym: &SymbolicLlt<usize>,
        values: &[Complex64],
    ) -> Result<Llt<usize, Complex64>> {
        let a = SparseColMatRef::new(self.symbolic.as_ref(), values);
        Llt::try_new_with_symbolic(sym.clone(), a, faer::Side::Lower).map_err(|e| {
            Error::fe_solver(format!(
                "stiffness not positive definite (is the tyre clamped at the beads?): {e:?}"
            ))
        })
    }

    /// Factorise `values` (on this pattern) with the given symbolic LU.
    pub fn factor(
        &self,
        sym: &SymbolicLu<usize>,
        values: &[Complex64],
    ) -> Result<Lu<usize, Complex64>> {
        let a = SparseColMatRef::new(self.symbolic.as_ref(), values);
        Lu::try_new_with_symbolic(sym.clone(), a).map_err(|e| {
            Error::fe_solver(format!(
                "sparse LU failed (singular dynamic stiffness?): {e:?}"
            ))
        })
    }
}

/// Solve `A x = b` with a factorisation (b overwritten by x).
pub fn solve(lu: &Lu<usize, Complex64>, b: &mut [Complex64]) {
    let n = b.len();
    let mut m = Mat::<Complex64>::from_fn(n, 1, |i, _| b[i]);
    lu.solve_in_place(m.as_mut());
    for (i, v) in b.iter_mut().enumerate() {
        *v = m[(i, 0)];
    }
}

/// Solve `A x = b` with a Cholesky factorisation (b overwritten by x).
pub fn solve_llt(llt: &Llt<usize, Complex64>, b: &mut [Complex64]) {
    let n = b.len();
    let mut m = Mat::<Complex64>::from_fn(n, 1, |i, _| b[i]);
    llt.solve_in_place(m.as_mut());
    for (i, v) in b.iter_mut().enumerate() {
        *v = m[(i, 0)];
    }
}

/// Solve `Aᵀ x = b` with a factorisation (b overwritten by x).
pub fn solve_transpose(lu: &Lu<usize, Complex64>, b: &mut [Complex64]) {
    let n = b.len();
    let mut m = Mat::<Complex64>::from_fn(n, 1, |i, _| b[i]);
    lu.solve_transpose_in_place(m.as_mut());
    for (i, v) in b.iter_mut().enumerate() {
        *v = m[(i, 0)];
    }
}

/// Proportional damping and structural loss factor.
///
/// Dynamic stiffness `D(ω) = (1 + iη + iωβ) K + (iωα − ω²) M`, i.e.
/// `C = αM + βK` (SPEC §0; modal damping ratio `ξ = α/(2ω) + βω/2`) plus a
/// hysteretic loss factor η on the stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    /// Mass-proportional coefficient α, 1/s (paper: 14.4).
    pub alpha_per_s: f64,
    /// Stiffness-proportional coefficient β, s (paper: 8e-5).
    pub beta_s: f64,
    /// Structural loss factor η (paper: 0).
    pub loss_factor: f64,
}

impl Default for Damping {
    fn default() -> Self {
        Damping {
            alpha_per_s: 14.4,
            beta_s: 8e-5,
            loss_factor: 0.0,
        }
    }
}

impl Damping {
    /// Coefficients `(cK, cM)` with `D = cK K + cM M` at angular frequency ω.
    pub fn coefficients(&self, omega: f64) -> (Complex64, Complex64) {
        (
            Complex64::new(1.0, self.loss_factor + omega * self.beta_s),
            Complex64::new(-omega * omega, omega * self.alpha_per_s),
        )
    }
}

/// Generalised symmetric eigenproblem `K φ = λ M φ` (dense, real, row-major
/// inputs of size n × n, M positive definite): `M = L Lᵀ`,
/// `C = L⁻¹ K L⁻ᵀ`, `φ = L⁻ᵀ y`. Eigenvalues ascending, eigenvectors
/// column-major `n × n` (M-normalised).
pub fn generalized_eigen_real(k: &[f64], m: &[f64], n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    use faer::{Par, Side};
    let km = Mat::<f64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m[i * n + j]);
    let llt = mm
        .llt(Side::Lower)
        .map_err(|e| Error::fe_solver(format!("mass matrix not positive definite: {e:?}")))?;
    let l = llt.L();
    let mut x = km;
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    // faer 0.24's self_adjoint_eigen (with vectors) loses accuracy on
    // matrices of large norm (measured: 2e-4 relative reconstruction error
    // at ‖C‖ ≈ 1e13, exact after scaling), so solve the scaled problem.
    let scale = c.norm_max().max(f64::MIN_POSITIVE);
    let cs = Mat::<f64>::from_fn(n, n, |i, j| c[(i, j)] / scale);
    let evd = cs
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::fe_solver(format!("eigen-solver failed: {e:?}")))?;
    let vals: Vec<f64> = evd.S().column_vector().iter().map(|v| v * scale).collect();
    let mut phi = evd.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), Par::Seq);
    let mut vecs = vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            vecs[j * n + i] = phi[(i, j)];
        }
    }
    Ok((vals, vecs))
}

/// Generalised Hermitian eigenproblem `K φ = λ M φ` (dense complex,
/// row-major, M Hermitian positive definite); as [`generalized_eigen_real`]
/// with `C = L⁻¹ K L⁻ᴴ`, `φ = L⁻ᴴ y`.
pub fn generalized_eigen_complex(
    k: &[Complex64],
    m: &[Complex64],
    n: usize,
) -> Result<(Vec<f64>, Vec<Complex64>)> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    use faer::{Par, Side};
    let km = Mat::<Complex64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mm = Mat::<Complex64>::from_fn(n, n, |i, j| m[i * n + j]);
    let llt = mm
        .llt(Side::Lower)
        .map_err(|e| Error::fe_solver(format!("mass matrix not positive definite: {e:?}")))?;
    let l = llt.L();
    let mut x = km;
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut c = x.adjoint().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), Par::Seq);
    // scaled, as in the real case
    let scale = c.norm_max().max(f64::MIN_POSITIVE);
    let cs = Mat::<Complex64>::from_fn(n, n, |i, j| c[(i, j)] / scale);
    let evd = cs
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::fe_solver(format!("eigen-solver failed: {e:?}")))?;
    let vals: Vec<f64> = evd
        .S()
        .column_vector()
        .iter()
        .map(|v| v.re * scale)
        .collect();
    let mut phi = evd.U().to_owned();
    solve_upper_triangular_in_place(l.adjoint(), phi.as_mut(), Par::Seq);
    let mut vecs = vec![Complex64::new(0.0, 0.0); n * n];
    for j in 0..n {
        for i in 0..n {
            vecs[j * n + i] = phi[(i, j)];
        }
    }
    Ok((vals, vecs))
}

/// Generalised eigenproblem `K φ = λ M φ` with K not Hermitian (a
/// pre-stressed model whose pressure surface ends at free nodes) and M
/// Hermitian positive definite (dense, row-major): `M = L Lᴴ`,
/// `C = L⁻¹ K L⁻ᴴ` (general), `φ = L⁻ᴴ y`. Eigenvalues by ascending real
/// part (their real parts returned), eigenvectors column-major.
pub fn generalized_eigen_nonsymmetric(
    k: &[Complex64],
    m: &[Complex64],
    n: usize,
) -> Result<(Vec<f64>, Vec<Complex64>)> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    use faer::{Par, Side};
    let km = Mat::<Complex64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mm = Mat::<Complex64>::from_fn(n, n, |i, j| m[i * n + j]);
    let llt = mm
        .llt(Side::Lower)
        .map_err(|e| Error::fe_solver(format!("mass matrix not positive definite: {e:?}")))?;
    let l = llt.L();
    // C = L⁻¹ K L⁻ᴴ: X = L⁻¹ K, then C = (L⁻¹ Xᴴ)ᴴ
    let mut x = km;
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut ct = x.adjoint().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), Par::Seq);
    let scale = ct.norm_max().max(f64::MIN_POSITIVE);
    let c = Mat::<Complex64>::from_fn(n, n, |i, j| ct[(j, i)].conj() / scale);
    let evd = c
        .eigen()
        .map_err(|e| Error::fe_solver(format!("eigen-solver failed: {e:?}")))?;
    let s = evd.S().column_vector();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| s[a].re.total_cmp(&s[b].re));
    let mut phi = evd.U().to_owned();
    solve_upper_triangular_in_place(l.adjoint(), phi.as_mut(), Par::Seq);
    let vals = order.iter().map(|&i| s[i].re * scale).collect();
    let mut vecs = vec![Complex64::new(0.0, 0.0); n * n];
    for (jj, &j) in order.iter().enumerate() {
        // φᴴMφ = yᴴy for y of unit length
        let norm = (0..n)
            .map(|i| evd.U()[(i, j)].norm_sqr())
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        for i in 0..n {
            vecs[jj * n + i] = phi[(i, j)] / norm;
        }
    }
    Ok((vals, vecs))
}
