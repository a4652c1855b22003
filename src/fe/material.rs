//! Linear-elastic materials of the FE regions: isotropic ([`Material`]) or
//! orthotropic ([`Orthotropic`]), and the material axes at a quadrature
//! point (docs/materials.md §5.2).
//!
//! Orthotropic material axes: x circumferential (θ), y lateral, the third
//! through the thickness. Compliance in material axes, Voigt order
//! (xx, yy, zz, yz, xz, xy) with engineering shear strains, `ε = S σ`:
//!
//! ```text
//! S = [ 1/Ex     −νyx/Ey  −νzx/Ez  0      0      0
//!       −νxy/Ex   1/Ey    −νzy/Ez  0      0      0
//!       −νxz/Ex  −νyz/Ey   1/Ez    0      0      0
//!       0         0        0       1/Gyz  0      0
//!       0         0        0       0      1/Gxz  0
//!       0         0        0       0      0      1/Gxy ],   νji/Ej = νij/Ei,
//! ```
//!
//! `C = S⁻¹`, rotated to the element's strain frame (r, θ, z) at each
//! quadrature point: `C'_ijkl = Q_ai Q_bj Q_ck Q_dl C_abcd` with `Q_ai` the
//! components of material axis a in (e_r, e_θ, e_z). With engineering shear
//! strains the Voigt entries are the tensor components, `C_IJ = C_ijkl`.
//!
//! Which way "through the thickness" points ([`MaterialAxes`]): on the
//! parametric section the lateral axis y follows the section's path (the
//! meridian) and the third axis is its normal — radial under the tread,
//! nearly axial on the sidewalls, turning with the shoulder; on imported Gmsh
//! meshes (whose mid-surface is not known) y is the axial direction and the
//! third axis the radius everywhere.

use crate::error::{Error, Result};
use crate::fe::element::Material;

/// Orthotropic linear-elastic material (material axes: x circumferential,
/// y lateral, z through the thickness).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orthotropic {
    /// Circumferential modulus Ex, Pa.
    pub ex_pa: f64,
    /// Lateral modulus Ey, Pa.
    pub ey_pa: f64,
    /// Through-thickness modulus Ez, Pa.
    pub ez_pa: f64,
    /// Poisson ratio νxy (lateral contraction under circumferential stress).
    pub nu_xy: f64,
    /// Poisson ratio νxz.
    pub nu_xz: f64,
    /// Poisson ratio νyz.
    pub nu_yz: f64,
    /// In-plane shear modulus Gxy, Pa.
    pub g_xy_pa: f64,
    /// Transverse shear modulus Gxz, Pa.
    pub g_xz_pa: f64,
    /// Transverse shear modulus Gyz, Pa.
    pub g_yz_pa: f64,
    /// Density ρ, kg/m³.
    pub density_kg_m3: f64,
}

impl Orthotropic {
    /// The compliance S in material axes (module docs), Voigt order
    /// (xx, yy, zz, yz, xz, xy), engineering shear.
    pub fn compliance(&self) -> [[f64; 6]; 6] {
        let (ex, ey, ez) = (self.ex_pa, self.ey_pa, self.ez_pa);
        let mut s = [[0.0; 6]; 6];
        s[0][0] = 1.0 / ex;
        s[1][1] = 1.0 / ey;
        s[2][2] = 1.0 / ez;
        s[0][1] = -self.nu_xy / ex;
        s[1][0] = s[0][1];
        s[0][2] = -self.nu_xz / ex;
        s[2][0] = s[0][2];
        s[1][2] = -self.nu_yz / ey;
        s[2][1] = s[1][2];
        s[3][3] = 1.0 / self.g_yz_pa;
        s[4][4] = 1.0 / self.g_xz_pa;
        s[5][5] = 1.0 / self.g_xy_pa;
        s
    }

    /// `Δ = 1 − νxy νyx − νyz νzy − νxz νzx − 2 νyx νzy νxz` (positive for an
    /// admissible material; `det S = Δ / (Ex Ey Ez Gyz Gxz Gxy)`).
    pub fn delta(&self) -> f64 {
        let nyx = self.nu_xy * self.ey_pa / self.ex_pa;
        let nzy = self.nu_yz * self.ez_pa / self.ey_pa;
        let nzx = self.nu_xz * self.ez_pa / self.ex_pa;
        1.0 - self.nu_xy * nyx - self.nu_yz * nzy - self.nu_xz * nzx - 2.0 * nyx * nzy * self.nu_xz
    }

    /// Refuse a material whose moduli are not positive and finite or whose
    /// compliance is not positive definite (negative strain energy for some
    /// stress); the message names `region` and the values.
    pub fn validate(&self, region: &str) -> Result<()> {
        let named = [
            ("ex_pa", self.ex_pa),
            ("ey_pa", self.ey_pa),
            ("ez_pa", self.ez_pa),
            ("g_xy_pa", self.g_xy_pa),
            ("g_xz_pa", self.g_xz_pa),
            ("g_yz_pa", self.g_yz_pa),
            ("density_kg_m3", self.density_kg_m3),
        ];
        for (k, v) in named {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::parameter(
                    format!("fe.materials.{region}.{k}"),
                    format!("must be a finite number > 0, got {v}"),
                ));
            }
        }
        for (k, v) in [
            ("nu_xy", self.nu_xy),
            ("nu_xz", self.nu_xz),
            ("nu_yz", self.nu_yz),
        ] {
            if !v.is_finite() {
                return Err(Error::parameter(
                    format!("fe.materials.{region}.{k}"),
                    format!("must be a finite number, got {v}"),
                ));
            }
        }
        let s = nalgebra::Matrix6::from_fn(|i, j| self.compliance()[i][j]);
        // scale to O(1) so that Cholesky's pivots compare moduli of very
        // different size fairly (D S D, D = diag(√Ei, √Gij), is PD iff S is)
        let d: Vec<f64> = (0..6).map(|i| s[(i, i)].sqrt().recip()).collect();
        let scaled = nalgebra::Matrix6::from_fn(|i, j| d[i] * s[(i, j)] * d[j]);
        if scaled.cholesky().is_none() {
            return Err(Error::parameter(
                format!("fe.materials.{region}"),
                format!(
                    "the orthotropic compliance is not positive definite (Ex = {} Pa, Ey = {} Pa, Ez = {} Pa, νxy = {}, νxz = {}, νyz = {}; Δ = 1 − νxy νyx − νyz νzy − νxz νzx − 2 νyx νzy νxz = {:.4}): every |νij| must be below √(Ei/Ej) and Δ > 0 (docs/materials.md §5.2)",
                    self.ex_pa, self.ey_pa, self.ez_pa, self.nu_xy, self.nu_xz, self.nu_yz, self.delta()
                ),
            ));
        }
        Ok(())
    }

    /// The stiffness `C = S⁻¹` in material axes (Voigt order of
    /// [`Orthotropic::compliance`]). Call [`Orthotropic::validate`] first.
    pub fn stiffness(&self) -> [[f64; 6]; 6] {
        let s = nalgebra::Matrix6::from_fn(|i, j| self.compliance()[i][j]);
        let c = s
            .try_inverse()
            .unwrap_or_else(|| nalgebra::Matrix6::from_element(f64::NAN));
        let mut out = [[0.0; 6]; 6];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                // exactly symmetric
                *v = 0.5 * (c[(i, j)] + c[(j, i)]);
            }
        }
        out
    }

    /// Reuss bulk modulus `K_R = 1 / Σ_{i,j≤3} S_ij` (hydrostatic stress over
    /// volume strain), Pa.
    pub fn reuss_bulk_pa(&self) -> f64 {
        let s = self.compliance();
        let mut t = 0.0;
        for row in s.iter().take(3) {
            for v in row.iter().take(3) {
                t += v;
            }
        }
        1.0 / t
    }

    /// The volumetric part `λ_v m mᵀ` (m = (1, 1, 1, 0, 0, 0)) integrated
    /// with the reduced rule under selective reduced integration:
    /// `λ_v = max(0, K_R − 2 G_min / 3)`, G_min the smallest shear modulus.
    /// For isotropic constants this is Lamé's λ = K − 2G/3; since λ_v < K_R,
    /// the fully integrated remainder `C − λ_v m mᵀ` stays positive definite
    /// (no spurious zero-energy modes).
    pub fn volumetric_lambda_pa(&self) -> f64 {
        let gmin = self.g_xy_pa.min(self.g_xz_pa).min(self.g_yz_pa);
        (self.reuss_bulk_pa() - 2.0 * gmin / 3.0).max(0.0)
    }

    /// The same constants as an isotropic material (E, ν, G = E/(2(1+ν)) in
    /// every direction), for checks.
    pub fn from_isotropic(m: &Material) -> Self {
        let g = m.young_pa / (2.0 * (1.0 + m.poisson));
        Orthotropic {
            ex_pa: m.young_pa,
            ey_pa: m.young_pa,
            ez_pa: m.young_pa,
            nu_xy: m.poisson,
            nu_xz: m.poisson,
            nu_yz: m.poisson,
            g_xy_pa: g,
            g_xz_pa: g,
            g_yz_pa: g,
            density_kg_m3: m.density_kg_m3,
        }
    }
}

/// The material of one FE region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Elastic {
    /// Isotropic (E, ν, ρ).
    Isotropic(Material),
    /// Orthotropic in the region's material axes.
    Orthotropic(Orthotropic),
}

impl From<Material> for Elastic {
    fn from(m: Material) -> Self {
        Elastic::Isotropic(m)
    }
}

impl Elastic {
    /// Density ρ, kg/m³.
    pub fn density_kg_m3(&self) -> f64 {
        match self {
            Elastic::Isotropic(m) => m.density_kg_m3,
            Elastic::Orthotropic(o) => o.density_kg_m3,
        }
    }

    /// The isotropic constants, if isotropic.
    pub fn isotropic(&self) -> Option<&Material> {
        match self {
            Elastic::Isotropic(m) => Some(m),
            Elastic::Orthotropic(_) => None,
        }
    }

    /// Short description for provenance lines.
    pub fn describe(&self) -> String {
        match self {
            Elastic::Isotropic(m) => format!(
                "E {} Pa, ν {}, ρ {} kg/m³",
                m.young_pa, m.poisson, m.density_kg_m3
            ),
            Elastic::Orthotropic(o) => format!(
                "Ex {} Ey {} Ez {} Pa, νxy {} νxz {} νyz {}, Gxy {} Gxz {} Gyz {} Pa, ρ {} kg/m³",
                o.ex_pa,
                o.ey_pa,
                o.ez_pa,
                o.nu_xy,
                o.nu_xz,
                o.nu_yz,
                o.g_xy_pa,
                o.g_xz_pa,
                o.g_yz_pa,
                o.density_kg_m3
            ),
        }
    }
}

/// Where the orthotropic material axes point (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MaterialAxes {
    /// y axial, third radial everywhere (imported meshes, simple shapes).
    #[default]
    Cylindrical,
    /// y along the element's local ξ direction in the (r, z) plane (the
    /// parametric section's path), third its normal; evaluated at every
    /// quadrature point from the Jacobian.
    AlongXi,
}

/// Material Voigt index of the tensor pair (a, b), axes 0 = x, 1 = y, 2 = third.
const MAT_VOIGT: [[usize; 3]; 3] = [[0, 5, 4], [5, 1, 3], [4, 3, 2]];
/// Element Voigt index (rr, θθ, zz, rθ, θz, rz) of the pair (i, j),
/// 0 = r, 1 = θ, 2 = z.
const LOC_VOIGT: [[usize; 3]; 3] = [[0, 3, 5], [3, 1, 4], [5, 4, 2]];

/// The stiffness `c_mat` (material axes, Voigt order of
/// [`Orthotropic::compliance`]) in the element's strain order (rr, θθ, zz,
/// rθ, θz, rz), for the lateral material axis along the unit vector
/// `(t_r, t_z)` of the (r, z) plane (third axis `(t_z, −t_r)`, x = e_θ).
pub fn rotate_to_local(c_mat: &[[f64; 6]; 6], t: [f64; 2]) -> [[f64; 6]; 6] {
    // q[a][i]: component i (r, θ, z) of material axis a
    let q = [[0.0, 1.0, 0.0], [t[0], 0.0, t[1]], [t[1], 0.0, -t[0]]];
    let mut out = [[0.0; 6]; 6];
    let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (1, 2), (0, 2)];
    for &(i, j) in &pairs {
        for &(k, l) in &pairs {
            let mut v = 0.0;
            for a in 0..3 {
                if q[a][i] == 0.0 {
                    continue;
                }
                for b in 0..3 {
                    if q[b][j] == 0.0 {
                        continue;
                    }
                    let qab = q[a][i] * q[b][j];
                    for c in 0..3 {
                        if q[c][k] == 0.0 {
                            continue;
                        }
                        for d in 0..3 {
                            if q[d][l] == 0.0 {
                                continue;
                            }
                            v += qab * q[c][k] * q[d][l] * c_mat[MAT_VOIGT[a][b]][MAT_VOIGT[c][d]];
                        }
                    }
                }
            }
            out[LOC_VOIGT[i][j]][LOC_VOIGT[k][l]] = v;
        }
    }
    out
}
