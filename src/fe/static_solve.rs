//! Static inflation of the cross-section (docs/prestress.md §5.1, step 1):
//! the axisymmetric state, order 0 of the harmonic model restricted to the
//! (u_r, u_z) DOFs, under the inflation pressure p on the pressure edges,
//! beads clamped.
//!
//! * **Linear**: `K(X) u = p f₁(X)` on the undeformed section X; the stress
//!   `σ = D ε(u)` at the Gauss points (shear part at the (p+1)-point rule,
//!   volumetric part at the p-point rule, as K is integrated).
//! * **Nonlinear** (geometrically and materially): updated-Lagrangian Newton
//!   with load increments on the hyperelastic compressible neo-Hookean solid
//!   whose small-strain limit is the linear material (Bonet & Wood,
//!   *Nonlinear continuum mechanics for FE analysis*, §6.4.3),
//!
//!   ```text
//!   Ψ = G/2 (I₁ − 3) − G ln J + λ/2 (ln J)²,
//!   σ = G/J (b − I) + λ ln J / J · I,     c = λ/J I⊗I + 2 (G − λ ln J)/J 𝕀,
//!   ```
//!
//!   `b = F Fᵀ`, `F = ∂x/∂X` in cylindrical components (`F_θθ = r/R`). The
//!   shear energy (first two terms) is integrated with the (p+1)-point rule,
//!   the volumetric one (`λ/2 (ln J)²`, a function of J alone, so that ν → ½
//!   does not stiffen isochoric stretching as St Venant–Kirchhoff's
//!   `λ/2 (tr E)²` would) with the p-point rule: the selective reduced
//!   integration of the linear element, carried over to finite strain. The
//!   pressure follows the deformed inner surface. Residual and tangent at
//!   the current configuration x = X + u:
//!
//!   ```text
//!   R(u) = ∫ Bₓᵀ σ dv − p f₁(x),     K_T = ∫ Bₓᵀ c Bₓ dv + K_σ(σ) − p L₁(x),
//!   ```
//!
//!   the exact derivative (Newton converges quadratically; tested), and the
//!   same kernels as the dynamic tangent at n = 0.
//!
//! A section with no clamped node (a free ring) has its axial translation
//! held at one node; the pressure must then have no net axial force.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::fe::assembly::{solve, Pattern, SymbolicLu};
use crate::fe::element::{gauss, point_2d, BadElement};
use crate::fe::element::{harmonic_element_elastic, Integration};
use crate::fe::geometric::{
    edge_pressure_load, harmonic_edge_load_stiffness, harmonic_internal_force, harmonic_tangent,
    ElementState, Parts, PointState,
};
use crate::fe::material::{rotate_to_local, Elastic, MaterialAxes};
use crate::fe::mesh::Mesh2d;
use crate::fe::prestress::{
    lame_or_zero, orthotropic_nonlinear, LoadStep, PressureEdge, PrestressOptions,
};

/// Constitutive law of the static solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Law {
    /// Linear elasticity on the undeformed section.
    Linear,
    /// Compressible neo-Hookean at finite strain (see the module docs).
    NeoHookean,
}

/// The axisymmetric static problem on a section.
pub(crate) struct Axisymmetric<'a> {
    mesh: &'a Mesh2d,
    edges: &'a [PressureEdge],
    /// Per node: static DOF of (u_r, u_z).
    dof: Vec<[Option<usize>; 2]>,
    count: usize,
    pattern: Pattern,
    sym: SymbolicLu,
    /// Per element: static DOF of each local DOF (U_r, V_θ, U_z per node;
    /// V_θ never).
    elem_dofs: Vec<Vec<Option<usize>>>,
}

/// A converged static solution.
pub(crate) struct StaticSolution {
    /// (u_r, u_z) per node, m.
    pub displacement: Vec<[f64; 2]>,
    /// The state at the Gauss points of every element.
    pub states: Vec<ElementState>,
    /// The load increments.
    pub steps: Vec<LoadStep>,
}

impl<'a> Axisymmetric<'a> {
    /// Number the (u_r, u_z) DOFs and build the pattern.
    pub fn new(mesh: &'a Mesh2d, edges: &'a [PressureEdge]) -> Result<Self> {
        let free_body = !mesh.clamped.iter().any(|c| *c);
        let mut count = 0;
        let mut dof = Vec::with_capacity(mesh.node_count());
        for (i, &c) in mesh.clamped.iter().enumerate() {
            if c {
                dof.push([None, None]);
            } else {
                let r = Some(count);
                count += 1;
                // a free section: its axial translation held at node 0
                let z = if free_body && i == 0 {
                    None
                } else {
                    count += 1;
                    Some(count - 1)
                };
                dof.push([r, z]);
            }
        }
        if count == 0 {
            return Err(Error::fe_mesh("FE mesh has no free DOFs"));
        }
        let elem_dofs: Vec<Vec<Option<usize>>> = mesh
            .elements
            .iter()
            .map(|conn| {
                conn.iter()
                    .flat_map(|&n| [dof[n][0], None, dof[n][1]])
                    .collect()
            })
            .collect();
        let mut pairs = Vec::new();
        for ed in &elem_dofs {
            for i in ed.iter().flatten() {
                for j in ed.iter().flatten() {
                    pairs.push((*i, *j));
                }
            }
        }
        let pattern = Pattern::new(count, pairs)?;
        let sym = pattern.symbolic_lu()?;
        let problem = Axisymmetric {
            mesh,
            edges,
            dof,
            count,
            pattern,
            sym,
            elem_dofs,
        };
        if free_body {
            let f = problem.nodal_pressure_load(&vec![[0.0; 2]; mesh.node_count()]);
            let net: f64 = f.iter().map(|x| x[1]).sum();
            let size: f64 = f.iter().map(|x| x[0].abs() + x[1].abs()).sum();
            if net.abs() > 1e-9 * size {
                return Err(Error::fe_mesh(format!(
                    "the section has no clamped node and its pressure surface carries a net axial force ({:.3e} N per Pa): clamp the beads",
                    net
                )));
            }
        }
        Ok(problem)
    }

    fn coords(&self, conn: &[usize], u: &[[f64; 2]]) -> Vec<[f64; 2]> {
        conn.iter()
            .map(|&n| {
                let x = self.mesh.nodes[n];
                [x[0] + u[n][0], x[1] + u[n][1]]
            })
            .collect()
    }

    /// Unit-pressure nodal forces `[f_r, f_z]` on the section displaced by u.
    fn nodal_pressure_load(&self, u: &[[f64; 2]]) -> Vec<[f64; 2]> {
        let mut f = vec![[0.0; 2]; self.mesh.node_count()];
        for e in self.edges {
            let fe = edge_pressure_load(self.mesh.order, &self.coords(&e.nodes, u), e.sign);
            for (a, &node) in e.nodes.iter().enumerate() {
                f[node][0] += fe[a][0];
                f[node][1] += fe[a][1];
            }
        }
        f
    }

    fn to_dofs(&self, f: &[[f64; 2]]) -> Vec<f64> {
        let mut out = vec![0.0; self.count];
        for (node, d) in self.dof.iter().enumerate() {
            for c in 0..2 {
                if let Some(i) = d[c] {
                    out[i] += f[node][c];
                }
            }
        }
        out
    }

    fn nodal_of(&self, x: &[f64]) -> Vec<[f64; 2]> {
        self.dof
            .iter()
            .map(|d| [d[0].map_or(0.0, |i| x[i]), d[1].map_or(0.0, |i| x[i])])
            .collect()
    }

    /// The state of element e at displacement u under `law`.
    fn element_state(&self, e: usize, u: &[[f64; 2]], law: Law) -> Result<ElementState> {
        let p = self.mesh.order;
        let mut rules = point_states(self.mesh, e, u, law, &[(p + 1, true), (p.max(1), false)])?;
        let reduced = rules.pop().unwrap_or_default();
        let full = rules.pop().unwrap_or_default();
        Ok(ElementState { full, reduced })
    }

    fn scatter(&self, e: usize, ke: &[f64], out: &mut [f64], sign: f64) {
        let ed = &self.elem_dofs[e];
        let nd = ed.len();
        for (a, da) in ed.iter().enumerate() {
            let Some(i) = da else { continue };
            for (b, db) in ed.iter().enumerate() {
                let Some(j) = db else { continue };
                out[self.pattern.position(*i, *j)] += sign * ke[a * nd + b];
            }
        }
    }

    /// Residual `R(u)` and tangent values at displacement u, pressure p
    /// (nonlinear law), with the element states.
    pub(crate) fn residual_and_tangent(
        &self,
        u: &[[f64; 2]],
        pressure_pa: f64,
    ) -> Result<(Vec<f64>, Vec<f64>, Vec<ElementState>)> {
        let mesh = self.mesh;
        let p = mesh.order;
        let mut res = vec![0.0; self.count];
        let mut tan = vec![0.0; self.pattern.nnz()];
        let mut states = Vec::with_capacity(mesh.elements.len());
        let inverted =
            |e: usize| Error::fe_solver(format!("FE pre-stress: element {e} inverts (J ≤ 0)"));
        for (e, conn) in mesh.elements.iter().enumerate() {
            let st = self.element_state(e, u, Law::NeoHookean)?;
            let x = self.coords(conn, u);
            let fe = harmonic_internal_force(p, &x, &st).map_err(|BadElement| inverted(e))?;
            for (a, d) in self.elem_dofs[e].iter().enumerate() {
                if let Some(i) = d {
                    res[*i] += fe[a];
                }
            }
            let ke = harmonic_tangent(p, &x, &st, 0.0, Parts::ALL).map_err(|_| inverted(e))?;
            self.scatter(e, &ke, &mut tan, 1.0);
            states.push(st);
        }
        for edge in self.edges {
            let x = self.coords(&edge.nodes, u);
            let fe = edge_pressure_load(p, &x, edge.sign);
            let le = harmonic_edge_load_stiffness(p, &x, edge.sign, 0.0);
            let ed: Vec<Option<usize>> = edge
                .nodes
                .iter()
                .flat_map(|&n| [self.dof[n][0], None, self.dof[n][1]])
                .collect();
            let nd = ed.len();
            for (&node, fa) in edge.nodes.iter().zip(&fe) {
                for (d, f) in self.dof[node].iter().zip(fa) {
                    if let Some(i) = d {
                        res[*i] -= pressure_pa * f;
                    }
                }
            }
            for (a, da) in ed.iter().enumerate() {
                let Some(i) = da else { continue };
                for (b, db) in ed.iter().enumerate() {
                    let Some(j) = db else { continue };
                    tan[self.pattern.position(*i, *j)] -= pressure_pa * le[a * nd + b];
                }
            }
        }
        Ok((res, tan, states))
    }

    fn solve_system(&self, values: &[f64], rhs: &[f64]) -> Result<Vec<f64>> {
        let vals: Vec<Complex64> = values.iter().map(|v| Complex64::new(*v, 0.0)).collect();
        let lu = self.pattern.factor(&self.sym, &vals).map_err(|_| {
            Error::fe_solver(
                "FE pre-stress: the static stiffness is singular (is the section clamped at the beads?)",
            )
        })?;
        let mut x: Vec<Complex64> = rhs.iter().map(|v| Complex64::new(*v, 0.0)).collect();
        solve(&lu, &mut x);
        Ok(x.iter().map(|v| v.re).collect())
    }

    /// The linear static state at pressure p.
    pub fn solve_linear(&self, pressure_pa: f64) -> Result<StaticSolution> {
        let mesh = self.mesh;
        let zero = vec![[0.0; 2]; mesh.node_count()];
        let mut k = vec![0.0; self.pattern.nnz()];
        for e in 0..mesh.elements.len() {
            let mat = &mesh.materials[mesh.element_material[e]];
            let inverted = |_| Error::fe_mesh(format!("FE mesh element {e} is inverted"));
            let ke = match mat {
                Elastic::Isotropic(m) => harmonic_tangent(
                    mesh.order,
                    &mesh.element_coords(e),
                    &ElementState::unstressed(mesh.order, m.lame()),
                    0.0,
                    Parts {
                        material: true,
                        geometric: false,
                    },
                )
                .map_err(inverted)?,
                Elastic::Orthotropic(_) => {
                    harmonic_element_elastic(
                        mesh.order,
                        &mesh.element_coords(e),
                        mat,
                        mesh.material_axes,
                        0.0,
                        Integration::SelectiveReduced,
                    )
                    .map_err(inverted)?
                    .0
                }
            };
            self.scatter(e, &ke, &mut k, 1.0);
        }
        let f: Vec<f64> = self
            .to_dofs(&self.nodal_pressure_load(&zero))
            .iter()
            .map(|v| v * pressure_pa)
            .collect();
        let x = self.solve_system(&k, &f)?;
        let u = self.nodal_of(&x);
        let states = (0..mesh.elements.len())
            .map(|e| self.element_state(e, &u, Law::Linear))
            .collect::<Result<_>>()?;
        Ok(StaticSolution {
            displacement: u,
            states,
            steps: vec![LoadStep {
                pressure_pa,
                residuals: vec![],
            }],
        })
    }

    /// The nonlinear static state at pressure p: Newton iterations per load
    /// increment, the increment halved when an iteration fails (an element
    /// inverts, the residual grows or the iterations run out).
    pub fn solve_nonlinear(
        &self,
        pressure_pa: f64,
        options: &PrestressOptions,
    ) -> Result<StaticSolution> {
        let nn = self.mesh.node_count();
        let f1 = self.to_dofs(&self.nodal_pressure_load(&vec![[0.0; 2]; nn]));
        let f1_norm = f1.iter().map(|v| v * v).sum::<f64>().sqrt();
        let mut u = vec![[0.0; 2]; nn];
        let mut done = 0.0;
        let mut step = pressure_pa / options.load_steps.max(1) as f64;
        let min_step = pressure_pa / 4096.0;
        let mut steps = Vec::new();
        while done < pressure_pa {
            let target = if pressure_pa - done < 1.0001 * step {
                pressure_pa
            } else {
                done + step
            };
            let scale = target * f1_norm;
            let mut trial = u.clone();
            let mut residuals = Vec::new();
            let mut ok = false;
            for _ in 0..=options.max_iterations {
                let Ok((r, k, _)) = self.residual_and_tangent(&trial, target) else {
                    break;
                };
                let rn = r.iter().map(|v| v * v).sum::<f64>().sqrt() / scale;
                if !rn.is_finite() || residuals.first().is_some_and(|r0: &f64| rn > 1e3 * r0) {
                    break;
                }
                // converged, or stalled at the rounding floor just above it
                let stalled = rn < 1e3 * options.tolerance
                    && residuals.last().is_some_and(|r: &f64| rn > 0.5 * r);
                residuals.push(rn);
                if rn <= options.tolerance || stalled {
                    ok = true;
                    break;
                }
                let Ok(du) = self.solve_system(&k, &r) else {
                    break;
                };
                let du = self.nodal_of(&du);
                for (t, d) in trial.iter_mut().zip(&du) {
                    t[0] -= d[0];
                    t[1] -= d[1];
                }
            }
            if ok {
                u = trial;
                done = target;
                steps.push(LoadStep {
                    pressure_pa: target,
                    residuals,
                });
            } else {
                step /= 2.0;
                if step < min_step {
                    return Err(Error::fe_solver(format!(
                        "FE pre-stress: the nonlinear inflation did not converge beyond {done:.4e} Pa of {pressure_pa:.4e} Pa (Newton fails even with increments of {:.3e} Pa); the linear pre-stress needs no iterations",
                        2.0 * step
                    )));
                }
            }
        }
        let states = (0..self.mesh.elements.len())
            .map(|e| self.element_state(e, &u, Law::NeoHookean))
            .collect::<Result<_>>()?;
        Ok(StaticSolution {
            displacement: u,
            states,
            steps,
        })
    }
}

/// Tangent moduli and Cauchy stress of element e of `mesh` at displacement
/// u under `law`, at the Gauss points of each `(points per direction, shear
/// part?)` rule (shear part: the G terms; otherwise the λ terms).
pub(crate) fn point_states(
    mesh: &Mesh2d,
    e: usize,
    u: &[[f64; 2]],
    law: Law,
    rules_wanted: &[(usize, bool)],
) -> Result<Vec<Vec<PointState>>> {
    let p = mesh.order;
    let conn = &mesh.elements[e];
    let x0 = mesh.element_coords(e);
    let mat = &mesh.materials[mesh.element_material[e]];
    // orthotropic (linear only): the stress from the rotated C, the material
    // tangent from the element itself (`PrestressState`), so the points
    // carry no Lamé moduli
    let ortho = match mat {
        Elastic::Orthotropic(o) => {
            if law == Law::NeoHookean {
                return Err(orthotropic_nonlinear());
            }
            Some((o.stiffness(), o.volumetric_lambda_pa()))
        }
        Elastic::Isotropic(_) => None,
    };
    let (lam, g) = lame_or_zero(mat);
    let bad = || {
        Error::fe_solver(format!(
            "FE pre-stress: element {e} inverts under the inflation pressure (J ≤ 0)"
        ))
    };
    let mut rules = Vec::with_capacity(rules_wanted.len());
    for &(npts, shear) in rules_wanted {
        let (gx, _) = gauss(npts);
        let mut pts = Vec::with_capacity(npts * npts);
        for &xi in &gx {
            for &eta in &gx {
                let pt = point_2d(p, &x0, xi, eta).ok_or_else(bad)?;
                // reference gradients of u (cylindrical, axisymmetric)
                let (mut urr, mut urz, mut uzr, mut uzz, mut ur) = (0.0, 0.0, 0.0, 0.0, 0.0);
                for (a, &node) in conn.iter().enumerate() {
                    let [vr, vz] = u[node];
                    urr += pt.dr[a] * vr;
                    urz += pt.dz[a] * vr;
                    uzr += pt.dr[a] * vz;
                    uzz += pt.dz[a] * vz;
                    ur += pt.n[a] * vr;
                }
                pts.push(match law {
                    Law::Linear if ortho.is_some() => {
                        let (c_mat, lam_v) = ortho.expect("checked");
                        let eps = [urr, ur / pt.r, uzz, 0.0, 0.0, urz + uzr];
                        let tr = eps[0] + eps[1] + eps[2];
                        if shear {
                            let t = match mesh.material_axes {
                                MaterialAxes::Cylindrical => [0.0, 1.0],
                                MaterialAxes::AlongXi => pt.tangent,
                            };
                            let c = rotate_to_local(&c_mat, t);
                            let mut s = [0.0; 6];
                            for (i, si) in s.iter_mut().enumerate() {
                                *si = (0..6).map(|j| c[i][j] * eps[j]).sum::<f64>()
                                    - if i < 3 { lam_v * tr } else { 0.0 };
                            }
                            // axisymmetric: no σ_rθ, σ_θz
                            s[3] = 0.0;
                            s[4] = 0.0;
                            PointState {
                                lame_pa: [0.0, 0.0],
                                stress_pa: s,
                            }
                        } else {
                            let t = lam_v * tr;
                            PointState {
                                lame_pa: [0.0, 0.0],
                                stress_pa: [t, t, t, 0.0, 0.0, 0.0],
                            }
                        }
                    }
                    Law::Linear => {
                        let eps = [urr, ur / pt.r, uzz, urz + uzr];
                        if shear {
                            PointState {
                                lame_pa: [0.0, g],
                                stress_pa: [
                                    2.0 * g * eps[0],
                                    2.0 * g * eps[1],
                                    2.0 * g * eps[2],
                                    0.0,
                                    0.0,
                                    g * eps[3],
                                ],
                            }
                        } else {
                            let t = lam * (eps[0] + eps[1] + eps[2]);
                            PointState {
                                lame_pa: [lam, 0.0],
                                stress_pa: [t, t, t, 0.0, 0.0, 0.0],
                            }
                        }
                    }
                    Law::NeoHookean => {
                        // F = I + ∇u (cylindrical; F_θθ = 1 + u_r/R); J − 1 and
                        // b − I formed without cancellation (λ ≫ G amplifies
                        // rounding in J − 1)
                        let t = ur / pt.r;
                        let d2 = urr + uzz + urr * uzz - urz * uzr;
                        let jm1 = d2 + t + t * d2;
                        let j = 1.0 + jm1;
                        if !(j > 0.0 && 1.0 + t > 0.0 && j.is_finite()) {
                            return Err(bad());
                        }
                        if shear {
                            let c = g / j;
                            PointState {
                                lame_pa: [0.0, c],
                                stress_pa: [
                                    c * (urr * (2.0 + urr) + urz * urz),
                                    c * (t * (2.0 + t)),
                                    c * (uzr * uzr + uzz * (2.0 + uzz)),
                                    0.0,
                                    0.0,
                                    c * ((1.0 + urr) * uzr + urz * (1.0 + uzz)),
                                ],
                            }
                        } else {
                            let lnj = jm1.ln_1p();
                            let s = lam * lnj / j;
                            PointState {
                                lame_pa: [lam / j, -s],
                                stress_pa: [s, s, s, 0.0, 0.0, 0.0],
                            }
                        }
                    }
                });
            }
        }
        rules.push(pts);
    }
    Ok(rules)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::mesh::TyreSection;
    use crate::fe::prestress::pressure_edges;

    fn coarse() -> Mesh2d {
        TyreSection {
            tread_element_m: 0.03,
            sidewall_elements: 3,
            tread_thickness_m: 0.010,
            ..Default::default()
        }
        .mesh()
        .unwrap()
    }

    /// R(u) by central differences against the tangent, in and away from
    /// the undeformed state.
    #[test]
    fn tangent_is_the_derivative_of_the_residual() {
        let mesh = coarse();
        let edges = pressure_edges(&mesh).unwrap();
        let pb = Axisymmetric::new(&mesh, &edges).unwrap();
        let nn = mesh.node_count();
        let p = 2e5;
        for scale in [0.0, 2e-3] {
            let u: Vec<[f64; 2]> = (0..nn)
                .map(|i| {
                    if mesh.clamped[i] {
                        [0.0, 0.0]
                    } else {
                        let x = i as f64;
                        [scale * (0.37 * x).sin(), scale * (0.71 * x).cos()]
                    }
                })
                .collect();
            let (_, k, _) = pb.residual_and_tangent(&u, p).unwrap();
            let kd = pb.pattern.to_dense(&k);
            let v: Vec<f64> = (0..pb.count).map(|i| (1.3 * i as f64).sin()).collect();
            let kv: Vec<f64> = (0..pb.count)
                .map(|i| (0..pb.count).map(|j| kd[i * pb.count + j] * v[j]).sum())
                .collect();
            let eps = 1e-8;
            let dv = pb.nodal_of(&v);
            let shifted = |s: f64| -> Vec<[f64; 2]> {
                u.iter()
                    .zip(&dv)
                    .map(|(a, b)| [a[0] + s * b[0], a[1] + s * b[1]])
                    .collect()
            };
            let (rp, _, _) = pb.residual_and_tangent(&shifted(eps), p).unwrap();
            let (rm, _, _) = pb.residual_and_tangent(&shifted(-eps), p).unwrap();
            let err: f64 = rp
                .iter()
                .zip(&rm)
                .zip(&kv)
                .map(|((a, b), c)| ((a - b) / (2.0 * eps) - c).powi(2))
                .sum::<f64>()
                .sqrt();
            let nrm: f64 = kv.iter().map(|a| a * a).sum::<f64>().sqrt();
            assert!(
                err / nrm < 1e-7,
                "scale {scale}: relative error {}",
                err / nrm
            );
        }
    }

    /// Newton converges quadratically (the tangent is exact) and the
    /// hyperelastic state does not depend on the load path.
    #[test]
    fn newton_converges_quadratically_and_path_independently() {
        let mesh = coarse();
        let edges = pressure_edges(&mesh).unwrap();
        let pb = Axisymmetric::new(&mesh, &edges).unwrap();
        let solve = |steps: usize| {
            pb.solve_nonlinear(
                2e5,
                &PrestressOptions {
                    load_steps: steps,
                    ..PrestressOptions::default()
                },
            )
            .unwrap()
        };
        let a = solve(2);
        for s in &a.steps {
            println!("{:.3e} Pa: residuals {:?}", s.pressure_pa, s.residuals);
            for w in s.residuals.windows(2) {
                if w[0] < 1e-2 && w[1] > 1e-11 {
                    assert!(
                        w[1] < 10.0 * w[0] * w[0],
                        "not quadratic: {:?}",
                        s.residuals
                    );
                }
            }
            assert!(s.residuals.len() <= 8, "{:?}", s.residuals);
        }
        let b = solve(8);
        let (mut d, mut n) = (0.0f64, 0.0f64);
        for (x, y) in a.displacement.iter().zip(&b.displacement) {
            d = d.max((x[0] - y[0]).abs().max((x[1] - y[1]).abs()));
            n = n.max(x[0].abs().max(x[1].abs()));
        }
        assert!(d < 1e-9 * n, "2 vs 8 load steps: {d} of {n}");
    }
}
