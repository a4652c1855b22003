//! Degree-of-freedom numbering, sparse patterns and the complex sparse LU
//! shared by the three solvers.
//!
//! Matrices are assembled into a fixed compressed-column pattern (duplicates
//! summed), so that one symbolic LU factorisation (faer `SymbolicLu`) serves
//! every frequency and every circumferential harmonic.
//!
//! Parallelism: every factorisation and solve runs with the [`Par`] the
//! caller gave the pattern ([`Pattern::with_parallelism`]; default
//! sequential, the solvers parallelising over harmonics and frequencies
//! with rayon). faer's global setting is neither read nor set.

use std::sync::Arc;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky as sp_chol;
use faer::sparse::linalg::lu as sp_lu;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Par};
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
    par: Par,
    cancel: crate::fe::Cancel,
}

/// The symbolic LU of a pattern, shared by every numeric factorisation on it.
#[derive(Debug, Clone)]
pub struct SymbolicLu(Arc<sp_lu::SymbolicLu<usize>>);

/// A numeric sparse LU with the parallelism its solves use.
#[derive(Debug)]
pub struct SparseLu {
    symbolic: Arc<sp_lu::SymbolicLu<usize>>,
    numeric: sp_lu::NumericLu<usize, Complex64>,
    par: Par,
}

/// The symbolic Cholesky of a pattern (lower triangle, AMD ordering).
#[derive(Debug, Clone)]
pub struct SymbolicLlt(Arc<sp_chol::SymbolicCholesky<usize>>);

/// A numeric sparse Cholesky `LLᴴ` with the parallelism its solves use.
#[derive(Debug)]
pub struct SparseLlt {
    symbolic: Arc<sp_chol::SymbolicCholesky<usize>>,
    values: Vec<Complex64>,
    par: Par,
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
        Ok(Pattern {
            n,
            symbolic,
            par: Par::Seq,
            cancel: Default::default(),
        })
    }

    /// The same pattern, its factorisations and solves run with `par`.
    pub fn with_parallelism(mut self, par: Par) -> Self {
        self.par = par;
        self
    }

    /// The same pattern, every numeric factorisation on it first checking
    /// `cancel` (so a sweep stops before its next frequency line or harmonic).
    pub fn with_cancel(mut self, cancel: &crate::fe::Cancel) -> Self {
        self.cancel = cancel.clone();
        self
    }

    /// The parallelism of the factorisations and solves on this pattern.
    pub fn parallelism(&self) -> Par {
        self.par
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
    pub fn symbolic_lu(&self) -> Result<SymbolicLu> {
        sp_lu::factorize_symbolic_lu(self.symbolic.as_ref(), Default::default())
            .map(|s| SymbolicLu(Arc::new(s)))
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
    pub fn symbolic_llt(&self) -> Result<SymbolicLlt> {
        sp_chol::factorize_symbolic_cholesky(
            self.symbolic.as_ref(),
            faer::Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map(|s| SymbolicLlt(Arc::new(s)))
        .map_err(|e| Error::fe_solver(format!("sparse Cholesky (symbolic) failed: {e:?}")))
    }

    /// Cholesky `LLᴴ` of Hermitian positive definite `values` on this pattern.
    pub fn factor_llt(&self, sym: &SymbolicLlt, values: &[Complex64]) -> Result<SparseLlt> {
        self.cancel.check()?;
        let symbolic = sym.0.clone();
        let a = SparseColMatRef::new(self.symbolic.as_ref(), values);
        let mut l = vec![Complex64::new(0.0, 0.0); symbolic.len_val()];
        let scratch =
            symbolic.factorize_numeric_llt_scratch::<Complex64>(self.par, Default::default());
        symbolic
            .factorize_numeric_llt(
                &mut l,
                a,
                faer::Side::Lower,
                Default::default(),
                self.par,
                MemStack::new(&mut MemBuffer::new(scratch)),
                Default::default(),
            )
            .map_err(|e| {
                Error::fe_solver(format!(
                    "stiffness not positive definite (is the tyre clamped at the beads?): {e:?}"
                ))
            })?;
        Ok(SparseLlt {
            symbolic,
            values: l,
            par: self.par,
        })
    }

    /// Factorise `values` (on this pattern) with the given symbolic LU.
    pub fn factor(&self, sym: &SymbolicLu, values: &[Complex64]) -> Result<SparseLu> {
        self.cancel.check()?;
        let symbolic = sym.0.clone();
        let a = SparseColMatRef::new(self.symbolic.as_ref(), values);
        let mut numeric = sp_lu::NumericLu::new();
        let scratch =
            symbolic.factorize_numeric_lu_scratch::<Complex64>(self.par, Default::default());
        symbolic
            .factorize_numeric_lu(
                &mut numeric,
                a,
                self.par,
                MemStack::new(&mut MemBuffer::new(scratch)),
                Default::default(),
            )
            .map_err(|e| {
                Error::fe_solver(format!(
                    "sparse LU failed (singular dynamic stiffness?): {e:?}"
                ))
            })?;
        Ok(SparseLu {
            symbolic,
            numeric,
            par: self.par,
        })
    }
}

/// `b` as a one-column matrix, `f` applied to it, the result copied back.
fn in_column(b: &mut [Complex64], f: impl FnOnce(faer::MatMut<'_, Complex64>)) {
    let n = b.len();
    let mut m = Mat::<Complex64>::from_fn(n, 1, |i, _| b[i]);
    f(m.as_mut());
    for (i, v) in b.iter_mut().enumerate() {
        *v = m[(i, 0)];
    }
}

/// Solve `A x = b` with a factorisation (b overwritten by x).
pub fn solve(lu: &SparseLu, b: &mut [Complex64]) {
    let scratch = lu.symbolic.solve_in_place_scratch::<Complex64>(1, lu.par);
    in_column(b, |m| {
        sp_lu::LuRef::new_unchecked(&lu.symbolic, &lu.numeric).solve_in_place_with_conj(
            Conj::No,
            m,
            lu.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        )
    });
}

/// Solve `A x = b` with a Cholesky factorisation (b overwritten by x).
pub fn solve_llt(llt: &SparseLlt, b: &mut [Complex64]) {
    let scratch = llt.symbolic.solve_in_place_scratch::<Complex64>(1, llt.par);
    in_column(b, |m| {
        sp_chol::LltRef::new(&llt.symbolic, &llt.values).solve_in_place_with_conj(
            Conj::No,
            m,
            llt.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        )
    });
}

/// Solve `Aᵀ x = b` with a factorisation (b overwritten by x).
pub fn solve_transpose(lu: &SparseLu, b: &mut [Complex64]) {
    let scratch = lu
        .symbolic
        .solve_transpose_in_place_scratch::<Complex64>(1, lu.par);
    in_column(b, |m| {
        sp_lu::LuRef::new_unchecked(&lu.symbolic, &lu.numeric).solve_transpose_in_place_with_conj(
            Conj::No,
            m,
            lu.par,
            MemStack::new(&mut MemBuffer::new(scratch)),
        )
    });
}

/// Proportional damping and structural loss factor.
///
/// Dynamic stiffness `D(ω) = (1 + iη + iωβ) K + (iωα − ω²) M`, i.e.
/// `C = αM + βK` (docs/conventions.md §0; modal damping ratio `ξ = α/(2ω) + βω/2`) plus a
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

/// The Cholesky factor `L` (lower, strictly upper part zero) of a dense
/// Hermitian positive definite matrix, computed with `par`.
fn dense_llt<T: faer::traits::ComplexField>(a: Mat<T>, par: Par) -> Result<Mat<T>> {
    use faer::linalg::cholesky::llt::factor::{cholesky_in_place, cholesky_in_place_scratch};
    let n = a.nrows();
    let mut l = a;
    let req = cholesky_in_place_scratch::<T>(n, par, Default::default());
    cholesky_in_place(
        l.as_mut(),
        Default::default(),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|e| Error::fe_solver(format!("mass matrix not positive definite: {e:?}")))?;
    for j in 1..n {
        for i in 0..j {
            l[(i, j)] = faer::traits::math_utils::zero::<T>();
        }
    }
    Ok(l)
}

/// Eigenvalues (ascending) and eigenvectors of a dense self-adjoint matrix
/// (its lower triangle), computed with `par`.
fn dense_evd<T: faer::traits::ComplexField>(
    a: faer::MatRef<'_, T>,
    par: Par,
) -> Result<(Vec<T::Real>, Mat<T>)> {
    use faer::linalg::evd::{self_adjoint_evd, self_adjoint_evd_scratch, ComputeEigenvectors};
    let n = a.nrows();
    let mut u = Mat::<T>::zeros(n, n);
    let mut s = faer::diag::Diag::<T>::zeros(n);
    let req = self_adjoint_evd_scratch::<T>(n, ComputeEigenvectors::Yes, par, Default::default());
    self_adjoint_evd(
        a,
        s.as_mut(),
        Some(u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|e| Error::fe_solver(format!("eigen-solver failed: {e:?}")))?;
    let vals = s
        .column_vector()
        .iter()
        .map(|v| faer::traits::math_utils::real(v))
        .collect();
    Ok((vals, u))
}

/// Generalised symmetric eigenproblem `K φ = λ M φ` (dense, real, row-major
/// inputs of size n × n, M positive definite): `M = L Lᵀ`,
/// `C = L⁻¹ K L⁻ᵀ`, `φ = L⁻ᵀ y`. Eigenvalues ascending, eigenvectors
/// column-major `n × n` (M-normalised). Computed with `par`.
pub fn generalized_eigen_real(
    k: &[f64],
    m: &[f64],
    n: usize,
    par: Par,
) -> Result<(Vec<f64>, Vec<f64>)> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let km = Mat::<f64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mm = Mat::<f64>::from_fn(n, n, |i, j| m[i * n + j]);
    let lm = dense_llt(mm, par)?;
    let l = lm.as_ref();
    let mut x = km;
    solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut c = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), par);
    // faer 0.24's self_adjoint_eigen (with vectors) loses accuracy on
    // matrices of large norm (measured: 2e-4 relative reconstruction error
    // at ‖C‖ ≈ 1e13, exact after scaling), so solve the scaled problem.
    let scale = c.norm_max().max(f64::MIN_POSITIVE);
    let cs = Mat::<f64>::from_fn(n, n, |i, j| c[(i, j)] / scale);
    let (s, mut phi) = dense_evd(cs.as_ref(), par)?;
    let vals: Vec<f64> = s.iter().map(|v| v * scale).collect();
    solve_upper_triangular_in_place(l.transpose(), phi.as_mut(), par);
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
/// with `C = L⁻¹ K L⁻ᴴ`, `φ = L⁻ᴴ y`. Computed with `par`.
pub fn generalized_eigen_complex(
    k: &[Complex64],
    m: &[Complex64],
    n: usize,
    par: Par,
) -> Result<(Vec<f64>, Vec<Complex64>)> {
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let km = Mat::<Complex64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mm = Mat::<Complex64>::from_fn(n, n, |i, j| m[i * n + j]);
    let lm = dense_llt(mm, par)?;
    let l = lm.as_ref();
    let mut x = km;
    solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut c = x.adjoint().to_owned();
    solve_lower_triangular_in_place(l, c.as_mut(), par);
    // scaled, as in the real case
    let scale = c.norm_max().max(f64::MIN_POSITIVE);
    let cs = Mat::<Complex64>::from_fn(n, n, |i, j| c[(i, j)] / scale);
    let (s, mut phi) = dense_evd(cs.as_ref(), par)?;
    let vals: Vec<f64> = s.iter().map(|v| v * scale).collect();
    solve_upper_triangular_in_place(l.adjoint(), phi.as_mut(), par);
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
/// part (their real parts returned), eigenvectors column-major. Computed
/// with `par`.
pub fn generalized_eigen_nonsymmetric(
    k: &[Complex64],
    m: &[Complex64],
    n: usize,
    par: Par,
) -> Result<(Vec<f64>, Vec<Complex64>)> {
    use faer::linalg::evd::{evd_cplx, evd_scratch, ComputeEigenvectors};
    use faer::linalg::triangular_solve::{
        solve_lower_triangular_in_place, solve_upper_triangular_in_place,
    };
    let km = Mat::<Complex64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mm = Mat::<Complex64>::from_fn(n, n, |i, j| m[i * n + j]);
    let lm = dense_llt(mm, par)?;
    let l = lm.as_ref();
    // C = L⁻¹ K L⁻ᴴ: X = L⁻¹ K, then C = (L⁻¹ Xᴴ)ᴴ
    let mut x = km;
    solve_lower_triangular_in_place(l, x.as_mut(), par);
    let mut ct = x.adjoint().to_owned();
    solve_lower_triangular_in_place(l, ct.as_mut(), par);
    let scale = ct.norm_max().max(f64::MIN_POSITIVE);
    let c = Mat::<Complex64>::from_fn(n, n, |i, j| ct[(j, i)].conj() / scale);
    let mut u = Mat::<Complex64>::zeros(n, n);
    let mut s = faer::diag::Diag::<Complex64>::zeros(n);
    let req = evd_scratch::<Complex64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::Yes,
        par,
        Default::default(),
    );
    evd_cplx(
        c.as_ref(),
        s.as_mut(),
        None,
        Some(u.as_mut()),
        par,
        MemStack::new(&mut MemBuffer::new(req)),
        Default::default(),
    )
    .map_err(|e| Error::fe_solver(format!("eigen-solver failed: {e:?}")))?;
    let s = s.column_vector();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| s[a].re.total_cmp(&s[b].re));
    let mut phi = u.clone();
    solve_upper_triangular_in_place(l.adjoint(), phi.as_mut(), par);
    let vals = order.iter().map(|&i| s[i].re * scale).collect();
    let mut vecs = vec![Complex64::new(0.0, 0.0); n * n];
    for (jj, &j) in order.iter().enumerate() {
        // φᴴMφ = yᴴy for y of unit length
        let norm = (0..n)
            .map(|i| u[(i, j)].norm_sqr())
            .sum::<f64>()
            .sqrt()
            .max(f64::MIN_POSITIVE);
        for i in 0..n {
            vecs[jj * n + i] = phi[(i, j)] / norm;
        }
    }
    Ok((vals, vecs))
}
