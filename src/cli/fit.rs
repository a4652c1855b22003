//! `tyrefit fit`: identify a model's parameters from a mobility file (or a list of
//! natural frequencies), write the `tyrefit.fit/1` JSON and print a summary.

use std::path::PathBuf;

use super::{CliError, Result};
use crate::error::Error;
use crate::frf::{parse_band, Frf};
use crate::identify::{self, parse_resonance_list, FitOptions, FitOutcome};
use crate::model::{build_model, MobilityModel, ModelKind};
use crate::report::compare::{best_by_band, fit_all, BandWinner};
use crate::report::{fit_json_text, write_fit_report, FitDocument, SourceInfo};
use crate::tyre::TyreDescription;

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
    /// Radial share above which a mode is taken as visible in a radial mobility.
    #[arg(long, default_value_t = 0.3)]
    pub radial_share_threshold: f64,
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

/// Everything a fit produced: the data (None for `--resonances`), the outcomes,
/// the fitted models and their documents (one per model fitted), and the models
/// `--model all` skipped with the reason.
pub struct FitRun {
    /// The loaded FRF.
    pub frf: Option<Frf>,
    /// Provenance of the data.
    pub source: SourceInfo,
    /// One outcome per fitted model.
    pub outcomes: Vec<FitOutcome>,
    /// The fitted models, same order (regenerated from the fitted parameters).
    pub models: Vec<Box<dyn MobilityModel>>,
    /// The `tyrefit.fit/1` documents, same order.
    pub documents: Vec<FitDocument>,
    /// Models that were not fitted (`--model all`), with the reason.
    pub skipped: Vec<(ModelKind, String)>,
}

/// Highest circumferential order `--orders` accepts.
pub const MAX_ORDER: u64 = crate::cli::modes::MAX_ORDER as u64;

/// Parse `--orders 1,2,3` (integers, |n| ≤ 10000).
pub fn parse_orders(text: &str) -> Result<Vec<i64>> {
    let mut v = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        v.push(
            item.parse::<i64>().map_err(|_| {
                CliError::Usage(format!("--orders: `{item}` is not an integer order"))
            })?,
        );
    }
    if v.is_empty() {
        return Err(CliError::Usage("--orders: no orders given".into()));
    }
    if let Some(n) = v.iter().find(|n| n.unsigned_abs() > MAX_ORDER) {
        return Err(CliError::Usage(format!(
            "--orders: order {n} is out of range (|n| ≤ {MAX_ORDER})"
        )));
    }
    Ok(v)
}

/// Build the fit options from the command line.
pub fn fit_options(args: &Args) -> Result<FitOptions> {
    let mut o = FitOptions {
        band_hz: args.band.as_deref().map(parse_band).transpose()?,
        refine: !args.no_refine,
        prominence_db: args.prominence_db,
        radial_share_threshold: args.radial_share_threshold,
        high_band_hz: args.high_band.as_deref().map(parse_band).transpose()?,
        bx_by_ratio: args.bx_by_ratio,
        ..FitOptions::default()
    };
    if let Some(text) = &args.orders {
        o.orders = Some(parse_orders(text)?);
    }
    if let Some(text) = &args.free {
        let v: Vec<String> = text
            .split(',')
            .map(|s| s.trim().to_string())
            .filter(|s| !s.is_empty())
            .collect();
        if v.is_empty() {
            return Err(CliError::Usage("--free: no parameters given".into()));
        }
        o.free = Some(v);
    }
    if let Some(text) = &args.resonances {
        o.resonances_hz = Some(parse_resonance_list(text)?);
    }
    if !(o.prominence_db.is_finite() && o.prominence_db >= 0.0) {
        return Err(CliError::Usage(format!(
            "--prominence-db {}: must be a finite number of dB ≥ 0",
            o.prominence_db
        )));
    }
    if !(o.radial_share_threshold >= 0.0 && o.radial_share_threshold <= 1.0) {
        return Err(CliError::Usage(format!(
            "--radial-share-threshold {}: must be in [0, 1]",
            o.radial_share_threshold
        )));
    }
    Ok(o)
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

/// Name the input in an identification error, and point at `--tyre` when a
/// parameter is missing because no tyre file was given.
fn locate_fit_error(e: Error, kind: ModelKind, args: &Args) -> CliError {
    match e {
        e @ Error::NotInTyre { .. } if args.tyre.is_none() && kind != ModelKind::Sdof => {
            CliError::NeedsTyre(e)
        }
        e => match &args.file {
            Some(p) => e.with_input(&p.display().to_string()).into(),
            None => e.into(),
        },
    }
}

/// Load the data, fit, and build the documents (no output written).
pub fn run_fit(args: &Args) -> Result<FitRun> {
    let all = args.model.trim().eq_ignore_ascii_case("all");
    let kinds: Vec<ModelKind> = if all {
        ModelKind::ALL.to_vec()
    } else {
        vec![args.model.parse()?]
    };
    let options = fit_options(args)?;
    let tyre = match &args.tyre {
        Some(p) => TyreDescription::load(p)?,
        None => TyreDescription::default(),
    };
    let frf = match (&args.file, &options.resonances_hz) {
        (Some(path), None) => Some(args.input.load(path)?),
        (Some(_), Some(_)) => {
            return Err(CliError::Usage(
                "give either a mobility FILE or --resonances, not both".into(),
            ))
        }
        (None, Some(_)) => None,
        (None, None) => {
            return Err(CliError::Usage(
                "give a mobility FILE to fit, or --resonances f1,f2,…".into(),
            ))
        }
    };
    let source = match &frf {
        Some(f) => SourceInfo::from_frf(f)?,
        None => SourceInfo {
            path: None,
            format: Some("resonances".into()),
            sha256: None,
            dataset: None,
            ..Default::default()
        },
    };
    let (fits, skipped) = if all {
        fit_all(frf.as_ref(), &tyre, &options)?
    } else {
        let outcome = identify::fit(kinds[0], frf.as_ref(), &tyre, &options)
            .map_err(|e| locate_fit_error(e, kinds[0], args))?;
        let model = build_model(kinds[0], &outcome.parameters, &options.model_options)?;
        (vec![(outcome, model)], Vec::new())
    };
    // What the loader had to warn about (an overriding --unit, a dropped 0 Hz line, an
    // assumed unit) belongs with the result, in every fit's notes.
    let input_notes: Vec<String> = frf
        .iter()
        .flat_map(|f| f.metadata().warnings.iter())
        .map(|w| format!("input: {w}"))
        .collect();
    let (mut outcomes, models): (Vec<FitOutcome>, Vec<Box<dyn MobilityModel>>) =
        fits.into_iter().unzip();
    for o in &mut outcomes {
        o.notes.splice(0..0, input_notes.iter().cloned());
    }
    let documents: Vec<FitDocument> = outcomes
        .iter()
        .map(|o| FitDocument::new(o, source.clone()))
        .collect();
    if outcomes.is_empty() {
        return Err(Error::NoModelFitted { skipped }.into());
    }
    Ok(FitRun {
        frf,
        source,
        outcomes,
        models,
        documents,
        skipped,
    })
}

/// The fit JSON text: one `tyrefit.fit/1` document, or with several models (or
/// skipped ones) the collection with `fits`, `skipped` and `best_by_band`.
pub fn fit_json(run: &FitRun) -> String {
    fit_json_text(
        run.documents.clone(),
        &run.source,
        &run.skipped,
        best_by_band_of(run),
    )
}

/// Best model per one-third-octave band (empty unless several models were fitted to a
/// mobility).
pub fn best_by_band_of(run: &FitRun) -> Vec<BandWinner> {
    match &run.frf {
        Some(frf) if run.models.len() > 1 => match frf.mobility() {
            Ok(y) => {
                let models: Vec<&dyn MobilityModel> =
                    run.models.iter().map(|m| m.as_ref()).collect();
                best_by_band(&y, &models)
            }
            Err(_) => Vec::new(),
        },
        _ => Vec::new(),
    }
}

/// The best-by-band table as text: RMS level difference of each model per band, dB.
pub fn best_by_band_table(bands: &[BandWinner]) -> String {
    let mut names: Vec<String> = Vec::new();
    for b in bands {
        for k in b.rms_db.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
    }
    let mut s = String::from(
        "\nbest model per one-third-octave band (RMS level difference, dB; * within the model's validity band;\nbest = smallest among the valid models, (x) = smaller but outside its validity)\n  band_hz",
    );
    for n in &names {
        s.push_str(&format!(" {n:>11}"));
    }
    s.push_str("  best\n");
    for b in bands {
        s.push_str(&format!("  {:>7}", format_nominal(b.nominal_hz)));
        for n in &names {
            let cell = match b.rms_db.get(n) {
                Some(v) => {
                    let valid = b.within_validity.iter().any(|k| k.to_string() == *n);
                    format!("{v:.2}{}", if valid { "*" } else { " " })
                }
                None => "-".into(),
            };
            s.push_str(&format!(" {cell:>11}"));
        }
        let best = b.best.map(|k| k.to_string()).unwrap_or_else(|| "-".into());
        match b.best_any.filter(|a| Some(*a) != b.best) {
            Some(a) => s.push_str(&format!("  {best} ({a})\n")),
            None => s.push_str(&format!("  {best}\n")),
        }
    }
    s
}

fn format_nominal(f: f64) -> String {
    if f >= 1000.0 {
        format!("{}k", f / 1000.0)
    } else {
        format!("{f}")
    }
}

/// Human summary: parameters with units and standard errors, matched resonances,
/// residuals and notes.
pub fn summary(outcome: &FitOutcome) -> String {
    let mut s = format!("model: {}\n\nparameters\n", outcome.model);
    let est = outcome.estimate.as_ref();
    s.push_str(&format!(
        "  {:<22} {:>14} {:>12} {:<6} {:>14}\n",
        "key",
        "value",
        "std_error",
        "unit",
        est.map(|e| e.name.as_str()).unwrap_or("")
    ));
    for (k, v) in &outcome.parameters {
        let fitted = outcome.free.contains(k);
        let se = outcome
            .std_error
            .get(k)
            .filter(|e| e.is_finite())
            .map(|e| format!("{e:.4e}"))
            .unwrap_or_else(|| outcome.parameter_status(k).into());
        let e = est
            .and_then(|e| e.parameters.get(k))
            .filter(|_| fitted)
            .map(|x| format!("{x:.6e}"))
            .unwrap_or_default();
        s.push_str(&format!(
            "{} {:<22} {:>14.6e} {:>12} {:<6} {:>14}\n",
            if fitted { "*" } else { " " },
            k,
            v,
            se,
            crate::model::parameter_unit(k),
            e
        ));
    }
    if let Some(c) = outcome.condition_number {
        s.push_str(&format!("  condition number {c:.3e}\n"));
    }
    if !outcome.undetermined.is_empty() {
        s.push_str(&format!(
            "  NOT DETERMINED by the data: {}\n",
            outcome.undetermined.join(", ")
        ));
    }
    s.push_str(&format!(
        "  convergence: {} after {} iterations ({})\n",
        if outcome.convergence.converged {
            "converged"
        } else {
            "NOT converged"
        },
        outcome.convergence.iterations,
        outcome.convergence.reason
    ));
    if !outcome.resonances.is_empty() {
        s.push_str(
            "\nresonances\n  measured_hz   model_hz   diff_%  order  branch      loss_factor\n",
        );
        for r in &outcome.resonances {
            s.push_str(&format!(
                "  {:>11.3} {:>10.3} {:>8.3} {:>6}  {:<10}  {:>11}\n",
                r.measured_hz,
                r.model_hz,
                // rounded to the digits shown, + 0.0 turning −0 into 0 (no "-0.000")
                (1e5 * (r.model_hz / r.measured_hz - 1.0)).round() / 1e3 + 0.0,
                r.order,
                r.branch,
                r.loss_factor
                    .map(|e| format!("{e:.4}"))
                    .unwrap_or_else(|| "-".into())
            ));
        }
    }
    if let Some(r) = &outcome.residuals {
        s.push_str(&format!(
            "\nresiduals {:.0}–{:.0} Hz: rms {:.3} dB, max |ΔL| {:.3} dB, FRAC {:.4} ({} lines)\n",
            r.band_hz.0, r.band_hz.1, r.rms_db, r.max_abs_db, r.frac, r.points
        ));
    }
    for n in &outcome.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s
}

/// Run `tyrefit fit`.
pub fn run(args: &Args) -> Result<()> {
    if let Some(dir) = &args.out {
        crate::report::check_out_dir(dir)?;
    }
    for n in unused_option_notes(args) {
        eprintln!("note: {n}");
    }
    let run = run_fit(args)?;
    let to_stdout = args.json.as_deref() == Some("-");
    match args.json.as_deref() {
        Some("-") => super::print_stdout(&format!("{}\n", fit_json(&run)))?,
        Some(path) => {
            let mut text = fit_json(&run);
            text.push('\n');
            crate::io::write_atomic(std::path::Path::new(path), text.as_bytes())?;
        }
        None => {}
    }
    if let Some(dir) = &args.out {
        let fits: Vec<(FitOutcome, Box<dyn MobilityModel>)> = run
            .outcomes
            .iter()
            .cloned()
            .zip(run.models.iter().map(|m| m.clone_box()))
            .collect();
        write_fit_report(dir, run.frf.as_ref(), &fits, &run.source, &run.skipped)?;
    }
    let mut text = String::new();
    for (i, outcome) in run.outcomes.iter().enumerate() {
        if i > 0 {
            text.push('\n');
        }
        text.push_str(&summary(outcome));
    }
    for (kind, why) in &run.skipped {
        text.push_str(&format!("\nskipped {kind}: {why}\n"));
    }
    let bands = best_by_band_of(&run);
    if !bands.is_empty() {
        text.push_str(&best_by_band_table(&bands));
    }
    if let Some(dir) = &args.out {
        text.push_str(&format!(
            "\nreport written to {} (fit.json, curves.csv, report.html, level.svg)\n",
            dir.display()
        ));
    }
    if to_stdout {
        eprint!("{text}");
    } else {
        super::print_stdout(&text)?;
    }
    not_converged_error(&run)
}

/// A fit whose optimiser stopped without converging is an error (exit 2)
/// after its results were written and printed: they are the last iterate,
/// useful to look at, not an identification to rely on.
fn not_converged_error(run: &FitRun) -> Result<()> {
    let fits: Vec<crate::error::Unconverged> = run
        .outcomes
        .iter()
        .filter(|o| !o.convergence.converged)
        .map(|o| crate::error::Unconverged {
            model: o.model,
            reason: o.convergence.reason.clone(),
            iterations: o.convergence.iterations,
        })
        .collect();
    if fits.is_empty() {
        return Ok(());
    }
    Err(Error::NotConverged {
        input: run.source.path.clone(),
        fits,
    }
    .into())
}
