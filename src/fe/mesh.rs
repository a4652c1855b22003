//! The 2D cross-section mesh in the (r, z) plane and its generators.
//!
//! Elements are tensor-product Lagrange quadrilaterals of order `p`
//! (p = 2: 9 nodes); local node `j·(p+1) + i` sits at (ξ_i, η_j). Nodes
//! carry (r, z) in metres. The same mesh drives all three solvers: it is the
//! cross-section of the harmonic model and is swept in θ for the sector of the
//! periodic and full models.

use std::collections::HashMap;

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use crate::fe::element::{element_area, Material};
use crate::fe::material::{Elastic, MaterialAxes};

/// A cross-section mesh.
#[derive(Debug, Clone)]
pub struct Mesh2d {
    /// Element order p (1: 4-node, 2: 9-node quadrilaterals).
    pub order: usize,
    /// Node coordinates (r, z), m.
    pub nodes: Vec<[f64; 2]>,
    /// Element connectivity, (p+1)² nodes each in tensor order.
    pub elements: Vec<Vec<usize>>,
    /// Material index of each element.
    pub element_material: Vec<usize>,
    /// Materials (isotropic or orthotropic).
    pub materials: Vec<Elastic>,
    /// Where the orthotropic materials' axes point (docs/materials.md §5.2).
    pub material_axes: MaterialAxes,
    /// Nodes fixed in all three directions (the bead seat).
    pub clamped: Vec<bool>,
    /// Boundary edges where a load patch may sit (the tread surface), each
    /// the `p+1` nodes along the edge in order.
    pub load_edges: Vec<Vec<usize>>,
    /// Boundary edges loaded by the inflation pressure (the carcass's inner
    /// surface, facing the cavity), each the `p+1` nodes along the edge in
    /// order; empty when the section has none (docs/prestress.md §5.1).
    pub pressure_edges: Vec<Vec<usize>>,
}

impl Mesh2d {
    fn empty(order: usize, materials: Vec<Elastic>) -> Self {
        Mesh2d {
            order,
            nodes: Vec::new(),
            elements: Vec::new(),
            element_material: Vec::new(),
            materials,
            material_axes: MaterialAxes::Cylindrical,
            clamped: Vec::new(),
            load_edges: Vec::new(),
            pressure_edges: Vec::new(),
        }
    }

    /// Coordinates of element `e`'s nodes.
    pub fn element_coords(&self, e: usize) -> Vec<[f64; 2]> {
        self.elements[e].iter().map(|&n| self.nodes[n]).collect()
    }

    /// Number of nodes.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Check every element maps with a positive Jacobian at its quadrature
    /// points and lies at r > 0; names the first bad element.
    pub fn validate(&self) -> Result<()> {
        if self.elements.is_empty() {
            return Err(Error::fe_mesh("FE mesh has no elements"));
        }
        let m = (self.order + 1) * (self.order + 1);
        for (e, conn) in self.elements.iter().enumerate() {
            if conn.len() != m || conn.iter().any(|&n| n >= self.nodes.len()) {
                return Err(Error::fe_mesh(format!(
                    "FE mesh element {e}: expected {m} valid node numbers"
                )));
            }
            if element_area(self.order, &self.element_coords(e)).is_err() {
                return Err(Error::fe_mesh(format!(
                    "FE mesh element {e}: inverted or degenerate element (or r ≤ 0)"
                )));
            }
            if self.element_material[e] >= self.materials.len() {
                return Err(Error::fe_mesh(format!(
                    "FE mesh element {e}: material index out of range"
                )));
            }
        }
        Ok(())
    }

    /// Cross-section area (m²) and mass of the full ring `2π ∫ ρ r dA` (kg).
    pub fn area_and_ring_mass(&self) -> (f64, f64) {
        let (mut a, mut m) = (0.0, 0.0);
        for e in 0..self.elements.len() {
            if let Ok((ae, ra)) = element_area(self.order, &self.element_coords(e)) {
                a += ae;
                m += 2.0
                    * std::f64::consts::PI
                    * ra
                    * self.materials[self.element_material[e]].density_kg_m3();
            }
        }
        (a, m)
    }

    /// Add a structured block: `point(u, v)` for u, v ∈ [0, 1] gives (r, z);
    /// `nu × nv` elements. Nodes at the same position (to 1e-9 of the block
    /// size) are merged with existing ones. Elements are oriented so that the
    /// Jacobian is positive. Returns the node grid (`(nu·p+1) × (nv·p+1)`, u fastest).
    fn add_block(
        &mut self,
        nu: usize,
        nv: usize,
        material: usize,
        merge: &mut HashMap<(i64, i64), usize>,
        tol: f64,
        point: &dyn Fn(f64, f64) -> [f64; 2],
    ) -> Vec<usize> {
        let p = self.order;
        let (gu, gv) = (nu * p + 1, nv * p + 1);
        let mut grid = Vec::with_capacity(gu * gv);
        for j in 0..gv {
            for i in 0..gu {
                let x = point(i as f64 / (gu - 1) as f64, j as f64 / (gv - 1) as f64);
                let key = ((x[0] / tol).round() as i64, (x[1] / tol).round() as i64);
                let id = *merge.entry(key).or_insert_with(|| {
                    self.nodes.push(x);
                    self.clamped.push(false);
                    self.nodes.len() - 1
                });
                grid.push(id);
            }
        }
        for ej in 0..nv {
            for ei in 0..nu {
                let mut conn = Vec::with_capacity((p + 1) * (p + 1));
                for b in 0..=p {
                    for a in 0..=p {
                        conn.push(grid[(ej * p + b) * gu + ei * p + a]);
                    }
                }
                let coords: Vec<[f64; 2]> = conn.iter().map(|&n| self.nodes[n]).collect();
                if element_area(p, &coords).is_err() {
                    // mirror the ξ order
                    let mut flipped = conn.clone();
                    for b in 0..=p {
                        for a in 0..=p {
                            flipped[b * (p + 1) + a] = conn[b * (p + 1) + (p - a)];
                        }
                    }
                    conn = flipped;
                }
                self.elements.push(conn);
                self.element_material.push(material);
            }
        }
        grid
    }

    /// A rectangle `r0 ≤ r ≤ r1`, `z0 ≤ z ≤ z1` with `nr × nz` elements.
    /// Load edges: the outer face r = r1; pressure edges: the inner face r = r0.
    #[allow(clippy::too_many_arguments)]
    pub fn rectangle(
        order: usize,
        r0: f64,
        r1: f64,
        z0: f64,
        z1: f64,
        nr: usize,
        nz: usize,
        material: Material,
    ) -> Self {
        let mut m = Mesh2d::empty(order, vec![material.into()]);
        let mut merge = HashMap::new();
        let tol = 1e-9 * (r1 - r0).abs().max((z1 - z0).abs());
        let grid = m.add_block(nr, nz, 0, &mut merge, tol, &|u, v| {
            [r0 + u * (r1 - r0), z0 + v * (z1 - z0)]
        });
        let gu = nr * order + 1;
        for ej in 0..nz {
            let edge: Vec<usize> = (0..=order)
                .map(|b| grid[(ej * order + b) * gu + gu - 1])
                .collect();
            m.load_edges.push(edge);
            let inner: Vec<usize> = (0..=order).map(|b| grid[(ej * order + b) * gu]).collect();
            m.pressure_edges.push(inner);
        }
        m
    }

    /// A solid circular cross-section (centre (rc, zc), radius a) meshed as
    /// an O-grid: a central square and four curved blocks, `nd` elements
    /// along each square side and `nd` radially in each curved block
    /// (5 nd² elements). Edges of the curved blocks are exact-arc node
    /// positions (isoparametric). No clamps, no load edges (free ring).
    pub fn disc(order: usize, rc: f64, zc: f64, a: f64, nd: usize, material: Material) -> Self {
        let mut m = Mesh2d::empty(order, vec![material.into()]);
        let mut merge = HashMap::new();
        let tol = 1e-9 * a;
        let s = 0.45 * a; // half side of the inner square
        m.add_block(nd, nd, 0, &mut merge, tol, &|u, v| {
            [rc + s * (2.0 * u - 1.0), zc + s * (2.0 * v - 1.0)]
        });
        // four curved blocks: u along the square side, v from square to circle
        for q in 0..4 {
            let ang0 = std::f64::consts::FRAC_PI_4 * (2 * q - 1) as f64;
            let rot = std::f64::consts::FRAC_PI_2 * q as f64;
            m.add_block(nd, nd, 0, &mut merge, tol, &move |u, v| {
                // side of the square (in the local frame of block q: x = s, y from −s to s)
                let y = s * (2.0 * u - 1.0);
                let (sx, sy) = (s, y);
                let th = ang0 + std::f64::consts::FRAC_PI_2 * u;
                let (cx, cy) = (a * (th - rot).cos(), a * (th - rot).sin());
                let (lx, ly) = (sx + v * (cx - sx), sy + v * (cy - sy));
                let (c, sn) = (rot.cos(), rot.sin());
                [rc + c * lx - sn * ly, zc + sn * lx + c * ly]
            });
        }
        m
    }
}

/// Circumferential grooves of the grooved tread (paper Figure 4b): reduced
/// tread thickness over `[centre − width/2, centre + width/2]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grooves {
    /// Axial positions of the groove centres, m (z = 0 is the tread centre).
    pub centres_m: Vec<f64>,
    /// Groove width, m.
    pub width_m: f64,
    /// Groove depth (thickness removed from the outer surface), m.
    pub depth_m: f64,
}

/// A named region of the parametric section, each with its material from
/// `[fe.materials.<name>]` (docs/materials.md §5.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Region {
    /// The tread rubber: the tread band above the belt, with its grooves
    /// (the whole tread band when there is no belt).
    Tread,
    /// The belt: a layer of `belt_thickness_m` under the tread rubber,
    /// `belt_width_m` wide.
    Belt,
    /// The carcass: sidewalls, the ply under the belt (`carcass_thickness_m`)
    /// and the belt layer beyond the belt's width.
    Sidewall,
    /// The bead core: a block of `bead_height_m` at each bead, clamped on its
    /// rim seat.
    Bead,
}

impl Region {
    /// Every region, in material-index order.
    pub const ALL: [Region; 4] = [Region::Tread, Region::Belt, Region::Sidewall, Region::Bead];

    /// The name used in `[fe.materials.<name>]`.
    pub fn name(self) -> &'static str {
        match self {
            Region::Tread => "tread",
            Region::Belt => "belt",
            Region::Sidewall => "sidewall",
            Region::Bead => "bead",
        }
    }

    /// The region of a (lower-case) name.
    pub fn from_name(name: &str) -> Option<Region> {
        Region::ALL.into_iter().find(|r| r.name() == name)
    }
}

/// A parametric section mesh with what the tread pattern needs.
#[derive(Debug, Clone)]
pub struct LayeredSection {
    /// The mesh.
    pub mesh: Mesh2d,
    /// Region of each element.
    pub region: Vec<Region>,
    /// Per element: in the top `pattern_depth_m` of the tread (the elements a
    /// lateral groove removes).
    pub pattern_layer: Vec<bool>,
}

/// Parametric cross-section of the paper's tyre (Table 1 dimensions; the
/// thicknesses, bulge and density are this project's choice, documented in
/// `measurements/165-70R13.toml`).
///
/// The section is a strip swept along a path: left bead (clamped) → left
/// sidewall → shoulder → tread band → shoulder → right sidewall → right bead
/// (clamped). The sidewall's outer face runs from (r_rim, ±z_bead) to
/// (R_o − h_t, ±b/2) with an outward bulge `bulge·sin(πs)`; the tread band is
/// `R_o − h_t ≤ r ≤ R_o` across `|z| ≤ b/2` (`R_o = r_rim + H`), less the
/// grooves `R_o − depth < r` over each groove when `grooved`.
///
/// Regions ([`Region`]): through the strip's thickness the layers are, from
/// the inside, the carcass ply (`carcass_thickness_m`), the belt
/// (`belt_thickness_m`) and the tread rubber (`thickness_elements`
/// elements), plus the top rows of the grooves and of the tread pattern; the
/// sidewalls carry the same layers, all carcass; the first element of each
/// sidewall is the bead core when `bead_height_m > 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct TyreSection {
    /// Rim (bead seat) radius, m (paper: 0.1651).
    pub rim_radius_m: f64,
    /// Tread width b, m (paper: 0.165).
    pub tread_width_m: f64,
    /// Sidewall height H, m (paper: 0.1155); outer radius = rim radius + H.
    pub sidewall_height_m: f64,
    /// Tread band thickness h_t, m.
    pub tread_thickness_m: f64,
    /// Sidewall thickness t_s, m.
    pub sidewall_thickness_m: f64,
    /// Half distance between the outer faces of the two beads, m (rim width / 2).
    pub bead_half_width_m: f64,
    /// Outward bulge of the sidewall at mid-height, m.
    pub sidewall_bulge_m: f64,
    /// Material of every region without its own (homogeneous tyre, paper Table 1).
    pub material: Material,
    /// Materials of named regions (paper Table 4); the others get `material`.
    pub region_materials: BTreeMap<Region, Elastic>,
    /// Belt thickness, m (0: no belt layer).
    pub belt_thickness_m: f64,
    /// Axial width of the belt, m (None: tread width − 3 × sidewall
    /// thickness, the flat crown inside the shoulder elements); its edges are
    /// element edges.
    pub belt_width_m: Option<f64>,
    /// Thickness of the carcass ply under the belt, m (0: none).
    pub carcass_thickness_m: f64,
    /// Height of the bead core block at each bead, m (0: none).
    pub bead_height_m: f64,
    /// Element order (2 recommended).
    pub order: usize,
    /// Largest element length across the tread, m.
    pub tread_element_m: f64,
    /// Elements along each sidewall.
    pub sidewall_elements: usize,
    /// Elements through the thickness (through the tread rubber when there
    /// is a belt or carcass layer, which get one each).
    pub thickness_elements: usize,
    /// Groove layout. When given, the tread is meshed as a base strip of
    /// thickness `h_t − depth` plus a top layer of rib elements, so the smooth
    /// and grooved meshes differ only by the removed groove elements.
    pub grooves: Option<Grooves>,
    /// Remove the top-layer elements over the grooves (the grooved tyre).
    pub grooved: bool,
    /// Depth of the tread pattern's lateral grooves, m (0: none): the top of
    /// the tread is meshed in rows down to this depth (and the grooves'),
    /// the pattern removes them ([`LayeredSection::pattern_layer`]).
    pub pattern_depth_m: f64,
    /// Axial positions where the pattern needs element edges (its blocks'
    /// lateral limits), m; used when `pattern_depth_m > 0`.
    pub pattern_breaks_m: Vec<f64>,
}

impl Default for TyreSection {
    fn default() -> Self {
        TyreSection {
            rim_radius_m: 0.1651,
            tread_width_m: 0.165,
            sidewall_height_m: 0.1155,
            tread_thickness_m: 0.012,
            sidewall_thickness_m: 0.008,
            bead_half_width_m: 0.0635,
            sidewall_bulge_m: 0.012,
            material: Material {
                young_pa: 80e6,
                poisson: 0.49,
                density_kg_m3: 1100.0,
            },
            region_materials: BTreeMap::new(),
            belt_thickness_m: 0.0,
            belt_width_m: None,
            carcass_thickness_m: 0.0,
            bead_height_m: 0.0,
            order: 2,
            tread_element_m: 0.0075,
            sidewall_elements: 10,
            thickness_elements: 1,
            grooves: None,
            grooved: false,
            pattern_depth_m: 0.0,
            pattern_breaks_m: Vec::new(),
        }
    }
}

/// Through-thickness layer of the strip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Layer {
    Carcass,
    Belt,
    Tread,
}

impl TyreSection {
    /// Outer (tread surface) radius `R_o = r_rim + H`, m.
    pub fn outer_radius_m(&self) -> f64 {
        self.rim_radius_m + self.sidewall_height_m
    }

    /// Depth of the top rows (the deeper of the grooves and the pattern), m.
    fn top_depth_m(&self) -> f64 {
        let g = self.grooves.as_ref().map(|g| g.depth_m).unwrap_or(0.0);
        g.max(self.pattern_depth_m)
    }

    /// Belt width, m.
    pub fn belt_width(&self) -> f64 {
        self.belt_width_m
            .unwrap_or(self.tread_width_m - 3.0 * self.sidewall_thickness_m)
    }

    fn check(&self) -> Result<()> {
        let pos = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::parameter(name, format!("must be > 0, got {v}")))
            }
        };
        let nonneg = |name: &str, v: f64| -> Result<()> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::parameter(name, format!("must be ≥ 0, got {v}")))
            }
        };
        pos("rim_radius_m", self.rim_radius_m)?;
        pos("tread_width_m", self.tread_width_m)?;
        pos("sidewall_height_m", self.sidewall_height_m)?;
        pos("tread_thickness_m", self.tread_thickness_m)?;
        pos("sidewall_thickness_m", self.sidewall_thickness_m)?;
        pos("bead_half_width_m", self.bead_half_width_m)?;
        pos("tread_element_m", self.tread_element_m)?;
        pos("young_pa", self.material.young_pa)?;
        pos("density_kg_m3", self.material.density_kg_m3)?;
        nonneg("belt_thickness_m", self.belt_thickness_m)?;
        nonneg("carcass_thickness_m", self.carcass_thickness_m)?;
        nonneg("bead_height_m", self.bead_height_m)?;
        nonneg("pattern depth_m", self.pattern_depth_m)?;
        if !(self.material.poisson > -1.0 && self.material.poisson < 0.5) {
            return Err(Error::parameter("poisson", "must be in (−1, 0.5)"));
        }
        if !(1..=3).contains(&self.order) {
            return Err(Error::parameter("element_order", "must be 1, 2 or 3"));
        }
        if self.sidewall_elements == 0 || self.thickness_elements == 0 {
            return Err(Error::parameter(
                "sidewall_elements",
                "element counts must be ≥ 1",
            ));
        }
        if self.bead_half_width_m >= self.tread_width_m / 2.0 {
            return Err(Error::parameter(
                "bead_half_width_m",
                format!(
                    "must be below half the tread width ({} m), got {}",
                    self.tread_width_m / 2.0,
                    self.bead_half_width_m
                ),
            ));
        }
        if self.tread_thickness_m >= self.sidewall_height_m
            || 2.0 * self.sidewall_thickness_m >= self.tread_width_m
        {
            return Err(Error::parameter(
                "tread_thickness_m",
                "thicknesses too large for the section",
            ));
        }
        if let Some(g) = &self.grooves {
            if !(g.depth_m > 0.0 && g.depth_m < self.tread_thickness_m && g.width_m > 0.0) {
                return Err(Error::parameter(
                    "groove_depth_m",
                    "need 0 < groove depth < tread thickness and width > 0",
                ));
            }
            for c in &g.centres_m {
                if (c.abs() + g.width_m / 2.0)
                    > self.tread_width_m / 2.0 - self.sidewall_thickness_m
                {
                    return Err(Error::parameter(
                        "groove_positions_m",
                        format!("groove at {c} m runs into the shoulder"),
                    ));
                }
            }
        }
        let under = self.tread_thickness_m - self.top_depth_m();
        if self.pattern_depth_m >= self.tread_thickness_m {
            return Err(Error::parameter(
                "pattern depth_m",
                format!(
                    "must be below the tread thickness {} m, got {}",
                    self.tread_thickness_m, self.pattern_depth_m
                ),
            ));
        }
        if self.belt_thickness_m + self.carcass_thickness_m >= under {
            return Err(Error::parameter(
                "belt_thickness_m",
                format!(
                    "belt ({} m) + carcass ({} m) leave no tread rubber under the grooves: the tread band is {} m, its top {} m are grooves/pattern",
                    self.belt_thickness_m,
                    self.carcass_thickness_m,
                    self.tread_thickness_m,
                    self.top_depth_m()
                ),
            ));
        }
        let bw = self.belt_width();
        let bw_max = self.tread_width_m - 3.0 * self.sidewall_thickness_m;
        if self.belt_thickness_m > 0.0 && !(bw > 0.0 && bw <= bw_max + 1e-12) {
            return Err(Error::parameter(
                "belt_width_m",
                format!(
                    "must be in (0, {bw_max} m] (the tread width less the shoulder elements, 3 × sidewall thickness), got {bw}"
                ),
            ));
        }
        let wall = self.sidewall_height_m - self.tread_thickness_m;
        if self.bead_height_m >= 0.5 * wall {
            return Err(Error::parameter(
                "bead_height_m",
                format!(
                    "must be below half the sidewall's height ({} m), got {}",
                    0.5 * wall,
                    self.bead_height_m
                ),
            ));
        }
        for r in self.region_materials.keys() {
            let missing = match r {
                Region::Belt if self.belt_thickness_m == 0.0 => Some("belt_thickness_m"),
                Region::Bead if self.bead_height_m == 0.0 => Some("bead_height_m"),
                _ => None,
            };
            if let Some(key) = missing {
                return Err(Error::parameter(
                    format!("fe.materials.{}", r.name()),
                    format!(
                        "the parametric section has no {} region: give [fe] {key} > 0",
                        r.name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Tread surface depth removed at axial position z (groove or 0).
    fn groove_depth_at(&self, z: f64) -> f64 {
        match &self.grooves {
            Some(g)
                if g.centres_m
                    .iter()
                    .any(|c| (z - c).abs() < g.width_m / 2.0 - 1e-12) =>
            {
                g.depth_m
            }
            _ => 0.0,
        }
    }

    /// Generate the mesh.
    pub fn mesh(&self) -> Result<Mesh2d> {
        Ok(self.mesh_layered()?.mesh)
    }

    /// Generate the mesh with its regions and pattern layer.
    pub fn mesh_layered(&self) -> Result<LayeredSection> {
        self.check()?;
        let p = self.order;
        let nt = self.thickness_elements;
        let ro = self.outer_radius_m();
        let (rb, b2, ht, ts) = (
            self.rim_radius_m,
            self.tread_width_m / 2.0,
            self.tread_thickness_m,
            self.sidewall_thickness_m,
        );
        let r_top = ro - ht;
        // sidewall (left, z < 0), s ∈ [0, 1] from bead to shoulder
        let side_outer = |s: f64| -> [f64; 2] {
            [
                rb + s * (r_top - rb),
                -(self.bead_half_width_m
                    + s * (b2 - self.bead_half_width_m)
                    + self.sidewall_bulge_m * (std::f64::consts::PI * s).sin()),
            ]
        };
        let side_inner = |s: f64| -> [f64; 2] {
            let o = side_outer(s);
            [o[0], o[1] + ts]
        };
        let corner_in = [r_top, -b2 + ts];
        // with grooves or a pattern, the tread is a base strip up to
        // R_o − depth plus top rows of rib elements (removed over the
        // grooves when `grooved`; by the pattern in the sector mesh)
        let gdepth = self.grooves.as_ref().map(|g| g.depth_m).unwrap_or(0.0);
        let mut depths: Vec<f64> = [gdepth, self.pattern_depth_m]
            .into_iter()
            .filter(|d| *d > 0.0)
            .collect();
        depths.sort_by(|a, b| a.total_cmp(b));
        depths.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
        let dtop = depths.last().copied().unwrap_or(0.0);
        // row boundaries as offsets above the base strip, bottom to top
        let mut offsets = vec![0.0];
        for d in depths.iter().rev().skip(1) {
            offsets.push(dtop - d);
        }
        if dtop > 0.0 {
            offsets.push(dtop);
        }
        let rows = offsets.len() - 1;
        let rb_out = ro - dtop;
        let corner_out = [rb_out, -b2];
        // tread breakpoints (left half, mirrored)
        let mut bps = vec![-b2, 0.0];
        if let Some(g) = &self.grooves {
            for c in &g.centres_m {
                for e in [c - g.width_m / 2.0, c + g.width_m / 2.0] {
                    if e < 0.0 {
                        bps.push(e);
                    } else {
                        bps.push(-e);
                    }
                }
            }
        }
        if self.pattern_depth_m > 0.0 {
            for e in &self.pattern_breaks_m {
                if e.abs() < b2 {
                    bps.push(-e.abs());
                }
            }
        }
        if self.belt_thickness_m > 0.0 {
            bps.push(-0.5 * self.belt_width());
        }
        bps.sort_by(|a, b| a.total_cmp(b));
        bps.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let mut left = Vec::new();
        for w in bps.windows(2) {
            let n = ((w[1] - w[0]) / self.tread_element_m).ceil().max(1.0) as usize;
            for i in 0..n {
                left.push(w[0] + (w[1] - w[0]) * i as f64 / n as f64);
            }
        }
        // first interval must clear the shoulder corner
        while left.len() > 2 && left[1] < -b2 + 1.5 * ts - 1e-9 {
            left.remove(1);
        }
        let mut zs = left.clone();
        zs.push(0.0);
        for z in left.iter().rev() {
            zs.push(-z);
        }
        // stations: (inner, outer) at every node position along the path
        let mut stations: Vec<([f64; 2], [f64; 2])> = Vec::new();
        let mut kinds: Vec<u8> = Vec::new(); // per element: 0 sidewall, 1 tread, 2 groove
        let ns = self.sidewall_elements;
        // one more sidewall element, the bead core, when it has a height
        let nb = usize::from(self.bead_height_m > 0.0);
        let s_bead = self.bead_height_m / (r_top - rb);
        let nw = ns + nb;
        // s of the left sidewall's element e at its node k (of p)
        let s_of = |e: usize, k: usize| -> f64 {
            if nb == 0 {
                (e as f64 + k as f64 / p as f64) / ns as f64
            } else if e == 0 {
                s_bead * (k as f64 / p as f64)
            } else {
                s_bead + (1.0 - s_bead) * ((e - 1) as f64 + k as f64 / p as f64) / ns as f64
            }
        };
        // left sidewall, bead → shoulder
        for e in 0..nw {
            for k in 0..p {
                if e == nw - 1 && k > 0 {
                    // last element: straight towards the corner station
                    let s0 = s_of(e, 0);
                    let t = k as f64 / p as f64;
                    let (i0, o0) = (side_inner(s0), side_outer(s0));
                    stations.push((lerp(i0, corner_in, t), lerp(o0, corner_out, t)));
                } else {
                    let s = s_of(e, k);
                    stations.push((side_inner(s), side_outer(s)));
                }
            }
            kinds.push(0);
        }
        // tread, z from −b/2 to b/2
        let nte = zs.len() - 1;
        for e in 0..nte {
            let (z0, z1) = (zs[e], zs[e + 1]);
            let zm = 0.5 * (z0 + z1);
            let in_groove = self.groove_depth_at(zm) > 0.0;
            for k in 0..p {
                let t = k as f64 / p as f64;
                let z = z0 + t * (z1 - z0);
                if e == 0 && k == 0 {
                    stations.push((corner_in, corner_out));
                } else if e == 0 {
                    let end_in = [r_top, z1];
                    let end_out = [rb_out, z1];
                    stations.push((lerp(corner_in, end_in, t), lerp(corner_out, end_out, t)));
                } else if e == nte - 1 {
                    let st_in = [r_top, z0];
                    let st_out = [rb_out, z0];
                    let cin = [r_top, b2 - ts];
                    let cout = [rb_out, b2];
                    stations.push((lerp(st_in, cin, t), lerp(st_out, cout, t)));
                } else {
                    stations.push(([r_top, z], [rb_out, z]));
                }
            }
            kinds.push(if in_groove && self.grooved { 2 } else { 1 });
        }
        // right sidewall, shoulder → bead (mirror of the left)
        for e in 0..nw {
            for k in 0..p {
                let s = if nb == 0 {
                    1.0 - (e as f64 + k as f64 / p as f64) / ns as f64
                } else {
                    s_of(nw - 1 - e, p - k)
                };
                let mirror = |x: [f64; 2]| [x[0], -x[1]];
                if e == 0 {
                    let s1 = s_of(nw - 1, 0);
                    let t = k as f64 / p as f64;
                    let (i1, o1) = (side_inner(s1), side_outer(s1));
                    stations.push((
                        mirror(lerp(corner_in, i1, t)),
                        mirror(lerp(corner_out, o1, t)),
                    ));
                } else {
                    stations.push((mirror(side_inner(s)), mirror(side_outer(s))));
                }
            }
            kinds.push(0);
        }
        stations.push((
            [side_inner(0.0)[0], -side_inner(0.0)[1]],
            [side_outer(0.0)[0], -side_outer(0.0)[1]],
        ));
        let ne = kinds.len();
        debug_assert_eq!(stations.len(), ne * p + 1);
        // through-thickness layers of the strip and their node fractions
        let hb = ht - dtop;
        let (tc, tb) = (self.carcass_thickness_m, self.belt_thickness_m);
        let layered = tc > 0.0 || tb > 0.0;
        let mut layers: Vec<Layer> = Vec::new();
        let mut fractions: Vec<f64> = Vec::new();
        if !layered {
            let nl = nt * p + 1;
            layers = vec![Layer::Tread; nt];
            fractions = (0..nl).map(|j| j as f64 / (nl - 1) as f64).collect();
        } else {
            let mut bounds: Vec<(f64, f64, Layer)> = Vec::new();
            if tc > 0.0 {
                bounds.push((0.0, tc / hb, Layer::Carcass));
            }
            if tb > 0.0 {
                bounds.push((tc / hb, (tc + tb) / hb, Layer::Belt));
            }
            let f0 = (tc + tb) / hb;
            for l in 0..nt {
                bounds.push((
                    f0 + (1.0 - f0) * l as f64 / nt as f64,
                    f0 + (1.0 - f0) * (l + 1) as f64 / nt as f64,
                    Layer::Tread,
                ));
            }
            fractions.push(0.0);
            for (a, b, kind) in bounds {
                for k in 1..=p {
                    fractions.push(if k == p {
                        b
                    } else {
                        a + (b - a) * k as f64 / p as f64
                    });
                }
                layers.push(kind);
            }
        }
        let nl = fractions.len();
        let mut region_index: BTreeMap<Region, usize> = BTreeMap::new();
        let mut materials = vec![Elastic::Isotropic(self.material)];
        for r in Region::ALL {
            if let Some(m) = self.region_materials.get(&r) {
                region_index.insert(r, materials.len());
                materials.push(*m);
            }
        }
        // nodes: station i, layer j (0 = inner face, nl − 1 = outer face)
        let mut mesh = Mesh2d::empty(p, materials);
        mesh.material_axes = MaterialAxes::AlongXi;
        for (inner, outer) in &stations {
            for &t in &fractions {
                mesh.nodes.push(lerp(*inner, *outer, t));
                mesh.clamped.push(false);
            }
        }
        let mut region = Vec::new();
        let mut pattern_layer = Vec::new();
        let id = |i: usize, j: usize| i * nl + j;
        // the inner face (layer 0) from bead to bead carries the inflation pressure
        for e in 0..ne {
            mesh.pressure_edges
                .push((0..=p).map(|a| id(e * p + a, 0)).collect());
        }
        let half_belt = 0.5 * self.belt_width();
        let mut top_nodes: HashMap<(usize, usize), usize> = HashMap::new();
        for (e, kind) in kinds.iter().enumerate() {
            for (l, layer) in layers.iter().enumerate() {
                let mut conn = Vec::with_capacity((p + 1) * (p + 1));
                for b in 0..=p {
                    for a in 0..=p {
                        conn.push(id(e * p + a, l * p + b));
                    }
                }
                let coords: Vec<[f64; 2]> = conn.iter().map(|&n| mesh.nodes[n]).collect();
                if element_area(p, &coords).is_err() {
                    let mut flipped = conn.clone();
                    for b in 0..=p {
                        for a in 0..=p {
                            flipped[b * (p + 1) + a] = conn[b * (p + 1) + (p - a)];
                        }
                    }
                    conn = flipped;
                }
                let zc = coords.iter().map(|c| c[1]).sum::<f64>() / coords.len() as f64;
                let reg = if *kind == 0 {
                    if nb == 1 && (e == 0 || e == ne - 1) {
                        Region::Bead
                    } else {
                        Region::Sidewall
                    }
                } else {
                    match layer {
                        Layer::Carcass => Region::Sidewall,
                        Layer::Belt if zc.abs() < half_belt => Region::Belt,
                        Layer::Belt => Region::Sidewall,
                        Layer::Tread => Region::Tread,
                    }
                };
                mesh.elements.push(conn);
                mesh.element_material
                    .push(region_index.get(&reg).copied().unwrap_or(0));
                region.push(reg);
                pattern_layer.push(false);
            }
            if *kind == 0 {
                continue;
            }
            if dtop == 0.0 {
                mesh.load_edges
                    .push((0..=p).map(|a| id(e * p + a, nl - 1)).collect());
                continue;
            }
            // rib rows on top of the base strip: p levels of new nodes per
            // row (level 0 is the base strip's outer face)
            let mut edge: Option<Vec<usize>> = None;
            for q in 0..rows {
                let depth_bottom = dtop - offsets[q];
                if *kind == 2 && depth_bottom <= gdepth + 1e-12 {
                    continue; // removed over the circumferential groove
                }
                let mut conn = Vec::with_capacity((p + 1) * (p + 1));
                for b in 0..=p {
                    for a in 0..=p {
                        let st = e * p + a;
                        let level = q * p + b;
                        let node = if level == 0 {
                            id(st, nl - 1)
                        } else {
                            *top_nodes.entry((st, level)).or_insert_with(|| {
                                let base = mesh.nodes[id(st, nl - 1)];
                                let (o0, o1) = (offsets[q], offsets[q + 1]);
                                mesh.nodes.push([
                                    base[0] + o0 + (o1 - o0) * b as f64 / p as f64,
                                    base[1],
                                ]);
                                mesh.clamped.push(false);
                                mesh.nodes.len() - 1
                            })
                        };
                        conn.push(node);
                    }
                }
                if q == rows - 1 {
                    edge = Some(conn[p * (p + 1)..].to_vec());
                }
                let coords: Vec<[f64; 2]> = conn.iter().map(|&n| mesh.nodes[n]).collect();
                if element_area(p, &coords).is_err() {
                    let mut flipped = conn.clone();
                    for b in 0..=p {
                        for a in 0..=p {
                            flipped[b * (p + 1) + a] = conn[b * (p + 1) + (p - a)];
                        }
                    }
                    conn = flipped;
                }
                mesh.elements.push(conn);
                mesh.element_material
                    .push(region_index.get(&Region::Tread).copied().unwrap_or(0));
                region.push(Region::Tread);
                pattern_layer.push(
                    self.pattern_depth_m > 0.0 && depth_bottom <= self.pattern_depth_m + 1e-12,
                );
            }
            if let Some(edge) = edge {
                mesh.load_edges.push(edge);
            }
        }
        for j in 0..nl {
            mesh.clamped[id(0, j)] = true;
            mesh.clamped[id(stations.len() - 1, j)] = true;
        }
        mesh.validate()?;
        Ok(LayeredSection {
            mesh,
            region,
            pattern_layer,
        })
    }
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_area_is_pi_a_squared() {
        let mat = Material {
            young_pa: 1.0,
            poisson: 0.3,
            density_kg_m3: 1.0,
        };
        let m = Mesh2d::disc(2, 1.0, 0.0, 0.05, 2, mat);
        m.validate().unwrap();
        let (a, mass) = m.area_and_ring_mass();
        let exact = std::f64::consts::PI * 0.05f64.powi(2);
        assert!((a / exact - 1.0).abs() < 2e-3, "area {a} vs {exact}");
        // Pappus: mass = 2π R A ρ
        assert!((mass / (2.0 * std::f64::consts::PI * exact) - 1.0).abs() < 2e-3);
    }

    #[test]
    fn tyre_mesh_is_valid_smooth_and_grooved() {
        let t = TyreSection::default();
        let m = t.mesh().unwrap();
        assert!(m.clamped.iter().filter(|c| **c).count() == 6);
        assert!(!m.load_edges.is_empty());
        let g = TyreSection {
            grooves: Some(Grooves {
                centres_m: vec![-0.05, -0.02, 0.02, 0.05],
                width_m: 0.01,
                depth_m: 0.006,
            }),
            grooved: true,
            ..TyreSection::default()
        };
        let mg = g.mesh().unwrap();
        let smooth_layered = TyreSection {
            grooved: false,
            ..g.clone()
        }
        .mesh()
        .unwrap();
        assert!(smooth_layered.elements.len() > mg.elements.len());
        let m = smooth_layered;
        let (a, _) = m.area_and_ring_mass();
        let (ag, _) = mg.area_and_ring_mass();
        // four grooves of 10 mm × 6 mm removed
        let ratio = (a - ag) / (4.0 * 0.01 * 0.006);
        assert!((ratio - 1.0).abs() < 1e-6, "removed area ratio {ratio}");
    }
}
