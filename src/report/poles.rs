//! Outputs of `tyrefit poles`: the stabilisation diagram over the FRF level
//! and the LSFD reconstruction overlay (SVG, drawn with the crate's `report::svg`), the
//! mode table (text and CSV), every pole per order (CSV), the measured and
//! reconstructed curves (CSV) and the `tyrefit.poles/1` JSON document.

use std::fmt::Write;

use num_complex::Complex64;
use serde_json::{json, Value};

use super::svg::{Marker, Plot, Series};
use crate::frf::Frf;
use crate::identify::poles::{PoleEstimate, PoleSettings};

/// Identifier of the JSON document written by `tyrefit poles`.
pub const POLES_SCHEMA: &str = "tyrefit.poles/1";

/// The conventions stated in every document (the text of `docs/poles.md §7`).
pub const CONVENTIONS: [(&str, &str); 5] = [
    (
        "pole",
        "s = -zeta*omega_n + i*omega_n*sqrt(1 - zeta^2) in rad/s; frequency_hz = |s|/(2 pi), damping_ratio = -Re(s)/|s|",
    ),
    ("loss_factor", "eta = 2 zeta"),
    (
        "hysteretic",
        "omega = -i s read as omega^2 = omega_h^2 (1 + i eta_h): hysteretic_frequency_hz = sqrt(Re(-s^2))/(2 pi), hysteretic_loss_factor = Im(-s^2)/Re(-s^2)",
    ),
    (
        "modal_constant",
        "receptance form, m/(N s): an FRF of quantity q (receptance 0, mobility 1, accelerance 2) is (i omega)^q [sum_m r_m/(i omega - s_m) + conj(r_m)/(i omega - conj(s_m)) + LR/omega^2 + UR]",
    ),
    (
        "residuals",
        "lower_residual LR in m/(N s^2), upper_residual UR in m/N (receptance form, as above); every FRF is converted exactly to mobility before LSCF and LSFD, so poles, modal constants and residuals do not depend on the quantity of the file",
    ),
];

/// Colours of the stabilisation classes `o`, `f`, `d`, `v`, `s`.
const CLASS_COLOURS: [(char, &str, &str); 5] = [
    ('o', "#c8c8c8", "o: not stable"),
    ('f', "#1f77b4", "f: frequency stable"),
    ('d', "#2ca02c", "d: frequency + damping"),
    ('v', "#ff7f0e", "v: frequency + vector"),
    ('s', "#d62728", "s: stable (all)"),
];

/// `10 log10(mean_o |X_o|²)` of FRFs sharing a grid (dB re 1 SI unit of the quantity).
fn mean_level_db(frfs: &[Frf]) -> Vec<f64> {
    let n = frfs.first().map(Frf::len).unwrap_or(0);
    (0..n)
        .map(|k| {
            let p: f64 =
                frfs.iter().map(|f| f.values()[k].norm_sqr()).sum::<f64>() / frfs.len() as f64;
            10.0 * p.log10()
        })
        .collect()
}

fn mode_markers(est: &PoleEstimate) -> Vec<Marker> {
    est.modes
        .iter()
        .enumerate()
        .map(|(i, m)| Marker {
            x: m.frequency_hz,
            label: format!(
                "mode {}: {:.4} Hz, zeta {:.3e}, {} stable orders",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                m.stability_count
            ),
            text: format!("{}", i + 1),
            colour: "#d62728".into(),
            dashed: true,
        })
        .collect()
}

/// The stabilisation diagram: every pole at its natural frequency and model
/// order, coloured by class, over the FRFs' mean level (grey, scaled onto the
/// order axis), with the selected modes marked. `data` are the FRFs on the
/// band's lines.
pub fn stabilisation_svg(est: &PoleEstimate, data: &[Frf], title: &str) -> String {
    let max_order = est.orders.iter().map(|o| o.order).max().unwrap_or(2) as f64;
    let mut plot = Plot::new(
        "stabilisation",
        title,
        "frequency (Hz)",
        "model order (grey: mean FRF level in dB, scaled)",
        false,
    );
    plot.x_range = Some(est.band_hz);
    plot.y_range = Some((0.0, max_order + 2.0));
    plot.size = (900.0, 520.0);
    if let Some(first) = data.first() {
        let level = mean_level_db(data);
        let finite: Vec<f64> = level.iter().copied().filter(|v| v.is_finite()).collect();
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi > lo {
            plot.series.push(Series {
                name: format!("FRF level, {:.0}…{:.0} dB", lo, hi),
                x: first.frequency_hz().to_vec(),
                y: level
                    .iter()
                    .map(|v| max_order * (v - lo) / (hi - lo))
                    .collect(),
                colour: "#888888".into(),
                dashed: false,
                dots: false,
                width: 1.0,
            });
        }
    }
    for (class, colour, name) in CLASS_COLOURS {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for o in &est.orders {
            for p in o.poles.iter().filter(|p| p.class() == class) {
                x.push(p.frequency_hz);
                y.push(o.order as f64);
            }
        }
        if !x.is_empty() {
            plot.series.push(Series {
                name: name.into(),
                x,
                y,
                colour: colour.into(),
                dashed: false,
                dots: true,
                width: 0.0,
            });
        }
    }
    plot.markers = mode_markers(est);
    plot.to_svg(true)
}

/// The measured FRFs (solid) and their LSFD reconstructions (dashed, same
/// colour), level in dB re 1 SI unit of each FRF's quantity, over the band.
/// `labels` name the FRFs in the legend (keep them short).
pub fn reconstruction_svg(
    est: &PoleEstimate,
    data: &[Frf],
    labels: &[String],
    title: &str,
) -> String {
    const COLOURS: [&str; 8] = [
        "#000000", "#1f77b4", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    ];
    let unit = data
        .first()
        .map(|f| f.quantity().si_unit())
        .unwrap_or("m/(N s)");
    let mixed = data
        .iter()
        .any(|f| Some(f.quantity()) != data.first().map(|g| g.quantity()));
    let y_label = if mixed {
        "level (dB re 1 SI unit of each FRF)".to_string()
    } else {
        format!("level (dB re 1 {unit})")
    };
    let mut plot = Plot::new("reconstruction", title, "frequency (Hz)", &y_label, false);
    plot.x_range = Some(est.band_hz);
    for (o, (frf, rec)) in data.iter().zip(&est.reconstructed).enumerate() {
        let colour = COLOURS[o % COLOURS.len()];
        let label = labels.get(o).cloned().unwrap_or_else(|| format!("FRF {o}"));
        plot.series.push(Series {
            name: label.clone(),
            x: frf.frequency_hz().to_vec(),
            y: frf.level_db(),
            colour: colour.into(),
            dashed: false,
            dots: false,
            width: 1.0,
        });
        plot.series.push(Series {
            name: format!("{label}, LSFD"),
            x: rec.frequency_hz().to_vec(),
            y: rec.level_db(),
            colour: colour.into(),
            dashed: true,
            dots: false,
            width: 1.0,
        });
    }
    plot.markers = mode_markers(est);
    plot.to_svg(true)
}

/// `modes.csv`: one row per mode; the modal constants (receptance form,
/// m/(N s)) of FRF o in `modal_constant_<o>_re`/`_im`.
pub fn modes_csv(est: &PoleEstimate) -> String {
    let no = est.frfs.len();
    let mut s = String::from(
        "mode,frequency_hz,damping_ratio,loss_factor,damped_frequency_hz,hysteretic_frequency_hz,hysteretic_loss_factor,pole_re_rad_s,pole_im_rad_s,stability_count,first_order,order,frequency_spread_hz,damping_spread",
    );
    for o in 0..no {
        let _ = write!(s, ",modal_constant_{o}_re,modal_constant_{o}_im");
    }
    s.push('\n');
    for (i, m) in est.modes.iter().enumerate() {
        let _ = write!(
            s,
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{},{},{},{:?},{:?}",
            i + 1,
            m.frequency_hz,
            m.damping_ratio,
            m.loss_factor,
            m.damped_frequency_hz,
            m.hysteretic_frequency_hz,
            m.hysteretic_loss_factor,
            m.pole_rad_s.re,
            m.pole_rad_s.im,
            m.stability_count,
            m.first_order,
            m.order,
            m.frequency_spread_hz,
            m.damping_spread
        );
        for r in &m.modal_constants {
            let _ = write!(s, ",{:e},{:e}", r.re, r.im);
        }
        s.push('\n');
    }
    s
}

/// `poles.csv`: every pole of every order in the band, with its class
/// (`s` stable, `v`, `d`, `f`, `o`; see [`crate::identify::poles::Pole::class`]).
pub fn poles_csv(est: &PoleEstimate) -> String {
    let mut s =
        String::from("order,frequency_hz,damping_ratio,class,pole_re_rad_s,pole_im_rad_s\n");
    for o in &est.orders {
        for p in &o.poles {
            let _ = writeln!(
                s,
                "{},{:?},{:?},{},{:?},{:?}",
                o.order,
                p.frequency_hz,
                p.damping_ratio,
                p.class(),
                p.pole_rad_s.re,
                p.pole_rad_s.im
            );
        }
    }
    s
}

/// `reconstruction.csv`: `frequency_hz` then, per FRF o, `data_<o>_re`,
/// `data_<o>_im`, `lsfd_<o>_re`, `lsfd_<o>_im` in the FRF's own quantity (SI).
pub fn reconstruction_csv(est: &PoleEstimate, data: &[Frf]) -> String {
    let mut s = String::from("frequency_hz");
    for o in 0..data.len() {
        let _ = write!(s, ",data_{o}_re,data_{o}_im,lsfd_{o}_re,lsfd_{o}_im");
    }
    s.push('\n');
    let n = data.first().map(Frf::len).unwrap_or(0);
    for k in 0..n {
        let _ = write!(s, "{:?}", data[0].frequency_hz()[k]);
        for (frf, rec) in data.iter().zip(&est.reconstructed) {
            let (d, r) = (frf.values()[k], rec.values()[k]);
            let _ = write!(s, ",{:e},{:e},{:e},{:e}", d.re, d.im, r.re, r.im);
        }
        s.push('\n');
    }
    s
}

fn fmt_complex(v: Complex64) -> String {
    format!("{:.3e}{:+.3e}i", v.re, v.im)
}

/// The text summary: what was fitted, the mode table, the LSFD quality per
/// FRF and, with `all_poles`, every order's poles.
pub fn summary_text(
    est: &PoleEstimate,
    header: &str,
    labels: &[String],
    all_poles: bool,
) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{header}");
    let orders = est.orders.len();
    let _ = writeln!(
        s,
        "band {}–{} Hz ({} lines), Δt = {:.6e} s, {} orders (2…{}), modes need ≥ {} stable orders\n",
        est.band_hz.0,
        est.band_hz.1,
        est.lines,
        est.sampling_time_s,
        orders,
        est.orders.last().map(|o| o.order).unwrap_or(0),
        est.min_count
    );
    if est.modes.is_empty() {
        s.push_str("no mode: no cluster of stable poles is large enough (try a higher `max_order` or a lower `min_count` option)\n");
    } else {
        s.push_str("mode  frequency_hz  damping_ratio  loss_factor  stable  |modal constant| per FRF, m/(N s)\n");
        for (i, m) in est.modes.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:>4}  {:>12.4}  {:>13.4e}  {:>11.4e}  {:>6}  {}",
                i + 1,
                m.frequency_hz,
                m.damping_ratio,
                m.loss_factor,
                m.stability_count,
                m.modal_constants
                    .iter()
                    .map(|r| format!("{:.3e}", r.norm()))
                    .collect::<Vec<_>>()
                    .join("  ")
            );
        }
    }
    s.push_str("\nLSFD per FRF: relative error, rms level error, lower residual LR (m/(N s²)), upper residual UR (m/N)\n");
    for (o, f) in est.frfs.iter().enumerate() {
        let _ = writeln!(
            s,
            "  {}: {:.4}, {:.2} dB, LR {}, UR {}",
            labels.get(o).cloned().unwrap_or_else(|| format!("FRF {o}")),
            f.relative_error,
            f.level_error_db,
            fmt_complex(f.lower_residual),
            fmt_complex(f.upper_residual)
        );
    }
    if est.companion_fallbacks > 0 {
        let _ = writeln!(
            s,
            "\nnote: at {} order(s) the roots came from the companion matrix (the Aberth iteration did not converge)",
            est.companion_fallbacks
        );
    }
    if !est.singular_orders.is_empty() {
        let _ = writeln!(
            s,
            "\nnote: orders {:?} skipped (singular reduced normal equations)",
            est.singular_orders
        );
    }
    if all_poles {
        s.push_str("\nall poles per order (class: s stable, v frequency + vector, d frequency + damping, f frequency, o none)\n");
        for o in &est.orders {
            let _ = write!(s, "order {:>3}:", o.order);
            for p in &o.poles {
                let _ = write!(
                    s,
                    " {:.3}/{:.2e}{}",
                    p.frequency_hz,
                    p.damping_ratio,
                    p.class()
                );
            }
            s.push('\n');
        }
    }
    s
}

/// The `tyrefit.poles/1` document. `datasets` describes each FRF (index in
/// the file, quantity, nodes); `all_poles` adds every order's poles.
pub fn poles_json(
    est: &PoleEstimate,
    settings: &PoleSettings,
    file: &str,
    datasets: Vec<Value>,
    all_poles: bool,
) -> Value {
    let mut doc = json!({
        "schema": POLES_SCHEMA,
        "file": file,
        "datasets": datasets,
        "band_hz": [est.band_hz.0, est.band_hz.1],
        "lines": est.lines,
        "sampling_time_s": est.sampling_time_s,
        "max_order": settings.max_order,
        "criteria": settings.criteria,
        "min_count": est.min_count,
        "roots": settings.roots,
        "denominator": settings.denominator,
        "lower_residual": settings.lower_residual,
        "upper_residual": settings.upper_residual,
        "conventions": CONVENTIONS.iter().map(|(k, v)| (k.to_string(), Value::String(v.to_string()))).collect::<serde_json::Map<_, _>>(),
        "modes": est.modes,
        "frfs": est.frfs,
        "companion_fallbacks": est.companion_fallbacks,
        "singular_orders": est.singular_orders,
    });
    if all_poles {
        doc["orders"] = json!(est.orders);
    }
    doc
}

/// JSON Schema (draft 2020-12) of the `tyrefit.poles/1` document; complex
/// numbers are `[re, im]` pairs, a value that is not finite is `null`.
pub fn poles_schema() -> Value {
    let num = json!({"type": ["number", "null"]});
    let complex = json!({"type": "array", "items": {"type": ["number", "null"]}, "minItems": 2, "maxItems": 2});
    let uint = json!({"type": "integer", "minimum": 0});
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": POLES_SCHEMA,
        "description": "tyrefit poles: poly-reference LSCF poles, stabilisation, selected modes and LSFD modal constants (docs/poles.md §7)",
        "type": "object",
        "required": ["schema", "file", "datasets", "band_hz", "lines", "sampling_time_s", "max_order",
                     "criteria", "min_count", "roots", "denominator", "lower_residual", "upper_residual",
                     "conventions", "modes", "frfs", "companion_fallbacks", "singular_orders"],
        "additionalProperties": false,
        "properties": {
            "schema": {"const": POLES_SCHEMA},
            "file": {"type": "string"},
            "datasets": {"type": "array", "items": {
                "type": "object",
                "required": ["index", "quantity"],
                "properties": {
                    "index": uint,
                    "quantity": {"enum": ["receptance", "mobility", "accelerance"]},
                    "reference_node": {"type": ["integer", "null"]},
                    "reference_direction": {"type": ["integer", "null"]},
                    "response_node": {"type": ["integer", "null"]},
                    "response_direction": {"type": ["integer", "null"]}
                },
                "additionalProperties": false
            }},
            "band_hz": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
            "lines": uint,
            "sampling_time_s": {"type": "number", "minimum": 0},
            "max_order": uint,
            "criteria": {
                "type": "object",
                "required": ["frequency_tolerance", "damping_tolerance", "mac_threshold", "max_damping_ratio", "min_count"],
                "properties": {
                    "frequency_tolerance": {"type": "number"},
                    "damping_tolerance": {"type": "number"},
                    "mac_threshold": {"type": "number"},
                    "max_damping_ratio": {"type": "number"},
                    "min_count": {"type": ["integer", "null"], "minimum": 0}
                },
                "additionalProperties": false
            },
            "min_count": uint,
            "roots": {"enum": ["aberth", "companion"]},
            "denominator": {"enum": ["tls", "ls"]},
            "lower_residual": {"type": "boolean"},
            "upper_residual": {"type": "boolean"},
            "conventions": {"type": "object", "additionalProperties": {"type": "string"}},
            "modes": {"type": "array", "items": {"$ref": "#/$defs/mode"}},
            "frfs": {"type": "array", "items": {"$ref": "#/$defs/frf"}},
            "companion_fallbacks": uint,
            "singular_orders": {"type": "array", "items": uint},
            "orders": {"type": "array", "items": {
                "type": "object",
                "required": ["order", "poles"],
                "properties": {
                    "order": uint,
                    "poles": {"type": "array", "items": {"$ref": "#/$defs/pole"}}
                },
                "additionalProperties": false
            }}
        },
        "$defs": {
            "mode": {
                "type": "object",
                "required": ["frequency_hz", "damping_ratio", "loss_factor", "damped_frequency_hz",
                             "hysteretic_frequency_hz", "hysteretic_loss_factor", "pole_rad_s",
                             "stability_count", "order", "first_order", "frequency_spread_hz",
                             "damping_spread", "modal_constants"],
                "properties": {
                    "frequency_hz": {"type": "number", "minimum": 0},
                    "damping_ratio": {"type": "number"},
                    "loss_factor": {"type": "number"},
                    "damped_frequency_hz": num,
                    "hysteretic_frequency_hz": num,
                    "hysteretic_loss_factor": num,
                    "pole_rad_s": complex,
                    "stability_count": uint,
                    "order": uint,
                    "first_order": uint,
                    "frequency_spread_hz": num,
                    "damping_spread": num,
                    "modal_constants": {"type": "array", "items": complex}
                },
                "additionalProperties": false
            },
            "frf": {
                "type": "object",
                "required": ["quantity", "lower_residual", "upper_residual", "relative_error", "level_error_db"],
                "properties": {
                    "quantity": {"enum": ["receptance", "mobility", "accelerance"]},
                    "lower_residual": complex,
                    "upper_residual": complex,
                    "relative_error": num,
                    "level_error_db": num
                },
                "additionalProperties": false
            },
            "pole": {
                "type": "object",
                "required": ["order", "frequency_hz", "damping_ratio", "pole_rad_s", "stable_frequency",
                             "stable_damping", "stable_vector", "physical"],
                "properties": {
                    "order": uint,
                    "frequency_hz": {"type": "number"},
                    "damping_ratio": {"type": "number"},
                    "pole_rad_s": complex,
                    "stable_frequency": {"type": "boolean"},
                    "stable_damping": {"type": "boolean"},
                    "stable_vector": {"type": "boolean"},
                    "physical": {"type": "boolean"}
                },
                "additionalProperties": false
            }
        }
    })
}
