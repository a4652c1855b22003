//! Inflation pre-stress of a tread pitch (docs/prestress.md §5.1,
//! docs/materials.md §5.2): a sector whose elements are not all there (the
//! lateral grooves of a pattern) has no axisymmetric inflated state, so the
//! static state is solved on the sector itself.
//!
//! The inflation load is the same in every pitch, so the static state is the
//! Bloch harmonic k = 0 of the periodic model: `K₀ u = p f₁` on one sector's
//! cell DOFs (the right face takes its partner's displacement), f₁ the
//! consistent load of unit pressure on the carcass's inner surface — the
//! section's pressure edges swept over each θ-element,
//! `f_(b,a) = f_a^{2D}/(2π) · ∫ L_b dθ` (exact: in cylindrical components the
//! load per unit angle does not depend on θ). Linear (the undeformed pitch,
//! `σ = C ε(u)` at every 3D Gauss point of both quadrature rules, as K is
//! integrated: the fully integrated part `C − λ m mᵀ` at the (p+1)²(p_θ+1)
//! points, the volumetric `λ m mᵀ` at the p²(p_θ+1) points). The tangent of
//! every element is then `K + K_σ − L`,
//! `K_σ = ∫ Gᵀ diag(σ⁰, σ⁰, σ⁰) G dV` with the stress of each 3D point (the
//! sector kernel of [`crate::fe::geometric`] with θ-dependent stress) and L
//! the load stiffness of its pressure faces.
//!
//! On a complete sweep (nothing removed) the solution is θ-independent and
//! equals the section's axisymmetric linear state exactly; tested.

use num_complex::Complex64;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::fe::assembly::solve;
use crate::fe::element::{gauss, lagrange_1d, point_2d};
use crate::fe::geometric::{
    add_geometric, edge_pressure_load, sector_edge_load_stiffness, stress_matrix,
};
use crate::fe::material::{rotate_to_local, Elastic, MaterialAxes};
use crate::fe::periodic::{PeriodicModel, Sector};
use crate::fe::prestress::{
    closed_at_clamps, pressure_edges, PressureEdge, PrestressMethod, PrestressOptions,
};
use crate::fe::sector_mesh::Shape;

/// The inflated state of a pitch and the tangent of each of its elements.
#[derive(Debug, Clone)]
pub struct SectorPrestress {
    /// Inflation pressure p, Pa.
    pub pressure_pa: f64,
    /// Per sector element: the tangent `K + K_σ − L`, row-major.
    pub tangents: Vec<Vec<f64>>,
    /// True when the assembled tangent is symmetric (a pressure surface
    /// closed at clamped nodes, or no load stiffness).
    pub symmetric: bool,
    /// Whether the tangent includes the load stiffness L.
    pub load_stiffness: bool,
    /// Largest static displacement magnitude, m.
    pub max_displacement_m: f64,
    /// The static displacement (u_r, u_θ, u_z) at each cell DOF triple, m
    /// (cell-DOF order of the sector).
    pub displacement_m: Vec<f64>,
}

impl SectorPrestress {
    /// Inflate the (unstressed) `sector` to `pressure_pa` (> 0): linear
    /// static solve of the pitch (see the module docs).
    pub fn solve(sector: &Sector, pressure_pa: f64, options: &PrestressOptions) -> Result<Self> {
        if !(pressure_pa.is_finite() && pressure_pa > 0.0) {
            return Err(Error::parameter(
                "pressure_pa",
                format!("a pre-stress needs a pressure > 0 Pa, got {pressure_pa}"),
            ));
        }
        if options.method != PrestressMethod::Linear {
            return Err(Error::option(
                "prestress",
                "nonlinear",
                "the pre-stress of a patterned pitch is linear (a static solve of the 3D pitch; the nonlinear one is axisymmetric): use the linear one",
            ));
        }
        let mesh = &sector.mesh;
        let section = mesh.section.as_ref().ok_or_else(|| {
            Error::fe_mesh(
                "an inflation pre-stress needs a swept pitch (its cross-section's pressure surface); an imported pitch mesh has none",
            )
        })?;
        if section.pressure_edges.is_empty() {
            return Err(Error::fe_mesh(
                "FE pre-stress: the section has no pressure surface",
            ));
        }
        let edges = pressure_edges(section)?;
        let mut edges_of: Vec<Vec<usize>> = vec![Vec::new(); section.elements.len()];
        for (i, e) in edges.iter().enumerate() {
            edges_of[e.element].push(i);
        }
        let p = section.order;
        let pt = mesh.theta_order;
        let hs = mesh.sector_angle_rad() / mesh.theta_elements as f64;
        let parent = |e: usize| -> Result<usize> {
            match mesh.shape[e] {
                Shape::Swept { parent } => Ok(parent),
                Shape::Hex27 => Err(Error::fe_mesh(
                    "an inflation pre-stress needs a swept pitch; this one has hexahedra",
                )),
            }
        };
        // θ weights ∫ L_b dζ / 2 (they sum to 1)
        let (tx, tw) = gauss(pt + 1);
        let mut wtheta = vec![0.0; pt + 1];
        for (q, &z) in tx.iter().enumerate() {
            let (l, _) = lagrange_1d(pt, z);
            for b in 0..=pt {
                wtheta[b] += 0.5 * tw[q] * l[b];
            }
        }
        // unit-pressure load on the cell DOFs (k = 0)
        let n = sector.cell_dofs();
        let mut f = vec![0.0; n];
        let maps: Vec<Vec<Option<(usize, usize)>>> = (0..mesh.elements.len())
            .map(|e| sector.local_map(e))
            .collect();
        for (e, map) in maps.iter().enumerate() {
            let par = parent(e)?;
            let m = section.elements[par].len();
            for &i in &edges_of[par] {
                let edge = &edges[i];
                let xs: Vec<[f64; 2]> = edge.nodes.iter().map(|&k| section.nodes[k]).collect();
                let fe = edge_pressure_load(p, &xs, edge.sign);
                for (b, wb) in wtheta.iter().enumerate() {
                    for (a, &loc) in edge.local.iter().enumerate() {
                        let node = b * m + loc;
                        let w = hs * wb / (2.0 * std::f64::consts::PI);
                        if let Some((d, _)) = map[3 * node] {
                            f[d] += w * fe[a][0];
                        }
                        if let Some((d, _)) = map[3 * node + 2] {
                            f[d] += w * fe[a][1];
                        }
                    }
                }
            }
        }
        // K₀ u = p f₁
        let model = PeriodicModel::from_sector(sector.clone())?;
        let k0 = model.static_stiffness();
        let pattern = model.reduced_pattern();
        let sym = pattern.symbolic_lu()?;
        let lu = pattern.factor(&sym, &k0).map_err(|_| {
            Error::fe_solver(
                "FE pre-stress: the pitch's static stiffness is singular (is it clamped at the beads?)",
            )
        })?;
        let mut x: Vec<Complex64> = f
            .iter()
            .map(|v| Complex64::new(pressure_pa * v, 0.0))
            .collect();
        solve(&lu, &mut x);
        let u: Vec<f64> = x.iter().map(|v| v.re).collect();
        let max_displacement_m = u
            .chunks(3)
            .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
            .fold(0.0, f64::max);
        // per element: K + K_σ(σ(u)) − p L
        let tangents = (0..mesh.elements.len())
            .into_par_iter()
            .map(|e| -> Result<Vec<f64>> {
                let par = parent(e)?;
                let coords = section.element_coords(par);
                let ue: Vec<f64> = maps[e]
                    .iter()
                    .map(|d| d.map_or(0.0, |(i, _)| u[i]))
                    .collect();
                let mat = &mesh.materials[mesh.element_material[e]];
                let mut k = sector_geometric(p, pt, &coords, mat, mesh.material_axes, &ue, hs)
                    .ok_or_else(|| {
                        Error::fe_mesh(format!("FE pre-stress: sector element {e} is inverted"))
                    })?;
                for (a, b) in k.iter_mut().zip(&sector.element_matrices(e).0) {
                    *a += b;
                }
                if options.load_stiffness {
                    subtract_load_stiffness(
                        &mut k,
                        &edges,
                        &edges_of[par],
                        section,
                        p,
                        pt,
                        hs,
                        pressure_pa,
                        coords.len(),
                    );
                }
                Ok(k)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(SectorPrestress {
            pressure_pa,
            tangents,
            symmetric: !options.load_stiffness || closed_at_clamps(section, &edges),
            load_stiffness: options.load_stiffness,
            max_displacement_m,
            displacement_m: u,
        })
    }

    /// One line for the provenance of an output.
    pub fn describe(&self) -> String {
        format!(
            "linear, static solve of the 3D pitch (Bloch k = 0); tangent K + K_σ{} per 3D Gauss point; largest static displacement {:.2} mm",
            if self.load_stiffness { " − L" } else { " (no L)" },
            1e3 * self.max_displacement_m
        )
    }
}

/// `K_σ` of a swept element (section element of order `p`, θ-order `pt`,
/// angle `hs`) for the stress `σ = C ε(u_e)` of its displacement `ue` at
/// every 3D Gauss point of the two rules (module docs). None when inverted.
fn sector_geometric(
    p: usize,
    pt: usize,
    coords: &[[f64; 2]],
    mat: &Elastic,
    axes: MaterialAxes,
    ue: &[f64],
    hs: f64,
) -> Option<Vec<f64>> {
    let m = coords.len();
    let nn = m * (pt + 1);
    let ndof = 3 * nn;
    let mut k = vec![0.0; ndof * ndof];
    let mut b = vec![[0.0; 6]; ndof];
    let mut hv = vec![[0.0; 9]; ndof];
    // (points per section direction, stress part)
    enum Part {
        Full,
        Volumetric,
    }
    let (lam, ortho) = match mat {
        Elastic::Isotropic(iso) => (iso.lame().0, None),
        Elastic::Orthotropic(o) => (o.volumetric_lambda_pa(), Some(o.stiffness())),
    };
    let g = match mat {
        Elastic::Isotropic(iso) => iso.lame().1,
        Elastic::Orthotropic(_) => 0.0,
    };
    let (tx, tw) = gauss(pt + 1);
    for (np2, part) in [(p + 1, Part::Full), (p.max(1), Part::Volumetric)] {
        let (gx, gw) = gauss(np2);
        for (ix, &xi) in gx.iter().enumerate() {
            for (iy, &eta) in gx.iter().enumerate() {
                let p2 = point_2d(p, coords, xi, eta)?;
                let ir = 1.0 / p2.r;
                let c_loc = ortho.map(|c| {
                    let t = match axes {
                        MaterialAxes::Cylindrical => [0.0, 1.0],
                        MaterialAxes::AlongXi => p2.tangent,
                    };
                    rotate_to_local(&c, t)
                });
                for (it, &zeta) in tx.iter().enumerate() {
                    let (lt, dlt) = lagrange_1d(pt, zeta);
                    let w = gw[ix] * gw[iy] * tw[it] * p2.det * p2.r * hs / 2.0;
                    for bb in 0..=pt {
                        for a in 0..m {
                            let node = bb * m + a;
                            let s = p2.n[a] * lt[bb];
                            let sr = p2.dr[a] * lt[bb];
                            let sz = p2.dz[a] * lt[bb];
                            let st = p2.n[a] * dlt[bb] * 2.0 / hs;
                            b[3 * node] = [sr, s * ir, 0.0, st * ir, 0.0, sz];
                            b[3 * node + 1] = [0.0, st * ir, 0.0, sr - s * ir, sz, 0.0];
                            b[3 * node + 2] = [0.0, 0.0, sz, 0.0, st * ir, sr];
                            hv[3 * node] = [sr, st * ir, sz, 0.0, s * ir, 0.0, 0.0, 0.0, 0.0];
                            hv[3 * node + 1] = [0.0, -s * ir, 0.0, sr, st * ir, sz, 0.0, 0.0, 0.0];
                            hv[3 * node + 2] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, sr, st * ir, sz];
                        }
                    }
                    let mut eps = [0.0; 6];
                    for (row, u) in b.iter().zip(ue) {
                        for (e, r) in eps.iter_mut().zip(row) {
                            *e += r * u;
                        }
                    }
                    let tr = eps[0] + eps[1] + eps[2];
                    let sigma = match (&part, &c_loc) {
                        (Part::Volumetric, _) => {
                            let t = lam * tr;
                            [t, t, t, 0.0, 0.0, 0.0]
                        }
                        (Part::Full, None) => [
                            2.0 * g * eps[0],
                            2.0 * g * eps[1],
                            2.0 * g * eps[2],
                            g * eps[3],
                            g * eps[4],
                            g * eps[5],
                        ],
                        (Part::Full, Some(c)) => {
                            let mut s = [0.0; 6];
                            for (i, si) in s.iter_mut().enumerate() {
                                *si = (0..6).map(|j| c[i][j] * eps[j]).sum::<f64>()
                                    - if i < 3 { lam * tr } else { 0.0 };
                            }
                            s
                        }
                    };
                    add_geometric(&mut k, &hv, &stress_matrix(&sigma), w);
                }
            }
        }
    }
    for i in 0..ndof {
        for j in 0..i {
            k[i * ndof + j] = k[j * ndof + i];
        }
    }
    Some(k)
}

/// `k −= p L` of the pressure faces of a swept element (local node
/// `c·(p+1) + a` of the face = element node `c·m + local[a]`).
#[allow(clippy::too_many_arguments)]
fn subtract_load_stiffness(
    k: &mut [f64],
    edges: &[PressureEdge],
    mine: &[usize],
    section: &crate::fe::mesh::Mesh2d,
    p: usize,
    pt: usize,
    hs: f64,
    pressure_pa: f64,
    m: usize,
) {
    let nd = 3 * m * (pt + 1);
    for &i in mine {
        let edge = &edges[i];
        let me = edge.nodes.len();
        let x: Vec<[f64; 2]> = edge.nodes.iter().map(|&n| section.nodes[n]).collect();
        let l = sector_edge_load_stiffness(p, pt, &x, edge.sign, hs);
        let ne = 3 * me * (pt + 1);
        let to_elem = |loc: usize| (loc / me) * m + edge.local[loc % me];
        for a in 0..me * (pt + 1) {
            for b in 0..me * (pt + 1) {
                let (ea, eb) = (to_elem(a), to_elem(b));
                for ci in 0..3 {
                    for cj in 0..3 {
                        k[(3 * ea + ci) * nd + 3 * eb + cj] -=
                            pressure_pa * l[(3 * a + ci) * ne + 3 * b + cj];
                    }
                }
            }
        }
    }
}
