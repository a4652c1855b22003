//! Small hand-written SVG line plots (no fonts, no network): a linear or
//! logarithmic x axis, a linear y axis, polylines, shaded x bands and
//! vertical markers. Every text is escaped with [`html_escape`].
//!
//! Each curve is one `<path class="series" data-name=… data-points=N>` whose
//! `d` holds exactly `N` points (`M`/`L` commands); a non-finite y value
//! breaks the line (a new `M`). Points outside the axis ranges are clipped
//! by a `clipPath`, not dropped, so `N` is the number of finite points given.

use std::fmt::Write;

use super::escape::html_escape;

/// Colour of the measured curve.
pub const MEASURED_COLOUR: &str = "#000000";

/// Colour used for a model by its position in `ModelKind::ALL` order.
pub fn model_colour(name: &str) -> &'static str {
    match name {
        "ring" => "#d62728",
        "plate" => "#1f77b4",
        "timoshenko" => "#2ca02c",
        "sdof" => "#9467bd",
        _ => "#ff7f0e",
    }
}

/// One curve.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Abscissae (frequency in Hz, pressure in bar, ...).
    pub x: Vec<f64>,
    /// Ordinates; non-finite values break the line.
    pub y: Vec<f64>,
    /// CSS colour.
    pub colour: String,
    /// Dashed line.
    pub dashed: bool,
    /// Draw the points as dots instead of a line.
    pub dots: bool,
    /// Line width in px (0: the default 1.2).
    pub width: f64,
}

/// A shaded x range (e.g. a model's validity band).
#[derive(Debug, Clone)]
pub struct Shade {
    /// Lower x.
    pub lo: f64,
    /// Upper x.
    pub hi: f64,
    /// CSS colour (drawn with low opacity).
    pub colour: String,
    /// Tooltip / legend text.
    pub label: String,
}

/// A vertical marker line (e.g. a resonance).
#[derive(Debug, Clone)]
pub struct Marker {
    /// Position on the x axis.
    pub x: f64,
    /// Tooltip text.
    pub label: String,
    /// Short text written at the top of the line (may be empty).
    pub text: String,
    /// CSS colour.
    pub colour: String,
    /// Dashed line.
    pub dashed: bool,
}

/// A line plot.
#[derive(Debug, Clone)]
pub struct Plot {
    /// Unique id within a page (used for the clip path).
    pub id: String,
    /// Title above the plot.
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Logarithmic x axis.
    pub log_x: bool,
    /// Width and height in px.
    pub size: (f64, f64),
    /// Fixed x range (None: from the data).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (None: from the data).
    pub y_range: Option<(f64, f64)>,
    /// Curves.
    pub series: Vec<Series>,
    /// Shaded bands.
    pub shades: Vec<Shade>,
    /// Vertical markers.
    pub markers: Vec<Marker>,
    /// Straight lines `y = a + b x` drawn across the plot (trend fits): (a, b, colour).
    pub lines: Vec<(f64, f64, String)>,
}

impl Plot {
    /// An empty plot.
    pub fn new(id: &str, title: &str, x_label: &str, y_label: &str, log_x: bool) -> Self {
        Plot {
            id: id.into(),
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            log_x,
            size: (900.0, 420.0),
            x_range: None,
            y_range: None,
            series: Vec::new(),
            shades: Vec::new(),
            markers: Vec::new(),
            lines: Vec::new(),
        }
    }

    fn data_x_range(&self) -> (f64, f64) {
        if let Some(r) = self.x_range {
            return r;
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) {
                    lo = lo.min(x);
                    hi = hi.max(x);
                }
            }
        }
        if !lo.is_finite() {
            return if self.log_x { (1.0, 10.0) } else { (0.0, 1.0) };
        }
        if hi <= lo {
            if self.log_x {
                return (lo / 2.0, lo * 2.0);
            }
            return (lo - 0.5, lo + 0.5);
        }
        if self.log_x {
            (lo, hi)
        } else {
            let pad = 0.05 * (hi - lo);
            (lo - pad, hi + pad)
        }
    }

    fn data_y_range(&self, xr: (f64, f64)) -> (f64, f64) {
        if let Some(r) = self.y_range {
            return r;
        }
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if y.is_finite() && x >= xr.0 && x <= xr.1 {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
        for (a, b, _) in &self.lines {
            for x in [xr.0, xr.1] {
                let y = a + b * x;
                if y.is_finite() {
                    lo = lo.min(y);
                    hi = hi.max(y);
                }
            }
        }
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        if hi - lo <= 1e-12 * hi.abs().max(1e-300) {
            let d = if hi == 0.0 { 1.0 } else { 0.1 * hi.abs() };
            return (lo - d, hi + d);
        }
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    }

    /// The plot as SVG text. `standalone` adds the XML declaration (for a
    /// `.svg` file); inline SVG in HTML does not need it.
    pub fn to_svg(&self, standalone: bool) -> String {
        let f = self.frame();
        let mut s = String::new();
        self.svg_open(&f, &mut s, standalone);
        self.svg_shades(&f, &mut s);
        self.svg_axes(&f, &mut s);
        self.svg_contents(&f, &mut s);
        self.svg_legend(&f, &mut s);
        s.push_str("</svg>\n");
        s
    }

    /// The drawing frame: size, margins, data ranges and axis type.
    fn frame(&self) -> Frame {
        let (w, h) = self.size;
        let (ml, mr, mt, mb) = (78.0, 20.0, 34.0, 52.0);
        let xr = self.data_x_range();
        Frame {
            w,
            h,
            ml,
            mt,
            pw: w - ml - mr,
            ph: h - mt - mb,
            xr,
            yr: self.data_y_range(xr),
            log_x: self.log_x,
        }
    }

    /// The `<svg>` element, its clip path, background and title.
    fn svg_open(&self, f: &Frame, s: &mut String, standalone: bool) {
        let Frame {
            w,
            h,
            ml,
            mt,
            pw,
            ph,
            ..
        } = *f;
        let id = html_escape(&self.id);
        if standalone {
            s.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        }
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"12\" id=\"{id}\">"
        );
        let _ = writeln!(
            s,
            "<defs><clipPath id=\"{id}-clip\"><rect x=\"{ml}\" y=\"{mt}\" width=\"{pw:.2}\" height=\"{ph:.2}\"/></clipPath></defs>"
        );
        let _ = writeln!(s, "<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>");
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
            ml + pw / 2.0,
            html_escape(&self.title)
        );
    }

    /// The shaded bands (validity bands).
    fn svg_shades(&self, f: &Frame, s: &mut String) {
        let Frame { mt, ph, xr, .. } = *f;
        let tx = |x: f64| f.tx(x);
        for sh in &self.shades {
            let lo = sh.lo.max(xr.0);
            let hi = sh.hi.min(xr.1);
            if lo >= hi || lo.is_nan() || hi.is_nan() {
                continue;
            }
            let (x0, x1) = (tx(lo), tx(hi));
            let _ = writeln!(
                s,
                "<rect class=\"shade\" x=\"{x0:.2}\" y=\"{mt}\" width=\"{:.2}\" height=\"{ph:.2}\" fill=\"{}\" fill-opacity=\"0.08\"><title>{}</title></rect>",
                x1 - x0,
                html_escape(&sh.colour),
                html_escape(&sh.label)
            );
        }
    }

    /// Grid, frame, tick labels and axis labels.
    fn svg_axes(&self, f: &Frame, s: &mut String) {
        let Frame {
            h,
            ml,
            mt,
            pw,
            ph,
            xr,
            yr,
            log_x,
            ..
        } = *f;
        let tx = |x: f64| f.tx(x);
        let ty = |y: f64| f.ty(y);
        let _ = writeln!(
            s,
            "<g class=\"axes\" stroke=\"#cccccc\" stroke-width=\"0.5\">"
        );
        let xt = if log_x {
            log_ticks(xr.0, xr.1)
        } else {
            linear_ticks(xr.0, xr.1)
                .into_iter()
                .map(|v| (v, true))
                .collect()
        };
        for (v, major) in &xt {
            let x = tx(*v);
            let _ = writeln!(
                s,
                "<line x1=\"{x:.2}\" y1=\"{mt}\" x2=\"{x:.2}\" y2=\"{:.2}\"{}/>",
                mt + ph,
                if *major {
                    ""
                } else {
                    " stroke-opacity=\"0.5\""
                }
            );
        }
        let yt = linear_ticks(yr.0, yr.1);
        for v in &yt {
            let y = ty(*v);
            let _ = writeln!(
                s,
                "<line x1=\"{ml}\" y1=\"{y:.2}\" x2=\"{:.2}\" y2=\"{y:.2}\"/>",
                ml + pw
            );
        }
        let _ = writeln!(s, "</g>");
        let _ = writeln!(
            s,
            "<rect x=\"{ml}\" y=\"{mt}\" width=\"{pw:.2}\" height=\"{ph:.2}\" fill=\"none\" stroke=\"#000000\"/>"
        );
        let _ = writeln!(s, "<g class=\"ticklabels\" fill=\"#000000\">");
        let xlabels: Vec<String> = if log_x {
            xt.iter().map(|(v, _)| fmt_tick(*v)).collect()
        } else {
            fmt_linear_ticks(&xt.iter().map(|(v, _)| *v).collect::<Vec<_>>())
        };
        for ((v, major), label) in xt.iter().zip(&xlabels) {
            if *major {
                let _ = writeln!(
                    s,
                    "<text x=\"{:.2}\" y=\"{:.2}\" text-anchor=\"middle\">{}</text>",
                    tx(*v),
                    mt + ph + 16.0,
                    label
                );
            }
        }
        let ylabels = fmt_linear_ticks(&yt);
        for (v, label) in yt.iter().zip(&ylabels) {
            let _ = writeln!(
                s,
                "<text x=\"{:.2}\" y=\"{:.2}\" text-anchor=\"end\">{}</text>",
                ml - 6.0,
                ty(*v) + 4.0,
                label
            );
        }
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            ml + pw / 2.0,
            h - 12.0,
            html_escape(&self.x_label)
        );
        let _ = writeln!(
            s,
            "<text x=\"16\" y=\"{:.1}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {:.1})\">{}</text>",
            mt + ph / 2.0,
            mt + ph / 2.0,
            html_escape(&self.y_label)
        );
        let _ = writeln!(s, "</g>");
    }

    /// Markers, trend lines and series, clipped to the plot area.
    fn svg_contents(&self, f: &Frame, s: &mut String) {
        let id = html_escape(&self.id);
        let Frame {
            mt, ph, xr, log_x, ..
        } = *f;
        let tx = |x: f64| f.tx(x);
        let ty = |y: f64| f.ty(y);
        let _ = writeln!(s, "<g clip-path=\"url(#{id}-clip)\">");
        for m in &self.markers {
            if !(m.x >= xr.0 && m.x <= xr.1) {
                continue;
            }
            let x = tx(m.x);
            let _ = writeln!(
                s,
                "<line class=\"marker\" x1=\"{x:.2}\" y1=\"{mt}\" x2=\"{x:.2}\" y2=\"{:.2}\" stroke=\"{}\" stroke-width=\"0.8\"{}><title>{}</title></line>",
                mt + ph,
                html_escape(&m.colour),
                if m.dashed { " stroke-dasharray=\"4 3\"" } else { "" },
                html_escape(&m.label)
            );
            if !m.text.is_empty() {
                let _ = writeln!(
                    s,
                    "<text x=\"{:.2}\" y=\"{:.2}\" font-size=\"9\" fill=\"{}\" text-anchor=\"middle\">{}</text>",
                    x,
                    mt + ph - 4.0,
                    html_escape(&m.colour),
                    html_escape(&m.text)
                );
            }
        }
        for (a, b, c) in &self.lines {
            // A straight line in data space; on a log axis sample it.
            let n = if log_x { 64 } else { 2 };
            let mut d = String::new();
            for i in 0..n {
                let t = i as f64 / (n - 1) as f64;
                let x = if log_x {
                    (xr.0.ln() + t * (xr.1.ln() - xr.0.ln())).exp()
                } else {
                    xr.0 + t * (xr.1 - xr.0)
                };
                let _ = write!(
                    d,
                    "{}{:.2},{:.2}",
                    if i == 0 { "M" } else { " L" },
                    tx(x),
                    ty(a + b * x)
                );
            }
            let _ = writeln!(
                s,
                "<path class=\"trend\" d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1\" stroke-dasharray=\"6 3\"/>",
                html_escape(c)
            );
        }
        for se in self.series.iter().rev() {
            let colour = html_escape(&se.colour);
            let name = html_escape(&se.name);
            let mut d = String::new();
            let mut count = 0usize;
            let mut pen_down = false;
            for (&x, &y) in se.x.iter().zip(&se.y) {
                let ok = x.is_finite() && y.is_finite() && (!log_x || x > 0.0);
                if !ok {
                    pen_down = false;
                    continue;
                }
                let (px, py) = (tx(x), ty(y).clamp(-1e5, 1e5));
                if se.dots {
                    let _ = write!(d, "M{px:.2},{py:.2} l0,0 ");
                } else {
                    let _ = write!(d, "{}{px:.2},{py:.2} ", if pen_down { "L" } else { "M" });
                }
                pen_down = true;
                count += 1;
            }
            let style = if se.dots {
                format!(
                    "fill=\"none\" stroke=\"{colour}\" stroke-width=\"6\" stroke-linecap=\"round\""
                )
            } else {
                format!(
                    "fill=\"none\" stroke=\"{colour}\" stroke-width=\"{}\" stroke-linejoin=\"round\"{}",
                    if se.width > 0.0 { se.width } else { 1.2 },
                    if se.dashed {
                        " stroke-dasharray=\"5 3\""
                    } else {
                        ""
                    }
                )
            };
            let _ = writeln!(
                s,
                "<path class=\"series\" data-name=\"{name}\" data-points=\"{count}\" d=\"{}\" {style}/>",
                d.trim_end()
            );
        }
        let _ = writeln!(s, "</g>");
    }

    /// The legend, with more than one series.
    fn svg_legend(&self, f: &Frame, s: &mut String) {
        let Frame { ml, mt, pw, .. } = *f;
        let entries: Vec<(&str, &str, bool)> = self
            .series
            .iter()
            .map(|se| (se.name.as_str(), se.colour.as_str(), se.dashed))
            .collect();
        if entries.len() > 1 {
            let lw = 190.0;
            let lx = ml + pw - lw - 6.0;
            let ly = mt + 6.0;
            let _ = writeln!(
                s,
                "<g class=\"legend\"><rect x=\"{lx:.2}\" y=\"{ly:.2}\" width=\"{lw}\" height=\"{:.1}\" fill=\"#ffffff\" fill-opacity=\"0.85\" stroke=\"#999999\"/>",
                8.0 + 16.0 * entries.len() as f64
            );
            for (i, (name, colour, dashed)) in entries.iter().enumerate() {
                let y = ly + 14.0 + 16.0 * i as f64;
                let _ = writeln!(
                    s,
                    "<line x1=\"{:.2}\" y1=\"{:.2}\" x2=\"{:.2}\" y2=\"{:.2}\" stroke=\"{}\" stroke-width=\"2\"{}/><text x=\"{:.2}\" y=\"{:.2}\">{}</text>",
                    lx + 6.0,
                    y - 4.0,
                    lx + 30.0,
                    y - 4.0,
                    html_escape(colour),
                    if *dashed { " stroke-dasharray=\"5 3\"" } else { "" },
                    lx + 36.0,
                    y,
                    html_escape(name)
                );
            }
            let _ = writeln!(s, "</g>");
        }
    }
}

/// Where a plot is drawn: the SVG size, the plot area (left and top margin,
/// width, height), the data ranges and whether x is logarithmic.
#[derive(Debug, Clone, Copy)]
struct Frame {
    w: f64,
    h: f64,
    ml: f64,
    mt: f64,
    pw: f64,
    ph: f64,
    xr: (f64, f64),
    yr: (f64, f64),
    log_x: bool,
}

impl Frame {
    /// Horizontal pixel of data x.
    fn tx(&self, x: f64) -> f64 {
        let t = if self.log_x {
            (x.ln() - self.xr.0.ln()) / (self.xr.1.ln() - self.xr.0.ln())
        } else {
            (x - self.xr.0) / (self.xr.1 - self.xr.0)
        };
        self.ml + t * self.pw
    }

    /// Vertical pixel of data y.
    fn ty(&self, y: f64) -> f64 {
        self.mt + (1.0 - (y - self.yr.0) / (self.yr.1 - self.yr.0)) * self.ph
    }
}

/// Ticks of a log axis: (value, major). Majors at 1, 2, 5 × 10^k when the
/// range spans at most three decades, else at decades; minors at 1..9 × 10^k.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, bool)> {
    let mut out = Vec::new();
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return out;
    }
    let decades = (hi / lo).log10();
    let k0 = lo.log10().floor() as i32;
    let k1 = hi.log10().ceil() as i32;
    for k in k0..=k1 {
        let base = 10f64.powi(k);
        for m in 1..10 {
            let v = m as f64 * base;
            if v < lo * (1.0 - 1e-9) || v > hi * (1.0 + 1e-9) {
                continue;
            }
            let major = m == 1 || (decades <= 3.0 && (m == 2 || m == 5));
            out.push((v, major));
        }
    }
    out
}

/// "Nice" ticks (1, 2, 5 × 10^k steps) covering `[lo, hi]`, about six of them.
pub fn linear_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let raw = (hi - lo) / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Labels of evenly spaced linear ticks, with as many decimals as the step
/// needs; exponent form (shared precision) when the values reach 10⁵ or are
/// all below 10⁻³.
pub fn fmt_linear_ticks(values: &[f64]) -> Vec<String> {
    if values.len() < 2 {
        return values.iter().map(|v| fmt_tick(*v)).collect();
    }
    let step = (values[1] - values[0]).abs();
    let max = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if !(1e-3..1e5).contains(&max) {
        let digits =
            (max.log10().floor() as i32 - step.log10().floor() as i32).clamp(0, 8) as usize;
        return values
            .iter()
            .map(|v| {
                if *v == 0.0 {
                    "0".into()
                } else {
                    format!("{v:.digits$e}")
                }
            })
            .collect();
    }
    let decimals = (-step.log10().floor()).clamp(0.0, 10.0) as usize;
    values.iter().map(|v| format!("{v:.decimals$}")).collect()
}

/// Tick label: integers plainly, others with up to 3 significant decimals, very
/// large or small numbers in exponent form.
pub fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.2e}");
    }
    if (v - v.round()).abs() < 1e-9 * a.max(1.0) {
        return format!("{}", v.round() as i64);
    }
    let s = format!("{v:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks() {
        let t = log_ticks(20.0, 2000.0);
        let majors: Vec<f64> = t.iter().filter(|(_, m)| *m).map(|(v, _)| *v).collect();
        assert_eq!(
            majors,
            vec![20.0, 50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0]
        );
        assert_eq!(linear_ticks(-61.0, -24.0), vec![-60.0, -50.0, -40.0, -30.0]);
        assert_eq!(fmt_tick(1000.0), "1000");
        assert_eq!(fmt_tick(0.25), "0.25");
        assert_eq!(fmt_tick(1.4e6), "1.40e6");
        assert_eq!(
            fmt_linear_ticks(&[0.049, 0.0495, 0.05]),
            ["0.0490", "0.0495", "0.0500"]
        );
        assert_eq!(
            fmt_linear_ticks(&[8e5, 1e6, 1.2e6]),
            ["8.0e5", "1.0e6", "1.2e6"]
        );
        assert_eq!(fmt_linear_ticks(&[-60.0, -50.0]), ["-60", "-50"]);
    }

    #[test]
    fn path_counts_points_and_breaks_on_nan() {
        let mut p = Plot::new("t", "a <b>", "x", "y", true);
        p.series.push(Series {
            name: "m<script>".into(),
            x: vec![10.0, 20.0, 30.0, 40.0],
            y: vec![1.0, f64::NAN, 2.0, 3.0],
            colour: "#000".into(),
            dashed: false,
            dots: false,
            width: 0.0,
        });
        let svg = p.to_svg(true);
        assert!(svg.contains("data-points=\"3\""));
        assert!(svg.contains("d=\"M78.00,"));
        assert!(svg.matches(" M").count() + svg.matches("\"M").count() >= 2);
        assert!(!svg.contains("<script>") && !svg.contains("<b>"));
        assert_eq!(svg.matches("<svg").count(), svg.matches("</svg>").count());
    }
}
