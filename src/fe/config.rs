//! FE settings from a tyre description's `[fe]` section (plus `[geometry]`
//! and `[material]`), and the one-call driver used by the CLI.
//!
//! `[fe]` keys (all optional; SI units):
//! `tread_thickness_m`, `sidewall_thickness_m`, `bead_half_width_m`,
//! `sidewall_bulge_m`, `density_kg_m3`, `young_pa`, `poisson`,
//! `element_order`, `tread_element_m`, `sidewall_elements`,
//! `thickness_elements`, `groove_positions_m` (array), `groove_width_m`,
//! `groove_depth_m`, `sectors`, `theta_order`, `alpha_per_s`, `beta_s`,
//! `loss_factor`, `patch_radius_m`, `receiver_theta_rad`, `receiver_z_m` (default:
//! `[rig] receiver_theta_rad`, `receiver_z_m`; no receiver when neither gives one),
//! `max_order`, `harmonic_tolerance`, `solver` (`"modal"` or `"direct"`),
//! `modal_cutoff_factor`, `pressure_pa` (inflation pressure, Pa; overrides
//! `[rig] pressure_pa`), `prestress` (`"nonlinear"`, the default, or
//! `"linear"`: how the inflated state is computed, docs/prestress.md §5.1),
//! `mesh` (path of a Gmsh `.msh`, relative
//! to the tyre file), `belt_thickness_m`, `belt_width_m`,
//! `carcass_thickness_m`, `bead_height_m` (the parametric section's layers,
//! docs/materials.md §5.2), `materials` (tables `[fe.materials.<region>]`:
//! for the parametric section the regions `tread`, `belt`, `sidewall`,
//! `bead`; for a Gmsh mesh one per physical surface group. Isotropic keys
//! `young_pa`, `poisson`, `density_kg_m3` — a key left out takes the default
//! material's value — or orthotropic ones, all of `ex_pa`, `ey_pa`, `ez_pa`,
//! `nu_xy`, `nu_xz`, `nu_yz`, `g_xy_pa`, `g_xz_pa`, `g_yz_pa` with
//! `density_kg_m3`), `pattern` (the table `[fe.pattern]` of a tread
//! pattern: `pitches`, `depth_m`, `width_m`, `angle_deg`, `block_rows_m`,
//! `offset`, `theta_elements`, `mesh`; see [`crate::fe::pattern`]).
//! `[rig]`: `pressure_pa` (the inflation pressure of the pre-stress; 0 or
//! absent: none). `[geometry]`: `rim_radius_m`, `section_width_m`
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
use crate::fe::material::{Elastic, Orthotropic};
use crate::fe::mesh::{Grooves, Mesh2d, Region, TyreSection};
use crate::fe::pattern::{BlockRow, TreadPattern};
use crate::fe::periodic::{PeriodicModel, Sector};
use crate::fe::prestress::{PrestressMethod, PrestressOptions, PrestressState};
use crate::fe::sector_mesh::SectorMesh;
use crate::fe::sector_prestress::SectorPrestress;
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
    /// Materials of the regions (lower-case name → material), from
    /// `[fe.materials.<region>]`: the parametric section's regions
    /// ([`Region`]) or the Gmsh mesh's physical groups; regions not named
    /// get `section.material`.
    pub materials: BTreeMap<String, Elastic>,
    /// The tread pattern of `[fe.pattern]` (used by `--pattern`).
    pub pattern: Option<TreadPattern>,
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
    /// Inflation pressure of the pre-stress, Pa (0: none, today's
    /// unstressed model exactly).
    pub pressure_pa: f64,
    /// Where `pressure_pa` came from (for provenance).
    pub pressure_source: String,
    /// How the inflated state is computed.
    pub prestress: PrestressOptions,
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
            pattern: None,
            damping: Damping::default(),
            patch_radius_m: 0.005,
            receiver: None,
            sectors: 120,
            theta_order: 2,
            harmonic: HarmonicOptions::default(),
            solve: SolveOptions::default(),
            pressure_pa: 0.0,
            pressure_source: "default (no pre-stress)".into(),
            prestress: PrestressOptions::default(),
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

const MATERIAL_KEYS: [&str; 12] = [
    YOUNG_PA,
    POISSON,
    DENSITY_KG_M3,
    "ex_pa",
    "ey_pa",
    "ez_pa",
    "nu_xy",
    "nu_xz",
    "nu_yz",
    "g_xy_pa",
    "g_xz_pa",
    "g_yz_pa",
];

const PATTERN_KEYS: [&str; 8] = [
    "pitches",
    "depth_m",
    "width_m",
    "angle_deg",
    "block_rows_m",
    "offset",
    "theta_elements",
    "mesh",
];

const FE_KEYS: [&str; 35] = [
    "materials",
    "pattern",
    "belt_thickness_m",
    "belt_width_m",
    "carcass_thickness_m",
    "bead_height_m",
    "pressure_pa",
    "prestress",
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
    /// The damping as an FE mobility file's provenance line gives it.
    pub fn damping_label(&self) -> String {
        format!(
            "alpha {} 1/s, beta {} s, loss factor {}",
            self.damping.alpha_per_s, self.damping.beta_s, self.damping.loss_factor
        )
    }

    /// The region materials, `region: description; …` (None without regions).
    pub fn materials_label(&self) -> Option<String> {
        if self.materials.is_empty() {
            return None;
        }
        let m: Vec<String> = self
            .materials
            .iter()
            .map(|(k, v)| format!("{k}: {}", v.describe()))
            .collect();
        Some(m.join("; "))
    }

    /// The frequency solver as an FE mobility file's provenance line gives it.
    pub fn solver_label(&self) -> String {
        match self.solve.solver {
            Solver::Modal => format!(
                "modal (Lanczos, cut-off {} × f_max, second-order residual)",
                self.solve.cutoff_factor
            ),
            Solver::Direct => "direct sparse LU per frequency".into(),
        }
    }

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
        let where_ = tyre.label();
        // The receiver (the paper's position 2): [fe] receiver_theta_rad/receiver_z_m,
        // else the rig's [rig] receiver_theta_rad/receiver_z_m (the FE reproduces the
        // measured transfer unless its own section places the receiver elsewhere).
        let rig_receiver = match (
            tyre.number("rig", "receiver_theta_rad")?,
            tyre.number("rig", "receiver_z_m")?,
        ) {
            (None, None) => None,
            (theta, z) => Some(Patch {
                theta_rad: theta.unwrap_or(0.0),
                z_m: z.unwrap_or(0.0),
                radius_m: 0.0,
            }),
        };
        c.receiver = rig_receiver;
        if let Some(p) = tyre.number("rig", "pressure_pa")? {
            c.pressure_pa = p;
            c.pressure_source = format!("[rig] pressure_pa of {where_}");
        }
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
        let mut receiver = rig_receiver.unwrap_or(Patch {
            theta_rad: 0.0,
            z_m: 0.0,
            radius_m: 0.0,
        });
        let mut has_receiver = false;
        let mut grooves = default_grooves();
        let mut region_tables: Vec<(String, [Option<f64>; 12])> = Vec::new();
        let mut pattern_table: Option<&serde_json::Map<String, Value>> = None;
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
                "belt_thickness_m" => s.belt_thickness_m = num()?,
                "belt_width_m" => s.belt_width_m = Some(num()?),
                "carcass_thickness_m" => s.carcass_thickness_m = num()?,
                "bead_height_m" => s.bead_height_m = num()?,
                "pattern" => {
                    let Value::Object(t) = v else {
                        return Err(Error::parse(
                            &where_,
                            None,
                            "[fe] pattern: expected a table [fe.pattern]",
                        ));
                    };
                    pattern_table = Some(t);
                }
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
                "pressure_pa" => {
                    let p = num()?;
                    if p < 0.0 {
                        return Err(Error::parse(
                            &where_,
                            None,
                            format!("[fe] pressure_pa: must be ≥ 0 Pa (gauge pressure), got {p}"),
                        ));
                    }
                    c.pressure_pa = p;
                    c.pressure_source = format!("[fe] pressure_pa of {where_}");
                }
                "prestress" => {
                    c.prestress.method = v
                        .as_str()
                        .and_then(PrestressMethod::from_name)
                        .ok_or_else(|| {
                            Error::parse(
                                &where_,
                                None,
                                format!(
                                    "[fe] prestress: expected \"linear\" or \"nonlinear\", got {v}"
                                ),
                            )
                        })?
                }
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
                        let mut vals = [None; 12];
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
                        .path()
                        .and_then(|p| p.parent())
                        .map(|d| d.to_path_buf())
                        .unwrap_or_default();
                    c.mesh_file = Some(base.join(p));
                }
                _ => unreachable!("key checked against FE_KEYS"),
            }
        }
        let d = c.section.material;
        for (group, vals) in region_tables {
            let m = region_material(&where_, &group, &vals, &d)?;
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
        if let Some(t) = pattern_table {
            c.pattern = Some(parse_pattern(&where_, t, tyre)?);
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
        let mut s = self.parametric_section()?;
        s.grooved = grooved;
        Ok((s.mesh()?, Vec::new()))
    }

    /// The parametric section with the grooves and the region materials
    /// (`[fe.materials.<region>]`, regions `tread`, `belt`, `sidewall`,
    /// `bead`).
    pub fn parametric_section(&self) -> Result<TyreSection> {
        let mut s = self.section.clone();
        s.grooves = self.grooves.clone();
        for (name, m) in &self.materials {
            let Some(region) = Region::from_name(name) else {
                let known: Vec<&str> = Region::ALL.iter().map(|r| r.name()).collect();
                return Err(Error::fe_mesh(format!(
                    "[fe.materials.{name}] names no region of the parametric section ({}); other names need a Gmsh mesh (`[fe] mesh = \"section.msh\"`) with that physical group",
                    known.join(", ")
                )));
            };
            s.region_materials.insert(region, *m);
        }
        Ok(s)
    }

    /// The sector mesh of the tread pattern `[fe.pattern]` (one pitch): its
    /// Gmsh pitch mesh when given, otherwise the parametric section swept
    /// over the pitch less the lateral grooves (and the circumferential ones
    /// when `grooved`); with the import notes.
    pub fn pattern_sector_mesh(&self, grooved: bool) -> Result<(SectorMesh, Vec<String>)> {
        let Some(pattern) = &self.pattern else {
            return Err(Error::fe_mesh(
                "a tread pattern needs a [fe.pattern] table in the tyre file",
            ));
        };
        if let Some(path) = &pattern.mesh_file {
            if grooved {
                return Err(Error::InvalidOption {
                    option: "grooved",
                    value: None,
                    why: "the circumferential grooves of an imported pitch mesh ([fe.pattern] mesh) are in the mesh".into(),
                });
            }
            let g = crate::fe::gmsh_sector::read(
                path,
                self.section.material,
                &self.materials,
                pattern.pitches,
            )?;
            return Ok((g.mesh, g.notes));
        }
        if self.mesh_file.is_some() {
            return Err(Error::fe_mesh(
                "[fe.pattern] on a Gmsh cross-section ([fe] mesh): give the pitch as a 3D Gmsh mesh ([fe.pattern] mesh) instead",
            ));
        }
        let s = self.parametric_section()?;
        Ok((
            pattern.sector_mesh(&s, grooved, self.theta_order)?,
            Vec::new(),
        ))
    }

    /// The inflated state at `pressure_pa` on `mesh` (None at 0 Pa: the
    /// unstressed model, bit for bit today's).
    pub fn prestress_state(&self, mesh: &Mesh2d) -> Result<Option<PrestressState>> {
        if self.pressure_pa == 0.0 {
            return Ok(None);
        }
        if !(self.pressure_pa.is_finite() && self.pressure_pa > 0.0) {
            return Err(Error::parameter(
                "pressure_pa",
                format!("must be ≥ 0 Pa (gauge pressure), got {}", self.pressure_pa),
            ));
        }
        PrestressState::solve(mesh, self.pressure_pa, &self.prestress).map(Some)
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

/// Compute the receptance of `mesh` with a method, about the inflated state
/// of `config.pressure_pa` (none at 0 Pa).
pub fn compute(
    config: &FeConfig,
    mesh: &Mesh2d,
    method: Method,
    frequency_hz: &[f64],
) -> Result<Response> {
    let state = config.prestress_state(mesh)?;
    compute_with(config, mesh, method, frequency_hz, state.as_ref())
}

/// [`compute`] about a given pre-stress (`None`: the unstressed model).
pub fn compute_with(
    config: &FeConfig,
    mesh: &Mesh2d,
    method: Method,
    frequency_hz: &[f64],
    prestress: Option<&PrestressState>,
) -> Result<Response> {
    let (drive, receivers) = config.patches();
    match method {
        Method::Harmonic => {
            let mut h = HarmonicModel::new(mesh)?
                .with_parallelism(config.solve.parallelism)
                .with_cancel(&config.cancel);
            if let Some(s) = prestress {
                h = h.with_prestress(s)?;
            }
            h.receptance(
                frequency_hz,
                &drive,
                &receivers,
                &config.damping,
                &config.harmonic,
                &config.solve,
            )
        }
        Method::Periodic => {
            PeriodicModel::new_prestressed(mesh, config.sectors, config.theta_order, prestress)?
                .with_parallelism(config.solve.parallelism)
                .with_cancel(&config.cancel)
                .receptance(
                    frequency_hz,
                    &drive,
                    &receivers,
                    &config.damping,
                    &config.solve,
                )
        }
        Method::Full => {
            check_full_size(mesh, config.sectors, config.theta_order)?;
            FullModel::new_prestressed(mesh, config.sectors, config.theta_order, prestress)?
                .with_parallelism(config.solve.parallelism)
                .with_cancel(&config.cancel)
        }
        .receptance(frequency_hz, &drive, &receivers, &config.damping),
    }
}

/// Natural frequencies per order `0..=max_order`, `count` per order, about
/// the inflated state of `config.pressure_pa`.
pub fn modes(
    config: &FeConfig,
    mesh: &Mesh2d,
    method: Method,
    max_order: usize,
    count: usize,
) -> Result<Vec<Mode>> {
    let state = config.prestress_state(mesh)?;
    modes_with(config, mesh, method, max_order, count, state.as_ref())
}

/// [`modes`] about a given pre-stress (`None`: the unstressed model).
pub fn modes_with(
    config: &FeConfig,
    mesh: &Mesh2d,
    method: Method,
    max_order: usize,
    count: usize,
    prestress: Option<&PrestressState>,
) -> Result<Vec<Mode>> {
    let mut out = Vec::new();
    match method {
        Method::Harmonic => {
            let mut m = HarmonicModel::new(mesh)?.with_parallelism(config.solve.parallelism);
            if let Some(s) = prestress {
                m = m.with_prestress(s)?;
            }
            for n in 0..=max_order {
                out.extend(m.modes(n, count)?);
            }
        }
        Method::Periodic | Method::Full => {
            let m = PeriodicModel::new_prestressed(
                mesh,
                config.sectors,
                config.theta_order,
                prestress,
            )?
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
    check_full_dofs(cell, sectors)
}

/// [`check_full_size`] for `cell` DOFs per sector.
pub fn check_full_dofs(cell: usize, sectors: usize) -> Result<()> {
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

/// The material of a `[fe.materials.<group>]` table: isotropic (keys
/// `young_pa`, `poisson`, `density_kg_m3`, defaults from `d`) or orthotropic
/// (all nine elastic constants, `density_kg_m3` defaulting to `d`'s), checked
/// (an orthotropic compliance must be positive definite).
fn region_material(
    where_: &str,
    group: &str,
    vals: &[Option<f64>; 12],
    d: &Material,
) -> Result<Elastic> {
    let ortho = vals[3..].iter().any(|v| v.is_some());
    if ortho {
        if let Some(k) = [0usize, 1].iter().find(|&&i| vals[i].is_some()) {
            return Err(Error::parse(
                where_,
                None,
                format!(
                    "[fe.materials.{group}]: `{}` is an isotropic key, the table also has orthotropic ones (ex_pa, …): give one or the other",
                    MATERIAL_KEYS[*k]
                ),
            ));
        }
        let missing: Vec<&str> = (3..12)
            .filter(|&i| vals[i].is_none())
            .map(|i| MATERIAL_KEYS[i])
            .collect();
        if !missing.is_empty() {
            return Err(Error::parse(
                where_,
                None,
                format!(
                    "[fe.materials.{group}]: an orthotropic material needs all of ex_pa, ey_pa, ez_pa, nu_xy, nu_xz, nu_yz, g_xy_pa, g_xz_pa, g_yz_pa; missing {} (state assumed values in the file)",
                    missing.join(", ")
                ),
            ));
        }
        let v = |i: usize| vals[i].unwrap_or(f64::NAN);
        let o = Orthotropic {
            ex_pa: v(3),
            ey_pa: v(4),
            ez_pa: v(5),
            nu_xy: v(6),
            nu_xz: v(7),
            nu_yz: v(8),
            g_xy_pa: v(9),
            g_xz_pa: v(10),
            g_yz_pa: v(11),
            density_kg_m3: vals[2].unwrap_or(d.density_kg_m3),
        };
        o.validate(group)
            .map_err(|e| Error::parse(where_, None, e.to_string()))?;
        return Ok(Elastic::Orthotropic(o));
    }
    let m = Material {
        young_pa: vals[0].unwrap_or(d.young_pa),
        poisson: vals[1].unwrap_or(d.poisson),
        density_kg_m3: vals[2].unwrap_or(d.density_kg_m3),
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
            where_,
            None,
            format!("[fe.materials.{group}] {msg}"),
        ));
    }
    Ok(Elastic::Isotropic(m))
}

/// `[fe.pattern]` (keys in [`PATTERN_KEYS`]).
fn parse_pattern(
    where_: &str,
    t: &serde_json::Map<String, Value>,
    tyre: &TyreDescription,
) -> Result<TreadPattern> {
    let mut p = TreadPattern {
        pitches: 60,
        depth_m: 0.0,
        width_m: 0.0,
        angle_rad: 0.0,
        block_rows: Vec::new(),
        theta_elements: 4,
        mesh_file: None,
    };
    let mut offset = 0.5;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (k, v) in t {
        if !PATTERN_KEYS.contains(&k.as_str()) {
            return Err(Error::parse(
                where_,
                None,
                format!(
                    "[fe.pattern] unknown key `{k}` (known: {})",
                    PATTERN_KEYS.join(", ")
                ),
            ));
        }
        let num = || -> Result<f64> {
            v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                Error::parse(
                    where_,
                    None,
                    format!("[fe.pattern] {k}: expected a finite number, got {v}"),
                )
            })
        };
        let count = || -> Result<usize> {
            let x = num()?;
            if x >= 1.0 && x.fract() == 0.0 && x < 1e6 {
                Ok(x as usize)
            } else {
                Err(Error::parse(
                    where_,
                    None,
                    format!("[fe.pattern] {k}: expected a positive integer, got {v}"),
                ))
            }
        };
        match k.as_str() {
            "pitches" => p.pitches = count()?,
            "theta_elements" => p.theta_elements = count()?,
            "depth_m" => p.depth_m = num()?,
            "width_m" => p.width_m = num()?,
            "angle_deg" => p.angle_rad = num()?.to_radians(),
            "offset" => offset = num()?,
            "block_rows_m" => {
                let bad = || {
                    Error::parse(
                        where_,
                        None,
                        format!(
                            "[fe.pattern] block_rows_m: expected an array of [z0, z1] or [z0, z1, offset] (m), got {v}"
                        ),
                    )
                };
                let arr = v.as_array().ok_or_else(bad)?;
                for row in arr {
                    let r = row.as_array().ok_or_else(bad)?;
                    let nums: Vec<f64> = r
                        .iter()
                        .map(|x| x.as_f64().filter(|x| x.is_finite()))
                        .collect::<Option<_>>()
                        .ok_or_else(bad)?;
                    if !(2..=3).contains(&nums.len()) {
                        return Err(bad());
                    }
                    rows.push(nums);
                }
            }
            "mesh" => {
                let path = v.as_str().ok_or_else(|| {
                    Error::parse(
                        where_,
                        None,
                        "[fe.pattern] mesh: expected a file path (string)",
                    )
                })?;
                let base = tyre
                    .path()
                    .and_then(|p| p.parent())
                    .map(|d| d.to_path_buf())
                    .unwrap_or_default();
                p.mesh_file = Some(base.join(path));
            }
            _ => unreachable!("key checked against PATTERN_KEYS"),
        }
    }
    p.block_rows = rows
        .into_iter()
        .map(|r| BlockRow {
            z0_m: r[0],
            z1_m: r[1],
            offset: r.get(2).copied().unwrap_or(offset),
        })
        .collect();
    Ok(p)
}

/// The inflated state of a pitch (sector mesh).
#[derive(Debug, Clone)]
pub enum PitchState {
    /// No pre-stress (0 Pa).
    None,
    /// A complete sweep of the cross-section (nothing removed): the
    /// section's axisymmetric state (linear or nonlinear).
    Axisymmetric(PrestressState),
    /// A pitch with elements removed (lateral grooves): the linear static
    /// state of the 3D pitch.
    Pitch(SectorPrestress),
}

impl PitchState {
    /// One line for the provenance of an output.
    pub fn describe(&self) -> String {
        match self {
            PitchState::None => "none (0 Pa)".into(),
            PitchState::Axisymmetric(s) => s.describe(),
            PitchState::Pitch(s) => s.describe(),
        }
    }

    /// `none`, `linear` or `nonlinear`.
    pub fn method_name(&self) -> &'static str {
        match self {
            PitchState::None => "none",
            PitchState::Axisymmetric(s) => s.method.name(),
            PitchState::Pitch(_) => "linear",
        }
    }
}

/// The inflated state of a pitch at `config.pressure_pa`: none at 0 Pa; the
/// section's axisymmetric state when the pitch is a complete sweep; the 3D
/// linear state of the pitch otherwise (docs/prestress.md §5.1).
pub fn pitch_prestress(config: &FeConfig, mesh: &SectorMesh) -> Result<PitchState> {
    if config.pressure_pa == 0.0 {
        return Ok(PitchState::None);
    }
    if !(config.pressure_pa.is_finite() && config.pressure_pa > 0.0) {
        return Err(Error::parameter(
            "pressure_pa",
            format!(
                "must be ≥ 0 Pa (gauge pressure), got {}",
                config.pressure_pa
            ),
        ));
    }
    let Some(section) = &mesh.section else {
        return Err(Error::fe_mesh(
            "an inflation pre-stress needs a swept pitch (its cross-section's pressure surface); an imported pitch mesh has none: give pressure 0",
        ));
    };
    if mesh.elements.len() == section.elements.len() * mesh.theta_elements {
        return Ok(PitchState::Axisymmetric(PrestressState::solve(
            section,
            config.pressure_pa,
            &config.prestress,
        )?));
    }
    Ok(PitchState::Pitch(SectorPrestress::solve(
        &Sector::from_mesh(mesh.clone())?,
        config.pressure_pa,
        &config.prestress,
    )?))
}

/// The sector of a pitch about its state.
pub fn pitch_sector(mesh: SectorMesh, state: &PitchState) -> Result<Sector> {
    match state {
        PitchState::None => Sector::from_mesh(mesh),
        PitchState::Axisymmetric(s) => Sector::from_mesh_prestressed(mesh, Some(s)),
        PitchState::Pitch(s) => Sector::from_mesh(mesh)?.with_pitch_prestress(s),
    }
}

/// Compute the receptance of a sector mesh (a tread pitch) with the periodic
/// or full method, about the inflated state of `config.pressure_pa`; the
/// harmonic method needs an axisymmetric tyre and is refused.
pub fn compute_sector(
    config: &FeConfig,
    mesh: SectorMesh,
    method: Method,
    frequency_hz: &[f64],
) -> Result<Response> {
    if method == Method::Harmonic {
        return Err(harmonic_refused());
    }
    let state = pitch_prestress(config, &mesh)?;
    compute_sector_with(config, mesh, method, frequency_hz, &state)
}

/// [`compute_sector`] about a given state.
pub fn compute_sector_with(
    config: &FeConfig,
    mesh: SectorMesh,
    method: Method,
    frequency_hz: &[f64],
    state: &PitchState,
) -> Result<Response> {
    let (drive, receivers) = config.patches();
    match method {
        Method::Harmonic => Err(harmonic_refused()),
        Method::Periodic => PeriodicModel::from_sector(pitch_sector(mesh, state)?)?
            .with_parallelism(config.solve.parallelism)
            .receptance(
                frequency_hz,
                &drive,
                &receivers,
                &config.damping,
                &config.solve,
            ),
        Method::Full => {
            let sector = pitch_sector(mesh, state)?;
            check_full_dofs(sector.cell_dofs(), sector.sectors)?;
            FullModel::from_sector(sector)?
                .with_parallelism(config.solve.parallelism)
                .receptance(frequency_hz, &drive, &receivers, &config.damping)
        }
    }
}

/// Natural frequencies per Bloch harmonic `0..=max_order` of a sector mesh
/// about a state.
pub fn modes_sector_with(
    config: &FeConfig,
    mesh: SectorMesh,
    method: Method,
    max_order: usize,
    count: usize,
    state: &PitchState,
) -> Result<Vec<Mode>> {
    if method == Method::Harmonic {
        return Err(harmonic_refused());
    }
    let m = PeriodicModel::from_sector(pitch_sector(mesh, state)?)?
        .with_parallelism(config.solve.parallelism);
    let mut out = Vec::new();
    for k in 0..=max_order.min(m.sector.sectors / 2) {
        out.extend(m.modes(k, count)?);
    }
    Ok(out)
}

fn harmonic_refused() -> Error {
    Error::option(
        "method",
        "harmonic",
        "the harmonic method needs an axisymmetric tyre (u = U(r, z) e^{inθ}), and a tread pattern's sector is genuinely 3D: use the periodic method (or full, its check)",
    )
}
