//! Import of a 3D sector (tread pitch) mesh from Gmsh (`.msh` format 4.1,
//! ASCII), for the periodic and full models (docs/materials.md §5.2).
//!
//! Conventions: the tyre's axis is Gmsh's y axis, as for the 2D section
//! (x = r, y = z) revolved about y: `r = √(x² + z²)`, axial `z_tyre = y`,
//! `θ = atan2(−z, x)` (a positive Gmsh rotation about +y). The sector is
//! shifted so that its first face lies at θ = 0; its angle must be
//! `2π/pitches`. Volume elements: 27-node hexahedra (type 12) only. Physical
//! groups of dimension 2 (9-node quadrilaterals, type 10): a name containing
//! `clamp` or `bead` fixes its nodes, one containing `load` or `tread`
//! marks the surface where the excitation patch may sit. Physical groups of
//! dimension 3 name material regions (`[fe.materials.<group>]`; the others
//! get the default material and are listed in the notes).
//!
//! The left (θ = 0) and right (θ = h) faces must match: every node on one
//! has a node at the same (r, z) on the other (Gmsh `Periodic Surface`);
//! the first node that does not is named in the error.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use crate::error::{Error, Result};
use crate::fe::element::{hex_point, Material};
use crate::fe::gmsh::Lines;
use crate::fe::material::{Elastic, MaterialAxes};
use crate::fe::sector_mesh::{FaceKind, LoadFace, SectorMesh, Shape};

/// An imported pitch mesh and what the import noted.
#[derive(Debug, Clone)]
pub struct GmshSector {
    /// The sector mesh (`materials[0]` the default material).
    pub mesh: SectorMesh,
    /// Notes for the user (volume groups left at the default material).
    pub notes: Vec<String>,
}

/// Gmsh hex27 node → tensor position (i, j, k), coordinates −1, 0, 1 → 0, 1, 2.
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

/// Gmsh quad9 node → tensor position (u fastest).
const QUAD9: [usize; 9] = [0, 4, 1, 7, 8, 5, 3, 6, 2];

/// Read a Gmsh 4.1 ASCII pitch mesh (see the module docs).
pub fn read(
    path: &Path,
    default: Material,
    materials: &BTreeMap<String, Elastic>,
    pitches: usize,
) -> Result<GmshSector> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path, default, materials, pitches)
}

/// Parse the text of a pitch mesh (see [`read`]).
pub fn parse(
    text: &str,
    path: &Path,
    default: Material,
    materials: &BTreeMap<String, Elastic>,
    pitches: usize,
) -> Result<GmshSector> {
    if pitches < 2 {
        return Err(Error::parameter(
            "fe.pattern.pitches",
            "need at least 2 pitches",
        ));
    }
    let mut l = Lines {
        it: text.lines().enumerate(),
        path,
        line: 0,
    };
    let mut names: HashMap<(i64, i64), String> = HashMap::new();
    let mut entity_phys: HashMap<(i64, i64), Vec<i64>> = HashMap::new();
    let mut node_index: HashMap<u64, usize> = HashMap::new();
    let mut xyz: Vec<[f64; 3]> = Vec::new();
    let mut hexes: Vec<(Vec<u64>, i64)> = Vec::new();
    let mut quads: Vec<(Vec<u64>, i64)> = Vec::new();
    let mut seen_format = false;
    while let Some((i, raw)) = l.it.next() {
        l.line = i + 1;
        match raw.trim() {
            "$MeshFormat" => {
                let f = l.next()?;
                let mut it = f.split_whitespace();
                let ver: f64 = it.next().and_then(|v| v.parse().ok()).unwrap_or(0.0);
                let ft = it.next().unwrap_or("1");
                if !(4.0..5.0).contains(&ver) || ft != "0" {
                    return Err(l.err(format!(
                        "only Gmsh format 4.x ASCII is supported (found version {ver}, file type {ft})"
                    )));
                }
                seen_format = true;
            }
            "$PhysicalNames" => {
                let n: Vec<usize> = l.nums()?;
                for _ in 0..n.first().copied().unwrap_or(0) {
                    let s = l.next()?;
                    let mut it = s.splitn(3, ' ');
                    let dim: i64 = it
                        .next()
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| l.err("bad physical name"))?;
                    let tag: i64 = it
                        .next()
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(|| l.err("bad physical name"))?;
                    let name = it
                        .next()
                        .unwrap_or("")
                        .trim()
                        .trim_matches('"')
                        .to_ascii_lowercase();
                    names.insert((dim, tag), name);
                }
            }
            "$Entities" => {
                let c: Vec<usize> = l.nums()?;
                if c.len() < 4 {
                    return Err(l.err("bad $Entities header"));
                }
                for _ in 0..c[0] {
                    l.next()?;
                }
                for (dim, count) in [(1i64, c[1]), (2, c[2]), (3, c[3])] {
                    for _ in 0..count {
                        let v: Vec<f64> = l.nums()?;
                        if v.len() < 8 {
                            return Err(l.err("bad entity line"));
                        }
                        let tag = v[0] as i64;
                        let np = v[7] as usize;
                        let phys: Vec<i64> = v[8..8 + np.min(v.len() - 8)]
                            .iter()
                            .map(|x| *x as i64)
                            .collect();
                        entity_phys.insert((dim, tag), phys);
                    }
                }
            }
            "$Nodes" => {
                let h: Vec<usize> = l.nums()?;
                for _ in 0..h.first().copied().unwrap_or(0) {
                    let b: Vec<i64> = l.nums()?;
                    if b.len() < 4 {
                        return Err(l.err("bad node block header"));
                    }
                    if b[2] != 0 {
                        return Err(l.err("parametric nodes are not supported"));
                    }
                    let n = b[3] as usize;
                    let mut tags = Vec::with_capacity(n);
                    for _ in 0..n {
                        let t: Vec<u64> = l.nums()?;
                        tags.push(*t.first().ok_or_else(|| l.err("missing node tag"))?);
                    }
                    for t in tags {
                        let x: Vec<f64> = l.nums()?;
                        if x.len() < 3 {
                            return Err(l.err("node needs x y z"));
                        }
                        node_index.insert(t, xyz.len());
                        xyz.push([x[0], x[1], x[2]]);
                    }
                }
            }
            "$Elements" => {
                let h: Vec<usize> = l.nums()?;
                for _ in 0..h.first().copied().unwrap_or(0) {
                    let b: Vec<i64> = l.nums()?;
                    if b.len() < 4 {
                        return Err(l.err("bad element block header"));
                    }
                    let (dim, tag, etype, n) = (b[0], b[1], b[2], b[3] as usize);
                    for _ in 0..n {
                        let e: Vec<u64> = l.nums()?;
                        if e.is_empty() {
                            return Err(l.err("empty element line"));
                        }
                        let conn = e[1..].to_vec();
                        match (dim, etype) {
                            (3, 12) if conn.len() == 27 => hexes.push((conn, tag)),
                            (2, 10) if conn.len() == 9 => quads.push((conn, tag)),
                            (0, _) | (1, _) => {}
                            _ => {
                                return Err(l.err(format!(
                                    "element type {etype} (dimension {dim}) is not supported in a pitch mesh: use 27-node hexahedra (type 12) and 9-node quadrilaterals (type 10) on the boundary groups (Gmsh: Mesh.ElementOrder = 2, Mesh.SecondOrderIncomplete = 0, recombined structured mesh)"
                                )))
                            }
                        }
                    }
                }
            }
            _ => {}
        }
    }
    if !seen_format {
        return Err(Error::parse(path, None, "not a Gmsh file (no $MeshFormat)"));
    }
    if hexes.is_empty() {
        return Err(Error::parse(
            path,
            None,
            "no 27-node hexahedra (type 12) in the pitch mesh",
        ));
    }
    let map = |t: &u64| -> Result<usize> {
        node_index
            .get(t)
            .copied()
            .ok_or_else(|| Error::parse(path, None, format!("element refers to unknown node {t}")))
    };
    // cylindrical coordinates, sector shifted to start at θ = 0
    let mut rtz: Vec<[f64; 3]> = xyz
        .iter()
        .map(|x| [x[0].hypot(x[2]), (-x[2]).atan2(x[0]), x[1]])
        .collect();
    let tmin = rtz.iter().map(|x| x[1]).fold(f64::INFINITY, f64::min);
    let tmax = rtz.iter().map(|x| x[1]).fold(f64::NEG_INFINITY, f64::max);
    if tmax - tmin > std::f64::consts::PI {
        for x in rtz.iter_mut() {
            if x[1] < 0.0 {
                x[1] += 2.0 * std::f64::consts::PI;
            }
        }
    }
    let tmin = rtz.iter().map(|x| x[1]).fold(f64::INFINITY, f64::min);
    for x in rtz.iter_mut() {
        x[1] -= tmin;
    }
    let span = rtz.iter().map(|x| x[1]).fold(0.0, f64::max);
    let h = 2.0 * std::f64::consts::PI / pitches as f64;
    if (span - h).abs() > 1e-6 * h {
        return Err(Error::parse(
            path,
            None,
            format!(
                "the pitch mesh spans {:.6}° about the tyre axis (Gmsh y), but [fe.pattern] pitches = {pitches} needs 360°/{pitches} = {:.6}°",
                span.to_degrees(),
                h.to_degrees()
            ),
        ));
    }
    let rmax = rtz.iter().map(|x| x[0]).fold(0.0, f64::max);
    let tol_t = 1e-7 * h;
    let tol_x = 1e-7 * rmax;
    let mut partner: Vec<Option<usize>> = vec![None; rtz.len()];
    // left-face nodes by position
    let key = |x: &[f64; 3]| ((x[0] / tol_x).round() as i64, (x[2] / tol_x).round() as i64);
    let mut left: HashMap<(i64, i64), usize> = HashMap::new();
    for (i, x) in rtz.iter().enumerate() {
        if x[1] < tol_t {
            left.insert(key(x), i);
        }
    }
    let find = |x: &[f64; 3], table: &HashMap<(i64, i64), usize>| -> Option<usize> {
        let (a, b) = key(x);
        for da in -1..=1 {
            for db in -1..=1 {
                if let Some(&i) = table.get(&(a + da, b + db)) {
                    let y = &rtz[i];
                    if (y[0] - x[0]).abs() < 2.0 * tol_x && (y[2] - x[2]).abs() < 2.0 * tol_x {
                        return Some(i);
                    }
                }
            }
        }
        None
    };
    let mut right: HashMap<(i64, i64), usize> = HashMap::new();
    for (i, x) in rtz.iter().enumerate() {
        if (x[1] - h).abs() < tol_t {
            right.insert(key(x), i);
            match find(x, &left) {
                Some(j) => partner[i] = Some(j),
                None => {
                    return Err(Error::parse(
                        path,
                        None,
                        format!(
                            "the pitch's left and right faces do not match: the node at r = {:.6} m, z = {:.6} m on the face θ = {:.4}° has no node at the same (r, z) on the face θ = 0 (make the mesh periodic: Gmsh `Periodic Surface`)",
                            x[0],
                            x[2],
                            h.to_degrees()
                        ),
                    ))
                }
            }
        }
    }
    for x in rtz.iter().filter(|x| x[1] < tol_t) {
        if find(x, &right).is_none() {
            return Err(Error::parse(
                path,
                None,
                format!(
                    "the pitch's left and right faces do not match: the node at r = {:.6} m, z = {:.6} m on the face θ = 0 has no node at the same (r, z) on the face θ = {:.4}° (make the mesh periodic: Gmsh `Periodic Surface`)",
                    x[0],
                    x[2],
                    h.to_degrees()
                ),
            ));
        }
    }
    // materials of the volume groups
    let volume_groups: BTreeSet<String> = names
        .iter()
        .filter(|((d, _), _)| *d == 3)
        .map(|(_, n)| n.clone())
        .collect();
    for name in materials.keys() {
        if !volume_groups.contains(&name.to_ascii_lowercase()) {
            let present: Vec<&str> = volume_groups.iter().map(|s| s.as_str()).collect();
            return Err(Error::parse(
                path,
                None,
                format!(
                    "[fe.materials.{name}] names no physical volume group of the pitch mesh (groups present: {})",
                    if present.is_empty() {
                        "none".to_string()
                    } else {
                        present.join(", ")
                    }
                ),
            ));
        }
    }
    let mut mats = vec![Elastic::Isotropic(default)];
    let mut index_of: HashMap<String, usize> = HashMap::new();
    for (name, m) in materials {
        index_of.insert(name.to_ascii_lowercase(), mats.len());
        mats.push(*m);
    }
    let material_of = |tag: i64| -> Result<usize> {
        let mut found: Option<(&str, usize)> = None;
        for g in entity_phys
            .get(&(3, tag))
            .map(|v| v.as_slice())
            .unwrap_or(&[])
        {
            let Some(name) = names.get(&(3, *g)) else {
                continue;
            };
            if let Some(&i) = index_of.get(name) {
                if let Some((other, _)) = found {
                    return Err(Error::parse(
                        path,
                        None,
                        format!(
                            "volume entity {tag} is in groups `{other}` and `{name}`, both given a material"
                        ),
                    ));
                }
                found = Some((name, i));
            }
        }
        Ok(found.map(|(_, i)| i).unwrap_or(0))
    };
    let mut mesh = SectorMesh {
        sectors: pitches,
        nodes: rtz.clone(),
        clamped: vec![false; rtz.len()],
        partner,
        elements: Vec::new(),
        shape: Vec::new(),
        element_material: Vec::new(),
        materials: mats,
        material_axes: MaterialAxes::Cylindrical,
        section: None,
        theta_elements: 1,
        theta_order: 2,
        load_faces: Vec::new(),
    };
    for (conn, tag) in &hexes {
        let g: Vec<usize> = conn.iter().map(map).collect::<Result<_>>()?;
        let mut c = vec![0usize; 27];
        for (gi, &(i, j, k)) in HEX27.iter().enumerate() {
            c[k * 9 + j * 3 + i] = g[gi];
        }
        let xs: Vec<[f64; 3]> = c.iter().map(|&n| rtz[n]).collect();
        if hex_point(&xs, [0.0; 3]).is_none() {
            // left-handed numbering: mirror the first local direction
            let orig = c.clone();
            for k in 0..3 {
                for j in 0..3 {
                    for i in 0..3 {
                        c[k * 9 + j * 3 + i] = orig[k * 9 + j * 3 + (2 - i)];
                    }
                }
            }
        }
        mesh.elements.push(c);
        mesh.shape.push(Shape::Hex27);
        mesh.element_material.push(material_of(*tag)?);
    }
    let defaulted: Vec<&str> = volume_groups
        .iter()
        .filter(|n| !index_of.contains_key(*n))
        .map(|s| s.as_str())
        .collect();
    let mut notes = Vec::new();
    if !defaulted.is_empty() {
        notes.push(format!(
            "{}: volume group(s) {} have no [fe.materials.<group>] table and get the default [material]",
            path.display(),
            defaulted.join(", ")
        ));
    }
    for (conn, tag) in &quads {
        let g: Vec<usize> = conn.iter().map(map).collect::<Result<_>>()?;
        let mut c = vec![0usize; 9];
        for (gi, &t) in QUAD9.iter().enumerate() {
            c[t] = g[gi];
        }
        let groups = entity_phys.get(&(2, *tag)).cloned().unwrap_or_default();
        for grp in groups {
            let name = names.get(&(2, grp)).cloned().unwrap_or_default();
            if name.contains("clamp") || name.contains("bead") {
                for &n in &c {
                    mesh.clamped[n] = true;
                }
            }
            if name.contains("load") || name.contains("tread") {
                mesh.load_faces.push(load_face(&c, &rtz, h));
            }
        }
    }
    // a clamped right-face node clamps its partner and vice versa
    for i in 0..mesh.nodes.len() {
        if let Some(j) = mesh.partner[i] {
            let c = mesh.clamped[i] || mesh.clamped[j];
            mesh.clamped[i] = c;
            mesh.clamped[j] = c;
        }
    }
    // nodes no element uses (e.g. geometry points) carry no DOFs: clamp them
    let mut used = vec![false; mesh.nodes.len()];
    for c in &mesh.elements {
        for &n in c {
            used[n] = true;
        }
    }
    for i in 0..mesh.nodes.len() {
        if let Some(j) = mesh.partner[i] {
            let u = used[i] || used[j];
            used[i] = u;
            used[j] = u;
        }
    }
    for (i, u) in used.iter().enumerate() {
        if !u {
            mesh.clamped[i] = true;
        }
    }
    if !mesh.clamped.iter().zip(&used).any(|(c, u)| *c && *u) {
        return Err(Error::parse(
            path,
            None,
            "no clamped boundary: add a physical surface group named `bead` (or `clamp`)",
        ));
    }
    if mesh.load_faces.is_empty() {
        return Err(Error::parse(
            path,
            None,
            "no load surface: add a physical surface group named `tread` (or `load`)",
        ));
    }
    mesh.validate()
        .map_err(|e| Error::parse(path, None, e.to_string()))?;
    Ok(GmshSector { mesh, notes })
}

/// A tread face: swept (exact θ integration) when one of its local
/// directions runs along θ at constant (r, z) with equally spaced nodes and
/// the other lies in a plane θ = const; general otherwise.
fn load_face(c: &[usize], rtz: &[[f64; 3]], h: f64) -> LoadFace {
    let at = |i: usize, j: usize| rtz[c[j * 3 + i]];
    let scale = (0..9).map(|k| rtz[c[k]][0]).fold(0.0, f64::max);
    let tol = 1e-9 * scale.max(f64::MIN_POSITIVE);
    // θ along u (index i) and the edge along v (index j), or transposed
    for transposed in [false, true] {
        let x = |b: usize, e: usize| if transposed { at(e, b) } else { at(b, e) };
        let mut ok = true;
        for e in 0..3 {
            for b in 1..3 {
                let (p, q) = (x(b, e), x(0, e));
                ok &= (p[0] - q[0]).abs() < tol && (p[2] - q[2]).abs() < tol;
            }
            let (t0, t1, t2) = (x(0, e)[1], x(1, e)[1], x(2, e)[1]);
            ok &= (t1 - 0.5 * (t0 + t2)).abs() < 1e-9 * h && (t2 - t0).abs() > 1e-9 * h;
            ok &= (x(0, e)[1] - x(0, 0)[1]).abs() < 1e-9 * h
                && (x(2, e)[1] - x(2, 0)[1]).abs() < 1e-9 * h;
        }
        if !ok {
            continue;
        }
        let rev = x(2, 0)[1] < x(0, 0)[1];
        let bmap = |b: usize| if rev { 2 - b } else { b };
        let mut nodes = vec![0; 9];
        for b in 0..3 {
            for e in 0..3 {
                let (i, j) = if transposed {
                    (e, bmap(b))
                } else {
                    (bmap(b), e)
                };
                nodes[b * 3 + e] = c[j * 3 + i];
            }
        }
        let edge: Vec<[f64; 2]> = (0..3)
            .map(|e| {
                let p = rtz[nodes[e]];
                [p[0], p[2]]
            })
            .collect();
        let (t0, t2) = (rtz[nodes[0]][1], rtz[nodes[6]][1]);
        return LoadFace {
            nodes,
            kind: FaceKind::Swept {
                edge,
                fractions: (t0 / h, t2 / h),
            },
        };
    }
    LoadFace {
        nodes: c.to_vec(),
        kind: FaceKind::General,
    }
}
