//! `tyrefit modes`: a model's natural frequencies with order, branch and radial share.

use std::path::PathBuf;

use super::Result;
use crate::cli::simulate::read_model_parameters;
use tyrefit::model::timoshenko::TimoshenkoModel;
use tyrefit::model::{build_model, Mode, ModelKind, ModelOptions};

/// Arguments of `tyrefit modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model (ring, plate, timoshenko, sdof); default: the `model` of the parameter file.
    #[arg(long)]
    pub model: Option<String>,
    /// Parameter file: a fit JSON (single or collection), a batch `summary.json`
    /// (with `--label`) or row, or `{"model": …, "parameters": {…}}`.
    #[arg(long)]
    pub params: PathBuf,
    /// Row of a batch `summary.json` (its label, output directory or file).
    #[arg(long)]
    pub label: Option<String>,
    /// Highest circumferential order (at most 10000: order 10000 of a 0.3 m ring has a
    /// 0.2 mm wavelength, far beyond any of these models' validity).
    #[arg(long, default_value_t = 10)]
    pub max_order: usize,
    /// Timoshenko solution method (`harmonic`, `fd`, `fd-direct`): the FD methods list
    /// the finite-difference beam's own modes and report the harmonics it resolves.
    #[arg(long, default_value = "harmonic")]
    pub method: String,
    /// Number of finite-difference nodes for `--method fd` / `fd-direct`.
    #[arg(long, default_value_t = 360)]
    pub nodes: usize,
    /// Plate: highest lateral order n (default 3; the plate is valid to 2.5 kHz, which
    /// lateral orders up to about 6 reach on a car tyre).
    #[arg(long)]
    pub max_lateral_order: Option<usize>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Highest `--max-order` accepted.
pub const MAX_ORDER: usize = tyrefit::model::MAX_ORDER;

/// The modes table as text.
pub fn table(modes: &[Mode]) -> String {
    let mut s =
        String::from("order  lateral  branch      frequency_hz  radial_share  loss_factor\n");
    for m in modes {
        s.push_str(&format!(
            "{:>5}  {:>7}  {:<10}  {:>12.4}  {:>12}  {:>11}\n",
            m.order,
            m.lateral_order
                .map(|l| l.to_string())
                .unwrap_or_else(|| "-".into()),
            m.branch.as_deref().unwrap_or("-"),
            m.frequency_hz,
            m.radial_share
                .map(|r| format!("{r:.4}"))
                .unwrap_or_else(|| "-".into()),
            m.loss_factor
                .map(|r| format!("{r:.4}"))
                .unwrap_or_else(|| "-".into()),
        ));
    }
    s
}

/// Run `tyrefit modes`.
pub fn run(args: &Args) -> Result<()> {
    if args.max_order > MAX_ORDER {
        return Err(super::CliError::Usage(format!(
            "--max-order {}: at most {MAX_ORDER}",
            args.max_order
        )));
    }
    let (kind, params) =
        read_model_parameters(&args.params, args.model.as_deref(), args.label.as_deref())?;
    let mut options = ModelOptions::default();
    crate::cli::simulate::set_method(&mut options, kind, &args.method, args.nodes)?;
    let model = build_model(kind, &params, &options)
        .map_err(|e| crate::cli::in_parameter_file(&args.params, e))?;
    let modes = match (kind, args.max_lateral_order) {
        (ModelKind::Plate, Some(n)) => {
            if n == 0 || n > 100 {
                return Err(super::CliError::Usage(format!(
                    "--max-lateral-order {n}: between 1 and 100"
                )));
            }
            tyrefit::model::plate::PlateModel::from_parameters(&params, &options)?
                .modes_with_lateral(args.max_order, n)
        }
        (_, Some(_)) => {
            eprintln!("note: --max-lateral-order is a plate option; the {kind} model has none");
            model.modes(args.max_order)
        }
        _ => model.modes(args.max_order),
    };
    // The FD beam's resolved harmonic range and its odd–even (Nyquist) modes.
    let resolution =
        if kind == ModelKind::Timoshenko && options.method != tyrefit::model::Method::Harmonic {
            let beam = TimoshenkoModel::from_parameters(&params, &options)?;
            Some(beam.fd_resolution(options.nodes, 0.01))
        } else {
            None
        };
    if args.json {
        let mut doc =
            serde_json::json!({"model": kind, "max_order": args.max_order, "modes": modes});
        if let Some(r) = &resolution {
            doc["fd_resolution"] = serde_json::json!(r);
        }
        super::print_stdout(&format!(
            "{}\n",
            serde_json::to_string_pretty(&doc).unwrap_or_default()
        ))?;
    } else {
        let mut text = table(&modes);
        if let Some(r) = &resolution {
            text.push_str(&format!(
                "finite differences on {} nodes: harmonics 0..={} resolved to {} % (every FD mode below {:.1} Hz); Nyquist harmonic {} (odd–even modes at {} Hz) is spurious\n",
                r.nodes,
                r.max_resolved_harmonic,
                r.tolerance * 100.0,
                r.resolved_below_hz,
                r.nyquist_harmonic,
                r.nyquist_frequencies_hz
                    .iter()
                    .map(|f| format!("{f:.0}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        super::print_stdout(&text)?;
    }
    Ok(())
}
