//! The semi-analytical (2.5D) model: exact Fourier dependence `e^{inθ}` on
//! the 2D cross-section mesh — the limit N → ∞ of the periodic model.
//!
//! Per circumferential order n ≥ 0 (−n gives the same matrices), real
//! symmetric `K_n`, `M_n` (see [`crate::fe::element::harmonic_element`]),
//! DOFs (U_r, V_θ, U_z) per free node. A patch load `p(θ, z)` has the
//! coefficients `G_n = ∫ N p e^{−inθ} dS` and the receptance between a drive
//! patch at θ_d and a receiver patch at θ_r is
//!
//! ```text
//! H(ω) = Σ_{n=−∞}^{∞} e^{in(θ_r−θ_d)} R̃_nᵀ D_n(ω)⁻¹ G̃_n,
//! D_n(ω) = (1 + iη + iωβ) K_n + (iωα − ω²) M_n,
//! ```
//!
//! summed as n = 0 plus 2 cos(nΔθ) × (n ≥ 1), until the terms fall below a
//! relative tolerance (they decay with n once n exceeds the patch's and the
//! frequency's wavenumber content).

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fe::assembly::{
    generalized_eigen_nonsymmetric, generalized_eigen_real, solve, Damping, DofMap, Pattern,
};
use crate::fe::element::{harmonic_element_elastic, Integration};
use crate::fe::excitation::{harmonic_patch_load, Patch};
use crate::fe::geometric::Parts;
use crate::fe::mesh::Mesh2d;
use crate::fe::modal::modal_terms;
use crate::fe::prestress::PrestressState;
use crate::fe::{Mode, Response, SolveOptions, Solver};

/// Truncation of the harmonic sum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicOptions {
    /// Largest circumferential order summed.
    pub max_order: usize,
    /// Stop when, for 3 consecutive orders, every term is below
    /// `tolerance × |H|` at every frequency.
    pub tolerance: f64,
}

impl Default for HarmonicOptions {
    fn default() -> Self {
        HarmonicOptions {
            max_order: 1000,
            tolerance: 1e-6,
        }
    }
}

/// Assembled structure of the harmonic model on one cross-section mesh.
#[derive(Debug, Clone)]
pub struct HarmonicModel<'a> {
    /// The cross-section.
    pub mesh: &'a Mesh2d,
    /// Free DOFs.
    pub dofs: DofMap,
    /// Integration of the volumetric term (default selective reduced).
    pub integration: Integration,
    pattern: Pattern,
    elem_dofs: Vec<Vec<Option<usize>>>,
    /// Inflation pre-stress (docs/prestress.md §5.1): K_n is then the
    /// tangent `K + K_σ − L` about it; M_n (the same for every n) cached.
    prestress: Option<(&'a PrestressState, Vec<f64>)>,
}

impl<'a> HarmonicModel<'a> {
    /// The same model, its factorisations and solves run with `par`
    /// (default sequential; see [`crate::fe::SolveOptions::parallelism`]).
    pub fn with_parallelism(mut self, par: faer::Par) -> Self {
        self.pattern = self.pattern.with_parallelism(par);
        self
    }

    /// The same model, its sweeps stopping with `FeError::Cancelled` before
    /// the next frequency line or harmonic once `cancel` is set.
    pub fn with_cancel(mut self, cancel: &crate::fe::Cancel) -> Self {
        self.pattern = self.pattern.with_cancel(cancel);
        self
    }

    /// Number the DOFs and build the sparsity pattern.
    pub fn new(mesh: &'a Mesh2d) -> Result<Self> {
        mesh.validate()?;
        let dofs = DofMap::new(mesh);
        if dofs.count == 0 {
            return Err(Error::fe_mesh("FE mesh has no free DOFs"));
        }
        let elem_dofs: Vec<Vec<Option<usize>>> = mesh
            .elements
            .iter()
            .map(|conn| {
                conn.iter()
                    .flat_map(|&n| dofs.dof[n].iter().copied())
                    .collect()
            })
            .collect();
        let mut pairs = Vec::new();
        for ed in &elem_dofs {
            for i in ed.iter().flatten() {
                for j in ed.iter().flatten() {
                    pairs.push((*i, *j));
                }
            }
        }
        let pattern = Pattern::new(dofs.count, pairs)?;
        Ok(HarmonicModel {
            mesh,
            dofs,
            integration: Integration::SelectiveReduced,
            pattern,
            elem_dofs,
            prestress: None,
        })
    }

    /// The model about an inflated state computed on the same mesh
    /// (docs/prestress.md §5.1): `K_n → K_n + K_σ,n − L_n`.
    pub fn with_prestress(mut self, state: &'a PrestressState) -> Result<Self> {
        state.check_mesh(self.mesh)?;
        self.prestress = None;
        let (_, m) = self.matrices(0)?;
        self.prestress = Some((state, m));
        Ok(self)
    }

    /// True when every K_n is symmetric (no pre-stress, or a pressure
    /// surface closed at clamped nodes).
    pub fn is_symmetric(&self) -> bool {
        self.prestress
            .as_ref()
            .is_none_or(|(s, _)| s.is_symmetric())
    }

    /// `K_σ,n − L_n` alone on the model's pattern (zero without pre-stress):
    /// with a linear pre-stress, `K_n(p) − K_n(0)`.
    pub fn prestress_stiffness(&self, n: usize) -> Result<Vec<f64>> {
        let mut k = vec![0.0; self.pattern.nnz()];
        let Some((state, _)) = &self.prestress else {
            return Ok(k);
        };
        for (e, ed) in self.elem_dofs.iter().enumerate() {
            let ke = state.harmonic_element(self.mesh, e, n as f64, Parts::GEOMETRIC, true)?;
            self.scatter(ed, &ke, &mut k);
        }
        Ok(k)
    }

    /// Dense row-major [`HarmonicModel::prestress_stiffness`].
    pub fn dense_prestress_stiffness(&self, n: usize) -> Result<Vec<f64>> {
        Ok(self.pattern.to_dense(&self.prestress_stiffness(n)?))
    }

    fn scatter(&self, ed: &[Option<usize>], ke: &[f64], out: &mut [f64]) {
        let nd = ed.len();
        for (a, da) in ed.iter().enumerate() {
            let Some(i) = da else { continue };
            for (b, db) in ed.iter().enumerate() {
                let Some(j) = db else { continue };
                out[self.pattern.position(*i, *j)] += ke[a * nd + b];
            }
        }
    }

    /// Number of free DOFs per order.
    pub fn dof_count(&self) -> usize {
        self.dofs.count
    }

    /// `K_n` and `M_n` values on the model's pattern.
    pub fn matrices(&self, n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
        let nnz = self.pattern.nnz();
        if let Some((state, m)) = &self.prestress {
            let mut k = vec![0.0; nnz];
            for (e, ed) in self.elem_dofs.iter().enumerate() {
                let ke = state.harmonic_element(self.mesh, e, n as f64, Parts::ALL, true)?;
                self.scatter(ed, &ke, &mut k);
            }
            return Ok((k, m.clone()));
        }
        let (mut k, mut m) = (vec![0.0; nnz], vec![0.0; nnz]);
        for (e, ed) in self.elem_dofs.iter().enumerate() {
            let mat = &self.mesh.materials[self.mesh.element_material[e]];
            let (ke, me) = harmonic_element_elastic(
                self.mesh.order,
                &self.mesh.element_coords(e),
                mat,
                self.mesh.material_axes,
                n as f64,
                self.integration,
            )
            .map_err(|_| Error::fe_mesh(format!("FE mesh element {e} is inverted")))?;
            let nd = ed.len();
            for (a, da) in ed.iter().enumerate() {
                let Some(i) = da else { continue };
                for (b, db) in ed.iter().enumerate() {
                    let Some(j) = db else { continue };
                    let pos = self.pattern.position(*i, *j);
                    k[pos] += ke[a * nd + b];
                    m[pos] += me[a * nd + b];
                }
            }
        }
        Ok((k, m))
    }

    /// Dense row-major `K_n`, `M_n` (for small meshes and tests).
    pub fn dense_matrices(&self, n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
        let (k, m) = self.matrices(n)?;
        Ok((self.pattern.to_dense(&k), self.pattern.to_dense(&m)))
    }

    /// Radial patch load `G̃_n` on the free DOFs (patch centred at θ = 0).
    pub fn load(&self, patch: &Patch, n: usize) -> Result<Vec<f64>> {
        let per_node = harmonic_patch_load(self.mesh, patch, n)?;
        let mut g = vec![0.0; self.dofs.count];
        for (node, v) in per_node.iter().enumerate() {
            if let Some(d) = self.dofs.dof[node][0] {
                g[d] += v;
            }
        }
        Ok(g)
    }

    /// The lowest `count` natural frequencies of order n (dense eigen-solve),
    /// with the kinetic-energy shares of the r, θ, z components (estimated
    /// with the diagonal of M).
    pub fn modes(&self, n: usize, count: usize) -> Result<Vec<Mode>> {
        let (k, m) = self.matrices(n)?;
        let nd = self.dofs.count;
        let kd = self.pattern.to_dense(&k);
        let md = self.pattern.to_dense(&m);
        let (vals, vecs) = if self.is_symmetric() {
            generalized_eigen_real(&kd, &md, nd, self.pattern.parallelism())?
        } else {
            let c = |v: &[f64]| -> Vec<Complex64> {
                v.iter().map(|x| Complex64::new(*x, 0.0)).collect()
            };
            let (vals, v) =
                generalized_eigen_nonsymmetric(&c(&kd), &c(&md), nd, self.pattern.parallelism())?;
            (vals, v.iter().map(|x| x.norm()).collect())
        };
        let comp = component_of(&self.dofs);
        Ok(vals
            .iter()
            .take(count)
            .enumerate()
            .map(|(i, &lam)| {
                let mut sh = [0.0; 3];
                for d in 0..nd {
                    sh[comp[d]] += vecs[i * nd + d].powi(2) * md[d * nd + d];
                }
                Mode::from_eigenvalue(n as i64, i, lam, sh)
            })
            .collect())
    }

    /// Receptance (m/N) at each receiver patch for a unit radial force spread
    /// over the drive patch, by direct sparse solves per order and frequency
    /// (one symbolic LU for all).
    pub fn receptance(
        &self,
        frequency_hz: &[f64],
        drive: &Patch,
        receivers: &[Patch],
        damping: &Damping,
        options: &HarmonicOptions,
        solve_options: &SolveOptions,
    ) -> Result<Response> {
        if solve_options.solver == Solver::Modal && !self.is_symmetric() {
            return Err(unsymmetric_modal());
        }
        let lambda_cut = solve_options.lambda_cut(frequency_hz);
        let sym = self.pattern.symbolic_lu()?;
        let sym_llt = self.pattern.symbolic_llt()?;
        let nf = frequency_hz.len();
        let mut h = vec![vec![Complex64::new(0.0, 0.0); nf]; receivers.len()];
        let mut quiet = 0;
        let mut used = 0;
        for n in 0..=options.max_order {
            let (k, m) = self.matrices(n)?;
            let g = self.load(drive, n)?;
            let rs: Vec<Vec<f64>> = receivers
                .iter()
                .map(|r| self.load(r, n))
                .collect::<Result<_>>()?;
            let weight = |rp: &Patch| {
                if n == 0 {
                    1.0
                } else {
                    2.0 * (n as f64 * (rp.theta_rad - drive.theta_rad)).cos()
                }
            };
            let terms: Vec<Vec<Complex64>> = match solve_options.solver {
                Solver::Modal => {
                    let c = |v: &[f64]| {
                        v.iter()
                            .map(|x| Complex64::new(*x, 0.0))
                            .collect::<Vec<_>>()
                    };
                    let rc: Vec<Vec<Complex64>> = rs.iter().map(|r| c(r)).collect();
                    let mt = modal_terms(
                        &self.pattern,
                        &sym_llt,
                        &c(&k),
                        &c(&m),
                        &c(&g),
                        &rc,
                        lambda_cut,
                    )?;
                    frequency_hz
                        .iter()
                        .map(|&f| {
                            let w = 2.0 * std::f64::consts::PI * f;
                            receivers
                                .iter()
                                .enumerate()
                                .map(|(ri, rp)| mt.evaluate(ri, w, damping, false) * weight(rp))
                                .collect()
                        })
                        .collect()
                }
                Solver::Direct => frequency_hz
                    .par_iter()
                    .map(|&f| -> Result<Vec<Complex64>> {
                        let w = 2.0 * std::f64::consts::PI * f;
                        let (ck, cm) = damping.coefficients(w);
                        let vals: Vec<Complex64> =
                            k.iter().zip(&m).map(|(k, m)| ck * k + cm * m).collect();
                        let lu = self.pattern.factor(&sym, &vals)?;
                        let mut x: Vec<Complex64> =
                            g.iter().map(|v| Complex64::new(*v, 0.0)).collect();
                        solve(&lu, &mut x);
                        Ok(rs
                            .iter()
                            .zip(receivers)
                            .map(|(r, rp)| {
                                let dot: Complex64 = r.iter().zip(&x).map(|(a, b)| b * a).sum();
                                dot * weight(rp)
                            })
                            .collect())
                    })
                    .collect::<Result<_>>()?,
            };
            let mut small = true;
            for (fi, t) in terms.iter().enumerate() {
                for (ri, v) in t.iter().enumerate() {
                    h[ri][fi] += v;
                }
            }
            for (fi, t) in terms.iter().enumerate() {
                for (ri, v) in t.iter().enumerate() {
                    if v.norm() > options.tolerance * h[ri][fi].norm() {
                        small = false;
                    }
                }
            }
            used = n + 1;
            quiet = if small { quiet + 1 } else { 0 };
            if quiet >= 3 {
                break;
            }
        }
        Ok(Response {
            frequency_hz: frequency_hz.to_vec(),
            receptance: h,
            harmonics: used,
        })
    }
}

/// The modal solver needs symmetric matrices.
pub(crate) fn unsymmetric_modal() -> Error {
    Error::option(
        "solver",
        "modal",
        "the pressure surface ends at unclamped nodes (an open cavity), so the pre-stressed stiffness is not symmetric and the modal solver does not apply: use the direct solver",
    )
}

/// Component (0 r, 1 θ, 2 z) of each free DOF.
pub(crate) fn component_of(dofs: &DofMap) -> Vec<usize> {
    let mut c = vec![0; dofs.count];
    for d in &dofs.dof {
        for (k, x) in d.iter().enumerate() {
            if let Some(i) = x {
                c[*i] = k;
            }
        }
    }
    c
}
