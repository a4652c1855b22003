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
    generalized_eigen_complex, generalized_eigen_nonsymmetric, solve, solve_transpose, Damping,
    Pattern,
};
use crate::fe::element::{hex27_element, sector_element_elastic};
use crate::fe::excitation::Patch;
use crate::fe::harmonic::unsymmetric_modal;
use crate::fe::mesh::Mesh2d;
use crate::fe::modal::modal_terms;
use crate::fe::prestress::PrestressState;
use crate::fe::sector_mesh::{SectorMesh, Shape};
use crate::fe::sector_prestress::SectorPrestress;
use crate::fe::{Mode, Response, SolveOptions, Solver};

/// Element matrices and DOF numbering of one sector (shared by the periodic
/// and full models).
#[derive(Debug, Clone)]
pub struct Sector {
    /// The sector's 3D mesh.
    pub mesh: SectorMesh,
    /// Number of sectors N.
    pub sectors: usize,
    /// Lagrange order in θ.
    pub theta_order: usize,
    /// Distinct element matrices (K, M), row-major: the sub-elements of one
    /// swept section element share theirs (K the tangent `K + K_σ − L` about
    /// the pre-stress, when there is one).
    pub matrices: Vec<(Vec<f64>, Vec<f64>)>,
    /// Per element: its entry of `matrices`.
    pub element_matrix: Vec<usize>,
    /// Cell DOF of each node's (u_r, u_θ, u_z); None when clamped or on the
    /// right face (which uses its partner's in the next cell).
    pub cell_dof: Vec<[Option<usize>; 3]>,
    /// DOFs per cell.
    pub cell_count: usize,
    /// True when the assembled K is symmetric (see
    /// [`PrestressState::is_symmetric`]).
    pub symmetric: bool,
}

impl Sector {
    /// Sweep the cross-section over `h = 2π/N` (one element in θ).
    pub fn new(mesh: &Mesh2d, sectors: usize, theta_order: usize) -> Result<Self> {
        Self::new_prestressed(mesh, sectors, theta_order, None)
    }

    /// [`Sector::new`] about an inflated state computed on the same mesh
    /// (docs/prestress.md §5.1): the same stress in every sector (its
    /// cylindrical components do not change from sector to sector).
    pub fn new_prestressed(
        mesh: &Mesh2d,
        sectors: usize,
        theta_order: usize,
        prestress: Option<&PrestressState>,
    ) -> Result<Self> {
        Self::from_mesh_prestressed(SectorMesh::sweep(mesh, sectors, 1, theta_order)?, prestress)
    }

    /// The element matrices and DOFs of a sector mesh.
    pub fn from_mesh(mesh: SectorMesh) -> Result<Self> {
        Self::from_mesh_prestressed(mesh, None)
    }

    /// [`Sector::from_mesh`] about an axisymmetric inflated state computed on
    /// the swept mesh's cross-section (every swept element gets its section
    /// element's tangent; an imported hexahedral mesh has no section and is
    /// refused).
    pub fn from_mesh_prestressed(
        mesh: SectorMesh,
        prestress: Option<&PrestressState>,
    ) -> Result<Self> {
        mesh.validate()?;
        if let Some(s) = prestress {
            let section = mesh.section.as_ref().ok_or_else(|| {
                Error::fe_mesh(
                    "an inflation pre-stress needs a swept sector mesh (its cross-section); an imported pitch mesh has none",
                )
            })?;
            s.check_mesh(section)?;
        }
        let h = mesh.sector_angle_rad();
        let hs = h / mesh.theta_elements as f64;
        let pt = mesh.theta_order;
        // one matrix per swept parent, one per hexahedron
        let mut key_of: BTreeMap<usize, usize> = BTreeMap::new();
        let mut jobs: Vec<usize> = Vec::new(); // representative element per matrix
        let mut element_matrix = Vec::with_capacity(mesh.elements.len());
        for (e, shape) in mesh.shape.iter().enumerate() {
            let idx = match shape {
                Shape::Swept { parent } => *key_of.entry(*parent).or_insert_with(|| {
                    jobs.push(e);
                    jobs.len() - 1
                }),
                Shape::Hex27 => {
                    jobs.push(e);
                    jobs.len() - 1
                }
            };
            element_matrix.push(idx);
        }
        let matrices = jobs
            .into_par_iter()
            .map(|e| {
                let mat = &mesh.materials[mesh.element_material[e]];
                let bad = |_| Error::fe_mesh(format!("FE mesh element {e} is inverted"));
                match mesh.shape[e] {
                    Shape::Swept { parent } => {
                        let s = mesh
                            .section
                            .as_ref()
                            .expect("validated: swept has a section");
                        let (k, m) = sector_element_elastic(
                            s.order,
                            pt,
                            &s.element_coords(parent),
                            mat,
                            mesh.material_axes,
                            hs,
                        )
                        .map_err(bad)?;
                        match prestress {
                            None => Ok((k, m)),
                            Some(st) => Ok((st.sector_element(s, parent, pt, hs)?, m)),
                        }
                    }
                    Shape::Hex27 => {
                        let xs: Vec<[f64; 3]> =
                            mesh.elements[e].iter().map(|&n| mesh.nodes[n]).collect();
                        hex27_element(&xs, mat, mesh.material_axes).map_err(bad)
                    }
                }
            })
            .collect::<Result<Vec<_>>>()?;
        let mut count = 0;
        let cell_dof: Vec<[Option<usize>; 3]> = (0..mesh.nodes.len())
            .map(|i| {
                if mesh.clamped[i] || mesh.partner[i].is_some() {
                    [None; 3]
                } else {
                    let d = [Some(count), Some(count + 1), Some(count + 2)];
                    count += 3;
                    d
                }
            })
            .collect();
        if count == 0 {
            return Err(Error::fe_mesh("FE mesh has no free DOFs"));
        }
        Ok(Sector {
            sectors: mesh.sectors,
            theta_order: pt,
            mesh,
            matrices,
            element_matrix,
            cell_dof,
            cell_count: count,
            symmetric: prestress.is_none_or(|s| s.is_symmetric()),
        })
    }

    /// DOFs per cell (the sector's nodes less its right face).
    pub fn cell_dofs(&self) -> usize {
        self.cell_count
    }

    /// Component (0 r, 1 θ, 2 z) of each cell DOF.
    pub fn cell_component(&self) -> Vec<usize> {
        let mut c = vec![0; self.cell_count];
        for d in &self.cell_dof {
            for (k, x) in d.iter().enumerate() {
                if let Some(i) = x {
                    c[*i] = k;
                }
            }
        }
        c
    }

    /// For element e's local DOF index: (cell DOF, shift) where shift = 1 for
    /// the right face (next cell), or None when clamped.
    pub(crate) fn local_map(&self, e: usize) -> Vec<Option<(usize, usize)>> {
        let conn = &self.mesh.elements[e];
        let mut out = Vec::with_capacity(3 * conn.len());
        for &node in conn {
            let (n, shift) = match self.mesh.partner[node] {
                Some(l) => (l, 1),
                None => (node, 0),
            };
            let clamped = self.mesh.clamped[node];
            for c in 0..3 {
                out.push(if clamped {
                    None
                } else {
                    self.cell_dof[n][c].map(|d| (d, shift))
                });
            }
        }
        out
    }

    /// The sector about the 3D inflated state of its pitch: every element's
    /// K replaced by its tangent `K + K_σ − L`
    /// ([`crate::fe::sector_prestress::SectorPrestress`], computed on this
    /// sector unstressed).
    pub fn with_pitch_prestress(mut self, state: &SectorPrestress) -> Result<Self> {
        if state.tangents.len() != self.mesh.elements.len() {
            return Err(Error::fe_mesh(
                "FE pre-stress: the pitch state was computed on another sector",
            ));
        }
        let mut matrices = Vec::with_capacity(state.tangents.len());
        for (e, k) in state.tangents.iter().enumerate() {
            matrices.push((k.clone(), self.element_matrices(e).1.clone()));
        }
        self.element_matrix = (0..matrices.len()).collect();
        self.matrices = matrices;
        self.symmetric = state.symmetric;
        Ok(self)
    }

    /// Element e's (K, M).
    pub fn element_matrices(&self, e: usize) -> &(Vec<f64>, Vec<f64>) {
        &self.matrices[self.element_matrix[e]]
    }

    /// Cell load vectors of a patch: cell j → (cell DOF, value), radial.
    pub fn cell_loads(&self, patch: &Patch) -> Result<BTreeMap<usize, Vec<(usize, f64)>>> {
        let loads = self.mesh.patch_loads(patch)?;
        let mut out: BTreeMap<usize, Vec<(usize, f64)>> = BTreeMap::new();
        for ((cell, node), v) in loads {
            if let Some(d) = self.cell_dof[node][0] {
                out.entry(cell).or_default().push((d, v));
            }
        }
        Ok(out)
    }
}

/// The Bloch-reduced sector model.
#[derive(Debug, Clone)]
pub struct PeriodicModel {
    /// The sector.
    pub sector: Sector,
    pattern: Pattern,
    /// K and M split by phase exponent d = −1, 0, 1 (index d + 1).
    k_parts: [Vec<f64>; 3],
    m_parts: [Vec<f64>; 3],
}

impl PeriodicModel {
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

    /// Build the reduced pattern and the phase-split matrices of the
    /// cross-section swept over `2π/N`.
    pub fn new(mesh: &Mesh2d, sectors: usize, theta_order: usize) -> Result<Self> {
        Self::from_sector(Sector::new(mesh, sectors, theta_order)?)
    }

    /// [`PeriodicModel::new`] about an inflated state (docs/prestress.md §5.1).
    pub fn new_prestressed(
        mesh: &Mesh2d,
        sectors: usize,
        theta_order: usize,
        prestress: Option<&PrestressState>,
    ) -> Result<Self> {
        Self::from_sector(Sector::new_prestressed(
            mesh,
            sectors,
            theta_order,
            prestress,
        )?)
    }

    /// The Bloch-reduced model of a sector (any [`SectorMesh`]: swept,
    /// patterned or imported).
    pub fn from_sector(sector: Sector) -> Result<Self> {
        let n = sector.cell_dofs();
        let maps: Vec<_> = (0..sector.mesh.elements.len())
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
            let (ke, me) = sector.element_matrices(e);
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

    /// The stiffness of harmonic k = 0 (the static problem of a load that is
    /// the same in every sector) on [`PeriodicModel::reduced_pattern`].
    pub(crate) fn static_stiffness(&self) -> Vec<Complex64> {
        self.values(0, Complex64::new(1.0, 0.0), Complex64::new(0.0, 0.0))
    }

    /// The sparsity pattern of the reduced (cell) matrices.
    pub(crate) fn reduced_pattern(&self) -> &Pattern {
        &self.pattern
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
        let (vals, vecs) = if self.sector.symmetric {
            generalized_eigen_complex(&kd, &md, n, self.pattern.parallelism())?
        } else {
            generalized_eigen_nonsymmetric(&kd, &md, n, self.pattern.parallelism())?
        };
        let comp = self.sector.cell_component();
        Ok(vals
            .iter()
            .take(count)
            .enumerate()
            .map(|(i, &lam)| {
                let mut sh = [0.0; 3];
                for d in 0..n {
                    sh[comp[d]] += vecs[i * n + d].norm_sqr() * md[d * n + d].re;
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
    /// symmetry), each solved directly at every frequency. When the sector's
    /// K is not symmetric (an open pressure surface), `A_{N−k} ≠ A_kᵀ` and
    /// every k = 0..N−1 is solved (direct solver only).
    pub fn receptance(
        &self,
        frequency_hz: &[f64],
        drive: &Patch,
        receivers: &[Patch],
        damping: &Damping,
        solve_options: &SolveOptions,
    ) -> Result<Response> {
        let nsec = self.sector.sectors;
        let symmetric = self.sector.symmetric;
        if solve_options.solver == Solver::Modal && !symmetric {
            return Err(unsymmetric_modal());
        }
        let lambda_cut = solve_options.lambda_cut(frequency_hz);
        let sym = self.pattern.symbolic_lu()?;
        let sym_llt = self.pattern.symbolic_llt()?;
        let fl = self.sector.cell_loads(drive)?;
        let rl: Vec<_> = receivers
            .iter()
            .map(|r| self.sector.cell_loads(r))
            .collect::<Result<_>>()?;
        let same: Vec<bool> = receivers.iter().map(|r| r == drive).collect();
        let ks: Vec<usize> = if symmetric {
            (0..=nsec / 2).collect()
        } else {
            (0..nsec).collect()
        };
        let per_k: Vec<Vec<Vec<Complex64>>> = ks
            .par_iter()
            .map(|&k| -> Result<Vec<Vec<Complex64>>> {
                let fh = self.hat(&fl, k);
                let rh: Vec<Vec<Complex64>> = rl.iter().map(|r| self.hat(r, k)).collect();
                let paired = symmetric && k != 0 && 2 * k != nsec;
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
