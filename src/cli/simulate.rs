//! `tyrefit simulate`: a model's mobility on a frequency grid, written by the
//! output's extension as canonical CSV (`.csv`, `.txt`) or UFF58 ASCII (`.uff`,
//! `.unv`, `.uf`), like `convert`.

use std::path::{Path, PathBuf};

use num_complex::Complex64;
use serde_json::Value;

use super::convert::OutputFormat;
use super::{CliError, Result};
use tyrefit::error::Error;
use tyrefit::frf::{parse_grid, Frf, Quantity};
use tyrefit::identify::search::sobol::SplitMix64;
use tyrefit::model::{build_model, ModelKind, ModelOptions, Parameters};
use tyrefit::report::params::model_parameters;

/// Arguments of `tyrefit simulate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model (ring, plate, timoshenko, sdof); default: the `model` of the parameter file.
    #[arg(long)]
    pub model: Option<String>,
    /// Parameter file: a fit JSON (single or `--model all` collection), a batch
    /// `summary.json` (with `--label`) or row, or `{"model": …, "parameters": {…}}`.
    #[arg(long)]
    pub params: PathBuf,
    /// Row of a batch `summary.json` to regenerate (its label, output directory or file).
    #[arg(long)]
    pub label: Option<String>,
    /// Frequency grid LO:HI:STEP in Hz, e.g. 20:400:0.5.
    #[arg(long, allow_hyphen_values = true)]
    pub freq: String,
    /// Output file: `.csv`/`.txt` (canonical CSV) or `.uff`/`.unv` (UFF58 ASCII).
    #[arg(long)]
    pub out: PathBuf,
    /// Quantity to write (mobility, accelerance, receptance).
    #[arg(long, default_value = "mobility")]
    pub quantity: String,
    /// Fixed harmonic truncation (default: automatic to --tolerance).
    #[arg(long)]
    pub max_harmonic: Option<usize>,
    /// Relative tolerance of the automatic truncation, in (0, 1) [default 1e-8]: the rotating
    /// ring's harmonic sum and the plate's lateral sum. The ring at rest is summed in closed
    /// form (exact), the Timoshenko beam's tail-corrected sum is ≈1e-9 as is and the SDOF
    /// model has no sum: for those it changes nothing (a note on stderr says so).
    #[arg(long, allow_hyphen_values = true)]
    pub tolerance: Option<f64>,
    /// Timoshenko solution method: `harmonic` (exact per-harmonic solve), `fd` (also
    /// written `fd-modal`: finite-difference ring, modal superposition) or `fd-direct`
    /// (LU per frequency).
    #[arg(long, default_value = "harmonic")]
    pub method: String,
    /// Number of finite-difference nodes for `--method fd` / `fd-direct` (6 to 4000: dense
    /// 3N × 3N matrices).
    #[arg(long, default_value_t = 360)]
    pub nodes: usize,
    /// Add complex noise of this relative standard deviation (e.g. 0.01 for 1 %),
    /// `Y (1 + ε)` with ε complex normal, to make synthetic measurements.
    #[arg(long, allow_hyphen_values = true)]
    pub noise: Option<f64>,
    /// Seed of the noise generator (SplitMix64) [default: 1]; only with --noise.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Put the receiver at this angle from the drive, rad (0: the driving point),
    /// overriding the parameter file: the ring's and beam's `receiver_theta_rad`, the
    /// plate's `x_m = x0_m + θ lx/2π` (e.g. to predict a transfer mobility from a
    /// driving-point fit).
    #[arg(long, allow_hyphen_values = true)]
    pub receiver_theta_rad: Option<f64>,
}

/// Read a model and its parameters from any of tyrefit's JSON documents: a fit
/// (`tyrefit.fit/1`), a multi-model fit collection (choose with `--model`), a
/// batch `summary.json` (choose the row with `--label`) or one of its rows, or a
/// bare `{"model": …, "parameters": {…}}` (the model may come from `--model`).
/// A `--model` that contradicts the file is an error.
pub fn read_model_parameters(
    path: &Path,
    model_flag: Option<&str>,
    label: Option<&str>,
) -> Result<(ModelKind, Parameters)> {
    let flag: Option<ModelKind> = model_flag.map(str::parse).transpose()?;
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut doc: Value = serde_json::from_str(&text)
        .map_err(|e| Error::parse(path, Some(e.line()), format!("invalid JSON: {e}")))?;
    if label.is_some() && doc.get("rows").is_none() {
        eprintln!(
            "note: {} is not a batch summary: --label is not used",
            path.display()
        );
    }
    let bare = doc.get("model").is_none() && doc.get("fits").is_none() && doc.get("rows").is_none();
    if bare {
        match (flag, doc.as_object_mut()) {
            (Some(k), Some(obj)) => {
                obj.insert("model".into(), Value::from(k.name()));
            }
            (None, Some(_)) => {
                return Err(CliError::Usage(format!(
                    "{} names no model: give --model",
                    path.display()
                )))
            }
            (_, None) => return Err(Error::parse(path, None, "expected a JSON object").into()),
        }
    }
    let mp = model_parameters(&doc, flag, label, &path.display().to_string())?;
    if let Some(k) = flag {
        if k != mp.model {
            return Err(CliError::Usage(format!(
                "--model {k} but {} holds {} parameters",
                path.display(),
                mp.model
            )));
        }
    }
    if let Some((k, v)) = mp.parameters.iter().find(|(_, v)| !v.is_finite()) {
        return Err(Error::parameter(
            k.clone(),
            format!("{}: value {v} is not finite", path.display()),
        )
        .into());
    }
    Ok((mp.model, mp.parameters))
}

/// Put `--method`/`--nodes` into the model options; a method other than
/// `harmonic` applies to the Timoshenko beam only.
pub fn set_method(
    options: &mut ModelOptions,
    kind: ModelKind,
    method: &str,
    nodes: usize,
) -> Result<()> {
    let m = tyrefit::model::timoshenko::Method::parse(method)?;
    if kind != ModelKind::Timoshenko && m != tyrefit::model::timoshenko::Method::Harmonic {
        return Err(CliError::Usage(format!(
            "--method {method}: only the timoshenko model has finite-difference methods"
        )));
    }
    options.method = m;
    options.nodes = nodes;
    if m != tyrefit::model::timoshenko::Method::Harmonic && nodes < 6 {
        return Err(CliError::Usage(format!(
            "--nodes {nodes}: the finite-difference beam needs at least 6 nodes"
        )));
    }
    Ok(())
}

/// `--nodes` for the dense FD solvers of `simulate` (`modes` has no upper limit).
fn check_dense_nodes(method: &str, nodes: usize) -> Result<()> {
    use tyrefit::model::timoshenko::{fd_nodes_problem, Method};
    let m = Method::parse(method)?;
    if matches!(m, Method::FdModal | Method::FdDirect) {
        if let Some(why) = fd_nodes_problem(nodes, m) {
            return Err(CliError::Usage(format!("--nodes {why}")));
        }
    }
    Ok(())
}

/// Run `tyrefit simulate`.
pub fn run(args: &Args) -> Result<()> {
    let format = super::convert::output_format(&args.out)?;
    let (kind, mut params) =
        read_model_parameters(&args.params, args.model.as_deref(), args.label.as_deref())?;
    if let Some(theta) = args.receiver_theta_rad {
        use tyrefit::params::keys::{LX_M, RECEIVER_THETA_RAD, X0_M, X_M};
        if !theta.is_finite() {
            return Err(CliError::Usage(format!(
                "--receiver-theta-rad {theta}: expected a finite angle in rad"
            )));
        }
        match kind {
            ModelKind::Ring | ModelKind::Timoshenko => {
                params.insert(RECEIVER_THETA_RAD.into(), theta);
            }
            ModelKind::Plate => {
                let lx = params.get(LX_M).copied().ok_or_else(|| {
                    CliError::Usage(format!(
                        "--receiver-theta-rad: {}: the plate has no lx_m to place the receiver on",
                        args.params.display()
                    ))
                })?;
                let x0 = params.get(X0_M).copied().unwrap_or(0.0);
                params.insert(X_M.into(), x0 + theta * lx / (2.0 * std::f64::consts::PI));
            }
            ModelKind::Sdof => {
                return Err(CliError::Usage(
                    "--receiver-theta-rad: the sdof model has no receiver position".into(),
                ))
            }
        }
    }
    let grid = parse_grid(&args.freq)?;
    let quantity: Quantity = args.quantity.parse()?;
    let mut options = ModelOptions {
        max_harmonic: args.max_harmonic,
        ..ModelOptions::default()
    };
    set_method(&mut options, kind, &args.method, args.nodes)?;
    check_dense_nodes(&args.method, args.nodes)?;
    if let Some(t) = args.tolerance {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            return Err(CliError::Usage(format!(
                "--tolerance {t}: a relative tolerance in (0, 1), e.g. 1e-8"
            )));
        }
        options.tolerance = t;
        let at_rest = params.get("rotation_rad_s").is_none_or(|w| *w == 0.0);
        if matches!(kind, ModelKind::Timoshenko | ModelKind::Sdof)
            || (kind == ModelKind::Ring && at_rest)
        {
            eprintln!(
                "note: --tolerance has no effect here: {}",
                if kind == ModelKind::Ring {
                    "the ring at rest is summed in closed form"
                } else {
                    "only the rotating ring's and the plate's automatic truncations use it"
                }
            );
        }
    }
    let model = build_model(kind, &params, &options)
        .map_err(|e| crate::cli::in_parameter_file(&args.params, e))?;
    let mut y = model.mobility(&grid);
    if args.noise.is_none() && args.seed.is_some() {
        eprintln!("note: --seed has no effect without --noise");
    }
    if args.max_harmonic.is_some() && kind == ModelKind::Sdof {
        eprintln!("note: --max-harmonic has no effect on the sdof model");
    }
    if let Some(noise) = args.noise {
        if !(noise.is_finite() && (0.0..=1.0).contains(&noise)) {
            return Err(CliError::Usage(format!(
                "--noise {noise}: a relative standard deviation in [0, 1] (0.01 is 1 %)"
            )));
        }
        let mut rng = SplitMix64(args.seed.unwrap_or(1));
        let s = noise / std::f64::consts::SQRT_2;
        for v in &mut y {
            let e = Complex64::new(rng.normal(), rng.normal()) * s;
            *v *= Complex64::new(1.0, 0.0) + e;
        }
    }
    let mut frf = Frf::new(grid, y, Quantity::Mobility)?;
    if quantity != Quantity::Mobility {
        frf = frf.to_quantity(quantity)?;
        // e.g. the 0 Hz line, where receptance = Y/(iω) is not defined from Y
        for w in &frf.metadata().warnings {
            eprintln!("warning: {}: {w}", args.out.display());
        }
    }
    match format {
        OutputFormat::Csv => tyrefit::io::csv::write_canonical(&args.out, &frf)?,
        OutputFormat::Uff58 => {
            tyrefit::io::uff::write_uff58(&args.out, std::slice::from_ref(&frf))?
        }
    }
    super::print_stdout(&format!(
        "wrote {} ({} frequencies, {} of the {kind} model)\n",
        args.out.display(),
        frf.len(),
        quantity
    ))
}
