//! Excitation and receivers: a uniform radial pressure over a small circular
//! patch of the tread surface, and the patch-averaged radial displacement.
//!
//! The patch is the disc `(r̄ (θ − θ_p))² + (z − z_p)² ≤ a²` on the load
//! surface (arc length × axial coordinate), with pressure `p = 1/(π a²)` so
//! that the total force is 1 N. The same weights average the radial
//! displacement over the patch (an impedance head's footprint), so the
//! driving-point mobility `Y = iω wᵀu` is reciprocal and converges under mesh
//! refinement (a nodal point force in a 3D solid does not).
//!
//! Consistent nodal loads are `f_i = ∫ N_i p dS`, integrated exactly in θ
//! and with composite Gauss quadrature (16 × 4 points per edge) along the
//! cross-section edge, where the patch width `2√(a² − (z−z_p)²)` has a square-root
//! edge.

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use crate::fe::element::{gauss, lagrange_1d};
use crate::fe::mesh::Mesh2d;

/// A circular patch on the tread surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Patch {
    /// Circumferential angle of the centre, rad.
    pub theta_rad: f64,
    /// Axial position of the centre, m (0: tread centre).
    pub z_m: f64,
    /// Radius a, m (default 5 mm, an impedance head's footprint).
    pub radius_m: f64,
}

impl Patch {
    /// The driving point of the paper: θ = 0, tread centre, radius `a`.
    pub fn drive(radius_m: f64) -> Self {
        Patch {
            theta_rad: 0.0,
            z_m: 0.0,
            radius_m,
        }
    }
}

/// One quadrature point on a load edge: shape values, radius, half-angle of
/// the patch at this z (rad) and the weight `ds · p · r` (p = 1/(πa²)).
struct EdgePoint {
    edge: usize,
    n: Vec<f64>,
    half_angle: f64,
    weight: f64,
}

/// A patch radius must be positive and finite.
pub(crate) fn check_radius(patch: &Patch) -> Result<()> {
    let a = patch.radius_m;
    if !(a.is_finite() && a > 0.0) {
        return Err(Error::parameter(
            "patch_radius_m",
            format!("must be > 0, got {a}"),
        ));
    }
    Ok(())
}

/// Quadrature points of the patch on one load edge of order `p` with node
/// coordinates `xs` (r, z): (shape values, half-angle of the patch at the
/// point's z, weight `ds · p · r`); empty when the edge misses the patch.
pub(crate) fn edge_quadrature(
    xs: &[[f64; 2]],
    p: usize,
    patch: &Patch,
) -> Vec<(Vec<f64>, f64, f64)> {
    let a = patch.radius_m;
    let (gx, gw) = gauss(4);
    let nsub = 16;
    let pressure = 1.0 / (std::f64::consts::PI * a * a);
    let mut out = Vec::new();
    let zmin = xs.iter().map(|x| x[1]).fold(f64::INFINITY, f64::min);
    let zmax = xs.iter().map(|x| x[1]).fold(f64::NEG_INFINITY, f64::max);
    if zmax < patch.z_m - a || zmin > patch.z_m + a {
        return out;
    }
    for s in 0..nsub {
        let (x0, x1) = (
            -1.0 + 2.0 * s as f64 / nsub as f64,
            -1.0 + 2.0 * (s + 1) as f64 / nsub as f64,
        );
        for (q, &g) in gx.iter().enumerate() {
            let xi = 0.5 * (x0 + x1) + 0.5 * (x1 - x0) * g;
            let (n, d) = lagrange_1d(p, xi);
            let (mut r, mut z, mut dr, mut dz) = (0.0, 0.0, 0.0, 0.0);
            for (i, x) in xs.iter().enumerate() {
                r += n[i] * x[0];
                z += n[i] * x[1];
                dr += d[i] * x[0];
                dz += d[i] * x[1];
            }
            let off = z - patch.z_m;
            if off.abs() >= a {
                continue;
            }
            let ds = (dr * dr + dz * dz).sqrt() * 0.5 * (x1 - x0) * gw[q];
            out.push((n, (a * a - off * off).sqrt() / r, ds * pressure * r));
        }
    }
    out
}

fn edge_points(mesh: &Mesh2d, patch: &Patch) -> Result<Vec<EdgePoint>> {
    check_radius(patch)?;
    let mut out = Vec::new();
    for (ei, edge) in mesh.load_edges.iter().enumerate() {
        let xs: Vec<[f64; 2]> = edge.iter().map(|&n| mesh.nodes[n]).collect();
        out.extend(edge_quadrature(&xs, mesh.order, patch).into_iter().map(
            |(n, half_angle, weight)| EdgePoint {
                edge: ei,
                n,
                half_angle,
                weight,
            },
        ));
    }
    let total: f64 = out.iter().map(|p| p.weight * 2.0 * p.half_angle).sum();
    if (total - 1.0).abs() > 0.02 {
        return Err(Error::parameter(
            "patch",
            format!(
                "the patch at z = {} m, radius {} m does not lie on the tread surface (it carries {:.3} N of 1 N)",
                patch.z_m, patch.radius_m, total
            ),
        ));
    }
    Ok(out)
}

/// Radial nodal loads of the patch for circumferential order n of the
/// harmonic model, centred at θ = 0 (a patch at θ_p multiplies them by
/// `e^{−inθ_p}`): `G_n,i = ∫ N_i ∫ p e^{−inθ} r dθ ds`, with
/// `∫ e^{−inθ} dθ = 2 sin(nθ_h)/n` over `|θ| ≤ θ_h`. Returned per mesh node.
pub fn harmonic_patch_load(mesh: &Mesh2d, patch: &Patch, n: usize) -> Result<Vec<f64>> {
    let pts = edge_points(mesh, patch)?;
    let mut f = vec![0.0; mesh.node_count()];
    for p in &pts {
        let th = if n == 0 {
            2.0 * p.half_angle
        } else {
            2.0 * (n as f64 * p.half_angle).sin() / n as f64
        };
        for (i, &node) in mesh.load_edges[p.edge].iter().enumerate() {
            f[node] += p.weight * th * p.n[i];
        }
    }
    Ok(f)
}

/// Radial nodal loads of the patch on the periodic mesh: `N` sectors of
/// angle `h = 2π/N`, θ-order `pt`, cell j holding the θ-nodes
/// `θ = j h + b h/pt`, b = 0..pt−1. Key `(cell, b, node)`; the θ integral of
/// each Lagrange function over the patch's part of a sector is exact.
pub fn sector_patch_loads(
    mesh: &Mesh2d,
    patch: &Patch,
    sectors: usize,
    pt: usize,
) -> Result<BTreeMap<(usize, usize, usize), f64>> {
    let pts = edge_points(mesh, patch)?;
    let h = 2.0 * std::f64::consts::PI / sectors as f64;
    let max_half = pts.iter().map(|p| p.half_angle).fold(0.0, f64::max);
    if max_half >= std::f64::consts::PI / 2.0 {
        return Err(Error::parameter(
            "patch_radius_m",
            "patch spans more than half the circumference",
        ));
    }
    let s0 = ((patch.theta_rad - max_half) / h).floor() as i64;
    let s1 = ((patch.theta_rad + max_half) / h).floor() as i64;
    let (tx, tw) = gauss(pt + 1);
    let mut out = BTreeMap::new();
    let nn = sectors as i64;
    for s in s0..=s1 {
        let (a0, a1) = (s as f64 * h, (s + 1) as f64 * h);
        for p in &pts {
            let lo = (patch.theta_rad - p.half_angle).max(a0);
            let hi = (patch.theta_rad + p.half_angle).min(a1);
            if hi <= lo {
                continue;
            }
            // ∫ L_b(θ) dθ over [lo, hi]
            let mut lint = vec![0.0; pt + 1];
            for (q, &g) in tx.iter().enumerate() {
                let th = 0.5 * (lo + hi) + 0.5 * (hi - lo) * g;
                let zeta = 2.0 * (th - a0) / h - 1.0;
                let (l, _) = lagrange_1d(pt, zeta);
                for b in 0..=pt {
                    lint[b] += l[b] * tw[q] * 0.5 * (hi - lo);
                }
            }
            for (b, &lb) in lint.iter().enumerate() {
                let (cell, layer) = if b == pt {
                    ((s + 1).rem_euclid(nn) as usize, 0)
                } else {
                    (s.rem_euclid(nn) as usize, b)
                };
                for (i, &node) in mesh.load_edges[p.edge].iter().enumerate() {
                    *out.entry((cell, layer, node)).or_insert(0.0) += p.weight * lb * p.n[i];
                }
            }
        }
    }
    Ok(out)
}
