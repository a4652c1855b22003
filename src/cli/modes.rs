//! `tyrefit modes`: a model's natural frequencies with order, branch and radial share.

use std::path::PathBuf;

use crate::cli::simulate::{read_parameter_file, resolve_model};
use crate::error::Result;
use crate::model::{build_model, Mode, ModelOptions};

/// Arguments of `tyrefit modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model (ring, plate, timoshenko, sdof); default: the `model` of the parameter file.
    #[arg(long)]
    pub model: Option<String>,
    /// Parameter file: a fit JSON or `{"model": …, "parameters": {…}}`.
    #[arg(long)]
    pub params: PathBuf,
    /// Highest circumferential order.
    #[arg(long, default_value_t = 10)]
    pub max_order: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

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
    let (file_model, params) = read_parameter_file(&args.params)?;
    let kind = resolve_model(args.model.as_deref(), file_model, &args.params)?;
    let model = build_model(kind, &params, &ModelOptions::default())?;
    let modes = model.modes(args.max_order);
    if args.json {
        let doc = serde_json::json!({"model": kind, "max_order": args.max_order, "modes": modes});
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    } else {
        print!("{}", table(&modes));
    }
    Ok(())
}
