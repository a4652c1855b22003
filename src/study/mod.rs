//! The paper's pressure study from tyrefit's own finite-element model
//! (paper §4.1, Figs 8, 10, 11, Tables 2–3): for each inflation pressure
//! the FE driving-point mobility about the inflated state
//! (`docs/prestress.md` §5.1), then the ring and the plate fitted to it by
//! the batch's fit sessions ([`crate::batch::tyre_at_pressure`],
//! [`crate::session`]), and the report of how the fitted values move with
//! pressure.
//!
//! ```no_run
//! use tyrefit::study::StudyRequest;
//! use tyrefit::TyreDescription;
//!
//! let tyre = TyreDescription::load("measurements/165-70R13.toml".as_ref())?;
//! let result = StudyRequest::new(tyre, vec![0.0, 1.0, 2.0], "out/study")
//!     .method(tyrefit::fe::Method::Harmonic)
//!     .run(&|p| eprintln!("{}/{} {}", p.done, p.total, p.stage))?;
//! for t in &result.model("ring").unwrap().fitted.trends {
//!     println!("{}: {:.4e} per bar", t.parameter, t.slope_per_bar);
//! }
//! # Ok::<(), tyrefit::Error>(())
//! ```
//!
//! What a study does ([`StudyRequest::run`]):
//! 1. checks the request (pressures, grid, method) and meshes the section
//!    once (an error here stops the study before any FE solve);
//! 2. per pressure p, in ascending order: the static inflation at p and the
//!    FE mobility about it ([`crate::fe::config::compute_with`]), written as
//!    canonical CSV with the FE provenance lines (`DIR/<p>bar/fe.csv`);
//!    then one fit session of every requested model on that file, with the
//!    tyre description at p ([`crate::batch::tyre_at_pressure`]: `[rig]`
//!    and the ring's `pressure_pa`), and its report (`DIR/<p>bar/`);
//! 3. optionally, at the reference pressure, the mobility with the other
//!    pre-stress method and the level difference between the two;
//! 4. the per-model summaries (the batch's rows and least-squares trends,
//!    [`crate::batch::summarize`]) of the fitted values and of the paper's
//!    procedure estimates (the ring's two-resonance closed form, the plate's
//!    Appendix A steps), and the outputs (the `report` module): `index.html`,
//!    `mobility.svg` (Fig. 10), `stiffness.svg` (Fig. 11), `plate.svg`,
//!    `comparison.svg` (Fig. 8), `summary.csv`, `summary.json`.
//!
//! A pressure whose FE solve or fit fails is a point with its error (and
//! failed rows); the others finish. Every file is written atomically.

mod report;
mod run;

use std::collections::BTreeMap;
use std::path::PathBuf;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

pub use report::{
    comparison_svg, index_html, mobility_svg, plate_svg, stiffness_svg, summary_csv, write_outputs,
    PaperValues, PAPER_GROOVED, PAPER_SMOOTH,
};

use crate::batch::BatchSummary;
use crate::error::{Error, Result};
use crate::fe::{Cancel, Method, PrestressMethod};
use crate::identify::FitOptions;
use crate::model::ModelKind;
use crate::report::{BandWinner, ToolInfo};
use crate::session::FitResult;
use crate::tyre::TyreDescription;

/// Schema name of `summary.json`.
pub const STUDY_SCHEMA: &str = "tyrefit.study/1";

/// Highest pressure a study accepts, bar (as the batch's manifest).
pub const MAX_PRESSURE_BAR: f64 = 100.0;

/// The pressures of the paper's Fig. 11, bar.
pub const PAPER_PRESSURES_BAR: [f64; 7] = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0];

/// Everything a study needs. Build it with [`StudyRequest::new`] and the
/// builder methods, then [`StudyRequest::run`].
#[derive(Debug, Clone)]
pub struct StudyRequest {
    /// The tyre description: the FE section (`[geometry]`, `[material]`,
    /// `[fe]`) and the models' geometry (`[ring]`, `[plate]`, …).
    pub tyre: TyreDescription,
    /// Inflation pressures (gauge), bar: distinct, 0 ≤ p ≤ [`MAX_PRESSURE_BAR`];
    /// computed and reported in ascending order.
    pub pressures_bar: Vec<f64>,
    /// FE method: [`Method::Harmonic`] or [`Method::Periodic`].
    pub method: Method,
    /// The grooved tread (`[fe] groove_*`) instead of the smooth one.
    pub grooved: bool,
    /// Frequency lines of the FE mobility, Hz (strictly increasing, > 0).
    pub frequency_hz: Vec<f64>,
    /// Sectors N of the periodic model (None: `[fe] sectors`).
    pub sectors: Option<usize>,
    /// Pre-stress method (None: `[fe] prestress`, else nonlinear).
    pub prestress: Option<PrestressMethod>,
    /// At the reference pressure, also compute the mobility with the other
    /// pre-stress method and report the level difference.
    pub compare_prestress: bool,
    /// Reference pressure of the model comparison (Fig. 8) and the table
    /// against the paper, bar (the paper's 2 bar; the nearest computed
    /// pressure is used when it is not one of them).
    pub reference_bar: f64,
    /// Models fitted at every pressure (default ring and plate).
    pub models: Vec<ModelKind>,
    /// Fit options shared by every fit (default bands, free sets, search).
    pub fit: FitOptions,
    /// Give the ring and the Timoshenko beam their own pressure terms at
    /// each pressure (`pressure_pa` = p, the paper's models; default). When
    /// false they are fitted with `pressure_pa` = 0, so that kr, kθ carry
    /// all of the pressure stiffening (`docs/prestress.md`, "What this means
    /// for the ring model").
    pub model_pressure: bool,
    /// Output directory.
    pub out: PathBuf,
    /// Write each pressure's fit report (`report.html`, `level.svg`,
    /// `curves.csv`, `fit.json`); when false only `fit.json` (and `fe.csv`),
    /// except at the reference pressure, which always has its report.
    pub fit_reports: bool,
    /// Parallelism inside each FE factorisation ([`crate::fe::SolveOptions::parallelism`]).
    pub parallelism: faer::Par,
    /// Stops the FE sweeps (and the study before its next pressure) once set.
    pub cancel: Cancel,
    /// The command that asked for the study, for the provenance lines.
    pub command: Option<String>,
}

impl StudyRequest {
    /// A study of `tyre` at `pressures_bar` into `out`: periodic method,
    /// smooth tread, 20–2000 Hz in 4 Hz steps, the ring and the plate at
    /// default options, reference 2 bar.
    pub fn new(tyre: TyreDescription, pressures_bar: Vec<f64>, out: impl Into<PathBuf>) -> Self {
        StudyRequest {
            tyre,
            pressures_bar,
            method: Method::Periodic,
            grooved: false,
            frequency_hz: (0..496).map(|i| 20.0 + 4.0 * i as f64).collect(),
            sectors: None,
            prestress: None,
            compare_prestress: false,
            reference_bar: 2.0,
            models: vec![ModelKind::Ring, ModelKind::Plate],
            fit: FitOptions::default(),
            model_pressure: true,
            out: out.into(),
            fit_reports: true,
            parallelism: faer::Par::Seq,
            cancel: Cancel::default(),
            command: None,
        }
    }

    /// Use this FE method (harmonic or periodic).
    pub fn method(mut self, method: Method) -> Self {
        self.method = method;
        self
    }

    /// The grooved (true) or smooth tread.
    pub fn grooved(mut self, grooved: bool) -> Self {
        self.grooved = grooved;
        self
    }

    /// Compute on these frequency lines, Hz.
    pub fn frequency_hz(mut self, f: Vec<f64>) -> Self {
        self.frequency_hz = f;
        self
    }

    /// Fit these models.
    pub fn models(mut self, models: Vec<ModelKind>) -> Self {
        self.models = models;
        self
    }

    /// Use this pre-stress method.
    pub fn prestress(mut self, m: PrestressMethod) -> Self {
        self.prestress = Some(m);
        self
    }

    /// Run the study (see the module documentation), reporting progress after each stage.
    pub fn run(&self, progress: &Progress<'_>) -> Result<StudyResult> {
        run::run(self, progress)
    }

    /// Check what can be checked before any work: [`Error::InvalidOption`]
    /// naming `pressures`, `frequency_grid`, `method`, `reference_bar`,
    /// `models` or `sectors`.
    pub fn check(&self) -> Result<()> {
        check_pressures(&self.pressures_bar)?;
        if self.frequency_hz.is_empty()
            || self
                .frequency_hz
                .iter()
                .any(|f| !(f.is_finite() && *f > 0.0))
            || self.frequency_hz.windows(2).any(|w| !(w[0] < w[1]))
        {
            return Err(Error::InvalidOption {
                option: "frequency_grid",
                value: None,
                why: "the study needs strictly increasing frequencies above 0 Hz".into(),
            });
        }
        if self.method == Method::Full {
            return Err(Error::option(
                "method",
                "full",
                "a study runs the harmonic or the periodic model (the full model is their check, minutes per frequency on a tyre)",
            ));
        }
        if !(self.reference_bar.is_finite() && self.reference_bar >= 0.0) {
            return Err(Error::option(
                "reference_bar",
                self.reference_bar,
                "must be a pressure ≥ 0 bar",
            ));
        }
        if self.models.is_empty() {
            return Err(Error::InvalidOption {
                option: "models",
                value: None,
                why: "name at least one model to fit".into(),
            });
        }
        if self.sectors == Some(0) {
            return Err(Error::option("sectors", 0, "needs at least one sector"));
        }
        self.fit.check()
    }
}

/// Check a list of pressures: at least one, each finite and within
/// 0–[`MAX_PRESSURE_BAR`] bar, no value twice.
pub fn check_pressures(p: &[f64]) -> Result<()> {
    if p.is_empty() {
        return Err(Error::InvalidOption {
            option: "pressures",
            value: None,
            why: "give at least one pressure in bar".into(),
        });
    }
    for (i, &v) in p.iter().enumerate() {
        if !(v.is_finite() && (0.0..=MAX_PRESSURE_BAR).contains(&v)) {
            return Err(Error::option(
                "pressures",
                v,
                format!(
                    "pressure {} of the list must be between 0 and {MAX_PRESSURE_BAR} bar (gauge)",
                    i + 1
                ),
            ));
        }
        if p[..i].contains(&v) {
            return Err(Error::option(
                "pressures",
                v,
                format!("pressure {} repeats an earlier one", i + 1),
            ));
        }
    }
    Ok(())
}

/// Parse a comma-separated list of pressures in bar (`0,0.5,1,1.5,2`),
/// checked by [`check_pressures`]; an item that is not a number is an
/// [`Error::InvalidOption`] naming it and its position.
pub fn parse_pressures(text: &str) -> Result<Vec<f64>> {
    let mut out = Vec::new();
    for (i, item) in text.split(',').enumerate() {
        let t = item.trim();
        let v: f64 = t.parse().map_err(|_| {
            Error::option(
                "pressures",
                text,
                if t.is_empty() {
                    format!(
                        "item {} is empty; expected numbers in bar separated by commas, e.g. 0,0.5,1,2",
                        i + 1
                    )
                } else {
                    format!(
                        "item {} `{t}` is not a number of bar; expected e.g. 0,0.5,1,2",
                        i + 1
                    )
                },
            )
        })?;
        out.push(v);
    }
    check_pressures(&out)?;
    Ok(out)
}

/// The directory name of a pressure: `2.0bar`, `0.5bar`, `0.25bar`.
pub fn pressure_label(bar: f64) -> String {
    if bar == bar.round() {
        format!("{bar:.1}bar")
    } else {
        format!("{bar}bar")
    }
}

/// What the study is doing, reported after each stage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Stage {
    /// The FE mobility of a pressure has been computed.
    Fe,
    /// A pressure's fits are done.
    Fitted,
    /// The other pre-stress method at the reference pressure.
    Comparison,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Fe => "FE done",
            Stage::Fitted => "fitted",
            Stage::Comparison => "pre-stress comparison",
        })
    }
}

/// One progress report: `done` of `total` pressures finished (a pressure
/// is finished when its fits are), the pressure and stage just completed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyProgress {
    /// Pressures finished.
    pub done: usize,
    /// Pressures in the study.
    pub total: usize,
    /// The pressure of this report, bar.
    pub pressure_bar: f64,
    /// What was just completed.
    pub stage: Stage,
}

/// Progress callback of a study (called from the calling thread).
pub type Progress<'a> = dyn Fn(&StudyProgress) + Sync + 'a;

/// Status of one pressure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointStatus {
    /// FE and every fit succeeded (and converged).
    Ok,
    /// The FE mobility was computed, but a fit failed or did not converge.
    FitFailed,
    /// The FE solve (or the static inflation) failed: nothing was fitted.
    FeFailed,
}

impl PointStatus {
    /// `ok`, `fit failed`, `FE failed`.
    pub fn as_str(self) -> &'static str {
        match self {
            PointStatus::Ok => "ok",
            PointStatus::FitFailed => "fit failed",
            PointStatus::FeFailed => "FE failed",
        }
    }
}

/// One pressure of a study.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PressurePoint {
    /// Inflation pressure, bar.
    pub pressure_bar: f64,
    /// The same in Pa.
    pub pressure_pa: f64,
    /// Its directory in the output ([`pressure_label`]).
    pub output_dir: String,
    /// Whether everything at this pressure worked.
    pub status: PointStatus,
    /// The FE error, or the fits' errors, `;`-separated.
    pub error: Option<String>,
    /// The FE mobility CSV, relative to the output directory.
    pub fe_file: Option<String>,
    /// The fit report (`report.html`), relative to the output directory,
    /// when it was written (else only `fit.json`).
    pub report_file: Option<String>,
    /// How the inflated state was computed (the FE provenance line).
    pub prestress: Option<String>,
    /// Largest static displacement of the inflation, m (0 at 0 bar).
    pub max_static_displacement_m: Option<f64>,
    /// Wall time of the static solve, s.
    pub prestress_seconds: f64,
    /// Wall time of the FE mobility (static solve included), s.
    pub fe_seconds: f64,
    /// Wall time of the fits and their reports, s.
    pub fit_seconds: f64,
    /// The paper's procedure estimate of each fitted model (the ring's and
    /// beam's `resonance_estimate`, the plate's `procedure_estimate`), by model.
    pub estimates: BTreeMap<String, crate::model::Parameters>,
    /// The FE mobility, m/(N s) (not serialised: `fe_file` has it).
    #[serde(skip)]
    pub mobility: Option<Vec<Complex64>>,
    /// The fit session (not serialised: its `fit.json` has it).
    #[serde(skip)]
    pub fit: Option<FitResult>,
}

/// The level difference between the two pre-stress methods at one pressure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrestressComparison {
    /// The pressure, bar.
    pub pressure_bar: f64,
    /// The study's method (`nonlinear` or `linear`).
    pub method: String,
    /// The other one, computed for the comparison.
    pub other: String,
    /// Its mobility CSV, relative to the output directory.
    pub other_file: String,
    /// `L_other − L_study` (dB re 1 m/(N s)) rms over every line.
    pub rms_db: f64,
    /// Largest |L_other − L_study| over every line, dB.
    pub max_abs_db: f64,
    /// The rms below 300 Hz (the ring's range, where the pressure acts), dB.
    pub rms_below_300_hz_db: f64,
    /// The rms from 1 kHz up, dB.
    pub rms_above_1_khz_db: f64,
    /// How the other state was computed.
    pub other_prestress: String,
}

/// One model's results over the pressures.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ModelSeries {
    /// The model.
    pub model: ModelKind,
    /// The fitted values: the batch summary of the rows (one per pressure)
    /// and their least-squares trends against pressure.
    pub fitted: BatchSummary,
    /// The paper's procedure estimates in the same form (rows with status
    /// `ok` where the fit produced an estimate).
    pub estimate: BatchSummary,
}

/// Everything a study produced (`summary.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StudyResult {
    /// Always [`STUDY_SCHEMA`].
    pub schema: String,
    /// Writer.
    pub tool: ToolInfo,
    /// The tyre description's file (or `tyre description`).
    pub tyre: String,
    /// Its `name`, when it has one.
    pub tyre_name: Option<String>,
    /// `harmonic` or `periodic`.
    pub method: String,
    /// Sectors of the periodic model (None for harmonic).
    pub sectors: Option<usize>,
    /// `smooth` or `grooved`.
    pub tread: String,
    /// The study's pre-stress method (`nonlinear` or `linear`).
    pub prestress: String,
    /// Whether the ring and the beam were fitted with their own pressure
    /// terms at each pressure ([`StudyRequest::model_pressure`]).
    pub model_pressure: bool,
    /// Frequency lines: first, last (Hz) and count.
    pub frequency_hz: (f64, f64, usize),
    /// Elements of the cross-section mesh.
    pub elements: usize,
    /// The pressure used for the comparison and the paper table, bar (None
    /// when no pressure's FE succeeded).
    pub reference_bar: Option<f64>,
    /// One entry per pressure, ascending.
    pub points: Vec<PressurePoint>,
    /// One entry per fitted model.
    pub models: Vec<ModelSeries>,
    /// Best model per one-third-octave band at the reference pressure.
    pub best_by_band: Vec<BandWinner>,
    /// The two pre-stress methods at the reference pressure, when asked.
    pub prestress_comparison: Option<PrestressComparison>,
    /// The paper's Tables 2 and 3 for this tread.
    pub paper: PaperValues,
    /// Pressures with status other than `ok`.
    pub failed: usize,
    /// Notes: mesh warnings, the reference pressure used, what was skipped.
    pub notes: Vec<String>,
}

impl StudyResult {
    /// The series of model `name` (`ring`, `plate`, …).
    pub fn model(&self, name: &str) -> Option<&ModelSeries> {
        self.models.iter().find(|m| m.model.name() == name)
    }

    /// The point at the reference pressure.
    pub fn reference(&self) -> Option<&PressurePoint> {
        let r = self.reference_bar?;
        self.points.iter().find(|p| p.pressure_bar == r)
    }

    /// `(pressure_bar, value)` of parameter `key` of model `model` over the
    /// pressures where its fit is `ok` (`estimate`: the procedure estimate).
    pub fn values(&self, model: &str, key: &str, estimate: bool) -> Vec<(f64, f64)> {
        let Some(m) = self.model(model) else {
            return Vec::new();
        };
        let s = if estimate { &m.estimate } else { &m.fitted };
        s.rows
            .iter()
            .filter(|r| r.status == crate::batch::BatchStatus::Ok)
            .filter_map(|r| r.parameters.get(key).map(|v| (r.pressure_bar, *v)))
            .filter(|(_, v)| v.is_finite())
            .collect()
    }

    /// `summary.json` text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("study result serialises")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressures_parse_and_are_checked() {
        assert_eq!(parse_pressures("0, 0.5,2").unwrap(), vec![0.0, 0.5, 2.0]);
        for (bad, says) in [
            ("", "item 1 is empty"),
            ("1,,2", "item 2 is empty"),
            ("1,abc", "item 2 `abc` is not a number"),
            ("1,-2", "between 0 and 100 bar"),
            ("1,200", "between 0 and 100 bar"),
            ("1,nan", "between 0 and 100 bar"),
            ("1,2,1", "pressure 3 repeats"),
        ] {
            let e = parse_pressures(bad).unwrap_err().to_string();
            assert!(e.contains(says), "{bad}: {e}");
            assert!(e.starts_with("pressures"), "{bad}: {e}");
        }
    }

    #[test]
    fn labels_of_pressures() {
        assert_eq!(pressure_label(2.0), "2.0bar");
        assert_eq!(pressure_label(0.5), "0.5bar");
        assert_eq!(pressure_label(0.25), "0.25bar");
        assert_eq!(pressure_label(0.0), "0.0bar");
    }
}
