//! Command-line front end: one module per subcommand, each with a clap
//! `Args` struct and a `run` function. `main.rs` only parses and calls [`run`].
//!
//! Errors: the library's [`tyrefit::Error`] speaks the library's terms
//! (`band`, `orders`); [`CliError`] wraps it and renders it with the flag to
//! change (`--band`, `--orders`) — the one place that knows the flags — and
//! adds the command line's own usage errors.

use std::fmt;

use clap::{Parser, Subcommand};

use tyrefit::error::Error;

/// What a command reports when it fails; `main` prints it and exits with
/// [`CliError::exit_code`].
#[derive(Debug)]
pub enum CliError {
    /// A library error, rendered with the command-line flag to change.
    Lib(Error),
    /// A library error that happened because no `--tyre` was given.
    NeedsTyre(Error),
    /// Wrong combination of command-line options.
    Usage(String),
    /// The command ran and wrote its outputs, but some of its work failed
    /// (a batch with failed files, a fit that did not converge).
    Failed(String),
}

/// Result of a command.
pub type Result<T> = std::result::Result<T, CliError>;

impl From<Error> for CliError {
    fn from(e: Error) -> Self {
        CliError::Lib(e)
    }
}

impl CliError {
    /// The process exit status: 2 for every failure (usage, input, fit).
    pub fn exit_code(&self) -> i32 {
        2
    }
}

/// The command-line flag of a library option name (`prominence_db` →
/// `--prominence-db`, `out_dir` → `--out`, `frequency_grid` → `--freq`).
pub fn flag(option: &str) -> String {
    match option {
        "out_dir" => "--out".into(),
        "frequency_grid" => "--freq".into(),
        "resonance_source" => "--resonances-from".into(),
        "files" => "FILES".into(),
        "schema" => "schema".into(),
        o => format!("--{}", o.replace('_', "-")),
    }
}

/// A library error as the command line says it: options named by their
/// flag, hints naming the flags to change.
pub fn render(e: &Error) -> String {
    match e {
        Error::InvalidOption { option, value, why } => format!(
            "{}{}: {why}",
            flag(option),
            value.as_ref().map(|v| format!(" {v}")).unwrap_or_default()
        ),
        Error::TooFewResonances { .. } => e.to_string().replace(
            "(lower the prominence threshold or widen the band)",
            "(lower --prominence-db or widen --band)",
        ),
        Error::NotConverged { .. } => format!("{e} (try --band, --free or --orders)"),
        other => other.to_string(),
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Lib(e) => f.write_str(&render(e)),
            CliError::NeedsTyre(e) => {
                let model = match e {
                    Error::NotInTyre { model, .. } => model.to_string(),
                    _ => "chosen".into(),
                };
                write!(
                    f,
                    "the {model} model needs a tyre description: give --tyre T.toml ({})",
                    render(e)
                )
            }
            CliError::Usage(s) | CliError::Failed(s) => f.write_str(s),
        }
    }
}

pub mod batch;
pub mod convert;
pub mod fe;
pub mod fit;
pub mod inspect;
pub mod modes;
pub mod poles;
pub mod resonances;
pub mod schema;
pub mod simulate;
pub mod study;

/// Identify tyre vibration model parameters from a measured or FE driving-point mobility.
#[derive(Debug, Parser)]
#[command(name = "tyrefit", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Show what was understood in a CSV or UFF58 file (datasets, quantity, unit, range).
    Inspect(inspect::Args),
    /// Convert between file formats and quantities (canonical CSV or UFF58 by OUT's extension).
    Convert(convert::Args),
    /// List the resonance peaks of a mobility (frequency, level, half-power loss factor).
    Resonances(resonances::Args),
    /// Natural frequencies, damping and modal constants of a file's FRFs as poles
    /// (poly-reference LSCF, stabilisation diagram, LSFD).
    Poles(poles::Args),
    /// Identify a model's parameters from a mobility file (or a list of natural frequencies).
    Fit(fit::Args),
    /// Compute a model's mobility (or accelerance, receptance) on a frequency grid and write
    /// it as canonical CSV or UFF58 (by OUT's extension).
    Simulate(simulate::Args),
    /// List a model's natural frequencies.
    Modes(modes::Args),
    /// Identify a model for a series of files (e.g. across inflation pressures).
    Batch(batch::Args),
    /// Print the JSON Schema of tyrefit's output documents.
    Schema(schema::Args),
    /// Compute a tyre's mobility with a 3D finite-element model: periodic (wave/cyclic),
    /// harmonic (semi-analytical) or full.
    Fe(fe::Args),
    /// The paper's pressure study from the FE model: FE mobility at each pressure, the
    /// ring and the plate fitted to it, kr, kθ, T0x, T0y, Bx, By, s against pressure,
    /// the models at 2 bar against the paper's Tables 2–3.
    Study(study::Args),
}

/// The global stage's options, shared by `fit` and `batch` (docs/identification.md).
#[derive(Debug, Clone, clap::Args)]
pub struct SearchArgs {
    /// Space-filling starts of the global stage, added to the model's own
    /// (procedure estimate, alternative order assignments); 0: those only.
    #[arg(long, default_value_t = tyrefit::identify::search::DEFAULT_STARTS)]
    pub starts: usize,
    /// Seed of the space-filling design (the same seed gives the same result).
    #[arg(long, default_value_t = tyrefit::identify::search::DEFAULT_SEED)]
    pub seed: u64,
    /// Minima within this rms (dB) of the best that differ by more than 10 % in a
    /// parameter make it `ambiguous`.
    #[arg(long, default_value_t = tyrefit::identify::search::DEFAULT_AMBIGUITY_DB, allow_hyphen_values = true)]
    pub ambiguity_db: f64,
}

impl SearchArgs {
    /// The library's options, checked.
    pub fn options(&self) -> Result<tyrefit::identify::search::SearchOptions> {
        let o = tyrefit::identify::search::SearchOptions {
            starts: self.starts,
            seed: self.seed,
            ambiguity_db: self.ambiguity_db,
        };
        if !(o.ambiguity_db.is_finite() && o.ambiguity_db >= 0.0) {
            return Err(CliError::Usage(format!(
                "--ambiguity-db {}: must be a finite number of dB ≥ 0",
                o.ambiguity_db
            )));
        }
        Ok(o)
    }
}

/// Options shared by the commands that read one measurement.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct InputArgs {
    /// Dataset index in the file (0-based; default: the first FRF dataset).
    #[arg(long)]
    pub dataset: Option<usize>,
    /// Quantity of the values (mobility, accelerance, receptance): needed when the file
    /// does not say; when it does, this overrides it, with a warning.
    #[arg(long)]
    pub quantity: Option<String>,
    /// Unit of the values (e.g. g/N): needed when the file does not say; when it does,
    /// this overrides it, with a warning.
    #[arg(long)]
    pub unit: Option<String>,
}

impl InputArgs {
    /// The loader options these arguments give.
    pub fn load_options(&self) -> Result<tyrefit::io::LoadOptions> {
        Ok(tyrefit::io::LoadOptions {
            quantity: self.quantity.as_deref().map(str::parse).transpose()?,
            unit: self.unit.clone(),
        })
    }

    /// Load the chosen dataset of `path` with these options.
    pub fn load(&self, path: &std::path::Path) -> Result<tyrefit::frf::Frf> {
        Ok(tyrefit::io::load(
            path,
            self.dataset,
            &self.load_options()?,
        )?)
    }
}

/// A parameter error about the values read from `path` (a fit or parameter file),
/// located in that file; other errors pass unchanged.
pub fn in_parameter_file(path: &std::path::Path, error: Error) -> Error {
    match error {
        e @ (Error::InvalidParameter { .. }
        | Error::UnknownParameter { .. }
        | Error::MissingParameter { .. }) => Error::parse(path, None, e.to_string()),
        other => other,
    }
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Inspect(a) => inspect::run(&a),
        Command::Convert(a) => convert::run(&a),
        Command::Resonances(a) => resonances::run(&a),
        Command::Poles(a) => poles::run(&a),
        Command::Fit(a) => fit::run(&a),
        Command::Simulate(a) => simulate::run(&a),
        Command::Modes(a) => modes::run(&a),
        Command::Batch(a) => batch::run(&a),
        Command::Schema(a) => schema::run(&a),
        Command::Fe(a) => fe::run(&a),
        Command::Study(a) => study::run(&a),
    }
}

/// The library names an option as its request type does ("the `free`
/// option"); on the command line it is a flag. What a command prints as text
/// (summaries, notes) says the flag; the JSON documents and the reports keep
/// the library's wording.
pub fn with_flags(text: &str) -> String {
    const FLAGS: [(&str, &str); 6] = [
        ("the `free` option", "--free"),
        ("the `orders` option", "--orders"),
        ("the `resonances` option", "--resonances"),
        ("the `refine` option off", "--no-refine"),
        ("`max_order`", "--max-order"),
        ("`min_count` option", "--min-count"),
    ];
    FLAGS.iter().fold(text.to_string(), |t, (option, flag)| {
        t.replace(option, flag)
    })
}

/// Write to stdout: a closed pipe (`tyrefit modes … | head`) is not an
/// error (the rest of the output is dropped), any other write error (a full
/// disk) is, naming stdout. Every command prints through this, never
/// `println!` (which panics on both).
pub fn print_stdout(text: &str) -> Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Error::io("stdout", e).into()),
        _ => Ok(()),
    }
}
