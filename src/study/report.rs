//! A study's outputs: `index.html` with its plots inline, the same plots as
//! SVG files — `mobility.svg` (the FE mobility at every pressure, paper
//! Fig. 10), `stiffness.svg` (the ring's kr, kθ against pressure with their
//! least-squares lines, Fig. 11), `plate.svg` (T0x, T0y, Bx, By, s against
//! pressure), `comparison.svg` (FE, ring and plate at the reference
//! pressure, Fig. 8) — and `summary.csv`, `summary.json`. Every text that
//! comes from an input file (the tyre's name and path, errors, notes) is
//! HTML-escaped; every file is written atomically.

use std::fmt::Write as _;
use std::path::Path;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::{PointStatus, StudyResult};
use crate::batch::{with_unit, BatchStatus, Trend};
use crate::error::{Error, Result};
use crate::frf::level_db;
use crate::io::write_atomic;
use crate::params::parameter_unit;
use crate::report::escape::html_escape as esc;
use crate::report::html::fmt_num;
use crate::report::svg::{model_colour, Plot, Series, MEASURED_COLOUR};

/// The paper's identified values at 2 bar (Table 2: the ring's kr, kθ from
/// the first two resonances, Eq. 10; Table 3: the plate by Appendix A; its
/// "pBxy" is √(Bx By)), for one tread.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperValues {
    /// The pressure of the tables, bar.
    pub pressure_bar: f64,
    /// Ring radial foundation stiffness, N/m².
    pub kr_n_m2: f64,
    /// Ring tangential foundation stiffness, N/m².
    pub ktheta_n_m2: f64,
    /// Plate circumferential tension, N/m.
    pub t0x_n_m: f64,
    /// Plate lateral tension, N/m.
    pub t0y_n_m: f64,
    /// Plate circumferential bending stiffness, N m.
    pub bx_n_m: f64,
    /// Plate lateral bending stiffness, N m.
    pub by_n_m: f64,
    /// Plate twisting stiffness √(Bx By), N m.
    pub bxy_n_m: f64,
    /// Winkler foundation stiffness, N/m³.
    pub s_n_m3: f64,
    /// Bending loss factor.
    pub eta_b: f64,
    /// Tension loss factor.
    pub eta_t: f64,
    /// Foundation loss factor.
    pub eta_s: f64,
}

impl PaperValues {
    /// `(key, value)` of every value, ring first.
    pub fn entries(&self) -> [(&'static str, &'static str, f64); 11] {
        [
            ("ring", "kr_n_m2", self.kr_n_m2),
            ("ring", "ktheta_n_m2", self.ktheta_n_m2),
            ("plate", "t0x_n_m", self.t0x_n_m),
            ("plate", "t0y_n_m", self.t0y_n_m),
            ("plate", "bx_n_m", self.bx_n_m),
            ("plate", "by_n_m", self.by_n_m),
            ("plate", "bxy_n_m", self.bxy_n_m),
            ("plate", "s_n_m3", self.s_n_m3),
            ("plate", "eta_b", self.eta_b),
            ("plate", "eta_t", self.eta_t),
            ("plate", "eta_s", self.eta_s),
        ]
    }
}

/// Paper Tables 2 and 3, homogeneous smooth tyre, 2 bar.
pub const PAPER_SMOOTH: PaperValues = PaperValues {
    pressure_bar: 2.0,
    kr_n_m2: 1.244e6,
    ktheta_n_m2: 9.455e5,
    t0x_n_m: 5.0e4,
    t0y_n_m: 8.5e4,
    bx_n_m: 10.1,
    by_n_m: 5.1,
    bxy_n_m: 7.1,
    s_n_m3: 3.0e4,
    eta_b: 0.3,
    eta_t: 0.09,
    eta_s: 0.01,
};

/// Paper Tables 2 and 3, homogeneous grooved tyre, 2 bar.
pub const PAPER_GROOVED: PaperValues = PaperValues {
    pressure_bar: 2.0,
    kr_n_m2: 1.273e6,
    ktheta_n_m2: 9.643e5,
    t0x_n_m: 4.8e4,
    t0y_n_m: 8.3e4,
    bx_n_m: 2.3,
    by_n_m: 1.2,
    bxy_n_m: 1.6,
    s_n_m3: 3.0e4,
    eta_b: 0.3,
    eta_t: 0.09,
    eta_s: 0.01,
};

/// Colour of the i-th of n pressures (blue at the lowest, red at the highest).
fn pressure_colour(i: usize, n: usize) -> String {
    const RAMP: [&str; 8] = [
        "#1f3b99", "#2c6fbb", "#2ca3a3", "#3a9f3a", "#9fae1f", "#e0a11b", "#e0611b", "#b5121b",
    ];
    let t = if n > 1 {
        i as f64 / (n - 1) as f64
    } else {
        1.0
    };
    RAMP[((t * 7.0).round() as usize).min(7)].to_string()
}

/// Fig. 10: the FE mobility level at every computed pressure.
pub fn mobility_plot(r: &StudyResult, frequency_hz: &[f64]) -> Plot {
    let mut p = Plot::new(
        "mobility",
        &format!(
            "FE driving-point mobility at every pressure ({} tread, {} model) — paper Fig. 10",
            r.tread, r.method
        ),
        "Frequency (Hz)",
        "Level (dB re 1 m/(N s))",
        true,
    );
    let n = r.points.len();
    for (i, pt) in r.points.iter().enumerate() {
        let Some(y) = &pt.mobility else { continue };
        p.series.push(Series {
            name: format!("{} bar", fmt_num(pt.pressure_bar)),
            x: frequency_hz.to_vec(),
            y: y.iter().map(|v| level_db(*v)).collect(),
            colour: pressure_colour(i, n),
            dashed: false,
            dots: false,
            width: 0.0,
        });
    }
    p
}

/// `mobility.svg` ([`mobility_plot`]).
pub fn mobility_svg(r: &StudyResult, frequency_hz: &[f64]) -> String {
    mobility_plot(r, frequency_hz).to_svg(true)
}

/// What [`trend_series`] draws: a parameter of a model, fitted or
/// estimated, with its legend text and style.
struct Line<'a> {
    model: &'a str,
    key: &'a str,
    estimate: bool,
    name: &'a str,
    colour: &'a str,
    dashed: bool,
}

/// A parameter's values against pressure as a line, with its least-squares line.
fn trend_series(p: &mut Plot, r: &StudyResult, l: Line<'_>) {
    let Line {
        model,
        key,
        estimate,
        name,
        colour,
        dashed,
    } = l;
    let v = r.values(model, key, estimate);
    if v.is_empty() {
        return;
    }
    let (x, y): (Vec<f64>, Vec<f64>) = v.into_iter().unzip();
    p.series.push(Series {
        name: name.into(),
        x,
        y,
        colour: colour.into(),
        dashed,
        dots: false,
        width: 1.6,
    });
    if let Some(t) = trend(r, model, key, estimate) {
        if t.slope_per_bar.is_finite() {
            p.lines.push((t.intercept, t.slope_per_bar, colour.into()));
        }
    }
}

/// The trend of `key` of `model` (fitted or estimate), if it has one.
fn trend<'a>(r: &'a StudyResult, model: &str, key: &str, estimate: bool) -> Option<&'a Trend> {
    let m = r.model(model)?;
    let s = if estimate { &m.estimate } else { &m.fitted };
    s.trends.iter().find(|t| t.parameter == key)
}

/// Fig. 11: the ring's kr (solid) and kθ (dashed) against pressure, fitted
/// to the whole curve and from the paper's two-resonance closed form, with
/// their least-squares lines; the paper's 2-bar values as dots.
pub fn stiffness_plot(r: &StudyResult) -> Plot {
    let mut p = Plot::new(
        "stiffness",
        "Ring foundation stiffnesses against pressure — paper Fig. 11 (kr solid, kθ dashed; thin dashed: least-squares lines)",
        "Pressure (bar)",
        "Stiffness (N/m²)",
        false,
    );
    p.size = (900.0, 460.0);
    let fit = "#d62728";
    let est = "#ff7f0e";
    for (key, name, dashed) in [("kr_n_m2", "kr", false), ("ktheta_n_m2", "kθ", true)] {
        for (estimate, from, colour) in [
            (false, "whole-curve fit", fit),
            (true, "two-resonance estimate", est),
        ] {
            trend_series(
                &mut p,
                r,
                Line {
                    model: "ring",
                    key,
                    estimate,
                    name: &format!("{name}, {from}"),
                    colour,
                    dashed,
                },
            );
        }
    }
    p.series.push(Series {
        name: format!("paper Table 2 ({} bar)", fmt_num(r.paper.pressure_bar)),
        x: vec![r.paper.pressure_bar; 2],
        y: vec![r.paper.kr_n_m2, r.paper.ktheta_n_m2],
        colour: "#000000".into(),
        dashed: false,
        dots: true,
        width: 0.0,
    });
    p
}

/// `stiffness.svg` ([`stiffness_plot`]).
pub fn stiffness_svg(r: &StudyResult) -> String {
    stiffness_plot(r).to_svg(true)
}

/// One plate panel: title, y label, and (key, legend name, paper value) per curve.
type Panel<'a> = (&'a str, &'a str, &'a [(&'a str, &'a str, f64)]);

/// The plate's panels: tensions, bending stiffnesses, foundation against
/// pressure (fitted values, lines; procedure estimates dashed), the
/// paper's 2-bar values as dots. A panel only for parameters some fit
/// identified.
pub fn plate_plots(r: &StudyResult) -> Vec<Plot> {
    let panels: [Panel<'_>; 3] = [
        (
            "Plate tensions against pressure",
            "Tension (N/m)",
            &[
                ("t0x_n_m", "T0x", r.paper.t0x_n_m),
                ("t0y_n_m", "T0y", r.paper.t0y_n_m),
            ],
        ),
        (
            "Plate bending stiffnesses against pressure",
            "Bending stiffness (N m)",
            &[
                ("bx_n_m", "Bx", r.paper.bx_n_m),
                ("by_n_m", "By", r.paper.by_n_m),
            ],
        ),
        (
            "Plate foundation stiffness against pressure",
            "s (N/m³)",
            &[("s_n_m3", "s", r.paper.s_n_m3)],
        ),
    ];
    let colours = ["#1f77b4", "#9467bd"];
    let Some(plate) = r.model("plate") else {
        return Vec::new();
    };
    let identified = |k: &str| plate.fitted.trends.iter().any(|t| t.parameter == k);
    let mut out = Vec::new();
    for (i, (title, y_label, keys)) in panels.iter().enumerate() {
        if !keys.iter().any(|(k, _, _)| identified(k)) {
            continue;
        }
        let mut p = Plot::new(
            &format!("plate{i}"),
            &format!("{title} (solid: whole-curve fit; dashed: Appendix A estimate; dots: paper Table 3)"),
            "Pressure (bar)",
            y_label,
            false,
        );
        p.size = (900.0, 340.0);
        let mut paper = (Vec::new(), Vec::new());
        for ((k, name, paper_value), colour) in keys.iter().zip(colours) {
            if !identified(k) {
                continue;
            }
            for (estimate, from) in [(false, "fit"), (true, "estimate")] {
                trend_series(
                    &mut p,
                    r,
                    Line {
                        model: "plate",
                        key: k,
                        estimate,
                        name: &format!("{name}, {from}"),
                        colour,
                        dashed: estimate,
                    },
                );
            }
            paper.0.push(r.paper.pressure_bar);
            paper.1.push(*paper_value);
        }
        p.series.push(Series {
            name: "paper Table 3".into(),
            x: paper.0,
            y: paper.1,
            colour: "#000000".into(),
            dashed: false,
            dots: true,
            width: 0.0,
        });
        out.push(p);
    }
    out
}

/// Several plots stacked in one standalone SVG document.
fn stacked_svg(plots: &[Plot], empty: &str) -> String {
    let w = plots.iter().map(|p| p.size.0).fold(700.0, f64::max);
    let h: f64 = plots.iter().map(|p| p.size.1).sum::<f64>().max(40.0);
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\">"
    );
    if plots.is_empty() {
        let _ = writeln!(out, "<text x=\"10\" y=\"24\">{}</text>", esc(empty));
    }
    let mut y = 0.0;
    for p in plots {
        out.push_str(
            &p.to_svg(false)
                .replacen("<svg ", &format!("<svg y=\"{y}\" "), 1),
        );
        y += p.size.1;
    }
    out.push_str("</svg>\n");
    out
}

/// `plate.svg`: the panels of [`plate_plots`] stacked.
pub fn plate_svg(r: &StudyResult) -> String {
    stacked_svg(
        &plate_plots(r),
        "no plate parameter was identified at any pressure",
    )
}

/// Fig. 8: at the reference pressure, the FE mobility and every fitted
/// model's, evaluated on the FE lines.
pub fn comparison_plot(r: &StudyResult, frequency_hz: &[f64]) -> Option<Plot> {
    let pt = r.reference()?;
    let y = pt.mobility.as_ref()?;
    let mut p = Plot::new(
        "comparison",
        &format!(
            "Models fitted to the FE mobility at {} bar — paper Fig. 8",
            fmt_num(pt.pressure_bar)
        ),
        "Frequency (Hz)",
        "Level (dB re 1 m/(N s))",
        true,
    );
    p.series.push(Series {
        name: format!("periodic/harmonic FE ({})", r.method),
        x: frequency_hz.to_vec(),
        y: y.iter().map(|v| level_db(*v)).collect(),
        colour: MEASURED_COLOUR.into(),
        dashed: false,
        dots: false,
        width: 1.8,
    });
    if let Some(fit) = &pt.fit {
        for f in &fit.fits {
            let ym: Vec<Complex64> = f.model.mobility(frequency_hz);
            let name = f.outcome.model.name();
            p.series.push(Series {
                name: name.to_string(),
                x: frequency_hz.to_vec(),
                y: ym.iter().map(|v| level_db(*v)).collect(),
                colour: model_colour(name).into(),
                dashed: false,
                dots: false,
                width: 0.0,
            });
        }
    }
    Some(p)
}

/// `comparison.svg` ([`comparison_plot`]; a note when there is no reference).
pub fn comparison_svg(r: &StudyResult, frequency_hz: &[f64]) -> String {
    match comparison_plot(r, frequency_hz) {
        Some(p) => p.to_svg(true),
        None => stacked_svg(&[], "no FE mobility at the reference pressure"),
    }
}

/// The parameter keys shown for `model` in `summary.csv`: the fitted ones
/// (the union of the rows' free sets, first-seen order).
fn fitted_keys(r: &StudyResult, model: &str) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    if let Some(m) = r.model(model) {
        for row in &m.fitted.rows {
            for k in &row.free {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
    }
    keys
}

/// `summary.csv`: one row per pressure — `pressure_bar,status,output_dir,fe_file,
/// max_static_displacement_m,prestress_seconds,fe_seconds,fit_seconds`, then per model
/// `<model>_status,<model>_rms_db,<model>_frac` and per fitted parameter
/// `<model>_<key>`, `<model>_<key>_std_error`, `<model>_<key>_estimate` (the
/// procedure estimate), then `error`. Empty cells for missing values.
pub fn summary_csv(r: &StudyResult) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = [
        "pressure_bar",
        "status",
        "output_dir",
        "fe_file",
        "max_static_displacement_m",
        "prestress_seconds",
        "fe_seconds",
        "fit_seconds",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let keys: Vec<(String, Vec<String>)> = r
        .models
        .iter()
        .map(|m| (m.model.name().to_string(), fitted_keys(r, m.model.name())))
        .collect();
    for (m, ks) in &keys {
        header.push(format!("{m}_status"));
        header.push(format!("{m}_rms_db"));
        header.push(format!("{m}_frac"));
        for k in ks {
            header.push(format!("{m}_{k}"));
            header.push(format!("{m}_{k}_std_error"));
            header.push(format!("{m}_{k}_estimate"));
        }
    }
    header.push("error".into());
    let csv_err = |e: csv::Error| Error::Data(format!("summary.csv: {e}"));
    w.write_record(&header).map_err(csv_err)?;
    let num = |v: Option<f64>| {
        v.filter(|x| x.is_finite())
            .map(|x| x.to_string())
            .unwrap_or_default()
    };
    for (i, p) in r.points.iter().enumerate() {
        let mut rec = vec![
            num(Some(p.pressure_bar)),
            p.status.as_str().to_string(),
            p.output_dir.clone(),
            p.fe_file.clone().unwrap_or_default(),
            num(p.max_static_displacement_m),
            format!("{:.3}", p.prestress_seconds),
            format!("{:.3}", p.fe_seconds),
            format!("{:.3}", p.fit_seconds),
        ];
        for ((_, ks), m) in keys.iter().zip(&r.models) {
            let row = &m.fitted.rows[i];
            let est = &m.estimate.rows[i];
            rec.push(row.status.as_str().to_string());
            rec.push(num(Some(row.rms_db)));
            rec.push(num(Some(row.frac)));
            for k in ks {
                rec.push(num(row.parameters.get(k).copied()));
                rec.push(num(row.std_error.get(k).copied()));
                rec.push(num(est.parameters.get(k).copied()));
            }
        }
        rec.push(p.error.clone().unwrap_or_default());
        w.write_record(&rec).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| Error::Data(format!("summary.csv: {e}")))?;
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// A trend table (parameter, points, slope per bar, value at 0 bar, R²).
fn trend_table(h: &mut String, rows: &[(&str, &Trend)]) {
    h.push_str("<table>\n<tr><th class=\"l\">parameter</th><th class=\"l\">from</th><th>pressures</th><th>slope per bar</th><th>value at 0 bar</th><th>R²</th></tr>\n");
    for (from, t) in rows {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&t.parameter),
            esc(from),
            t.points,
            esc(&with_unit(fmt_num(t.slope_per_bar), &t.parameter)),
            esc(&with_unit(fmt_num(t.intercept), &t.parameter)),
            fmt_num(t.r_squared)
        );
    }
    h.push_str("</table>\n");
}

/// The trends of `model`'s fitted values and estimates, for [`trend_table`].
fn model_trends<'a>(r: &'a StudyResult, model: &str) -> Vec<(&'static str, &'a Trend)> {
    let Some(m) = r.model(model) else {
        return Vec::new();
    };
    let mut out: Vec<(&'static str, &Trend)> = Vec::new();
    for t in &m.fitted.trends {
        out.push(("whole-curve fit", t));
        if let Some(e) = m
            .estimate
            .trends
            .iter()
            .find(|e| e.parameter == t.parameter)
        {
            out.push((
                if model == "plate" {
                    "Appendix A estimate"
                } else {
                    "two-resonance estimate"
                },
                e,
            ));
        }
    }
    out
}

fn head(h: &mut String, title: &str) {
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>\n\
         body{{font-family:sans-serif;margin:1.5em;max-width:1100px;color:#111}}table{{border-collapse:collapse;margin:0.5em 0 1em}}\n\
         td,th{{border:1px solid #bbb;padding:2px 6px;text-align:right}}th{{background:#eee}}td.l,th.l{{text-align:left}}\n\
         tr.failed td{{background:#fdd}}h2{{margin-top:1.4em;border-bottom:1px solid #ccc}}.small{{font-size:0.85em;color:#444}}.best{{font-weight:bold}}\n\
         </style>\n</head>\n<body>\n<h1>{t}</h1>\n",
        t = esc(title)
    );
}

fn setup_section(h: &mut String, r: &StudyResult) {
    h.push_str("<h2>Set-up</h2>\n<table>\n");
    let mut row = |k: &str, v: String| {
        let _ = writeln!(
            h,
            "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>",
            esc(k),
            esc(&v)
        );
    };
    row("tyre description", r.tyre.clone());
    if let Some(n) = &r.tyre_name {
        row("tyre", n.clone());
    }
    row("tread", r.tread.clone());
    row(
        "FE method",
        match r.sectors {
            Some(n) => format!("{} ({n} sectors)", r.method),
            None => format!("{} (exact e^{{inθ}}, the N → ∞ limit)", r.method),
        },
    );
    row("cross-section", format!("{} elements", r.elements));
    row("pre-stress", r.prestress.clone());
    row(
        "ring's own pressure term",
        if r.model_pressure {
            "on: the ring and beam at each pressure (pressure_pa = p, the paper's models)"
        } else {
            "off: the ring and beam fitted with pressure_pa = 0 (kr, kθ carry all of the pressure stiffening)"
        }
        .to_string(),
    );
    row(
        "frequencies",
        format!(
            "{} lines, {}–{} Hz",
            r.frequency_hz.2,
            fmt_num(r.frequency_hz.0),
            fmt_num(r.frequency_hz.1)
        ),
    );
    row(
        "pressures",
        r.points
            .iter()
            .map(|p| fmt_num(p.pressure_bar))
            .collect::<Vec<_>>()
            .join(", ")
            + " bar",
    );
    row(
        "reference pressure",
        r.reference_bar
            .map(|p| format!("{} bar", fmt_num(p)))
            .unwrap_or_else(|| "none".into()),
    );
    row(
        "models",
        r.models
            .iter()
            .map(|m| m.model.name())
            .collect::<Vec<_>>()
            .join(", "),
    );
    h.push_str("</table>\n");
}

fn pressures_section(h: &mut String, r: &StudyResult) {
    h.push_str("<h2>Pressures</h2>\n<table>\n<tr><th>pressure (bar)</th><th class=\"l\">status</th><th class=\"l\">FE mobility</th><th class=\"l\">fits</th><th>largest static displacement (mm)</th><th>FE (s)</th><th>fits (s)</th>");
    for m in &r.models {
        let _ = write!(h, "<th>{} RMS dB</th>", esc(m.model.name()));
    }
    h.push_str("<th class=\"l\">pre-stress / error</th></tr>\n");
    for (i, p) in r.points.iter().enumerate() {
        let cls = if p.status == PointStatus::Ok {
            ""
        } else {
            " class=\"failed\""
        };
        let fe = p
            .fe_file
            .as_ref()
            .map(|f| format!("<a href=\"{}\">{}</a>", esc(f), esc(f)))
            .unwrap_or_else(|| "–".into());
        let d = esc(&p.output_dir);
        let report = match (&p.fit, &p.report_file) {
            (Some(_), Some(f)) => format!(
                "<a href=\"{}\">report</a>, <a href=\"{d}/fit.json\">fit.json</a>",
                esc(f)
            ),
            (Some(_), None) => format!("<a href=\"{d}/fit.json\">fit.json</a>"),
            (None, _) => "–".into(),
        };
        let _ = write!(
            h,
            "<tr{cls}><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{fe}</td><td class=\"l\">{report}</td><td>{}</td><td>{:.1}</td><td>{:.1}</td>",
            fmt_num(p.pressure_bar),
            esc(p.status.as_str()),
            p.max_static_displacement_m
                .map(|d| fmt_num(1e3 * d))
                .unwrap_or_else(|| "–".into()),
            p.fe_seconds,
            p.fit_seconds
        );
        for m in &r.models {
            let row = &m.fitted.rows[i];
            let _ = write!(h, "<td>{}</td>", fmt_num(row.rms_db));
        }
        let text = match (&p.error, &p.prestress) {
            (Some(e), _) => e.clone(),
            (None, Some(s)) => s.clone(),
            (None, None) => String::new(),
        };
        let _ = writeln!(h, "<td class=\"l small\">{}</td></tr>", esc(&text));
    }
    h.push_str("</table>\n<p class=\"small\">Fits whose reports are only <code>fit.json</code> were written without their HTML report; the reference pressure always has its full report.</p>\n");
}

/// The band table at the reference pressure (the fit report's comparison).
fn band_section(h: &mut String, r: &StudyResult) {
    if r.best_by_band.is_empty() {
        return;
    }
    let names: Vec<&str> = r.models.iter().map(|m| m.model.name()).collect();
    let runs = crate::report::compare::winner_runs(&r.best_by_band);
    let text: Vec<String> = runs
        .iter()
        .map(|(m, lo, hi)| format!("{m} {}–{} Hz", fmt_num(*lo), fmt_num(*hi)))
        .collect();
    let _ = writeln!(
        h,
        "<p>Per one-third-octave band, the smallest RMS level difference from the FE among the models valid in the band: <b>{}</b>.</p>",
        esc(&text.join(", "))
    );
    h.push_str("<table>\n<tr><th>band (Hz)</th><th>lines</th>");
    for n in &names {
        let _ = write!(h, "<th>{} RMS dB</th>", esc(n));
    }
    h.push_str("<th class=\"l\">best</th><th class=\"l\">within validity</th></tr>\n");
    for b in &r.best_by_band {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td>",
            fmt_num(b.nominal_hz),
            b.points
        );
        for n in &names {
            let v = b.rms_db.get(*n).copied().unwrap_or(f64::NAN);
            let cls = if b.best.map(|k| k.name()) == Some(*n) {
                " class=\"best\""
            } else {
                ""
            };
            let _ = write!(
                h,
                "<td{cls}>{}</td>",
                if v.is_finite() {
                    format!("{v:.2}")
                } else {
                    "–".into()
                }
            );
        }
        let valid: Vec<&str> = b.within_validity.iter().map(|k| k.name()).collect();
        let _ = writeln!(
            h,
            "<td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            b.best.map(|k| k.name()).unwrap_or("–"),
            esc(&valid.join(", "))
        );
    }
    h.push_str("</table>\n");
}

/// The reference pressure's values beside the paper's Tables 2 and 3.
fn paper_section(h: &mut String, r: &StudyResult) {
    let Some(pt) = r.reference() else {
        h.push_str("<p>No reference pressure was computed.</p>\n");
        return;
    };
    let _ = writeln!(
        h,
        "<p>tyrefit at {} bar (this study's FE) against the paper at {} bar ({} tyre). \
         <i>fit</i>: the whole-curve fit (± one standard error; the status when it is not a plain fit); \
         <i>estimate</i>: the paper's own procedure — the ring's two-resonance closed form (Eq. 10, as the paper's Table 2), \
         the plate's Appendix A steps (as Table 3).</p>",
        fmt_num(pt.pressure_bar),
        fmt_num(r.paper.pressure_bar),
        esc(&r.tread)
    );
    h.push_str("<table>\n<tr><th class=\"l\">model</th><th class=\"l\">parameter</th><th class=\"l\">unit</th><th>paper</th><th>fit</th><th class=\"l\">status</th><th>fit / paper</th><th>estimate</th><th>estimate / paper</th></tr>\n");
    for (model, key, paper) in r.paper.entries() {
        let outcome = pt
            .fit
            .as_ref()
            .and_then(|f| f.fits.iter().find(|m| m.outcome.model.name() == model))
            .map(|m| &m.outcome);
        let (value, status, se) = match outcome {
            Some(o) => (
                o.parameters.get(key).copied().unwrap_or(f64::NAN),
                o.parameter_status(key).to_string(),
                o.std_error.get(key).copied().unwrap_or(f64::NAN),
            ),
            None => (f64::NAN, "not fitted".into(), f64::NAN),
        };
        let est = pt
            .estimates
            .get(model)
            .and_then(|e| e.get(key))
            .copied()
            .unwrap_or(f64::NAN);
        let fit_text = if se.is_finite() {
            format!("{} ± {}", fmt_num(value), fmt_num(se))
        } else {
            fmt_num(value)
        };
        let ratio = |v: f64| {
            if v.is_finite() && paper != 0.0 {
                format!("{:.3}", v / paper)
            } else {
                "–".into()
            }
        };
        let _ = writeln!(
            h,
            "<tr><td class=\"l\">{model}</td><td class=\"l\">{key}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(parameter_unit(key)),
            fmt_num(paper),
            esc(&fit_text),
            esc(&status),
            ratio(value),
            fmt_num(est),
            ratio(est)
        );
    }
    h.push_str("</table>\n");
}

fn prestress_section(h: &mut String, r: &StudyResult) {
    let Some(c) = &r.prestress_comparison else {
        return;
    };
    h.push_str("<h2>Linear against nonlinear pre-stress</h2>\n");
    let _ = writeln!(
        h,
        "<p>At {} bar the mobility with the {} pre-stress (<a href=\"{f}\">{f}</a>) differs from the study's ({}) by \
         <b>{:.2} dB rms</b> over every line (largest {:.2} dB), {:.2} dB rms below 300 Hz and {:.2} dB rms from 1 kHz up \
         (L<sub>{}</sub> − L<sub>{}</sub>, dB re 1 m/(N s)).</p>\n<p class=\"small\">{} state: {}</p>",
        fmt_num(c.pressure_bar),
        esc(&c.other),
        esc(&c.method),
        c.rms_db,
        c.max_abs_db,
        c.rms_below_300_hz_db,
        c.rms_above_1_khz_db,
        esc(&c.other),
        esc(&c.method),
        esc(&c.other),
        esc(&c.other_prestress),
        f = esc(&c.other_file),
    );
}

/// `index.html`: set-up, pressures, Figs 10, 11, the plate's trends, Fig. 8
/// with the band table, the table against the paper, the pre-stress
/// comparison, notes. Plots inline (the same as the SVG files).
pub fn index_html(r: &StudyResult, frequency_hz: &[f64]) -> String {
    let mut h = String::new();
    let title = format!(
        "tyrefit pressure study — {} ({} tread, {} FE){}",
        r.tyre_name.as_deref().unwrap_or(&r.tyre),
        r.tread,
        r.method,
        if r.failed > 0 {
            format!(", {} of {} pressures failed", r.failed, r.points.len())
        } else {
            String::new()
        }
    );
    head(&mut h, &title);
    setup_section(&mut h, r);
    pressures_section(&mut h, r);
    h.push_str("<h2>Mobility against pressure (Fig. 10)</h2>\n");
    h.push_str(&mobility_plot(r, frequency_hz).to_svg(false));
    h.push_str("<h2>Ring: kr and kθ against pressure (Fig. 11)</h2>\n");
    h.push_str(&stiffness_plot(r).to_svg(false));
    trend_table(&mut h, &model_trends(r, "ring"));
    if r.model("plate").is_some() {
        h.push_str("<h2>Plate: T0x, T0y, Bx, By, s against pressure</h2>\n");
        for p in plate_plots(r) {
            h.push_str(&p.to_svg(false));
        }
        if let Some(plate) = r.model("plate") {
            let held: Vec<&str> = ["t0x_n_m", "t0y_n_m", "bx_n_m", "by_n_m", "s_n_m3"]
                .into_iter()
                .filter(|k| !plate.fitted.trends.iter().any(|t| t.parameter == *k))
                .collect();
            if !held.is_empty() {
                let _ = writeln!(
                    h,
                    "<p class=\"small\">Not identified by any plate fit (held at the tyre file's value or the model default; see each fit's notes): {}.</p>",
                    esc(&held.join(", "))
                );
            }
        }
        trend_table(&mut h, &model_trends(r, "plate"));
    }
    if let Some(p) = comparison_plot(r, frequency_hz) {
        h.push_str("<h2>Models against the FE at the reference pressure (Fig. 8)</h2>\n");
        h.push_str(&p.to_svg(false));
        band_section(&mut h, r);
    }
    h.push_str("<h2>Against the paper's Tables 2 and 3</h2>\n");
    paper_section(&mut h, r);
    prestress_section(&mut h, r);
    if !r.notes.is_empty() {
        h.push_str("<h2>Notes</h2>\n<ul>\n");
        for n in &r.notes {
            let _ = writeln!(h, "<li>{}</li>", esc(n));
        }
        h.push_str("</ul>\n");
    }
    let failed_rows: usize = r
        .models
        .iter()
        .map(|m| {
            m.fitted
                .rows
                .iter()
                .filter(|x| x.status != BatchStatus::Ok)
                .count()
        })
        .sum();
    let _ = writeln!(
        h,
        "<p class=\"small\">{} failed or unconverged fit(s). Written by {} {}; summary.csv and summary.json hold the values, mobility.svg, stiffness.svg, plate.svg and comparison.svg the plots.</p>\n</body>\n</html>",
        failed_rows,
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION")
    );
    h
}

/// Write `summary.json`, `summary.csv`, the SVG files and `index.html`
/// into `out` (which must exist), each atomically.
pub fn write_outputs(out: &Path, r: &StudyResult, frequency_hz: &[f64]) -> Result<()> {
    write_atomic(&out.join("summary.json"), r.to_json().as_bytes())?;
    write_atomic(&out.join("summary.csv"), summary_csv(r)?.as_bytes())?;
    write_atomic(
        &out.join("mobility.svg"),
        mobility_svg(r, frequency_hz).as_bytes(),
    )?;
    write_atomic(&out.join("stiffness.svg"), stiffness_svg(r).as_bytes())?;
    write_atomic(&out.join("plate.svg"), plate_svg(r).as_bytes())?;
    write_atomic(
        &out.join("comparison.svg"),
        comparison_svg(r, frequency_hz).as_bytes(),
    )?;
    write_atomic(
        &out.join("index.html"),
        index_html(r, frequency_hz).as_bytes(),
    )?;
    Ok(())
}
