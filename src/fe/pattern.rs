//! Tread patterns: the periodic model's sector is one tread pitch
//! (docs/materials.md §5.2, paper Fig. 4). Lateral (transverse) grooves make
//! the sector genuinely 3D — not an extrusion of the cross-section — so the
//! harmonic model no longer applies, while the periodic and full models do
//! (the ring is still periodic, N = number of pitches).
//!
//! A pitch is built from a finer sector mesh: the parametric cross-section,
//! meshed with top rows down to the pattern depth, is swept over the pitch
//! angle `h = 2π/N` with `theta_elements` elements in θ, and the top-row
//! elements whose centre lies in a lateral groove are removed. A groove is
//! the band of half-width `w / (2 cos α)` (measured along the circumference)
//! about the centre line `θ_g(z) = h·offset + z tan α / R_o` (α the angle to
//! the axial direction, R_o the tread radius), within its axial extent
//! `[z0, z1]`; the tread outside every extent is ribs (the circumferential
//! grooves of `--grooved` are cut as before). Each extent may have its own
//! offset (staggered blocks). Block edges follow the elements: the removed
//! set is the groove rasterised on the θ × z element grid.
//!
//! A pattern of zero depth removes nothing and builds the smooth tyre's
//! sector mesh itself; with one element per pitch that is the periodic
//! model's usual sector, bit for bit.

use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::fe::mesh::{LayeredSection, TyreSection};
use crate::fe::sector_mesh::SectorMesh;

/// One axial band cut by the lateral grooves (a row of blocks).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockRow {
    /// Axial start, m.
    pub z0_m: f64,
    /// Axial end, m.
    pub z1_m: f64,
    /// Groove centre line at z = 0 as a fraction of the pitch (0.5: θ = 0
    /// is mid-block).
    pub offset: f64,
}

/// A tread pattern (`[fe.pattern]`).
#[derive(Debug, Clone, PartialEq)]
pub struct TreadPattern {
    /// Pitches around the circumference (= sectors N of the periodic and
    /// full models).
    pub pitches: usize,
    /// Depth of the lateral grooves, m (0: no pattern).
    pub depth_m: f64,
    /// Width of a lateral groove (perpendicular to it), m.
    pub width_m: f64,
    /// Angle of the grooves to the axial direction, rad.
    pub angle_rad: f64,
    /// The block rows; the tread outside them is ribs.
    pub block_rows: Vec<BlockRow>,
    /// Elements per pitch in θ.
    pub theta_elements: usize,
    /// A Gmsh pitch mesh (27-node hexahedra) instead of the generated one.
    pub mesh_file: Option<PathBuf>,
}

impl TreadPattern {
    /// Check the values (names the `[fe.pattern]` key).
    pub fn check(&self, section: &TyreSection) -> Result<()> {
        let key = |k: &str| format!("fe.pattern.{k}");
        if self.pitches < 2 {
            return Err(Error::parameter(key("pitches"), "need at least 2 pitches"));
        }
        if self.theta_elements == 0 {
            return Err(Error::parameter(key("theta_elements"), "must be ≥ 1"));
        }
        if !(self.depth_m.is_finite() && self.depth_m >= 0.0) {
            return Err(Error::parameter(
                key("depth_m"),
                format!("must be ≥ 0, got {}", self.depth_m),
            ));
        }
        if self.depth_m > 0.0 && !(self.width_m.is_finite() && self.width_m > 0.0) {
            return Err(Error::parameter(
                key("width_m"),
                format!("must be > 0, got {}", self.width_m),
            ));
        }
        if !(self.angle_rad.is_finite() && self.angle_rad.abs() < 1.4) {
            return Err(Error::parameter(
                key("angle_deg"),
                format!(
                    "must be between −80° and 80°, got {:.1}°",
                    self.angle_rad.to_degrees()
                ),
            ));
        }
        let b2 = section.tread_width_m / 2.0;
        for r in &self.block_rows {
            if !(r.z0_m < r.z1_m && r.z0_m >= -b2 - 1e-12 && r.z1_m <= b2 + 1e-12) {
                return Err(Error::parameter(
                    key("block_rows_m"),
                    format!(
                        "each row [z0, z1] needs −b/2 ≤ z0 < z1 ≤ b/2 (b/2 = {b2} m), got [{}, {}]",
                        r.z0_m, r.z1_m
                    ),
                ));
            }
            if !r.offset.is_finite() {
                return Err(Error::parameter(
                    key("block_rows_m"),
                    "offset must be finite",
                ));
            }
        }
        let pitch = 2.0 * std::f64::consts::PI * section.outer_radius_m() / self.pitches as f64;
        if self.depth_m > 0.0 && self.width_m / self.angle_rad.cos() >= pitch {
            return Err(Error::parameter(
                key("width_m"),
                format!(
                    "a lateral groove {} m wide (along the circumference {:.4} m) does not fit in the pitch of {:.4} m",
                    self.width_m,
                    self.width_m / self.angle_rad.cos(),
                    pitch
                ),
            ));
        }
        Ok(())
    }

    /// The section with the top rows this pattern needs.
    pub fn section(&self, base: &TyreSection) -> TyreSection {
        let mut s = base.clone();
        if self.depth_m > 0.0 {
            s.pattern_depth_m = self.depth_m;
            s.pattern_breaks_m = self
                .block_rows
                .iter()
                .flat_map(|r| [r.z0_m, r.z1_m])
                .collect();
        }
        s
    }

    /// Is the point (θ, z) of a pitch (θ ∈ [0, h]) inside a lateral groove?
    pub fn in_groove(&self, theta: f64, z: f64, outer_radius_m: f64) -> bool {
        let h = 2.0 * std::f64::consts::PI / self.pitches as f64;
        let half = self.width_m / (2.0 * self.angle_rad.cos()) / outer_radius_m;
        self.block_rows.iter().any(|r| {
            if z < r.z0_m || z > r.z1_m {
                return false;
            }
            let centre = h * r.offset + z * self.angle_rad.tan() / outer_radius_m;
            let d = (theta - centre).rem_euclid(h);
            d.min(h - d) < half
        })
    }

    /// The pitch's sector mesh: the parametric section `base` (with the
    /// circumferential grooves cut when `grooved`) swept over the pitch with
    /// `theta_elements` elements of order `theta_order` in θ, less the
    /// lateral grooves. Errors when the pattern cuts nothing although it has
    /// depth and block rows (grooves narrower than the θ elements).
    pub fn sector_mesh(
        &self,
        base: &TyreSection,
        grooved: bool,
        theta_order: usize,
    ) -> Result<SectorMesh> {
        self.check(base)?;
        let mut s = self.section(base);
        s.grooved = grooved;
        let LayeredSection {
            mesh,
            pattern_layer,
            ..
        } = s.mesh_layered()?;
        let ns = self.theta_elements;
        let h = 2.0 * std::f64::consts::PI / self.pitches as f64;
        let ro = s.outer_radius_m();
        let centre_z: Vec<f64> = (0..mesh.elements.len())
            .map(|e| {
                let c = mesh.element_coords(e);
                c.iter().map(|x| x[1]).sum::<f64>() / c.len() as f64
            })
            .collect();
        let removed = |e: usize, j: usize| -> bool {
            pattern_layer[e] && {
                let theta = h * (j as f64 + 0.5) / ns as f64;
                self.in_groove(theta, centre_z[e], ro)
            }
        };
        let cut = (0..mesh.elements.len())
            .flat_map(|e| (0..ns).map(move |j| (e, j)))
            .filter(|&(e, j)| removed(e, j))
            .count();
        if self.depth_m > 0.0 && !self.block_rows.is_empty() && cut == 0 {
            return Err(Error::parameter(
                "fe.pattern.theta_elements",
                format!(
                    "the lateral grooves ({} m wide) remove no element of the {} θ-elements per pitch ({:.4} m each at the tread): use more theta_elements or wider grooves",
                    self.width_m,
                    ns,
                    h * ro / ns as f64
                ),
            ));
        }
        SectorMesh::sweep_keeping(&mesh, self.pitches, ns, theta_order, &|e, j| !removed(e, j))
    }
}
