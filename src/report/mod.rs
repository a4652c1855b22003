//! Outputs of a fit: the `tyrefit.fit/1` JSON document ([`document`],
//! [`compare::FitCollection`] for several models), `curves.csv`, the
//! self-contained `report.html` ([`html`]) and `level.svg` ([`svg`]), all
//! written by [`write_fit_report`]; JSON Schemas of every document and a
//! small validator ([`schema`]); reading parameters back ([`params`]).

pub mod compare;
pub mod document;
pub mod escape;
pub mod html;
pub mod params;
pub mod schema;
pub mod svg;
pub mod text;

use std::fmt::Write;
use std::path::Path;

pub use compare::{BandWinner, FitCollection, SkippedModel};
pub use document::{FitDocument, SourceInfo, ToolInfo};
pub use escape::html_escape;

use crate::error::{Error, Result};
use crate::frf::{level_db, Frf};
use crate::identify::{residuals, FitOutcome};
use crate::io::write_atomic;
use crate::model::{MobilityModel, ModelKind};

/// Names of the files [`write_fit_report`] writes into its directory.
pub const REPORT_FILES: [&str; 4] = ["fit.json", "curves.csv", "report.html", "level.svg"];

/// Most points drawn per curve in the SVG plots; longer curves are thinned to
/// each bucket's extremes ([`html::plot_indices`]; the CSV always holds every line).
pub const MAX_PLOT_POINTS: usize = 2000;

/// Check an output directory (of a fit report or a batch) before any
/// work: a path that exists and is not a directory, or that lies under a
/// file, is an error naming it ([`Error::InvalidOption`] `out_dir`,
/// `out_dir at/a.json: must be a directory (it is a file)`). A missing
/// directory is fine (it is created when written).
pub fn check_out_dir(dir: &Path) -> Result<()> {
    for a in dir.ancestors() {
        if a.as_os_str().is_empty() {
            break;
        }
        match std::fs::metadata(a) {
            Ok(m) if m.is_dir() => return Ok(()),
            Ok(m) => {
                let kind = if m.is_file() {
                    "a file"
                } else {
                    "a special file"
                };
                let what = if a == dir {
                    format!("it is {kind}")
                } else {
                    format!("{} is {kind}", a.display())
                };
                return Err(Error::option(
                    "out_dir",
                    dir.display(),
                    format!("must be a directory ({what})"),
                ));
            }
            Err(_) => continue,
        }
    }
    Ok(())
}

/// The frequency grid of the curves: the measured lines, or (without a
/// measurement) 400 log-spaced points over the union of the fits' residual
/// bands, else their validity bands clipped to 10 Hz – 5 kHz.
pub fn curve_grid(
    measured: Option<&Frf>,
    fits: &[(FitOutcome, Box<dyn MobilityModel>)],
) -> Vec<f64> {
    if let Some(m) = measured {
        return m.frequency_hz().to_vec();
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (o, m) in fits {
        let (a, b) = match &o.residuals {
            Some(r) => r.band_hz,
            None => m.validity_band_hz(),
        };
        lo = lo.min(a.max(10.0));
        hi = hi.max(b.min(5000.0));
    }
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        lo = 10.0;
        hi = 2000.0;
    }
    let n = 400;
    (0..n)
        .map(|i| (lo.ln() + (hi.ln() - lo.ln()) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// `curves.csv`: header
/// `frequency_hz,measured_re,measured_im,measured_level_db,<m>_re,<m>_im,<m>_level_db,…`
/// (one triple per model, named by model; the measured triple only with a
/// measurement). Re/Im in m/(N s), levels in dB re 1 m/(N s); a level of a
/// zero value is an empty field. Numbers are written in Rust's shortest
/// round-trip form, Re/Im with an exponent (`2.6926861552487963e-20`, as the
/// canonical mobility CSV).
pub fn curves_csv(
    frequency_hz: &[f64],
    measured: Option<&[num_complex::Complex64]>,
    models: &[(String, Vec<num_complex::Complex64>)],
) -> String {
    let mut s = String::with_capacity(64 * frequency_hz.len() * (1 + models.len()));
    s.push_str("frequency_hz");
    if measured.is_some() {
        s.push_str(",measured_re,measured_im,measured_level_db");
    }
    for (name, _) in models {
        let _ = write!(s, ",{name}_re,{name}_im,{name}_level_db");
    }
    s.push('\n');
    let cell = |s: &mut String, v: num_complex::Complex64| {
        let l = level_db(v);
        if l.is_finite() {
            let _ = write!(s, ",{:e},{:e},{}", v.re, v.im, l);
        } else {
            let _ = write!(s, ",{:e},{:e},", v.re, v.im);
        }
    };
    for (i, f) in frequency_hz.iter().enumerate() {
        let _ = write!(s, "{f:?}");
        if let Some(m) = measured {
            cell(&mut s, m[i]);
        }
        for (_, y) in models {
            cell(&mut s, y[i]);
        }
        s.push('\n');
    }
    s
}

/// Column names used in `curves.csv` for each fit: the model name, or
/// `name_2`, `name_3` … when the same model appears more than once.
pub fn curve_names(fits: &[(FitOutcome, Box<dyn MobilityModel>)]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for (o, _) in fits {
        let base = o.model.name().to_string();
        let count = names
            .iter()
            .filter(|n| **n == base || n.starts_with(&format!("{base}_")))
            .count();
        names.push(if count == 0 {
            base
        } else {
            format!("{base}_{}", count + 1)
        });
    }
    names
}

/// The text of `fit.json`: the single [`FitDocument`] when exactly one model
/// was fitted and none skipped, else a [`FitCollection`] with `fits`,
/// `skipped` and `best_by_band`.
pub fn fit_json_text(
    docs: Vec<FitDocument>,
    source: &SourceInfo,
    skipped: &[(ModelKind, String)],
    best_by_band: Vec<compare::BandWinner>,
) -> String {
    if docs.len() == 1 && skipped.is_empty() {
        docs[0].to_json()
    } else {
        FitCollection::new(docs, source.clone(), skipped, best_by_band).to_json()
    }
}

/// A target of the report that cannot be replaced by a file (a directory in
/// its place) fails before anything is written, so that a failed report
/// leaves no half of itself behind.
fn check_targets(dir: &Path) -> Result<()> {
    for name in REPORT_FILES {
        let p = dir.join(name);
        if p.is_dir() {
            return Err(Error::Data(format!(
                "{}: is a directory, not a file; nothing of the report was written",
                p.display()
            )));
        }
    }
    Ok(())
}

/// The outcome with its residuals: as fitted, or (a fit without residuals,
/// a measurement given) computed over the model's validity band clipped to
/// the data, from the model's curve `y` on the measured grid, with a note.
fn with_residuals(
    o: &FitOutcome,
    model: &dyn MobilityModel,
    measured: Option<&Frf>,
    y: &[num_complex::Complex64],
) -> FitOutcome {
    let mut o = o.clone();
    let Some(meas) = measured.filter(|_| o.residuals.is_none()) else {
        return o;
    };
    let (vlo, vhi) = model.validity_band_hz();
    let (f0, f1) = meas.range_hz();
    let band = (vlo.max(f0), vhi.min(f1));
    if band.0 <= band.1 {
        o.residuals = Some(residuals::compute(
            meas.frequency_hz(),
            meas.values(),
            y,
            band,
        ));
        o.notes.push(format!(
            "residuals computed by the report over the model's validity band clipped to the data, {:.6}–{:.6} Hz",
            band.0, band.1
        ));
    }
    o
}

/// Write the report of one fit (or of several models fitted to the same
/// data) into `dir` (created when missing), every file atomically:
///
/// - `fit.json`: one [`FitDocument`] when exactly one model was fitted and
///   none skipped; otherwise a [`FitCollection`] (`schema`, `source`, `tool`,
///   `fits`, `skipped`, `best_by_band`). Both carry `"schema": "tyrefit.fit/1"`;
///   see `tyrefit schema fit`.
/// - `curves.csv`: see [`curves_csv`].
/// - `report.html`: one self-contained page, see [`html::ReportPage::to_html`].
/// - `level.svg`: the level plot alone.
///
/// `measured` is the data the models were fitted to (any quantity; converted
/// to mobility), None for a fit to a list of natural frequencies. When a fit
/// has no residuals and a measurement is given, they are computed over the
/// model's validity band clipped to the data. Errors: no fit given; a
/// measurement that cannot be converted to mobility; a write failure.
pub fn write_fit_report(
    dir: &Path,
    measured: Option<&Frf>,
    fits: &[(FitOutcome, Box<dyn MobilityModel>)],
    source: &SourceInfo,
    skipped: &[(ModelKind, String)],
) -> Result<()> {
    if fits.is_empty() {
        return Err(Error::NoModelFitted {
            skipped: skipped.to_vec(),
        });
    }
    check_targets(dir)?;
    let measured = match measured {
        Some(m) => Some(m.mobility()?),
        None => None,
    };
    let grid = curve_grid(measured.as_ref(), fits);
    let names = curve_names(fits);
    let model_curves: Vec<(String, Vec<num_complex::Complex64>)> = fits
        .iter()
        .zip(&names)
        .map(|((_, m), n)| (n.clone(), m.mobility(&grid)))
        .collect();
    let outcomes: Vec<FitOutcome> = fits
        .iter()
        .zip(&model_curves)
        .map(|((o, m), (_, y))| with_residuals(o, m.as_ref(), measured.as_ref(), y))
        .collect();
    let models: Vec<&dyn MobilityModel> = fits.iter().map(|(_, m)| m.as_ref()).collect();
    let best = match &measured {
        Some(m) if fits.len() > 1 => {
            let curves: Vec<Vec<num_complex::Complex64>> =
                model_curves.iter().map(|(_, y)| y.clone()).collect();
            compare::best_by_band_curves(m, &models, &curves)
        }
        _ => Vec::new(),
    };
    let docs: Vec<FitDocument> = outcomes
        .iter()
        .map(|o| FitDocument::new(o, source.clone()))
        .collect();
    let json = fit_json_text(docs, source, skipped, best.clone());
    let csv = curves_csv(&grid, measured.as_ref().map(|m| m.values()), &model_curves);
    let page = html::ReportPage {
        source,
        measured: measured.as_ref(),
        grid: &grid,
        outcomes: &outcomes,
        models: &models,
        names: &names,
        curves: &model_curves,
        skipped,
        best_by_band: &best,
    };
    let level = page.level_plot().to_svg(true);
    let report = page.to_html();
    write_atomic(&dir.join("fit.json"), json.as_bytes())?;
    write_atomic(&dir.join("curves.csv"), csv.as_bytes())?;
    write_atomic(&dir.join("report.html"), report.as_bytes())?;
    write_atomic(&dir.join("level.svg"), level.as_bytes())?;
    Ok(())
}
