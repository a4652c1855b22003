//! Running a batch: each entry's tyre description at its pressure, one
//! fit session per file ([`crate::session`]), each report written, the
//! failures kept as rows, in parallel; then the summary files.

use std::path::Path;

use rayon::prelude::*;

use super::manifest::BatchEntry;
use super::summary::{
    index_html, summary_csv, trend_svg, trends, BatchRow, BatchStatus, BatchSummary,
};
use super::PA_PER_BAR;
use crate::error::{Error, Result};
use crate::identify::FitOptions;
use crate::io::{write_atomic, LoadOptions};
use crate::model::{ModelKind, Parameters};
use crate::params::keys::*;
use crate::report::schema::SUMMARY_SCHEMA;
use crate::report::{check_out_dir, ToolInfo};
use crate::session::{FitRequest, FitResult, Input};
use crate::tyre::TyreDescription;

/// Progress of a batch, reported by [`run_batch`] after each file:
/// `(files done, files in the batch)`, from any worker thread. The caller
/// draws it (the command line draws a bar on a terminal).
pub type Progress<'a> = dyn Fn(usize, usize) + Sync + 'a;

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
        t.raw_section(kind.name()),
        Some(serde_json::Value::Object(m)) if m.contains_key(PRESSURE_PA)
    );
    if matches!(kind, ModelKind::Ring | ModelKind::Timoshenko) || has {
        t.set_number(kind.name(), PRESSURE_PA, pressure_pa);
    }
    t
}

/// Load `entry`, set its pressure in the tyre description and fit `kind`:
/// one fit session ([`crate::session::fit`]), so a file of a batch gets
/// exactly what `tyrefit fit` gives it.
pub fn fit_file(
    entry: &BatchEntry,
    kind: ModelKind,
    tyre: &TyreDescription,
    options: &FitOptions,
    load: &LoadOptions,
) -> Result<FitResult> {
    let t = tyre_at_pressure(tyre, kind, entry.pressure_bar * PA_PER_BAR);
    FitRequest::new(Input::File {
        path: entry.path.clone(),
        dataset: None,
        load: load.clone(),
    })
    .tyre(t)
    .model(kind)
    .options(options.clone())
    .run()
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

/// The row of an entry before fitting: status `failed`, no values (set
/// `error` to say why it failed).
pub fn empty_row(entry: &BatchEntry, kind: ModelKind) -> BatchRow {
    BatchRow {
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
        ambiguous: Vec::new(),
        rms_db: f64::NAN,
        max_abs_db: f64::NAN,
        frac: f64::NAN,
        output_dir: None,
    }
}

/// The row of a fitted entry. A fit whose optimiser stopped without
/// converging keeps its last iterate in the row (and its report) but is not
/// a result: it counts as failed and stays out of the trends. `row` is the
/// entry's [`empty_row`]; its `output_dir` becomes the entry's `dir`.
pub fn fitted_row(mut row: BatchRow, entry: &BatchEntry, fit: &FitResult) -> BatchRow {
    let Some(f) = fit.fits.first() else {
        row.error = Some("no model was fitted".into());
        return row;
    };
    let o = &f.outcome;
    let c = &o.convergence;
    if c.converged {
        row.status = BatchStatus::Ok;
    } else {
        row.status = BatchStatus::NotConverged;
        row.error = Some(format!(
            "the optimiser did not converge ({}; {} iterations): the parameters are its last iterate",
            c.reason, c.iterations
        ));
    }
    row.parameters = o.parameters.clone();
    row.std_error = o.std_error.clone();
    row.free = o.free.clone();
    row.ambiguous = o
        .search
        .as_ref()
        .map(|s| s.ambiguous.iter().map(|a| a.key.clone()).collect())
        .unwrap_or_default();
    if let Some(r) = &o.residuals {
        row.rms_db = r.rms_db;
        row.max_abs_db = r.max_abs_db;
        row.frac = r.frac;
    }
    row.output_dir = Some(entry.dir.clone());
    row
}

/// Fit one entry and write its report into `out/<dir>`: its row, never an
/// error (a failure, even a panic, is the row's `error`).
fn process(entry: &BatchEntry, kind: ModelKind, out: &Path, fitter: &Fitter<'_>) -> BatchRow {
    let mut row = empty_row(entry, kind);
    if let Some(e) = &entry.error {
        row.error = Some(e.clone());
        return row;
    }
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<FitResult> {
        let fit = fitter(entry)?;
        fit.write_report(&out.join(&entry.dir))?;
        Ok(fit)
    }));
    match result {
        Ok(Ok(fit)) => fitted_row(row, entry, &fit),
        Ok(Err(e)) => {
            row.error = Some(e.to_string());
            row
        }
        Err(p) => {
            row.error = Some(format!("internal error: {}", panic_message(p)));
            row
        }
    }
}

/// What fits one entry of a batch ([`fit_file`] with the batch's settings,
/// or a test's own).
pub type Fitter<'a> = dyn Fn(&BatchEntry) -> Result<FitResult> + Sync + 'a;

/// Fit every entry (in parallel with rayon) with `fitter`, write each
/// report, then `summary.csv`, `summary.json`, `trend.svg` and `index.html`
/// into `out`. Returns the summary; failures are rows, not an `Err` (the
/// caller decides the exit status). `progress` is called after each file.
pub fn run_batch(
    entries: &[BatchEntry],
    kind: ModelKind,
    tyre_path: Option<String>,
    out: &Path,
    fitter: &Fitter<'_>,
    progress: &Progress<'_>,
) -> Result<BatchSummary> {
    check_out_dir(out)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    // Twice as many workers as cores: each file ends with four fsync'ed
    // writes (≈ 2 ms each, I/O wait), which the extra workers overlap with
    // other files' fitting.
    let cores = std::thread::available_parallelism().map_or(2, |n| n.get());
    let done = std::sync::atomic::AtomicUsize::new(0);
    let work = || -> Vec<BatchRow> {
        entries
            .par_iter()
            .map(|e| {
                let r = process(e, kind, out, fitter);
                let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(n, entries.len());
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
    let summary = summarize(kind, tyre_path, rows);
    write_summary(out, &summary)?;
    Ok(summary)
}

/// The summary of a batch's rows: the trends of the rows with status `ok`
/// and the count of the others (for rows fitted elsewhere, e.g. one task
/// per file on a cluster; see [`empty_row`] and [`fitted_row`]).
pub fn summarize(kind: ModelKind, tyre: Option<String>, rows: Vec<BatchRow>) -> BatchSummary {
    let trends = trends(&rows);
    let failed = rows.iter().filter(|r| r.status != BatchStatus::Ok).count();
    BatchSummary {
        schema: SUMMARY_SCHEMA.into(),
        tool: ToolInfo::default(),
        model: kind,
        tyre,
        rows,
        trends,
        failed,
    }
}

/// Write `summary.csv`, `summary.json`, `trend.svg` and `index.html` of a
/// summary into `out` (which must exist), each atomically.
pub fn write_summary(out: &Path, summary: &BatchSummary) -> Result<()> {
    write_atomic(&out.join("summary.csv"), summary_csv(summary)?.as_bytes())?;
    let json = serde_json::to_string_pretty(summary).expect("summary serialises");
    write_atomic(&out.join("summary.json"), json.as_bytes())?;
    write_atomic(&out.join("trend.svg"), trend_svg(summary).as_bytes())?;
    write_atomic(&out.join("index.html"), index_html(summary).as_bytes())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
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
