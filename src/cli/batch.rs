//! `tyrefit batch`: fit one model to a series of files (e.g. one tyre across
//! inflation pressures) in parallel; see [`tyrefit::batch`] for the outputs.

use std::path::{Path, PathBuf};

use super::{CliError, Result};
use tyrefit::batch::{run_entries, BatchSettings, BatchSummary};
use tyrefit::frf::parse_band;
use tyrefit::identify::{parse_free, parse_orders, FitOptions};
use tyrefit::io::LoadOptions;
use tyrefit::model::ModelKind;

/// Arguments of `tyrefit batch`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model to fit: ring, plate, timoshenko or sdof.
    #[arg(long)]
    pub model: ModelKind,
    /// Tyre description (TOML or JSON); each file's pressure overrides its pressure_pa.
    #[arg(long)]
    pub tyre: PathBuf,
    /// Manifest CSV with columns `file,pressure_bar[,label]` (paths relative to the manifest).
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// Output directory: one sub-directory per file, summary.csv/json, trend.svg, index.html.
    #[arg(long)]
    pub out: PathBuf,
    /// Fit band LO:HI in Hz (default: the model's).
    #[arg(long, allow_hyphen_values = true)]
    pub band: Option<String>,
    /// Comma-separated parameters to identify (default: the model's free set).
    #[arg(long)]
    pub free: Option<String>,
    /// Skip the whole-curve refinement (resonance/procedure estimate only).
    #[arg(long)]
    pub no_refine: bool,
    /// Peak prominence threshold, dB.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub prominence_db: f64,
    /// Circumferential orders of the resonances, in frequency order (ring, beam, plate).
    #[arg(long, allow_hyphen_values = true)]
    pub orders: Option<String>,
    /// Radial share above which a mode is taken as visible in a radial mobility.
    #[arg(long, default_value_t = 0.3, allow_hyphen_values = true)]
    pub radial_share_threshold: f64,
    /// Quantity to assume when a file does not say (mobility, accelerance, receptance).
    #[arg(long)]
    pub quantity: Option<tyrefit::frf::Quantity>,
    /// Unit to assume when a file does not say, e.g. g/N.
    #[arg(long)]
    pub unit: Option<String>,
    /// Files whose names carry the pressure, e.g. tyre_2.0bar.csv (instead of --manifest).
    pub files: Vec<PathBuf>,
}

/// Run `tyrefit batch`: all outputs are written; the status is an error
/// (exit 2) when any file failed.
pub fn run(args: &Args) -> Result<()> {
    let fit = FitOptions {
        band_hz: args.band.as_deref().map(parse_band).transpose()?,
        free: args.free.as_deref().map(parse_free).transpose()?,
        refine: !args.no_refine,
        prominence_db: args.prominence_db,
        orders: args.orders.as_deref().map(parse_orders).transpose()?,
        radial_share_threshold: args.radial_share_threshold,
        ..FitOptions::default()
    };
    fit.check()?;
    let settings = BatchSettings {
        model: args.model,
        tyre: args.tyre.clone(),
        manifest: args.manifest.clone(),
        files: args.files.clone(),
        out: args.out.clone(),
        fit,
        load: LoadOptions {
            quantity: args.quantity,
            unit: args.unit.clone(),
        },
    };
    let (entries, warnings) = tyrefit::batch::entries(&settings)?;
    for w in &warnings {
        eprintln!("tyrefit: warning: {w}");
    }
    let bar = progress_bar(entries.len());
    let summary = run_entries(&settings, &entries, &|done, _| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    let n = summary.rows.len();
    let mut text = String::new();
    for t in &summary.trends {
        if t.slope_per_bar.is_finite() {
            text.push_str(&format!(
                "{}: slope {} per bar over {} files (R² {})\n",
                t.parameter,
                tyrefit::batch::with_unit(format!("{:.6e}", t.slope_per_bar), &t.parameter),
                t.points,
                if t.r_squared.is_finite() {
                    format!("{:.4}", t.r_squared)
                } else {
                    "not defined".into()
                }
            ));
        } else {
            text.push_str(&format!(
                "{}: slope not defined ({} file(s) at fewer than two distinct pressures)\n",
                t.parameter, t.points
            ));
        }
    }
    text.push_str(&format!(
        "{} of {n} files fitted; wrote {}\n",
        n - summary.failed,
        args.out.join("index.html").display()
    ));
    super::print_stdout(&text)?;
    if summary.failed > 0 {
        let summary_csv = args.out.join("summary.csv");
        for line in failure_lines(&summary, MAX_FAILURE_LINES, &summary_csv) {
            eprintln!("tyrefit: {line}");
        }
        return Err(CliError::Failed(format!(
            "batch: {} of {n} files failed; see {}",
            summary.failed,
            summary_csv.display()
        )));
    }
    Ok(())
}

/// An indicatif bar on stderr when it is a terminal, else a hidden one.
fn progress_bar(files: usize) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(files as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} {msg}",
    ) {
        b.set_style(style);
    }
    b
}

/// Most failed files listed one per line on stderr.
pub const MAX_FAILURE_LINES: usize = 20;

/// One line per failed row, `failed: LABEL: ERROR` (the row's label as in
/// the summary), at most `max`, then `… and K more; see SUMMARY`.
pub fn failure_lines(summary: &BatchSummary, max: usize, summary_csv: &Path) -> Vec<String> {
    let failed: Vec<_> = summary
        .rows
        .iter()
        .filter(|r| r.status != tyrefit::batch::BatchStatus::Ok)
        .collect();
    let mut lines: Vec<String> = failed
        .iter()
        .take(max)
        .map(|r| {
            let e = r.error.as_deref().unwrap_or("no error recorded");
            format!("failed: {}: {e}", r.label)
        })
        .collect();
    if failed.len() > max {
        lines.push(format!(
            "… and {} more; see {}",
            failed.len() - max,
            summary_csv.display()
        ));
    }
    lines
}
