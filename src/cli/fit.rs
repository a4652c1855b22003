//! `tyrefit fit`: identify a model's parameters from a mobility file (or a list of
//! natural frequencies), write the `tyrefit.fit/1` JSON and print a summary.
//! The work is one library call, [`tyrefit::session::fit`]; this module turns
//! the arguments into its request and prints and writes what it returns.

use std::path::PathBuf;

use super::{CliError, Result};
use tyrefit::error::Error;
use tyrefit::frf::{parse_band, parse_band_named};
use tyrefit::identify::{parse_free, parse_orders, parse_resonance_list, FitOptions};
use tyrefit::model::ModelKind;
use tyrefit::report::text::{best_by_band_table, summary};
use tyrefit::session::{FitRequest, FitResult, Input, Models};
use tyrefit::tyre::TyreDescription;

/// Arguments of `tyrefit fit`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Model to fit: ring, plate, timoshenko, sdof, or `all` (every model the
    /// tyre file can parametrise; the others are listed as skipped, with the reason).
    #[arg(long, default_value = "ring")]
    pub model: String,
    /// Tyre description (TOML or JSON): given parameters, geometry, material, rig.
    #[arg(long)]
    pub tyre: Option<PathBuf>,
    /// Mobility, accelerance or receptance file (CSV or UFF58).
    pub file: Option<PathBuf>,
    /// Fit band LO:HI in Hz (default: the model's, 20:400 for the ring).
    #[arg(long, allow_hyphen_values = true)]
    pub band: Option<String>,
    /// Circumferential orders of the resonances, in frequency order, e.g. 1,2,3.
    #[arg(long, allow_hyphen_values = true)]
    pub orders: Option<String>,
    /// Parameters to identify, e.g. kr_n_m2,ktheta_n_m2,ei_n_m2 (default: kr_n_m2,ktheta_n_m2
    /// for the ring and beam, what the procedure determines for the plate). Ring and beam
    /// also refine every loss factor the tyre file does not give; the others keep the
    /// tyre file's value.
    #[arg(long)]
    pub free: Option<String>,
    /// Skip the whole-curve refinement.
    #[arg(long)]
    pub no_refine: bool,
    /// Natural frequencies (Hz, optional `:order`) to fit instead of a file, e.g. 114,137:2.
    #[arg(long, allow_hyphen_values = true)]
    pub resonances: Option<String>,
    /// Plate: band LO:HI in Hz whose mean of Re Y gives Bxy (default: the top octave of
    /// the data).
    #[arg(long, allow_hyphen_values = true)]
    pub high_band: Option<String>,
    /// Plate: the ratio Bx/By that splits Bxy = √(Bx By) into Bx and By.
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub bx_by_ratio: f64,
    /// Peak prominence threshold, dB.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub prominence_db: f64,
    /// Where the first stage takes the measured resonances from: `poles` (LSCF
    /// poles: natural frequencies and loss factors of modes merged into one
    /// peak too), `peaks` (peaks of |Y|, half-power loss factors) or `auto`
    /// (default: the poles when they find every peak and a mode the peaks miss).
    #[arg(long, default_value = "auto")]
    pub resonances_from: String,
    /// Radial share above which a mode is taken as visible in a radial mobility.
    #[arg(long, default_value_t = 0.3)]
    pub radial_share_threshold: f64,
    /// The global stage: starts, seed, ambiguity threshold.
    #[command(flatten)]
    pub search: crate::cli::SearchArgs,
    /// Receiver angle of the data, rad from the drive (0: the driving point), for the
    /// ring, beam and plate. Default: what the data file says (tyrefit fe output), else
    /// the tyre file's `[rig] receiver_theta_rad`, else the driving point.
    #[arg(long, allow_hyphen_values = true)]
    pub receiver_theta_rad: Option<f64>,
    /// Which dataset, and how to read a file that does not say.
    #[command(flatten)]
    pub input: crate::cli::InputArgs,
    /// Write the fit JSON to PATH (`-`: standard output, the summary then goes to stderr).
    #[arg(long)]
    pub json: Option<String>,
    /// Write the report (HTML, SVG plots, curves CSV) to DIR.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Build the fit options from the command line.
pub fn fit_options(args: &Args) -> Result<FitOptions> {
    let options = FitOptions {
        band_hz: args.band.as_deref().map(parse_band).transpose()?,
        orders: args.orders.as_deref().map(parse_orders).transpose()?,
        free: args.free.as_deref().map(parse_free).transpose()?,
        refine: !args.no_refine,
        high_band_hz: args
            .high_band
            .as_deref()
            .map(|t| parse_band_named(t, "high_band"))
            .transpose()?,
        bx_by_ratio: args.bx_by_ratio,
        prominence_db: args.prominence_db,
        resonance_source: args.resonances_from.parse()?,
        radial_share_threshold: args.radial_share_threshold,
        search: args.search.options()?,
        receiver_theta_rad: args.receiver_theta_rad,
        ..FitOptions::default()
    };
    options.check()?;
    Ok(options)
}

/// Options given that the chosen model does not use (said, not refused).
fn unused_option_notes(args: &Args) -> Vec<String> {
    let model = args.model.trim().to_ascii_lowercase();
    let mut notes = Vec::new();
    let plate_ok = model == "plate" || model == "all";
    if !plate_ok && (args.high_band.is_some() || args.bx_by_ratio != 2.0) {
        notes.push(format!(
            "--high-band and --bx-by-ratio are plate options; the {model} fit does not use them"
        ));
    }
    if model == "sdof" && (args.orders.is_some() || args.radial_share_threshold != 0.3) {
        notes.push(
            "--orders and --radial-share-threshold are ring/beam/plate options; the sdof fit does not use them"
                .into(),
        );
    }
    notes
}

/// The session request of the command line: the input, the tyre, the models.
fn request(args: &Args) -> Result<FitRequest> {
    let models = if args.model.trim().eq_ignore_ascii_case("all") {
        Models::All
    } else {
        Models::One(args.model.parse()?)
    };
    let options = fit_options(args)?;
    let tyre = match &args.tyre {
        Some(p) => TyreDescription::load(p)?,
        None => TyreDescription::default(),
    };
    let input = match (&args.file, &args.resonances) {
        (Some(path), None) => Input::File {
            path: path.clone(),
            dataset: args.input.dataset,
            load: args.input.load_options()?,
        },
        (Some(_), Some(_)) => {
            return Err(CliError::Usage(
                "give either a mobility FILE or --resonances, not both".into(),
            ))
        }
        (None, Some(text)) => Input::Resonances(parse_resonance_list(text)?),
        (None, None) => {
            return Err(CliError::Usage(
                "give a mobility FILE to fit, or --resonances f1,f2,…".into(),
            ))
        }
    };
    Ok(FitRequest {
        input,
        tyre,
        models,
        options,
    })
}

/// Run the session of the command line. A parameter missing because no
/// `--tyre` was given says so.
pub fn run_fit(args: &Args) -> Result<FitResult> {
    let request = request(args)?;
    tyrefit::session::fit(&request).map_err(|e| match (&e, &request.models) {
        (Error::NotInTyre { model, .. }, Models::One(_))
            if args.tyre.is_none() && *model != ModelKind::Sdof =>
        {
            CliError::NeedsTyre(e)
        }
        _ => e.into(),
    })
}

/// The printed text: each fit's summary, the skipped models, the best model
/// per band, where the report went.
fn printed(result: &FitResult, out: Option<&std::path::Path>) -> String {
    let mut text = String::new();
    for (i, f) in result.fits.iter().enumerate() {
        if i > 0 {
            text.push('\n');
        }
        text.push_str(&summary(&f.outcome));
    }
    for s in &result.skipped {
        text.push_str(&format!("\nskipped {}: {}\n", s.model, s.reason));
    }
    if !result.best_by_band.is_empty() {
        text.push_str(&best_by_band_table(&result.best_by_band));
    }
    if let Some(dir) = out {
        text.push_str(&format!(
            "\nreport written to {} (fit.json, curves.csv, report.html, level.svg)\n",
            dir.display()
        ));
    }
    super::with_flags(&text)
}

/// Run `tyrefit fit`: a fit whose optimiser did not converge is written and
/// printed, then reported as an error (exit 2): its parameters are the last
/// iterate, useful to look at, not an identification to rely on.
pub fn run(args: &Args) -> Result<()> {
    if let Some(dir) = &args.out {
        tyrefit::report::check_out_dir(dir)?;
    }
    for n in unused_option_notes(args) {
        eprintln!("note: {n}");
    }
    let result = run_fit(args)?;
    let to_stdout = args.json.as_deref() == Some("-");
    match args.json.as_deref() {
        Some("-") => super::print_stdout(&format!("{}\n", result.to_json()))?,
        Some(path) => {
            let mut text = result.to_json();
            text.push('\n');
            tyrefit::io::write_atomic(std::path::Path::new(path), text.as_bytes())?;
        }
        None => {}
    }
    if let Some(dir) = &args.out {
        result.write_report(dir)?;
    }
    let text = printed(&result, args.out.as_deref());
    if to_stdout {
        eprint!("{text}");
    } else {
        super::print_stdout(&text)?;
    }
    Ok(result.require_converged()?)
}
