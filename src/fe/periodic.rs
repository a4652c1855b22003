//! The periodic (wave/cyclic) model: one sector of angle `h = 2π/N`, the
//! cross-section swept in θ with Lagrange order `p_θ` (2: quadratic), DOFs
//! in cylindrical components so that sectors are identical and the Bloch
//! condition is a pure phase.
//!
//! A sector's θ-nodes are b = 0 (left face L), 1..p_θ−1 (interior I) and
//! p_θ (right face R = the next sector's L). The ring's DOFs are grouped in
//! cells j = 0..N−1 (the sector's L and I nodes). For harmonic
//! `μ_k = 2πk/N` and `λ_k = e^{−iμ_k}`, `u_R = λ_k u_L`, and the
//! sector's dynamic stiffness D (paper Eq. 20) reduces to
//!
//! ```text
//! A_k = T_kᴴ D T_k:   A_LL = D_LL + λ D_LR + λ̄ D_RL + D_RR,  A_LI = D_LI + λ̄ D_RI,
//!                      A_IL = D_IL + λ D_IR,                   A_II = D_II.
//! ```
//!
//! The ring's response to cell loads F_j is `q_j = (1/N) Σ_k λ_k^j A_k⁻¹ F̂_k`,
//! `F̂_k = Σ_j λ̄_k^j F_j`, so a receiver R sees `H = (1/N) Σ_k R̂_kᴴ A_k⁻¹ F̂_k`.
//! Conjugate symmetry: `A_{N−k} = A_kᵀ`, `F̂_{N−k} = conj F̂_k`, so only
//! k = 0..N/2 are factorised; the partner term uses a transpose solve (and
//! equals term k for the driving point). Each A_k is solved directly per
//! frequency with one symbolic LU shared by all k and ω.

use std::collections::BTreeMap;

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fe::assembly::{
    generalized_eigen_complex, solve, solve_transpose, Damping, DofMap, Pattern,
};
use crate::fe::element::sector_element;
use crate::fe::excitation::{sector_patch_loads, Patch};
use crate::fe::harmonic::component_of;
use crate::fe::mesh::Mesh2d;
use crate::fe::modal::modal_terms;
use crate::fe::{Mode, Response, SolveOptions, Solver};

/// Element matrices of one sector (shared by the periodic and full models).
#[derive(Debug, Clone)]
pub struct Sector<'a> {
    /// The cross-section.
    pub mesh: &'a Mesh2d,
    /// Free DOFs of the cross-section.
    pub dofs: DofMap,
    /// Number of sectors N.
    pub sectors: usize,
    /// Lagrange order in θ.
    pub theta_order: usize,
    /// Per cross-section element: (K, M) of the swept element, row-major.
    pub matrices: Vec<(Vec<f64>, Vec<f64>)>,
}

impl<'a> Sector<'a> {
    /// Sweep the cross-section over `h = 2π/N`.
    pub fn new(mesh: &'a Mesh2d, sectors: usize, theta_order: usize) -> Result<Self> {
        mesh.validate()?;
        if sectors < 2 {
            return Err(Error::parameter("sectors", "need at least 2 sectors"));
        }
        if !(1..=3).contains(&theta_order) {
            return Err(Error::parameter("theta_order", "must be 1, 2 or 3"));
        }
        let h = 2.0 * std::f64::consts::PI / sectors as f64;
        let matrices = (0..mesh.elements.len())
            .into_par_iter()
            .map(|e| {
                let mat = &mesh.materials[mesh.element_material[e]];
                sector_element(mesh.order, theta_order, &mesh.element_coords(e), mat, h)
                    .map_err(|_| Error::fe_mesh(format!("FE mesh element {e} is inverted")))
            })
            .collect::<Result<Vec<_>>>()?;
        let dofs = DofMap::new(mesh);
        if dofs.count == 0 {
            return Err(Error::fe_mesh("FE mesh has no free DOFs"));
        }
        Ok(Sector {
            mesh,
            dofs,
            sectors,
            theta_order,
            matrices,
        })
    }

    /// DOFs per cell (`p_θ` θ-layers of the free cross-section DOFs).
    pub fn cell_dofs(&self) -> usize {
        self.theta_order * self.dofs.count
    }

    /// For element e's local DOF index: (cell DOF, shift) where shift = 1 for
    /// the right face (next cell), or None when clamped.
    pub(crate) fn local_map(&self, e: usize) -> Vec<Option<(usize, usize)>> {
        let conn = &self.mesh.elements[e];
        let m = conn.len();
        let pt = self.theta_order;
        let nf = self.dofs.count;
        let mut out = Vec::with_capacity(3 * m * (pt + 1));
        for b in 0..=pt {
            for &node in conn {
                for c in 0..3 {
                    out.push(self.dofs.dof[node][c].map(|d| {
                        if b == pt {
                            (d, 1)
                        } else {
                            (b * nf + d, 0)
                        }
                    }));
                }
            }
        }
        out
    }

    /// Cell load vectors of a patch: cell j → (cell DOF, value), radial.
    pub fn cell_loads(&self, patch: &Patch) -> Result<BTreeMap<usize, Vec<(usize, f64)>>> {
        let loads = sector_patch_loads(self.mesh, patch, self.sectors, self.theta_order)?;
        let nf = self.dofs.count;
        let mut out: BTreeMap<usize, Vec<(usize, f64)>> = BTreeMap::new();
        for ((cell, layer, node), v) in loads {
            if let Some(d) = self.dofs.dof[node][0] {
                out.entry(cell).or_default().push((layer * nf + d, v));
            }
        }
        Ok(out)
    }
}

/// The Bloch-reduced sector model.
#[derive(Debug, Clone)]
pub struct PeriodicModel<'a> {
    /// The sector.
    pub sector: Sector<'a>,
    pattern: Pattern,
    /// K and M split by phase exponent d = −1, 0, 1 (index d + 1).
    k_parts: [Vec<f64>; 3],
    m_parts: [Vec<f64>; 3],
}

impl<'a> PeriodicModel<'a> {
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

    /// Build the reduced pattern and the phase-split matrices.
    pub fn new(mesh: &'a Mesh2d, sectors: usize, theta_order: usize) -> Result<Self> {
        let sector = Sector::new(mesh, sectors, theta_order)?;
        let n = sector.cell_dofs();
        let maps: Vec<_> = (0..mesh.elements.len())
            .map(|e| sector.local_map(e))
            .collect();
        let mut pairs = Vec::new();
        for map in &maps {
            for (i, _) in map.iter().flatten() {
                for (j, _) in map.iter().flatten() {
                    pairs.push((*i, *j));
                }
            }
        }
        let pattern = Pattern::new(n, pairs)?;
        let nnz = pattern.nnz();
        let mut k_parts = [vec![0.0; nnz], vec![0.0; nnz], vec![0.0; nnz]];
        let mut m_parts = [vec![0.0; nnz], vec![0.0; nnz], vec![0.0; nnz]];
        for (e, map) in maps.iter().enumerate() {
            let (ke, me) = &sector.matrices[e];
            let nd = map.len();
            for (a, ia) in map.iter().enumerate() {
                let Some((i, si)) = ia else { continue };
                for (b, jb) in map.iter().enumerate() {
                    let Some((j, sj)) = jb else { continue };
                    // phase λ^{s_j} λ̄^{s_i} = λ^{s_j − s_i}
                    let d = (*sj as i64 - *si as i64 + 1) as usize;
                    let pos = pattern.position(*i, *j);
                    k_parts[d][pos] += ke[a * nd + b];
                    m_parts[d][pos] += me[a * nd + b];
                }
            }
        }
        Ok(PeriodicModel {
            sector,
            pattern,
            k_parts,
            m_parts,
        })
    }

    /// Reduced DOFs per harmonic.
    pub fn dof_count(&self) -> usize {
        self.pattern.n
    }

    fn phase(&self, k: usize) -> Complex64 {
        let mu = 2.0 * std::f64::consts::PI * k as f64 / self.sector.sectors as f64;
        Complex64::from_polar(1.0, -mu)
    }

    /// Values of `cK·K_k + cM·M_k` on the reduced pattern.
    fn values(&self, k: usize, ck: Complex64, cm: Complex64) -> Vec<Complex64> {
        let l = self.phase(k);
        let ph = [l.conj(), Complex64::new(1.0, 0.0), l];
        let nnz = self.pattern.nnz();
        let mut v = vec![Complex64::new(0.0, 0.0); nnz];
        for (d, phase) in ph.iter().enumerate() {
            let (kc, mc) = (ck * phase, cm * phase);
            for (p, out) in v.iter_mut().enumerate() {
                let (kk, mm) = (self.k_parts[d][p], self.m_parts[d][p]);
                if kk != 0.0 || mm != 0.0 {
                    *out += kc * kk + mc * mm;
                }
            }
        }
        v
    }

    /// The lowest `count` natural frequencies of harmonic k (dense Hermitian
    /// eigen-solve of `K_k φ = ω² M_k φ`; for small meshes).
    pub fn modes(&self, k: usize, count: usize) -> Result<Vec<Mode>> {
        let n = self.pattern.n;
        let one = Complex64::new(1.0, 0.0);
        let zero = Complex64::new(0.0, 0.0);
        let kd = self.pattern.to_dense_complex(&self.values(k, one, zero));
        let md = self.pattern.to_dense_complex(&self.values(k, zero, one));
        let (vals, vecs) = generalized_eigen_complex(&kd, &md, n, self.pattern.parallelism())?;
        let comp2 = component_of(&self.sector.dofs);
        let nf = self.sector.dofs.count;
        Ok(vals
            .iter()
            .take(count)
            .enumerate()
            .map(|(i, &lam)| {
                let mut sh = [0.0; 3];
                for d in 0..n {
                    sh[comp2[d % nf]] += vecs[i * n + d].norm_sqr() * md[d * n + d].re;
                }
                Mode::from_eigenvalue(k as i64, i, lam, sh)
            })
            .collect())
    }

    fn hat(&self, loads: &BTreeMap<usize, Vec<(usize, f64)>>, k: usize) -> Vec<Complex64> {
        let l = self.phase(k);
        let mut f = vec![Complex64::new(0.0, 0.0); self.pattern.n];
        for (&j, entries) in loads {
            let w = l.conj().powu(j as u32);
            for &(d, v) in entries {
                f[d] += w * v;
            }
        }
        f
    }

    /// Receptance (m/N) at each receiver patch for a unit radial force over
    /// the drive patch: the sum over harmonics k = 0..N/2 (conjugate
    /// symmetry), each solved directly at every frequency.
    pub fn receptance(
        &self,
        frequency_hz: &[f64],
        drive: &Patch,
        receivers: &[Patch],
        damping: &Damping,
        solve_options: &SolveOptions,
    ) -> Result<Response> {
        let nsec = self.sector.sectors;
        let lambda_cut = solve_options.lambda_cut(frequency_hz);
        let sym = self.pattern.symbolic_lu()?;
        let sym_llt = self.pattern.symbolic_llt()?;
        let fl = self.sector.cell_loads(drive)?;
        let rl: Vec<_> = receivers
            .iter()
            .map(|r| self.sector.cell_loads(r))
            .collect::<Result<_>>()?;
        let same: Vec<bool> = receivers.iter().map(|r| r == drive).collect();
        let ks: Vec<usize> = (0..=nsec / 2).collect();
        let per_k: Vec<Vec<Vec<Complex64>>> = ks
            .par_iter()
            .map(|&k| -> Result<Vec<Vec<Complex64>>> {
                let fh = self.hat(&fl, k);
                let rh: Vec<Vec<Complex64>> = rl.iter().map(|r| self.hat(r, k)).collect();
                let paired = k != 0 && 2 * k != nsec;
                let mut out =
                    vec![vec![Complex64::new(0.0, 0.0); frequency_hz.len()]; receivers.len()];
                if solve_options.solver == Solver::Modal {
                    let one = Complex64::new(1.0, 0.0);
                    let zero = Complex64::new(0.0, 0.0);
                    let kv = self.values(k, one, zero);
                    let mv = self.values(k, zero, one);
                    let mt = modal_terms(&self.pattern, &sym_llt, &kv, &mv, &fh, &rh, lambda_cut)?;
                    for (fi, &f) in frequency_hz.iter().enumerate() {
                        let w = 2.0 * std::f64::consts::PI * f;
                        for (ri, row) in out.iter_mut().enumerate() {
                            row[fi] = mt.evaluate(ri, w, damping, paired) / nsec as f64;
                        }
                    }
                    return Ok(out);
                }
                for (fi, &f) in frequency_hz.iter().enumerate() {
                    let w = 2.0 * std::f64::consts::PI * f;
                    let (ck, cm) = damping.coefficients(w);
                    let lu = self.pattern.factor(&sym, &self.values(k, ck, cm))?;
                    let mut x = fh.clone();
                    solve(&lu, &mut x);
                    let mut xt: Option<Vec<Complex64>> = None;
                    for (ri, r) in rh.iter().enumerate() {
                        let t: Complex64 = r.iter().zip(&x).map(|(a, b)| a.conj() * b).sum();
                        let partner = if !paired {
                            Complex64::new(0.0, 0.0)
                        } else if same[ri] {
                            t
                        } else {
                            let y = xt.get_or_insert_with(|| {
                                let mut y: Vec<Complex64> = fh.iter().map(|v| v.conj()).collect();
                                solve_transpose(&lu, &mut y);
                                y
                            });
                            r.iter().zip(y.iter()).map(|(a, b)| a * b).sum()
                        };
                        out[ri][fi] = (t + partner) / nsec as f64;
                    }
                }
                Ok(out)
            })
            .collect::<Result<_>>()?;
        let mut h = vec![vec![Complex64::new(0.0, 0.0); frequency_hz.len()]; receivers.len()];
        for t in &per_k {
            for (ri, row) in t.iter().enumerate() {
                for (fi, v) in row.iter().enumerate() {
                    h[ri][fi] += v;
                }
            }
        }
        Ok(Response {
            frequency_hz: frequency_hz.to_vec(),
            receptance: h,
            harmonics: ks.len(),
        })
    }
}
