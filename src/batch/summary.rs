//! The summary of a batch: one row per file ([`BatchRow`], status
//! [`BatchStatus`]), the least-squares trend of every fitted parameter
//! against pressure ([`Trend`]), and their renderings — `summary.csv`,
//! `summary.json` (schema `tyrefit.summary/1`), `trend.svg`, `index.html`.

use std::collections::BTreeSet;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::PA_PER_BAR;
use crate::error::{Error, Result};
use crate::model::{ModelKind, Parameters};
use crate::report::escape::html_escape as esc;
use crate::report::html::fmt_num;
use crate::report::svg::{model_colour, Plot, Series};
use crate::report::ToolInfo;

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

/// Parameter keys of the summary columns: fitted ones first (first-seen
/// order), then the others alphabetically.
pub(crate) fn parameter_columns(s: &BatchSummary) -> (Vec<String>, Vec<String>) {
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

#[cfg(test)]
mod tests {
    use super::*;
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
}
