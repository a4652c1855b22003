//! The 3D mesh of one sector of the periodic and full models (docs/fe.md §5,
//! docs/materials.md §5.2): the cross-section swept over the sector angle
//! `h = 2π/N` (one or more elements in θ), a swept mesh with some elements
//! removed (a tread pattern, [`crate::fe::pattern`]), or an imported Gmsh
//! mesh of 27-node hexahedra ([`crate::fe::gmsh_sector`]).
//!
//! Nodes carry cylindrical coordinates (r, θ, z) with `0 ≤ θ ≤ h`; the
//! displacement is in cylindrical components, so every sector has the same
//! matrices and the Bloch condition is a pure phase. A node on the right face
//! (θ = h) is its left-face partner's image one sector on
//! ([`SectorMesh::partner`]): it has no DOFs of its own, the sector's
//! elements reach the next cell's DOFs through it. When an element at the
//! right face has been removed but its neighbour across the face (at the
//! next sector's left face) has not, the interface node still exists: a
//! face node is kept when an element on either side uses it.

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use crate::fe::element::{element_area, gauss, hex_point, lagrange_1d};
use crate::fe::excitation::{check_radius, edge_quadrature, Patch};
use crate::fe::material::{Elastic, MaterialAxes};
use crate::fe::mesh::Mesh2d;

/// How an element's matrices are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Cross-section element `parent` swept over `1/theta_elements` of the
    /// sector with Lagrange order `theta_order` in θ
    /// ([`crate::fe::element::sector_element_elastic`]); local node
    /// `b·m + a` = section node `a` of the parent, θ-node `b`.
    Swept {
        /// Index of the section element.
        parent: usize,
    },
    /// General 27-node hexahedron ([`crate::fe::element::hex27_element`]),
    /// local node `k·9 + j·3 + i`.
    Hex27,
}

/// How the excitation patch is integrated over a load face.
#[derive(Debug, Clone, PartialEq)]
pub enum FaceKind {
    /// A section edge (the (r, z) of its `p + 1` nodes) swept over the
    /// fraction `[f0, f1]` of the sector: exact in θ, as in the harmonic
    /// model. Face node `b·(p+1) + i` = edge node i, θ-node b.
    Swept {
        /// (r, z) of the edge's nodes.
        edge: Vec<[f64; 2]>,
        /// Start and end of the face as fractions of the sector angle.
        fractions: (f64, f64),
    },
    /// A general 9-node quadrilateral (tensor order, u fastest), integrated
    /// with adaptive composite Gauss quadrature over the patch's disc.
    General,
}

/// A face of the tread surface where the excitation patch may sit.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadFace {
    /// Sector-mesh nodes of the face (order of [`FaceKind`]).
    pub nodes: Vec<usize>,
    /// Integration.
    pub kind: FaceKind,
}

/// One sector's 3D mesh.
#[derive(Debug, Clone)]
pub struct SectorMesh {
    /// Number of sectors N (sector angle `2π/N`).
    pub sectors: usize,
    /// Node coordinates (r, θ, z) in m, rad, m; `0 ≤ θ ≤ 2π/N`.
    pub nodes: Vec<[f64; 3]>,
    /// Nodes fixed in all three directions (the bead seat).
    pub clamped: Vec<bool>,
    /// For a node on the right face: its left-face partner.
    pub partner: Vec<Option<usize>>,
    /// Element connectivity (order of each element's [`Shape`]).
    pub elements: Vec<Vec<usize>>,
    /// How each element's matrices are computed.
    pub shape: Vec<Shape>,
    /// Material index of each element.
    pub element_material: Vec<usize>,
    /// Materials.
    pub materials: Vec<Elastic>,
    /// Orthotropic material axes.
    pub material_axes: MaterialAxes,
    /// The cross-section of a swept mesh.
    pub section: Option<Mesh2d>,
    /// Elements per sector in θ (swept meshes).
    pub theta_elements: usize,
    /// Lagrange order in θ (swept meshes; 2 for hexahedra).
    pub theta_order: usize,
    /// Tread-surface faces (the excitation patch and receivers).
    pub load_faces: Vec<LoadFace>,
}

impl SectorMesh {
    /// Sector angle `h = 2π/N`, rad.
    pub fn sector_angle_rad(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.sectors as f64
    }

    /// The cross-section swept over one sector of `2π/sectors` with
    /// `theta_elements` elements of Lagrange order `theta_order` in θ.
    pub fn sweep(
        section: &Mesh2d,
        sectors: usize,
        theta_elements: usize,
        theta_order: usize,
    ) -> Result<Self> {
        Self::sweep_keeping(section, sectors, theta_elements, theta_order, &|_, _| true)
    }

    /// [`SectorMesh::sweep`] keeping only the elements `(e, j)` (section
    /// element e, θ-element j) for which `keep` is true; nodes no kept
    /// element uses are dropped (interface nodes: see the module docs).
    pub fn sweep_keeping(
        section: &Mesh2d,
        sectors: usize,
        theta_elements: usize,
        theta_order: usize,
        keep: &dyn Fn(usize, usize) -> bool,
    ) -> Result<Self> {
        section.validate()?;
        if sectors < 2 {
            return Err(Error::parameter("sectors", "need at least 2 sectors"));
        }
        if !(1..=3).contains(&theta_order) {
            return Err(Error::parameter("theta_order", "must be 1, 2 or 3"));
        }
        if theta_elements == 0 {
            return Err(Error::parameter(
                "theta_elements",
                "need at least one element per sector in θ",
            ));
        }
        let (ns, pt) = (theta_elements, theta_order);
        let n2 = section.node_count();
        let layers = ns * pt + 1;
        let h = 2.0 * std::f64::consts::PI / sectors as f64;
        let kept: Vec<(usize, usize)> = (0..ns)
            .flat_map(|j| (0..section.elements.len()).map(move |e| (e, j)))
            .filter(|&(e, j)| keep(e, j))
            .collect();
        if kept.is_empty() {
            return Err(Error::fe_mesh(
                "FE sector mesh: the pattern removed every element",
            ));
        }
        let candidate = |l: usize, node: usize| l * n2 + node;
        let mut used = vec![false; layers * n2];
        for &(e, j) in &kept {
            for b in 0..=pt {
                for &node in &section.elements[e] {
                    used[candidate(j * pt + b, node)] = true;
                }
            }
        }
        // the interface: left and right faces are one surface of the ring
        for node in 0..n2 {
            let (l, r) = (candidate(0, node), candidate(layers - 1, node));
            let u = used[l] || used[r];
            used[l] = u;
            used[r] = u;
        }
        let mut new_id = vec![usize::MAX; layers * n2];
        let mut sm = SectorMesh {
            sectors,
            nodes: Vec::new(),
            clamped: Vec::new(),
            partner: Vec::new(),
            elements: Vec::new(),
            shape: Vec::new(),
            element_material: Vec::new(),
            materials: section.materials.clone(),
            material_axes: section.material_axes,
            section: Some(section.clone()),
            theta_elements: ns,
            theta_order: pt,
            load_faces: Vec::new(),
        };
        for l in 0..layers {
            let theta = h * l as f64 / (layers - 1) as f64;
            for node in 0..n2 {
                let c = candidate(l, node);
                if !used[c] {
                    continue;
                }
                new_id[c] = sm.nodes.len();
                let x = section.nodes[node];
                sm.nodes.push([x[0], theta, x[1]]);
                sm.clamped.push(section.clamped[node]);
                sm.partner.push(if l == layers - 1 {
                    Some(new_id[candidate(0, node)])
                } else {
                    None
                });
            }
        }
        // elements in (θ-element, section element) order
        let mut is_kept = vec![false; ns * section.elements.len()];
        for &(e, j) in &kept {
            is_kept[j * section.elements.len() + e] = true;
        }
        for j in 0..ns {
            for (e, conn) in section.elements.iter().enumerate() {
                if !is_kept[j * section.elements.len() + e] {
                    continue;
                }
                let mut c = Vec::with_capacity(conn.len() * (pt + 1));
                for b in 0..=pt {
                    for &node in conn {
                        c.push(new_id[candidate(j * pt + b, node)]);
                    }
                }
                sm.elements.push(c);
                sm.shape.push(Shape::Swept { parent: e });
                sm.element_material.push(section.element_material[e]);
            }
        }
        // load faces: each tread edge of the section × each θ-element whose
        // owning element is kept (edge order, then θ)
        let p = section.order;
        for edge in &section.load_edges {
            let owner = section
                .elements
                .iter()
                .position(|conn| edge.iter().all(|n| conn.contains(n)));
            let Some(owner) = owner else {
                return Err(Error::fe_mesh("FE mesh: a load edge belongs to no element"));
            };
            let xs: Vec<[f64; 2]> = edge.iter().map(|&n| section.nodes[n]).collect();
            for j in 0..ns {
                if !is_kept[j * section.elements.len() + owner] {
                    continue;
                }
                let mut nodes = Vec::with_capacity((p + 1) * (pt + 1));
                for b in 0..=pt {
                    for &node in edge {
                        nodes.push(new_id[candidate(j * pt + b, node)]);
                    }
                }
                sm.load_faces.push(LoadFace {
                    nodes,
                    kind: FaceKind::Swept {
                        edge: xs.clone(),
                        fractions: (j as f64 / ns as f64, (j + 1) as f64 / ns as f64),
                    },
                });
            }
        }
        Ok(sm)
    }

    /// Check the connectivity, materials and the right-face partners; for
    /// hexahedra also that each maps with a positive Jacobian.
    pub fn validate(&self) -> Result<()> {
        if self.elements.is_empty() {
            return Err(Error::fe_mesh("FE sector mesh has no elements"));
        }
        let nn = self.nodes.len();
        if self.clamped.len() != nn || self.partner.len() != nn {
            return Err(Error::fe_mesh(
                "FE sector mesh: node tables of different lengths",
            ));
        }
        for (i, p) in self.partner.iter().enumerate() {
            if let Some(l) = p {
                if *l >= nn || self.partner[*l].is_some() {
                    return Err(Error::fe_mesh(format!(
                        "FE sector mesh: node {i}'s left-face partner {l} is not a left-face node"
                    )));
                }
            }
        }
        for (e, conn) in self.elements.iter().enumerate() {
            if conn.iter().any(|&n| n >= nn) {
                return Err(Error::fe_mesh(format!(
                    "FE sector mesh element {e}: node number out of range"
                )));
            }
            if self.element_material[e] >= self.materials.len() {
                return Err(Error::fe_mesh(format!(
                    "FE sector mesh element {e}: material index out of range"
                )));
            }
            match self.shape[e] {
                Shape::Swept { parent } => {
                    let s = self.section.as_ref().ok_or_else(|| {
                        Error::fe_mesh(format!(
                            "FE sector mesh element {e}: swept, but the mesh has no section"
                        ))
                    })?;
                    let m = s.elements.get(parent).map(|c| c.len()).unwrap_or(0);
                    if m == 0 || conn.len() != m * (self.theta_order + 1) {
                        return Err(Error::fe_mesh(format!(
                            "FE sector mesh element {e}: bad swept connectivity"
                        )));
                    }
                }
                Shape::Hex27 => {
                    if conn.len() != 27 {
                        return Err(Error::fe_mesh(format!(
                            "FE sector mesh element {e}: a 27-node hexahedron needs 27 nodes"
                        )));
                    }
                    let xs: Vec<[f64; 3]> = conn.iter().map(|&n| self.nodes[n]).collect();
                    let (g, _) = gauss(3);
                    for &a in &g {
                        for &b in &g {
                            for &c in &g {
                                if hex_point(&xs, [a, b, c]).is_none() {
                                    return Err(Error::fe_mesh(format!(
                                        "FE sector mesh element {e}: inverted or degenerate hexahedron (or r ≤ 0)"
                                    )));
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// DOFs per cell of the periodic model: 3 per node off the right face and
    /// not clamped.
    pub fn cell_dof_count(&self) -> usize {
        3 * (0..self.nodes.len())
            .filter(|&i| !self.clamped[i] && self.partner[i].is_none())
            .count()
    }

    /// Mass of the whole ring, N × the sector's `∫ ρ dV`, kg.
    pub fn ring_mass_kg(&self) -> f64 {
        let h = self.sector_angle_rad();
        let mut m = 0.0;
        for (e, conn) in self.elements.iter().enumerate() {
            let rho = self.materials[self.element_material[e]].density_kg_m3();
            match self.shape[e] {
                Shape::Swept { parent } => {
                    if let Some(s) = &self.section {
                        if let Ok((_, ra)) = element_area(s.order, &s.element_coords(parent)) {
                            m += rho * ra * h / self.theta_elements as f64;
                        }
                    }
                }
                Shape::Hex27 => {
                    let xs: Vec<[f64; 3]> = conn.iter().map(|&n| self.nodes[n]).collect();
                    let (g, w) = gauss(3);
                    for (i, &a) in g.iter().enumerate() {
                        for (j, &b) in g.iter().enumerate() {
                            for (k, &c) in g.iter().enumerate() {
                                if let Some(pt) = hex_point(&xs, [a, b, c]) {
                                    m += rho * w[i] * w[j] * w[k] * pt.det * pt.r;
                                }
                            }
                        }
                    }
                }
            }
        }
        m * self.sectors as f64
    }

    /// Radial nodal loads of a patch (1 N over its disc) on the ring of N
    /// sectors: key `(cell, node)` with `node` a node of this mesh that is
    /// not on the right face (a right-face node's load goes to its partner in
    /// the next cell). Swept faces are integrated exactly in θ, general ones
    /// by adaptive quadrature. A patch that does not lie wholly on the
    /// surface (off the tread, or partly over a groove of the pattern) is an
    /// error saying how much of the 1 N it carries.
    pub fn patch_loads(&self, patch: &Patch) -> Result<BTreeMap<(usize, usize), f64>> {
        check_radius(patch)?;
        let h = self.sector_angle_rad();
        let per_face: Vec<Vec<(Vec<f64>, f64, f64)>> = self
            .load_faces
            .iter()
            .map(|f| match &f.kind {
                FaceKind::Swept { edge, .. } => edge_quadrature(edge, edge.len() - 1, patch),
                FaceKind::General => Vec::new(),
            })
            .collect();
        let mut max_half = per_face.iter().flatten().map(|p| p.1).fold(0.0, f64::max);
        for f in &self.load_faces {
            if f.kind == FaceKind::General {
                let rmin = f
                    .nodes
                    .iter()
                    .map(|&n| self.nodes[n][0])
                    .fold(f64::INFINITY, f64::min);
                max_half = max_half.max(patch.radius_m / rmin);
            }
        }
        if max_half >= std::f64::consts::PI / 2.0 {
            return Err(Error::parameter(
                "patch_radius_m",
                "patch spans more than half the circumference",
            ));
        }
        let s0 = ((patch.theta_rad - max_half) / h).floor() as i64;
        let s1 = ((patch.theta_rad + max_half) / h).floor() as i64;
        let nn = self.sectors as i64;
        let mut out: BTreeMap<(usize, usize), f64> = BTreeMap::new();
        let key = |s: i64, node: usize| -> (usize, usize) {
            match self.partner[node] {
                Some(l) => ((s + 1).rem_euclid(nn) as usize, l),
                None => (s.rem_euclid(nn) as usize, node),
            }
        };
        for s in s0..=s1 {
            for (f, face) in self.load_faces.iter().enumerate() {
                match &face.kind {
                    FaceKind::Swept { edge, fractions } => {
                        let p = edge.len() - 1;
                        let pt = face.nodes.len() / (p + 1) - 1;
                        let (tx, tw) = gauss(pt + 1);
                        let a0 = (s as f64 + fractions.0) * h;
                        let a1 = (s as f64 + fractions.1) * h;
                        let hs = (fractions.1 - fractions.0) * h;
                        for (n, half, weight) in &per_face[f] {
                            let lo = (patch.theta_rad - half).max(a0);
                            let hi = (patch.theta_rad + half).min(a1);
                            if hi <= lo {
                                continue;
                            }
                            // ∫ L_b(θ) dθ over [lo, hi]
                            let mut lint = vec![0.0; pt + 1];
                            for (q, &g) in tx.iter().enumerate() {
                                let th = 0.5 * (lo + hi) + 0.5 * (hi - lo) * g;
                                let zeta = 2.0 * (th - a0) / hs - 1.0;
                                let (l, _) = lagrange_1d(pt, zeta);
                                for b in 0..=pt {
                                    lint[b] += l[b] * tw[q] * 0.5 * (hi - lo);
                                }
                            }
                            for (b, &lb) in lint.iter().enumerate() {
                                for (i, ni) in n.iter().enumerate() {
                                    let node = face.nodes[b * (p + 1) + i];
                                    *out.entry(key(s, node)).or_insert(0.0) += weight * lb * ni;
                                }
                            }
                        }
                    }
                    FaceKind::General => {
                        let xs: Vec<[f64; 3]> = face.nodes.iter().map(|&n| self.nodes[n]).collect();
                        let f9 = general_face_loads(&xs, patch, s as f64 * h);
                        for (i, v) in f9.iter().enumerate() {
                            if *v != 0.0 {
                                *out.entry(key(s, face.nodes[i])).or_insert(0.0) += v;
                            }
                        }
                    }
                }
            }
        }
        let total: f64 = out.values().sum();
        if (total - 1.0).abs() > 0.02 {
            return Err(Error::parameter(
                "patch",
                format!(
                    "the patch at θ = {} rad, z = {} m, radius {} m does not lie on the tread surface of the sector mesh (it carries {:.3} N of 1 N; off the tread, or over a groove of the pattern?)",
                    patch.theta_rad, patch.z_m, patch.radius_m, total
                ),
            ));
        }
        Ok(out)
    }
}

/// The patch's radial loads `∫ N_i p dS` on a general 9-node face (nodes
/// (r, θ_local, z), the sector starting at `theta0`): composite Gauss
/// quadrature, cells subdivided (up to 8 levels) where the disc's edge
/// crosses them.
fn general_face_loads(xs: &[[f64; 3]], patch: &Patch, theta0: f64) -> [f64; 9] {
    let mut out = [0.0; 9];
    let q = FaceQuadrature {
        xs,
        patch,
        theta0,
        pressure: 1.0 / (std::f64::consts::PI * patch.radius_m * patch.radius_m),
    };
    q.cell([-1.0, 1.0, -1.0, 1.0], 0, &mut out);
    out
}

/// A general face and the patch (see [`general_face_loads`]).
struct FaceQuadrature<'a> {
    xs: &'a [[f64; 3]],
    patch: &'a Patch,
    theta0: f64,
    pressure: f64,
}

/// Position, ∂x/∂u, ∂x/∂v (all (r, θ, z)) and shape values at a face point.
struct FacePoint {
    x: [f64; 3],
    xu: [f64; 3],
    xv: [f64; 3],
    n: [f64; 9],
}

impl FaceQuadrature<'_> {
    fn at(&self, u: f64, v: f64) -> FacePoint {
        let (nu, du) = lagrange_1d(2, u);
        let (nv, dv) = lagrange_1d(2, v);
        let mut p = FacePoint {
            x: [0.0; 3],
            xu: [0.0; 3],
            xv: [0.0; 3],
            n: [0.0; 9],
        };
        for j in 0..3 {
            for i in 0..3 {
                let k = j * 3 + i;
                p.n[k] = nu[i] * nv[j];
                for c in 0..3 {
                    p.x[c] += p.n[k] * self.xs[k][c];
                    p.xu[c] += du[i] * nv[j] * self.xs[k][c];
                    p.xv[c] += nu[i] * dv[j] * self.xs[k][c];
                }
            }
        }
        p
    }

    /// Distance from the patch centre in its plane (arc length, axial).
    fn dist(&self, x: [f64; 3]) -> f64 {
        let s = x[0] * (x[1] + self.theta0 - self.patch.theta_rad);
        (s * s + (x[2] - self.patch.z_m).powi(2)).sqrt()
    }

    /// Add the cell `[u0, u1] × [v0, v1]`'s share to `out`.
    fn cell(&self, b: [f64; 4], depth: usize, out: &mut [f64; 9]) {
        let [u0, u1, v0, v1] = b;
        let a = self.patch.radius_m;
        // sample the cell: nearest and farthest distance, and its size
        let mut dmin = f64::INFINITY;
        let mut dmax: f64 = 0.0;
        for &u in &[u0, 0.5 * (u0 + u1), u1] {
            for &v in &[v0, 0.5 * (v0 + v1), v1] {
                let d = self.dist(self.at(u, v).x);
                dmin = dmin.min(d);
                dmax = dmax.max(d);
            }
        }
        let (c0, c1) = (self.at(u0, v0).x, self.at(u1, v1).x);
        let size = (c0[0] * (c1[1] - c0[1])).hypot(c1[2] - c0[2]) + (c1[0] - c0[0]).abs();
        if dmin > a + size {
            return; // wholly outside
        }
        let inside = dmax < a - size;
        if !inside && depth < 8 {
            let (um, vm) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
            for (a0, a1) in [(u0, um), (um, u1)] {
                for (b0, b1) in [(v0, vm), (vm, v1)] {
                    self.cell([a0, a1, b0, b1], depth + 1, out);
                }
            }
            return;
        }
        let (g, w) = gauss(4);
        for (i, &gu) in g.iter().enumerate() {
            for (j, &gv) in g.iter().enumerate() {
                let u = 0.5 * (u0 + u1) + 0.5 * (u1 - u0) * gu;
                let v = 0.5 * (v0 + v1) + 0.5 * (v1 - v0) * gv;
                let p = self.at(u, v);
                if !inside && self.dist(p.x) > a {
                    continue;
                }
                // tangents in the local orthonormal frame (e_r, e_θ, e_z)
                let tu = [p.xu[0], p.x[0] * p.xu[1], p.xu[2]];
                let tv = [p.xv[0], p.x[0] * p.xv[1], p.xv[2]];
                let cr = [
                    tu[1] * tv[2] - tu[2] * tv[1],
                    tu[2] * tv[0] - tu[0] * tv[2],
                    tu[0] * tv[1] - tu[1] * tv[0],
                ];
                let ds = (cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]).sqrt()
                    * w[i]
                    * w[j]
                    * 0.25
                    * (u1 - u0)
                    * (v1 - v0);
                for (o, n) in out.iter_mut().zip(&p.n) {
                    *o += self.pressure * ds * n;
                }
            }
        }
    }
}
