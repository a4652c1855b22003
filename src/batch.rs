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

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::{self, FitOptions, FitOutcome};
use crate::io::{self, write_atomic, LoadOptions};
use crate::model::{build_model, MobilityModel, ModelKind, Parameters};
use crate::params::keys::*;
use crate::report::escape::html_escape as esc;
use crate::report::html::fmt_num;
use crate::report::schema::SUMMARY_SCHEMA;
use crate::report::svg::{model_colour, Plot, Series};
use crate::report::{check_out_dir, write_fit_report, SourceInfo, ToolInfo};
use crate::tyre::TyreDescription;

/// Pascals per bar.
pub const PA_PER_BAR: f64 = 1.0e5;

/// One file of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchEntry {
    /// The label as the user wrote it (the manifest's `label` cell, else the
    /// file's stem); the summary keeps it verbatim.
    pub label: String,
    /// Output directory name, unique within the batch (`[A-Za-z0-9._-]`, not
    /// starting with `.`): [`safe_label`] of the label, `-2`, `-3`, … on repeats.
    pub dir: String,
    /// Where the entry comes from, for messages: `MANIFEST:LINE`, or the file
    /// as given on the command line.
    pub origin: String,
    /// Path to read.
    pub path: PathBuf,
    /// The file as the user wrote it (manifest cell or argument).
    pub file: String,
    /// Inflation pressure, bar (gauge, as the paper); NaN when unknown
    /// (then `error` says why).
    pub pressure_bar: f64,
    /// A problem found before fitting (no pressure in the file name, a
    /// pressure out of range): the file becomes a failed row with this error
    /// and is not read.
    pub error: Option<String>,
}

/// Pressure in bar from a file name such as `smooth_2.0bar.csv`,
/// `p2,5bar.uff` or `tyre-3bar-run2.csv`: the number (digits, `.` or `,` as
/// decimal mark) right before the last `bar` (any case) that has one.
pub fn pressure_from_name(name: &str) -> Option<f64> {
    let lower = name.to_ascii_lowercase();
    let bytes = lower.as_bytes();
    let mut found = None;
    let mut from = 0;
    while let Some(i) = lower[from..].find("bar") {
        let at = from + i;
        let mut s = at;
        while s > 0
            && (bytes[s - 1].is_ascii_digit() || bytes[s - 1] == b'.' || bytes[s - 1] == b',')
        {
            s -= 1;
        }
        let num = lower[s..at].replace(',', ".");
        let num = num.trim_start_matches('.');
        if let Ok(v) = num.parse::<f64>() {
            if v.is_finite() && v >= 0.0 {
                found = Some(v);
            }
        }
        from = at + 3;
    }
    found
}

/// A directory-safe label: characters outside `[A-Za-z0-9._-]` become `_`;
/// empty or dot-only labels become `file`; a label starting with `.` gets a
/// `_` in front (no hidden directory).
pub fn safe_label(text: &str) -> String {
    let s: String = text
        .trim()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.chars().all(|c| c == '.') {
        "file".into()
    } else if s.starts_with('.') {
        format!("_{s}")
    } else {
        s
    }
}

/// Make the directory names unique by appending `-2`, `-3`, … to repeats
/// (compared without case, for case-insensitive file systems). Returns one
/// warning per renamed entry, naming it and the entry that has the name.
fn uniquify(entries: &mut [BatchEntry]) -> Vec<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut warnings = Vec::new();
    for i in 0..entries.len() {
        let base = entries[i].dir.clone();
        let mut k = 1;
        let mut holder = None;
        while let Some(&j) = seen.get(&entries[i].dir.to_lowercase()) {
            holder.get_or_insert(j);
            k += 1;
            entries[i].dir = format!("{base}-{k}");
        }
        seen.insert(entries[i].dir.to_lowercase(), i);
        if let Some(j) = holder {
            let (e, other) = (&entries[i], &entries[j]);
            let why = if e.label == other.label {
                format!("label `{}` repeats the label of {}", e.label, other.origin)
            } else {
                format!(
                    "label `{}` gives the same directory name (`{base}`) as {} (label `{}`)",
                    e.label, other.origin, other.label
                )
            };
            warnings.push(format!(
                "{}: {why}; its report goes to `{}/` (the summary keeps the label; `--label {}` chooses it in simulate/modes)",
                e.origin, e.dir, e.dir
            ));
        }
    }
    warnings
}

fn check_pressure(p: f64, where_: &str) -> Result<f64> {
    if p.is_finite() && (0.0..=100.0).contains(&p) {
        Ok(p)
    } else {
        Err(Error::Data(format!(
            "{where_}: pressure {p} bar is not between 0 and 100 bar"
        )))
    }
}

/// Read a manifest: CSV with a header holding `file` and `pressure_bar` (and
/// optionally `label`); `#` lines are comments. Relative paths are resolved
/// against the manifest's directory. A row without a file, or whose pressure
/// is missing, not a number or out of range, is an entry with `error` set
/// (naming the manifest line; its pressure NaN): a failed row, the others are
/// still fitted. Errors: an unreadable manifest, a header without `file` and
/// `pressure_bar`, invalid CSV, no rows. Also returns the warnings of
/// [`uniquify`] (repeated labels).
pub fn read_manifest(path: &Path) -> Result<(Vec<BatchEntry>, Vec<String>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut rd = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let headers: Vec<String> = rd
        .headers()
        .map_err(|e| Error::parse(path, Some(1), format!("invalid CSV header: {e}")))?
        .iter()
        .map(|h| h.to_ascii_lowercase())
        .collect();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let (Some(fc), Some(pc)) = (col("file"), col("pressure_bar")) else {
        return Err(Error::parse(
            path,
            Some(1),
            format!(
                "the header must name the columns `file` and `pressure_bar` (optional `label`), found `{}`",
                headers.join(",")
            ),
        ));
    };
    let lc = col("label");
    let base = path.parent().unwrap_or(Path::new(""));
    let mut out = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            Error::parse(path, line, format!("invalid CSV: {e}"))
        })?;
        let line = rec.position().map(|p| p.line() as usize);
        if rec.iter().all(|c| c.is_empty()) {
            continue;
        }
        let origin = match line {
            Some(l) => format!("{}:{l}", path.display()),
            None => path.display().to_string(),
        };
        let file = rec.get(fc).unwrap_or("").to_string();
        let ptext = rec.get(pc).unwrap_or("");
        // a bad row is a failed row with its error, not the end of the batch
        let checked: std::result::Result<f64, String> = if file.is_empty() {
            Err(Error::parse(path, line, "missing file").to_string())
        } else if ptext.is_empty() {
            Err(Error::parse(path, line, "missing pressure_bar").to_string())
        } else {
            match ptext.parse::<f64>() {
                Ok(p) => check_pressure(p, &origin).map_err(|e| e.to_string()),
                Err(_) => Err(Error::parse(
                    path,
                    line,
                    format!("pressure_bar `{ptext}` is not a number"),
                )
                .to_string()),
            }
        };
        let (pressure_bar, error) = match checked {
            Ok(p) => (p, None),
            Err(e) => (f64::NAN, Some(e)),
        };
        let fpath = Path::new(&file);
        let resolved = if fpath.is_absolute() {
            fpath.to_path_buf()
        } else {
            base.join(fpath)
        };
        let label = match lc.and_then(|i| rec.get(i)).filter(|l| !l.is_empty()) {
            Some(l) => l.to_string(),
            None => fpath
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| file.clone()),
        };
        out.push(BatchEntry {
            dir: safe_label(&label),
            label,
            origin,
            path: resolved,
            file,
            pressure_bar,
            error,
        });
    }
    if out.is_empty() {
        return Err(Error::parse(path, None, "the manifest lists no files"));
    }
    let warnings = uniquify(&mut out);
    Ok((out, warnings))
}

/// Entries from file names carrying the pressure (`*_2.0bar.*`); labelled by
/// file stem. A name without a pressure, or with one out of range, gives an
/// entry with `error` set (a failed row: the other files are still fitted).
/// Errors: no file given. Also returns the warnings of [`uniquify`] (two
/// files with the same stem).
pub fn entries_from_names(files: &[PathBuf]) -> Result<(Vec<BatchEntry>, Vec<String>)> {
    if files.is_empty() {
        return Err(Error::InvalidOption {
            option: "files",
            value: None,
            why: "no files to fit: give a manifest or the files".into(),
        });
    }
    let mut out = Vec::new();
    for f in files {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (pressure_bar, error) = match pressure_from_name(&name) {
            None => (
                f64::NAN,
                Some(format!(
                    "{}: no pressure in the file name (expected e.g. tyre_2.0bar.csv); use a manifest",
                    f.display()
                )),
            ),
            Some(p) => match check_pressure(p, &f.display().to_string()) {
                Ok(p) => (p, None),
                Err(e) => (p, Some(e.to_string())),
            },
        };
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or(name);
        out.push(BatchEntry {
            dir: safe_label(&stem),
            label: stem,
            origin: f.display().to_string(),
            path: f.clone(),
            file: f.display().to_string(),
            pressure_bar,
            error,
        });
    }
    let warnings = uniquify(&mut out);
    Ok((out, warnings))
}

/// The tyre description at `pressure_pa`: `[rig] pressure_pa`, and the
/// model section's `pressure_pa` for the ring and the Timoshenko beam (or
/// any model whose section already sets it).
pub fn tyre_at_pressure(
    tyre: &TyreDescription,
    kind: ModelKind,
    pressure_pa: f64,
) -> TyreDescription {
    let mut t = tyre.clone();
    t.set_number("rig", PRESSURE_PA, pressure_pa);
    let has = matches!(
        t.document.get(kind.name()),
        Some(serde_json::Value::Object(m)) if m.contains_key(PRESSURE_PA)
    );
    if matches!(kind, ModelKind::Ring | ModelKind::Timoshenko) || has {
        t.set_number(kind.name(), PRESSURE_PA, pressure_pa);
    }
    t
}

/// What a batch needs from fitting one file.
pub struct FileFit {
    /// The measurement (any quantity).
    pub measured: Frf,
    /// Its provenance.
    pub source: SourceInfo,
    /// The fit.
    pub outcome: FitOutcome,
    /// The fitted model.
    pub model: Box<dyn MobilityModel>,
}

/// Load `entry`, set its pressure in the tyre description and fit `kind`.
pub fn fit_file(
    entry: &BatchEntry,
    kind: ModelKind,
    tyre: &TyreDescription,
    options: &FitOptions,
    load: &LoadOptions,
) -> Result<FileFit> {
    let measured = io::load(&entry.path, None, load)?;
    let source = SourceInfo::from_frf(&measured)?;
    let t = tyre_at_pressure(tyre, kind, entry.pressure_bar * PA_PER_BAR);
    let outcome = identify::fit(kind, Some(&measured), &t, options)?;
    let model = build_model(kind, &outcome.parameters, &options.model_options)?;
    Ok(FileFit {
        measured,
        source,
        outcome,
        model,
    })
}

/// How one file of a batch ended (`status` of a summary row).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BatchStatus {
    /// Fitted: a result, used in the trends.
    #[serde(rename = "ok")]
    Ok,
    /// Not fitted (unreadable file, no pressure, identification error): see `error`.
    #[serde(rename = "failed")]
    Failed,
    /// The optimiser stopped at its limit: the parameters are its last
    /// iterate, kept, counted as failed, left out of the trends.
    #[serde(rename = "not converged")]
    NotConverged,
}

impl BatchStatus {
    /// The status as written in the summary (`ok`, `failed`, `not converged`).
    pub fn as_str(self) -> &'static str {
        match self {
            BatchStatus::Ok => "ok",
            BatchStatus::Failed => "failed",
            BatchStatus::NotConverged => "not converged",
        }
    }
}

impl std::fmt::Display for BatchStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One row of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchRow {
    /// The label as the user wrote it (manifest `label`, else the file's stem).
    pub label: String,
    /// The file as given.
    pub file: String,
    /// Pressure, bar (`null` when unknown: a failed file without a pressure in its name).
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub pressure_bar: f64,
    /// Pressure, Pa (`null` when unknown).
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub pressure_pa: f64,
    /// Model name.
    pub model: ModelKind,
    /// `ok`, `failed`, or `not converged` (the optimiser stopped at its limit: parameters kept, counted as failed, left out of the trends).
    pub status: BatchStatus,
    /// The error of a failed file.
    pub error: Option<String>,
    /// Every parameter of the fitted model, SI (empty when failed).
    #[serde(with = "crate::report::document::nan_map")]
    pub parameters: Parameters,
    /// Standard errors of the identified parameters (`null` when not computable).
    #[serde(with = "crate::report::document::nan_map")]
    pub std_error: Parameters,
    /// Identified parameter names.
    #[serde(default)]
    pub free: Vec<String>,
    /// RMS level difference over the fit band, dB.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub rms_db: f64,
    /// Max |ΔL| over the fit band, dB.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub max_abs_db: f64,
    /// FRAC over the fit band.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub frac: f64,
    /// Report directory relative to the batch directory: the label made safe
    /// for a directory name ([`BatchEntry::dir`]); None when no report was written.
    pub output_dir: Option<String>,
}

/// Least-squares line of one parameter against pressure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trend {
    /// Parameter key.
    pub parameter: String,
    /// Successful files used.
    pub points: usize,
    /// Slope, parameter unit per bar.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub slope_per_bar: f64,
    /// Slope, parameter unit per Pa.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub slope_per_pa: f64,
    /// Value of the line at 0 bar.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub intercept: f64,
    /// Coefficient of determination of the line.
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub r_squared: f64,
}

/// `summary.json` (schema `tyrefit.summary/1`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BatchSummary {
    /// Always [`SUMMARY_SCHEMA`].
    pub schema: String,
    /// Writer.
    pub tool: ToolInfo,
    /// Model fitted.
    pub model: ModelKind,
    /// Tyre description file.
    pub tyre: Option<String>,
    /// One row per file, in input order.
    pub rows: Vec<BatchRow>,
    /// One line per fitted parameter.
    pub trends: Vec<Trend>,
    /// Number of failed files.
    pub failed: usize,
}

/// Ordinary least squares `y = a + b x`: returns `(a, b, R²)`; None with
/// fewer than two distinct x. R² is 1 when all y are equal and fitted exactly.
pub fn least_squares_line(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = x.len().min(y.len());
    if n < 2 {
        return None;
    }
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let sxx: f64 = x[..n].iter().map(|v| (v - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let sxy: f64 = x[..n]
        .iter()
        .zip(&y[..n])
        .map(|(a, b)| (a - mx) * (b - my))
        .sum();
    let syy: f64 = y[..n].iter().map(|v| (v - my).powi(2)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let ss_res: f64 = x[..n]
        .iter()
        .zip(&y[..n])
        .map(|(xi, yi)| (yi - a - b * xi).powi(2))
        .sum();
    let r2 = if syy > 0.0 { 1.0 - ss_res / syy } else { 1.0 };
    Some((a, b, r2))
}

/// Trends of every fitted parameter (the union of the rows' `free` lists, in
/// first-seen order) over the successful rows.
pub fn trends(rows: &[BatchRow]) -> Vec<Trend> {
    let mut keys: Vec<String> = Vec::new();
    for r in rows.iter().filter(|r| r.status == BatchStatus::Ok) {
        for k in &r.free {
            if !keys.contains(k) {
                keys.push(k.clone());
            }
        }
    }
    keys.into_iter()
        .map(|k| {
            let (x, y): (Vec<f64>, Vec<f64>) = rows
                .iter()
                .filter(|r| r.status == BatchStatus::Ok)
                .filter_map(|r| r.parameters.get(&k).map(|v| (r.pressure_bar, *v)))
                .filter(|(_, v)| v.is_finite())
                .unzip();
            let (a, b, r2) = least_squares_line(&x, &y).unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            Trend {
                parameter: k,
                points: x.len(),
                slope_per_bar: b,
                slope_per_pa: b / PA_PER_BAR,
                intercept: a,
                r_squared: r2,
            }
        })
        .collect()
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

fn process(
    entry: &BatchEntry,
    kind: ModelKind,
    out: &Path,
    fitter: &(dyn Fn(&BatchEntry) -> Result<FileFit> + Sync),
) -> BatchRow {
    let mut row = BatchRow {
        label: entry.label.clone(),
        file: entry.file.clone(),
        pressure_bar: entry.pressure_bar,
        pressure_pa: entry.pressure_bar * PA_PER_BAR,
        model: kind,
        status: BatchStatus::Failed,
        error: None,
        parameters: Parameters::new(),
        std_error: Parameters::new(),
        free: Vec::new(),
        rms_db: f64::NAN,
        max_abs_db: f64::NAN,
        frac: f64::NAN,
        output_dir: None,
    };
    if let Some(e) = &entry.error {
        row.error = Some(e.clone());
        return row;
    }
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<FileFit> {
        let fit = fitter(entry)?;
        let fits = [(fit.outcome.clone(), fit.model.clone())];
        write_fit_report(
            &out.join(&entry.dir),
            Some(&fit.measured),
            &fits,
            &fit.source,
            &[],
        )?;
        Ok(fit)
    }));
    match result {
        Ok(Ok(fit)) => {
            // A fit whose optimiser stopped without converging keeps its last
            // iterate in the row (and its report) but is not a result: it counts
            // as failed and stays out of the trends.
            let c = &fit.outcome.convergence;
            if c.converged {
                row.status = BatchStatus::Ok;
            } else {
                row.status = BatchStatus::NotConverged;
                row.error = Some(format!(
                    "the optimiser did not converge ({}; {} iterations): the parameters are its last iterate",
                    c.reason, c.iterations
                ));
            }
            row.parameters = fit.outcome.parameters.clone();
            row.std_error = fit.outcome.std_error.clone();
            row.free = fit.outcome.free.clone();
            if let Some(r) = &fit.outcome.residuals {
                row.rms_db = r.rms_db;
                row.max_abs_db = r.max_abs_db;
                row.frac = r.frac;
            }
            row.output_dir = Some(entry.dir.clone());
        }
        Ok(Err(e)) => row.error = Some(e.to_string()),
        Err(p) => row.error = Some(format!("internal error: {}", panic_message(p))),
    }
    row
}

/// Fit every entry (in parallel with rayon) with `fitter`, write each
/// report, then `summary.csv`, `summary.json`, `trend.svg` and `index.html`
/// into `out`. Returns the summary; failures are rows, not an `Err` (the
/// caller decides the exit status). `progress` draws an indicatif bar on
/// stderr (only when stderr is a terminal).
pub fn run_batch(
    entries: &[BatchEntry],
    kind: ModelKind,
    tyre_path: Option<String>,
    out: &Path,
    fitter: &(dyn Fn(&BatchEntry) -> Result<FileFit> + Sync),
    progress: bool,
) -> Result<BatchSummary> {
    check_out_dir(out)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bar = if progress && std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(entries.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} {msg}",
        ) {
            b.set_style(style);
        }
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    // Twice as many workers as cores: each file ends with four fsync'ed
    // writes (≈ 2 ms each, I/O wait), which the extra workers overlap with
    // other files' fitting.
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let work = || -> Vec<BatchRow> {
        entries
            .par_iter()
            .map(|e| {
                let r = process(e, kind, out, fitter);
                bar.inc(1);
                r
            })
            .collect()
    };
    let rows = match rayon::ThreadPoolBuilder::new()
        .num_threads(2 * cores)
        .build()
    {
        Ok(pool) => pool.install(work),
        Err(_) => work(),
    };
    bar.finish_and_clear();
    let trends = trends(&rows);
    let failed = rows.iter().filter(|r| r.status != BatchStatus::Ok).count();
    let summary = BatchSummary {
        schema: SUMMARY_SCHEMA.into(),
        tool: ToolInfo::default(),
        model: kind,
        tyre: tyre_path,
        rows,
        trends,
        failed,
    };
    write_atomic(&out.join("summary.csv"), summary_csv(&summary)?.as_bytes())?;
    let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    write_atomic(&out.join("trend.svg"), trend_svg(&summary).as_bytes())?;
    write_atomic(&out.join("index.html"), index_html(&summary).as_bytes())?;
    Ok(summary)
}

/// Parameter keys of the summary columns: fitted ones first (first-seen
/// order), then the others alphabetically.
fn parameter_columns(s: &BatchSummary) -> (Vec<String>, Vec<String>) {
    let mut fitted: Vec<String> = s.trends.iter().map(|t| t.parameter.clone()).collect();
    // rows without a trend (e.g. every row `not converged`) keep their
    // identified parameters' standard-error columns
    for r in &s.rows {
        for k in &r.free {
            if !fitted.contains(k) {
                fitted.push(k.clone());
            }
        }
    }
    let mut given: BTreeSet<String> = BTreeSet::new();
    for r in &s.rows {
        for k in r.parameters.keys() {
            if !fitted.contains(k) {
                given.insert(k.clone());
            }
        }
    }
    (fitted, given.into_iter().collect())
}

/// `summary.csv`: `label,file,output_dir,pressure_bar,status,rms_db,max_abs_db,frac`,
/// then each fitted parameter and its `_std_error`, then the given
/// parameters, then `error`. Empty cells for missing values; a cell with a
/// comma, quote or line break is quoted (RFC 4180).
pub fn summary_csv(s: &BatchSummary) -> Result<String> {
    let (fitted, given) = parameter_columns(s);
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "label",
        "file",
        "output_dir",
        "pressure_bar",
        "status",
        "rms_db",
        "max_abs_db",
        "frac",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in &fitted {
        header.push(k.clone());
        header.push(format!("{k}_std_error"));
    }
    header.extend(given.iter().cloned());
    header.push("error".into());
    let csv_err = |e: csv::Error| Error::Data(format!("summary.csv: {e}"));
    w.write_record(&header).map_err(csv_err)?;
    let num = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map(|x| x.to_string())
            .unwrap_or_default()
    };
    for r in &s.rows {
        let mut rec = vec![
            r.label.clone(),
            r.file.clone(),
            r.output_dir.clone().unwrap_or_default(),
            num(Some(r.pressure_bar)),
            r.status.to_string(),
            num(Some(r.rms_db)),
            num(Some(r.max_abs_db)),
            num(Some(r.frac)),
        ];
        for k in &fitted {
            rec.push(num(r.parameters.get(k).copied()));
            rec.push(num(r.std_error.get(k).copied()));
        }
        for k in &given {
            rec.push(num(r.parameters.get(k).copied()));
        }
        rec.push(r.error.clone().unwrap_or_default());
        w.write_record(&rec).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Data(format!("summary.csv: {e}")))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// `value` followed by the unit of parameter `key` (nothing for a
/// dimensionless one such as a loss factor).
pub fn with_unit(value: String, key: &str) -> String {
    match crate::model::parameter_unit(key) {
        "" => value,
        u => format!("{value} {u}"),
    }
}

/// One panel per fitted parameter: values of the successful files against
/// pressure (dots) and the least-squares line (dashed).
pub fn trend_plots(s: &BatchSummary) -> Vec<Plot> {
    s.trends
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (x, y): (Vec<f64>, Vec<f64>) = s
                .rows
                .iter()
                .filter(|r| r.status == BatchStatus::Ok)
                .filter_map(|r| r.parameters.get(&t.parameter).map(|v| (r.pressure_bar, *v)))
                .unzip();
            let mut p = Plot::new(
                &format!("trend{i}"),
                &format!(
                    "{} against pressure — slope {} per bar",
                    t.parameter,
                    with_unit(fmt_num(t.slope_per_bar), &t.parameter)
                ),
                "Pressure (bar)",
                &t.parameter,
                false,
            );
            p.size = (700.0, 300.0);
            p.series.push(Series {
                name: t.parameter.clone(),
                x,
                y,
                colour: model_colour(s.model.name()).into(),
                dashed: false,
                dots: true,
                width: 0.0,
            });
            if t.slope_per_bar.is_finite() {
                p.lines
                    .push((t.intercept, t.slope_per_bar, "#000000".into()));
            }
            p
        })
        .collect()
}

/// `trend.svg`: the panels of [`trend_plots`] stacked in one SVG document.
pub fn trend_svg(s: &BatchSummary) -> String {
    let plots = trend_plots(s);
    let h: f64 = plots.iter().map(|p| p.size.1).sum::<f64>().max(40.0);
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"700\" height=\"{h}\" viewBox=\"0 0 700 {h}\" font-family=\"sans-serif\" font-size=\"12\">"
    );
    if plots.is_empty() {
        out.push_str("<text x=\"10\" y=\"24\">no successful fit: nothing to plot</text>\n");
    }
    let mut y = 0.0;
    for p in &plots {
        let inner = p
            .to_svg(false)
            .replacen("<svg ", &format!("<svg y=\"{y}\" "), 1);
        out.push_str(&inner);
        y += p.size.1;
    }
    out.push_str("</svg>\n");
    out
}

/// `index.html`: the rows (linking each report), the trends and their plots.
pub fn index_html(s: &BatchSummary) -> String {
    let (fitted, _) = parameter_columns(s);
    let mut h = String::new();
    let title = format!(
        "tyrefit batch — {} model, {} files{}",
        s.model,
        s.rows.len(),
        if s.failed > 0 {
            format!(", {} failed", s.failed)
        } else {
            String::new()
        }
    );
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>\n\
         body{{font-family:sans-serif;margin:1.5em;max-width:1100px}}table{{border-collapse:collapse;margin:0.5em 0 1em}}\n\
         td,th{{border:1px solid #bbb;padding:2px 6px;text-align:right}}th{{background:#eee}}td.l{{text-align:left}}\n\
         tr.failed td{{background:#fdd}}\n</style>\n</head>\n<body>\n<h1>{t}</h1>\n",
        t = esc(&title)
    );
    if let Some(t) = &s.tyre {
        let _ = writeln!(h, "<p>Tyre description: {}</p>", esc(t));
    }
    h.push_str("<h2>Files</h2>\n<table>\n<tr><th>label</th><th>file</th><th>pressure (bar)</th><th>status</th><th>RMS dB</th><th>FRAC</th>");
    for k in &fitted {
        let _ = write!(h, "<th>{}</th><th>± std error</th>", esc(k));
    }
    h.push_str("<th>error</th></tr>\n");
    for r in &s.rows {
        let label = match &r.output_dir {
            Some(d) => format!("<a href=\"{}/report.html\">{}</a>", esc(d), esc(&r.label)),
            None => esc(&r.label),
        };
        let _ = write!(
            h,
            "<tr class=\"{}\"><td class=\"l\">{label}</td><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td>",
            esc(r.status.as_str()),
            esc(&r.file),
            fmt_num(r.pressure_bar),
            esc(r.status.as_str()),
            fmt_num(r.rms_db),
            fmt_num(r.frac)
        );
        for k in &fitted {
            let _ = write!(
                h,
                "<td>{}</td><td>{}</td>",
                r.parameters
                    .get(k)
                    .map(|v| fmt_num(*v))
                    .unwrap_or_else(|| "–".into()),
                r.std_error
                    .get(k)
                    .map(|v| fmt_num(*v))
                    .unwrap_or_else(|| "–".into())
            );
        }
        let _ = writeln!(
            h,
            "<td class=\"l\">{}</td></tr>",
            esc(r.error.as_deref().unwrap_or(""))
        );
    }
    h.push_str("</table>\n<h2>Trend</h2>\n<table>\n<tr><th>parameter</th><th>files</th><th>slope per bar</th><th>value at 0 bar</th><th>R²</th></tr>\n");
    for t in &s.trends {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&t.parameter),
            t.points,
            esc(&with_unit(fmt_num(t.slope_per_bar), &t.parameter)),
            esc(&with_unit(fmt_num(t.intercept), &t.parameter)),
            fmt_num(t.r_squared)
        );
    }
    h.push_str("</table>\n");
    for p in trend_plots(s) {
        h.push_str(&p.to_svg(false));
    }
    let _ = writeln!(
        h,
        "<p>Written by {} {}; summary.csv and summary.json hold the same rows.</p>\n</body>\n</html>",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION")
    );
    h
}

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
    /// Show a progress bar on a terminal.
    pub progress: bool,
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
    run_entries(settings, &entries)
}

/// [`run`] on entries from [`entries`].
pub fn run_entries(settings: &BatchSettings, entries: &[BatchEntry]) -> Result<BatchSummary> {
    let tyre = TyreDescription::load(&settings.tyre)?;
    let kind = settings.model;
    // A tyre description the model cannot be set up from fails every file the
    // same way: say it once, before anything is fitted.
    let probe = tyre_at_pressure(&tyre, kind, 2.0 * PA_PER_BAR);
    if let Err(e) = crate::identify::check_tyre(kind, &probe) {
        return Err(Error::Data(format!(
            "{}: the {kind} model cannot be set up from this tyre description ({e}); nothing was fitted",
            settings.tyre.display()
        )));
    }
    let fitter = |e: &BatchEntry| fit_file(e, kind, &tyre, &settings.fit, &settings.load);
    run_batch(
        entries,
        kind,
        Some(settings.tyre.display().to_string()),
        &settings.out,
        &fitter,
        settings.progress,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_in_names() {
        assert_eq!(pressure_from_name("smooth_2.0bar.csv"), Some(2.0));
        assert_eq!(pressure_from_name("tyre-3bar-run2.uff"), Some(3.0));
        assert_eq!(pressure_from_name("p2,5BAR.csv"), Some(2.5));
        assert_eq!(pressure_from_name("barrel_1.5bar.csv"), Some(1.5));
        assert_eq!(pressure_from_name("tyre.csv"), None);
        assert_eq!(pressure_from_name("bar.csv"), None);
    }

    fn entry(label: &str, origin: &str) -> BatchEntry {
        BatchEntry {
            label: label.into(),
            dir: safe_label(label),
            origin: origin.into(),
            path: "a".into(),
            file: "a".into(),
            pressure_bar: 1.0,
            error: None,
        }
    }

    #[test]
    fn labels_are_safe_and_unique() {
        assert_eq!(safe_label("a b/../c"), "a_b_.._c");
        assert_eq!(safe_label(".."), "file");
        assert_eq!(safe_label(""), "file");
        // no hidden directory
        assert_eq!(safe_label("../../escaped"), "_.._.._escaped");
        assert_eq!(safe_label(".hidden"), "_.hidden");
        assert_eq!(safe_label("<b>one</b>&amp"), "_b_one__b__amp");
        let mut e = vec![
            entry("x", "m.csv:2"),
            entry("x", "m.csv:3"),
            entry("X", "m.csv:4"),
            entry("a b", "m.csv:5"),
            entry("a_b", "m.csv:6"),
        ];
        let w = uniquify(&mut e);
        let dirs: Vec<&str> = e.iter().map(|e| e.dir.as_str()).collect();
        assert_eq!(dirs, ["x", "x-2", "X-3", "a_b", "a_b-2"]);
        // the labels are untouched
        assert_eq!(e[2].label, "X");
        assert_eq!(e[3].label, "a b");
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(
            w[0].starts_with(
                "m.csv:3: label `x` repeats the label of m.csv:2; its report goes to `x-2/`"
            ),
            "{w:?}"
        );
        assert!(
            w[2].starts_with(
                "m.csv:6: label `a_b` gives the same directory name (`a_b`) as m.csv:5 (label `a b`); its report goes to `a_b-2/`"
            ),
            "{w:?}"
        );
    }

    #[test]
    fn least_squares_recovers_a_known_line() {
        let x = [1.0, 1.5, 2.0, 2.5, 3.0];
        let y: Vec<f64> = x.iter().map(|p| 6e5 + 2.5e5 * p).collect();
        let (a, b, r2) = least_squares_line(&x, &y).unwrap();
        assert!((a - 6e5).abs() < 1e-6 && (b - 2.5e5).abs() < 1e-6 && (r2 - 1.0).abs() < 1e-12);
        // Symmetric noise ±e around the line at x = 1, 2, 3 with pattern (+, −2, +)·e keeps the slope.
        let y = [10.0 + 1.0, 20.0 - 2.0, 30.0 + 1.0];
        let (_, b, r2) = least_squares_line(&[1.0, 2.0, 3.0], &y).unwrap();
        assert!((b - 10.0).abs() < 1e-12 && r2 < 1.0);
        assert!(least_squares_line(&[2.0, 2.0], &[1.0, 2.0]).is_none());
    }

    #[test]
    fn pressure_goes_into_rig_and_model() {
        let t = TyreDescription::default();
        let r = tyre_at_pressure(&t, ModelKind::Ring, 2.0e5);
        assert_eq!(r.number("rig", PRESSURE_PA).unwrap(), Some(2.0e5));
        assert_eq!(r.number("ring", PRESSURE_PA).unwrap(), Some(2.0e5));
        let p = tyre_at_pressure(&t, ModelKind::Plate, 2.0e5);
        assert_eq!(p.number("plate", PRESSURE_PA).unwrap(), None);
        assert_eq!(p.number("rig", PRESSURE_PA).unwrap(), Some(2.0e5));
    }
}
