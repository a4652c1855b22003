//! Gmsh import with per-region materials (`[fe.materials.<group>]`): the
//! physical surface groups of a two-region band select the materials.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use tyrefit::fe::gmsh;
use tyrefit::fe::harmonic::HarmonicModel;
use tyrefit::fe::{Elastic, FeConfig, Material, Mesh2d};
use tyrefit::tyre::TyreDescription;

fn rubber() -> Material {
    Material {
        young_pa: 80e6,
        poisson: 0.49,
        density_kg_m3: 1100.0,
    }
}

/// 9-node band r ∈ [0.25, 0.262], z ∈ [−0.03, 0.03], clamped at r = 0.25.
fn band() -> Mesh2d {
    let mut m = Mesh2d::rectangle(2, 0.25, 0.262, -0.03, 0.03, 2, 4, rubber());
    for (i, x) in m.nodes.iter().enumerate() {
        if (x[0] - 0.25).abs() < 1e-12 {
            m.clamped[i] = true;
        }
    }
    m
}

/// Gmsh 4.1 ASCII of `mesh` with line groups "bead" and "tread" and two
/// surface groups: "Soft" (elements with centroid z < 0, entity 1) and
/// "Hard" (z > 0, entity 2).
fn to_msh(mesh: &Mesh2d) -> String {
    let mut s = String::new();
    s.push_str("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    s.push_str("$PhysicalNames\n4\n1 1 \"bead\"\n1 2 \"tread\"\n2 3 \"Soft\"\n2 4 \"Hard\"\n$EndPhysicalNames\n");
    s.push_str("$Entities\n0 2 2 0\n");
    s.push_str("1 0.25 -0.03 0 0.25 0.03 0 1 1 0\n2 0.262 -0.03 0 0.262 0.03 0 1 2 0\n");
    s.push_str("1 0.25 -0.03 0 0.262 0 0 1 3 0\n2 0.25 0 0 0.262 0.03 0 1 4 0\n$EndEntities\n");
    let nn = mesh.nodes.len();
    let _ = writeln!(s, "$Nodes\n1 {nn} 1 {nn}\n2 1 0 {nn}");
    for i in 0..nn {
        let _ = writeln!(s, "{}", i + 1);
    }
    for x in &mesh.nodes {
        let _ = writeln!(s, "{} {} 0", x[0], x[1]);
    }
    s.push_str("$EndNodes\n");
    let mut bead: Vec<usize> = (0..nn).filter(|&i| mesh.clamped[i]).collect();
    bead.sort_by(|a, b| mesh.nodes[*a][1].total_cmp(&mesh.nodes[*b][1]));
    let bead_lines: Vec<[usize; 3]> = (0..(bead.len() - 1) / 2)
        .map(|e| [bead[2 * e], bead[2 * e + 2], bead[2 * e + 1]])
        .collect();
    let (soft, hard): (Vec<usize>, Vec<usize>) =
        (0..mesh.elements.len()).partition(|&e| mesh.nodes[mesh.elements[e][4]][1] < 0.0);
    assert!(!soft.is_empty() && !hard.is_empty());
    let ne = mesh.elements.len();
    let nl = mesh.load_edges.len();
    let total = ne + bead_lines.len() + nl;
    let _ = writeln!(s, "$Elements\n4 {total} 1 {total}");
    let g = [0, 2, 8, 6, 1, 5, 7, 3, 4];
    let mut tag = 1;
    for (entity, list) in [(1, &soft), (2, &hard)] {
        let _ = writeln!(s, "2 {entity} 10 {}", list.len());
        for &e in list {
            let ids: Vec<String> = g
                .iter()
                .map(|&t| (mesh.elements[e][t] + 1).to_string())
                .collect();
            let _ = writeln!(s, "{tag} {}", ids.join(" "));
            tag += 1;
        }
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

/// Natural frequencies (Hz) of orders 0, 2, 5, four per order.
fn frequencies(mesh: &Mesh2d) -> Vec<f64> {
    let h = HarmonicModel::new(mesh).unwrap();
    [0, 2, 5]
        .iter()
        .flat_map(|&n| h.modes(n, 4).unwrap())
        .map(|m| m.frequency_hz)
        .collect()
}

fn import(materials: &[(&str, Material)]) -> gmsh::GmshSection {
    let map: BTreeMap<String, Elastic> = materials
        .iter()
        .map(|(k, m)| (k.to_string(), (*m).into()))
        .collect();
    gmsh::parse(&to_msh(&band()), Path::new("two.msh"), rubber(), &map, 2).unwrap()
}

fn scaled(e: f64) -> Material {
    Material {
        young_pa: e * rubber().young_pa,
        ..rubber()
    }
}

#[test]
fn regions_get_their_materials() {
    let plain = import(&[]);
    assert_eq!(plain.mesh.materials.len(), 1);
    assert!(plain.mesh.element_material.iter().all(|&m| m == 0));
    assert!(
        plain.notes.len() == 1
            && plain.notes[0].contains("hard")
            && plain.notes[0].contains("soft"),
        "{:?}",
        plain.notes
    );
    let f1 = frequencies(&plain.mesh);

    // (1) both regions given the default material: identical to one material
    let same = import(&[("soft", rubber()), ("hard", rubber())]);
    assert!(same.notes.is_empty(), "{:?}", same.notes);
    assert_eq!(same.mesh.materials.len(), 3);
    assert!(same.mesh.element_material.iter().all(|&m| m > 0));
    assert_eq!(frequencies(&same.mesh), f1);

    // (2) E doubled everywhere (both tables): every frequency × √2
    let double = import(&[("soft", scaled(2.0)), ("hard", scaled(2.0))]);
    for (a, b) in f1.iter().zip(frequencies(&double.mesh)) {
        assert!(
            (b / a - 2f64.sqrt()).abs() < 1e-9,
            "{a} Hz -> {b} Hz, ratio {}",
            b / a
        );
    }

    // (3) one region stiffer (E × 3): K grows, M unchanged, so by Rayleigh
    // every eigenvalue rises, but by less than the all-stiff √3
    let stiff = import(&[("hard", scaled(3.0))]);
    assert!(stiff.notes[0].contains("soft") && !stiff.notes[0].contains("hard"));
    let f3 = frequencies(&stiff.mesh);
    for (a, b) in f1.iter().zip(&f3) {
        assert!(*b > *a * (1.0 + 1e-6), "{a} Hz -> {b} Hz");
        assert!(*b < *a * 3f64.sqrt() * (1.0 - 1e-6), "{a} Hz -> {b} Hz");
    }
    // and only the hard region's elements carry it
    let m = &stiff.mesh;
    for (e, &k) in m.element_material.iter().enumerate() {
        let z = m.element_coords(e).iter().map(|x| x[1]).sum::<f64>();
        assert_eq!(
            m.materials[k].isotropic().unwrap().young_pa == 3.0 * rubber().young_pa,
            z > 0.0
        );
    }
}

#[test]
fn material_for_an_absent_group_is_an_error() {
    let map: BTreeMap<String, Elastic> = [("tread_rubber".to_string(), rubber().into())].into();
    let e = gmsh::parse(&to_msh(&band()), Path::new("two.msh"), rubber(), &map, 2)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("two.msh") && e.contains("tread_rubber") && e.contains("hard, soft"),
        "{e}"
    );
}

struct Dir(PathBuf);
impl Drop for Dir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A tyre file `[fe] mesh = "two.msh"` plus `extra` written in a fresh
/// directory; returns the config result.
fn config(name: &str, extra: &str) -> (Dir, tyrefit::Result<FeConfig>) {
    let d = std::env::temp_dir().join(format!(
        "tyrefit_gmsh_materials_{name}_{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("two.msh"), to_msh(&band())).unwrap();
    let toml = format!(
        "[material]\nyoung_pa = 80e6\npoisson = 0.49\ndensity_kg_m3 = 1100.0\n\n\
         [fe]\nmesh = \"two.msh\"\nelement_order = 2\n\n{extra}"
    );
    let path = d.join("tyre.toml");
    std::fs::write(&path, toml).unwrap();
    let c = TyreDescription::load(&path).and_then(|t| FeConfig::from_tyre(&t));
    (Dir(d), c)
}

#[test]
fn tyre_file_tables_select_the_materials() {
    let (_d, c) = config(
        "ok",
        "[fe.materials.Hard]\nyoung_pa = 240e6\n\n[fe.materials.soft]\nyoung_pa = 80e6\npoisson = 0.49\ndensity_kg_m3 = 1100\n",
    );
    let c = c.unwrap();
    let (mesh, notes) = c.mesh_with_notes(false).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    // same frequencies as the direct import with E × 3 in "hard"
    let direct = import(&[("hard", scaled(3.0)), ("soft", rubber())]);
    assert_eq!(frequencies(&mesh), frequencies(&direct.mesh));

    // a region with no table: default material and a note naming it
    let (_d, c) = config("note", "[fe.materials.hard]\ndensity_kg_m3 = 1200\n");
    let (mesh, notes) = c.unwrap().mesh_with_notes(false).unwrap();
    assert!(notes.len() == 1 && notes[0].contains("soft"), "{notes:?}");
    assert_eq!(mesh.materials.len(), 2);
    assert_eq!(mesh.materials[1].density_kg_m3(), 1200.0);
    assert_eq!(mesh.materials[1].isotropic().unwrap().young_pa, 80e6);
}

#[test]
fn tyre_file_errors_name_the_group_and_key() {
    let (_d, c) = config("key", "[fe.materials.hard]\nyoung_modulus = 1e8\n");
    let e = c.unwrap_err().to_string();
    assert!(
        e.contains("tyre.toml") && e.contains("fe.materials.hard") && e.contains("young_modulus"),
        "{e}"
    );
    let (_d, c) = config("absent", "[fe.materials.belt]\nyoung_pa = 1e9\n");
    let e = c.unwrap().mesh_with_notes(false).unwrap_err().to_string();
    assert!(e.contains("belt") && e.contains("hard, soft"), "{e}");
    let (_d, c) = config("value", "[fe.materials.hard]\npoisson = 0.5\n");
    let e = c.unwrap_err().to_string();
    assert!(
        e.contains("fe.materials.hard") && e.contains("poisson"),
        "{e}"
    );
    let (_d, c) = config("num", "[fe.materials.hard]\nyoung_pa = \"stiff\"\n");
    let e = c.unwrap_err().to_string();
    assert!(e.contains("young_pa") && e.contains("finite number"), "{e}");
    // without a Gmsh mesh the tables have nothing to name
    let t = TyreDescription::from_json(
        serde_json::json!({"fe": {"materials": {"hard": {"young_pa": 1e8}}}}),
    )
    .unwrap();
    let e = FeConfig::from_tyre(&t)
        .unwrap()
        .mesh(false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("fe.materials.hard") && e.contains("Gmsh"), "{e}");
}

/// The CLI reports a region left at the default material on stderr and in the
/// output's provenance header (the library returns the note, it does not print).
#[test]
fn cli_reports_regions_at_the_default_material() {
    let (d, c) = config("cli", "[fe.materials.hard]\ndensity_kg_m3 = 1200\n");
    c.unwrap();
    let out = d.0.join("fe.csv");
    let assert = assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["fe", "--tyre"])
        .arg(d.0.join("tyre.toml"))
        .args(["--method", "harmonic", "--freq", "100:300:100", "--out"])
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(
        stderr.contains("warning:") && stderr.contains("soft"),
        "{stderr}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let note = text
        .lines()
        .find(|l| l.starts_with("# mesh_notes:"))
        .unwrap_or_else(|| panic!("no mesh_notes line in\n{text}"));
    assert!(note.contains("soft"), "{note}");
}
