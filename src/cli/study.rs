//! `tyrefit study`: the paper's pressure study from tyrefit's own FE
//! model — FE mobility at each pressure, the ring and the plate fitted to
//! it, the report (see [`tyrefit::study`]). Parses, draws the progress bar
//! and prints; the work is the library's.

use std::path::PathBuf;

use super::fe::{MethodArg, PrestressArg};
use super::{CliError, Result};
use tyrefit::frf::parse_grid;
use tyrefit::identify::FitOptions;
use tyrefit::model::ModelKind;
use tyrefit::study::{parse_pressures, PointStatus, StudyProgress, StudyRequest, StudyResult};
use tyrefit::tyre::TyreDescription;

/// Arguments of `tyrefit study`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Tyre description (TOML/JSON): the FE section (`[geometry]`, `[material]`, `[fe]`)
    /// and the models' geometry (`[ring]`, `[plate]`); its pressures are replaced by each
    /// study pressure.
    #[arg(long)]
    pub tyre: PathBuf,
    /// Inflation pressures (gauge), bar, comma-separated, each 0–100 and distinct
    /// (the paper's Fig. 11: 0,0.5,1,1.5,2,2.5,3).
    #[arg(long, allow_hyphen_values = true)]
    pub pressures: String,
    /// Output directory: `<p>bar/` per pressure (fe.csv, the fit report), index.html,
    /// summary.csv, summary.json, mobility.svg, stiffness.svg, plate.svg, comparison.svg.
    #[arg(long)]
    pub out: PathBuf,
    /// FE method: periodic (the paper's; N = `[fe] sectors`, ≈ 20–30 s per pressure on
    /// the shipped 165/70R13 at 500 lines, 2 cores) or harmonic (the N → ∞ limit,
    /// ≈ 10 s per pressure).
    #[arg(long, value_enum, default_value = "periodic")]
    pub method: MethodArg,
    /// Use the grooved tread (`[fe] groove_*`) instead of the smooth one.
    #[arg(long)]
    pub grooved: bool,
    /// FE frequency grid LO:HI:STEP in Hz (LO > 0).
    #[arg(long, default_value = "20:2000:4", allow_hyphen_values = true)]
    pub freq: String,
    /// Number of sectors N of the periodic model; overrides `[fe] sectors`.
    #[arg(long)]
    pub sectors: Option<usize>,
    /// Pre-stress of every pressure (default `[fe] prestress`, else nonlinear).
    #[arg(long, value_enum)]
    pub prestress: Option<PrestressArg>,
    /// Also compute the reference pressure with the other pre-stress method and report
    /// the level difference (dB rms; one more FE solve).
    #[arg(long)]
    pub compare_prestress: bool,
    /// Reference pressure of the model comparison (Fig. 8) and of the table against the
    /// paper's Tables 2–3, bar (the nearest computed pressure when not in the list).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    pub reference_bar: f64,
    /// Models fitted at every pressure, comma-separated (ring, plate, timoshenko, sdof).
    #[arg(long, default_value = "ring,plate")]
    pub models: String,
    /// Fit the ring and the Timoshenko beam without their own pressure terms
    /// (pressure_pa = 0): kr, kθ then carry all of the pressure stiffening (default: the
    /// paper's models, pressure_pa = each study pressure).
    #[arg(long)]
    pub no_model_pressure: bool,
    /// Write only fit.json (no report.html, level.svg, curves.csv) for every pressure but
    /// the reference one (keeps the output small).
    #[arg(long)]
    pub brief: bool,
    /// The global stage of every fit: starts, seed, ambiguity threshold.
    #[command(flatten)]
    pub search: crate::cli::SearchArgs,
}

fn parse_models(text: &str) -> Result<Vec<ModelKind>> {
    let mut out = Vec::new();
    for t in text.split(',').map(str::trim) {
        let k: ModelKind = t.parse().map_err(|_| {
            CliError::Usage(format!(
                "--models {text}: `{t}` is not a model (ring, plate, timoshenko, sdof)"
            ))
        })?;
        if !out.contains(&k) {
            out.push(k);
        }
    }
    Ok(out)
}

/// The library's request from the arguments.
fn request(args: &Args) -> Result<StudyRequest> {
    let pressures = parse_pressures(&args.pressures)?;
    let tyre = TyreDescription::load(&args.tyre)?;
    let mut req = StudyRequest::new(tyre, pressures, args.out.clone())
        .method(args.method.into())
        .grooved(args.grooved)
        .frequency_hz(parse_grid(&args.freq)?)
        .models(parse_models(&args.models)?);
    if req.frequency_hz.first() == Some(&0.0) {
        return Err(CliError::Usage(format!(
            "--freq {}: start above 0 Hz (a mobility has no level at 0 Hz)",
            args.freq
        )));
    }
    if args.method == MethodArg::Harmonic {
        if let Some(n) = args.sectors {
            eprintln!("note: --sectors {n} has no effect with --method harmonic (the N → ∞ limit)");
        }
    }
    req.sectors = args.sectors;
    req.prestress = args.prestress.map(|p| match p {
        PrestressArg::Linear => tyrefit::fe::PrestressMethod::Linear,
        PrestressArg::Nonlinear => tyrefit::fe::PrestressMethod::Nonlinear,
    });
    req.compare_prestress = args.compare_prestress;
    req.reference_bar = args.reference_bar;
    req.fit_reports = !args.brief;
    req.model_pressure = !args.no_model_pressure;
    req.fit = FitOptions {
        search: args.search.options()?,
        ..FitOptions::default()
    };
    req.command = Some(command_line());
    Ok(req)
}

fn command_line() -> String {
    let mut a: Vec<String> = std::env::args().collect();
    if let Some(first) = a.first_mut() {
        *first = "tyrefit".into();
    }
    a.join(" ")
}

/// An indicatif bar over the pressures on stderr when it is a terminal,
/// else a hidden one.
fn progress_bar(pressures: usize) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(pressures as u64);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} pressures {msg}",
    ) {
        b.set_style(style);
    }
    b.set_message("FE …");
    b.enable_steady_tick(std::time::Duration::from_millis(200));
    b
}

/// What the command prints: per pressure the status and the ring's kr, kθ;
/// the trends; the pre-stress comparison; what was written.
fn summary_text(r: &StudyResult, out: &std::path::Path) -> String {
    let mut s = String::new();
    for (i, p) in r.points.iter().enumerate() {
        s.push_str(&format!(
            "{:>6} bar  {:<10}",
            p.pressure_bar,
            p.status.as_str()
        ));
        for m in &r.models {
            let row = &m.fitted.rows[i];
            if row.rms_db.is_finite() {
                s.push_str(&format!("  {} rms {:.2} dB", m.model, row.rms_db));
            } else {
                s.push_str(&format!("  {} –", m.model));
            }
            if m.model == ModelKind::Ring {
                for k in ["kr_n_m2", "ktheta_n_m2"] {
                    if let Some(v) = row.parameters.get(k) {
                        s.push_str(&format!(" {k} {v:.4e}"));
                    }
                }
            }
        }
        s.push('\n');
    }
    for m in &r.models {
        for (from, summary) in [("fit", &m.fitted), ("estimate", &m.estimate)] {
            for t in &summary.trends {
                if t.slope_per_bar.is_finite() {
                    s.push_str(&format!(
                        "{} {} ({from}): slope {} per bar, R² {:.4}\n",
                        m.model,
                        t.parameter,
                        tyrefit::batch::with_unit(format!("{:.4e}", t.slope_per_bar), &t.parameter),
                        t.r_squared
                    ));
                }
            }
        }
    }
    if let Some(c) = &r.prestress_comparison {
        s.push_str(&format!(
            "{} against {} pre-stress at {} bar: {:.2} dB rms, max {:.2} dB\n",
            c.other, c.method, c.pressure_bar, c.rms_db, c.max_abs_db
        ));
    }
    s.push_str(&format!(
        "{} of {} pressures ok; wrote {}\n",
        r.points.len() - r.failed,
        r.points.len(),
        out.join("index.html").display()
    ));
    s
}

/// Run `tyrefit study`: everything is written; the status is an error
/// (exit 2) when any pressure failed.
pub fn run(args: &Args) -> Result<()> {
    let req = request(args)?;
    let bar = progress_bar(req.pressures_bar.len());
    let result = req.run(&|p: &StudyProgress| {
        bar.set_position(p.done as u64);
        bar.set_message(format!("{} bar: {}", p.pressure_bar, p.stage));
    });
    bar.finish_and_clear();
    let result = result?;
    for n in &result.notes {
        eprintln!("note: {}", super::with_flags(n));
    }
    super::print_stdout(&summary_text(&result, &args.out))?;
    if result.failed > 0 {
        for p in result.points.iter().filter(|p| p.status != PointStatus::Ok) {
            eprintln!(
                "tyrefit: failed: {} bar: {}",
                p.pressure_bar,
                p.error.as_deref().unwrap_or("no error recorded")
            );
        }
        return Err(CliError::Failed(format!(
            "study: {} of {} pressures failed; see {}",
            result.failed,
            result.points.len(),
            args.out.join("summary.csv").display()
        )));
    }
    Ok(())
}
