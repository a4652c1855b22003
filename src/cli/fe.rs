//! `tyrefit fe`: compute a tyre's radial driving-point mobility with the
//! periodic, harmonic or full finite-element model and write it as a
//! mobility CSV; `--modes` also writes the dispersion table (natural
//! frequencies per circumferential order) as JSON and CSV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use num_complex::Complex64;

use super::convert::OutputFormat;
use super::{CliError, Result};
use tyrefit::error::Error;
use tyrefit::fe::{self, FeConfig, Method};
use tyrefit::frf::parse_grid;
use tyrefit::io::write_atomic;
use tyrefit::tyre::TyreDescription;

/// Arguments of `tyrefit fe`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Tyre description (TOML/JSON) with `[geometry]`, `[material]` and `[fe]` sections.
    #[arg(long)]
    pub tyre: PathBuf,
    /// Solver. Cost on 2 cores for the shipped 165/70R13 section, 500 frequencies:
    /// `harmonic` about 12 s, `periodic` with N = 240 about 20–30 s, `full`
    /// minutes to hours (it solves all N sectors at once; use it with small N as the
    /// check of `periodic`).
    #[arg(long, value_enum, default_value = "periodic")]
    pub method: MethodArg,
    /// Number of sectors N (periodic, full); overrides `[fe] sectors`.
    #[arg(long, allow_hyphen_values = true)]
    pub sectors: Option<usize>,
    /// Frequency grid LO:HI:STEP in Hz.
    #[arg(long, default_value = "20:2000:4", allow_hyphen_values = true)]
    pub freq: String,
    /// Radius of the excitation/receiver patch, m (default 5 mm or `[fe] patch_radius_m`).
    #[arg(long, allow_hyphen_values = true)]
    pub patch_radius_m: Option<f64>,
    /// Use the grooved tread (`[fe] groove_*`) instead of the smooth one.
    #[arg(long)]
    pub grooved: bool,
    /// Use the tread pattern `[fe.pattern]`: the sector is one pitch with its
    /// lateral grooves (with `--grooved`, also the circumferential ones);
    /// periodic and full methods only, N = the pattern's pitches (`--sectors`
    /// overrides them).
    #[arg(long)]
    pub pattern: bool,
    /// Per-harmonic solver (periodic, harmonic): modal (default) or direct.
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// Output mobility CSV.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write the dispersion table `<out stem>.modes.json` and `.modes.csv`.
    #[arg(long)]
    pub modes: bool,
    /// Highest circumferential order in the dispersion table (at most 10000; the periodic
    /// model has orders up to N/2 only).
    #[arg(long, default_value_t = 20)]
    pub modes_max_order: usize,
    /// Natural frequencies per order in the dispersion table.
    #[arg(long, default_value_t = 8)]
    pub modes_count: usize,
    /// Inflation pressure of the pre-stress, Pa (default: `[fe] pressure_pa`, else
    /// `[rig] pressure_pa` of the tyre file, else 0). 0: no pre-stress (the unstressed model).
    #[arg(long, allow_hyphen_values = true)]
    pub pressure_pa: Option<f64>,
    /// How the inflated state is computed (default `[fe] prestress`, else nonlinear;
    /// a patterned pitch and an orthotropic material need linear).
    #[arg(long, value_enum)]
    pub prestress: Option<PrestressArg>,
}

/// `--prestress`: the static inflated state (docs/prestress.md §5.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrestressArg {
    /// Linear elasticity on the undeformed section (or pitch).
    Linear,
    /// Newton with load increments, follower pressure, neo-Hookean (the default).
    Nonlinear,
}

/// `--method`: the FE method ([`Method`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// One sector with the Bloch condition, summed over harmonics.
    Periodic,
    /// Semi-analytical: exact `e^{inθ}` dependence (the N → ∞ limit).
    Harmonic,
    /// All N sectors assembled and solved directly (the check).
    Full,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Periodic => Method::Periodic,
            MethodArg::Harmonic => Method::Harmonic,
            MethodArg::Full => Method::Full,
        }
    }
}

/// `--solver`: the per-harmonic solver ([`tyrefit::fe::Solver`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SolverArg {
    /// One sparse LU per harmonic and frequency.
    Direct,
    /// Lanczos modes of one sparse Cholesky per harmonic, with a static residual.
    Modal,
}

impl From<SolverArg> for tyrefit::fe::Solver {
    fn from(s: SolverArg) -> Self {
        match s {
            SolverArg::Direct => tyrefit::fe::Solver::Direct,
            SolverArg::Modal => tyrefit::fe::Solver::Modal,
        }
    }
}

/// The FE configuration of the tyre file with the command line's
/// overrides, and the built-in values it had to use (warned).
fn configure(args: &Args, method: Method) -> Result<(FeConfig, Vec<String>)> {
    let tyre = TyreDescription::load(&args.tyre)?;
    let mut config = FeConfig::from_tyre(&tyre)?;
    // The section's dimensions and material not in the tyre file are the
    // built-in 165/70R13 defaults: say which, so that a file without
    // [geometry]/[material] does not silently mesh another tyre.
    let defaults = FeConfig::builtin_defaults_used(&tyre)?;
    if !defaults.is_empty() {
        eprintln!(
            "warning: {}: not given, the FE section uses the built-in values {}",
            args.tyre.display(),
            defaults.join(", ")
        );
    }
    if args.pattern && method == Method::Harmonic {
        return Err(CliError::Usage(
            "--pattern with --method harmonic: the harmonic method needs an axisymmetric tyre (u = U(r, z) e^{inθ}), and a tread pattern's sector is genuinely 3D; use --method periodic (or full, its check)".into(),
        ));
    }
    if let Some(n) = args.sectors {
        if method == Method::Harmonic {
            eprintln!("note: --sectors {n} has no effect with --method harmonic (the N → ∞ limit)");
        }
        config.sectors = n;
        if let Some(p) = config.pattern.as_mut() {
            p.pitches = n;
        }
    }
    if let Some(r) = args.patch_radius_m {
        if !(r.is_finite() && r > 0.0) {
            return Err(CliError::Usage(format!(
                "--patch-radius-m {r}: must be > 0"
            )));
        }
        config.patch_radius_m = r;
    }
    if let Some(s) = args.solver {
        if method == Method::Full {
            eprintln!(
                "note: --solver has no effect with --method full (one sparse LU per frequency)"
            );
        }
        config.solve.solver = s.into();
    }
    if let Some(p) = args.pressure_pa {
        if !(p.is_finite() && p >= 0.0) {
            return Err(CliError::Usage(format!(
                "--pressure-pa {p}: must be ≥ 0 Pa (gauge pressure)"
            )));
        }
        config.pressure_pa = p;
        config.pressure_source = "--pressure-pa".into();
    }
    if let Some(m) = args.prestress {
        config.prestress.method = match m {
            PrestressArg::Linear => fe::PrestressMethod::Linear,
            PrestressArg::Nonlinear => fe::PrestressMethod::Nonlinear,
        };
        if config.pressure_pa == 0.0 {
            eprintln!("note: --prestress has no effect at 0 Pa (no pre-stress)");
        }
    }
    Ok((config, defaults))
}

/// What the mobility files say about how they were computed (`# key: value`
/// lines / UFF labels).
struct Provenance<'a> {
    args: &'a Args,
    method: Method,
    config: &'a FeConfig,
    geometry: &'a Geometry,
    state: &'a State,
    mesh_notes: &'a [String],
    defaults: &'a [String],
    command: &'a str,
    harmonics: usize,
    seconds: f64,
    prestress_seconds: f64,
}

impl Provenance<'_> {
    fn labels(&self) -> Vec<(&'static str, String)> {
        let config = self.config;
        let (mass, elements, nodes) = match self.geometry {
            Geometry::Section(mesh) => (
                mesh.area_and_ring_mass().1,
                mesh.elements.len(),
                ("nodes_2d", mesh.node_count()),
            ),
            Geometry::Pitch(sm) => (
                sm.ring_mass_kg(),
                sm.elements.len(),
                ("nodes_3d_per_pitch", sm.nodes.len()),
            ),
        };
        let mut labels = vec![
            (
                "source",
                "computed by tyrefit (finite-element model)".to_string(),
            ),
            ("command", self.command.to_string()),
            ("tyre", self.args.tyre.display().to_string()),
            ("method", self.method.name().to_string()),
            (
                "tread",
                match (self.args.pattern, self.args.grooved) {
                    (false, false) => "smooth",
                    (false, true) => "grooved",
                    (true, false) => "patterned",
                    (true, true) => "patterned and grooved",
                }
                .to_string(),
            ),
            ("elements", elements.to_string()),
            (nodes.0, nodes.1.to_string()),
            ("tyre_mass_kg", format!("{mass:.4}")),
            ("patch_radius_m", config.patch_radius_m.to_string()),
            ("damping", config.damping_label()),
            ("pressure_pa", config.pressure_pa.to_string()),
            ("pressure_source", config.pressure_source.clone()),
            ("prestress", self.state.describe()),
            ("harmonics_summed", self.harmonics.to_string()),
            ("compute_seconds", format!("{:.2}", self.seconds)),
        ];
        if !self.state.is_none() {
            labels.push((
                "prestress_seconds",
                format!("{:.2}", self.prestress_seconds),
            ));
        }
        if !self.defaults.is_empty() {
            labels.push(("builtin_defaults", self.defaults.join("; ")));
        }
        if let Some(m) = config.materials_label() {
            labels.push(("region_materials", m));
        }
        if !self.mesh_notes.is_empty() {
            labels.push((
                "mesh_notes",
                self.mesh_notes.join("; ").replace(['\n', '\r'], " "),
            ));
        }
        if self.method != Method::Harmonic {
            labels.push(("sectors", config.sectors.to_string()));
        }
        if self.method != Method::Full {
            labels.push(("solver", config.solver_label()));
        }
        labels
    }
}

/// The dispersion table `<out stem>.modes.json` and `.modes.csv`.
fn write_modes(
    args: &Args,
    method: Method,
    config: &FeConfig,
    geometry: Geometry,
    state: &State,
    command: &str,
) -> Result<()> {
    if method != Method::Harmonic && args.modes_max_order > config.sectors / 2 {
        eprintln!(
            "note: --modes-max-order {}: the periodic model with N = {} sectors has orders 0..={} only",
            args.modes_max_order,
            config.sectors,
            config.sectors / 2
        );
    }
    let modes = match (geometry, state) {
        (Geometry::Section(mesh), State::Section(st)) => fe::config::modes_with(
            config,
            &mesh,
            method,
            args.modes_max_order,
            args.modes_count,
            st.as_ref(),
        )?,
        (Geometry::Pitch(sm), State::Pitch(st)) => fe::config::modes_sector_with(
            config,
            *sm,
            method,
            args.modes_max_order,
            args.modes_count,
            st,
        )?,
        _ => unreachable!("the state is computed for its geometry"),
    };
    let prestress_name = state.method_name();
    let doc = serde_json::json!({
        "source": "computed by tyrefit (finite-element model)",
        "command": command,
        "method": match method { Method::Harmonic => "harmonic", _ => "periodic" },
        "sectors": if method == Method::Harmonic { None } else { Some(config.sectors) },
        "pressure_pa": config.pressure_pa,
        "prestress": prestress_name,
        "prestress_description": state.describe(),
        "modes": modes,
    });
    let json = serde_json::to_string_pretty(&doc).map_err(|e| Error::Data(format!("JSON: {e}")))?;
    write_atomic(&sibling(&args.out, "modes.json"), json.as_bytes())?;
    let mut csv = String::from(
        "order,index,frequency_hz,share_r,share_theta,share_z,pressure_pa,prestress\n",
    );
    for m in &modes {
        let _ = writeln!(
            csv,
            "{},{},{:.6},{:.4},{:.4},{:.4},{},{}",
            m.order,
            m.index,
            m.frequency_hz,
            m.share_r,
            m.share_theta,
            m.share_z,
            config.pressure_pa,
            prestress_name
        );
    }
    Ok(write_atomic(
        &sibling(&args.out, "modes.csv"),
        csv.as_bytes(),
    )?)
}

/// Run `tyrefit fe`: configure, mesh, compute, write the mobility (and the
/// receiver's, and the dispersion table), print what was written.
pub fn run(args: &Args) -> Result<()> {
    let method = Method::from(args.method);
    if args.modes_max_order > crate::cli::modes::MAX_ORDER {
        return Err(CliError::Usage(format!(
            "--modes-max-order {}: at most {}",
            args.modes_max_order,
            crate::cli::modes::MAX_ORDER
        )));
    }
    if args.modes && args.modes_count == 0 {
        return Err(CliError::Usage(
            "--modes-count 0: the dispersion table needs at least one frequency per order".into(),
        ));
    }
    let format = super::convert::output_format(&args.out)?;
    let (mut config, defaults) = configure(args, method)?;
    let freqs = parse_grid(&args.freq)?;
    let (geometry, mesh_notes) = if args.pattern {
        let (sm, notes) = config.pattern_sector_mesh(args.grooved)?;
        config.sectors = sm.sectors;
        (Geometry::Pitch(Box::new(sm)), notes)
    } else {
        let (mesh, notes) = config.mesh_with_notes(args.grooved)?;
        (Geometry::Section(mesh), notes)
    };
    for n in &mesh_notes {
        eprintln!("warning: {n}");
    }
    if config.pressure_pa > 0.0 && args.pressure_pa.is_none() {
        eprintln!(
            "note: inflation pre-stress at {} Pa from {} ({}); --pressure-pa 0 gives the unstressed model",
            config.pressure_pa,
            config.pressure_source,
            config.prestress.method.name()
        );
    }
    if method == Method::Full {
        // refuse a model too large to factorise before the static solve
        match &geometry {
            Geometry::Section(mesh) => {
                fe::config::check_full_size(mesh, config.sectors, config.theta_order)?
            }
            Geometry::Pitch(sm) => fe::config::check_full_dofs(sm.cell_dof_count(), sm.sectors)?,
        }
    }
    let command = command_line();
    let started = std::time::Instant::now();
    let state = match &geometry {
        Geometry::Section(mesh) => State::Section(config.prestress_state(mesh)?),
        Geometry::Pitch(sm) => State::Pitch(fe::config::pitch_prestress(&config, sm)?),
    };
    let prestress_seconds = started.elapsed().as_secs_f64();
    let resp = match (&geometry, &state) {
        (Geometry::Section(mesh), State::Section(st)) => {
            fe::config::compute_with(&config, mesh, method, &freqs, st.as_ref())?
        }
        (Geometry::Pitch(sm), State::Pitch(st)) => {
            fe::config::compute_sector_with(&config, (**sm).clone(), method, &freqs, st)?
        }
        _ => unreachable!("the state is computed for its geometry"),
    };
    let seconds = started.elapsed().as_secs_f64();
    let labels = Provenance {
        args,
        method,
        config: &config,
        geometry: &geometry,
        state: &state,
        mesh_notes: &mesh_notes,
        defaults: &defaults,
        command: &command,
        harmonics: resp.harmonics,
        seconds,
        prestress_seconds,
    }
    .labels();
    let y = resp.mobility(0);
    write_mobility(
        &args.out,
        format,
        &freqs,
        &y,
        &labels,
        "driving point (tread centre, θ = 0)",
    )?;
    if let Some(r) = config.receiver {
        let p = receiver_path(&args.out, format);
        let what = format!("receiver (θ = {} rad, z = {} m)", r.theta_rad, r.z_m);
        write_mobility(&p, format, &freqs, &resp.mobility(1), &labels, &what)?;
    }
    if args.modes {
        write_modes(args, method, &config, geometry, &state, &command)?;
    }
    let mut written = vec![args.out.display().to_string()];
    if config.receiver.is_some() {
        written.push(receiver_path(&args.out, format).display().to_string());
    }
    if args.modes {
        written.push(sibling(&args.out, "modes.json").display().to_string());
        written.push(sibling(&args.out, "modes.csv").display().to_string());
    }
    crate::cli::print_stdout(&format!(
        "wrote {} ({} frequencies, {} method, {seconds:.1} s)\n",
        written.join(", "),
        freqs.len(),
        method.name()
    ))
}

/// What `fe` computes on: a cross-section (swept or exact in θ) or a pitch.
enum Geometry {
    Section(fe::Mesh2d),
    Pitch(Box<fe::sector_mesh::SectorMesh>),
}

/// The inflated state of the geometry.
enum State {
    Section(Option<fe::PrestressState>),
    Pitch(fe::config::PitchState),
}

impl State {
    fn is_none(&self) -> bool {
        matches!(
            self,
            State::Section(None) | State::Pitch(fe::config::PitchState::None)
        )
    }

    fn describe(&self) -> String {
        match self {
            State::Section(None) => "none (0 Pa)".to_string(),
            State::Section(Some(s)) => s.describe(),
            State::Pitch(s) => s.describe(),
        }
    }

    fn method_name(&self) -> &'static str {
        match self {
            State::Section(None) => "none",
            State::Section(Some(s)) => s.method.name(),
            State::Pitch(s) => s.method_name(),
        }
    }
}

fn command_line() -> String {
    let mut a: Vec<String> = std::env::args().collect();
    if let Some(first) = a.first_mut() {
        *first = "tyrefit".into();
    }
    a.join(" ")
}

/// `dir/stem.suffix` beside `out`.
fn sibling(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "fe".into());
    out.with_file_name(format!("{stem}.{suffix}"))
}

/// `<out stem>.receiver.<csv|uff>` beside `out`.
fn receiver_path(out: &Path, format: OutputFormat) -> PathBuf {
    match format {
        OutputFormat::Csv => sibling(out, "receiver.csv"),
        OutputFormat::Uff58 => sibling(out, "receiver.uff"),
    }
}

/// The mobility as canonical CSV ([`write_mobility_csv`]) or UFF58 (the
/// provenance labels in the FRF's metadata), by `format`.
fn write_mobility(
    path: &Path,
    format: OutputFormat,
    freqs: &[f64],
    y: &[Complex64],
    labels: &[(&str, String)],
    what: &str,
) -> Result<()> {
    match format {
        OutputFormat::Csv => write_mobility_csv(path, freqs, y, labels, what),
        OutputFormat::Uff58 => {
            let mut frf = tyrefit::frf::Frf::new(
                freqs.to_vec(),
                y.to_vec(),
                tyrefit::frf::Quantity::Mobility,
            )?;
            frf.metadata_mut()
                .labels
                .insert("response".into(), what.to_string());
            for (k, v) in labels {
                frf.metadata_mut().labels.insert(k.to_string(), v.clone());
            }
            Ok(tyrefit::io::uff::write_uff58(
                path,
                std::slice::from_ref(&frf),
            )?)
        }
    }
}

/// Mobility CSV: `# key: value` provenance lines, then the canonical CSV
/// (`tyrefit::io::csv::to_canonical_string`: `# quantity=mobility unit=m/(N s)`,
/// `frequency_hz,re,im`).
pub fn write_mobility_csv(
    path: &Path,
    freqs: &[f64],
    y: &[Complex64],
    labels: &[(&str, String)],
    what: &str,
) -> Result<()> {
    let frf = tyrefit::frf::Frf::new(freqs.to_vec(), y.to_vec(), tyrefit::frf::Quantity::Mobility)?;
    let mut s = String::new();
    let _ = writeln!(s, "# response: {what}");
    for (k, v) in labels {
        let _ = writeln!(s, "# {k}: {v}");
    }
    s.push_str(&tyrefit::io::csv::to_canonical_string(&frf));
    Ok(write_atomic(path, s.as_bytes())?)
}
