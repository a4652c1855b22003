//! `tyrefit convert IN OUT [--to Q] [--dataset N] [--quantity Q --unit U]`:
//! by OUT's extension, a canonical CSV (`.csv`, `.txt`) or UFF58 ASCII
//! (`.uff`, `.unv`, `.uf`), optionally converted to another quantity
//! (`Y = iωH`, `A = iωY`, exact).

use std::path::{Path, PathBuf};

use super::{CliError, Result};
use tyrefit::error::Error;
use tyrefit::frf::{Frf, Quantity};
use tyrefit::io::{self, LoadOptions};

/// Arguments of `tyrefit convert`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input CSV or UFF58 file.
    pub input: PathBuf,
    /// Output file: `.csv`/`.txt` (canonical CSV) or `.uff`/`.unv` (UFF58 ASCII).
    pub output: PathBuf,
    /// Quantity to write (mobility, accelerance, receptance); default: the input's.
    #[arg(long)]
    pub to: Option<Quantity>,
    /// Dataset of the input (0-based); default: every FRF dataset for UFF
    /// output, the only FRF dataset for CSV output.
    #[arg(long)]
    pub dataset: Option<usize>,
    /// Quantity of the input when its file does not say.
    #[arg(long)]
    pub quantity: Option<Quantity>,
    /// Unit of the input when its file does not say (e.g. `g/N`).
    #[arg(long)]
    pub unit: Option<String>,
}

/// Output kinds, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// Canonical CSV.
    Csv,
    /// UFF58 ASCII complex double.
    Uff58,
}

/// The output format for a path's extension.
pub fn output_format(path: &Path) -> Result<OutputFormat> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "csv" | "txt" => Ok(OutputFormat::Csv),
        "uff" | "unv" | "uf" => Ok(OutputFormat::Uff58),
        _ => Err(CliError::Usage(format!(
            "{}: output extension `{ext}` not known (use .csv/.txt for canonical CSV or .uff/.unv for UFF58)",
            path.display()
        ))),
    }
}

/// Do the conversion; returns the FRFs written.
pub fn convert(args: &Args) -> Result<Vec<Frf>> {
    let format = output_format(&args.output)?;
    let options = LoadOptions {
        quantity: args.quantity,
        unit: args.unit.clone(),
    };
    let selected: Vec<Frf> = match args.dataset {
        Some(i) => vec![io::load(&args.input, Some(i), &options)?],
        None => {
            let all = io::load_all(&args.input, &options)?;
            let frfs: Vec<(usize, Frf)> = all
                .into_iter()
                .enumerate()
                .filter(|(_, f)| io::is_frf(f))
                .collect();
            if frfs.is_empty() {
                // load() names what the datasets are
                return Err(io::load(&args.input, None, &options)
                    .err()
                    .unwrap_or_else(|| {
                        Error::Data(format!("{}: no FRF dataset", args.input.display()))
                    })
                    .into());
            }
            if format == OutputFormat::Csv && frfs.len() > 1 {
                return Err(CliError::Usage(format!(
                    "{}: {} FRF datasets ({}); a CSV holds one: choose it with --dataset N",
                    args.input.display(),
                    frfs.len(),
                    frfs.iter()
                        .map(|(i, _)| i.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
            frfs.into_iter().map(|(_, f)| f).collect()
        }
    };
    let out: Vec<Frf> = match args.to {
        Some(q) => selected
            .iter()
            .map(|f| f.to_quantity(q))
            .collect::<tyrefit::error::Result<_>>()?,
        None => selected,
    };
    match format {
        OutputFormat::Csv => io::csv::write_canonical(&args.output, &out[0])?,
        OutputFormat::Uff58 => io::uff::write_uff58(&args.output, &out)?,
    }
    Ok(out)
}

/// Run `tyrefit convert`.
pub fn run(args: &Args) -> Result<()> {
    let out = convert(args)?;
    for f in &out {
        for w in &f.metadata().warnings {
            eprintln!(
                "tyrefit: warning: dataset {}: {w}",
                f.metadata().dataset_index.unwrap_or(0)
            );
        }
    }
    super::inspect::print_stdout(&format!(
        "wrote {}: {} dataset{} of {} ({}), {} points{}\n",
        args.output.display(),
        out.len(),
        if out.len() == 1 { "" } else { "s" },
        out[0].quantity(),
        out[0].quantity().si_unit(),
        out[0].len(),
        if out.len() > 1 { " each" } else { "" }
    ))
}
