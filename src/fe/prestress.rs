//! Inflation pre-stress of the FE model (docs/prestress.md §5.1).
//!
//! 1. **Static inflation** of the cross-section (the state is axisymmetric:
//!    order 0 of the harmonic model), pressure p on the pressure edges (the
//!    carcass's inner surface), beads clamped; consistent nodal forces
//!    `f_a = p ∫ N_a (x_ξ × x_θ) dξ dθ`; Cauchy stress σ⁰ at the Gauss points
//!    (`static_solve.rs`): linear (undeformed section, `σ = D ε`)
//!    or nonlinear (Newton with load increments, follower pressure,
//!    compressible neo-Hookean with the material's λ, G).
//! 2. **Stiffness about that state** in every method,
//!    `K_T = K_mat + K_σ − L` ([`crate::fe::geometric`]): the material
//!    tangent on the base configuration (the undeformed section for
//!    `linear`, the inflated one with the neo-Hookean tangent moduli for
//!    `nonlinear`), the initial-stress stiffness from σ⁰ and the pressure
//!    load stiffness of the loaded surface. The mass is that of the
//!    undeformed section (`∫ρ₀ NᵀN dV₀`, the same as on the inflated one).
//!    The Rayleigh term βK uses K_T.
//!
//! With `linear`, `K_T(p) = K + p (K_σ₁ − L₁)` exactly, so
//! `dλ/dp = φᵀ(K_σ₁ − L₁)φ` for a mass-normalised mode φ. Both methods keep
//! rigid rotations and translations of a free section at 0 Hz at every
//! pressure: `(K_σ − L)·(W x) = 0` whenever σ⁰ is in equilibrium with the
//! follower pressure on the base configuration x (W skew), which holds for
//! the linear state on X and for the converged nonlinear one on x.

use crate::error::{Error, Result};
use crate::fe::element::{gauss, point_2d};
use crate::fe::element::{harmonic_element_elastic, sector_element_elastic, Integration};
use crate::fe::geometric::{
    harmonic_edge_load_stiffness, harmonic_tangent, sector_edge_load_stiffness, sector_tangent,
    ElementState, Parts,
};
use crate::fe::material::Elastic;
use crate::fe::mesh::Mesh2d;
use crate::fe::static_solve::{point_states, Axisymmetric, Law};

/// Lamé constants of an isotropic material; (0, 0) for an orthotropic one,
/// whose material tangent the pre-stressed element takes from
/// [`crate::fe::element`] instead (the linear pre-stress only).
pub(crate) fn lame_or_zero(m: &Elastic) -> (f64, f64) {
    match m {
        Elastic::Isotropic(m) => m.lame(),
        Elastic::Orthotropic(_) => (0.0, 0.0),
    }
}

/// The nonlinear (neo-Hookean) pre-stress has no orthotropic law.
pub(crate) fn orthotropic_nonlinear() -> Error {
    Error::option(
        "prestress",
        "nonlinear",
        "the nonlinear pre-stress is neo-Hookean (isotropic) and the mesh has an orthotropic material: use the linear pre-stress",
    )
}

/// How the static inflated state is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PrestressMethod {
    /// Linear elasticity on the undeformed section.
    Linear,
    /// Geometrically and materially nonlinear (Newton, load increments,
    /// follower pressure, compressible neo-Hookean).
    Nonlinear,
}

impl PrestressMethod {
    /// Lower-case name (`linear`, `nonlinear`).
    pub fn name(self) -> &'static str {
        match self {
            PrestressMethod::Linear => "linear",
            PrestressMethod::Nonlinear => "nonlinear",
        }
    }

    /// From its name.
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "linear" => Some(PrestressMethod::Linear),
            "nonlinear" => Some(PrestressMethod::Nonlinear),
            _ => None,
        }
    }
}

/// Settings of the static inflation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PrestressOptions {
    /// Linear or nonlinear static state.
    pub method: PrestressMethod,
    /// Initial number of equal load increments (nonlinear; halved
    /// adaptively when Newton fails).
    pub load_steps: usize,
    /// Newton iterations per increment at most.
    pub max_iterations: usize,
    /// Convergence: `‖R‖ ≤ tolerance · ‖p f₁‖` (residual relative to the
    /// pressure load).
    pub tolerance: f64,
    /// Include the pressure load stiffness L in the dynamic tangent (always,
    /// except to show what it does: without it rigid rotation is not at 0 Hz).
    pub load_stiffness: bool,
}

impl Default for PrestressOptions {
    fn default() -> Self {
        PrestressOptions {
            method: PrestressMethod::Nonlinear,
            load_steps: 4,
            max_iterations: 25,
            tolerance: 1e-10,
            load_stiffness: true,
        }
    }
}

/// One converged load increment of the static solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadStep {
    /// Pressure reached, Pa.
    pub pressure_pa: f64,
    /// Relative residual `‖R‖/‖p f₁‖` at each Newton iterate (empty for the
    /// linear solve).
    pub residuals: Vec<f64>,
}

/// A boundary edge loaded by the pressure, oriented and attached to the
/// element it bounds.
#[derive(Debug, Clone, PartialEq)]
pub struct PressureEdge {
    /// Mesh nodes along the edge, in order.
    pub nodes: Vec<usize>,
    /// The element whose side it is.
    pub element: usize,
    /// Position of each edge node in that element's connectivity.
    pub local: Vec<usize>,
    /// ±1: `sign · r (−z_ξ, r_ξ)` points from the gas into the rubber.
    pub sign: f64,
}

/// The mesh's pressure edges, each attached to its element and oriented
/// into it. An edge whose nodes are not all on one element is an error.
pub fn pressure_edges(mesh: &Mesh2d) -> Result<Vec<PressureEdge>> {
    let mut of_node: Vec<Vec<usize>> = vec![Vec::new(); mesh.node_count()];
    for (e, conn) in mesh.elements.iter().enumerate() {
        for &n in conn {
            of_node[n].push(e);
        }
    }
    let mut out = Vec::with_capacity(mesh.pressure_edges.len());
    for (i, nodes) in mesh.pressure_edges.iter().enumerate() {
        if nodes.len() != mesh.order + 1 || nodes.iter().any(|&n| n >= mesh.node_count()) {
            return Err(Error::fe_mesh(format!(
                "FE mesh pressure edge {i}: expected {} valid node numbers",
                mesh.order + 1
            )));
        }
        let element = of_node[nodes[0]]
            .iter()
            .copied()
            .find(|e| nodes.iter().all(|n| mesh.elements[*e].contains(n)))
            .ok_or_else(|| {
                Error::fe_mesh(format!(
                    "FE mesh pressure edge {i} (nodes {nodes:?}) is not a side of one element"
                ))
            })?;
        let conn = &mesh.elements[element];
        let local: Vec<usize> = nodes
            .iter()
            .map(|n| conn.iter().position(|c| c == n).unwrap_or(0))
            .collect();
        // normal (−z_ξ, r_ξ) at the edge's middle against the way into the element
        let xs: Vec<[f64; 2]> = nodes.iter().map(|&n| mesh.nodes[n]).collect();
        let (nv, dv) = crate::fe::element::lagrange_1d(mesh.order, 0.0);
        let (mut mid, mut t) = ([0.0; 2], [0.0; 2]);
        for (k, x) in xs.iter().enumerate() {
            for c in 0..2 {
                mid[c] += nv[k] * x[c];
                t[c] += dv[k] * x[c];
            }
        }
        let m = conn.len() as f64;
        let centre = conn.iter().fold([0.0; 2], |a, &n| {
            [a[0] + mesh.nodes[n][0] / m, a[1] + mesh.nodes[n][1] / m]
        });
        let inward = -t[1] * (centre[0] - mid[0]) + t[0] * (centre[1] - mid[1]);
        out.push(PressureEdge {
            nodes: nodes.clone(),
            element,
            local,
            sign: if inward >= 0.0 { 1.0 } else { -1.0 },
        });
    }
    Ok(out)
}

/// True when every end of the loaded curve is a clamped node (or the curve
/// closes on itself): then the assembled L is symmetric (the load has the
/// potential −pV of a closed cavity).
pub(crate) fn closed_at_clamps(mesh: &Mesh2d, edges: &[PressureEdge]) -> bool {
    let mut count = std::collections::HashMap::new();
    for e in edges {
        for n in [e.nodes[0], e.nodes[e.nodes.len() - 1]] {
            *count.entry(n).or_insert(0usize) += 1;
        }
    }
    count.iter().all(|(&n, &c)| c % 2 == 0 || mesh.clamped[n])
}

/// The inflated state about which the dynamics are linearised.
#[derive(Debug, Clone)]
pub struct PrestressState {
    /// Inflation pressure p, Pa.
    pub pressure_pa: f64,
    /// How the state was computed.
    pub method: PrestressMethod,
    /// Node coordinates (r, z) of the base configuration, m: the undeformed
    /// section (linear) or the inflated one (nonlinear).
    pub coords_m: Vec<[f64; 2]>,
    /// Static displacement (u_r, u_z) per node, m.
    pub displacement_m: Vec<[f64; 2]>,
    /// Tangent moduli and Cauchy stress at the Gauss points of every element
    /// (on the base configuration).
    pub elements: Vec<ElementState>,
    /// The loaded edges (oriented).
    pub edges: Vec<PressureEdge>,
    /// Whether the dynamic tangent includes the load stiffness L.
    pub load_stiffness: bool,
    /// Load increments of the static solve.
    pub steps: Vec<LoadStep>,
    closed: bool,
    edges_of: Vec<Vec<usize>>,
}

impl PrestressState {
    /// Inflate `mesh` to `pressure_pa` (> 0) on its pressure edges.
    pub fn solve(mesh: &Mesh2d, pressure_pa: f64, options: &PrestressOptions) -> Result<Self> {
        mesh.validate()?;
        if !(pressure_pa.is_finite() && pressure_pa > 0.0) {
            return Err(Error::parameter(
                "pressure_pa",
                format!("a pre-stress needs a pressure > 0 Pa, got {pressure_pa}"),
            ));
        }
        if mesh.pressure_edges.is_empty() {
            return Err(Error::fe_mesh(
                format!("FE pre-stress at {pressure_pa} Pa: the section has no pressure surface (a Gmsh mesh needs a physical line group named `pressure` or `inner` on the carcass's inner face; pressure 0 gives the unstressed model)"),
            ));
        }
        if options.method == PrestressMethod::Nonlinear
            && mesh
                .materials
                .iter()
                .any(|m| matches!(m, Elastic::Orthotropic(_)))
        {
            return Err(orthotropic_nonlinear());
        }
        let edges = pressure_edges(mesh)?;
        let problem = Axisymmetric::new(mesh, &edges)?;
        let sol = match options.method {
            PrestressMethod::Linear => problem.solve_linear(pressure_pa)?,
            PrestressMethod::Nonlinear => problem.solve_nonlinear(pressure_pa, options)?,
        };
        let coords_m = match options.method {
            PrestressMethod::Linear => mesh.nodes.clone(),
            PrestressMethod::Nonlinear => mesh
                .nodes
                .iter()
                .zip(&sol.displacement)
                .map(|(x, u)| [x[0] + u[0], x[1] + u[1]])
                .collect(),
        };
        Ok(Self::assemble(
            mesh,
            pressure_pa,
            options.method,
            coords_m,
            sol.displacement,
            sol.states,
            edges,
            options.load_stiffness,
            sol.steps,
        ))
    }

    /// A prescribed stress field `stress(r, z)` (Voigt rr, θθ, zz, rθ, θz,
    /// rz, Pa; axisymmetric) on the undeformed section, no pressure: the
    /// initial-stress stiffness alone (e.g. a tensioned strip).
    pub fn prescribed(mesh: &Mesh2d, stress: impl Fn(f64, f64) -> [f64; 6]) -> Result<Self> {
        mesh.validate()?;
        let p = mesh.order;
        let mut elements = Vec::with_capacity(mesh.elements.len());
        for e in 0..mesh.elements.len() {
            let x = mesh.element_coords(e);
            let mut st = ElementState::unstressed(
                p,
                lame_or_zero(&mesh.materials[mesh.element_material[e]]),
            );
            let (gx, _) = gauss(p + 1);
            let mut k = 0;
            for &xi in &gx {
                for &eta in &gx {
                    let pt = point_2d(p, &x, xi, eta).ok_or_else(|| {
                        Error::fe_mesh(format!("FE mesh element {e} is inverted"))
                    })?;
                    let z: f64 = pt.n.iter().zip(&x).map(|(n, c)| n * c[1]).sum();
                    st.full[k].stress_pa = stress(pt.r, z);
                    k += 1;
                }
            }
            elements.push(st);
        }
        Ok(Self::assemble(
            mesh,
            0.0,
            PrestressMethod::Linear,
            mesh.nodes.clone(),
            vec![[0.0; 2]; mesh.node_count()],
            elements,
            Vec::new(),
            true,
            Vec::new(),
        ))
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        mesh: &Mesh2d,
        pressure_pa: f64,
        method: PrestressMethod,
        coords_m: Vec<[f64; 2]>,
        displacement_m: Vec<[f64; 2]>,
        elements: Vec<ElementState>,
        edges: Vec<PressureEdge>,
        load_stiffness: bool,
        steps: Vec<LoadStep>,
    ) -> Self {
        let mut edges_of = vec![Vec::new(); mesh.elements.len()];
        for (i, e) in edges.iter().enumerate() {
            edges_of[e.element].push(i);
        }
        let closed = closed_at_clamps(mesh, &edges);
        PrestressState {
            pressure_pa,
            method,
            coords_m,
            displacement_m,
            elements,
            edges,
            load_stiffness,
            steps,
            closed,
            edges_of,
        }
    }

    /// The same state without the load stiffness L in the dynamic tangent
    /// (for showing what L does; not a model to use).
    pub fn without_load_stiffness(&self) -> Self {
        PrestressState {
            load_stiffness: false,
            ..self.clone()
        }
    }

    /// True when the dynamic tangent is symmetric: no pressure stiffness, or
    /// a loaded surface whose ends are all clamped (a closed cavity).
    pub fn is_symmetric(&self) -> bool {
        self.closed || !self.load_stiffness || self.pressure_pa == 0.0 || self.edges.is_empty()
    }

    /// An error unless the state was computed on `mesh`.
    pub fn check_mesh(&self, mesh: &Mesh2d) -> Result<()> {
        if self.coords_m.len() != mesh.node_count() || self.elements.len() != mesh.elements.len() {
            return Err(Error::fe_mesh(
                "FE pre-stress: the state was computed on another mesh",
            ));
        }
        Ok(())
    }

    fn element_coords(&self, mesh: &Mesh2d, e: usize) -> Vec<[f64; 2]> {
        mesh.elements[e].iter().map(|&n| self.coords_m[n]).collect()
    }

    /// The tangent of element e for harmonic order n, row-major, DOFs as
    /// [`crate::fe::element::harmonic_element`]: the parts of
    /// `K_mat + K_σ` asked for, minus `L` of its pressure edges when
    /// `with_load` (and the state includes it).
    pub fn harmonic_element(
        &self,
        mesh: &Mesh2d,
        e: usize,
        n: f64,
        parts: Parts,
        with_load: bool,
    ) -> Result<Vec<f64>> {
        let p = mesh.order;
        let mut k = harmonic_tangent(
            p,
            &self.element_coords(mesh, e),
            &self.elements[e],
            n,
            parts,
        )
        .map_err(|_| Error::fe_mesh(format!("FE pre-stress: element {e} is inverted")))?;
        let mat = &mesh.materials[mesh.element_material[e]];
        if parts.material && matches!(mat, Elastic::Orthotropic(_)) {
            let (ke, _) = harmonic_element_elastic(
                p,
                &self.element_coords(mesh, e),
                mat,
                mesh.material_axes,
                n,
                Integration::SelectiveReduced,
            )
            .map_err(|_| Error::fe_mesh(format!("FE pre-stress: element {e} is inverted")))?;
            for (a, b) in k.iter_mut().zip(&ke) {
                *a += b;
            }
        }
        if with_load && self.load_stiffness && self.pressure_pa != 0.0 {
            let nd = 3 * mesh.elements[e].len();
            for &i in &self.edges_of[e] {
                let edge = &self.edges[i];
                let x: Vec<[f64; 2]> = edge.nodes.iter().map(|&n| self.coords_m[n]).collect();
                let l = harmonic_edge_load_stiffness(p, &x, edge.sign, n);
                let ne = 3 * edge.nodes.len();
                for a in 0..edge.nodes.len() {
                    for b in 0..edge.nodes.len() {
                        for ci in 0..3 {
                            for cj in 0..3 {
                                k[(3 * edge.local[a] + ci) * nd + 3 * edge.local[b] + cj] -=
                                    self.pressure_pa * l[(3 * a + ci) * ne + 3 * b + cj];
                            }
                        }
                    }
                }
            }
        }
        Ok(k)
    }

    /// The tangent `K_mat + K_σ − L` of element e swept over a sector of
    /// angle `h` with θ-order `pt` (DOFs as
    /// [`crate::fe::element::sector_element`]).
    pub fn sector_element(&self, mesh: &Mesh2d, e: usize, pt: usize, h: f64) -> Result<Vec<f64>> {
        let p = mesh.order;
        let m = mesh.elements[e].len();
        let mut k = sector_tangent(
            p,
            pt,
            &self.element_coords(mesh, e),
            &self.elements[e],
            h,
            Parts::ALL,
        )
        .map_err(|_| Error::fe_mesh(format!("FE pre-stress: element {e} is inverted")))?;
        let mat = &mesh.materials[mesh.element_material[e]];
        if matches!(mat, Elastic::Orthotropic(_)) {
            let (ke, _) = sector_element_elastic(
                p,
                pt,
                &self.element_coords(mesh, e),
                mat,
                mesh.material_axes,
                h,
            )
            .map_err(|_| Error::fe_mesh(format!("FE pre-stress: element {e} is inverted")))?;
            for (a, b) in k.iter_mut().zip(&ke) {
                *a += b;
            }
        }
        if self.load_stiffness && self.pressure_pa != 0.0 {
            let nd = 3 * m * (pt + 1);
            for &i in &self.edges_of[e] {
                let edge = &self.edges[i];
                let me = edge.nodes.len();
                let x: Vec<[f64; 2]> = edge.nodes.iter().map(|&n| self.coords_m[n]).collect();
                let l = sector_edge_load_stiffness(p, pt, &x, edge.sign, h);
                let ne = 3 * me * (pt + 1);
                let to_elem = |loc: usize| (loc / me) * m + edge.local[loc % me];
                for a in 0..me * (pt + 1) {
                    for b in 0..me * (pt + 1) {
                        let (ea, eb) = (to_elem(a), to_elem(b));
                        for ci in 0..3 {
                            for cj in 0..3 {
                                k[(3 * ea + ci) * nd + 3 * eb + cj] -=
                                    self.pressure_pa * l[(3 * a + ci) * ne + 3 * b + cj];
                            }
                        }
                    }
                }
            }
        }
        Ok(k)
    }

    /// The Cauchy stress σ⁰ of element e at its (p+1)² Gauss points
    /// (Voigt rr, θθ, zz, rθ, θz, rz, Pa; point `ix·(p+1) + iy`): the shear
    /// part as stored plus the volumetric part evaluated at the same points
    /// (the dynamics integrate it at the p-point rule, as K).
    pub fn cauchy_stress(&self, mesh: &Mesh2d, e: usize) -> Result<Vec<[f64; 6]>> {
        let p = mesh.order;
        let law = match self.method {
            PrestressMethod::Linear => Law::Linear,
            PrestressMethod::Nonlinear => Law::NeoHookean,
        };
        let vol = point_states(mesh, e, &self.displacement_m, law, &[(p + 1, false)])?;
        Ok(self.elements[e]
            .full
            .iter()
            .zip(&vol[0])
            .map(|(a, b)| {
                let mut s = a.stress_pa;
                for (x, y) in s.iter_mut().zip(&b.stress_pa) {
                    *x += y;
                }
                s
            })
            .collect())
    }

    /// Hoop force `∫ σ_θθ dA` over the section (both quadrature rules), N:
    /// for a free ring in equilibrium, `p × (axial length × radius)` of its
    /// loaded surface (the weak form with δu_r = 1).
    pub fn hoop_force_n(&self, mesh: &Mesh2d) -> f64 {
        let p = mesh.order;
        let mut total = 0.0;
        for (e, st) in self.elements.iter().enumerate() {
            let x = self.element_coords(mesh, e);
            for (npts, pts) in [(p + 1, &st.full), (p.max(1), &st.reduced)] {
                let (gx, gw) = gauss(npts);
                for (ix, &xi) in gx.iter().enumerate() {
                    for (iy, &eta) in gx.iter().enumerate() {
                        if let Some(pt) = point_2d(p, &x, xi, eta) {
                            total += gw[ix] * gw[iy] * pt.det * pts[ix * npts + iy].stress_pa[1];
                        }
                    }
                }
            }
        }
        total
    }

    /// Largest static displacement magnitude, m.
    pub fn max_displacement_m(&self) -> f64 {
        self.displacement_m
            .iter()
            .map(|u| (u[0] * u[0] + u[1] * u[1]).sqrt())
            .fold(0.0, f64::max)
    }

    /// Newton iterations of the static solve in total.
    pub fn iterations(&self) -> usize {
        self.steps
            .iter()
            .map(|s| s.residuals.len().saturating_sub(1))
            .sum()
    }

    /// One line for the provenance of an output.
    pub fn describe(&self) -> String {
        let how = match self.method {
            PrestressMethod::Linear => "linear (undeformed section, σ = Dε)".to_string(),
            PrestressMethod::Nonlinear => format!(
                "nonlinear (neo-Hookean, follower pressure, Newton: {} load steps, {} iterations, residual {:.1e})",
                self.steps.len(),
                self.iterations(),
                self.steps
                    .last()
                    .and_then(|s| s.residuals.last())
                    .copied()
                    .unwrap_or(0.0)
            ),
        };
        format!(
            "{how}; tangent K + K_σ{}; largest static displacement {:.2} mm",
            if self.load_stiffness {
                " − L"
            } else {
                " (no L)"
            },
            1e3 * self.max_displacement_m()
        )
    }
}
