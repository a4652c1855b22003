//! Element matrices: tensor-product Lagrange elements in cylindrical
//! coordinates (r, θ, z) with cylindrical displacement components
//! (u_r, u_θ, u_z).
//!
//! Strains (engineering shear, Voigt order rr, θθ, zz, rθ, θz, rz):
//!
//! ```text
//! ε_rr = ∂u_r/∂r            ε_θθ = (u_r + ∂u_θ/∂θ)/r      ε_zz = ∂u_z/∂z
//! γ_rθ = ∂u_θ/∂r − u_θ/r + (1/r)∂u_r/∂θ
//! γ_θz = ∂u_θ/∂z + (1/r)∂u_z/∂θ
//! γ_rz = ∂u_r/∂z + ∂u_z/∂r
//! ```
//!
//! * [`harmonic_element`]: the 2D (r, z) element of the semi-analytical
//!   model, `u = U(r,z) e^{inθ}` with the tangential amplitude written
//!   `u_θ = i V_θ`, which makes `K_n = 2π ∫ Bₙᵀ D Bₙ r dA` and
//!   `M_n = 2π ∫ ρ Nᵀ N r dA` real symmetric.
//! * [`sector_element`]: the 3D element of one sector, the 2D element swept
//!   over `θ ∈ [θ₀, θ₀ + h]` with Lagrange interpolation of order `p_θ` in θ,
//!   `K = ∫ Bᵀ D B r dr dθ dz`.
//!
//! Quadratic (9-node in 2D, 27-node in 3D) elements are used for the tyre,
//! with selective reduced integration of the volumetric (λ) term: they do not
//! lock at ν = 0.49 (see the locking test in `tests/fe_harmonic.rs`, which
//! compares them with fully integrated 9-node and bilinear elements on a
//! cantilever against the closed form).

use crate::fe::material::rotate_to_local;
pub use crate::fe::material::{Elastic, MaterialAxes, Orthotropic};

/// Isotropic linear-elastic material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Young's modulus E, Pa.
    pub young_pa: f64,
    /// Poisson's ratio ν.
    pub poisson: f64,
    /// Density ρ, kg/m³.
    pub density_kg_m3: f64,
}

impl Material {
    /// Lamé constants `(λ, G)`: `λ = Eν/((1+ν)(1−2ν))`, `G = E/(2(1+ν))`.
    pub fn lame(&self) -> (f64, f64) {
        let (e, nu) = (self.young_pa, self.poisson);
        (
            e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            e / (2.0 * (1.0 + nu)),
        )
    }
}

/// Gauss–Legendre points and weights on [−1, 1] (1 to 6 points).
pub fn gauss(n: usize) -> (Vec<f64>, Vec<f64>) {
    match n {
        1 => (vec![0.0], vec![2.0]),
        2 => {
            let a = 1.0 / 3f64.sqrt();
            (vec![-a, a], vec![1.0, 1.0])
        }
        3 => {
            let a = (0.6f64).sqrt();
            (vec![-a, 0.0, a], vec![5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])
        }
        4 => {
            let a = (3.0 / 7.0 - 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
            let b = (3.0 / 7.0 + 2.0 / 7.0 * (6.0f64 / 5.0).sqrt()).sqrt();
            let wa = (18.0 + 30f64.sqrt()) / 36.0;
            let wb = (18.0 - 30f64.sqrt()) / 36.0;
            (vec![-b, -a, a, b], vec![wb, wa, wa, wb])
        }
        5 => {
            let a = 1.0 / 3.0 * (5.0 - 2.0 * (10.0f64 / 7.0).sqrt()).sqrt();
            let b = 1.0 / 3.0 * (5.0 + 2.0 * (10.0f64 / 7.0).sqrt()).sqrt();
            let wa = (322.0 + 13.0 * 70f64.sqrt()) / 900.0;
            let wb = (322.0 - 13.0 * 70f64.sqrt()) / 900.0;
            (vec![-b, -a, 0.0, a, b], vec![wb, wa, 128.0 / 225.0, wa, wb])
        }
        _ => {
            let x = [
                0.238_619_186_083_196_9,
                0.661_209_386_466_264_5,
                0.932_469_514_203_152,
            ];
            let w = [
                0.467_913_934_572_691,
                0.360_761_573_048_138_6,
                0.171_324_492_379_170_3,
            ];
            (
                vec![-x[2], -x[1], -x[0], x[0], x[1], x[2]],
                vec![w[2], w[1], w[0], w[0], w[1], w[2]],
            )
        }
    }
}

/// 1D Lagrange shape functions of order `p` on equally spaced nodes in
/// [−1, 1] and their derivatives at `x`.
pub fn lagrange_1d(p: usize, x: f64) -> (Vec<f64>, Vec<f64>) {
    let nodes: Vec<f64> = (0..=p).map(|i| -1.0 + 2.0 * i as f64 / p as f64).collect();
    let mut n = vec![0.0; p + 1];
    let mut d = vec![0.0; p + 1];
    for i in 0..=p {
        let mut prod = 1.0;
        let mut dsum = 0.0;
        for j in 0..=p {
            if j == i {
                continue;
            }
            let den = nodes[i] - nodes[j];
            // derivative of the product by the product rule
            let mut term = 1.0 / den;
            for m in 0..=p {
                if m == i || m == j {
                    continue;
                }
                term *= (x - nodes[m]) / (nodes[i] - nodes[m]);
            }
            dsum += term;
            prod *= (x - nodes[j]) / den;
        }
        n[i] = prod;
        d[i] = dsum;
    }
    (n, d)
}

/// Shape functions of the 2D tensor element at (ξ, η): values, ∂/∂ξ, ∂/∂η.
/// Local node `j·(p+1) + i` sits at (ξ_i, η_j).
pub(crate) fn shape_2d(p: usize, xi: f64, eta: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (nx, dx) = lagrange_1d(p, xi);
    let (ny, dy) = lagrange_1d(p, eta);
    let m = (p + 1) * (p + 1);
    let (mut n, mut dxi, mut deta) = (vec![0.0; m], vec![0.0; m], vec![0.0; m]);
    for j in 0..=p {
        for i in 0..=p {
            let a = j * (p + 1) + i;
            n[a] = nx[i] * ny[j];
            dxi[a] = dx[i] * ny[j];
            deta[a] = nx[i] * dy[j];
        }
    }
    (n, dxi, deta)
}

/// Cross-section quantities at one quadrature point: shape values, ∂N/∂r,
/// ∂N/∂z, radius, `det J` of the (ξ, η) → (r, z) map and the unit tangent
/// `∂(r, z)/∂ξ / |∂(r, z)/∂ξ|` (the material axes' lateral direction with
/// [`MaterialAxes::AlongXi`]).
pub(crate) struct Point2d {
    pub(crate) n: Vec<f64>,
    pub(crate) dr: Vec<f64>,
    pub(crate) dz: Vec<f64>,
    pub(crate) r: f64,
    pub(crate) det: f64,
    pub(crate) tangent: [f64; 2],
}

pub(crate) fn point_2d(p: usize, coords: &[[f64; 2]], xi: f64, eta: f64) -> Option<Point2d> {
    let (n, dxi, deta) = shape_2d(p, xi, eta);
    let (mut r, mut j11, mut j12, mut j21, mut j22) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for (a, c) in coords.iter().enumerate() {
        r += n[a] * c[0];
        j11 += dxi[a] * c[0];
        j12 += dxi[a] * c[1];
        j21 += deta[a] * c[0];
        j22 += deta[a] * c[1];
    }
    let det = j11 * j22 - j12 * j21;
    if det.is_nan() || det <= 0.0 || r.is_nan() || r <= 0.0 {
        return None;
    }
    let m = n.len();
    let (mut dr, mut dz) = (vec![0.0; m], vec![0.0; m]);
    for a in 0..m {
        dr[a] = (j22 * dxi[a] - j12 * deta[a]) / det;
        dz[a] = (-j21 * dxi[a] + j11 * deta[a]) / det;
    }
    let tl = j11.hypot(j12);
    Some(Point2d {
        n,
        dr,
        dz,
        r,
        det,
        tangent: [j11 / tl, j12 / tl],
    })
}

/// Adds `w · Bᵀ D B` to the dense symmetric `k` (row-major, `ndof × ndof`),
/// for B given as rows of 6 strains × ndof.
pub(crate) fn add_btdb(k: &mut [f64], b: &[[f64; 6]], lam: f64, g: f64, w: f64) {
    // D·B column by column
    let db: Vec<[f64; 6]> = b
        .iter()
        .map(|c| {
            let tr = c[0] + c[1] + c[2];
            [
                lam * tr + 2.0 * g * c[0],
                lam * tr + 2.0 * g * c[1],
                lam * tr + 2.0 * g * c[2],
                g * c[3],
                g * c[4],
                g * c[5],
            ]
        })
        .collect();
    add_bt_db(k, b, &db, w);
}

/// Adds `w · Bᵀ (C B)` for `db` = C·B column by column (upper triangle).
fn add_bt_db(k: &mut [f64], b: &[[f64; 6]], db: &[[f64; 6]], w: f64) {
    let ndof = b.len();
    for i in 0..ndof {
        let bi = &b[i];
        for j in i..ndof {
            let dj = &db[j];
            let v = bi[0] * dj[0]
                + bi[1] * dj[1]
                + bi[2] * dj[2]
                + bi[3] * dj[3]
                + bi[4] * dj[4]
                + bi[5] * dj[5];
            k[i * ndof + j] += w * v;
        }
    }
}

/// Adds `w · Bᵀ C B` for a full 6×6 C (element strain order).
pub(crate) fn add_btcb(k: &mut [f64], b: &[[f64; 6]], c: &[[f64; 6]; 6], w: f64) {
    let db: Vec<[f64; 6]> = b
        .iter()
        .map(|col| {
            let mut o = [0.0; 6];
            for (oi, row) in o.iter_mut().zip(c) {
                *oi = row[0] * col[0]
                    + row[1] * col[1]
                    + row[2] * col[2]
                    + row[3] * col[3]
                    + row[4] * col[4]
                    + row[5] * col[5];
            }
            o
        })
        .collect();
    add_bt_db(k, b, &db, w);
}

pub(crate) fn symmetrise(k: &mut [f64], ndof: usize) {
    for i in 0..ndof {
        for j in 0..i {
            k[i * ndof + j] = k[j * ndof + i];
        }
    }
}

/// Error for an element whose map is inverted or touches the axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BadElement;

/// Stiffness and mass of a 2D element of order `p` for circumferential order
/// `n` (semi-analytical model). DOFs node-major `(U_r, V_θ, U_z)`, with
/// `u_θ = i V_θ e^{inθ}`; both matrices real symmetric, row-major.
/// `K = 2π ∫ Bₙᵀ D Bₙ r dA`, `M = 2π ∫ ρ Nᵀ N r dA` (Gauss (p+1)²).
pub fn harmonic_element(
    p: usize,
    coords: &[[f64; 2]],
    mat: &Material,
    n: f64,
) -> Result<(Vec<f64>, Vec<f64>), BadElement> {
    harmonic_element_with(p, coords, mat, n, Integration::SelectiveReduced)
}

/// How the volumetric (λ) part of the stiffness is integrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Integration {
    /// Everything with (p+1) Gauss points per direction.
    Full,
    /// Deviatoric (G) part with p+1 points, volumetric (λ) part with p
    /// points per direction (selective reduced integration: removes
    /// volumetric locking as ν → 1/2; the fully integrated G part keeps the
    /// element free of spurious zero-energy modes). For an orthotropic
    /// material the reduced part is `λ_v m mᵀ`
    /// ([`Orthotropic::volumetric_lambda_pa`]), the rest of C is fully
    /// integrated.
    SelectiveReduced,
}

/// The constitutive law of one element, ready for quadrature.
#[derive(Debug, Clone)]
enum Law {
    /// Lamé constants.
    Iso { lam: f64, g: f64 },
    /// Orthotropic: C in material axes, the reduced-integration λ_v, the axes.
    Aniso {
        c_mat: Box<[[f64; 6]; 6]>,
        lam_v: f64,
        axes: MaterialAxes,
    },
}

impl Law {
    fn new(mat: &Elastic, axes: MaterialAxes) -> Self {
        match mat {
            Elastic::Isotropic(m) => {
                let (lam, g) = m.lame();
                Law::Iso { lam, g }
            }
            Elastic::Orthotropic(o) => Law::Aniso {
                c_mat: Box::new(o.stiffness()),
                lam_v: o.volumetric_lambda_pa(),
                axes,
            },
        }
    }
}

/// One quadrature rule's share of the stiffness.
#[derive(Debug, Clone, Copy)]
enum Part {
    /// `λ m mᵀ + G diag(2, 2, 2, 1, 1, 1)` (either may be 0).
    Lame { lam: f64, g: f64 },
    /// The full orthotropic C (rotated per point) minus `sub · m mᵀ`.
    Rotated { sub: f64 },
}

/// (Gauss points per cross-section direction, stiffness part, with mass).
fn rules(p: usize, law: &Law, integration: Integration) -> Vec<(usize, Part, bool)> {
    match (law, integration) {
        (Law::Iso { lam, g }, Integration::Full) => {
            vec![(p + 1, Part::Lame { lam: *lam, g: *g }, true)]
        }
        (Law::Iso { lam, g }, Integration::SelectiveReduced) => vec![
            (p + 1, Part::Lame { lam: 0.0, g: *g }, true),
            (p.max(1), Part::Lame { lam: *lam, g: 0.0 }, false),
        ],
        (Law::Aniso { .. }, Integration::Full) => vec![(p + 1, Part::Rotated { sub: 0.0 }, true)],
        (Law::Aniso { lam_v, .. }, Integration::SelectiveReduced) => vec![
            (p + 1, Part::Rotated { sub: *lam_v }, true),
            (
                p.max(1),
                Part::Lame {
                    lam: *lam_v,
                    g: 0.0,
                },
                false,
            ),
        ],
    }
}

/// Adds `w Bᵀ D B` of `part` at a point whose ξ-tangent is `tangent`.
fn add_part(k: &mut [f64], b: &[[f64; 6]], law: &Law, part: Part, tangent: [f64; 2], w: f64) {
    match part {
        Part::Lame { lam, g } => add_btdb(k, b, lam, g, w),
        Part::Rotated { sub } => {
            let Law::Aniso { c_mat, axes, .. } = law else {
                unreachable!("rotated parts only for orthotropic laws")
            };
            let t = match axes {
                MaterialAxes::Cylindrical => [0.0, 1.0],
                MaterialAxes::AlongXi => tangent,
            };
            let mut c = rotate_to_local(c_mat, t);
            for row in c.iter_mut().take(3) {
                for v in row.iter_mut().take(3) {
                    *v -= sub;
                }
            }
            add_btcb(k, b, &c, w);
        }
    }
}

/// [`harmonic_element`] with a choice of [`Integration`].
pub fn harmonic_element_with(
    p: usize,
    coords: &[[f64; 2]],
    mat: &Material,
    n: f64,
    integration: Integration,
) -> Result<(Vec<f64>, Vec<f64>), BadElement> {
    harmonic_element_elastic(
        p,
        coords,
        &Elastic::Isotropic(*mat),
        MaterialAxes::Cylindrical,
        n,
        integration,
    )
}

/// [`harmonic_element_with`] for any [`Elastic`] material with its
/// [`MaterialAxes`]; the stiffness in material axes rotated to (r, θ, z) at
/// every quadrature point (docs/materials.md §5.2). The orthotropic axes
/// turn about e_θ only, so the normal strains and γ_rz do not couple to
/// γ_rθ, γ_θz and K_n stays real with `u_θ = i V_θ`.
pub fn harmonic_element_elastic(
    p: usize,
    coords: &[[f64; 2]],
    mat: &Elastic,
    axes: MaterialAxes,
    n: f64,
    integration: Integration,
) -> Result<(Vec<f64>, Vec<f64>), BadElement> {
    let m = coords.len();
    let ndof = 3 * m;
    let law = Law::new(mat, axes);
    let density = mat.density_kg_m3();
    let mut k = vec![0.0; ndof * ndof];
    let mut ms = vec![0.0; ndof * ndof];
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut b = vec![[0.0; 6]; ndof];
    for (npts, part, with_mass) in rules(p, &law, integration) {
        let (gx, gw) = gauss(npts);
        for (ix, &xi) in gx.iter().enumerate() {
            for (iy, &eta) in gx.iter().enumerate() {
                let pt = point_2d(p, coords, xi, eta).ok_or(BadElement)?;
                let w = gw[ix] * gw[iy] * pt.det * pt.r * two_pi;
                let ir = 1.0 / pt.r;
                for a in 0..m {
                    let (s, sr, sz) = (pt.n[a], pt.dr[a], pt.dz[a]);
                    b[3 * a] = [sr, s * ir, 0.0, n * s * ir, 0.0, sz];
                    b[3 * a + 1] = [0.0, -n * s * ir, 0.0, sr - s * ir, sz, 0.0];
                    b[3 * a + 2] = [0.0, 0.0, sz, 0.0, n * s * ir, sr];
                }
                add_part(&mut k, &b, &law, part, pt.tangent, w);
                if with_mass {
                    let wm = w * density;
                    for a in 0..m {
                        for c in 0..m {
                            let v = wm * pt.n[a] * pt.n[c];
                            for d in 0..3 {
                                ms[(3 * a + d) * ndof + 3 * c + d] += v;
                            }
                        }
                    }
                }
            }
        }
    }
    symmetrise(&mut k, ndof);
    Ok((k, ms))
}

/// Stiffness and mass of a 3D sector element: the 2D element of order `p`
/// swept over `θ ∈ [θ₀, θ₀ + h]` (only `h` matters) with Lagrange order `pt`
/// in θ. Local node `b·m + a` = cross-section node `a`, θ-node `b`
/// (b = 0 at θ₀, b = pt at θ₀ + h). DOFs node-major (u_r, u_θ, u_z);
/// `K = ∫ Bᵀ D B r dr dθ dz`, `M = ∫ ρ Nᵀ N r dr dθ dz`; Gauss (p+1)²(pt+1)
/// except the volumetric part of K (p²·(pt+1) points, selective reduced in
/// the cross-section).
pub fn sector_element(
    p: usize,
    pt: usize,
    coords: &[[f64; 2]],
    mat: &Material,
    h: f64,
) -> Result<(Vec<f64>, Vec<f64>), BadElement> {
    sector_element_elastic(
        p,
        pt,
        coords,
        &Elastic::Isotropic(*mat),
        MaterialAxes::Cylindrical,
        h,
    )
}

/// [`sector_element`] for any [`Elastic`] material with its [`MaterialAxes`].
pub fn sector_element_elastic(
    p: usize,
    pt: usize,
    coords: &[[f64; 2]],
    mat: &Elastic,
    axes: MaterialAxes,
    h: f64,
) -> Result<(Vec<f64>, Vec<f64>), BadElement> {
    let m = coords.len();
    let nn = m * (pt + 1);
    let ndof = 3 * nn;
    let law = Law::new(mat, axes);
    let density = mat.density_kg_m3();
    let mut k = vec![0.0; ndof * ndof];
    let mut ms = vec![0.0; ndof * ndof];
    let mut b = vec![[0.0; 6]; ndof];
    let mut sv = vec![0.0; nn];
    // deviatoric part and mass: full Gauss; volumetric part: one point fewer
    // per cross-section direction (selective reduced integration exactly as
    // in the 2D element, so that the sector tends to the harmonic model as
    // h → 0), full in θ
    for (np2, part, with_mass) in rules(p, &law, Integration::SelectiveReduced) {
        let npt = pt + 1;
        let (gx, gw) = gauss(np2);
        let (tx, tw) = gauss(npt);
        for (ix, &xi) in gx.iter().enumerate() {
            for (iy, &eta) in gx.iter().enumerate() {
                let p2 = point_2d(p, coords, xi, eta).ok_or(BadElement)?;
                let ir = 1.0 / p2.r;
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
                            sv[node] = s;
                            b[3 * node] = [sr, s * ir, 0.0, st * ir, 0.0, sz];
                            b[3 * node + 1] = [0.0, st * ir, 0.0, sr - s * ir, sz, 0.0];
                            b[3 * node + 2] = [0.0, 0.0, sz, 0.0, st * ir, sr];
                        }
                    }
                    add_part(&mut k, &b, &law, part, p2.tangent, w);
                    if with_mass {
                        let wm = w * density;
                        for a in 0..nn {
                            for c in 0..nn {
                                let v = wm * sv[a] * sv[c];
                                for d in 0..3 {
                                    ms[(3 * a + d) * ndof + 3 * c + d] += v;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    symmetrise(&mut k, ndof);
    Ok((k, ms))
}

/// Stiffness and mass of a general 27-node hexahedron in cylindrical
/// coordinates: nodal coordinates (r, θ, z), local node `k·9 + j·3 + i` at
/// (ξ_i, η_j, ζ_k), isoparametric map of (r, θ, z), cylindrical displacement
/// components, `K = ∫ Bᵀ D B r dr dθ dz`. Gauss 3×3×3; under selective
/// reduced integration the volumetric part takes 2 points in the two local
/// directions that run across the circumference and 3 along the one that
/// runs most nearly along θ — for a hexahedron swept in θ exactly the rule of
/// [`sector_element`], which it then reproduces (to rounding). `axes` must
/// not be [`MaterialAxes::AlongXi`] (a 3D element has no section path); it is
/// treated as cylindrical.
pub fn hex27_element(
    coords: &[[f64; 3]],
    mat: &Elastic,
    axes: MaterialAxes,
) -> Result<(Vec<f64>, Vec<f64>), BadElement> {
    debug_assert_eq!(coords.len(), 27);
    let axes = match axes {
        MaterialAxes::AlongXi => MaterialAxes::Cylindrical,
        a => a,
    };
    let law = Law::new(mat, axes);
    let density = mat.density_kg_m3();
    let nn = 27;
    let ndof = 3 * nn;
    // the local direction that runs along θ (largest r·∂θ share at the centre)
    let centre = hex_point(coords, [0.0; 3]).ok_or(BadElement)?;
    let mut theta_dir = 0;
    let mut best = -1.0;
    for d in 0..3 {
        let col = centre.jac[d];
        let len = (col[0] * col[0] + (centre.r * col[1]).powi(2) + col[2] * col[2]).sqrt();
        let share = (centre.r * col[1]).abs() / len.max(f64::MIN_POSITIVE);
        if share > best {
            best = share;
            theta_dir = d;
        }
    }
    let mut k = vec![0.0; ndof * ndof];
    let mut ms = vec![0.0; ndof * ndof];
    let mut b = vec![[0.0; 6]; ndof];
    for (np2, part, with_mass) in rules(2, &law, Integration::SelectiveReduced) {
        let npts = |d: usize| if d == theta_dir { 3 } else { np2 };
        let (g0, w0) = gauss(npts(0));
        let (g1, w1) = gauss(npts(1));
        let (g2, w2) = gauss(npts(2));
        for (i2, &x2) in g2.iter().enumerate() {
            for (i1, &x1) in g1.iter().enumerate() {
                for (i0, &x0) in g0.iter().enumerate() {
                    let pt = hex_point(coords, [x0, x1, x2]).ok_or(BadElement)?;
                    let w = w0[i0] * w1[i1] * w2[i2] * pt.det * pt.r;
                    let ir = 1.0 / pt.r;
                    for a in 0..nn {
                        let (s, sr, st, sz) = (pt.n[a], pt.d[a][0], pt.d[a][1], pt.d[a][2]);
                        b[3 * a] = [sr, s * ir, 0.0, st * ir, 0.0, sz];
                        b[3 * a + 1] = [0.0, st * ir, 0.0, sr - s * ir, sz, 0.0];
                        b[3 * a + 2] = [0.0, 0.0, sz, 0.0, st * ir, sr];
                    }
                    add_part(&mut k, &b, &law, part, [0.0, 1.0], w);
                    if with_mass {
                        let wm = w * density;
                        for a in 0..nn {
                            for c in 0..nn {
                                let v = wm * pt.n[a] * pt.n[c];
                                for d in 0..3 {
                                    ms[(3 * a + d) * ndof + 3 * c + d] += v;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    symmetrise(&mut k, ndof);
    Ok((k, ms))
}

/// A quadrature point of the 27-node hexahedron: shape values, their
/// (∂/∂r, ∂/∂θ, ∂/∂z), r, `det J` and the Jacobian columns
/// `jac[d] = ∂(r, θ, z)/∂ξ_d`.
pub(crate) struct HexPoint {
    pub(crate) n: Vec<f64>,
    pub(crate) d: Vec<[f64; 3]>,
    pub(crate) r: f64,
    pub(crate) det: f64,
    pub(crate) jac: [[f64; 3]; 3],
}

/// Shape functions of the 27-node hexahedron at `x` and their derivatives
/// with respect to (ξ, η, ζ).
pub(crate) fn hex_shape(x: [f64; 3]) -> (Vec<f64>, Vec<[f64; 3]>) {
    let l: Vec<(Vec<f64>, Vec<f64>)> = x.iter().map(|&v| lagrange_1d(2, v)).collect();
    let mut n = vec![0.0; 27];
    let mut d = vec![[0.0; 3]; 27];
    for kk in 0..3 {
        for j in 0..3 {
            for i in 0..3 {
                let a = kk * 9 + j * 3 + i;
                n[a] = l[0].0[i] * l[1].0[j] * l[2].0[kk];
                d[a] = [
                    l[0].1[i] * l[1].0[j] * l[2].0[kk],
                    l[0].0[i] * l[1].1[j] * l[2].0[kk],
                    l[0].0[i] * l[1].0[j] * l[2].1[kk],
                ];
            }
        }
    }
    (n, d)
}

pub(crate) fn hex_point(coords: &[[f64; 3]], x: [f64; 3]) -> Option<HexPoint> {
    let (n, dl) = hex_shape(x);
    let mut jac = [[0.0; 3]; 3];
    let mut r = 0.0;
    for (a, c) in coords.iter().enumerate() {
        r += n[a] * c[0];
        for d in 0..3 {
            for q in 0..3 {
                jac[d][q] += dl[a][d] * c[q];
            }
        }
    }
    // J[d][q] = ∂x_q/∂ξ_d; inverse by cofactors
    let j = jac;
    let det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
    if det.is_nan() || det <= 0.0 || r.is_nan() || r <= 0.0 {
        return None;
    }
    let inv = [
        [
            (j[1][1] * j[2][2] - j[1][2] * j[2][1]) / det,
            (j[0][2] * j[2][1] - j[0][1] * j[2][2]) / det,
            (j[0][1] * j[1][2] - j[0][2] * j[1][1]) / det,
        ],
        [
            (j[1][2] * j[2][0] - j[1][0] * j[2][2]) / det,
            (j[0][0] * j[2][2] - j[0][2] * j[2][0]) / det,
            (j[0][2] * j[1][0] - j[0][0] * j[1][2]) / det,
        ],
        [
            (j[1][0] * j[2][1] - j[1][1] * j[2][0]) / det,
            (j[0][1] * j[2][0] - j[0][0] * j[2][1]) / det,
            (j[0][0] * j[1][1] - j[0][1] * j[1][0]) / det,
        ],
    ];
    // ∂N/∂x_q = Σ_d (J⁻¹)[q][d] ∂N/∂ξ_d
    let d: Vec<[f64; 3]> = dl
        .iter()
        .map(|g| {
            let mut o = [0.0; 3];
            for (q, oq) in o.iter_mut().enumerate() {
                *oq = inv[q][0] * g[0] + inv[q][1] * g[1] + inv[q][2] * g[2];
            }
            o
        })
        .collect();
    Some(HexPoint { n, d, r, det, jac })
}

/// Area and `∫ r dA` of a 2D element (for mass checks).
pub fn element_area(p: usize, coords: &[[f64; 2]]) -> Result<(f64, f64), BadElement> {
    let (gx, gw) = gauss(p + 1);
    let (mut a, mut ra) = (0.0, 0.0);
    for (ix, &xi) in gx.iter().enumerate() {
        for (iy, &eta) in gx.iter().enumerate() {
            let pt = point_2d(p, coords, xi, eta).ok_or(BadElement)?;
            a += gw[ix] * gw[iy] * pt.det;
            ra += gw[ix] * gw[iy] * pt.det * pt.r;
        }
    }
    Ok((a, ra))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_partition_of_unity_and_derivatives() {
        for p in 1..=3 {
            for &x in &[-0.7, 0.1, 0.9] {
                let (n, d) = lagrange_1d(p, x);
                assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
                assert!(d.iter().sum::<f64>().abs() < 1e-13);
                let eps = 1e-6;
                let (np, _) = lagrange_1d(p, x + eps);
                let (nm, _) = lagrange_1d(p, x - eps);
                for i in 0..=p {
                    assert!(((np[i] - nm[i]) / (2.0 * eps) - d[i]).abs() < 1e-7);
                }
            }
        }
    }

    #[test]
    fn gauss_integrates_polynomials() {
        for n in 1..=6 {
            let (x, w) = gauss(n);
            for deg in 0..(2 * n) {
                let s: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!((s - exact).abs() < 1e-13, "n={n} deg={deg}");
            }
        }
    }
}
