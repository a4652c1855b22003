//! Inflation pre-stress of the FE model (docs/prestress.md §5.1): the free
//! thin ring against its closed form, rigid-body modes at every pressure, a
//! tensioned strip, dλ/dp against finite differences, periodic = full, the
//! closed cavity's symmetric load stiffness, and linear vs nonlinear.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

use tyrefit::fe::gmsh;
use tyrefit::fe::harmonic::HarmonicModel;
use tyrefit::fe::{Material, Mesh2d, Mode, PrestressMethod, PrestressOptions, PrestressState};

const R_MEAN: f64 = 0.275;
const H: f64 = 0.01;
const B: f64 = 0.01;
const E: f64 = 80e6;
const RHO: f64 = 1100.0;

fn ring_material() -> Material {
    Material {
        young_pa: E,
        poisson: 0.3,
        density_kg_m3: RHO,
    }
}

/// Gmsh 4.1 ASCII of a 9-node mesh: one surface group "ring", the
/// `pressure_edges` as line group "inner", the `load_edges` as "tread".
fn to_msh(mesh: &Mesh2d) -> String {
    let mut s = String::new();
    s.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    s.push_str(
        "$PhysicalNames\n3\n1 1 \"inner\"\n1 2 \"tread\"\n2 3 \"ring\"\n$EndPhysicalNames\n",
    );
    s.push_str("$Entities\n0 2 1 0\n");
    s.push_str("1 0 0 0 1 1 0 1 1 0\n2 0 0 0 1 1 0 1 2 0\n1 0 0 0 1 1 0 1 3 0\n$EndEntities\n");
    let nn = mesh.nodes.len();
    let _ = writeln!(s, "$Nodes\n1 {nn} 1 {nn}\n2 1 0 {nn}");
    for i in 0..nn {
        let _ = writeln!(s, "{}", i + 1);
    }
    for x in &mesh.nodes {
        let _ = writeln!(s, "{:.17e} {:.17e} 0", x[0], x[1]);
    }
    s.push_str("$EndNodes\n");
    let ne = mesh.elements.len();
    let (ni, nt) = (mesh.pressure_edges.len(), mesh.load_edges.len());
    let total = ne + ni + nt;
    let _ = writeln!(s, "$Elements\n3 {total} 1 {total}");
    // Gmsh node k of a 9-node quad is tensor node g[k]
    let g = [0, 2, 8, 6, 1, 5, 7, 3, 4];
    let mut tag = 1;
    let _ = writeln!(s, "2 1 10 {ne}");
    for e in &mesh.elements {
        let ids: Vec<String> = g.iter().map(|&t| (e[t] + 1).to_string()).collect();
        let _ = writeln!(s, "{tag} {}", ids.join(" "));
        tag += 1;
    }
    for (entity, edges) in [(1, &mesh.pressure_edges), (2, &mesh.load_edges)] {
        let _ = writeln!(s, "1 {entity} 8 {}", edges.len());
        for l in edges {
            let _ = writeln!(s, "{tag} {} {} {}", l[0] + 1, l[2] + 1, l[1] + 1);
            tag += 1;
        }
    }
    s.push_str("$EndElements\n");
    s
}

/// The free thin ring: 10 mm × 10 mm at mean radius 0.275 m, `nr × nz`
/// 9-node elements, read back from Gmsh (pressure group "inner").
fn ring(nr: usize, nz: usize) -> Mesh2d {
    let m = Mesh2d::rectangle(
        2,
        R_MEAN - H / 2.0,
        R_MEAN + H / 2.0,
        -B / 2.0,
        B / 2.0,
        nr,
        nz,
        ring_material(),
    );
    let text = to_msh(&m);
    let g = gmsh::parse_free(
        &text,
        Path::new("ring.msh"),
        ring_material(),
        &BTreeMap::new(),
        2,
    )
    .unwrap();
    assert!(!g.mesh.clamped.iter().any(|c| *c));
    assert_eq!(g.mesh.pressure_edges.len(), nz);
    g.mesh
}

/// SPEC §5.1 free thin ring (beam theory, per radian, modes W cos nθ,
/// V sin nθ): the lower eigenvalue of the 2×2 K, M (finite EA), in Hz.
fn ring_beam_hz(n: f64, p: f64, with_l: bool) -> f64 {
    let (ea, ei, rho_a) = (E * B * H, E * B * H.powi(3) / 12.0, RHO * B * H);
    let (r, q) = (R_MEAN, p * B);
    let (k11, k12, k22) = if with_l {
        (
            ea / r + ei * (n * n - 1.0).powi(2) / r.powi(3) + q * n * n,
            ea * n / r + q * n,
            ea * n * n / r + q * n * n,
        )
    } else {
        (
            ea / r + ei * (n * n - 1.0).powi(2) / r.powi(3) + q * (1.0 + n * n),
            ea * n / r + q * 2.0 * n,
            ea * n * n / r + q * (1.0 + n * n),
        )
    };
    let m = rho_a * r;
    let (tr, det) = (k11 + k22, k11 * k22 - k12 * k12);
    let lam = (tr - (tr * tr - 4.0 * det).sqrt()) / 2.0 / m;
    lam.sqrt() / (2.0 * PI)
}

/// SPEC §5.1's EA → ∞ closed form, Hz.
fn ring_inextensional_hz(n: f64, p: f64, with_l: bool) -> f64 {
    let (ei, rho_a) = (E * B * H.powi(3) / 12.0, RHO * B * H);
    let n0 = p * B * R_MEAN;
    let r2 = R_MEAN * R_MEAN;
    let pressure = if with_l {
        n * n * (n * n - 1.0)
    } else {
        (n * n - 1.0).powi(2)
    };
    let w2 = (ei * n * n * (n * n - 1.0).powi(2) / (r2 * r2) + n0 / r2 * pressure)
        / (rho_a * (n * n + 1.0));
    w2.sqrt() / (2.0 * PI)
}

/// Lowest in-plane (u_z share < ½) mode of order n.
fn in_plane(modes: &[Mode]) -> f64 {
    modes.iter().find(|m| m.share_z < 0.5).unwrap().frequency_hz
}

fn state(mesh: &Mesh2d, p: f64, method: PrestressMethod) -> PrestressState {
    PrestressState::solve(
        mesh,
        p,
        &PrestressOptions {
            method,
            ..PrestressOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn free_thin_ring_flexural_frequencies_follow_the_closed_form() {
    // the table of SPEC §5.1, to its printed digits: it is the 2×2 beam
    // problem with finite EA (the EA → ∞ form is within 0.6 % of it)
    let table = [
        (0.0, [4.40, 12.43, 23.84, 56.56, 4.40]),
        (1e5, [44.95, 78.53, 111.21, 178.00, 38.66]),
        (2e5, [63.30, 110.21, 155.32, 245.19, 53.96]),
        (3e5, [77.32, 134.52, 189.32, 297.50, 65.40]),
    ];
    for (p, row) in table {
        for (i, n) in [2.0, 3.0, 4.0, 6.0].iter().enumerate() {
            let f = ring_beam_hz(*n, p, true);
            assert!((f - row[i]).abs() < 0.006, "table p = {p}, n = {n}: {f}");
            let g = ring_inextensional_hz(*n, p, true);
            assert!((g / f - 1.0).abs() < 0.006, "EA → ∞, p = {p}, n = {n}: {g}");
        }
        let f = ring_beam_hz(2.0, p, false);
        assert!((f - row[4]).abs() < 0.006, "table without L, p = {p}: {f}");
        // (without L, q(1 + n²) approaches EA/R at 3 bar and EA → ∞ is 3 % off)
    }
    let mesh = ring(2, 2);
    for method in [PrestressMethod::Linear, PrestressMethod::Nonlinear] {
        for p in [0.0, 1e5, 2e5, 3e5] {
            let st = (p > 0.0).then(|| state(&mesh, p, method));
            let mut h = HarmonicModel::new(&mesh).unwrap();
            if let Some(s) = &st {
                h = h.with_prestress(s).unwrap();
            }
            let mut line = format!("{} p = {:.0} bar:", method.name(), p / 1e5);
            for n in 2..=6 {
                let f = in_plane(&h.modes(n, 6).unwrap());
                let beam = ring_beam_hz(n as f64, p, true);
                let _ = write!(
                    line,
                    " n={n} {f:.3} ({beam:.3}, {:+.2} %)",
                    100.0 * (f / beam - 1.0)
                );
            }
            println!("{line}");
        }
    }
}

fn assert_within(f: f64, reference: f64, tol: f64, what: &str) {
    assert!(
        (f / reference - 1.0).abs() < tol,
        "{what}: {f} vs {reference} ({:+.2} %)",
        100.0 * (f / reference - 1.0)
    );
}

#[test]
fn free_thin_ring_within_three_percent_and_rigid_modes_at_zero_hz() {
    let mesh = ring(2, 2);
    for method in [PrestressMethod::Linear, PrestressMethod::Nonlinear] {
        for p in [1e5, 2e5, 3e5] {
            let st = state(&mesh, p, method);
            let h = HarmonicModel::new(&mesh)
                .unwrap()
                .with_prestress(&st)
                .unwrap();
            // the inner face ends at the free corners: an open surface
            assert!(!h.is_symmetric());
            let what = format!("{} p = {p} Pa", method.name());
            let f2 = in_plane(&h.modes(2, 6).unwrap());
            for n in 2..=6 {
                let f = in_plane(&h.modes(n, 6).unwrap());
                assert_within(
                    f,
                    ring_beam_hz(n as f64, p, true),
                    0.03,
                    &format!("{what}, n = {n}"),
                );
            }
            // n = 0: rotation about the axis and axial translation; n = 1:
            // in-plane translation and out-of-plane tilt
            for n in [0, 1] {
                let m = h.modes(n, 3).unwrap();
                assert!(
                    m[0].frequency_hz < 0.01 && m[1].frequency_hz < 0.01,
                    "{what}, n = {n}: rigid modes at {} and {} Hz",
                    m[0].frequency_hz,
                    m[1].frequency_hz
                );
                assert!(m[2].frequency_hz > f2, "{what}, n = {n}: {:?}", m[2]);
            }
            // without L the rigid rotation is not free: √(p/(ρhR))/2π, and
            // n = 2 takes SPEC's without-L value (closed forms of the
            // undeformed ring: 3 % for the linear state, 5 % for the
            // nonlinear one, whose ring has grown by up to 10 % in radius)
            let tol = if method == PrestressMethod::Linear {
                0.03
            } else {
                0.05
            };
            let no_l = st.without_load_stiffness();
            let h0 = HarmonicModel::new(&mesh)
                .unwrap()
                .with_prestress(&no_l)
                .unwrap();
            let m0 = h0.modes(0, 4).unwrap();
            let rot = m0.iter().find(|m| m.share_theta > 0.9).unwrap();
            let closed = (p / (RHO * H * R_MEAN)).sqrt() / (2.0 * PI);
            assert_within(
                rot.frequency_hz,
                closed,
                tol,
                &format!("{what}: rotation without L"),
            );
            let f = in_plane(&h0.modes(2, 6).unwrap());
            assert_within(
                f,
                ring_beam_hz(2.0, p, false),
                tol,
                &format!("{what}: n = 2 without L"),
            );
            // translation needs no L (its gradient is zero)
            assert!(h0.modes(1, 1).unwrap()[0].frequency_hz < 0.01);
        }
    }
}

#[test]
fn tensioned_pinned_strip_follows_the_euler_load() {
    // a strip of length L, depth d along r, at R = 1000 m (the hoop
    // curvature negligible), ν = 0, pinned at mid-depth at both ends; a
    // prescribed tension σ_zz = T/A; transverse (u_r) bending mode n = 0:
    // f₁(T)/f₁(0) = √(1 + T/P_E), P_E = π² E I / L²
    let (r0, d, len) = (1000.0, 0.02, 1.0);
    let mat = Material {
        young_pa: 80e6,
        poisson: 0.0,
        density_kg_m3: 1100.0,
    };
    let mut mesh = Mesh2d::rectangle(2, r0 - d / 2.0, r0 + d / 2.0, 0.0, len, 1, 20, mat);
    for (i, x) in mesh.nodes.iter().enumerate() {
        if (x[0] - r0).abs() < 1e-9 && (x[1].abs() < 1e-12 || (x[1] - len).abs() < 1e-12) {
            mesh.clamped[i] = true;
        }
    }
    assert_eq!(mesh.clamped.iter().filter(|c| **c).count(), 2);
    let bending = |h: &HarmonicModel| {
        h.modes(0, 6)
            .unwrap()
            .into_iter()
            .find(|m| m.share_r > 0.5)
            .unwrap()
            .frequency_hz
    };
    let f0 = bending(&HarmonicModel::new(&mesh).unwrap());
    // Euler–Bernoulli f₁ = (π/L)² √(EI/ρA) / 2π
    let eb = (PI / len).powi(2) * (80e6 * d * d / 12.0 / 1100.0).sqrt() / (2.0 * PI);
    assert_within(f0, eb, 0.005, "untensioned strip against Euler–Bernoulli");
    for t_over_pe in [0.5, 2.0, 8.0] {
        let sigma = t_over_pe * PI * PI * 80e6 * d * d / (12.0 * len * len);
        let st =
            PrestressState::prescribed(&mesh, |_, _| [0.0, 0.0, sigma, 0.0, 0.0, 0.0]).unwrap();
        let h = HarmonicModel::new(&mesh)
            .unwrap()
            .with_prestress(&st)
            .unwrap();
        let f = bending(&h);
        println!(
            "T/P_E = {t_over_pe}: f₁(T)/f₁(0) = {:.5}, √(1 + T/P_E) = {:.5}",
            f / f0,
            (1.0 + t_over_pe).sqrt()
        );
        assert_within(
            f / f0,
            (1.0f64 + t_over_pe).sqrt(),
            2e-3,
            &format!("T/P_E = {t_over_pe}"),
        );
    }
}

/// The parametric 165/70R13 section, coarse (12 elements): beads clamped,
/// the inner face from bead to bead loaded (a closed cavity).
fn coarse_tyre() -> Mesh2d {
    tyrefit::fe::TyreSection {
        tread_element_m: 0.03,
        sidewall_elements: 3,
        tread_thickness_m: 0.010,
        ..Default::default()
    }
    .mesh()
    .unwrap()
}

fn lowest(h: &HarmonicModel, n: usize) -> (f64, Vec<f64>, Vec<f64>) {
    use tyrefit::fe::assembly::generalized_eigen_real;
    let (k, m) = h.dense_matrices(n).unwrap();
    let nd = h.dof_count();
    let (vals, vecs) = generalized_eigen_real(&k, &m, nd).unwrap();
    (vals[0], vecs[..nd].to_vec(), m)
}

#[test]
fn eigenvalue_derivative_is_the_rayleigh_quotient_of_the_prestress_stiffness() {
    let mesh = coarse_tyre();
    let lin = |p: f64| state(&mesh, p, PrestressMethod::Linear);
    for n in [0usize, 2, 5] {
        for p0 in [0.0, 2e5] {
            let dp = 500.0;
            let lam = |p: f64| -> f64 {
                if p == 0.0 {
                    lowest(&HarmonicModel::new(&mesh).unwrap(), n).0
                } else {
                    let s = lin(p);
                    lowest(
                        &HarmonicModel::new(&mesh)
                            .unwrap()
                            .with_prestress(&s)
                            .unwrap(),
                        n,
                    )
                    .0
                }
            };
            let fd = if p0 == 0.0 {
                (-3.0 * lam(0.0) + 4.0 * lam(dp) - lam(2.0 * dp)) / (2.0 * dp)
            } else {
                (lam(p0 + dp) - lam(p0 - dp)) / (2.0 * dp)
            };
            // φ at p0 (M-normalised), K_σ₁ − L₁ from a state at 1 bar
            let s1 = lin(1e5);
            let h1 = HarmonicModel::new(&mesh)
                .unwrap()
                .with_prestress(&s1)
                .unwrap();
            let a: Vec<f64> = h1
                .dense_prestress_stiffness(n)
                .unwrap()
                .iter()
                .map(|v| v / 1e5)
                .collect();
            let s0 = (p0 > 0.0).then(|| lin(p0));
            let mut h0 = HarmonicModel::new(&mesh).unwrap();
            if let Some(s) = &s0 {
                h0 = h0.with_prestress(s).unwrap();
            }
            let (_, phi, _) = lowest(&h0, n);
            let nd = phi.len();
            let mut q = 0.0;
            for i in 0..nd {
                for j in 0..nd {
                    q += phi[i] * a[i * nd + j] * phi[j];
                }
            }
            println!("n = {n}, p = {p0} Pa: dλ/dp by differences {fd:.6e}, φᵀ(K_σ₁ − L₁)φ {q:.6e}");
            assert!(
                (fd / q - 1.0).abs() < 1e-5,
                "n = {n}, p = {p0}: {fd} vs {q}"
            );
        }
    }
}

#[test]
fn linear_and_nonlinear_agree_as_the_pressure_vanishes() {
    let norm = |u: &[[f64; 2]]| {
        u.iter()
            .map(|x| x[0] * x[0] + x[1] * x[1])
            .sum::<f64>()
            .sqrt()
    };
    // the static states differ at O(p) (tyre section)
    let mesh = coarse_tyre();
    let mut diffs = Vec::new();
    for p in [1e3, 2e3, 4e3] {
        let a = state(&mesh, p, PrestressMethod::Linear);
        let b = state(&mesh, p, PrestressMethod::Nonlinear);
        let d: Vec<[f64; 2]> = a
            .displacement_m
            .iter()
            .zip(&b.displacement_m)
            .map(|(x, y)| [x[0] - y[0], x[1] - y[1]])
            .collect();
        let rel = norm(&d) / norm(&a.displacement_m);
        println!("tyre, p = {p} Pa: static ‖u_nl − u_lin‖/‖u_lin‖ = {rel:.4e}");
        diffs.push(rel);
    }
    for w in diffs.windows(2) {
        let ratio = w[1] / w[0];
        assert!(
            (ratio - 2.0).abs() < 0.05,
            "static difference ratio {ratio}"
        );
    }
    // the eigenvalue shifts: the nonlinear tangent adds the O(p) change of
    // the material stiffness with the deformation (K_u: the inflated
    // geometry, the tangent moduli at the stress), which the linear
    // pre-stress omits. For a thin ring the hoop force dominates and the two
    // slopes agree as p → 0; for the tyre section they do not (printed).
    // λ of the lowest in-plane mode of order n
    let lam = |mesh: &Mesh2d, n: usize, s: Option<&PrestressState>| {
        let mut h = HarmonicModel::new(mesh).unwrap();
        if let Some(s) = s {
            h = h.with_prestress(s).unwrap();
        }
        (2.0 * PI * in_plane(&h.modes(n, 6).unwrap())).powi(2)
    };
    let shift = |mesh: &Mesh2d, n: usize, p: f64| -> (f64, f64) {
        let l0 = lam(mesh, n, None);
        let a = state(mesh, p, PrestressMethod::Linear);
        let b = state(mesh, p, PrestressMethod::Nonlinear);
        (lam(mesh, n, Some(&a)) - l0, lam(mesh, n, Some(&b)) - l0)
    };
    let (a, b) = shift(&mesh, 2, 1e3);
    // the same nonlinear state with the linear material's moduli: what is
    // left is the inflated geometry's share
    let mut g = state(&mesh, 1e3, PrestressMethod::Nonlinear);
    let (l, gm) = mesh.materials[0].isotropic().expect("isotropic").lame();
    for e in &mut g.elements {
        e.full.iter_mut().for_each(|p| p.lame_pa = [0.0, gm]);
        e.reduced.iter_mut().for_each(|p| p.lame_pa = [l, 0.0]);
    }
    let c = lam(&mesh, 2, Some(&g)) - lam(&mesh, 2, None);
    println!(
        "tyre, n = 2, p = 1 kPa: shift linear {a:.5e}, nonlinear {b:.5e} ({:+.2} %), nonlinear geometry with the linear moduli {c:.5e} ({:+.2} %)",
        100.0 * (b / a - 1.0),
        100.0 * (c / a - 1.0)
    );
    // thin ring: the O(p) change of the bending term by the hoop strain
    // ε = pR/(Eh) (R' = R(1 + ε), h' and b' by −νε, ρA' = ρA/(1 + ε)):
    // δλ/Δλ_lin ≈ −(3 + 4ν)(h²/12)(n² − 1)/R², independent of p
    let ring = ring(2, 2);
    for n in 2..=6 {
        let (a1, b1) = shift(&ring, n, 1e3);
        let (a2, b2) = shift(&ring, n, 2e3);
        let (c1, c2) = (b1 / a1 - 1.0, b2 / a2 - 1.0);
        let beam = -(3.0 + 4.0 * 0.3) * H * H / 12.0 * (n * n - 1) as f64 / (R_MEAN * R_MEAN);
        println!(
            "thin ring, n = {n}: nonlinear/linear shift − 1 = {c1:+.3e} (1 kPa), {c2:+.3e} (2 kPa); beam estimate {beam:+.3e}"
        );
        // the beam estimate leaves out the neo-Hookean moduli's own change
        assert!(
            c1 / beam > 0.8 && c1 / beam < 1.5,
            "n = {n}: {c1} vs {beam}"
        );
        assert!((c2 - c1).abs() < 0.1 * c1.abs(), "n = {n}: {c1} then {c2}");
    }
}
