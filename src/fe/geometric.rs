//! Element kernels of the stiffness about a pre-stressed state
//! (docs/prestress.md §5.1): the material tangent with its moduli given at
//! each quadrature point, the initial-stress (geometric) stiffness `K_σ` and
//! the pressure (follower) load stiffness `L`, for the harmonic (2D) and the
//! sector (3D) elements of [`crate::fe::element`].
//!
//! **Displacement gradient** in cylindrical (physical) components:
//!
//! ```text
//! H = [[u_r,r, (u_r,θ − u_θ)/r, u_r,z],
//!      [u_θ,r, (u_θ,θ + u_r)/r, u_θ,z],
//!      [u_z,r,  u_z,θ/r,        u_z,z]]
//! K_σ(δu, Δu) = ∫ Σ_i Σ_kl δH_ik σ⁰_kl ΔH_il dV      (= ∫ Gᵀ diag(σ⁰, σ⁰, σ⁰) G dV)
//! ```
//!
//! with σ⁰ the Cauchy stress of the static state (Voigt order rr, θθ, zz, rθ,
//! θz, rz). The DOFs are cylindrical components, so the components of an
//! axisymmetric σ⁰ in the local frame are the same at every sector's Gauss
//! points (`σ_xyz = Q σ_rθz Qᵀ` with Q the frame at that point): the sector
//! kernel takes them as they are. In the harmonic model, `u = (U_r, iV, U_z)
//! e^{inθ}` makes the rθ, θr, θz, zθ entries of H imaginary and the others
//! real; with `σ_rθ = σ_θz = 0` (an axisymmetric state) `K_σ` is then real
//! symmetric (the kernel ignores σ_rθ, σ_θz).
//!
//! The material part is `∫ Bᵀ c B dV` with an isotropic tangent
//! `c = λ I⊗I + 2G 𝕀` given per quadrature point (`PointState::lame_pa`),
//! integrated like the unstressed element: the (p+1)-point rule carries the
//! shear part and the p-point rule the volumetric part (selective reduced
//! integration), each with its own stress. An anisotropic material will
//! replace the two moduli by a 6×6 matrix per point.
//!
//! **Pressure load** on a surface `x(ξ, θ)` swept from a boundary edge of the
//! section: `f = s p ∫ N (x_ξ × x_θ) dξ dθ`, in cylindrical components
//! `s p r (−z_ξ, 0, r_ξ) dξ dθ`, with `s = ±1` orienting it from the gas into
//! the rubber. Its derivative `L = ∂f/∂u` (docs/prestress.md §5.1's
//! `L_ab = p ∫ N_a (N_b,η [x_ξ]× − N_b,ξ [x_η]×)` written out in the rotating
//! basis, `∂e_r/∂θ = e_θ`, `∂e_θ/∂θ = −e_r`):
//!
//! ```text
//! δf_r = s p [−r δu_z,ξ − z_ξ (δu_θ,θ + δu_r)]
//! δf_θ = s p [ z_ξ (δu_r,θ − δu_θ) − r_ξ δu_z,θ]
//! δf_z = s p [ r δu_r,ξ + r_ξ (δu_θ,θ + δu_r)]
//! ```
//!
//! Its antisymmetric part is the boundary term `s p [r (W_z U_r − W_r U_z)]`
//! at the ends of the loaded curve: it vanishes where the curve ends at
//! clamped nodes (the tyre's cavity, closed by the rim), so that the assembled
//! L is symmetric there (the load has the potential −pV).

use crate::fe::element::{add_btdb, gauss, lagrange_1d, point_2d, symmetrise, BadElement};

/// Tangent moduli and Cauchy stress at one quadrature point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    /// Lamé constants `(λ, G)` of the isotropic tangent `c = λ I⊗I + 2G 𝕀`
    /// at this point, Pa (the part integrated by this point's rule).
    pub lame_pa: [f64; 2],
    /// Cauchy stress σ⁰ (the part integrated by this point's rule),
    /// cylindrical components in Voigt order (rr, θθ, zz, rθ, θz, rz), Pa.
    pub stress_pa: [f64; 6],
}

/// The state of one cross-section element at the Gauss points of its two
/// rules, in the kernels' order (point `ix·n + iy` at (ξ_ix, η_iy)).
#[derive(Debug, Clone, PartialEq)]
pub struct ElementState {
    /// (p+1)² points: shear part of the tangent and of the stress.
    pub full: Vec<PointState>,
    /// max(p,1)² points: volumetric part.
    pub reduced: Vec<PointState>,
}

impl ElementState {
    /// The unstressed state of a linear material (`λ`, `G` from
    /// [`crate::fe::Material::lame`]): its tangent is the element's own K.
    pub fn unstressed(p: usize, lame_pa: (f64, f64)) -> Self {
        let (lam, g) = lame_pa;
        ElementState {
            full: vec![
                PointState {
                    lame_pa: [0.0, g],
                    stress_pa: [0.0; 6],
                };
                (p + 1) * (p + 1)
            ],
            reduced: vec![
                PointState {
                    lame_pa: [lam, 0.0],
                    stress_pa: [0.0; 6],
                };
                p.max(1) * p.max(1)
            ],
        }
    }

    fn rules(&self, p: usize) -> [(usize, &[PointState]); 2] {
        let (nf, nr) = (p + 1, p.max(1));
        assert_eq!(
            self.full.len(),
            nf * nf,
            "full-rule points of an element state"
        );
        assert_eq!(
            self.reduced.len(),
            nr * nr,
            "reduced-rule points of an element state"
        );
        [(nf, &self.full), (nr, &self.reduced)]
    }
}

/// Which parts of the tangent a kernel adds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Parts {
    /// The material part `∫ Bᵀ c B dV`.
    pub material: bool,
    /// The initial-stress part `K_σ`.
    pub geometric: bool,
}

impl Parts {
    /// Both parts.
    pub const ALL: Parts = Parts {
        material: true,
        geometric: true,
    };
    /// `K_σ` only.
    pub const GEOMETRIC: Parts = Parts {
        material: false,
        geometric: true,
    };
}

/// 3×3 stress matrix from Voigt (rr, θθ, zz, rθ, θz, rz).
pub(crate) fn stress_matrix(s: &[f64; 6]) -> [[f64; 3]; 3] {
    [[s[0], s[3], s[5]], [s[3], s[1], s[4]], [s[5], s[4], s[2]]]
}

/// Adds `w Σ_i h_iᵀ S h_i` (upper triangle) for gradient rows `h[dof]`
/// (3 rows i of 3 directions each, row-major).
pub(crate) fn add_geometric(k: &mut [f64], h: &[[f64; 9]], s: &[[f64; 3]; 3], w: f64) {
    let ndof = h.len();
    let sh: Vec<[f64; 9]> = h
        .iter()
        .map(|hv| {
            let mut o = [0.0; 9];
            for i in 0..3 {
                for k in 0..3 {
                    o[3 * i + k] =
                        s[k][0] * hv[3 * i] + s[k][1] * hv[3 * i + 1] + s[k][2] * hv[3 * i + 2];
                }
            }
            o
        })
        .collect();
    for a in 0..ndof {
        let sa = &sh[a];
        if sa.iter().all(|x| *x == 0.0) {
            continue;
        }
        for b in a..ndof {
            let hb = &h[b];
            let mut v = 0.0;
            for q in 0..9 {
                v += sa[q] * hb[q];
            }
            k[a * ndof + b] += w * v;
        }
    }
}

/// Tangent of a 2D element of order `p` for circumferential order `n` about
/// the state `state`, on the base coordinates `coords` (the undeformed
/// section for a linear pre-stress, the inflated one for a nonlinear one):
/// `K = 2π ∫ (Bₙᵀ c Bₙ + Gₙᵀ σ⁰ Gₙ) r dA` with the parts asked for. DOFs
/// node-major (U_r, V_θ, U_z), `u_θ = iV_θ`; real symmetric, row-major.
pub fn harmonic_tangent(
    p: usize,
    coords: &[[f64; 2]],
    state: &ElementState,
    n: f64,
    parts: Parts,
) -> Result<Vec<f64>, BadElement> {
    let m = coords.len();
    let ndof = 3 * m;
    let mut k = vec![0.0; ndof * ndof];
    let mut b = vec![[0.0; 6]; ndof];
    let mut h = vec![[0.0; 9]; ndof];
    let two_pi = 2.0 * std::f64::consts::PI;
    for (npts, points) in state.rules(p) {
        let (gx, gw) = gauss(npts);
        for (ix, &xi) in gx.iter().enumerate() {
            for (iy, &eta) in gx.iter().enumerate() {
                let pt = point_2d(p, coords, xi, eta).ok_or(BadElement)?;
                let w = gw[ix] * gw[iy] * pt.det * pt.r * two_pi;
                let ps = &points[ix * npts + iy];
                let ir = 1.0 / pt.r;
                for a in 0..m {
                    let (s, sr, sz) = (pt.n[a], pt.dr[a], pt.dz[a]);
                    b[3 * a] = [sr, s * ir, 0.0, n * s * ir, 0.0, sz];
                    b[3 * a + 1] = [0.0, -n * s * ir, 0.0, sr - s * ir, sz, 0.0];
                    b[3 * a + 2] = [0.0, 0.0, sz, 0.0, n * s * ir, sr];
                    // rows (r, θ, z) of H, the imaginary entries divided by i
                    h[3 * a] = [sr, n * s * ir, sz, 0.0, s * ir, 0.0, 0.0, 0.0, 0.0];
                    h[3 * a + 1] = [0.0, -s * ir, 0.0, sr, -n * s * ir, sz, 0.0, 0.0, 0.0];
                    h[3 * a + 2] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, sr, n * s * ir, sz];
                }
                if parts.material {
                    add_btdb(&mut k, &b, ps.lame_pa[0], ps.lame_pa[1], w);
                }
                if parts.geometric {
                    let mut sig = ps.stress_pa;
                    // axisymmetric state: σ_rθ = σ_θz = 0 (see the module docs)
                    sig[3] = 0.0;
                    sig[4] = 0.0;
                    add_geometric(&mut k, &h, &stress_matrix(&sig), w);
                }
            }
        }
    }
    symmetrise(&mut k, ndof);
    Ok(k)
}

/// Internal force `2π ∫ B₀ᵀ σ r dA` of a 2D element (order 0, DOFs
/// node-major (U_r, V_θ, U_z)) for the stress of `state` on `coords`: the
/// static equilibrium's left-hand side.
pub fn harmonic_internal_force(
    p: usize,
    coords: &[[f64; 2]],
    state: &ElementState,
) -> Result<Vec<f64>, BadElement> {
    let m = coords.len();
    let mut f = vec![0.0; 3 * m];
    let two_pi = 2.0 * std::f64::consts::PI;
    for (npts, points) in state.rules(p) {
        let (gx, gw) = gauss(npts);
        for (ix, &xi) in gx.iter().enumerate() {
            for (iy, &eta) in gx.iter().enumerate() {
                let pt = point_2d(p, coords, xi, eta).ok_or(BadElement)?;
                let w = gw[ix] * gw[iy] * pt.det * pt.r * two_pi;
                let s = &points[ix * npts + iy].stress_pa;
                let ir = 1.0 / pt.r;
                for a in 0..m {
                    // ε_rr = ∂u_r/∂r, ε_θθ = u_r/r, γ_rz = ∂u_r/∂z + ∂u_z/∂r, ε_zz = ∂u_z/∂z
                    f[3 * a] += w * (s[0] * pt.dr[a] + s[1] * pt.n[a] * ir + s[5] * pt.dz[a]);
                    f[3 * a + 1] += w * (s[3] * (pt.dr[a] - pt.n[a] * ir) + s[4] * pt.dz[a]);
                    f[3 * a + 2] += w * (s[2] * pt.dz[a] + s[5] * pt.dr[a]);
                }
            }
        }
    }
    Ok(f)
}

/// Tangent of a 3D sector element (the 2D element of order `p` swept over
/// an angle `h` with Lagrange order `pt` in θ, as
/// [`crate::fe::element::sector_element`]) about `state`, on the base
/// coordinates: `K = ∫ (Bᵀ c B + Gᵀ σ⁰ G) r dr dθ dz`. The state of 2D point
/// (ξ, η) holds at every θ-point (an extruded sector). Local node `b·m + a`,
/// DOFs node-major (u_r, u_θ, u_z); real symmetric, row-major.
pub fn sector_tangent(
    p: usize,
    pt: usize,
    coords: &[[f64; 2]],
    state: &ElementState,
    h: f64,
    parts: Parts,
) -> Result<Vec<f64>, BadElement> {
    let m = coords.len();
    let nn = m * (pt + 1);
    let ndof = 3 * nn;
    let mut k = vec![0.0; ndof * ndof];
    let mut b = vec![[0.0; 6]; ndof];
    let mut hv = vec![[0.0; 9]; ndof];
    let (tx, tw) = gauss(pt + 1);
    for (np2, points) in state.rules(p) {
        let (gx, gw) = gauss(np2);
        for (ix, &xi) in gx.iter().enumerate() {
            for (iy, &eta) in gx.iter().enumerate() {
                let p2 = point_2d(p, coords, xi, eta).ok_or(BadElement)?;
                let ir = 1.0 / p2.r;
                let ps = &points[ix * np2 + iy];
                let sig = stress_matrix(&ps.stress_pa);
                for (it, &zeta) in tx.iter().enumerate() {
                    let (lt, dlt) = lagrange_1d(pt, zeta);
                    let w = gw[ix] * gw[iy] * tw[it] * p2.det * p2.r * h / 2.0;
                    for bb in 0..=pt {
                        for a in 0..m {
                            let node = bb * m + a;
                            let s = p2.n[a] * lt[bb];
                            let sr = p2.dr[a] * lt[bb];
                            let sz = p2.dz[a] * lt[bb];
                            let st = p2.n[a] * dlt[bb] * 2.0 / h;
                            b[3 * node] = [sr, s * ir, 0.0, st * ir, 0.0, sz];
                            b[3 * node + 1] = [0.0, st * ir, 0.0, sr - s * ir, sz, 0.0];
                            b[3 * node + 2] = [0.0, 0.0, sz, 0.0, st * ir, sr];
                            hv[3 * node] = [sr, st * ir, sz, 0.0, s * ir, 0.0, 0.0, 0.0, 0.0];
                            hv[3 * node + 1] = [0.0, -s * ir, 0.0, sr, st * ir, sz, 0.0, 0.0, 0.0];
                            hv[3 * node + 2] = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, sr, st * ir, sz];
                        }
                    }
                    if parts.material {
                        add_btdb(&mut k, &b, ps.lame_pa[0], ps.lame_pa[1], w);
                    }
                    if parts.geometric {
                        add_geometric(&mut k, &hv, &sig, w);
                    }
                }
            }
        }
    }
    symmetrise(&mut k, ndof);
    Ok(k)
}

/// Number of Gauss points that integrate the edge integrands exactly
/// (degree 3p − 1 on an isoparametric edge of order p).
fn edge_points(p: usize) -> usize {
    3 * p / 2 + 1
}

/// Geometry of an edge at ξ: shape values, ∂/∂ξ, r, z, r_ξ, z_ξ.
fn edge_geometry(p: usize, coords: &[[f64; 2]], xi: f64) -> (Vec<f64>, Vec<f64>, [f64; 4]) {
    let (n, d) = lagrange_1d(p, xi);
    let mut g = [0.0; 4];
    for (i, c) in coords.iter().enumerate() {
        g[0] += n[i] * c[0];
        g[1] += n[i] * c[1];
        g[2] += d[i] * c[0];
        g[3] += d[i] * c[1];
    }
    (n, d, g)
}

/// Consistent nodal force of unit pressure on an edge of order `p` (nodes
/// `coords` in order, orientation `sign`), swept around the full
/// circumference: `f_a = 2π s ∫ N_a r (−z_ξ, r_ξ) dξ` — per edge node
/// `[f_r, f_z]`, N per Pa.
pub fn edge_pressure_load(p: usize, coords: &[[f64; 2]], sign: f64) -> Vec<[f64; 2]> {
    let (gx, gw) = gauss(edge_points(p));
    let mut f = vec![[0.0; 2]; coords.len()];
    let c = 2.0 * std::f64::consts::PI * sign;
    for (q, &xi) in gx.iter().enumerate() {
        let (n, _, g) = edge_geometry(p, coords, xi);
        let w = c * gw[q] * g[0];
        for (a, fa) in f.iter_mut().enumerate() {
            fa[0] -= w * n[a] * g[3];
            fa[1] += w * n[a] * g[2];
        }
    }
    f
}

/// Load stiffness `L_n = ∂f/∂u` of unit pressure on an edge for
/// circumferential order n (harmonic model; see the module docs), DOFs
/// node-major (U_r, V_θ, U_z) of the edge nodes, row-major, per Pa. Not
/// symmetric by itself: the assembled sum over a curve closed at clamped
/// nodes is.
pub fn harmonic_edge_load_stiffness(p: usize, coords: &[[f64; 2]], sign: f64, n: f64) -> Vec<f64> {
    let m = coords.len();
    let nd = 3 * m;
    let mut l = vec![0.0; nd * nd];
    let (gx, gw) = gauss(edge_points(p));
    let c = 2.0 * std::f64::consts::PI * sign;
    for (q, &xi) in gx.iter().enumerate() {
        let (nn, dn, g) = edge_geometry(p, coords, xi);
        let (r, rx, zx) = (g[0], g[2], g[3]);
        let w = c * gw[q];
        for a in 0..m {
            let wa = w * nn[a];
            for b in 0..m {
                let (nb, db) = (nn[b], dn[b]);
                let row = |i: usize| (3 * a + i) * nd + 3 * b;
                let (rr, rt, rz) = (row(0), row(1), row(2));
                // δf_r = −r U_z,ξ − z_ξ (U_r − nV)
                l[rr] += wa * (-zx * nb);
                l[rr + 1] += wa * (n * zx * nb);
                l[rr + 2] += wa * (-r * db);
                // δf_θ / i = z_ξ (n U_r − V) − n r_ξ U_z
                l[rt] += wa * (n * zx * nb);
                l[rt + 1] += wa * (-zx * nb);
                l[rt + 2] += wa * (-n * rx * nb);
                // δf_z = r U_r,ξ + r_ξ (U_r − nV)
                l[rz] += wa * (r * db + rx * nb);
                l[rz + 1] += wa * (-n * rx * nb);
            }
        }
    }
    l
}

/// Load stiffness of unit pressure on the surface swept by an edge over a
/// sector of angle `h` with Lagrange order `pt` in θ (see the module docs).
/// Local node `c·(p+1) + a` (edge node a, θ-node c), DOFs node-major
/// (u_r, u_θ, u_z), row-major, per Pa.
pub fn sector_edge_load_stiffness(
    p: usize,
    pt: usize,
    coords: &[[f64; 2]],
    sign: f64,
    h: f64,
) -> Vec<f64> {
    let me = coords.len();
    let nn = me * (pt + 1);
    let nd = 3 * nn;
    let mut l = vec![0.0; nd * nd];
    let (gx, gw) = gauss(edge_points(p));
    let (tx, tw) = gauss(pt + 1);
    for (q, &xi) in gx.iter().enumerate() {
        let (ne, de, g) = edge_geometry(p, coords, xi);
        let (r, rx, zx) = (g[0], g[2], g[3]);
        for (it, &zeta) in tx.iter().enumerate() {
            let (lt, dlt) = lagrange_1d(pt, zeta);
            let w = sign * gw[q] * tw[it] * h / 2.0;
            for ca in 0..=pt {
                for a in 0..me {
                    let wa = w * ne[a] * lt[ca];
                    let ia = ca * me + a;
                    for cb in 0..=pt {
                        for b in 0..me {
                            let ib = cb * me + b;
                            let nb = ne[b] * lt[cb];
                            let nbx = de[b] * lt[cb];
                            let nbt = ne[b] * dlt[cb] * 2.0 / h;
                            let row = |i: usize| (3 * ia + i) * nd + 3 * ib;
                            let (rr, rt, rz) = (row(0), row(1), row(2));
                            // δf_r = −r u_z,ξ − z_ξ (u_θ,θ + u_r)
                            l[rr] += wa * (-zx * nb);
                            l[rr + 1] += wa * (-zx * nbt);
                            l[rr + 2] += wa * (-r * nbx);
                            // δf_θ = z_ξ (u_r,θ − u_θ) − r_ξ u_z,θ
                            l[rt] += wa * (zx * nbt);
                            l[rt + 1] += wa * (-zx * nb);
                            l[rt + 2] += wa * (-rx * nbt);
                            // δf_z = r u_r,ξ + r_ξ (u_θ,θ + u_r)
                            l[rz] += wa * (r * nbx + rx * nb);
                            l[rz + 1] += wa * (rx * nbt);
                        }
                    }
                }
            }
        }
    }
    l
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::element::{harmonic_element, sector_element, Material};

    fn rubber() -> Material {
        Material {
            young_pa: 80e6,
            poisson: 0.49,
            density_kg_m3: 1100.0,
        }
    }

    fn quad() -> Vec<[f64; 2]> {
        // a curved 9-node element
        let mut c = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                let (u, v) = (i as f64 / 2.0, j as f64 / 2.0);
                c.push([
                    0.25 + 0.012 * u + 0.002 * v * v,
                    0.01 + 0.03 * v + 0.003 * u * u,
                ]);
            }
        }
        c
    }

    #[test]
    fn unstressed_tangent_is_the_element_stiffness() {
        let c = quad();
        let mat = rubber();
        let st = ElementState::unstressed(2, mat.lame());
        for n in [0.0, 1.0, 3.0] {
            let (k, _) = harmonic_element(2, &c, &mat, n).unwrap();
            let t = harmonic_tangent(2, &c, &st, n, Parts::ALL).unwrap();
            let scale = k.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            for (a, b) in k.iter().zip(&t) {
                assert!((a - b).abs() <= 1e-13 * scale);
            }
        }
        let (k, _) = sector_element(2, 2, &c, &mat, 0.1).unwrap();
        let t = sector_tangent(2, 2, &c, &st, 0.1, Parts::ALL).unwrap();
        let scale = k.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for (a, b) in k.iter().zip(&t) {
            assert!((a - b).abs() <= 1e-13 * scale);
        }
    }

    #[test]
    fn edge_load_of_a_cylinder_is_p_times_area() {
        // straight edge at r = 0.3 from z = 0 to 0.1: total radial force 2π r L p
        let c = [[0.3, 0.0], [0.3, 0.05], [0.3, 0.1]];
        let f = edge_pressure_load(2, &c, -1.0);
        let fr: f64 = f.iter().map(|x| x[0]).sum();
        let fz: f64 = f.iter().map(|x| x[1]).sum();
        let exact = 2.0 * std::f64::consts::PI * 0.3 * 0.1;
        assert!((fr / exact - 1.0).abs() < 1e-14 && fz.abs() < 1e-15);
    }

    #[test]
    fn edge_load_stiffness_is_the_derivative_of_the_load() {
        // n = 0, (r, z) components: L = ∂f/∂x by central differences
        let c0 = [[0.3, 0.0], [0.31, 0.05], [0.305, 0.1]];
        let l = harmonic_edge_load_stiffness(2, &c0, 1.0, 0.0);
        let eps = 1e-7;
        for b in 0..3 {
            for (jb, j) in [(0usize, 0usize), (2, 1)] {
                let mut cp = c0;
                let mut cm = c0;
                cp[b][j] += eps;
                cm[b][j] -= eps;
                let fp = edge_pressure_load(2, &cp, 1.0);
                let fm = edge_pressure_load(2, &cm, 1.0);
                for a in 0..3 {
                    for (ia, i) in [(0usize, 0usize), (2, 1)] {
                        let fd = (fp[a][i] - fm[a][i]) / (2.0 * eps);
                        let an = l[(3 * a + ia) * 9 + 3 * b + jb];
                        assert!((fd - an).abs() < 1e-6, "a{a} i{i} b{b} j{j}: {fd} vs {an}");
                    }
                }
            }
        }
    }
}
