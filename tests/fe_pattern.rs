//! Tread patterns (docs/materials.md §5.2): a pitch with lateral grooves is a
//! genuinely 3D sector. The periodic model equals the full one on it (also
//! pre-stressed, and with an orthotropic belt), a pattern of zero depth is
//! the smooth tyre, the pitch's 3D pre-stress equals the axisymmetric one
//! when nothing is removed, a Gmsh pitch mesh of hexahedra reproduces the
//! generated pitch, and what cannot work is refused clearly.

use std::fmt::Write as _;
use std::path::Path;

use num_complex::Complex64;
use tyrefit::fe::config::{compute_sector, pitch_prestress, pitch_sector, PitchState};
use tyrefit::fe::full::FullModel;
use tyrefit::fe::pattern::{BlockRow, TreadPattern};
use tyrefit::fe::periodic::{PeriodicModel, Sector};
use tyrefit::fe::sector_mesh::{FaceKind, SectorMesh};
use tyrefit::fe::sector_prestress::SectorPrestress;
use tyrefit::fe::{
    Damping, Elastic, FeConfig, Grooves, Method, Orthotropic, Patch, PrestressMethod,
    PrestressOptions, PrestressState, SolveOptions, Solver, TyreSection,
};

const DIRECT: SolveOptions = SolveOptions {
    solver: Solver::Direct,
    cutoff_factor: 2.5,
    parallelism: faer::Par::Seq,
};

/// A coarse 165/70R13-like section with two circumferential grooves.
fn section() -> TyreSection {
    TyreSection {
        tread_element_m: 0.03,
        sidewall_elements: 3,
        tread_thickness_m: 0.010,
        grooves: Some(Grooves {
            centres_m: vec![-0.035, 0.035],
            width_m: 0.01,
            depth_m: 0.004,
        }),
        ..TyreSection::default()
    }
}

/// The coarsest tyre-like section (one element per sidewall, 50 mm across
/// the tread, no circumferential grooves): small enough for the full model
/// of 24 pitches.
fn tiny() -> TyreSection {
    TyreSection {
        tread_element_m: 0.05,
        sidewall_elements: 1,
        tread_thickness_m: 0.010,
        grooves: None,
        ..TyreSection::default()
    }
}

/// Shoulder blocks: lateral grooves 4 mm deep, 12 mm wide at 15° across
/// |z| ≥ 45 mm, the left row staggered by a third of a pitch.
fn pattern(pitches: usize, depth_m: f64, theta_elements: usize) -> TreadPattern {
    TreadPattern {
        pitches,
        depth_m,
        width_m: 0.012,
        angle_rad: 15f64.to_radians(),
        block_rows: vec![
            BlockRow {
                z0_m: -0.0825,
                z1_m: -0.045,
                offset: 0.5 - 1.0 / 3.0,
            },
            BlockRow {
                z0_m: 0.045,
                z1_m: 0.0825,
                offset: 0.5,
            },
        ],
        theta_elements,
        mesh_file: None,
    }
}

/// [`pattern`] with straight lateral grooves centred on θ-elements (for the
/// coarse [`tiny`] section, whose wide elements a slanted groove misses).
fn straight(pitches: usize) -> TreadPattern {
    TreadPattern {
        angle_rad: 0.0,
        ..pattern(pitches, 0.004, 3)
    }
}

fn patches(pitches: usize) -> (Patch, Vec<Patch>) {
    let drive = Patch::drive(0.005);
    // the receiver at the centre of a block five pitches round, off-centre axially
    let rec = Patch {
        theta_rad: 5.0 * 2.0 * std::f64::consts::PI / pitches as f64,
        z_m: 0.01,
        radius_m: 0.005,
    };
    (drive, vec![drive, rec])
}

fn rel(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

/// Periodic vs full on one sector, drive and receiver, direct solves.
fn periodic_vs_full(sector: Sector, freqs: &[f64]) -> f64 {
    let (drive, rec) = patches(sector.sectors);
    let d = Damping::default();
    let full = FullModel::from_sector(sector.clone()).unwrap();
    let per = PeriodicModel::from_sector(sector).unwrap();
    assert_eq!(full.dof_count(), per.sector.sectors * per.dof_count());
    let a = per.receptance(freqs, &drive, &rec, &d, &DIRECT).unwrap();
    let b = full.receptance(freqs, &drive, &rec, &d).unwrap();
    let mut worst: f64 = 0.0;
    for r in 0..rec.len() {
        for i in 0..freqs.len() {
            worst = worst.max(rel(a.receptance[r][i], b.receptance[r][i]));
        }
    }
    worst
}

#[test]
fn patterned_tyre_of_24_pitches_periodic_equals_full() {
    // bilinear in the section (the identity is the algebra of the Bloch
    // reduction, whatever the element): the sparse LU of the full ring of 24
    // fat pitches of quadratic elements needs minutes and 5 GB
    let bilinear = TyreSection { order: 1, ..tiny() };
    let p = straight(24);
    let sm = p.sector_mesh(&bilinear, false, 2).unwrap();
    let per_pitch = p.section(&bilinear).mesh().unwrap().elements.len();
    assert!(
        sm.elements.len() < per_pitch * 3,
        "the pattern removed no element"
    );
    let sector = Sector::from_mesh(sm).unwrap();
    println!(
        "24 pitches: {} DOFs per pitch, {} in the full ring",
        sector.cell_dofs(),
        24 * sector.cell_dofs()
    );
    let e = periodic_vs_full(sector, &[60.0, 1200.0]);
    println!("periodic vs full: {e:.2e}");
    assert!(e < 1e-8, "periodic vs full: {e:e}");
}

#[test]
fn prestressed_patterned_and_orthotropic_tyres_periodic_equal_full() {
    let options = PrestressOptions {
        method: PrestressMethod::Linear,
        ..PrestressOptions::default()
    };
    // the patterned pitch inflated to 2 bar: the pitch's own 3D state
    let p = straight(6);
    let sm = p.sector_mesh(&tiny(), false, 2).unwrap();
    let unstressed = Sector::from_mesh(sm.clone()).unwrap();
    let state = SectorPrestress::solve(&unstressed, 2e5, &options).unwrap();
    assert!(state.symmetric, "the cavity closes at the clamped beads");
    let stressed = unstressed.clone().with_pitch_prestress(&state).unwrap();
    let e = periodic_vs_full(stressed.clone(), &[60.0, 400.0]);
    println!("pre-stressed pattern, periodic vs full: {e:.2e}");
    assert!(e < 1e-8, "pre-stressed pattern: {e:e}");
    // the pre-stress does something: the low-frequency response stiffens
    let (drive, rec) = patches(6);
    let d = Damping::default();
    let y0 = PeriodicModel::from_sector(unstressed)
        .unwrap()
        .receptance(&[60.0], &drive, &rec[..1], &d, &DIRECT)
        .unwrap();
    let y1 = PeriodicModel::from_sector(stressed)
        .unwrap()
        .receptance(&[60.0], &drive, &rec[..1], &d, &DIRECT)
        .unwrap();
    assert!(
        rel(y1.receptance[0][0], y0.receptance[0][0]) > 0.05,
        "{} vs {}",
        y1.receptance[0][0],
        y0.receptance[0][0]
    );
    // an orthotropic belt, inflated (axisymmetric linear state), unpatterned
    let mut s = tiny();
    s.belt_thickness_m = 0.002;
    s.region_materials.insert(
        tyrefit::fe::mesh::Region::Belt,
        Elastic::Orthotropic(Orthotropic {
            ex_pa: 660e6,
            ey_pa: 9e6,
            ez_pa: 9e6,
            nu_xy: 0.4,
            nu_xz: 0.4,
            nu_yz: 0.49,
            g_xy_pa: 183e6,
            g_xz_pa: 183e6,
            g_yz_pa: 3.02e6,
            density_kg_m3: 2014.0,
        }),
    );
    let mesh = s.mesh().unwrap();
    let ps = PrestressState::solve(&mesh, 2e5, &options).unwrap();
    let e = periodic_vs_full(
        Sector::new_prestressed(&mesh, 6, 2, Some(&ps)).unwrap(),
        &[60.0, 400.0],
    );
    println!("pre-stressed orthotropic belt, periodic vs full: {e:.2e}");
    assert!(e < 1e-8, "orthotropic, pre-stressed: {e:e}");
    // and its pitch, patterned: the 3D state with the orthotropic belt
    let sm = p.sector_mesh(&s, false, 2).unwrap();
    let unstressed = Sector::from_mesh(sm).unwrap();
    let state = SectorPrestress::solve(&unstressed, 2e5, &options).unwrap();
    let e = periodic_vs_full(
        unstressed.with_pitch_prestress(&state).unwrap(),
        &[60.0, 400.0],
    );
    assert!(e < 1e-8, "orthotropic patterned pre-stressed: {e:e}");
    // the nonlinear (neo-Hookean) pre-stress of an orthotropic belt is refused
    let e = PrestressState::solve(&mesh, 2e5, &PrestressOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("orthotropic") && e.contains("linear"), "{e}");
}

#[test]
fn pitch_prestress_of_a_complete_sweep_is_the_axisymmetric_state() {
    let options = PrestressOptions {
        method: PrestressMethod::Linear,
        ..PrestressOptions::default()
    };
    let mut s = section();
    s.grooved = true;
    let mesh = s.mesh().unwrap();
    let sm = SectorMesh::sweep(&mesh, 24, 2, 2).unwrap();
    let unstressed = Sector::from_mesh(sm.clone()).unwrap();
    let pitch = SectorPrestress::solve(&unstressed, 2e5, &options).unwrap();
    let axi = PrestressState::solve(&mesh, 2e5, &options).unwrap();
    let a = unstressed.clone().with_pitch_prestress(&pitch).unwrap();
    let b = Sector::from_mesh_prestressed(sm, Some(&axi)).unwrap();
    let mut worst: f64 = 0.0;
    for e in 0..a.mesh.elements.len() {
        let (ka, kb) = (&a.element_matrices(e).0, &b.element_matrices(e).0);
        let scale = kb.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (x, y) in ka.iter().zip(kb) {
            worst = worst.max((x - y).abs() / scale);
        }
    }
    println!("pitch vs axisymmetric pre-stressed tangents: {worst:.2e}");
    assert!(worst < 1e-9, "tangents differ by {worst:e}");
    // the static displacement does not depend on θ and has no u_θ
    let n2 = mesh.node_count();
    let sm = &unstressed.mesh;
    let ur_of = |node: usize| unstressed.cell_dof[node][0].map(|d| pitch.displacement_m[d]);
    for node in 0..n2 {
        if let (Some(u0), Some(u1)) = (ur_of(node), ur_of(node + 2 * n2)) {
            assert!((u0 - u1).abs() < 1e-9 * pitch.max_displacement_m);
        }
        if let Some(d) = unstressed.cell_dof[node][1] {
            assert!(pitch.displacement_m[d].abs() < 1e-9 * pitch.max_displacement_m);
        }
    }
    assert!(sm.nodes.len() > 2 * n2);
}

#[test]
fn a_pattern_of_zero_depth_is_the_smooth_tyre() {
    let mut s = section();
    s.grooved = true;
    let mesh = s.mesh().unwrap();
    let (drive, rec) = patches(24);
    let d = Damping::default();
    let f = [80.0, 500.0, 1500.0];
    // one element per pitch: the same mesh and the same operations as the
    // swept section, hence bit for bit
    let zero = pattern(24, 0.0, 1)
        .sector_mesh(&section(), true, 2)
        .unwrap();
    let swept = SectorMesh::sweep(&mesh, 24, 1, 2).unwrap();
    assert_eq!(zero.nodes, swept.nodes);
    assert_eq!(zero.elements, swept.elements);
    let a = PeriodicModel::from_sector(Sector::from_mesh(zero).unwrap())
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    let b = PeriodicModel::new(&mesh, 24, 2)
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    assert_eq!(a.receptance, b.receptance, "bit for bit");
    // three elements per pitch: the smooth tyre of 72 sectors, the same
    // ring mesh summed over other harmonics: equal to rounding
    let zero3 = pattern(24, 0.0, 3)
        .sector_mesh(&section(), true, 2)
        .unwrap();
    let a = PeriodicModel::from_sector(Sector::from_mesh(zero3).unwrap())
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    let b = PeriodicModel::new(&mesh, 72, 2)
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    let mut worst: f64 = 0.0;
    for r in 0..2 {
        for i in 0..f.len() {
            worst = worst.max(rel(a.receptance[r][i], b.receptance[r][i]));
        }
    }
    println!("zero-depth pattern (3 elements per pitch) vs smooth N = 72: {worst:.2e}");
    assert!(worst < 1e-9, "{worst:e}");
}

#[test]
fn the_harmonic_method_refuses_a_pattern() {
    let cfg = FeConfig {
        section: section(),
        ..FeConfig::default()
    };
    let sm = pattern(24, 0.004, 3)
        .sector_mesh(&section(), false, 2)
        .unwrap();
    let e = compute_sector(&cfg, sm, Method::Harmonic, &[100.0])
        .unwrap_err()
        .to_string();
    assert!(e.contains("axisymmetric") && e.contains("periodic"), "{e}");
}

#[test]
fn pattern_errors_are_clear() {
    // grooves narrower than the θ elements remove nothing
    let mut p = pattern(24, 0.004, 3);
    p.width_m = 0.001;
    p.angle_rad = 0.0;
    p.block_rows[0].offset = 0.0;
    p.block_rows[1].offset = 0.0;
    let e = p.sector_mesh(&section(), false, 2).unwrap_err().to_string();
    assert!(
        e.contains("theta_elements") && e.contains("remove no element"),
        "{e}"
    );
    // a groove wider than the pitch
    let mut p = pattern(24, 0.004, 3);
    p.width_m = 0.08;
    let e = p.sector_mesh(&section(), false, 2).unwrap_err().to_string();
    assert!(
        e.contains("fe.pattern.width_m") && e.contains("pitch"),
        "{e}"
    );
    // a patch over a lateral groove carries less than its 1 N
    let p = pattern(24, 0.004, 3);
    let sector = Sector::from_mesh(p.sector_mesh(&section(), false, 2).unwrap()).unwrap();
    let h = 2.0 * std::f64::consts::PI / 24.0;
    let over = Patch {
        theta_rad: 0.5 * h + 0.07 * 15f64.to_radians().tan() / 0.2806,
        z_m: 0.07,
        radius_m: 0.005,
    };
    let e = sector.cell_loads(&over).unwrap_err().to_string();
    assert!(e.contains("groove") && e.contains("of 1 N"), "{e}");
    // the tyre file: unknown key, bad rows
    for (bad, want) in [
        ("[fe.pattern]\npitch = 60\n", "unknown key `pitch`"),
        ("[fe.pattern]\nblock_rows_m = [[0.01]]\n", "block_rows_m"),
    ] {
        let d = std::env::temp_dir().join(format!(
            "tyrefit_fe_pattern_{}_{}",
            bad.len(),
            std::process::id()
        ));
        std::fs::create_dir_all(&d).unwrap();
        let path = d.join("tyre.toml");
        std::fs::write(&path, bad).unwrap();
        let e = tyrefit::tyre::TyreDescription::load(&path)
            .and_then(|t| FeConfig::from_tyre(&t))
            .unwrap_err()
            .to_string();
        let _ = std::fs::remove_dir_all(&d);
        assert!(e.contains("tyre.toml") && e.contains(want), "{e}");
    }
}

/// Gmsh hex27 node → tensor position (i, j, k) (Gmsh's documented order).
const HEX27: [(usize, usize, usize); 27] = [
    (0, 0, 0),
    (2, 0, 0),
    (2, 2, 0),
    (0, 2, 0),
    (0, 0, 2),
    (2, 0, 2),
    (2, 2, 2),
    (0, 2, 2),
    (1, 0, 0),
    (0, 1, 0),
    (0, 0, 1),
    (2, 1, 0),
    (2, 0, 1),
    (1, 2, 0),
    (2, 2, 1),
    (0, 2, 1),
    (1, 0, 2),
    (0, 1, 2),
    (2, 1, 2),
    (1, 2, 2),
    (1, 1, 0),
    (1, 0, 1),
    (0, 1, 1),
    (2, 1, 1),
    (1, 2, 1),
    (1, 1, 2),
    (1, 1, 1),
];
const QUAD9: [usize; 9] = [0, 4, 1, 7, 8, 5, 3, 6, 2];

/// A swept sector mesh as a Gmsh 4.1 pitch mesh: hexahedra in the volume
/// group `rubber`, clamped faces in `bead`, the tread faces in `tread`;
/// Cartesian x = r cos θ, y = z, z = −r sin θ (θ rotated by `theta0`).
fn to_msh(sm: &SectorMesh, theta0: f64, perturb_right: bool) -> String {
    let mut s = String::from("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n");
    s.push_str(
        "$PhysicalNames\n3\n2 1 \"bead\"\n2 2 \"tread\"\n3 3 \"rubber\"\n$EndPhysicalNames\n",
    );
    s.push_str("$Entities\n0 0 2 1\n1 0 0 0 1 1 1 1 1 0\n2 0 0 0 1 1 1 1 2 0\n1 0 0 0 1 1 1 1 3 0\n$EndEntities\n");
    let n = sm.nodes.len();
    let h = sm.sector_angle_rad();
    let _ = writeln!(s, "$Nodes\n1 {n} 1 {n}\n3 1 0 {n}");
    for i in 0..n {
        let _ = writeln!(s, "{}", i + 1);
    }
    let mut moved = false;
    for x in &sm.nodes {
        let mut r = x[0];
        if perturb_right && !moved && (x[1] - h).abs() < 1e-12 {
            r += 1e-4;
            moved = true;
        }
        let th = x[1] + theta0;
        let _ = writeln!(
            s,
            "{:.17e} {:.17e} {:.17e}",
            r * th.cos(),
            x[2],
            -r * th.sin()
        );
    }
    s.push_str("$EndNodes\n");
    // boundary faces
    let mut beads: Vec<Vec<usize>> = Vec::new();
    for conn in &sm.elements {
        for (axis, side) in [(0, 0), (0, 2), (1, 0), (1, 2), (2, 0), (2, 2)] {
            let mut f = Vec::new();
            for v in 0..3 {
                for u in 0..3 {
                    let mut ijk = [0; 3];
                    ijk[axis] = side;
                    let others: Vec<usize> = (0..3).filter(|&a| a != axis).collect();
                    ijk[others[0]] = u;
                    ijk[others[1]] = v;
                    f.push(conn[ijk[2] * 9 + ijk[1] * 3 + ijk[0]]);
                }
            }
            if f.iter().all(|&k| sm.clamped[k]) {
                beads.push(f);
            }
        }
    }
    let treads: Vec<Vec<usize>> = sm.load_faces.iter().map(|f| f.nodes.clone()).collect();
    let ne = sm.elements.len() + beads.len() + treads.len();
    let _ = writeln!(s, "$Elements\n3 {ne} 1 {ne}");
    let mut tag = 1;
    for (entity, faces) in [(1, &beads), (2, &treads)] {
        let _ = writeln!(s, "2 {entity} 10 {}", faces.len());
        for f in faces {
            let mut line = format!("{tag}");
            tag += 1;
            for &t in &QUAD9 {
                let _ = write!(line, " {}", f[t] + 1);
            }
            let _ = writeln!(s, "{line}");
        }
    }
    let _ = writeln!(s, "3 1 12 {}", sm.elements.len());
    for conn in &sm.elements {
        let mut line = format!("{tag}");
        tag += 1;
        for &(i, j, k) in &HEX27 {
            let _ = write!(line, " {}", conn[k * 9 + j * 3 + i] + 1);
        }
        let _ = writeln!(s, "{line}");
    }
    s.push_str("$EndElements\n");
    s
}

#[test]
fn a_gmsh_pitch_mesh_of_hexahedra_reproduces_the_generated_pitch() {
    let p = pattern(24, 0.004, 3);
    let s = section();
    let sm = p.sector_mesh(&s, true, 2).unwrap();
    let text = to_msh(&sm, -0.3, false);
    let mats = std::collections::BTreeMap::new();
    let g = tyrefit::fe::gmsh_sector::parse(&text, Path::new("pitch.msh"), s.material, &mats, 24)
        .unwrap();
    assert!(
        g.notes.iter().any(|n| n.contains("rubber")),
        "{:?}",
        g.notes
    );
    assert!(g
        .mesh
        .load_faces
        .iter()
        .all(|f| matches!(f.kind, FaceKind::Swept { .. })));
    let a = Sector::from_mesh(sm).unwrap();
    let b = Sector::from_mesh(g.mesh).unwrap();
    assert_eq!(a.cell_dofs(), b.cell_dofs());
    let (drive, rec) = patches(24);
    let d = Damping::default();
    let f = [60.0, 700.0];
    let ya = PeriodicModel::from_sector(a)
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    let yb = PeriodicModel::from_sector(b)
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    let mut worst: f64 = 0.0;
    for r in 0..2 {
        for i in 0..f.len() {
            worst = worst.max(rel(yb.receptance[r][i], ya.receptance[r][i]));
        }
    }
    println!("Gmsh hexahedra vs generated pitch: {worst:.2e}");
    assert!(worst < 1e-9, "{worst:e}");
    // a face that is not swept (a slanted Gmsh face) is integrated by the
    // adaptive quadrature: 1 N in total, and the mobility to the accuracy
    // of the two quadratures (the swept one is exact in θ, composite Gauss
    // across the patch's square-root edge in z)
    let mut general = p.sector_mesh(&s, true, 2).unwrap();
    for f in general.load_faces.iter_mut() {
        f.kind = FaceKind::General;
    }
    let gs = Sector::from_mesh(general).unwrap();
    let total: f64 = gs.mesh.patch_loads(&rec[1]).unwrap().values().sum();
    assert!((total - 1.0).abs() < 2e-3, "total {total} N");
    let yg = PeriodicModel::from_sector(gs)
        .unwrap()
        .receptance(&f, &drive, &rec, &d, &DIRECT)
        .unwrap();
    let mut worst: f64 = 0.0;
    for r in 0..2 {
        for i in 0..f.len() {
            worst = worst.max(rel(yg.receptance[r][i], ya.receptance[r][i]));
        }
    }
    println!("general-face quadrature vs exact swept loads: {worst:.2e}");
    assert!(worst < 1e-2, "{worst:e}");
    // unmatched faces and a wrong angle are refused, naming the problem
    let bad = to_msh(&p.sector_mesh(&s, true, 2).unwrap(), 0.0, true);
    let e = tyrefit::fe::gmsh_sector::parse(&bad, Path::new("pitch.msh"), s.material, &mats, 24)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("pitch.msh") && e.contains("do not match") && e.contains("r = "),
        "{e}"
    );
    let e = tyrefit::fe::gmsh_sector::parse(&text, Path::new("pitch.msh"), s.material, &mats, 25)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("spans 15.0") && e.contains("pitches = 25"),
        "{e}"
    );
}

#[test]
fn the_config_builds_the_pitch_and_its_state() {
    let mut cfg = FeConfig {
        section: section(),
        ..FeConfig::default()
    };
    cfg.grooves = section().grooves;
    cfg.pattern = Some(pattern(24, 0.004, 3));
    let (sm, _) = cfg.pattern_sector_mesh(true).unwrap();
    assert_eq!(sm.sectors, 24);
    // at 0 Pa no state; at 2 bar (linear) the pitch's own
    assert!(matches!(
        pitch_prestress(&cfg, &sm).unwrap(),
        PitchState::None
    ));
    cfg.pressure_pa = 2e5;
    let e = pitch_prestress(&cfg, &sm).unwrap_err().to_string();
    assert!(e.contains("prestress") && e.contains("linear one"), "{e}");
    cfg.prestress.method = PrestressMethod::Linear;
    let st = pitch_prestress(&cfg, &sm).unwrap();
    assert!(matches!(st, PitchState::Pitch(_)));
    let sector = pitch_sector(sm, &st).unwrap();
    assert!(sector.symmetric);
}

/// The `# key: value` provenance line `key` of a committed FE CSV.
fn provenance(path: &str, key: &str) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let prefix = format!("# {key}: ");
    text.lines()
        .find_map(|l| l.strip_prefix(&prefix))
        .unwrap_or_else(|| panic!("{path}: no `{key}` line"))
        .to_string()
}

/// The committed patterned and Table 4 FE curves (whose solves take minutes
/// and are not rerun in CI) still describe the meshes that today's tyre
/// files and mesh generators build: same element and node counts, same
/// mass. A change of `[fe.pattern]`, of the layered section or of the
/// pitch generator that would make them stale turns this red (the mesh
/// alone costs milliseconds).
#[test]
fn the_committed_patterned_and_table4_curves_match_todays_meshes() {
    let load = |p: &str| {
        FeConfig::from_tyre(&tyrefit::tyre::TyreDescription::load(Path::new(p)).unwrap()).unwrap()
    };
    let csv = "measurements/fe_165-70R13_patterned.csv";
    let (sm, _) = load("measurements/165-70R13.toml")
        .pattern_sector_mesh(true)
        .unwrap();
    assert_eq!(provenance(csv, "tread"), "patterned and grooved");
    assert_eq!(provenance(csv, "elements"), sm.elements.len().to_string());
    assert_eq!(
        provenance(csv, "nodes_3d_per_pitch"),
        sm.nodes.len().to_string()
    );
    assert_eq!(provenance(csv, "sectors"), sm.sectors.to_string());
    assert_eq!(
        provenance(csv, "tyre_mass_kg"),
        format!("{:.4}", sm.ring_mass_kg())
    );
    println!(
        "patterned: {} elements, {} DOFs per sector",
        sm.elements.len(),
        sm.cell_dof_count()
    );
    assert_eq!(sm.cell_dof_count(), 9906, "the README's DOFs per sector");
    let csv = "measurements/fe_165-70R13_table4.csv";
    let cfg = load("measurements/165-70R13-table4.toml");
    let mesh = cfg.mesh(true).unwrap();
    assert_eq!(provenance(csv, "tread"), "grooved");
    assert_eq!(provenance(csv, "elements"), mesh.elements.len().to_string());
    assert_eq!(provenance(csv, "nodes_2d"), mesh.node_count().to_string());
    assert_eq!(
        provenance(csv, "tyre_mass_kg"),
        format!("{:.4}", mesh.area_and_ring_mass().1)
    );
    assert_eq!(provenance(csv, "pressure_pa"), cfg.pressure_pa.to_string());
    let materials: Vec<String> = cfg
        .materials
        .iter()
        .map(|(k, v)| format!("{k}: {}", v.describe()))
        .collect();
    assert_eq!(provenance(csv, "region_materials"), materials.join("; "));
}
