//! The full 3D model: the periodic model's sector repeated N times around
//! the circumference, assembled sparse (global DOF = cell · n_cell + cell
//! DOF, the last sector's right face closing onto cell 0), and solved
//! directly at every frequency with faer's sparse LU (one symbolic
//! factorisation reused). This is the paper's check of the periodic model
//! (Figure 9): on the same mesh both give the same response to solver
//! precision, at N/2 + 1 small factorisations instead of one large one.

use std::collections::BTreeMap;

use num_complex::Complex64;

use crate::error::Result;
use crate::fe::assembly::{solve, Damping, Pattern};
use crate::fe::excitation::Patch;
use crate::fe::mesh::Mesh2d;
use crate::fe::periodic::Sector;
use crate::fe::prestress::PrestressState;
use crate::fe::Response;

/// The assembled full ring.
#[derive(Debug, Clone)]
pub struct FullModel {
    /// The repeated sector.
    pub sector: Sector,
    pattern: Pattern,
    k: Vec<f64>,
    m: Vec<f64>,
}

impl FullModel {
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

    /// Assemble N sectors of the cross-section swept over `2π/N`.
    pub fn new(mesh: &Mesh2d, sectors: usize, theta_order: usize) -> Result<Self> {
        Self::from_sector(Sector::new(mesh, sectors, theta_order)?)
    }

    /// [`FullModel::new`] about an inflated state (docs/prestress.md §5.1).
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

    /// Assemble the N copies of a sector (any [`crate::fe::sector_mesh::SectorMesh`]).
    pub fn from_sector(sector: Sector) -> Result<Self> {
        let sectors = sector.sectors;
        let nc = sector.cell_dofs();
        let n = nc * sectors;
        let maps: Vec<_> = (0..sector.mesh.elements.len())
            .map(|e| sector.local_map(e))
            .collect();
        let global = |s: usize, (d, shift): (usize, usize)| ((s + shift) % sectors) * nc + d;
        let mut pairs = Vec::new();
        for s in 0..sectors {
            for map in &maps {
                for a in map.iter().flatten() {
                    for b in map.iter().flatten() {
                        pairs.push((global(s, *a), global(s, *b)));
                    }
                }
            }
        }
        let pattern = Pattern::new(n, pairs)?;
        let nnz = pattern.nnz();
        let (mut k, mut m) = (vec![0.0; nnz], vec![0.0; nnz]);
        for s in 0..sectors {
            for (e, map) in maps.iter().enumerate() {
                let (ke, me) = sector.element_matrices(e);
                let nd = map.len();
                for (a, ia) in map.iter().enumerate() {
                    let Some(ia) = ia else { continue };
                    for (b, jb) in map.iter().enumerate() {
                        let Some(jb) = jb else { continue };
                        let pos = pattern.position(global(s, *ia), global(s, *jb));
                        k[pos] += ke[a * nd + b];
                        m[pos] += me[a * nd + b];
                    }
                }
            }
        }
        Ok(FullModel {
            sector,
            pattern,
            k,
            m,
        })
    }

    /// Total DOFs.
    pub fn dof_count(&self) -> usize {
        self.pattern.n
    }

    fn global_load(&self, loads: &BTreeMap<usize, Vec<(usize, f64)>>) -> Vec<Complex64> {
        let nc = self.sector.cell_dofs();
        let mut f = vec![Complex64::new(0.0, 0.0); self.pattern.n];
        for (&j, entries) in loads {
            for &(d, v) in entries {
                f[j * nc + d] += v;
            }
        }
        f
    }

    /// Receptance (m/N) at each receiver patch for a unit radial force over
    /// the drive patch, one sparse LU of the whole ring per frequency.
    pub fn receptance(
        &self,
        frequency_hz: &[f64],
        drive: &Patch,
        receivers: &[Patch],
        damping: &Damping,
    ) -> Result<Response> {
        let sym = self.pattern.symbolic_lu()?;
        let f = self.global_load(&self.sector.cell_loads(drive)?);
        let rs: Vec<Vec<Complex64>> = receivers
            .iter()
            .map(|r| Ok(self.global_load(&self.sector.cell_loads(r)?)))
            .collect::<Result<_>>()?;
        let mut h = vec![Vec::with_capacity(frequency_hz.len()); receivers.len()];
        for &fr in frequency_hz {
            let w = 2.0 * std::f64::consts::PI * fr;
            let (ck, cm) = damping.coefficients(w);
            let vals: Vec<Complex64> = self
                .k
                .iter()
                .zip(&self.m)
                .map(|(k, m)| ck * k + cm * m)
                .collect();
            let lu = self.pattern.factor(&sym, &vals)?;
            let mut x = f.clone();
            solve(&lu, &mut x);
            for (ri, r) in rs.iter().enumerate() {
                h[ri].push(r.iter().zip(&x).map(|(a, b)| a * b).sum());
            }
        }
        Ok(Response {
            frequency_hz: frequency_hz.to_vec(),
            receptance: h,
            harmonics: 0,
        })
    }

    /// Residual check `‖D x − f‖ / ‖f‖` of one solve at frequency f (Hz),
    /// for tests of the assembly.
    pub fn residual(&self, frequency_hz: f64, drive: &Patch, damping: &Damping) -> Result<f64> {
        let sym = self.pattern.symbolic_lu()?;
        let f = self.global_load(&self.sector.cell_loads(drive)?);
        let w = 2.0 * std::f64::consts::PI * frequency_hz;
        let (ck, cm) = damping.coefficients(w);
        let vals: Vec<Complex64> = self
            .k
            .iter()
            .zip(&self.m)
            .map(|(k, m)| ck * k + cm * m)
            .collect();
        let lu = self.pattern.factor(&sym, &vals)?;
        let mut x = f.clone();
        solve(&lu, &mut x);
        let r = self.pattern.matvec(&vals, &x);
        let num: f64 = r
            .iter()
            .zip(&f)
            .map(|(a, b)| (a - b).norm_sqr())
            .sum::<f64>()
            .sqrt();
        let den: f64 = f.iter().map(|a| a.norm_sqr()).sum::<f64>().sqrt();
        Ok(num / den)
    }
}
