//! Cross-section meshes: Gmsh import, mesh-refinement convergence of the
//! patch mobility.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use tyrefit::fe::gmsh;
use tyrefit::fe::harmonic::{HarmonicModel, HarmonicOptions};
use tyrefit::fe::{Damping, Material, Mesh2d, Patch, SolveOptions};

fn rubber() -> Material {
    Material {
        young_pa: 80e6,
        poisson: 0.49,
        density_kg_m3: 1100.0,
    }
}

fn band(nr: usize, nz: usize) -> Mesh2d {
    let mut m = Mesh2d::rectangle(2, 0.25, 0.262, -0.03, 0.03, nr, nz, rubber());
    for (i, x) in m.nodes.iter().enumerate() {
        if (x[0] - 0.25).abs() < 1e-12 {
            m.clamped[i] = true;
        }
    }
    m
}

/// Write `mesh` (9-node) as Gmsh 4.1 ASCII with physical groups
/// "bead" (r = 0.25 face), "tread" (load edges) and "rubber".
fn to_msh(mesh: &Mesh2d) -> String {
    let mut s = String::new();
    s.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    s.push_str(
        "$PhysicalNames\n3\n1 1 \"bead\"\n1 2 \"tread\"\n2 3 \"rubber\"\n$EndPhysicalNames\n",
    );
    s.push_str("$Entities\n0 2 1 0\n");
    s.push_str("1 0.25 -0.03 0 0.25 0.03 0 1 1 0\n2 0.262 -0.03 0 0.262 0.03 0 1 2 0\n");
    s.push_str("1 0.25 -0.03 0 0.262 0.03 0 1 3 0\n$EndEntities\n");
    let nn = mesh.nodes.len();
    let _ = writeln!(s, "$Nodes\n1 {nn} 1 {nn}\n2 1 0 {nn}");
    for i in 0..nn {
        let _ = writeln!(s, "{}", i + 1);
    }
    for x in &mesh.nodes {
        let _ = writeln!(s, "{} {} 0", x[0], x[1]);
    }
    s.push_str("$EndNodes\n");
    // bead edges: consecutive clamped nodes along z, grouped in threes
    let mut bead: Vec<usize> = (0..nn).filter(|&i| mesh.clamped[i]).collect();
    bead.sort_by(|a, b| mesh.nodes[*a][1].total_cmp(&mesh.nodes[*b][1]));
    let bead_lines: Vec<[usize; 3]> = (0..(bead.len() - 1) / 2)
        .map(|e| [bead[2 * e], bead[2 * e + 2], bead[2 * e + 1]])
        .collect();
    let ne = mesh.elements.len();
    let nl = mesh.load_edges.len();
    let total = ne + bead_lines.len() + nl;
    let _ = writeln!(s, "$Elements\n3 {total} 1 {total}");
    let _ = writeln!(s, "2 1 10 {ne}");
    let g = [0, 2, 8, 6, 1, 5, 7, 3, 4];
    let mut tag = 1;
    for e in &mesh.elements {
        let ids: Vec<String> = g.iter().map(|&t| (e[t] + 1).to_string()).collect();
        let _ = writeln!(s, "{tag} {}", ids.join(" "));
        tag += 1;
    }
    let _ = writeln!(s, "1 1 8 {}", bead_lines.len());
    for l in &bead_lines {
        let _ = writeln!(s, "{tag} {} {} {}", l[0] + 1, l[1] + 1, l[2] + 1);
        tag += 1;
    }
    let _ = writeln!(s, "1 2 8 {nl}");
    for l in &mesh.load_edges {
        let _ = writeln!(s, "{tag} {} {} {}", l[0] + 1, l[2] + 1, l[1] + 1);
        tag += 1;
    }
    s.push_str("$EndElements\n");
    s
}

#[test]
fn gmsh_import_reproduces_the_generated_mesh() {
    let mesh = band(2, 3);
    let text = to_msh(&mesh);
    let imported = gmsh::parse(&text, Path::new("band.msh"), rubber(), &BTreeMap::new(), 2)
        .unwrap()
        .mesh;
    assert_eq!(imported.elements.len(), mesh.elements.len());
    assert_eq!(imported.clamped.iter().filter(|c| **c).count(), 7);
    assert_eq!(imported.load_edges.len(), 3);
    let a = HarmonicModel::new(&mesh).unwrap();
    let b = HarmonicModel::new(&imported).unwrap();
    for n in [0, 3] {
        let fa = a.modes(n, 3).unwrap();
        let fb = b.modes(n, 3).unwrap();
        for (x, y) in fa.iter().zip(&fb) {
            assert!((x.frequency_hz / y.frequency_hz - 1.0).abs() < 1e-10);
        }
    }
    // a patch mobility through the imported load surface
    let p = Patch::drive(0.01);
    let opts = HarmonicOptions {
        max_order: 40,
        tolerance: 0.0,
    };
    let d = Damping::default();
    let ra = a
        .receptance(&[500.0], &p, &[p], &d, &opts, &SolveOptions::default())
        .unwrap();
    let rb = b
        .receptance(&[500.0], &p, &[p], &d, &opts, &SolveOptions::default())
        .unwrap();
    assert!(
        (ra.receptance[0][0] - rb.receptance[0][0]).norm() < 1e-10 * ra.receptance[0][0].norm()
    );
}

#[test]
fn gmsh_errors_name_the_problem() {
    let bad = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
    let e = gmsh::parse(bad, Path::new("old.msh"), rubber(), &BTreeMap::new(), 2)
        .unwrap_err()
        .to_string();
    assert!(e.contains("old.msh") && e.contains("4.x"), "{e}");
    let mesh = band(1, 1);
    let text = to_msh(&mesh).replace("\"bead\"", "\"side\"");
    let e = gmsh::parse(
        &text,
        Path::new("nobead.msh"),
        rubber(),
        &BTreeMap::new(),
        2,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("bead"), "{e}");
    let text = to_msh(&mesh).replace("2 1 10 1\n1 ", "2 1 10 1\n1 x");
    assert!(gmsh::parse(&text, Path::new("x.msh"), rubber(), &BTreeMap::new(), 2).is_err());
}

/// The patch mobility under mesh refinement (element size h, h/2, h/4 in both
/// directions) against its Richardson-extrapolated limit. With the three meshes,
/// `ρ = (Y₂ − Y₁)/(Y₃ − Y₂)` must be close to a positive real number 2^p (the
/// asymptotic regime: each refinement corrects in the same direction, by a fixed
/// factor), the observed order p must be the expected one — about 0.8 (0.79 at
/// 400 Hz, 0.82 at 1500 Hz; accepted in 0.6–1.2), not the h²…h⁴
/// of a smooth load on quadratic elements: the clamped/free corners of the section
/// carry a stress singularity and the patch's pressure edge cuts elements — and the
/// finest mesh must be within 6e-3 of the limit `Y∞ = Y₃ + (Y₃ − Y₂)/(2^p − 1)`.
#[test]
fn patch_mobility_converges_under_mesh_refinement() {
    let p = Patch::drive(0.02);
    let d = Damping::default();
    let f = [400.0, 1500.0];
    let opts = HarmonicOptions {
        max_order: 200,
        tolerance: 1e-5,
    };
    let y: Vec<Vec<num_complex::Complex64>> = [(1usize, 6usize), (2, 12), (4, 24)]
        .iter()
        .map(|&(nr, nz)| {
            HarmonicModel::new(&band(nr, nz))
                .unwrap()
                .receptance(&f, &p, &[p], &d, &opts, &SolveOptions::default())
                .unwrap()
                .receptance[0]
                .clone()
        })
        .collect();
    for i in 0..f.len() {
        let d1 = y[1][i] - y[0][i];
        let d2 = y[2][i] - y[1][i];
        let ratio = d1 / d2;
        let order = ratio.norm().log2();
        let limit = y[2][i] + d2 / (2f64.powf(order) - 1.0);
        let error = (y[2][i] - limit).norm() / limit.norm();
        println!(
            "{} Hz: Y(h) = {:.6e}, {:.6e}, {:.6e}; ratio {ratio:.3}, order {order:.2}, \
             limit {limit:.6e}, finest mesh off by {error:.2e}",
            f[i], y[0][i], y[1][i], y[2][i]
        );
        assert!(
            ratio.arg().abs() < 0.15,
            "{} Hz: refinements do not correct in one direction (ratio {ratio})",
            f[i]
        );
        assert!(
            (0.6..=1.2).contains(&order),
            "{} Hz: observed order {order}",
            f[i]
        );
        assert!(error < 6e-3, "{} Hz: finest mesh {error:e} off", f[i]);
    }
}
