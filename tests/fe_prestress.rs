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

/// docs/prestress.md §5.1 free thin ring (beam theory, per radian, modes W cos nθ,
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

/// docs/prestress.md §5.1's EA → ∞ closed form, Hz.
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
    // the table of docs/prestress.md §5.1, to its printed digits: it is the 2×2 beam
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
                println!(
                    "{what}, n = {n}: rigid modes at {:.1e} and {:.1e} Hz, next {:.2} Hz",
                    m[0].frequency_hz, m[1].frequency_hz, m[2].frequency_hz
                );
                assert!(
                    m[0].frequency_hz < 0.01 && m[1].frequency_hz < 0.01,
                    "{what}, n = {n}: rigid modes at {} and {} Hz",
                    m[0].frequency_hz,
                    m[1].frequency_hz
                );
                assert!(m[2].frequency_hz > f2, "{what}, n = {n}: {:?}", m[2]);
            }
            // without L the rigid rotation is not free: √(p/(ρhR))/2π, and
            // n = 2 takes docs/prestress.md §5.1's without-L value (closed forms of the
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
    let (vals, vecs) = generalized_eigen_real(&k, &m, nd, faer::Par::Seq).unwrap();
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

const DIRECT: tyrefit::fe::SolveOptions = tyrefit::fe::SolveOptions {
    solver: tyrefit::fe::Solver::Direct,
    cutoff_factor: 2.5,
    parallelism: faer::Par::Seq,
};

fn rel(a: num_complex::Complex64, b: num_complex::Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn periodic_equals_full_with_prestress_on_24_sectors() {
    use tyrefit::fe::full::FullModel;
    use tyrefit::fe::periodic::PeriodicModel;
    use tyrefit::fe::{Damping, Patch};
    // a still coarser section (8 elements) keeps the full LU of 24 sectors cheap
    let mesh = tyrefit::fe::TyreSection {
        tread_element_m: 0.06,
        sidewall_elements: 2,
        tread_thickness_m: 0.010,
        ..Default::default()
    }
    .mesh()
    .unwrap();
    let st = state(&mesh, 2e5, PrestressMethod::Nonlinear);
    let drive = Patch::drive(0.02);
    let rec = Patch {
        theta_rad: 0.5,
        z_m: 0.01,
        radius_m: 0.02,
    };
    let d = Damping::default();
    let f = [60.0, 400.0];
    let p = PeriodicModel::new_prestressed(&mesh, 24, 2, Some(&st)).unwrap();
    let full = FullModel::new_prestressed(&mesh, 24, 2, Some(&st)).unwrap();
    println!(
        "periodic {} DOFs per harmonic, full {} DOFs",
        p.dof_count(),
        full.dof_count()
    );
    let a = p
        .receptance(&f, &drive, &[drive, rec], &d, &DIRECT)
        .unwrap();
    let b = full.receptance(&f, &drive, &[drive, rec], &d).unwrap();
    let unstressed = PeriodicModel::new(&mesh, 24, 2)
        .unwrap()
        .receptance(&f, &drive, &[drive], &d, &DIRECT)
        .unwrap();
    for r in 0..2 {
        for (i, fr) in f.iter().enumerate() {
            let e = rel(a.receptance[r][i], b.receptance[r][i]);
            assert!(e < 1e-8, "receiver {r}, {fr} Hz: {e:e}");
        }
    }
    // and the pre-stress changes the answer (a test that would pass without it is no test)
    for i in 0..f.len() {
        assert!(rel(unstressed.receptance[0][i], a.receptance[0][i]) > 0.05);
    }
}

#[test]
fn closed_cavity_load_stiffness_is_symmetric_and_an_open_one_is_not() {
    let asym = |k: &[f64], nd: usize| -> f64 {
        let mut d = 0.0f64;
        for i in 0..nd {
            for j in 0..nd {
                d = d.max((k[i * nd + j] - k[j * nd + i]).abs());
            }
        }
        d
    };
    let maxabs = |k: &[f64]| k.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    // L alone: (K_σ − L) − K_σ
    let l_of = |mesh: &Mesh2d, s: &PrestressState, n: usize| -> Vec<f64> {
        let with = HarmonicModel::new(mesh).unwrap().with_prestress(s).unwrap();
        let no_l = s.without_load_stiffness();
        let without = HarmonicModel::new(mesh)
            .unwrap()
            .with_prestress(&no_l)
            .unwrap();
        let a = with.dense_prestress_stiffness(n).unwrap();
        let b = without.dense_prestress_stiffness(n).unwrap();
        a.iter().zip(&b).map(|(x, y)| y - x).collect()
    };
    let tyre = coarse_tyre();
    for method in [PrestressMethod::Linear, PrestressMethod::Nonlinear] {
        let s = state(&tyre, 2e5, method);
        let h = HarmonicModel::new(&tyre)
            .unwrap()
            .with_prestress(&s)
            .unwrap();
        assert!(h.is_symmetric());
        let nd = h.dof_count();
        for n in [0usize, 1, 2, 7] {
            let l = l_of(&tyre, &s, n);
            let (k, _) = h.dense_matrices(n).unwrap();
            println!(
                "tyre {}, n = {n}: ‖L − Lᵀ‖/‖L‖ = {:.2e}, ‖K_T − K_Tᵀ‖/‖K_T‖ = {:.2e}",
                method.name(),
                asym(&l, nd) / maxabs(&l),
                asym(&k, nd) / maxabs(&k)
            );
            assert!(maxabs(&l) > 0.0);
            assert!(asym(&l, nd) < 1e-12 * maxabs(&l), "n = {n}");
            assert!(asym(&k, nd) < 1e-13 * maxabs(&k), "n = {n}");
        }
    }
    // a band clamped at z = −3 cm only, pressure on its inner face: the
    // surface ends at free nodes (z = +3 cm) and L is not symmetric there
    let mut band = Mesh2d::rectangle(2, 0.25, 0.262, -0.03, 0.03, 1, 3, ring_material());
    for (i, x) in band.nodes.iter().enumerate() {
        if (x[1] + 0.03).abs() < 1e-12 {
            band.clamped[i] = true;
        }
    }
    let s = state(&band, 1e5, PrestressMethod::Linear);
    let h = HarmonicModel::new(&band)
        .unwrap()
        .with_prestress(&s)
        .unwrap();
    assert!(!h.is_symmetric());
    let l = l_of(&band, &s, 2);
    let a = asym(&l, h.dof_count()) / maxabs(&l);
    println!("open band, n = 2: ‖L − Lᵀ‖/‖L‖ = {a:.2e}");
    assert!(a > 1e-3);
}

#[test]
fn open_pressure_surface_periodic_equals_full_and_modal_is_refused() {
    use tyrefit::fe::full::FullModel;
    use tyrefit::fe::periodic::PeriodicModel;
    use tyrefit::fe::{Damping, Patch, SolveOptions};
    let mut band = Mesh2d::rectangle(2, 0.25, 0.262, -0.03, 0.03, 1, 2, ring_material());
    for (i, x) in band.nodes.iter().enumerate() {
        if (x[1] + 0.03).abs() < 1e-12 {
            band.clamped[i] = true;
        }
    }
    let s = state(&band, 1e5, PrestressMethod::Nonlinear);
    let drive = Patch::drive(0.012);
    let rec = Patch {
        theta_rad: 0.7,
        z_m: 0.008,
        radius_m: 0.012,
    };
    let d = Damping::default();
    let f = [40.0, 250.0, 900.0];
    for n in [6usize, 7] {
        let p = PeriodicModel::new_prestressed(&band, n, 2, Some(&s)).unwrap();
        let full = FullModel::new_prestressed(&band, n, 2, Some(&s)).unwrap();
        let a = p
            .receptance(&f, &drive, &[drive, rec], &d, &DIRECT)
            .unwrap();
        let b = full.receptance(&f, &drive, &[drive, rec], &d).unwrap();
        for r in 0..2 {
            for (i, fr) in f.iter().enumerate() {
                let e = rel(a.receptance[r][i], b.receptance[r][i]);
                assert!(e < 1e-8, "N = {n}, receiver {r}, {fr} Hz: {e:e}");
            }
        }
        let e = p
            .receptance(&f, &drive, &[drive], &d, &SolveOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("direct solver"), "{e}");
    }
}

#[test]
fn periodic_modes_converge_to_harmonic_with_prestress() {
    use tyrefit::fe::periodic::PeriodicModel;
    let mesh = coarse_tyre();
    let st = state(&mesh, 2e5, PrestressMethod::Nonlinear);
    let h = HarmonicModel::new(&mesh)
        .unwrap()
        .with_prestress(&st)
        .unwrap();
    for k in [2usize, 4] {
        let fh = h.modes(k, 1).unwrap()[0].frequency_hz;
        let errs: Vec<f64> = [12usize, 24, 48]
            .iter()
            .map(|&n| {
                let p = PeriodicModel::new_prestressed(&mesh, n, 2, Some(&st)).unwrap();
                (p.modes(k, 1).unwrap()[0].frequency_hz - fh).abs() / fh
            })
            .collect();
        println!("k = {k}: harmonic {fh:.4} Hz, periodic relative errors {errs:?}");
        for w in errs.windows(2) {
            let rate = (w[0] / w[1]).log2();
            assert!(rate > 3.5, "k = {k}: convergence rate {rate}");
        }
    }
}

#[test]
fn hoop_force_balances_the_pressure() {
    // free ring: ∫σ_θθ dA = p × (loaded length × radius) on the base
    // configuration, exactly (the weak form with δu_r = 1)
    let mesh = ring(2, 2);
    for method in [PrestressMethod::Linear, PrestressMethod::Nonlinear] {
        let s = state(&mesh, 2e5, method);
        // p ∫ r dz along the loaded face of the base configuration
        let (gx, gw) = tyrefit::fe::element::gauss(3);
        let mut expected = 0.0;
        for e in &mesh.pressure_edges {
            for (&xi, &w) in gx.iter().zip(&gw) {
                let (n, d) = tyrefit::fe::element::lagrange_1d(2, xi);
                let (mut r, mut dz) = (0.0, 0.0);
                for (a, &node) in e.iter().enumerate() {
                    r += n[a] * s.coords_m[node][0];
                    dz += d[a] * s.coords_m[node][1];
                }
                expected += 2e5 * w * r * dz.abs();
            }
        }
        let got = s.hoop_force_n(&mesh);
        println!(
            "{}: hoop force {got:.6} N, p R_i b = {expected:.6} N",
            method.name()
        );
        assert!((got / expected - 1.0).abs() < 1e-9, "{got} vs {expected}");
    }
}

#[test]
fn a_vanishing_pressure_tends_to_the_unstressed_model() {
    use tyrefit::fe::periodic::PeriodicModel;
    use tyrefit::fe::{Damping, Patch};
    let mesh = coarse_tyre();
    let drive = Patch::drive(0.012);
    let f = [80.0, 300.0];
    let d = Damping::default();
    let base = PeriodicModel::new(&mesh, 12, 2)
        .unwrap()
        .receptance(&f, &drive, &[drive], &d, &DIRECT)
        .unwrap();
    for method in [PrestressMethod::Linear, PrestressMethod::Nonlinear] {
        let mut prev = f64::INFINITY;
        for p in [1.0, 1e-2] {
            let s = state(&mesh, p, method);
            let a = PeriodicModel::new_prestressed(&mesh, 12, 2, Some(&s))
                .unwrap()
                .receptance(&f, &drive, &[drive], &d, &DIRECT)
                .unwrap();
            let e = (0..f.len())
                .map(|i| rel(a.receptance[0][i], base.receptance[0][i]))
                .fold(0.0, f64::max);
            println!(
                "{} p = {p} Pa: largest relative change {e:.3e}",
                method.name()
            );
            assert!(e < 1e-4 * p.max(1e-2) && e < prev / 50.0);
            prev = e;
        }
    }
}

mod cli {
    use assert_cmd::Command;

    const COARSE: &str = r#"
name = "coarse test tyre"
[geometry]
rim_radius_m = 0.1651
section_width_m = 0.165
sidewall_height_m = 0.1155
tread_thickness_m = 0.010
[material]
young_pa = 80e6
poisson = 0.49
density_kg_m3 = 1100.0
[fe]
tread_element_m = 0.03
sidewall_elements = 3
sectors = 12
max_order = 12
harmonic_tolerance = 0.0
patch_radius_m = 0.012
"#;

    fn run(tyre: &str, extra: &[&str]) -> (String, String, String) {
        let dir = tempfile::tempdir().unwrap();
        let t = dir.path().join("t.toml");
        std::fs::write(&t, tyre).unwrap();
        let out = dir.path().join("fe.csv");
        let o = Command::cargo_bin("tyrefit")
            .unwrap()
            .args(["fe", "--tyre", t.to_str().unwrap(), "--method", "harmonic"])
            .args(["--freq", "50:450:100", "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let modes = std::fs::read_to_string(dir.path().join("fe.modes.csv")).unwrap_or_default();
        (
            std::fs::read_to_string(&out).unwrap(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
            modes,
        )
    }

    fn rows(csv: &str) -> Vec<&str> {
        csv.lines()
            .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
            .collect()
    }

    #[test]
    fn pressure_from_the_tyre_file_is_applied_and_recorded() {
        let inflated = format!("{COARSE}[rig]\npressure_pa = 2.0e5\n");
        let (csv, err, modes) = run(&inflated, &["--modes", "--modes-max-order", "1"]);
        assert!(csv.contains("# pressure_pa: 200000\n"), "{csv}");
        assert!(
            csv.contains("# pressure_source: [rig] pressure_pa of "),
            "{csv}"
        );
        assert!(csv.contains("# prestress: nonlinear (neo-Hookean"), "{csv}");
        assert!(err.contains("inflation pre-stress at 200000 Pa"), "{err}");
        assert!(modes.starts_with(
            "order,index,frequency_hz,share_r,share_theta,share_z,pressure_pa,prestress\n"
        ));
        assert!(
            modes.lines().nth(1).unwrap().ends_with(",200000,nonlinear"),
            "{modes}"
        );
        // --pressure-pa 0 is today's (unstressed) model exactly
        let (zero, _, _) = run(&inflated, &["--pressure-pa", "0"]);
        let (plain, _, _) = run(COARSE, &[]);
        assert!(zero.contains("# pressure_pa: 0\n") && zero.contains("# prestress: none"));
        assert_eq!(rows(&zero), rows(&plain));
        assert_ne!(rows(&csv), rows(&plain));
        // [fe] pressure_pa overrides [rig]; --prestress linear is recorded
        let fe_p = COARSE.replace("[fe]\n", "[fe]\npressure_pa = 1.0e5\n");
        let (lin, _, _) = run(
            &format!("{fe_p}[rig]\npressure_pa = 2.0e5\n"),
            &["--prestress", "linear"],
        );
        assert!(lin.contains("# pressure_pa: 100000\n") && lin.contains("# prestress: linear"));
        assert!(lin.contains("# pressure_source: [fe] pressure_pa of "));
    }

    #[test]
    fn bad_pressure_settings_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let t = dir.path().join("t.toml");
        let out = dir.path().join("fe.csv");
        let fe = |tyre: &str, extra: &[&str]| {
            std::fs::write(&t, tyre).unwrap();
            let o = Command::cargo_bin("tyrefit")
                .unwrap()
                .args(["fe", "--tyre", t.to_str().unwrap(), "--method", "harmonic"])
                .args(["--freq", "50:450:100", "--out", out.to_str().unwrap()])
                .args(extra)
                .output()
                .unwrap();
            assert_eq!(o.status.code(), Some(2));
            String::from_utf8_lossy(&o.stderr).into_owned()
        };
        let e = fe(COARSE, &["--pressure-pa", "-1"]);
        assert!(e.contains("--pressure-pa -1"), "{e}");
        let e = fe(
            &COARSE.replace("[fe]\n", "[fe]\nprestress = \"quadratic\"\n"),
            &[],
        );
        assert!(e.contains("[fe] prestress") && e.contains("t.toml"), "{e}");
        let e = fe(&COARSE.replace("[fe]\n", "[fe]\npressure_pa = -3\n"), &[]);
        assert!(e.contains("[fe] pressure_pa"), "{e}");
        assert!(!out.exists());
    }
}

#[test]
fn the_tyre_inflates_outward_with_a_tensioned_tread() {
    let mesh = coarse_tyre();
    // outer tread-centre node (largest r at z = 0)
    let centre = (0..mesh.node_count())
        .filter(|&i| mesh.nodes[i][1].abs() < 1e-9)
        .max_by(|&a, &b| mesh.nodes[a][0].total_cmp(&mesh.nodes[b][0]))
        .unwrap();
    for method in [PrestressMethod::Linear, PrestressMethod::Nonlinear] {
        let s = state(&mesh, 2e5, method);
        let u = s.displacement_m[centre];
        println!(
            "{}: tread centre moves {:.3} mm radially, {:.1e} mm axially; hoop force {:.0} N",
            method.name(),
            1e3 * u[0],
            1e3 * u[1],
            s.hoop_force_n(&mesh)
        );
        assert!(u[0] > 1e-3, "{}: {u:?}", method.name());
        // the symmetric section stays symmetric
        assert!(u[1].abs() < 1e-9 * u[0]);
        assert!(s.hoop_force_n(&mesh) > 0.0);
    }
}

#[test]
fn linear_stress_of_a_free_ring_is_lames_thick_cylinder() {
    // internal pressure on an open-ended cylinder: σ_rr = A − B/r²,
    // σ_θθ = A + B/r², σ_zz = σ_rz = 0 (exact for free ends), A = p a²/(b² − a²),
    // B = p a² b²/(b² − a²); the Cauchy stress at the Gauss points against it
    let p = 2e5;
    let (a, b) = (R_MEAN - H / 2.0, R_MEAN + H / 2.0);
    let big_a = p * a * a / (b * b - a * a);
    let big_b = big_a * b * b;
    let mut prev = f64::INFINITY;
    for nr in [1usize, 2, 4] {
        let mesh = ring(nr, 2);
        let s = state(&mesh, p, PrestressMethod::Linear);
        let (gx, _) = tyrefit::fe::element::gauss(3);
        let mut err = 0.0f64;
        for e in 0..mesh.elements.len() {
            let sig = s.cauchy_stress(&mesh, e).unwrap();
            let x = mesh.element_coords(e);
            let mut k = 0;
            for &xi in &gx {
                for &eta in &gx {
                    let (nx, _) = tyrefit::fe::element::lagrange_1d(2, xi);
                    let (ny, _) = tyrefit::fe::element::lagrange_1d(2, eta);
                    let mut r = 0.0;
                    for j in 0..3 {
                        for i in 0..3 {
                            r += nx[i] * ny[j] * x[3 * j + i][0];
                        }
                    }
                    let exact = [
                        big_a - big_b / (r * r),
                        big_a + big_b / (r * r),
                        0.0,
                        0.0,
                        0.0,
                        0.0,
                    ];
                    for c in 0..6 {
                        err = err.max((sig[k][c] - exact[c]).abs());
                    }
                    k += 1;
                }
            }
        }
        let rel = err / (big_a + big_b / (a * a));
        println!(
            "{nr} element(s) through the thickness: largest stress error {:.3e} of σ_θθ(a)",
            rel
        );
        // second order in the element size (quadratic elements)
        assert!(rel < prev / 3.5, "{nr}: {rel} after {prev}");
        prev = rel;
    }
    assert!(prev < 5e-5);
}

#[test]
#[allow(clippy::needless_range_loop)] // tensor index algebra
fn sector_initial_stress_stiffness_equals_the_cartesian_one() {
    // K_σ = ∫ Σ_i ∇u_ik σ_kl ∇u_il dV in Cartesian components, with ∇u of
    // u_xyz = Q(θ) u_rθz by finite differences in (ξ, η, ζ) and the Cartesian
    // Jacobian — independent of the cylindrical gradient (its −u_θ/r, u_r/r
    // connection terms) that the sector kernel uses. A full stress tensor.
    use tyrefit::fe::element::{gauss, lagrange_1d};
    use tyrefit::fe::geometric::{sector_tangent, ElementState, Parts, PointState};
    let (p, pt, h) = (2usize, 2usize, 0.3);
    let coords: Vec<[f64; 2]> = (0..9)
        .map(|k| {
            let (u, v) = ((k % 3) as f64 / 2.0, (k / 3) as f64 / 2.0);
            [
                0.25 + 0.02 * u + 0.004 * v * v,
                -0.01 + 0.03 * v + 0.003 * u * u,
            ]
        })
        .collect();
    let sig_cyl = [3.0e5, 5.0e6, -1.0e6, 4.0e5, -2.0e5, 7.0e5];
    let st = ElementState {
        full: vec![
            PointState {
                lame_pa: [0.0, 0.0],
                stress_pa: sig_cyl,
            };
            9
        ],
        reduced: vec![
            PointState {
                lame_pa: [0.0, 0.0],
                stress_pa: [0.0; 6],
            };
            4
        ],
    };
    let k = sector_tangent(p, pt, &coords, &st, h, Parts::GEOMETRIC).unwrap();
    let nd = 81;
    // shape functions of the swept element and the mapping
    let shape = |xi: f64, eta: f64, zeta: f64| -> Vec<f64> {
        let (a, _) = lagrange_1d(2, xi);
        let (b, _) = lagrange_1d(2, eta);
        let (c, _) = lagrange_1d(2, zeta);
        let mut n = vec![0.0; 27];
        for t in 0..3 {
            for j in 0..3 {
                for i in 0..3 {
                    n[t * 9 + j * 3 + i] = a[i] * b[j] * c[t];
                }
            }
        }
        n
    };
    let position = |q: [f64; 3]| -> [f64; 3] {
        let (a, _) = lagrange_1d(2, q[0]);
        let (b, _) = lagrange_1d(2, q[1]);
        let (mut r, mut z) = (0.0, 0.0);
        for j in 0..3 {
            for i in 0..3 {
                r += a[i] * b[j] * coords[3 * j + i][0];
                z += a[i] * b[j] * coords[3 * j + i][1];
            }
        }
        let th = h * (q[2] + 1.0) / 2.0;
        [r * th.cos(), r * th.sin(), z]
    };
    // Cartesian displacement of unit DOF d (node d/3, cylindrical component d%3)
    let displacement = |d: usize, q: [f64; 3]| -> [f64; 3] {
        let n = shape(q[0], q[1], q[2]);
        let th = h * (q[2] + 1.0) / 2.0;
        let v = n[d / 3];
        let (c, s) = (th.cos(), th.sin());
        match d % 3 {
            0 => [v * c, v * s, 0.0],
            1 => [-v * s, v * c, 0.0],
            _ => [0.0, 0.0, v],
        }
    };
    let fd = |f: &dyn Fn([f64; 3]) -> [f64; 3], q: [f64; 3]| -> [[f64; 3]; 3] {
        // m[i][j] = ∂f_i/∂q_j
        let e = 1e-5;
        let mut m = [[0.0; 3]; 3];
        for j in 0..3 {
            let (mut a, mut b) = (q, q);
            a[j] += e;
            b[j] -= e;
            let (fa, fb) = (f(a), f(b));
            for i in 0..3 {
                m[i][j] = (fa[i] - fb[i]) / (2.0 * e);
            }
        }
        m
    };
    let inv3 = |m: [[f64; 3]; 3]| -> ([[f64; 3]; 3], f64) {
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        let mut o = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                let (a, b) = ((j + 1) % 3, (j + 2) % 3);
                let (c, d) = ((i + 1) % 3, (i + 2) % 3);
                o[i][j] = (m[a][c] * m[b][d] - m[a][d] * m[b][c]) / det;
            }
        }
        (o, det)
    };
    let s3 = [
        [sig_cyl[0], sig_cyl[3], sig_cyl[5]],
        [sig_cyl[3], sig_cyl[1], sig_cyl[4]],
        [sig_cyl[5], sig_cyl[4], sig_cyl[2]],
    ];
    let (gx, gw) = gauss(3);
    let mut kc = vec![0.0; nd * nd];
    for (ix, &xi) in gx.iter().enumerate() {
        for (iy, &eta) in gx.iter().enumerate() {
            for (it, &zeta) in gx.iter().enumerate() {
                let q = [xi, eta, zeta];
                let jac = fd(&position, q); // ∂x/∂q
                let (jinv, det) = inv3(jac); // ∂q/∂x
                let th = h * (zeta + 1.0) / 2.0;
                let (c, s) = (th.cos(), th.sin());
                let qm = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
                // σ_xyz = Q σ Qᵀ
                let mut sx = [[0.0; 3]; 3];
                for i in 0..3 {
                    for j in 0..3 {
                        for k in 0..3 {
                            for l in 0..3 {
                                sx[i][j] += qm[i][k] * s3[k][l] * qm[j][l];
                            }
                        }
                    }
                }
                let grads: Vec<[[f64; 3]; 3]> = (0..nd)
                    .map(|d| {
                        let gq = fd(&|q| displacement(d, q), q);
                        let mut g = [[0.0; 3]; 3];
                        for i in 0..3 {
                            for kk in 0..3 {
                                for j in 0..3 {
                                    g[i][kk] += gq[i][j] * jinv[j][kk];
                                }
                            }
                        }
                        g
                    })
                    .collect();
                let w = gw[ix] * gw[iy] * gw[it] * det.abs();
                for a in 0..nd {
                    for b in 0..nd {
                        let mut v = 0.0;
                        for i in 0..3 {
                            for kk in 0..3 {
                                for l in 0..3 {
                                    v += grads[a][i][kk] * sx[kk][l] * grads[b][i][l];
                                }
                            }
                        }
                        kc[a * nd + b] += w * v;
                    }
                }
            }
        }
    }
    assert!(kc.iter().all(|x| x.is_finite()));
    let scale = k.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let err = k
        .iter()
        .zip(&kc)
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    println!(
        "sector K_σ: cylindrical vs Cartesian, largest difference {:.2e} of {scale:.3e}",
        err / scale
    );
    assert!(err < 1e-6 * scale, "{} of {scale}", err);
}

#[test]
#[allow(clippy::needless_range_loop)] // tensor index algebra
fn sector_load_stiffness_is_the_derivative_of_the_cartesian_follower_load() {
    // f_A = ∫ N_A Qᵀ (x_ξ × x_ζ) dξ dζ (unit pressure) on a surface swept
    // from a curved edge over a sector, x = X + Q(θ) Σ N_B u_B (cylindrical
    // nodal DOFs), all in Cartesian components with finite differences;
    // its derivative by u against the kernel's L
    use tyrefit::fe::element::{gauss, lagrange_1d};
    use tyrefit::fe::geometric::sector_edge_load_stiffness;
    let (pt, h) = (2usize, 0.4);
    let edge = [[0.25, 0.0], [0.262, 0.02], [0.266, 0.045]];
    let sign = -1.0;
    let l = sector_edge_load_stiffness(2, pt, &edge, sign, h);
    let nd = 27;
    let load = |u: &[f64]| -> Vec<f64> {
        let surface = |xi: f64, zeta: f64| -> [f64; 3] {
            let (a, _) = lagrange_1d(2, xi);
            let (c, _) = lagrange_1d(pt, zeta);
            let th = h * (zeta + 1.0) / 2.0;
            let (cs, sn) = (th.cos(), th.sin());
            let (mut r, mut z, mut ur, mut ut, mut uz) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for i in 0..3 {
                r += a[i] * edge[i][0];
                z += a[i] * edge[i][1];
                for t in 0..=pt {
                    let node = t * 3 + i;
                    let n = a[i] * c[t];
                    ur += n * u[3 * node];
                    ut += n * u[3 * node + 1];
                    uz += n * u[3 * node + 2];
                }
            }
            [
                r * cs + ur * cs - ut * sn,
                r * sn + ur * sn + ut * cs,
                z + uz,
            ]
        };
        let (gx, gw) = gauss(5);
        let e = 1e-5;
        let mut f = vec![0.0; nd];
        for (q, &xi) in gx.iter().enumerate() {
            for (t, &zeta) in gx.iter().enumerate() {
                let d = |a: [f64; 3], b: [f64; 3]| {
                    [
                        (a[0] - b[0]) / (2.0 * e),
                        (a[1] - b[1]) / (2.0 * e),
                        (a[2] - b[2]) / (2.0 * e),
                    ]
                };
                let xx = d(surface(xi + e, zeta), surface(xi - e, zeta));
                let xz = d(surface(xi, zeta + e), surface(xi, zeta - e));
                let nrm = [
                    xx[1] * xz[2] - xx[2] * xz[1],
                    xx[2] * xz[0] - xx[0] * xz[2],
                    xx[0] * xz[1] - xx[1] * xz[0],
                ];
                let th = h * (zeta + 1.0) / 2.0;
                let (cs, sn) = (th.cos(), th.sin());
                // to the local cylindrical frame
                let loc = [
                    cs * nrm[0] + sn * nrm[1],
                    -sn * nrm[0] + cs * nrm[1],
                    nrm[2],
                ];
                let (a, _) = lagrange_1d(2, xi);
                let (c, _) = lagrange_1d(pt, zeta);
                for i in 0..3 {
                    for tt in 0..=pt {
                        let node = tt * 3 + i;
                        for comp in 0..3 {
                            f[3 * node + comp] += sign * gw[q] * gw[t] * a[i] * c[tt] * loc[comp];
                        }
                    }
                }
            }
        }
        f
    };
    let mut err = 0.0f64;
    let scale = l.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    // L is the derivative at u = 0 (the kernel's base configuration); the
    // load is quadratic in u, so central differences are exact for any step
    let eps = 1e-2;
    for b in 0..nd {
        let mut up = vec![0.0; nd];
        let mut um = vec![0.0; nd];
        up[b] = eps;
        um[b] = -eps;
        let (fp, fm) = (load(&up), load(&um));
        for a in 0..nd {
            let fd = (fp[a] - fm[a]) / (2.0 * eps);
            err = err.max((fd - l[a * nd + b]).abs());
        }
    }
    println!("sector L: kernel vs derivative of the Cartesian follower load, largest difference {:.2e} of {scale:.3e}", err / scale);
    assert!(err.is_finite() && err < 1e-7 * scale, "{err} of {scale}");
}
