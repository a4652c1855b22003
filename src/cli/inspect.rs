//! `tyrefit inspect FILE [--json]`: what the loaders understood in a file —
//! format, datasets (index, function type, response/reference DOF, quantity,
//! unit, points, frequency range and resolution, coherence), warnings.

use std::path::PathBuf;

use serde::Serialize;

use super::Result;
use tyrefit::error::Error;
use tyrefit::frf::{Frf, Quantity};
use tyrefit::io::{self, LoadOptions};

/// Arguments of `tyrefit inspect`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// CSV or UFF58 file to inspect.
    pub file: PathBuf,
    /// Print a JSON document instead of text.
    #[arg(long)]
    pub json: bool,
    /// Quantity of the values (mobility, accelerance, receptance): needed when the file
    /// does not say; when it does, this overrides it, with a warning.
    #[arg(long)]
    pub quantity: Option<Quantity>,
    /// Unit of the values (e.g. `g/N`, `m/(N s)`): needed when the file does not say;
    /// when it does, this overrides it, with a warning.
    #[arg(long)]
    pub unit: Option<String>,
}

/// One dataset as `inspect` reports it.
#[derive(Debug, Clone, Serialize)]
pub struct DatasetInfo {
    /// 0-based index in the file (the `--dataset` value).
    pub index: usize,
    /// `frf`, or what the dataset is instead (`time response`, `power spectral density`, ...).
    pub kind: String,
    /// True when tyrefit can fit it.
    pub is_frf: bool,
    /// UFF function type code (None for CSV).
    pub function_type: Option<i64>,
    /// Response node.
    pub response_node: Option<i64>,
    /// Response direction code (1 +X, 2 +Y, 3 +Z, negative for −).
    pub response_direction: Option<i64>,
    /// Reference node.
    pub reference_node: Option<i64>,
    /// Reference direction code.
    pub reference_direction: Option<i64>,
    /// Quantity of the values (for non-FRF datasets: the motion's quantity or a placeholder).
    pub quantity: Quantity,
    /// Unit text the file gave (values are converted to `si_unit`).
    pub unit: Option<String>,
    /// SI unit the values are held in.
    pub si_unit: String,
    /// Number of abscissa points.
    pub points: usize,
    /// First abscissa value (Hz for FRFs).
    pub frequency_min_hz: f64,
    /// Last abscissa value (Hz for FRFs).
    pub frequency_max_hz: f64,
    /// Mean spacing (Hz for FRFs).
    pub resolution_hz: f64,
    /// True when the abscissa is evenly spaced (to 1e-9 of the spacing).
    pub evenly_spaced: bool,
    /// Whether coherence is present.
    pub coherence: bool,
    /// Labels the file carried (UFF id lines and axis labels, CSV preamble).
    pub labels: std::collections::BTreeMap<String, String>,
    /// What the loader assumed or fixed.
    pub warnings: Vec<String>,
}

/// The whole `inspect` document.
#[derive(Debug, Clone, Serialize)]
pub struct InspectReport {
    /// The file inspected.
    pub file: String,
    /// `csv`, `uff58`, `uff58b` (or `uff58+uff58b` when mixed).
    pub format: String,
    /// Number of FRF datasets.
    pub frf_datasets: usize,
    /// All datasets.
    pub datasets: Vec<DatasetInfo>,
}

fn info(f: &Frf, index: usize) -> DatasetInfo {
    let n = f.len();
    let res = f.resolution_hz();
    let even = n < 3
        || f.frequency_hz()
            .windows(2)
            .all(|w| ((w[1] - w[0]) - res).abs() <= 1e-9 * res.abs().max(1e-300) + 1e-9 * res);
    DatasetInfo {
        index,
        kind: f
            .metadata()
            .labels
            .get("kind")
            .cloned()
            .unwrap_or_else(|| "frf".into()),
        is_frf: io::is_frf(f),
        function_type: f
            .metadata()
            .labels
            .get("function_type")
            .and_then(|s| s.parse().ok()),
        response_node: f.metadata().response_node,
        response_direction: f.metadata().response_direction,
        reference_node: f.metadata().reference_node,
        reference_direction: f.metadata().reference_direction,
        quantity: f.quantity(),
        unit: f.metadata().original_unit.clone(),
        si_unit: f.quantity().si_unit().into(),
        points: n,
        frequency_min_hz: f.frequency_hz()[0],
        frequency_max_hz: f.frequency_hz()[n - 1],
        resolution_hz: res,
        evenly_spaced: even,
        coherence: f.coherence().is_some(),
        labels: f.metadata().labels.clone(),
        warnings: f.metadata().warnings.clone(),
    }
}

/// Build the `inspect` report of a file.
pub fn report(path: &std::path::Path, options: &LoadOptions) -> Result<InspectReport> {
    let all = io::load_all(path, options)?;
    let mut formats: Vec<String> = all.iter().map(|f| f.metadata().format.clone()).collect();
    formats.dedup();
    let datasets: Vec<DatasetInfo> = all.iter().enumerate().map(|(i, f)| info(f, i)).collect();
    Ok(InspectReport {
        file: path.display().to_string(),
        format: formats.join("+"),
        frf_datasets: datasets.iter().filter(|d| d.is_frf).count(),
        datasets,
    })
}

/// UFF direction code as text (`+X`, `-Z`, `+RX`).
pub fn direction_name(code: i64) -> String {
    let axis = match code.abs() {
        0 => return "scalar".into(),
        1 => "X",
        2 => "Y",
        3 => "Z",
        4 => "RX",
        5 => "RY",
        6 => "RZ",
        _ => return code.to_string(),
    };
    format!("{}{axis}", if code < 0 { '-' } else { '+' })
}

fn dof(node: Option<i64>, dir: Option<i64>) -> String {
    match (node, dir) {
        (Some(n), Some(d)) => format!("{n} {}", direction_name(d)),
        (Some(n), None) => n.to_string(),
        _ => "-".into(),
    }
}

/// A number with at most 10 significant digits, trailing zeros removed.
fn g(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (9 - x.abs().log10().floor() as i32).clamp(0, 20) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Render the report as text.
pub fn to_text(r: &InspectReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "file: {}", r.file);
    let _ = writeln!(
        s,
        "format: {} ({} dataset{}, {} FRF)",
        r.format,
        r.datasets.len(),
        if r.datasets.len() == 1 { "" } else { "s" },
        r.frf_datasets
    );
    for d in &r.datasets {
        let ft = d
            .function_type
            .map(|t| format!(", function type {t}"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "dataset {}: {}{ft}{}",
            d.index,
            if d.is_frf {
                "FRF".to_string()
            } else {
                format!("not an FRF ({})", d.kind)
            },
            if d.is_frf {
                ""
            } else {
                " — listed only; `fit` and `convert` refuse it"
            }
        );
        if d.response_node.is_some() || d.reference_node.is_some() {
            let _ = writeln!(
                s,
                "  response {}, reference {}",
                dof(d.response_node, d.response_direction),
                dof(d.reference_node, d.reference_direction)
            );
        }
        let unit = d
            .unit
            .as_deref()
            .filter(|u| !u.is_empty())
            .unwrap_or("none");
        if d.is_frf {
            let _ = writeln!(
                s,
                "  quantity: {} (file unit {unit}, held in {})",
                d.quantity, d.si_unit
            );
        } else {
            let _ = writeln!(
                s,
                "  ordinate: {} {unit}, values {}",
                d.labels
                    .get("ordinate_label")
                    .map(String::as_str)
                    .unwrap_or(""),
                d.labels
                    .get("ordinate_si")
                    .map(String::as_str)
                    .unwrap_or("as written")
            );
        }
        let axis = if d.is_frf {
            "Hz".to_string()
        } else {
            d.labels
                .get("abscissa_unit")
                .filter(|u| !u.trim().is_empty() && u.as_str() != "NONE")
                .cloned()
                .unwrap_or_else(|| "(abscissa units)".into())
        };
        let _ = writeln!(
            s,
            "  points: {}, {} to {} {axis}, resolution {} {axis}{}",
            d.points,
            g(d.frequency_min_hz),
            g(d.frequency_max_hz),
            g(d.resolution_hz),
            match (
                d.evenly_spaced,
                d.labels.get("abscissa_spacing").map(String::as_str)
            ) {
                (false, _) => " (uneven)",
                (true, Some("uneven")) => " (stored as uneven abscissa)",
                _ => "",
            }
        );
        let _ = writeln!(s, "  coherence: {}", if d.coherence { "yes" } else { "no" });
        for key in [
            "columns",
            "delimiter",
            "decimal",
            "header",
            "id1",
            "ordinate_type",
            "binary",
            "axis_codes",
            "unit_system",
        ] {
            if let Some(v) = d.labels.get(key) {
                if !v.trim().is_empty() && v != "NONE" {
                    let _ = writeln!(s, "  {key}: {v}");
                }
            }
        }
        if r.format == "csv" {
            for (k, v) in &d.labels {
                if !["columns", "delimiter", "decimal", "header", "kind"].contains(&k.as_str()) {
                    let _ = writeln!(s, "  preamble: {k} = {}", v.replace('\n', " / "));
                }
            }
        }
        for w in &d.warnings {
            let _ = writeln!(s, "  warning: {w}");
        }
    }
    s
}

/// Run `tyrefit inspect`.
pub fn run(args: &Args) -> Result<()> {
    let options = LoadOptions {
        quantity: args.quantity,
        unit: args.unit.clone(),
    };
    let r = report(&args.file, &options)?;
    let text = if args.json {
        let j = serde_json::to_string_pretty(&r)
            .map_err(|e| Error::Data(format!("cannot serialise the inspect report: {e}")))?;
        j + "\n"
    } else {
        to_text(&r)
    };
    print_stdout(&text)
}

pub use super::print_stdout;
