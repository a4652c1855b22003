//! One fit session: load the data, fit one model, several or all, regenerate
//! them, and build the `tyrefit.fit/1` documents — the single entry point
//! that `tyrefit fit`, `fit --model all`, `batch` and every other caller use,
//! so that a library caller gets exactly what the command line gets
//! (`docs/identification.md` for the procedures).
//!
//! ```no_run
//! use tyrefit::session::FitRequest;
//! use tyrefit::ModelKind;
//!
//! let result = FitRequest::file("measurements/ring_2.0bar_synthetic.csv")
//!     .tyre_file("measurements/165-70R13.toml")?
//!     .model(ModelKind::Ring)
//!     .run()?;
//! println!("{}", result.fits[0].outcome.parameters["kr_n_m2"]);
//! # Ok::<(), tyrefit::Error>(())
//! ```
//!
//! What a session does, in order:
//! 1. [`Input`]: read the file (its dataset, with the [`LoadOptions`]), or take
//!    the FRF, or the list of natural frequencies;
//! 2. [`Models`]: fit each model ([`crate::identify::fit`]; several in
//!    parallel); with several, a model the tyre description cannot
//!    parametrise, or whose fit fails, is skipped with the reason — unless the
//!    tyre file itself is wrong ([`Error::TyreValue`]), which stops the session;
//! 3. regenerate each fitted model from its parameters;
//! 4. put what the loader had to assume or fix (its warnings) first in every
//!    fit's notes, as `input: …`;
//! 5. build the documents and, with several models on a mobility, the best
//!    model per one-third-octave band.
//!
//! A fit whose optimiser stopped at its iteration limit is a result with
//! [`SessionStatus::NotConverged`], not an error: its parameters are the last
//! iterate, worth looking at. [`FitResult::require_converged`] turns it into
//! [`Error::NotConverged`] for a caller that wants an error (the command line
//! writes and prints the results first, then exits with status 2).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result, Unconverged};
use crate::frf::Frf;
use crate::identify::{self, FitOptions, FitOutcome};
use crate::io::LoadOptions;
use crate::model::{build_model, MobilityModel};
use crate::params::ModelKind;
use crate::report::compare::{best_by_band, BandWinner, SkippedModel};
use crate::report::{fit_json_text, write_fit_report, FitDocument, SourceInfo};
use crate::tyre::TyreDescription;

/// What a session fits.
#[derive(Debug, Clone)]
pub enum Input {
    /// A CSV or UFF58 file.
    File {
        /// The file.
        path: PathBuf,
        /// Dataset index (0-based; None: the first FRF dataset).
        dataset: Option<usize>,
        /// How to read what the file does not say.
        load: LoadOptions,
    },
    /// An FRF already in memory (any quantity; converted to mobility).
    Frf(Box<Frf>),
    /// Natural frequencies in Hz with an optional circumferential order,
    /// instead of a mobility.
    Resonances(Vec<(f64, Option<i64>)>),
}

/// Which models a session fits.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Models {
    /// One model: its failure is the session's error.
    One(ModelKind),
    /// These models (in [`ModelKind::ALL`] order of the list): a model that
    /// fails is skipped with the reason.
    List(Vec<ModelKind>),
    /// Every model, as [`Models::List`] of [`ModelKind::ALL`].
    All,
}

impl Models {
    /// The models, in order.
    pub fn kinds(&self) -> Vec<ModelKind> {
        match self {
            Models::One(k) => vec![*k],
            Models::List(v) => v.clone(),
            Models::All => ModelKind::ALL.to_vec(),
        }
    }
}

/// A fit session's request: the input, the tyre description, the models
/// and the options. Build it with [`FitRequest::file`], [`FitRequest::frf`]
/// or [`FitRequest::resonances`] and the builder methods, then [`FitRequest::run`].
#[derive(Debug, Clone)]
pub struct FitRequest {
    /// The data.
    pub input: Input,
    /// The tyre description (empty when the fit needs none, e.g. the SDOF model).
    pub tyre: TyreDescription,
    /// The models to fit (default: the ring).
    pub models: Models,
    /// Fit options shared by the models.
    pub options: FitOptions,
}

impl FitRequest {
    /// A request for `input`, the ring, no tyre description, default options.
    pub fn new(input: Input) -> Self {
        FitRequest {
            input,
            tyre: TyreDescription::default(),
            models: Models::One(ModelKind::Ring),
            options: FitOptions::default(),
        }
    }

    /// A request for the first FRF dataset of a file.
    pub fn file(path: impl Into<PathBuf>) -> Self {
        FitRequest::new(Input::File {
            path: path.into(),
            dataset: None,
            load: LoadOptions::default(),
        })
    }

    /// A request for an FRF in memory.
    pub fn frf(frf: Frf) -> Self {
        FitRequest::new(Input::Frf(Box::new(frf)))
    }

    /// A request for a list of natural frequencies (Hz, optional order).
    pub fn resonances(list: Vec<(f64, Option<i64>)>) -> Self {
        FitRequest::new(Input::Resonances(list))
    }

    /// Choose the dataset of a file input (no effect on another input).
    pub fn dataset(mut self, index: Option<usize>) -> Self {
        if let Input::File { dataset, .. } = &mut self.input {
            *dataset = index;
        }
        self
    }

    /// How to read a file input that does not say (no effect on another input).
    pub fn load_options(mut self, options: LoadOptions) -> Self {
        if let Input::File { load, .. } = &mut self.input {
            *load = options;
        }
        self
    }

    /// Use this tyre description.
    pub fn tyre(mut self, tyre: TyreDescription) -> Self {
        self.tyre = tyre;
        self
    }

    /// Read the tyre description from a TOML or JSON file.
    pub fn tyre_file(self, path: impl AsRef<Path>) -> Result<Self> {
        let tyre = TyreDescription::load(path.as_ref())?;
        Ok(self.tyre(tyre))
    }

    /// Fit one model.
    pub fn model(mut self, kind: ModelKind) -> Self {
        self.models = Models::One(kind);
        self
    }

    /// Fit these models (failures skipped with the reason).
    pub fn models(mut self, models: Models) -> Self {
        self.models = models;
        self
    }

    /// Use these fit options.
    pub fn options(mut self, options: FitOptions) -> Self {
        self.options = options;
        self
    }

    /// Run the session ([`fit`]).
    pub fn run(&self) -> Result<FitResult> {
        fit(self)
    }
}

/// One fitted model of a session.
#[derive(Clone)]
pub struct ModelFit {
    /// The identification result (its notes begin with the loader's `input:` notes).
    pub outcome: FitOutcome,
    /// The model regenerated from the fitted parameters.
    pub model: Box<dyn MobilityModel>,
    /// Its `tyrefit.fit/1` document.
    pub document: FitDocument,
}

impl std::fmt::Debug for ModelFit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelFit")
            .field("model", &self.outcome.model)
            .field("parameters", &self.outcome.parameters)
            .finish_non_exhaustive()
    }
}

/// Whether every optimiser of a session converged.
#[derive(Debug, Clone, PartialEq)]
pub enum SessionStatus {
    /// Every fit converged (or needed no optimiser).
    Converged,
    /// These fits stopped without converging: their results are the last iterate.
    NotConverged(Vec<Unconverged>),
}

/// Everything a session produced.
#[derive(Debug, Clone)]
pub struct FitResult {
    /// The data read (None for a list of natural frequencies).
    pub frf: Option<Frf>,
    /// Provenance of the data (path, format, SHA-256, dataset, quantity, unit).
    pub source: SourceInfo,
    /// One entry per fitted model, in [`ModelKind::ALL`] order.
    pub fits: Vec<ModelFit>,
    /// The models that were not fitted, with the reason.
    pub skipped: Vec<SkippedModel>,
    /// With several models fitted to a mobility: the best model per
    /// one-third-octave band (else empty).
    pub best_by_band: Vec<BandWinner>,
}

impl FitResult {
    /// The fit of `kind`, if it was fitted.
    pub fn fit_of(&self, kind: ModelKind) -> Option<&ModelFit> {
        self.fits.iter().find(|f| f.outcome.model == kind)
    }

    /// The fits whose optimiser did not converge.
    pub fn unconverged(&self) -> Vec<Unconverged> {
        self.fits
            .iter()
            .map(|f| &f.outcome)
            .filter(|o| !o.convergence.converged)
            .map(|o| Unconverged {
                model: o.model,
                reason: o.convergence.reason.clone(),
                iterations: o.convergence.iterations,
            })
            .collect()
    }

    /// Whether every optimiser converged.
    pub fn status(&self) -> SessionStatus {
        let bad = self.unconverged();
        if bad.is_empty() {
            SessionStatus::Converged
        } else {
            SessionStatus::NotConverged(bad)
        }
    }

    /// [`Error::NotConverged`] (naming the data file) when a fit did not converge.
    pub fn require_converged(&self) -> Result<()> {
        match self.status() {
            SessionStatus::Converged => Ok(()),
            SessionStatus::NotConverged(fits) => Err(Error::NotConverged {
                input: self.source.path.clone(),
                fits,
            }),
        }
    }

    /// The skipped models as (model, reason) pairs.
    pub fn skipped_pairs(&self) -> Vec<(ModelKind, String)> {
        self.skipped
            .iter()
            .map(|s| (s.model, s.reason.clone()))
            .collect()
    }

    /// The `fit.json` text: the one document of a single fit, else the
    /// collection with `fits`, `skipped` and `best_by_band`.
    pub fn to_json(&self) -> String {
        fit_json_text(
            self.fits.iter().map(|f| f.document.clone()).collect(),
            &self.source,
            &self.skipped_pairs(),
            self.best_by_band.clone(),
        )
    }

    /// Write the report (`fit.json`, `curves.csv`, `report.html`,
    /// `level.svg`) into `dir` ([`crate::report::write_fit_report`]).
    pub fn write_report(&self, dir: &Path) -> Result<()> {
        let fits: Vec<Fitted> = self
            .fits
            .iter()
            .map(|f| (f.outcome.clone(), f.model.clone()))
            .collect();
        write_fit_report(
            dir,
            self.frf.as_ref(),
            &fits,
            &self.source,
            &self.skipped_pairs(),
        )
    }
}

/// The data of a session: the FRF (None for resonances) and its provenance;
/// the options get the list of natural frequencies of a resonance input.
fn load(input: &Input, options: &mut FitOptions) -> Result<(Option<Frf>, SourceInfo)> {
    match input {
        Input::File {
            path,
            dataset,
            load,
        } => {
            let frf = crate::io::load(path, *dataset, load)?;
            let source = SourceInfo::from_frf(&frf)?;
            Ok((Some(frf), source))
        }
        Input::Frf(frf) => Ok((Some(frf.as_ref().clone()), SourceInfo::from_frf(frf)?)),
        Input::Resonances(list) => {
            options.resonances_hz = Some(list.clone());
            Ok((
                None,
                SourceInfo {
                    format: Some("resonances".into()),
                    ..SourceInfo::default()
                },
            ))
        }
    }
}

/// A fit outcome with the model regenerated from it.
type Fitted = (FitOutcome, Box<dyn MobilityModel>);

/// Fit one model and regenerate it.
fn fit_one(
    kind: ModelKind,
    frf: Option<&Frf>,
    tyre: &TyreDescription,
    options: &FitOptions,
) -> Result<Fitted> {
    let outcome = identify::fit(kind, frf, tyre, options)?;
    let model = build_model(kind, &outcome.parameters, &options.model_options)?;
    Ok((outcome, model))
}

/// Fit several models in parallel: the fits in the order of `kinds`, and
/// the failed ones with the reason. An error located in the tyre file
/// itself (a value out of range, an unknown key) is returned instead: the
/// description is wrong, not the model unfit.
fn fit_several(
    kinds: &[ModelKind],
    frf: Option<&Frf>,
    tyre: &TyreDescription,
    options: &FitOptions,
) -> Result<(Vec<Fitted>, Vec<SkippedModel>)> {
    use rayon::prelude::*;
    let results: Vec<(ModelKind, Result<_>)> = kinds
        .par_iter()
        .map(|&kind| (kind, fit_one(kind, frf, tyre, options)))
        .collect();
    let mut fits = Vec::new();
    let mut failed = Vec::new();
    for (kind, r) in results {
        match r {
            Ok(f) => fits.push(f),
            Err(e) => failed.push((kind, e)),
        }
    }
    let tyre_file = tyre.label();
    if let Some(i) = failed
        .iter()
        .position(|(_, e)| matches!(e, Error::TyreValue { path, .. } if *path == tyre_file))
    {
        return Err(failed.swap_remove(i).1);
    }
    let skipped = failed
        .into_iter()
        .map(|(model, e)| SkippedModel {
            model,
            reason: e.to_string(),
        })
        .collect();
    Ok((fits, skipped))
}

/// Run a fit session (see the module documentation for the steps).
///
/// Errors: the input cannot be read; the options are invalid
/// ([`FitOptions::check`]); the one model asked for cannot be fitted (the
/// error names the data file); with several models, none could be fitted
/// ([`Error::NoModelFitted`]) or the tyre file has a wrong value.
pub fn fit(request: &FitRequest) -> Result<FitResult> {
    let mut options = request.options.clone();
    if options.resonances_hz.is_some() && !matches!(request.input, Input::Resonances(_)) {
        return Err(Error::InvalidOption {
            option: "resonances",
            value: None,
            why: "give either data or a list of natural frequencies, not both".into(),
        });
    }
    options.check()?;
    let (frf, source) = load(&request.input, &mut options)?;
    let input_path = source.path.clone();
    let (fits, skipped) = match &request.models {
        Models::One(kind) => {
            let f = fit_one(*kind, frf.as_ref(), &request.tyre, &options)
                .map_err(|e| e.with_input_opt(input_path.as_deref()))?;
            (vec![f], Vec::new())
        }
        several => fit_several(&several.kinds(), frf.as_ref(), &request.tyre, &options)?,
    };
    if fits.is_empty() {
        return Err(Error::NoModelFitted {
            skipped: skipped.into_iter().map(|s| (s.model, s.reason)).collect(),
        });
    }
    // What the loader had to warn about (an overriding unit, a dropped 0 Hz
    // line, an assumed unit) belongs with the result, in every fit's notes.
    let input_notes: Vec<String> = frf
        .iter()
        .flat_map(|f| f.metadata().warnings.iter())
        .map(|w| format!("input: {w}"))
        .collect();
    let fits: Vec<ModelFit> = fits
        .into_iter()
        .map(|(mut outcome, model)| {
            outcome.notes.splice(0..0, input_notes.iter().cloned());
            let document = FitDocument::new(&outcome, source.clone());
            ModelFit {
                outcome,
                model,
                document,
            }
        })
        .collect();
    let best_by_band = match &frf {
        Some(f) if fits.len() > 1 => match f.mobility() {
            Ok(y) => {
                let models: Vec<&dyn MobilityModel> =
                    fits.iter().map(|f| f.model.as_ref()).collect();
                best_by_band(&y, &models)
            }
            Err(_) => Vec::new(),
        },
        _ => Vec::new(),
    };
    Ok(FitResult {
        frf,
        source,
        fits,
        skipped,
        best_by_band,
    })
}
