//! Orthotropic materials and the section's regions (docs/materials.md §5.2):
//! the compliance and its positive-definiteness check, the rotation to the
//! element frame, the patch test, a rotation of the material axes together
//! with the load, a thin ring whose circumferential modulus is Ex, a
//! two-layer ring's composite bending stiffness, and the tyre file's
//! `[fe.materials.<region>]` tables.

use faer::linalg::solvers::Solve;
use faer::Mat;
use tyrefit::fe::element::{
    harmonic_element, harmonic_element_elastic, sector_element, sector_element_elastic, Integration,
};
use tyrefit::fe::harmonic::HarmonicModel;
use tyrefit::fe::material::rotate_to_local;
use tyrefit::fe::mesh::Region;
use tyrefit::fe::{Elastic, FeConfig, Material, MaterialAxes, Mesh2d, Mode, Orthotropic};
use tyrefit::tyre::TyreDescription;

/// The Table 4 belt with the admissible values of docs/materials.md §5.2.
fn belt() -> Orthotropic {
    Orthotropic {
        ex_pa: 660e6,
        ey_pa: 9e6,
        ez_pa: 9e6,
        nu_xy: 0.4,
        nu_xz: 0.4,
        nu_yz: 0.49,
        g_xy_pa: 183e6,
        g_xz_pa: 183e6,
        g_yz_pa: 9e6 / (2.0 * 1.49),
        density_kg_m3: 2014.0,
    }
}

/// A strongly anisotropic material with no two moduli alike.
fn generic() -> Orthotropic {
    Orthotropic {
        ex_pa: 900e6,
        ey_pa: 60e6,
        ez_pa: 15e6,
        nu_xy: 0.35,
        nu_xz: 0.3,
        nu_yz: 0.45,
        g_xy_pa: 40e6,
        g_xz_pa: 25e6,
        g_yz_pa: 6e6,
        density_kg_m3: 1500.0,
    }
}

fn mat6_mul(a: &[[f64; 6]; 6], b: &[[f64; 6]; 6]) -> [[f64; 6]; 6] {
    let mut c = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            c[i][j] = (0..6).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

#[test]
fn compliance_is_symmetric_and_the_stiffness_inverts_it() {
    let o = belt();
    o.validate("belt").unwrap();
    let s = o.compliance();
    let c = o.stiffness();
    for i in 0..6 {
        for j in 0..6 {
            assert_eq!(s[i][j], s[j][i], "S[{i}][{j}]");
            assert_eq!(c[i][j], c[j][i], "C[{i}][{j}]");
        }
    }
    // νij/Ei = νji/Ej: νyx = νxy Ey/Ex
    assert!((s[1][0] * o.ey_pa + o.nu_xy * o.ey_pa / o.ex_pa).abs() < 1e-15);
    let cs = mat6_mul(&c, &s);
    for (i, row) in cs.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((v - want).abs() < 1e-12, "CS[{i}][{j}] = {v}");
        }
    }
    // Δ of docs/materials.md: 0.753 for the admissible choice
    assert!((o.delta() - 0.753).abs() < 5e-4, "Δ = {}", o.delta());
    // det S = Δ / (Ex Ey Ez Gyz Gxz Gxy)
    let sm = nalgebra::Matrix6::from_fn(|i, j| s[i][j]);
    let det = o.delta() / (o.ex_pa * o.ey_pa * o.ez_pa * o.g_yz_pa * o.g_xz_pa * o.g_xy_pa);
    assert!((sm.determinant() / det - 1.0).abs() < 1e-9);
    // the isotropic limit: Lamé's λ as the reduced-integration part
    let iso = Material {
        young_pa: 80e6,
        poisson: 0.49,
        density_kg_m3: 1100.0,
    };
    let oi = Orthotropic::from_isotropic(&iso);
    assert!((oi.volumetric_lambda_pa() / iso.lame().0 - 1.0).abs() < 1e-12);
}

#[test]
fn a_compliance_that_is_not_positive_definite_is_refused_naming_the_region() {
    // |νxy| above √(Ex/Ey)
    let bad = Orthotropic {
        nu_xy: 9.0,
        ..belt()
    };
    let e = bad.validate("belt").unwrap_err().to_string();
    assert!(
        e.contains("fe.materials.belt") && e.contains("not positive definite"),
        "{e}"
    );
    assert!(e.contains("νxy = 9") && e.contains("Ex = 660000000"), "{e}");
    // every |νij| admissible but Δ < 0
    let bad = Orthotropic {
        ex_pa: 1e8,
        ey_pa: 1e8,
        ez_pa: 1e8,
        nu_xy: 0.7,
        nu_xz: 0.7,
        nu_yz: 0.7,
        ..belt()
    };
    assert!(bad.delta() < 0.0);
    let e = bad.validate("tread").unwrap_err().to_string();
    assert!(e.contains("fe.materials.tread") && e.contains("Δ"), "{e}");
    // a negative shear modulus
    let bad = Orthotropic {
        g_yz_pa: -1.0,
        ..belt()
    };
    let e = bad.validate("belt").unwrap_err().to_string();
    assert!(e.contains("fe.materials.belt.g_yz_pa"), "{e}");
}

#[test]
fn isotropic_constants_through_the_orthotropic_path_give_the_isotropic_element() {
    let iso = Material {
        young_pa: 80e6,
        poisson: 0.49,
        density_kg_m3: 1100.0,
    };
    let ortho = Elastic::Orthotropic(Orthotropic::from_isotropic(&iso));
    // a curved 9-node element
    let c: Vec<[f64; 2]> = (0..9)
        .map(|k| {
            let (u, v) = ((k % 3) as f64 / 2.0, (k / 3) as f64 / 2.0);
            [
                0.25 + 0.012 * u + 0.002 * v * v,
                0.01 + 0.03 * v + 0.003 * u * u,
            ]
        })
        .collect();
    let close = |a: &[f64], b: &[f64]| {
        let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-10 * scale)
    };
    for axes in [MaterialAxes::Cylindrical, MaterialAxes::AlongXi] {
        for n in [0.0, 3.0] {
            let (k0, m0) = harmonic_element(2, &c, &iso, n).unwrap();
            let (k1, m1) =
                harmonic_element_elastic(2, &c, &ortho, axes, n, Integration::SelectiveReduced)
                    .unwrap();
            assert!(close(&k0, &k1) && close(&m0, &m1), "harmonic n = {n}");
        }
        let (k0, _) = sector_element(2, 2, &c, &iso, 0.05).unwrap();
        let (k1, _) = sector_element_elastic(2, 2, &c, &ortho, axes, 0.05).unwrap();
        assert!(close(&k0, &k1), "sector");
    }
}

/// Strain energy density `½ εᵀ C ε` (engineering shear, 6-vectors).
fn energy(c: &[[f64; 6]; 6], e: &[f64; 6]) -> f64 {
    let mut w = 0.0;
    for i in 0..6 {
        for j in 0..6 {
            w += 0.5 * e[i] * c[i][j] * e[j];
        }
    }
    w
}

#[test]
fn the_rotated_stiffness_is_the_material_one_seen_from_the_element_frame() {
    let o = generic();
    let cm = o.stiffness();
    // axis-aligned frames: lateral axis along z (the crown) and along r
    // (a sidewall at right angles); element order (rr, θθ, zz, rθ, θz, rz),
    // material order (xx, yy, zz, yz, xz, xy)
    let crown = rotate_to_local(&cm, [0.0, 1.0]);
    let map = [2, 0, 1, 4, 5, 3]; // element index → material index
    for i in 0..6 {
        for j in 0..6 {
            assert!((crown[i][j] - cm[map[i]][map[j]]).abs() < 1e-6 * cm[0][0]);
        }
    }
    let wall = rotate_to_local(&cm, [1.0, 0.0]);
    let map = [1, 0, 2, 5, 4, 3];
    for i in 0..6 {
        for j in 0..6 {
            assert!((wall[i][j] - cm[map[i]][map[j]]).abs() < 1e-6 * cm[0][0]);
        }
    }
    // any angle: the energy of a strain state is the energy of the same
    // state in material axes
    for (k, phi) in [0.3f64, 1.1, 2.5, -0.7].iter().enumerate() {
        let t = [phi.sin(), phi.cos()];
        let cl = rotate_to_local(&cm, t);
        // tensor strain in the element frame (r, θ, z) from a pseudo-random state
        let v: Vec<f64> = (0..6).map(|i| ((i + 3 * k) as f64 * 1.7).sin()).collect();
        let el = [
            [v[0], v[3] / 2.0, v[5] / 2.0],
            [v[3] / 2.0, v[1], v[4] / 2.0],
            [v[5] / 2.0, v[4] / 2.0, v[2]],
        ];
        // material axes in (r, θ, z): x = e_θ, y = (t_r, 0, t_z), third = (t_z, 0, −t_r)
        let q = [[0.0, 1.0, 0.0], [t[0], 0.0, t[1]], [t[1], 0.0, -t[0]]];
        let mut em = [[0.0; 3]; 3];
        for a in 0..3 {
            for b in 0..3 {
                for i in 0..3 {
                    for j in 0..3 {
                        em[a][b] += q[a][i] * el[i][j] * q[b][j];
                    }
                }
            }
        }
        let vm = [
            em[0][0],
            em[1][1],
            em[2][2],
            2.0 * em[1][2],
            2.0 * em[0][2],
            2.0 * em[0][1],
        ];
        let vl = [v[0], v[1], v[2], v[3], v[4], v[5]];
        let (w_loc, w_mat) = (energy(&cl, &vl), energy(&cm, &vm));
        assert!(
            (w_loc / w_mat - 1.0).abs() < 1e-12,
            "φ = {phi}: {w_loc} vs {w_mat}"
        );
    }
    // transversely isotropic about the circumference: no angle matters
    let ti = Orthotropic {
        ez_pa: 60e6,
        nu_xz: 0.35,
        g_xz_pa: 40e6,
        g_yz_pa: 60e6 / (2.0 * 1.45),
        ..generic()
    };
    let c0 = rotate_to_local(&ti.stiffness(), [0.0, 1.0]);
    for phi in [0.4f64, 1.3] {
        let c1 = rotate_to_local(&ti.stiffness(), [phi.sin(), phi.cos()]);
        for i in 0..6 {
            for j in 0..6 {
                assert!((c0[i][j] - c1[i][j]).abs() < 1e-9 * c0[1][1]);
            }
        }
    }
}

/// A patch of 9-node elements on the grid `s_i × t_j` (m), mapped by
/// `(r, z) = centre + A (s, t)`; local ξ along s.
fn patch_mesh(
    s: &[f64],
    t: &[f64],
    a: [[f64; 2]; 2],
    centre: [f64; 2],
    mat: Elastic,
    axes: MaterialAxes,
) -> Mesh2d {
    let mut m = Mesh2d::rectangle(
        2,
        1.0,
        2.0,
        0.0,
        1.0,
        1,
        1,
        Material {
            young_pa: 1.0,
            poisson: 0.3,
            density_kg_m3: 1.0,
        },
    );
    let (gs, gt) = (s.len(), t.len());
    m.nodes = Vec::new();
    for &tj in t {
        for &si in s {
            m.nodes.push([
                centre[0] + a[0][0] * si + a[0][1] * tj,
                centre[1] + a[1][0] * si + a[1][1] * tj,
            ]);
        }
    }
    m.clamped = vec![false; m.nodes.len()];
    m.elements = Vec::new();
    for ej in 0..(gt - 1) / 2 {
        for ei in 0..(gs - 1) / 2 {
            let mut c = Vec::new();
            for b in 0..3 {
                for aa in 0..3 {
                    c.push((2 * ej + b) * gs + 2 * ei + aa);
                }
            }
            m.elements.push(c);
        }
    }
    m.element_material = vec![0; m.elements.len()];
    m.materials = vec![mat];
    m.material_axes = axes;
    m.load_edges = Vec::new();
    m.pressure_edges = Vec::new();
    m.validate().unwrap();
    m
}

/// Dense global K of a 2D mesh for harmonic order n (all DOFs, node-major).
fn dense_k(mesh: &Mesh2d, n: f64) -> (Vec<f64>, usize) {
    let nd = 3 * mesh.nodes.len();
    let mut k = vec![0.0; nd * nd];
    for (e, conn) in mesh.elements.iter().enumerate() {
        let (ke, _) = harmonic_element_elastic(
            2,
            &mesh.element_coords(e),
            &mesh.materials[mesh.element_material[e]],
            mesh.material_axes,
            n,
            Integration::SelectiveReduced,
        )
        .unwrap();
        let m = 3 * conn.len();
        for a in 0..conn.len() {
            for b in 0..conn.len() {
                for i in 0..3 {
                    for j in 0..3 {
                        k[(3 * conn[a] + i) * nd + 3 * conn[b] + j] +=
                            ke[(3 * a + i) * m + 3 * b + j];
                    }
                }
            }
        }
    }
    (k, nd)
}

/// Solve `K_ff u_f = −K_fp u_p` (free set `free`), returning the full u.
fn solve_free(k: &[f64], nd: usize, free: &[bool], up: &[f64]) -> Vec<f64> {
    let fi: Vec<usize> = (0..nd).filter(|&i| free[i]).collect();
    let nf = fi.len();
    let a = Mat::<f64>::from_fn(nf, nf, |i, j| k[fi[i] * nd + fi[j]]);
    let rhs = Mat::<f64>::from_fn(nf, 1, |i, _| {
        -(0..nd)
            .filter(|&j| !free[j])
            .map(|j| k[fi[i] * nd + j] * up[j])
            .sum::<f64>()
    });
    let x = a.full_piv_lu().solve(&rhs);
    let mut u = up.to_vec();
    for (i, &g) in fi.iter().enumerate() {
        u[g] = x[(i, 0)];
    }
    u
}

/// The homogeneous axisymmetric field of a patch test for the stiffness `c`
/// (element frame): `u_r = a r, u_z = c_ r + d z` with σ_rr = σ_θθ and
/// σ_rz = 0 (an equilibrium state without body force in cylindrical
/// coordinates); returns (a, c_, d).
fn patch_field(c: &[[f64; 6]; 6]) -> (f64, f64, f64) {
    // ε = (a, a, d, 0, 0, c_): two equations in (c_, d) for a = 1e-3
    let a = 1e-3;
    let m = [[c[0][2] - c[1][2], c[0][5] - c[1][5]], [c[5][2], c[5][5]]];
    let rhs = [
        -(c[0][0] - c[1][0] + c[0][1] - c[1][1]) * a,
        -(c[5][0] + c[5][1]) * a,
    ];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let d = (rhs[0] * m[1][1] - m[0][1] * rhs[1]) / det;
    let cc = (m[0][0] * rhs[1] - m[1][0] * rhs[0]) / det;
    (a, cc, d)
}

#[test]
fn patch_test_the_orthotropic_element_is_exact_for_a_linear_field() {
    // 2 × 2 parallelograms of different sizes, sheared and rotated so the
    // material axes (along ξ) are tilted by 35° in the (r, z) plane
    let phi = 35f64.to_radians();
    let shear = 0.3;
    let a = [
        [phi.sin(), -phi.cos() + shear * phi.sin()],
        [phi.cos(), phi.sin() + shear * phi.cos()],
    ];
    let s = [0.0, 0.012, 0.024, 0.032, 0.040];
    let t = [0.0, 0.007, 0.014, 0.020, 0.026];
    let o = generic();
    let mesh = patch_mesh(
        &s,
        &t,
        a,
        [0.3, 0.0],
        Elastic::Orthotropic(o),
        MaterialAxes::AlongXi,
    );
    let tang = [a[0][0], a[1][0]];
    let tl = tang[0].hypot(tang[1]);
    let cl = rotate_to_local(&o.stiffness(), [tang[0] / tl, tang[1] / tl]);
    let (aa, cc, dd) = patch_field(&cl);
    let exact = |x: [f64; 2], w: f64| [aa * x[0], w * x[0], cc * x[0] + dd * x[1]];
    // 2D (harmonic order 0): boundary nodes prescribed, interior solved
    let (k, nd) = dense_k(&mesh, 0.0);
    let (gs, gt) = (s.len(), t.len());
    let interior = |i: usize| {
        let (ii, jj) = (i % gs, i / gs);
        ii > 0 && ii < gs - 1 && jj > 0 && jj < gt - 1
    };
    let mut free = vec![false; nd];
    let mut up = vec![0.0; nd];
    for (i, x) in mesh.nodes.iter().enumerate() {
        let u = exact(*x, 0.0);
        for c in 0..3 {
            free[3 * i + c] = interior(i);
            up[3 * i + c] = if interior(i) { 0.0 } else { u[c] };
        }
    }
    let u = solve_free(&k, nd, &free, &up);
    let scale = aa * 0.35;
    for (i, x) in mesh.nodes.iter().enumerate() {
        let e = exact(*x, 0.0);
        for c in 0..3 {
            let err = (u[3 * i + c] - e[c]).abs();
            assert!(err < 1e-10 * scale, "2D node {i} comp {c}: error {err:e}");
        }
    }
    // 3D: the patch swept over 2 sector elements of 0.05 rad, a rigid
    // rotation u_θ = ω r added; every node off the patch's surface solved
    let (pt, ne_t, h) = (2usize, 2usize, 0.05);
    let nl = ne_t * pt + 1;
    let n2 = mesh.nodes.len();
    let nd3 = 3 * n2 * nl;
    let mut k3 = vec![0.0; nd3 * nd3];
    for (e, conn) in mesh.elements.iter().enumerate() {
        let (ke, _) = sector_element_elastic(
            2,
            pt,
            &mesh.element_coords(e),
            &mesh.materials[0],
            mesh.material_axes,
            h,
        )
        .unwrap();
        let m = conn.len();
        let nde = 3 * m * (pt + 1);
        for j in 0..ne_t {
            let g = |loc: usize| (j * pt + loc / m) * n2 + conn[loc % m];
            for la in 0..m * (pt + 1) {
                for lb in 0..m * (pt + 1) {
                    for ci in 0..3 {
                        for cj in 0..3 {
                            k3[(3 * g(la) + ci) * nd3 + 3 * g(lb) + cj] +=
                                ke[(3 * la + ci) * nde + 3 * lb + cj];
                        }
                    }
                }
            }
        }
    }
    let omega = 2e-4;
    let mut free = vec![false; nd3];
    let mut up = vec![0.0; nd3];
    for l in 0..nl {
        for (i, x) in mesh.nodes.iter().enumerate() {
            let inner = interior(i) && l > 0 && l < nl - 1;
            for (c, uc) in exact(*x, omega).iter().enumerate() {
                let d = 3 * (l * n2 + i) + c;
                free[d] = inner;
                up[d] = if inner { 0.0 } else { *uc };
            }
        }
    }
    let u = solve_free(&k3, nd3, &free, &up);
    for l in 0..nl {
        for (i, x) in mesh.nodes.iter().enumerate() {
            let e = exact(*x, omega);
            for c in 0..3 {
                let err = (u[3 * (l * n2 + i) + c] - e[c]).abs();
                assert!(
                    err < 1e-10 * scale,
                    "3D layer {l} node {i} comp {c}: error {err:e}"
                );
            }
        }
    }
}

/// Compliance `fᵀ u` of a square patch at radius R clamped on one side and
/// loaded at the middle of the opposite side, everything (mesh, clamp, load
/// direction) turned by φ in the (r, z) plane; n = 0.
fn rotated_patch_compliance(phi: f64, axes: MaterialAxes) -> f64 {
    let r0 = 5000.0; // the patch is 0.04 m: nearly Cartesian
    let a = [[phi.cos(), -phi.sin()], [phi.sin(), phi.cos()]];
    let s = [-0.02, -0.01, 0.0, 0.01, 0.02];
    let mesh = patch_mesh(&s, &s, a, [r0, 0.0], Elastic::Orthotropic(generic()), axes);
    let (k, nd) = dense_k(&mesh, 0.0);
    let g = s.len();
    let mut free = vec![true; nd];
    let mut f = vec![0.0; nd];
    for i in 0..mesh.nodes.len() {
        if i % g == 0 {
            for c in 0..3 {
                free[3 * i + c] = false;
            }
        }
    }
    // load (1, 0.4) in the patch's own axes, at node s = 0.02, t = 0
    let node = 2 * g + (g - 1);
    let (fs, ft) = (1.0, 0.4);
    f[3 * node] = a[0][0] * fs + a[0][1] * ft;
    f[3 * node + 2] = a[1][0] * fs + a[1][1] * ft;
    // K u = f on the free DOFs
    let fi: Vec<usize> = (0..nd).filter(|&i| free[i]).collect();
    let nf = fi.len();
    let km = Mat::<f64>::from_fn(nf, nf, |i, j| k[fi[i] * nd + fi[j]]);
    let rhs = Mat::<f64>::from_fn(nf, 1, |i, _| f[fi[i]]);
    let x = km.full_piv_lu().solve(&rhs);
    (0..nf).map(|i| x[(i, 0)] * rhs[(i, 0)]).sum()
}

#[test]
fn rotating_the_material_axes_with_the_load_leaves_the_response_unchanged() {
    // axes along ξ turn with the mesh: the compliance is invariant (to the
    // O(size/R) curvature of the patch, 1e-5 here)
    let c0 = rotated_patch_compliance(0.0, MaterialAxes::AlongXi);
    for phi in [0.5f64, 90f64.to_radians(), 2.2] {
        let c = rotated_patch_compliance(phi, MaterialAxes::AlongXi);
        assert!(
            (c / c0 - 1.0).abs() < 1e-4,
            "φ = {phi}: compliance {c} vs {c0}"
        );
    }
    // axes fixed to the cylinder do not turn with the load: it changes
    let c = rotated_patch_compliance(0.5, MaterialAxes::Cylindrical);
    let c_ref = rotated_patch_compliance(0.0, MaterialAxes::Cylindrical);
    assert!((c / c_ref - 1.0).abs() > 0.05, "fixed axes: {c} vs {c_ref}");
}

/// Lowest in-plane (u_z share < 1/2) frequency of order n.
fn in_plane(modes: &[Mode]) -> f64 {
    modes.iter().find(|m| m.share_z < 0.5).unwrap().frequency_hz
}

/// The free ring of radius 1 m, radial thickness h and axial width b, as
/// 2 × 2 nine-node elements, with material `mat`.
fn ring(h: f64, b: f64, mat: Elastic) -> Mesh2d {
    let mut m = Mesh2d::rectangle(
        2,
        1.0 - h / 2.0,
        1.0 + h / 2.0,
        -b / 2.0,
        b / 2.0,
        2,
        2,
        Material {
            young_pa: 1.0,
            poisson: 0.3,
            density_kg_m3: 1.0,
        },
    );
    m.materials = vec![mat];
    m
}

/// Thin-ring in-plane flexure: `ω² = EI n²(n²−1)² / (ρA R⁴ (n²+1))`.
fn ring_formula(ei: f64, rho_a: f64, r: f64, n: f64) -> f64 {
    (ei * n * n * (n * n - 1.0).powi(2) / (rho_a * r.powi(4) * (n * n + 1.0))).sqrt()
        / (2.0 * std::f64::consts::PI)
}

#[test]
fn thin_ring_with_circumferential_modulus_ex_bends_like_the_isotropic_ring() {
    let (h, b) = (0.02, 0.02);
    let ex = 200e9;
    let g = ex / (2.0 * 1.3);
    let ortho = |scale: f64| Orthotropic {
        ex_pa: ex,
        ey_pa: scale * ex / 100.0,
        ez_pa: scale * ex / 100.0,
        nu_xy: 0.3,
        nu_xz: 0.3,
        nu_yz: 0.3,
        g_xy_pa: g,
        g_xz_pa: g,
        g_yz_pa: scale * ex / 100.0 / 2.6,
        density_kg_m3: 7800.0,
    };
    let freqs = |mat: Elastic| -> Vec<f64> {
        let mesh = ring(h, b, mat);
        let model = HarmonicModel::new(&mesh).unwrap();
        (2..=6)
            .map(|n| in_plane(&model.modes(n, 6).unwrap()))
            .collect()
    };
    let f1 = freqs(Elastic::Orthotropic(ortho(1.0)));
    let f2 = freqs(Elastic::Orthotropic(ortho(2.0)));
    let fi = freqs(Elastic::Isotropic(Material {
        young_pa: ex,
        poisson: 0.3,
        density_kg_m3: 7800.0,
    }));
    let (ei, rho_a) = (ex * b * h.powi(3) / 12.0, 7800.0 * b * h);
    for (i, n) in (2..=6).enumerate() {
        let exact = ring_formula(ei, rho_a, 1.0, n as f64);
        println!(
            "n = {n}: orthotropic {:.4} Hz, Ey,Ez × 2 {:.4} Hz, isotropic FE {:.4} Hz, thin ring {:.4} Hz",
            f1[i], f2[i], fi[i], exact
        );
        assert!(
            (f1[i] / exact - 1.0).abs() < 0.03,
            "n = {n}: {} vs {exact}",
            f1[i]
        );
        assert!(
            (f2[i] / f1[i] - 1.0).abs() < 0.01,
            "n = {n}: {} vs {}",
            f2[i],
            f1[i]
        );
    }
}

#[test]
fn two_layer_ring_bends_with_its_composite_stiffness() {
    // inner layer isotropic E1, outer layer orthotropic with Ex = 4 E1:
    // EI = Σ E_i (I_i + A_i d_i²) about the neutral axis, ρA = Σ ρ_i A_i
    let (t, b) = (0.01, 0.02);
    let e1 = 50e9;
    let inner = Elastic::Isotropic(Material {
        young_pa: e1,
        poisson: 0.3,
        density_kg_m3: 2700.0,
    });
    let outer = Elastic::Orthotropic(Orthotropic {
        ex_pa: 4.0 * e1,
        ey_pa: 10e9,
        ez_pa: 10e9,
        nu_xy: 0.3,
        nu_xz: 0.3,
        nu_yz: 0.3,
        g_xy_pa: 60e9,
        g_xz_pa: 60e9,
        g_yz_pa: 4e9,
        density_kg_m3: 7800.0,
    });
    let mut mesh = ring(2.0 * t, b, inner);
    mesh.materials = vec![inner, outer];
    mesh.element_material = (0..mesh.elements.len())
        .map(|e| {
            let rc: f64 = mesh.element_coords(e).iter().map(|x| x[0]).sum::<f64>() / 9.0;
            usize::from(rc > 1.0)
        })
        .collect();
    assert_eq!(mesh.element_material.iter().filter(|&&m| m == 1).count(), 2);
    let model = HarmonicModel::new(&mesh).unwrap();
    // layers: inner [1 − t, 1], outer [1, 1 + t]
    let (ea1, ea2) = (e1 * b * t, 4.0 * e1 * b * t);
    let (c1, c2) = (1.0 - t / 2.0, 1.0 + t / 2.0);
    let rn = (ea1 * c1 + ea2 * c2) / (ea1 + ea2);
    let ei = ea1 * (t * t / 12.0 + (c1 - rn).powi(2)) + ea2 * (t * t / 12.0 + (c2 - rn).powi(2));
    let rho_a = (2700.0 + 7800.0) * b * t;
    // the same section with one averaged modulus would be far off
    let ei_naive = 2.5 * e1 * b * (2.0 * t).powi(3) / 12.0;
    assert!(ei_naive / ei > 1.3);
    for n in 2..=4 {
        let f = in_plane(&model.modes(n, 6).unwrap());
        let exact = ring_formula(ei, rho_a, rn, n as f64);
        println!("n = {n}: FE {f:.4} Hz, composite EI {exact:.4} Hz");
        assert!((f / exact - 1.0).abs() < 0.02, "n = {n}: {f} vs {exact}");
    }
}

/// A tyre file in a fresh directory with `fe` as its `[fe]` tables.
fn tyre_config(name: &str, fe: &str) -> tyrefit::Result<FeConfig> {
    let d = std::env::temp_dir().join(format!(
        "tyrefit_fe_materials_{name}_{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    let path = d.join("tyre.toml");
    std::fs::write(
        &path,
        format!("[material]\nyoung_pa = 80e6\npoisson = 0.49\ndensity_kg_m3 = 1100.0\n\n{fe}"),
    )
    .unwrap();
    let c = TyreDescription::load(&path).and_then(|t| FeConfig::from_tyre(&t));
    let _ = std::fs::remove_dir_all(&d);
    c
}

const BELT: &str = "ex_pa = 660e6\ney_pa = 9e6\nez_pa = 9e6\nnu_xy = 0.4\nnu_xz = 0.4\nnu_yz = 0.49\ng_xy_pa = 183e6\ng_xz_pa = 183e6\ng_yz_pa = 3.02e6\ndensity_kg_m3 = 2014\n";

#[test]
fn tyre_file_regions_and_their_errors() {
    // an orthotropic belt and an isotropic tread on the parametric section
    let c = tyre_config(
        "ok",
        &format!(
            "[fe]\nbelt_thickness_m = 0.002\ncarcass_thickness_m = 0.0015\nbead_height_m = 0.01\n\n[fe.materials.belt]\n{BELT}\n[fe.materials.tread]\nyoung_pa = 7e6\n"
        ),
    )
    .unwrap();
    assert!(matches!(c.materials["belt"], Elastic::Orthotropic(o) if o.ex_pa == 660e6));
    let tread = c.materials["tread"].isotropic().unwrap();
    assert_eq!((tread.young_pa, tread.poisson), (7e6, 0.49));
    let s = c.parametric_section().unwrap();
    let ls = s.mesh_layered().unwrap();
    let mesh = &ls.mesh;
    // the belt: one layer of belt_thickness × belt_width in the flat crown
    let belt_area: f64 = (0..mesh.elements.len())
        .filter(|&e| ls.region[e] == Region::Belt)
        .map(|e| {
            tyrefit::fe::element::element_area(2, &mesh.element_coords(e))
                .unwrap()
                .0
        })
        .sum();
    let want = 0.002 * s.belt_width();
    assert!(
        (belt_area / want - 1.0).abs() < 1e-9,
        "{belt_area} vs {want}"
    );
    for (e, r) in ls.region.iter().enumerate() {
        let m = &mesh.materials[mesh.element_material[e]];
        match r {
            Region::Belt => assert!(matches!(m, Elastic::Orthotropic(_))),
            Region::Tread => assert_eq!(m.isotropic().unwrap().young_pa, 7e6),
            Region::Sidewall | Region::Bead => assert_eq!(m.isotropic().unwrap().young_pa, 80e6),
        }
    }
    // the bead cores: the first and last sidewall elements, clamped on their seat
    let beads: Vec<usize> = (0..mesh.elements.len())
        .filter(|&e| ls.region[e] == Region::Bead)
        .collect();
    assert_eq!(beads.len(), 2 * 3, "one element per layer at each bead");
    for e in beads {
        let clamped = mesh.elements[e]
            .iter()
            .filter(|&&n| mesh.clamped[n])
            .count();
        assert!(
            clamped == 3 || clamped == 0,
            "element {e}: {clamped} clamped nodes"
        );
        let rmin = mesh
            .element_coords(e)
            .iter()
            .map(|x| x[0])
            .fold(f64::INFINITY, f64::min);
        assert!((rmin - s.rim_radius_m).abs() < 1e-12);
    }
    // errors name the region and what is wrong
    let e = tyre_config(
        "missing",
        "[fe]\nbelt_thickness_m = 0.002\n\n[fe.materials.belt]\nex_pa = 660e6\ney_pa = 9e6\n",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("fe.materials.belt") && e.contains("ez_pa") && e.contains("g_yz_pa"),
        "{e}"
    );
    let e = tyre_config(
        "mixed",
        &format!("[fe]\nbelt_thickness_m = 0.002\n\n[fe.materials.belt]\n{BELT}young_pa = 1e9\n"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("fe.materials.belt") && e.contains("young_pa"),
        "{e}"
    );
    let e = tyre_config(
        "pd",
        &format!(
            "[fe]\nbelt_thickness_m = 0.002\n\n[fe.materials.belt]\n{}",
            BELT.replace("nu_xy = 0.4", "nu_xy = 12")
        ),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("tyre.toml")
            && e.contains("fe.materials.belt")
            && e.contains("not positive definite")
            && e.contains("νxy = 12"),
        "{e}"
    );
    let c = tyre_config("noregion", "[fe.materials.shoulder]\nyoung_pa = 1e8\n").unwrap();
    let e = c.mesh(false).unwrap_err().to_string();
    assert!(
        e.contains("shoulder") && e.contains("tread, belt, sidewall, bead"),
        "{e}"
    );
    let c = tyre_config("nobelt", &format!("[fe.materials.belt]\n{BELT}")).unwrap();
    let e = c.mesh(false).unwrap_err().to_string();
    assert!(e.contains("belt") && e.contains("belt_thickness_m"), "{e}");
}

#[test]
fn the_shipped_table4_tyre_has_its_regions() {
    let t =
        TyreDescription::load(std::path::Path::new("measurements/165-70R13-table4.toml")).unwrap();
    let c = FeConfig::from_tyre(&t).unwrap();
    let mut s = c.parametric_section().unwrap();
    s.grooved = true;
    let ls = s.mesh_layered().unwrap();
    for r in Region::ALL {
        assert!(ls.region.contains(&r), "no {} region", r.name());
    }
    // mass: Σ ρ_i 2π ∫ r dA over the regions
    let (_, mass) = ls.mesh.area_and_ring_mass();
    assert!(mass > 5.0 && mass < 9.0, "tyre mass {mass} kg");
}
