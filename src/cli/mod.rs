//! Command-line front end: one module per subcommand, each with a clap
//! `Args` struct and a `run` function. `main.rs` only parses and calls [`run`].

use clap::{Parser, Subcommand};

use crate::error::{Error, Result};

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
    /// Load the chosen dataset of `path` with these options.
    pub fn load(&self, path: &std::path::Path) -> Result<crate::frf::Frf> {
        let options = crate::io::LoadOptions {
            quantity: self.quantity.as_deref().map(str::parse).transpose()?,
            unit: self.unit.clone(),
        };
        crate::io::load(path, self.dataset, &options)
    }
}

/// A parameter error about the values read from `path` (a fit or parameter file),
/// located in that file; other errors pass unchanged.
pub fn in_parameter_file(path: &std::path::Path, error: Error) -> Error {
    match error {
        Error::Parameter { name, message } => {
            Error::parse(path, None, format!("parameter `{name}`: {message}"))
        }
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
    }
}

/// Write to stdout: a closed pipe (`tyrefit modes … | head`) is not an
/// error (the rest of the output is dropped), any other write error (a full
/// disk) is, naming stdout. Every command prints through this, never
/// `println!` (which panics on both).
pub fn print_stdout(text: &str) -> crate::error::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(crate::error::Error::io("stdout", e))
        }
        _ => Ok(()),
    }
}
