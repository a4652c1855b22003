//! The self-contained HTML report of a fit: inline SVG plots (level in dB re
//! 1 m/(N s) on a log frequency axis with measured and fitted curves, phase,
//! level residual), resonance markers with measured/model frequencies, the
//! models' validity bands shaded, parameter, resonance and band tables. No
//! script, no external resource; every string from an input file is escaped.

use std::fmt::Write;

use num_complex::Complex64;

use super::compare::{winner_runs, BandWinner};
use super::document::SourceInfo;
use super::escape::html_escape as esc;
use super::svg::{model_colour, Marker, Plot, Series, Shade, MEASURED_COLOUR};
use super::MAX_PLOT_POINTS;
use crate::frf::{level_db, Frf};
use crate::identify::residuals::{third_octave_index, third_octave_nominal};
use crate::identify::FitOutcome;
use crate::model::{MobilityModel, ModelKind};

/// Everything the page shows.
pub struct ReportPage<'a> {
    /// Input provenance.
    pub source: &'a SourceInfo,
    /// The measurement as mobility.
    pub measured: Option<&'a Frf>,
    /// Frequency grid of the curves.
    pub grid: &'a [f64],
    /// One outcome per fitted model.
    pub outcomes: &'a [FitOutcome],
    /// The fitted models.
    pub models: &'a [&'a dyn MobilityModel],
    /// Curve names (`ring`, `plate`, …).
    pub names: &'a [String],
    /// Model mobility on `grid`, per model.
    pub curves: &'a [(String, Vec<Complex64>)],
    /// Models not fitted, with reasons.
    pub skipped: &'a [(ModelKind, String)],
    /// Best model per band (several models only).
    pub best_by_band: &'a [BandWinner],
}

/// A number with 5 significant digits (exponent form outside 1e-3..1e6).
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{v:.4e}")
    } else {
        let digits = if a == 0.0 {
            4
        } else {
            (4 - a.log10().floor() as i32).clamp(0, 8) as usize
        };
        format!("{v:.digits$}")
    }
}

fn pick<T: Copy>(v: &[T], idx: &[usize]) -> Vec<T> {
    idx.iter().filter_map(|&i| v.get(i).copied()).collect()
}

/// Indices of the lines drawn when a curve has more than [`MAX_PLOT_POINTS`]
/// lines: the grid is cut into `MAX_PLOT_POINTS / 2` consecutive buckets and
/// each keeps its lowest and highest `|y|` line (plus the first and last
/// line), so that narrow peaks and anti-resonances survive the thinning.
/// All lines when there are few enough.
pub fn plot_indices(y: &[Complex64]) -> Vec<usize> {
    let n = y.len();
    if n <= MAX_PLOT_POINTS {
        return (0..n).collect();
    }
    let buckets = MAX_PLOT_POINTS / 2;
    let mut out = vec![0];
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, ((b + 1) * n / buckets).min(n));
        if lo >= hi {
            continue;
        }
        let key = |i: &usize| y[*i].norm();
        let imin = (lo..hi)
            .min_by(|a, b| key(a).total_cmp(&key(b)))
            .unwrap_or(lo);
        let imax = (lo..hi)
            .max_by(|a, b| key(a).total_cmp(&key(b)))
            .unwrap_or(lo);
        out.push(imin.min(imax));
        out.push(imin.max(imax));
    }
    out.push(n - 1);
    out.dedup();
    out
}

impl<'a> ReportPage<'a> {
    /// The lines the plots draw (extremes of the measurement, else of the
    /// first model curve, kept; see [`plot_indices`]).
    fn drawn(&self) -> Vec<usize> {
        match (self.measured, self.curves.first()) {
            (Some(m), _) => plot_indices(m.values()),
            (None, Some((_, y))) => plot_indices(y),
            (None, None) => (0..self.grid.len()).collect(),
        }
    }

    /// "(1 999 of 20 001 lines drawn: each bucket's extremes)" when thinned.
    fn thinning_note(&self, drawn: usize) -> String {
        if drawn < self.grid.len() {
            format!(
                " ({drawn} of {} lines drawn, each bucket's extremes kept; curves.csv has all)",
                self.grid.len()
            )
        } else {
            String::new()
        }
    }

    fn label(&self) -> String {
        self.source
            .path
            .as_deref()
            .map(|p| {
                std::path::Path::new(p)
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| p.to_string())
            })
            .unwrap_or_else(|| "(no file)".into())
    }

    fn shades_and_markers(&self, plot: &mut Plot) {
        for (m, name) in self.models.iter().zip(self.names) {
            let (lo, hi) = m.validity_band_hz();
            plot.shades.push(Shade {
                lo,
                hi: if hi.is_finite() { hi } else { 1e12 },
                colour: model_colour(m.kind().name()).into(),
                label: format!("{name} validity {}–{} Hz", fmt_num(lo), fmt_num(hi)),
            });
        }
        let mut seen: Vec<f64> = Vec::new();
        for (o, name) in self.outcomes.iter().zip(self.names) {
            for r in &o.resonances {
                if !seen.iter().any(|s| (s - r.measured_hz).abs() < 1e-9) {
                    seen.push(r.measured_hz);
                    plot.markers.push(Marker {
                        x: r.measured_hz,
                        label: format!("measured n={} {:.1} Hz", r.order, r.measured_hz),
                        text: String::new(),
                        colour: "#555555".into(),
                        dashed: false,
                    });
                }
                plot.markers.push(Marker {
                    x: r.model_hz,
                    label: format!(
                        "{name} n={} {} {:.1} Hz (measured {:.1})",
                        r.order, r.branch, r.model_hz, r.measured_hz
                    ),
                    colour: model_colour(o.model.name()).into(),
                    text: format!("{}", r.order),
                    dashed: true,
                });
            }
        }
    }

    /// Level `20 log10 |Y|` in dB re 1 m/(N s) against frequency (log axis).
    pub fn level_plot(&self) -> Plot {
        let idx = self.drawn();
        let mut p = Plot::new(
            "level",
            &format!(
                "Driving-point mobility level — {}{}",
                self.label(),
                self.thinning_note(idx.len())
            ),
            "Frequency (Hz)",
            "Level (dB re 1 m/(N s))",
            true,
        );
        let x = pick(self.grid, &idx);
        if let Some(m) = self.measured {
            p.series.push(Series {
                name: "measured".into(),
                x: x.clone(),
                y: pick(m.values(), &idx).into_iter().map(level_db).collect(),
                colour: MEASURED_COLOUR.into(),
                dashed: false,
                dots: false,
                width: 1.0,
            });
        }
        for (name, y) in self.curves {
            let kind = self
                .models
                .iter()
                .zip(self.names)
                .find(|(_, n)| *n == name)
                .map(|(m, _)| m.kind().name())
                .unwrap_or("");
            p.series.push(Series {
                name: name.clone(),
                x: x.clone(),
                y: pick(y, &idx).into_iter().map(level_db).collect(),
                colour: model_colour(kind).into(),
                dashed: false,
                dots: false,
                width: 1.8,
            });
        }
        self.shades_and_markers(&mut p);
        p
    }

    /// Phase of `Y` in degrees.
    pub fn phase_plot(&self) -> Plot {
        let mut p = Plot::new("phase", "Phase", "Frequency (Hz)", "Phase (degrees)", true);
        p.y_range = Some((-190.0, 190.0));
        p.size.1 = 300.0;
        let idx = self.drawn();
        let x = pick(self.grid, &idx);
        let phase = |v: &[Complex64]| -> Vec<f64> {
            pick(v, &idx)
                .into_iter()
                .map(|c| c.arg().to_degrees())
                .collect()
        };
        if let Some(m) = self.measured {
            p.series.push(Series {
                name: "measured".into(),
                x: x.clone(),
                y: phase(m.values()),
                colour: MEASURED_COLOUR.into(),
                dashed: false,
                dots: false,
                width: 1.0,
            });
        }
        for ((name, y), m) in self.curves.iter().zip(self.models) {
            p.series.push(Series {
                name: name.clone(),
                x: x.clone(),
                y: phase(y),
                colour: model_colour(m.kind().name()).into(),
                dashed: false,
                dots: false,
                width: 1.8,
            });
        }
        // The same validity bands as the level and residual plots.
        self.shades_and_markers(&mut p);
        p.markers.clear();
        p
    }

    /// `ΔL = L_model − L_measured` in dB (None without a measurement).
    pub fn residual_plot(&self) -> Option<Plot> {
        let m = self.measured?;
        let mut p = Plot::new(
            "residual",
            "Level residual L_model − L_measured",
            "Frequency (Hz)",
            "ΔL (dB)",
            true,
        );
        p.size.1 = 300.0;
        let idx = self.drawn();
        let x = pick(self.grid, &idx);
        let lm: Vec<f64> = pick(m.values(), &idx).into_iter().map(level_db).collect();
        for ((name, y), model) in self.curves.iter().zip(self.models) {
            let la: Vec<f64> = pick(y, &idx).into_iter().map(level_db).collect();
            p.series.push(Series {
                name: name.clone(),
                x: x.clone(),
                y: la.iter().zip(&lm).map(|(a, b)| a - b).collect(),
                colour: model_colour(model.kind().name()).into(),
                dashed: false,
                dots: false,
                width: 1.8,
            });
        }
        self.shades_and_markers(&mut p);
        p.markers.clear();
        Some(p)
    }

    /// The whole page.
    pub fn to_html(&self) -> String {
        let mut h = String::new();
        self.head(&mut h);
        self.source_section(&mut h);
        self.plots_section(&mut h);
        self.comparison_section(&mut h);
        self.skipped_section(&mut h);
        for (o, (name, model)) in self.outcomes.iter().zip(self.names.iter().zip(self.models)) {
            model_heading(&mut h, o, name, *model);
            parameter_table(&mut h, o);
            search_table(&mut h, o);
            resonance_table(&mut h, o);
            residual_section(&mut h, o);
            notes_list(&mut h, o);
        }
        footer(&mut h);
        h
    }

    /// The document head and the title.
    fn head(&self, h: &mut String) {
        let title = format!("tyrefit report — {}", self.label());
        let _ = write!(
            h,
            "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>\n\
             body{{font-family:sans-serif;margin:1.5em;max-width:1000px;color:#111}}\n\
             table{{border-collapse:collapse;margin:0.5em 0 1em}}td,th{{border:1px solid #bbb;padding:2px 6px;text-align:right}}\n\
             th{{background:#eee}}td.l,th.l{{text-align:left}}h2{{margin-top:1.4em;border-bottom:1px solid #ccc}}\n\
             .small{{font-size:0.85em;color:#444}}.best{{font-weight:bold}}\n</style>\n</head>\n<body>\n<h1>{}</h1>\n",
            esc(&title),
            esc(&title)
        );
    }

    /// `Source`: the file, its format, hash, dataset, lines, unit, labels and loader warnings.
    fn source_section(&self, h: &mut String) {
        h.push_str("<h2>Source</h2>\n<table>\n");
        let row = |h: &mut String, k: &str, v: &str| {
            let _ = writeln!(
                h,
                "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>",
                esc(k),
                esc(v)
            );
        };
        row(h, "file", self.source.path.as_deref().unwrap_or("–"));
        row(h, "format", self.source.format.as_deref().unwrap_or("–"));
        row(h, "sha256", self.source.sha256.as_deref().unwrap_or("–"));
        if let Some(d) = self.source.dataset {
            row(h, "dataset", &d.to_string());
        }
        if let Some(m) = self.measured {
            row(
                h,
                "lines",
                &format!(
                    "{} from {} to {} Hz",
                    m.len(),
                    fmt_num(m.frequency_hz()[0]),
                    fmt_num(m.frequency_hz()[m.len() - 1])
                ),
            );
            if let Some(u) = &m.metadata().original_unit {
                row(h, "unit in file", u);
            }
            for (k, v) in &m.metadata().labels {
                row(h, k, v);
            }
            for w in &m.metadata().warnings {
                row(h, "loader warning", w);
            }
        }
        h.push_str("</table>\n");
    }

    /// `Level`, `Phase` and `Residual` plots.
    fn plots_section(&self, h: &mut String) {
        h.push_str("<h2>Level</h2>\n");
        h.push_str(&self.level_plot().to_svg(false));
        h.push_str("<p class=\"small\">Shaded: each model's validity band. Solid grey lines: measured resonances; dashed coloured lines: the fitted model's natural frequencies of the assigned modes (hover for values).</p>\n");
        h.push_str("<h2>Phase</h2>\n");
        h.push_str(&self.phase_plot().to_svg(false));
        if let Some(p) = self.residual_plot() {
            h.push_str("<h2>Residual</h2>\n");
            h.push_str(&p.to_svg(false));
        }
    }

    /// The best model per one-third-octave band, when several were fitted.
    fn comparison_section(&self, h: &mut String) {
        if !self.best_by_band.is_empty() {
            h.push_str("<h2>Which model fits best, per one-third-octave band</h2>\n");
            let runs = winner_runs(self.best_by_band);
            let text: Vec<String> = runs
                .iter()
                .map(|(m, lo, hi)| format!("{m} {}–{} Hz", fmt_num(*lo), fmt_num(*hi)))
                .collect();
            let _ = writeln!(
                h,
                "<p>Smallest RMS level difference over the whole measurement, among the models valid in each band: <b>{}</b>.</p>",
                esc(&text.join(", "))
            );
            h.push_str("<table>\n<tr><th>band (Hz)</th><th>lines</th>");
            for n in self.names {
                let _ = write!(h, "<th>{} RMS dB</th>", esc(n));
            }
            h.push_str("<th class=\"l\">best</th><th class=\"l\">within validity</th></tr>\n");
            for b in self.best_by_band {
                let _ = write!(
                    h,
                    "<tr><td>{}</td><td>{}</td>",
                    fmt_num(b.nominal_hz),
                    b.points
                );
                for (n, m) in self.names.iter().zip(self.models) {
                    let v = b.rms_db.get(m.kind().name()).copied().unwrap_or(f64::NAN);
                    let cls = if b.best == Some(m.kind()) {
                        " class=\"best\""
                    } else {
                        ""
                    };
                    let _ = write!(h, "<td{cls} title=\"{}\">{:.2}</td>", esc(n), v);
                }
                let valid: Vec<&str> = b.within_validity.iter().map(|k| k.name()).collect();
                let outside = b
                    .best_any
                    .filter(|a| Some(*a) != b.best)
                    .map(|a| format!(" ({} smaller, outside its validity)", a.name()))
                    .unwrap_or_default();
                let _ = writeln!(
                    h,
                    "<td class=\"l\">{}{}</td><td class=\"l\">{}</td></tr>",
                    b.best.map(|k| k.name()).unwrap_or("–"),
                    outside,
                    valid.join(", ")
                );
            }
            h.push_str("</table>\n");
        }
    }

    /// The models not fitted, with the reason.
    fn skipped_section(&self, h: &mut String) {
        if !self.skipped.is_empty() {
            h.push_str("<h2>Models not fitted</h2>\n<ul>\n");
            for (m, r) in self.skipped {
                let _ = writeln!(h, "<li><b>{}</b>: {}</li>", esc(m.name()), esc(r));
            }
            h.push_str("</ul>\n");
        }
    }
}

/// A model's heading and its optimiser line.
fn model_heading(h: &mut String, o: &FitOutcome, name: &str, model: &dyn MobilityModel) {
    let _ = writeln!(h, "<h2>Model: {}</h2>", esc(name));
    let (vlo, vhi) = model.validity_band_hz();
    let _ = writeln!(
        h,
        "<p class=\"small\">Validity band {}–{} Hz. Optimiser: {} after {} iterations ({}), cost {}.{}</p>",
        fmt_num(vlo),
        fmt_num(vhi),
        if o.convergence.converged { "converged" } else { "not converged" },
        o.convergence.iterations,
        esc(&o.convergence.reason),
        fmt_num(o.convergence.cost),
        o.condition_number
            .map(|c| format!(" Condition number of the scaled Jacobian {}.", fmt_num(c)))
            .unwrap_or_default()
    );
}

/// The parameters with unit, standard error, status and the estimate before refinement.
fn parameter_table(h: &mut String, o: &FitOutcome) {
    h.push_str("<table>\n<tr><th class=\"l\">parameter</th><th>value</th><th class=\"l\">unit</th><th>std error</th><th>rel. %</th><th class=\"l\">status</th>");
    if o.estimate.is_some() {
        h.push_str("<th>estimate before refinement</th>");
    }
    h.push_str("</tr>\n");
    for (k, v) in &o.parameters {
        let se = o.std_error.get(k).copied();
        let status = o.parameter_status(k);
        let _ = write!(
            h,
            "<tr><td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td>",
            esc(k),
            fmt_num(*v),
            crate::model::parameter_unit(k),
            se.map(fmt_num).unwrap_or_else(|| "–".into()),
            se.filter(|s| s.is_finite() && *v != 0.0)
                .map(|s| format!("{:.2}", 100.0 * s / v.abs()))
                .unwrap_or_else(|| "–".into()),
            esc(status)
        );
        if let Some(e) = &o.estimate {
            let _ = write!(
                h,
                "<td>{}</td>",
                e.parameters
                    .get(k)
                    .map(|x| fmt_num(*x))
                    .unwrap_or_else(|| "–".into())
            );
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n<p class=\"small\">Status: <i>fitted</i> (identified, with its standard error); <i>from step</i>: identified by a procedure step and not refined (the plate's s and η_s from the rim anti-resonance, or with the refinement off); <i>fitted, σ &gt; 100 %</i>: its standard error exceeds the value; <i>undetermined</i>: free, but the data do not determine it (its value is wherever the optimiser left it, not an identification); <i>ambiguous</i>: another minimum of the global search fits within the ambiguity threshold and puts it more than 10 % away (the range is in the notes and below); <i>given</i> in the tyre file's model section; <i>derived</i> from other parameters; <i>held</i>: from the tyre's geometry and material or a model default (the notes name skipped steps).</p>\n");
}

/// The global search: its counts and the distinct minima, best first.
fn search_table(h: &mut String, o: &FitOutcome) {
    if let Some(sr) = o.search.as_ref().filter(|sr| !sr.minima.is_empty()) {
        let keys: Vec<&String> = sr.minima[0].parameters.keys().collect();
        let _ = writeln!(
            h,
            "<p class=\"small\">Global search: {} starts scored ({} of the model's own, {} space-filling, seed {}), {} refined, {} polished; noise floor of the data {} dB. Distinct minima, best first:</p>",
            sr.scored,
            sr.named_starts,
            sr.starts,
            sr.seed,
            sr.refined,
            sr.polished,
            sr.noise_floor_db.map(fmt_num).unwrap_or_else(|| "–".into())
        );
        h.push_str("<table>\n<tr><th>rms dB</th><th class=\"l\">from</th>");
        for k in &keys {
            let _ = write!(h, "<th>{}</th>", esc(k));
        }
        h.push_str("</tr>\n");
        for m in &sr.minima {
            let _ = write!(
                h,
                "<tr><td>{}</td><td class=\"l\">{}</td>",
                fmt_num(m.rms_db),
                esc(&m.from)
            );
            for k in &keys {
                let _ = write!(
                    h,
                    "<td>{}</td>",
                    m.parameters
                        .get(*k)
                        .map(|v| fmt_num(*v))
                        .unwrap_or_default()
                );
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }
}

/// Measured against model resonances.
fn resonance_table(h: &mut String, o: &FitOutcome) {
    if !o.resonances.is_empty() {
        h.push_str("<table>\n<tr><th>order</th><th class=\"l\">branch</th><th>measured (Hz)</th><th>model (Hz)</th><th>difference %</th><th>loss factor</th></tr>\n");
        for r in &o.resonances {
            let _ = writeln!(
                h,
                "<tr><td>{}{}</td><td class=\"l\">{}</td><td>{:.2}</td><td>{:.2}</td><td>{:+.2}</td><td>{}</td></tr>",
                r.order,
                r.lateral_order.map(|l| format!(",{l}")).unwrap_or_default(),
                esc(&r.branch),
                r.measured_hz,
                r.model_hz,
                (1e4 * (r.model_hz - r.measured_hz) / r.measured_hz).round() / 1e2 + 0.0,
                r.loss_factor.map(fmt_num).unwrap_or_else(|| "–".into())
            );
        }
        h.push_str("</table>\n");
    }
}

/// Residuals over the fit band and per one-third-octave band.
fn residual_section(h: &mut String, o: &FitOutcome) {
    if let Some(r) = &o.residuals {
        let _ = writeln!(
            h,
            "<p>Residuals over {}–{} Hz ({} lines): RMS {:.2} dB, max |ΔL| {:.2} dB, FRAC {:.4}.</p>",
            fmt_num(r.band_hz.0),
            fmt_num(r.band_hz.1),
            r.points,
            r.rms_db,
            r.max_abs_db,
            r.frac
        );
        if !r.third_octave.is_empty() {
            h.push_str("<table>\n<tr><th>band (Hz)</th><th>lo</th><th>hi</th><th>lines</th><th>RMS dB</th><th>max |ΔL| dB</th><th>mean ΔL dB</th><th>FRAC</th></tr>\n");
            let mut cut = false;
            for b in &r.third_octave {
                // Bands cut by the fit band's edges count only the lines
                // inside it: show the edges of what was counted.
                let lo = b.lo_hz.max(r.band_hz.0);
                let hi = b.hi_hz.min(r.band_hz.1);
                let mark = if lo > b.lo_hz || hi < b.hi_hz {
                    cut = true;
                    "*"
                } else {
                    ""
                };
                let _ = writeln!(
                    h,
                    "<tr><td>{}{mark}</td><td>{:.1}</td><td>{:.1}</td><td>{}</td><td>{:.2}</td><td>{:.2}</td><td>{:+.2}</td><td>{:.4}</td></tr>",
                    fmt_num(third_octave_nominal(third_octave_index(b.centre_hz))),
                    lo,
                    hi,
                    b.points,
                    b.rms_db,
                    b.max_abs_db,
                    b.mean_db,
                    b.frac
                );
            }
            h.push_str("</table>\n");
            if cut {
                h.push_str("<p class=\"small\">* band cut by the fit band's edge: lo/hi are the part inside the fit band, the only lines counted (nominal edges in fit.json).</p>\n");
            }
        }
    }
}

/// The fit's notes.
fn notes_list(h: &mut String, o: &FitOutcome) {
    if !o.notes.is_empty() {
        h.push_str("<ul class=\"small\">\n");
        for n in &o.notes {
            let _ = writeln!(h, "<li>{}</li>", esc(n));
        }
        h.push_str("</ul>\n");
    }
}

/// The writer line and the end of the document.
fn footer(h: &mut String) {
    let _ = writeln!(
        h,
        "<p class=\"small\">Written by {} {}. Levels in dB re 1 m/(N s); SI units throughout.</p>\n</body>\n</html>",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_narrow_peaks_and_dips() {
        let n = 20_001;
        let mut y: Vec<Complex64> = (0..n)
            .map(|i| Complex64::new(1.0 + i as f64 * 1e-6, 0.0))
            .collect();
        // one-line peak and dip away from any stride multiple
        y[12_345] = Complex64::new(50.0, 0.0);
        y[7_777] = Complex64::new(1e-3, 0.0);
        let idx = plot_indices(&y);
        assert!(idx.len() <= MAX_PLOT_POINTS + 2, "{}", idx.len());
        assert!(idx.windows(2).all(|w| w[0] < w[1]), "increasing");
        assert!(idx.contains(&12_345) && idx.contains(&7_777));
        assert_eq!((idx[0], *idx.last().unwrap()), (0, n - 1));
        // short curves are drawn whole
        assert_eq!(plot_indices(&y[..100]), (0..100).collect::<Vec<_>>());
    }
}
