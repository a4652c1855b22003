//! Batch identification of one model over a series of files (typically one
//! tyre at several inflation pressures), in parallel.
//!
//! Inputs: a manifest CSV with columns `file,pressure_bar` and an optional
//! `label` (relative paths resolved against the manifest's directory), or a
//! list of files whose names carry the pressure (`tyre_2.0bar.csv`). The
//! pressure `p` of each file sets `[rig] pressure_pa = p·10⁵` and, for the
//! models with a pressure term (ring, Timoshenko) or whose tyre section
//! already has one, the model's `pressure_pa`.
//!
//! Outputs in DIR: `DIR/<dir>/` per file (see
//! [`crate::report::write_fit_report`]; `<dir>` is the label made safe for a
//! directory name, see [`safe_label`]), `summary.csv` and `summary.json`
//! (one row per file: the label as written, file, output directory,
//! pressure, every parameter, standard errors, residuals, status, error;
//! schema `tyrefit.summary/1`), `trend.svg`
//! (each fitted parameter against pressure, the paper's Figure 11, with its
//! least-squares line) and `index.html`. Every file is written atomically. A
//! file that fails, or a manifest row that is unusable (no file, a pressure
//! that is not a number or out of range), is a row with status `failed` and
//! its error; the others finish.

mod manifest;
mod run;
mod summary;

use std::path::PathBuf;

pub use manifest::{entries_from_names, pressure_from_name, read_manifest, safe_label, BatchEntry};
pub use run::{
    empty_row, fit_file, fitted_row, run_batch, summarize, tyre_at_pressure, write_summary, Fitter,
    Progress,
};
pub use summary::{
    index_html, least_squares_line, summary_csv, trend_svg, trends, with_unit, BatchRow,
    BatchStatus, BatchSummary, Trend,
};

use crate::error::{Error, Result};
use crate::identify::FitOptions;
use crate::io::LoadOptions;
use crate::model::ModelKind;
use crate::tyre::TyreDescription;

/// Pascals per bar.
pub const PA_PER_BAR: f64 = 1.0e5;

/// Everything `tyrefit batch` needs.
#[derive(Debug, Clone)]
pub struct BatchSettings {
    /// Model to fit.
    pub model: ModelKind,
    /// Tyre description file.
    pub tyre: PathBuf,
    /// Manifest (alternative to `files`).
    pub manifest: Option<PathBuf>,
    /// Files with the pressure in their names.
    pub files: Vec<PathBuf>,
    /// Output directory.
    pub out: PathBuf,
    /// Fit settings shared by all files.
    pub fit: FitOptions,
    /// Loader settings.
    pub load: LoadOptions,
}

/// The entries of a batch, from the manifest or the file names, and the
/// warnings about them (repeated labels renamed for their directories).
pub fn entries(settings: &BatchSettings) -> Result<(Vec<BatchEntry>, Vec<String>)> {
    match (&settings.manifest, settings.files.is_empty()) {
        (Some(_), false) => Err(Error::InvalidOption {
            option: "manifest",
            value: None,
            why: "give either a manifest or files, not both".into(),
        }),
        (Some(m), true) => read_manifest(m),
        (None, _) => entries_from_names(&settings.files),
    }
}

/// Run a batch from settings: entries from the manifest or the names (their
/// warnings dropped; see [`entries`] and [`run_entries`]), the default
/// fitter ([`fit_file`]), all outputs written. Returns the summary (check
/// `failed`).
pub fn run(settings: &BatchSettings) -> Result<BatchSummary> {
    let (entries, _) = entries(settings)?;
    run_entries(settings, &entries, &|_, _| {})
}

/// [`run`] on entries from [`entries`], reporting `progress` after each file.
pub fn run_entries(
    settings: &BatchSettings,
    entries: &[BatchEntry],
    progress: &Progress<'_>,
) -> Result<BatchSummary> {
    let tyre = TyreDescription::load(&settings.tyre)?;
    run_entries_with(
        settings,
        &tyre,
        Some(settings.tyre.display().to_string()),
        entries,
        progress,
    )
}

/// [`run_entries`] with the tyre description given (`settings.tyre` is not
/// read; `tyre_label` is the summary's `tyre`): for a description built in
/// memory, e.g. from a Python dict.
pub fn run_entries_with(
    settings: &BatchSettings,
    tyre: &TyreDescription,
    tyre_label: Option<String>,
    entries: &[BatchEntry],
    progress: &Progress<'_>,
) -> Result<BatchSummary> {
    let kind = settings.model;
    // A tyre description the model cannot be set up from fails every file the
    // same way: say it once, before anything is fitted.
    let probe = tyre_at_pressure(tyre, kind, 2.0 * PA_PER_BAR);
    if let Err(e) = crate::identify::check_tyre(kind, &probe) {
        return Err(Error::Data(format!(
            "{}: the {kind} model cannot be set up from this tyre description ({e}); nothing was fitted",
            tyre.label()
        )));
    }
    let fitter = |e: &BatchEntry| fit_file(e, kind, tyre, &settings.fit, &settings.load);
    run_batch(entries, kind, tyre_label, &settings.out, &fitter, progress)
}
