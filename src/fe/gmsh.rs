//! Import of a 2D cross-section mesh from Gmsh (`.msh` format 4.1, ASCII).
//!
//! Conventions: Gmsh x is the radius r, y the axial coordinate z (metres).
//! Surface elements must be all 4-node (type 3) or all 9-node (type 10)
//! quadrilaterals. Physical groups of dimension 1 name boundaries: a name
//! containing `clamp` or `bead` fixes its nodes (the bead seat); a name
//! containing `load` or `tread` marks the surface where the excitation patch
//! may sit; a name containing `pressure` or `inner` marks the carcass's
//! inner surface, loaded by the inflation pressure (docs/prestress.md §5.1).
//! Physical groups of dimension 2 name material regions: a region
//! whose (lower-case) name is a key of the `materials` map gets that
//! material (the tyre file's `[fe.materials.<group>]` tables), every other
//! region and any surface element in no group gets the default
//! (`[fe]`/`[material]`) material; the regions left at the default are
//! listed in [`GmshSection::notes`]. A map key naming no dimension-2 group
//! of the file is an error naming it and the groups present, and so is a
//! surface entity in two groups that both have a material.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::Path;

use crate::error::{Error, Result};
use crate::fe::element::Material;
use crate::fe::material::{Elastic, MaterialAxes};
use crate::fe::mesh::Mesh2d;

/// Line reader with the file name and line number for errors.
pub(crate) struct Lines<'a> {
    pub(crate) it: std::iter::Enumerate<std::str::Lines<'a>>,
    pub(crate) path: &'a Path,
    pub(crate) line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn next(&mut self) -> Result<&'a str> {
        match self.it.next() {
            Some((i, l)) => {
                self.line = i + 1;
                Ok(l.trim())
            }
            None => Err(Error::parse(
                self.path,
                Some(self.line),
                "unexpected end of file",
            )),
        }
    }
    pub(crate) fn err(&self, msg: impl Into<String>) -> Error {
        Error::parse(self.path, Some(self.line), msg)
    }
    pub(crate) fn nums<T: std::str::FromStr>(&mut self) -> Result<Vec<T>> {
        let l = self.next()?;
        l.split_whitespace()
            .map(|t| {
                t.parse::<T>()
                    .map_err(|_| self.err(format!("`{t}` is not a number")))
            })
            .collect()
    }
}

/// An imported cross-section and what the import noted.
#[derive(Debug, Clone)]
pub struct GmshSection {
    /// The mesh, `materials[0]` the default material, then one entry per
    /// physical surface group given its own material (in name order).
    pub mesh: Mesh2d,
    /// Notes for the user (surface groups left at the default material).
    pub notes: Vec<String>,
}

/// Read a Gmsh 4.1 ASCII cross-section mesh (see the module docs).
/// `default` is the material of every region not named in `materials`
/// (keys: lower-case dimension-2 physical group names).
/// `order` is only used to check the element type (1: 4-node, 2: 9-node).
pub fn read(
    path: &Path,
    default: Material,
    materials: &BTreeMap<String, Elastic>,
    order: usize,
) -> Result<GmshSection> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse(&text, path, default, materials, order)
}

/// Parse the text of a `.msh` file (see [`read`]).
pub fn parse(
    text: &str,
    path: &Path,
    default: Material,
    materials: &BTreeMap<String, Elastic>,
    order: usize,
) -> Result<GmshSection> {
    parse_with(text, path, default, materials, order, true)
}

/// [`parse`] for a free body (e.g. a free ring for modal checks): neither a
/// clamped (`bead`) nor a load (`tread`) group is required.
pub fn parse_free(
    text: &str,
    path: &Path,
    default: Material,
    materials: &BTreeMap<String, Elastic>,
    order: usize,
) -> Result<GmshSection> {
    parse_with(text, path, default, materials, order, false)
}

fn parse_with(
    text: &str,
    path: &Path,
    default: Material,
    materials: &BTreeMap<String, Elastic>,
    order: usize,
    require_boundaries: bool,
) -> Result<GmshSection> {
    let mut l = Lines {
        it: text.lines().enumerate(),
        path,
        line: 0,
    };
    let mut names: HashMap<(i64, i64), String> = HashMap::new();
    let mut entity_phys: HashMap<(i64, i64), Vec<i64>> = HashMap::new();
    let mut node_index: HashMap<u64, usize> = HashMap::new();
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut quads: Vec<(Vec<u64>, i64)> = Vec::new();
    let mut lines: Vec<(Vec<u64>, i64)> = Vec::new();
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
                    l.next()?; // points: tag x y z numPhys tags — not needed
                }
                for (dim, count) in [(1i64, c[1]), (2, c[2]), (3, c[3])] {
                    for _ in 0..count {
                        let v: Vec<f64> = l.nums()?;
                        // tag minx miny minz maxx maxy maxz numPhys tags... numBound ...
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
                for _ in 0..h[0] {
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
                        if x.len() < 2 {
                            return Err(l.err("node needs x y z"));
                        }
                        node_index.insert(t, nodes.len());
                        nodes.push([x[0], x[1]]);
                    }
                }
            }
            "$Elements" => {
                let h: Vec<usize> = l.nums()?;
                for _ in 0..h[0] {
                    let b: Vec<i64> = l.nums()?;
                    if b.len() < 4 {
                        return Err(l.err("bad element block header"));
                    }
                    let (dim, tag, etype, n) = (b[0], b[1], b[2], b[3] as usize);
                    for _ in 0..n {
                        let e: Vec<u64> = l.nums()?;
                        let conn = e[1..].to_vec();
                        match (dim, etype) {
                            (2, 3) if order == 1 && conn.len() == 4 => {
                                let t = [0, 1, 3, 2];
                                quads.push((t.iter().map(|&i| conn[i]).collect(), tag));
                            }
                            (2, 10) if order == 2 && conn.len() == 9 => {
                                let t = [0, 4, 1, 7, 8, 5, 3, 6, 2];
                                quads.push((t.iter().map(|&i| conn[i]).collect(), tag));
                            }
                            (1, 1) if order == 1 && conn.len() == 2 => lines.push((conn, tag)),
                            (1, 8) if order == 2 && conn.len() == 3 => {
                                lines.push((vec![conn[0], conn[2], conn[1]], tag))
                            }
                            (0, 15) => {}
                            _ => {
                                return Err(l.err(format!(
                                    "element type {etype} (dimension {dim}) is not supported with element order {order}: use {}",
                                    if order == 2 { "9-node quadrilaterals (type 10) and 3-node lines (type 8)" } else { "4-node quadrilaterals (type 3) and 2-node lines (type 1)" }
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
    let map = |t: &u64| -> Result<usize> {
        node_index
            .get(t)
            .copied()
            .ok_or_else(|| Error::parse(path, None, format!("element refers to unknown node {t}")))
    };
    let mut mesh = Mesh2d {
        order,
        clamped: vec![false; nodes.len()],
        nodes,
        elements: Vec::new(),
        element_material: Vec::new(),
        materials: vec![default.into()],
        material_axes: MaterialAxes::Cylindrical,
        load_edges: Vec::new(),
        pressure_edges: Vec::new(),
    };
    // material regions: dimension-2 physical groups
    let surface_groups: BTreeSet<String> = names
        .iter()
        .filter(|((d, _), _)| *d == 2)
        .map(|(_, n)| n.clone())
        .collect();
    for name in materials.keys() {
        if !surface_groups.contains(&name.to_ascii_lowercase()) {
            let present: Vec<&str> = surface_groups.iter().map(|s| s.as_str()).collect();
            return Err(Error::parse(
                path,
                None,
                format!(
                    "[fe.materials.{name}] names no physical surface group of the mesh (groups present: {})",
                    if present.is_empty() { "none".to_string() } else { present.join(", ") }
                ),
            ));
        }
    }
    let mut index_of: HashMap<String, usize> = HashMap::new();
    for (name, m) in materials {
        index_of.insert(name.to_ascii_lowercase(), mesh.materials.len());
        mesh.materials.push(*m);
    }
    let mut entity_material: HashMap<i64, usize> = HashMap::new();
    let mut material_of = |tag: i64| -> Result<usize> {
        if let Some(m) = entity_material.get(&tag) {
            return Ok(*m);
        }
        let mut found: Option<(&str, usize)> = None;
        for g in entity_phys
            .get(&(2, tag))
            .map(|v| v.as_slice())
            .unwrap_or(&[])
        {
            let Some(name) = names.get(&(2, *g)) else {
                continue;
            };
            if let Some(&i) = index_of.get(name) {
                if let Some((other, _)) = found {
                    return Err(Error::parse(
                        path,
                        None,
                        format!(
                            "surface entity {tag} is in groups `{other}` and `{name}`, both given a material"
                        ),
                    ));
                }
                found = Some((name, i));
            }
        }
        let m = found.map(|(_, i)| i).unwrap_or(0);
        entity_material.insert(tag, m);
        Ok(m)
    };
    for (conn, tag) in &quads {
        let c: Vec<usize> = conn.iter().map(map).collect::<Result<_>>()?;
        mesh.elements.push(c);
        mesh.element_material.push(material_of(*tag)?);
    }
    let defaulted: Vec<&str> = surface_groups
        .iter()
        .filter(|n| !index_of.contains_key(*n))
        .map(|s| s.as_str())
        .collect();
    let mut notes = Vec::new();
    if !defaulted.is_empty() {
        notes.push(format!(
            "{}: surface group(s) {} have no [fe.materials.<group>] table and get the default [material]",
            path.display(),
            defaulted.join(", ")
        ));
    }
    for (conn, tag) in &lines {
        let c: Vec<usize> = conn.iter().map(map).collect::<Result<_>>()?;
        let groups = entity_phys.get(&(1, *tag)).cloned().unwrap_or_default();
        for g in groups {
            let name = names.get(&(1, g)).cloned().unwrap_or_default();
            if name.contains("clamp") || name.contains("bead") {
                for &n in &c {
                    mesh.clamped[n] = true;
                }
            }
            if name.contains("load") || name.contains("tread") {
                mesh.load_edges.push(c.clone());
            }
            if name.contains("pressure") || name.contains("inner") {
                mesh.pressure_edges.push(c.clone());
            }
        }
    }
    // orient elements (Gmsh may number clockwise in the r–z plane)
    let p = order;
    for e in 0..mesh.elements.len() {
        if crate::fe::element::element_area(p, &mesh.element_coords(e)).is_err() {
            let conn = mesh.elements[e].clone();
            for b in 0..=p {
                for a in 0..=p {
                    mesh.elements[e][b * (p + 1) + a] = conn[b * (p + 1) + (p - a)];
                }
            }
        }
    }
    mesh.validate()
        .map_err(|e| Error::parse(path, None, e.to_string()))?;
    if require_boundaries && !mesh.clamped.iter().any(|c| *c) {
        return Err(Error::parse(
            path,
            None,
            "no clamped boundary: add a physical line group named `bead` (or `clamp`)",
        ));
    }
    if require_boundaries && mesh.load_edges.is_empty() {
        return Err(Error::parse(
            path,
            None,
            "no load surface: add a physical line group named `tread` (or `load`)",
        ));
    }
    Ok(GmshSection { mesh, notes })
}
