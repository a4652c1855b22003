//! The harmonic (semi-analytical) model: NAFEMS free ring, rigid-body modes,
//! convergence, and the locking test at ν = 0.49 (quadratic vs bilinear).

use faer::linalg::solvers::Solve;
use faer::Mat;
use tyrefit::fe::element::Integration;
use tyrefit::fe::harmonic::HarmonicModel;
use tyrefit::fe::{Material, Mesh2d, Mode};

fn steel() -> Material {
    Material {
        young_pa: 200e9,
        poisson: 0.3,
        density_kg_m3: 8000.0,
    }
}

/// Lowest in-plane (u_z share < 1/2) and out-of-plane modes of order n.
fn split(modes: &[Mode]) -> (f64, f64) {
    let inp = modes.iter().find(|m| m.share_z < 0.5).unwrap().frequency_hz;
    let out = modes
        .iter()
        .find(|m| m.share_z >= 0.5)
        .unwrap()
        .frequency_hz;
    (inp, out)
}

#[test]
fn nafems_free_ring_rigid_body_modes() {
    // NAFEMS FV (VM09): R = 1 m, circular section d = 0.1 m, free.
    let mesh = Mesh2d::disc(2, 1.0, 0.0, 0.05, 2, steel());
    let h = HarmonicModel::new(&mesh).unwrap();
    // n = 0: rotation about the axis and axial translation; n = 1 (each of
    // the cos/sin families): in-plane translation and out-of-plane rotation.
    // 2 + 2·2 = 6 rigid-body modes.
    for n in [0, 1] {
        let m = h.modes(n, 3).unwrap();
        assert!(
            m[0].frequency_hz < 0.05 && m[1].frequency_hz < 0.05,
            "n = {n}: {m:?}"
        );
        assert!(
            m[2].frequency_hz > 500.0,
            "n = {n}: third mode {}",
            m[2].frequency_hz
        );
    }
    // mass: 2π R · π a² · ρ (Pappus)
    let (_, mass) = mesh.area_and_ring_mass();
    let exact = 2.0 * std::f64::consts::PI * std::f64::consts::PI * 0.05f64.powi(2) * 8000.0;
    assert!((mass / exact - 1.0).abs() < 2e-3, "mass {mass} vs {exact}");
}

#[test]
fn nafems_free_ring_frequencies_and_convergence() {
    // slender-ring reference values (Hz), n = 2, 3, 4
    let in_plane = [53.38, 151.0, 289.5];
    let out_plane = [51.85, 148.8, 287.0];
    let per_mesh: Vec<Vec<(f64, f64)>> = [1usize, 2, 3]
        .iter()
        .map(|&nd| {
            let mesh = Mesh2d::disc(2, 1.0, 0.0, 0.05, nd, steel());
            let h = HarmonicModel::new(&mesh).unwrap();
            (2..=4).map(|n| split(&h.modes(n, 4).unwrap())).collect()
        })
        .collect();
    for (i, n) in (2..=4).enumerate() {
        let (fi, fo) = per_mesh[2][i];
        println!(
            "n = {n}: in-plane {:.3} {:.3} {:.3} Hz (slender {}), out-of-plane {:.3} {:.3} {:.3} Hz (slender {})",
            per_mesh[0][i].0, per_mesh[1][i].0, fi, in_plane[i], per_mesh[0][i].1, per_mesh[1][i].1, fo, out_plane[i]
        );
        // a 3D solid (shear, rotary inertia) sits slightly below the slender ring
        for (f, r) in [(fi, in_plane[i]), (fo, out_plane[i])] {
            assert!(f < r && f > 0.97 * r, "n = {n}: {f} vs slender {r}");
        }
        // convergence: successive differences shrink fast (quadratic elements)
        for c in 0..2 {
            let g = |m: usize| {
                if c == 0 {
                    per_mesh[m][i].0
                } else {
                    per_mesh[m][i].1
                }
            };
            let d1 = (g(1) - g(0)).abs();
            let d2 = (g(2) - g(1)).abs();
            assert!(d2 < d1 / 4.0, "n = {n}: differences {d1} then {d2}");
            assert!(d2 / g(2) < 2e-3);
        }
    }
}

/// Tip deflection of a plane-strain cantilever (length 1 m, depth 0.1 m
/// along r at R = 100 m, so ε_θθ ≈ 0), clamped at z = 0, uniform radial
/// shear traction on the tip face, computed with the n = 0 harmonic model.
fn cantilever_tip(order: usize, nr: usize, nz: usize, nu: f64, integ: Integration) -> f64 {
    let (r0, r1, len) = (99.95, 100.05, 1.0);
    let mat = Material {
        young_pa: 1e7,
        poisson: nu,
        density_kg_m3: 1000.0,
    };
    let mut mesh = Mesh2d::rectangle(order, r0, r1, 0.0, len, nr, nz, mat);
    for (i, x) in mesh.nodes.iter().enumerate() {
        if x[1].abs() < 1e-12 {
            mesh.clamped[i] = true;
        }
    }
    let mut h = HarmonicModel::new(&mesh).unwrap();
    h.integration = integ;
    let n = h.dof_count();
    let (k, _) = h.dense_matrices(0).unwrap();
    // consistent nodal loads of a unit total radial force on the tip face
    let tip: Vec<usize> = (0..mesh.nodes.len())
        .filter(|&i| (mesh.nodes[i][1] - len).abs() < 1e-12)
        .collect();
    let mut tip_sorted = tip.clone();
    tip_sorted.sort_by(|a, b| mesh.nodes[*a][0].total_cmp(&mesh.nodes[*b][0]));
    let mut f = vec![0.0; n];
    let ne = nr;
    let w: Vec<f64> = if order == 2 {
        vec![1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0]
    } else {
        vec![0.5, 0.5]
    };
    for e in 0..ne {
        for (a, wa) in w.iter().enumerate() {
            let node = tip_sorted[e * order + a];
            f[h.dofs.dof[node][0].unwrap()] += wa / ne as f64;
        }
    }
    let km = Mat::<f64>::from_fn(n, n, |i, j| k[i * n + j]);
    let mut x = Mat::<f64>::from_fn(n, 1, |i, _| f[i]);
    km.partial_piv_lu().solve_in_place(x.as_mut());
    // work-conjugate tip deflection fᵀu (unit total force)
    (0..n).map(|i| f[i] * x[(i, 0)]).sum()
}

#[test]
fn quadratic_elements_do_not_lock_at_nu_049() {
    use Integration::{Full, SelectiveReduced as Sri};
    let (len, d, b) = (1.0f64, 0.1f64, 2.0 * std::f64::consts::PI * 100.0);
    for nu in [0.3, 0.49] {
        let e = 1e7 / (1.0 - nu * nu); // plane strain
        let g = 1e7 / (2.0 * (1.0 + nu));
        let i = b * d.powi(3) / 12.0;
        // Timoshenko cantilever: bending + shear (κ = 5/6)
        let exact = len.powi(3) / (3.0 * e * i) + len / (5.0 / 6.0 * g * b * d);
        let q = |nr, nz, it| cantilever_tip(2, nr, nz, nu, it) / exact;
        let l = |nr, nz, it| cantilever_tip(1, nr, nz, nu, it) / exact;
        let (q1, q2, q4) = (q(1, 5, Sri), q(2, 10, Sri), q(4, 20, Sri));
        let (qf1, qf2) = (q(1, 5, Full), q(2, 10, Full));
        let (l2, l4) = (l(2, 10, Full), l(4, 20, Full));
        println!(
            "ν = {nu}: tip deflection / closed form — 9-node SRI 1×5 {q1:.4}, 2×10 {q2:.4}, 4×20 {q4:.4}; \
             9-node full 1×5 {qf1:.4}, 2×10 {qf2:.4}; 4-node full 2×10 {l2:.4}, 4×20 {l4:.4}"
        );
        // the element used by the solvers (9-node, selective reduced): within
        // 4% of the beam formula from 2 elements through the depth, for both ν
        // (the 2D clamp itself makes the converged solid ~1–2% stiffer than the
        // Timoshenko formula), and converging
        assert!(
            (q1 - 1.0).abs() < 0.07 && (q2 - 1.0).abs() < 0.04,
            "SRI: {q1} {q2}"
        );
        assert!(q1 < q2 && q2 < q4 && q4 < 1.0);
        // bilinear elements lock badly at ν = 0.49
        if nu > 0.45 {
            assert!(l2 < 0.3 && l4 < 0.6, "bilinear: {l2} {l4}");
            assert!(qf1 < 0.9, "fully integrated 9-node is already stiff: {qf1}");
            assert!(
                q1 - qf1 > 0.05,
                "selective reduced integration removes most of it"
            );
        }
    }
}
