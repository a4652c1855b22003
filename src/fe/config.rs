//! FE settings from a tyre description's `[fe]` section (plus `[geometry]`
//! and `[material]`), and the one-call driver used by the CLI.
//!
//! `[fe]` keys (all optional; SI units):
//! `tread_thickness_m`, `sidewall_thickness_m`, `bead_half_width_m`,
//! `sidewall_bulge_m`, `density_kg_m3`, `young_pa`, `poisson`,
//! `element_order`, `tread_element_m`, `sidewall_elements`,
//! `thickness_elements`, `groove_positions_m` (array), `groove_width_m`,
//! `groove_depth_m`, `sectors`, `theta_order`, `alpha_per_s`, `beta_s`,
//! `loss_factor`, `patch_radius_m`, `receiver_theta_rad`, `receiver_z_m`,
//! `max_order`, `harmonic_tolerance`, `solver` (`"modal"` or `"direct"`),
//! `modal_cutoff_factor`, `mesh` (path of a Gmsh `.msh`, relative
//! to the tyre file), `materials` (tables `[fe.materials.<group>]`, one per
//! physical surface group of the Gmsh mesh, keys `young_pa`, `poisson`,
//! `density_kg_m3`; a key left out takes the default material's value).
//! `[geometry]`: `rim_radius_m`, `section_width_m`
//! (tread width), `sidewall_height_m`, `tread_thickness_m`. `[material]`:
//! `young_pa`, `poisson`, `density_kg_m3`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use serde_json::Value;

use crate::error::{Error, Result};
use crate::fe::assembly::Damping;
use crate::fe::element::Material;
use crate::fe::excitation::Patch;
use crate::fe::full::FullModel;
use crate::fe::harmonic::{HarmonicModel, HarmonicOptions};
use crate::fe::mesh::{Grooves, Mesh2d, TyreSection};
use crate::fe::periodic::PeriodicModel;
use crate::fe::{Mode, Response, SolveOptions, Solver};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// Which FE solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// One sector with the Bloch condition, summed over harmonics.
    Periodic,
    /// Semi-analytical: exact Fourier dependence on the cross-section.
    Harmonic,
    /// The N sectors assembled and solved directly.
    Full,
}

impl Method {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Method::Periodic => "periodic",
            Method::Harmonic => "harmonic",
            Method::Full => "full",
        }
    }
}

/// Everything the FE solvers need.
#[derive(Debug, Clone)]
pub struct FeConfig {
    /// Parametric section (used when `mesh_file` is None).
    pub section: TyreSection,
    /// Grooves as given in the file (applied when `grooved`).
    pub grooves: Option<Grooves>,
    /// Gmsh cross-section file.
    pub mesh_file: Option<PathBuf>,
    /// Materials of the Gmsh mesh's physical surface groups (lower-case
    /// group name → material), from `[fe.materials.<group>]`; regions not
    /// named get `section.material`.
    pub materials: BTreeMap<String, Material>,
    /// Damping.
    pub damping: Damping,
    /// Drive patch radius, m.
    pub patch_radius_m: f64,
    /// Separate receiver (the paper's position 2), if any.
    pub receiver: Option<Patch>,
    /// Sectors N of the periodic and full models.
    pub sectors: usize,
    /// Lagrange order in θ.
    pub theta_order: usize,
    /// Truncation of the harmonic model.
    pub harmonic: HarmonicOptions,
    /// Direct or modal solution per harmonic.
    pub solve: SolveOptions,
    /// Stops [`compute`] before its next frequency line or harmonic once set
    /// (by another thread; default: never).
    pub cancel: crate::fe::Cancel,
}

impl Default for FeConfig {
    fn default() -> Self {
        FeConfig {
            section: TyreSection::default(),
            grooves: Some(default_grooves()),
            mesh_file: None,
            materials: BTreeMap::new(),
            damping: Damping::default(),
            patch_radius_m: 0.005,
            receiver: None,
            sectors: 120,
            theta_order: 2,
            harmonic: HarmonicOptions::default(),
            solve: SolveOptions::default(),
            cancel: Default::default(),
        }
    }
}

/// Four circumferential grooves, 10 mm wide, 6 mm deep at z = ±20, ±50 mm.
pub fn default_grooves() -> Grooves {
    Grooves {
        centres_m: vec![-0.05, -0.02, 0.02, 0.05],
        width_m: 0.01,
        depth_m: 0.006,
    }
}

const MATERIAL_KEYS: [&str; 3] = [YOUNG_PA, POISSON, DENSITY_KG_M3];

const FE_KEYS: [&str; 28] = [
    "materials",
    "solver",
    "modal_cutoff_factor",
    TREAD_THICKNESS_M,
    "sidewall_thickness_m",
    "bead_half_width_m",
    "sidewall_bulge_m",
    DENSITY_KG_M3,
    YOUNG_PA,
    POISSON,
    "element_order",
    "tread_element_m",
    "sidewall_elements",
    "thickness_elements",
    "groove_positions_m",
    "groove_width_m",
    "groove_depth_m",
    "sectors",
    "theta_order",
    ALPHA_PER_S,
    BETA_S,
    "loss_factor",
    "patch_radius_m",
    "receiver_theta_rad",
    "receiver_z_m",
    "max_order",
    "harmonic_tolerance",
    "mesh",
];

/// The cross-section values a tyre description's shared sections set:
/// (section, key, the field of [`TyreSection`]).
type SectionField = (&'static str, &'static str, fn(&mut TyreSection) -> &mut f64);
const SECTION_FROM_TYRE: [SectionField; 7] = [
    ("geometry", RIM_RADIUS_M, |s| &mut s.rim_radius_m),
    ("geometry", SECTION_WIDTH_M, |s| &mut s.tread_width_m),
    ("geometry", SIDEWALL_HEIGHT_M, |s| &mut s.sidewall_height_m),
    ("geometry", TREAD_THICKNESS_M, |s| &mut s.tread_thickness_m),
    ("material", YOUNG_PA, |s| &mut s.material.young_pa),
    ("material", POISSON, |s| &mut s.material.poisson),
    ("material", DENSITY_KG_M3, |s| &mut s.material.density_kg_m3),
];

impl FeConfig {
    /// The cross-section values `tyre` does not give, as `[section] key = value`
    /// of the built-in 165/70R13 defaults that [`FeConfig::from_tyre`] uses instead.
    pub fn builtin_defaults_used(tyre: &TyreDescription) -> Result<Vec<String>> {
        let mut builtin = FeConfig::default().section;
        let mut out = Vec::new();
        for (section, key, field) in SECTION_FROM_TYRE {
            if tyre.number(section, key)?.is_none() {
                out.push(format!("[{section}] {key} = {}", *field(&mut builtin)));
            }
        }
        Ok(out)
    }

    /// Read the settings from a tyre description (defaults for what is absent).
    pub fn from_tyre(tyre: &TyreDescription) -> Result<Self> {
        let mut c = FeConfig::default();
        for (section, key, field) in SECTION_FROM_TYRE {
            if let Some(v) = tyre.number(section, key)? {
                *field(&mut c.section) = v;
            }
        }
        let where_ = tyre
            .path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "tyre description".into());
        let Some(fe) = tyre.raw_section("fe") else {
            return Ok(c);
        };
        let Value::Object(map) = fe else {
            return Err(Error::parse(
                &where_,
                None,
                "`fe` must be a section (table)",
            ));
        };
        let mut receiver = Patch {
            theta_rad: 0.0,
            z_m: 0.0,
            radius_m: 0.0,
        };
        let mut has_receiver = false;
        let mut grooves = default_grooves();
        let mut region_tables: Vec<(String, [Option<f64>; 3])> = Vec::new();
        for (k, v) in map {
            if !FE_KEYS.contains(&k.as_str()) {
                return Err(Error::parse(
                    &where_,
                    None,
                    format!("[fe] unknown key `{k}` (known: {})", FE_KEYS.join(", ")),
                ));
            }
            let num = || -> Result<f64> {
                v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                    Error::parse(
                        &where_,
                        None,
                        format!("[fe] {k}: expected a finite number, got {v}"),
                    )
                })
            };
            let count = || -> Result<usize> {
                let x = num()?;
                if x >= 1.0 && x.fract() == 0.0 && x < 1e7 {
                    Ok(x as usize)
                } else {
                    Err(Error::parse(
                        &where_,
                        None,
                        format!("[fe] {k}: expected a positive integer, got {v}"),
                    ))
                }
            };
            let s = &mut c.section;
            match k.as_str() {
                TREAD_THICKNESS_M => s.tread_thickness_m = num()?,
                "sidewall_thickness_m" => s.sidewall_thickness_m = num()?,
                "bead_half_width_m" => s.bead_half_width_m = num()?,
                "sidewall_bulge_m" => s.sidewall_bulge_m = num()?,
                DENSITY_KG_M3 => s.material.density_kg_m3 = num()?,
                YOUNG_PA => s.material.young_pa = num()?,
                POISSON => s.material.poisson = num()?,
                "element_order" => s.order = count()?,
                "tread_element_m" => s.tread_element_m = num()?,
                "sidewall_elements" => s.sidewall_elements = count()?,
                "thickness_elements" => s.thickness_elements = count()?,
                "groove_positions_m" => {
                    let arr = v.as_array().ok_or_else(|| {
                        Error::parse(
                            &where_,
                            None,
                            "[fe] groove_positions_m: expected an array of numbers",
                        )
                    })?;
                    grooves.centres_m = arr
                        .iter()
                        .map(|x| {
                            x.as_f64().ok_or_else(|| {
                                Error::parse(
                                    &where_,
                                    None,
                                    format!("[fe] groove_positions_m: `{x}` is not a number"),
                                )
                            })
                        })
                        .collect::<Result<_>>()?;
                }
                "groove_width_m" => grooves.width_m = num()?,
                "groove_depth_m" => grooves.depth_m = num()?,
                "sectors" => c.sectors = count()?,
                "theta_order" => c.theta_order = count()?,
                ALPHA_PER_S => c.damping.alpha_per_s = num()?,
                BETA_S => c.damping.beta_s = num()?,
                "loss_factor" => c.damping.loss_factor = num()?,
                "patch_radius_m" => c.patch_radius_m = num()?,
                "receiver_theta_rad" => {
                    receiver.theta_rad = num()?;
                    has_receiver = true;
                }
                "receiver_z_m" => {
                    receiver.z_m = num()?;
                    has_receiver = true;
                }
                "max_order" => c.harmonic.max_order = count()?,
                "modal_cutoff_factor" => {
                    let f = num()?;
                    if !(f.is_finite() && f >= 1.0) {
                        return Err(Error::parse(
                            &where_,
                            None,
                            format!(
                                "[fe] modal_cutoff_factor: must be ≥ 1 (modes up to at least the highest frequency), got {f}"
                            ),
                        ));
                    }
                    c.solve.cutoff_factor = f;
                }
                "solver" => {
                    c.solve.solver = match v.as_str() {
                        Some("modal") => Solver::Modal,
                        Some("direct") => Solver::Direct,
                        _ => {
                            return Err(Error::parse(
                                &where_,
                                None,
                                format!("[fe] solver: expected \"modal\" or \"direct\", got {v}"),
                            ))
                        }
                    }
                }
                "harmonic_tolerance" => c.harmonic.tolerance = num()?,
                "materials" => {
                    let Value::Object(groups) = v else {
                        return Err(Error::parse(
                            &where_,
                            None,
                            "[fe] materials: expected tables [fe.materials.<group>]",
                        ));
                    };
                    for (group, table) in groups {
                        let Value::Object(t) = table else {
                            return Err(Error::parse(
                                &where_,
                                None,
                                format!("[fe.materials.{group}]: expected a table, got {table}"),
                            ));
                        };
                        let mut vals = [None; 3];
                        for (key, x) in t {
                            let Some(i) = MATERIAL_KEYS.iter().position(|m| m == key) else {
                                return Err(Error::parse(
                                    &where_,
                                    None,
                                    format!(
                                        "[fe.materials.{group}] unknown key `{key}` (known: {})",
                                        MATERIAL_KEYS.join(", ")
                                    ),
                                ));
                            };
                            vals[i] = Some(x.as_f64().filter(|x| x.is_finite()).ok_or_else(
                                || {
                                    Error::parse(
                                        &where_,
                                        None,
                                        format!(
                                            "[fe.materials.{group}] {key}: expected a finite number, got {x}"
                                        ),
                                    )
                                },
                            )?);
                        }
                        region_tables.push((group.clone(), vals));
                    }
                }
                "mesh" => {
                    let p = v.as_str().ok_or_else(|| {
                        Error::parse(&where_, None, "[fe] mesh: expected a file path (string)")
                    })?;
                    let base = tyre
                        .path
                        .as_ref()
                        .and_then(|p| p.parent())
                        .map(|d| d.to_path_buf())
                        .unwrap_or_default();
                    c.mesh_file = Some(base.join(p));
                }
                _ => unreachable!("key checked against FE_KEYS"),
            }
        }
        let d = c.section.material;
        for (group, [e, nu, rho]) in region_tables {
            let m = Material {
                young_pa: e.unwrap_or(d.young_pa),
                poisson: nu.unwrap_or(d.poisson),
                density_kg_m3: rho.unwrap_or(d.density_kg_m3),
            };
            let bad = if m.young_pa <= 0.0 {
                Some("young_pa must be > 0")
            } else if !(m.poisson > -1.0 && m.poisson < 0.5) {
                Some("poisson must be in (-1, 0.5)")
            } else if m.density_kg_m3 <= 0.0 {
                Some("density_kg_m3 must be > 0")
            } else {
                None
            };
            if let Some(msg) = bad {
                return Err(Error::parse(
                    &where_,
                    None,
                    format!("[fe.materials.{group}] {msg}"),
                ));
            }
            let key = group.to_ascii_lowercase();
            if c.materials.insert(key, m).is_some() {
                return Err(Error::parse(
                    &where_,
                    None,
                    format!(
                        "[fe.materials.{group}]: group given twice (names are case-insensitive)"
                    ),
                ));
            }
        }
        c.grooves = Some(grooves);
        if has_receiver {
            c.receiver = Some(receiver);
        }
        Ok(c)
    }

    /// The cross-section mesh: the Gmsh file when given, otherwise the
    /// parametric section (with the grooves when `grooved`). The notes of a
    /// Gmsh import (regions left at the default material) are dropped here;
    /// [`FeConfig::mesh_with_notes`] returns them for the caller to report.
    pub fn mesh(&self, grooved: bool) -> Result<Mesh2d> {
        Ok(self.mesh_with_notes(grooved)?.0)
    }

    /// [`FeConfig::mesh`] and the import notes.
    pub fn mesh_with_notes(&self, grooved: bool) -> Result<(Mesh2d, Vec<String>)> {
        if let Some(path) = &self.mesh_file {
            let g = crate::fe::gmsh::read(
                path,
                self.section.material,
                &self.materials,
                self.section.order,
            )?;
            return Ok((g.mesh, g.notes));
        }
        if let Some(group) = self.materials.keys().next() {
            return Err(Error::fe_mesh(format!(
                "[fe.materials.{group}] needs a Gmsh mesh (`[fe] mesh = \"section.msh\"`): the parametric section has no physical groups"
            )));
        }
        let mut s = self.section.clone();
        s.grooves = self.grooves.clone();
        s.grooved = grooved;
        Ok((s.mesh()?, Vec::new()))
    }

    /// The drive patch and the receivers (drive first, then position 2).
    pub fn patches(&self) -> (Patch, Vec<Patch>) {
        let drive = Patch::drive(self.patch_radius_m);
        let mut rec = vec![drive];
        if let Some(r) = self.receiver {
            rec.push(Patch {
                radius_m: self.patch_radius_m,
                ..r
            });
        }
        (drive, rec)
    }
}

/// Compute the receptance of `mesh` with a method.
pub fn compute(
    config: &FeConfig,
    mesh: &Mesh2d,
    method: Method,
    frequency_hz: &[f64],
) -> Result<Response> {
    let (drive, receivers) = config.patches();
    match method {
        Method::Harmonic => HarmonicModel::new(mesh)?
            .with_parallelism(config.solve.parallelism)
            .with_cancel(&config.cancel)
            .receptance(
                frequency_hz,
                &drive,
                &receivers,
                &config.damping,
                &config.harmonic,
                &config.solve,
            ),
        Method::Periodic => PeriodicModel::new(mesh, config.sectors, config.theta_order)?
            .with_parallelism(config.solve.parallelism)
            .with_cancel(&config.cancel)
            .receptance(
                frequency_hz,
                &drive,
                &receivers,
                &config.damping,
                &config.solve,
            ),
        Method::Full => {
            check_full_size(mesh, config.sectors, config.theta_order)?;
            FullModel::new(mesh, config.sectors, config.theta_order)?
                .with_parallelism(config.solve.parallelism)
                .with_cancel(&config.cancel)
        }
        .receptance(frequency_hz, &drive, &receivers, &config.damping),
    }
}

/// Natural frequencies per order `0..=max_order`, `count` per order.
pub fn modes(
    config: &FeConfig,
    mesh: &Mesh2d,
    method: Method,
    max_order: usize,
    count: usize,
) -> Result<Vec<Mode>> {
    let mut out = Vec::new();
    match method {
        Method::Harmonic => {
            let m = HarmonicModel::new(mesh)?.with_parallelism(config.solve.parallelism);
            for n in 0..=max_order {
                out.extend(m.modes(n, count)?);
            }
        }
        Method::Periodic | Method::Full => {
            let m = PeriodicModel::new(mesh, config.sectors, config.theta_order)?
                .with_parallelism(config.solve.parallelism);
            for k in 0..=max_order.min(config.sectors / 2) {
                out.extend(m.modes(k, count)?);
            }
        }
    }
    Ok(out)
}

/// Most DOFs the `full` method assembles: its sparse LU needs ≈1.65 GB at
/// 34 k DOFs and grows like DOFs^1.85 (measured at N = 8, 16 on the shipped
/// section), so this is ≈8 GB.
pub const MAX_FULL_DOFS: usize = 80_000;

/// Refuse a `full` model too large to factorise on a workstation, before
/// assembling it.
pub fn check_full_size(mesh: &Mesh2d, sectors: usize, theta_order: usize) -> Result<()> {
    let cell = crate::fe::periodic::Sector::new(mesh, sectors.max(2), theta_order)?.cell_dofs();
    let dofs = cell.saturating_mul(sectors);
    if dofs > MAX_FULL_DOFS {
        let gb = 1.65 * (dofs as f64 / 34e3).powf(1.85);
        return Err(Error::Fe(crate::error::FeError::TooLarge(format!(
            "the full method with N = {sectors} sectors: {dofs} DOFs, whose sparse LU needs ≈{gb:.0} GB; at most {MAX_FULL_DOFS} DOFs (N ≤ {} on this mesh). Use the periodic method: the same mobility on the same mesh, per harmonic",
            MAX_FULL_DOFS / cell.max(1)
        ))));
    }
    Ok(())
}
