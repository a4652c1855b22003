//! `tyrefit.fit`, `tyrefit.FitResult` (one fitted model) and
//! `tyrefit.FitCollection` (several models fitted to the same data, with the
//! best model per one-third-octave band).

use std::path::PathBuf;
use std::sync::Arc;

use num_complex::Complex64;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyType};
use serde::{Deserialize, Serialize};

use tyrefit::error::Error;
use tyrefit::frf::{parse_band, parse_band_named};
use tyrefit::identify::search::SearchOptions;
use tyrefit::identify::{
    parse_free, parse_orders, parse_resonance_list, FitOptions, FitOutcome, NamedEstimate,
};
use tyrefit::io::LoadOptions;
use tyrefit::model::{build_model, ModelKind, ModelOptions};
use tyrefit::report::compare::{BandWinner, SkippedModel};
use tyrefit::report::{FitDocument, SourceInfo};
use tyrefit::session::{self, FitRequest, Input, ModelFit, Models};

use crate::frf::{floats, Frf};
use crate::{convert, detached, error, error_msg};

/// The model(s) of a `model` argument: a name, `all`, or a list of names.
fn models(obj: &Bound<'_, PyAny>) -> PyResult<Models> {
    if let Ok(name) = obj.extract::<String>() {
        if name.trim().eq_ignore_ascii_case("all") {
            return Ok(Models::All);
        }
        return Ok(Models::One(name.parse().map_err(error)?));
    }
    let names: Vec<String> = obj
        .extract()
        .map_err(|_| error_msg("model: expected a model name, \"all\" or a list of names"))?;
    let kinds: Vec<ModelKind> = names
        .iter()
        .map(|n| n.parse().map_err(error))
        .collect::<PyResult<_>>()?;
    if kinds.is_empty() {
        return Err(error_msg("model: no model given"));
    }
    let list: Vec<ModelKind> = ModelKind::ALL
        .iter()
        .copied()
        .filter(|k| kinds.contains(k))
        .collect();
    Ok(Models::List(list))
}

/// The fit options of the keyword arguments, parsed as the command line
/// parses its flags (the same messages).
#[allow(clippy::too_many_arguments)]
pub fn fit_options(
    band: Option<&Bound<'_, PyAny>>,
    free: Option<&Bound<'_, PyAny>>,
    orders: Option<&Bound<'_, PyAny>>,
    refine: bool,
    high_band: Option<&Bound<'_, PyAny>>,
    bx_by_ratio: f64,
    prominence_db: f64,
    radial_share_threshold: f64,
    search: SearchOptions,
    receiver_theta_rad: Option<f64>,
    resonances_from: Option<&str>,
) -> PyResult<FitOptions> {
    let text = |o: Option<&Bound<'_, PyAny>>, sep: &str, name: &str| -> PyResult<Option<String>> {
        o.filter(|o| !o.is_none())
            .map(|o| convert::option_text(o, sep, name))
            .transpose()
    };
    let options = FitOptions {
        band_hz: text(band, ":", "band")?
            .as_deref()
            .map(parse_band)
            .transpose()
            .map_err(error)?,
        orders: text(orders, ",", "orders")?
            .as_deref()
            .map(parse_orders)
            .transpose()
            .map_err(error)?,
        free: text(free, ",", "free")?
            .as_deref()
            .map(parse_free)
            .transpose()
            .map_err(error)?,
        refine,
        high_band_hz: text(high_band, ":", "high_band")?
            .as_deref()
            .map(|t| parse_band_named(t, "high_band"))
            .transpose()
            .map_err(error)?,
        bx_by_ratio,
        prominence_db,
        radial_share_threshold,
        search,
        receiver_theta_rad,
        resonance_source: resonances_from
            .map(str::parse)
            .transpose()
            .map_err(error)?
            .unwrap_or_default(),
        ..FitOptions::default()
    };
    options.check().map_err(error)?;
    Ok(options)
}

/// The global stage's options (`starts`, `seed`, `ambiguity_db`; None: the
/// command line's defaults), checked as `tyrefit fit` checks `--starts`,
/// `--seed` and `--ambiguity-db` (docs/identification.md).
pub fn search_options(
    starts: Option<usize>,
    seed: Option<u64>,
    ambiguity_db: Option<f64>,
) -> PyResult<SearchOptions> {
    let defaults = SearchOptions::default();
    let options = SearchOptions {
        starts: starts.unwrap_or(defaults.starts),
        seed: seed.unwrap_or(defaults.seed),
        ambiguity_db: ambiguity_db.unwrap_or(defaults.ambiguity_db),
    };
    options.validate().map_err(error)?;
    Ok(options)
}

/// Identify a model's parameters, as `tyrefit fit`; one model gives a
/// :class:`FitResult`, `"all"` or a list a :class:`FitCollection`.
///
/// `data`: a CSV/UFF file (`dataset`, `quantity`, `unit` as
/// `load`) or an :class:`Frf`; or `resonances=[114, (137, 2), …]`
/// (natural frequencies, optionally with their order) instead. `tyre`: a
/// tyre file or a dict of its sections (needed by all but the SDOF).
/// Options as the command line's flags: `band` (`(20, 400)` or
/// `"20:400"`), `free`, `orders`, `refine` (False: `--no-refine`),
/// `high_band`, `bx_by_ratio`, `prominence_db`,
/// `radial_share_threshold`; the global stage's `starts` (default 32),
/// `seed` (1) and `ambiguity_db` (0.1); `resonances_from` (`auto`,
/// `poles` or `peaks`: where the first stage takes the resonances from);
/// `receiver_theta_rad` (the
/// response's angle from the drive, 0 for the driving point; default what
/// the data file says, else the tyre's `[rig] receiver_theta_rad`);
/// `pressure_bar` sets the tyre's inflation pressure as `tyrefit batch`
/// does. The GIL is released during the fit.
#[pyfunction]
#[pyo3(signature = (
    model, data = None, tyre = None, *, band = None, free = None, orders = None,
    refine = true, resonances = None, high_band = None, bx_by_ratio = 2.0,
    prominence_db = 1.0, radial_share_threshold = 0.3, dataset = None,
    quantity = None, unit = None, pressure_bar = None, starts = None, seed = None,
    ambiguity_db = None, receiver_theta_rad = None, resonances_from = None
))]
#[allow(clippy::too_many_arguments)]
pub fn fit(
    py: Python<'_>,
    model: &Bound<'_, PyAny>,
    data: Option<&Bound<'_, PyAny>>,
    tyre: Option<&Bound<'_, PyAny>>,
    band: Option<&Bound<'_, PyAny>>,
    free: Option<&Bound<'_, PyAny>>,
    orders: Option<&Bound<'_, PyAny>>,
    refine: bool,
    resonances: Option<&Bound<'_, PyAny>>,
    high_band: Option<&Bound<'_, PyAny>>,
    bx_by_ratio: f64,
    prominence_db: f64,
    radial_share_threshold: f64,
    dataset: Option<usize>,
    quantity: Option<&str>,
    unit: Option<String>,
    pressure_bar: Option<f64>,
    starts: Option<usize>,
    seed: Option<u64>,
    ambiguity_db: Option<f64>,
    receiver_theta_rad: Option<f64>,
    resonances_from: Option<&str>,
) -> PyResult<Py<PyAny>> {
    let models = models(model)?;
    let options = fit_options(
        band,
        free,
        orders,
        refine,
        high_band,
        bx_by_ratio,
        prominence_db,
        radial_share_threshold,
        search_options(starts, seed, ambiguity_db)?,
        receiver_theta_rad,
        resonances_from,
    )?;
    let tyre_given = tyre.is_some_and(|t| !t.is_none());
    let mut tyre = convert::tyre(tyre)?;
    if let Some(p) = pressure_bar {
        if !(p.is_finite() && (0.0..=100.0).contains(&p)) {
            return Err(error_msg(format!(
                "pressure_bar {p}: a gauge pressure between 0 and 100 bar"
            )));
        }
        // as `tyrefit batch` sets each file's pressure
        for kind in models.kinds() {
            tyre = tyrefit::batch::tyre_at_pressure(&tyre, kind, p * tyrefit::batch::PA_PER_BAR);
        }
    }
    let data = data.filter(|d| !d.is_none());
    let resonances = resonances.filter(|r| !r.is_none());
    let input = match (data, resonances) {
        (Some(_), Some(_)) => {
            return Err(error_msg(
                "give either data (a file or an Frf) or resonances, not both",
            ))
        }
        (None, Some(r)) => Input::Resonances(
            parse_resonance_list(&convert::option_text(r, ",", "resonances")?).map_err(error)?,
        ),
        (None, None) => {
            return Err(error_msg(
                "give data to fit (a CSV/UFF file or an Frf), or resonances=[f1, f2, …]",
            ))
        }
        (Some(d), None) => {
            if let Ok(f) = d.extract::<PyRef<'_, Frf>>() {
                Input::Frf(Box::new(f.inner.clone()))
            } else {
                let path: PathBuf = d
                    .extract()
                    .map_err(|_| error_msg("data: expected a path to a CSV/UFF file or an Frf"))?;
                Input::File {
                    path,
                    dataset,
                    load: LoadOptions {
                        quantity: quantity.map(crate::frf::quantity).transpose()?,
                        unit,
                    },
                }
            }
        }
    };
    let model_options = options.model_options.clone();
    let request = FitRequest {
        input,
        tyre,
        models: models.clone(),
        options,
    };
    let result = py
        .detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| request.run())))
        .map_err(|p| error_msg(format!("internal error: {}", crate::panic_message(p))))?;
    let result = result.map_err(|e| match (&e, &models) {
        (Error::NotInTyre { model, .. }, Models::One(_))
            if !tyre_given && *model != ModelKind::Sdof =>
        {
            error_msg(format!(
                "the {model} model needs a tyre description: give tyre= (a tyre file or a dict of its sections) ({e})"
            ))
        }
        _ => error(e),
    })?;
    let session = Arc::new(result);
    Ok(match models {
        Models::One(_) => Bound::new(
            py,
            FitResult {
                session,
                index: 0,
                model_options,
            },
        )?
        .into_any()
        .unbind(),
        _ => Bound::new(
            py,
            FitCollection {
                session,
                model_options,
            },
        )?
        .into_any()
        .unbind(),
    })
}

/// What pickling keeps of a session: enough to rebuild it exactly.
#[derive(Serialize, Deserialize)]
struct State {
    frf: Option<tyrefit::Frf>,
    source: SourceInfo,
    documents: Vec<FitDocument>,
    skipped: Vec<SkippedModel>,
    best_by_band: Vec<BandWinner>,
    model_options: ModelOptions,
    index: usize,
}

/// The outcome a `tyrefit.fit/1` document records (its inverse of
/// [`FitDocument::new`]).
fn outcome(doc: &FitDocument) -> FitOutcome {
    let estimate = match (&doc.resonance_estimate, &doc.procedure_estimate) {
        (Some(p), _) => Some(NamedEstimate {
            name: "resonance_estimate".into(),
            parameters: p.clone(),
        }),
        (None, Some(p)) => Some(NamedEstimate {
            name: "procedure_estimate".into(),
            parameters: p.clone(),
        }),
        (None, None) => None,
    };
    FitOutcome {
        model: doc.model,
        parameters: doc.parameters.clone(),
        free: doc.free.clone(),
        std_error: doc.std_error.clone(),
        condition_number: doc.condition_number,
        undetermined: doc.undetermined.clone(),
        given: doc.given.clone(),
        resonances: doc.resonances.clone(),
        estimate,
        residuals: doc.residuals.clone(),
        convergence: doc.convergence.clone(),
        steps: doc.steps.clone(),
        notes: doc.notes.clone(),
        search: doc.search.clone(),
    }
}

fn state_of(
    session: &session::FitResult,
    options: &ModelOptions,
    index: usize,
) -> PyResult<String> {
    let state = State {
        frf: session.frf.clone(),
        source: session.source.clone(),
        documents: session.fits.iter().map(|f| f.document.clone()).collect(),
        skipped: session.skipped.clone(),
        best_by_band: session.best_by_band.clone(),
        model_options: options.clone(),
        index,
    };
    serde_json::to_string(&state).map_err(|e| error_msg(format!("internal error: JSON: {e}")))
}

fn session_of(text: &str) -> PyResult<(session::FitResult, ModelOptions, usize)> {
    let s: State =
        serde_json::from_str(text).map_err(|e| error_msg(format!("FitResult state: {e}")))?;
    let fits = s
        .documents
        .into_iter()
        .map(|document| {
            let outcome = outcome(&document);
            let model = build_model(outcome.model, &outcome.parameters, &s.model_options)?;
            Ok(ModelFit {
                outcome,
                model,
                document,
            })
        })
        .collect::<tyrefit::Result<Vec<_>>>()
        .map_err(error)?;
    Ok((
        session::FitResult {
            frf: s.frf,
            source: s.source,
            fits,
            skipped: s.skipped,
            best_by_band: s.best_by_band,
        },
        s.model_options,
        s.index,
    ))
}

/// One model fitted to the data.
#[pyclass(module = "tyrefit", name = "FitResult", frozen)]
pub struct FitResult {
    session: Arc<session::FitResult>,
    index: usize,
    model_options: ModelOptions,
}

impl FitResult {
    fn fit(&self) -> &ModelFit {
        &self.session.fits[self.index]
    }

    /// The session behind this result (for the batch summary).
    pub fn session(&self) -> &session::FitResult {
        &self.session
    }

    /// The fitted model's outcome.
    pub fn outcome(&self) -> &FitOutcome {
        &self.fit().outcome
    }
}

/// Model mobility on frequencies given from Python (finite, ≥ 0).
fn model_mobility(
    py: Python<'_>,
    model: &dyn tyrefit::model::MobilityModel,
    frequency_hz: PyArrayLike1<'_, f64, AllowTypeChange>,
) -> PyResult<Vec<Complex64>> {
    let f = floats(&frequency_hz);
    if let Some(i) = f.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(error_msg(format!(
            "frequency_hz: point {}: {} Hz is not a finite non-negative number",
            i + 1,
            f[i]
        )));
    }
    detached(py, || Ok(model.mobility(&f)))
}

#[pymethods]
impl FitResult {
    /// The model's name (`ring`, `plate`, `timoshenko`, `sdof`).
    #[getter]
    fn model(&self) -> &'static str {
        self.outcome().model.name()
    }

    /// Every parameter of the fitted model, SI units, by key.
    #[getter]
    fn parameters(&self) -> std::collections::BTreeMap<String, f64> {
        self.outcome().parameters.clone()
    }

    /// Standard errors of the identified parameters (NaN where not computable).
    #[getter]
    fn std_error(&self) -> std::collections::BTreeMap<String, f64> {
        self.outcome().std_error.clone()
    }

    /// How each parameter was obtained: `fitted`, `fitted, σ > 100 %`,
    /// `from step`, `undetermined`, `ambiguous` (see `ambiguous` and
    /// `search`), `given`, `derived` or `held` (as the command line's table).
    #[getter]
    fn status(&self) -> std::collections::BTreeMap<String, &'static str> {
        let o = self.outcome();
        o.parameters
            .keys()
            .map(|k| (k.clone(), o.parameter_status(k)))
            .collect()
    }

    /// The global stage's record (the `search` block of `fit.json`): starts,
    /// seed, ambiguity_db, named_starts, scored, refined, polished,
    /// best_start, the distinct minima best first (rms_db, cost, parameters,
    /// starts, from, converged), ambiguous (key, range, minima), at_bound
    /// (key, value, bound) and noise_floor_db; None when no whole-curve stage
    /// ran (e.g. `refine=False`, or a fit to natural frequencies).
    #[getter]
    fn search<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.outcome().search)
    }

    /// The parameters the global search found ambiguous (another minimum
    /// within `ambiguity_db` dB rms of the best puts them more than 10 %
    /// away), by key, with the range `(low, high)` of their values among the
    /// equally good minima, SI; empty when there are none.
    #[getter]
    fn ambiguous(&self) -> std::collections::BTreeMap<String, (f64, f64)> {
        self.outcome()
            .search
            .iter()
            .flat_map(|s| s.ambiguous.iter())
            .map(|a| (a.key.clone(), a.range))
            .collect()
    }

    /// The identified parameters.
    #[getter]
    fn free(&self) -> Vec<String> {
        self.outcome().free.clone()
    }

    /// The free parameters the data do not determine.
    #[getter]
    fn undetermined(&self) -> Vec<String> {
        self.outcome().undetermined.clone()
    }

    /// Measured resonances matched to model modes (dicts: measured_hz,
    /// model_hz, order, lateral_order, branch, loss_factor).
    #[getter]
    fn resonances<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.outcome().resonances)
    }

    /// Level residuals over the fit band (rms_db, max_abs_db, frac, points,
    /// band_hz, third_octave), or None.
    #[getter]
    fn residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.outcome().residuals)
    }

    /// Remarks (the loader's warnings first, as `input: …`).
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.outcome().notes.clone()
    }

    /// The optimiser's status (converged, iterations, reason, cost).
    #[getter]
    fn convergence<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.outcome().convergence)
    }

    /// Whether the optimiser converged (else the parameters are its last iterate).
    #[getter]
    fn converged(&self) -> bool {
        self.outcome().convergence.converged
    }

    /// Provenance of the data (path, format, sha256, dataset, quantity, unit).
    #[getter]
    fn source<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.session.source)
    }

    /// The data fitted (as read, before conversion to mobility), or None for
    /// a list of natural frequencies.
    #[getter]
    fn data(&self) -> Option<Frf> {
        self.session.frf.clone().map(|inner| Frf { inner })
    }

    /// The fitted model's mobility (complex128, m/(N s)) at `frequency_hz`.
    fn mobility<'py>(
        &self,
        py: Python<'py>,
        frequency_hz: PyArrayLike1<'_, f64, AllowTypeChange>,
    ) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
        let y = model_mobility(py, self.fit().model.as_ref(), frequency_hz)?;
        Ok(PyArray1::from_vec(py, y))
    }

    /// The `tyrefit.fit/1` document, as `tyrefit fit --json` writes it (without
    /// the final newline).
    fn to_json(&self) -> String {
        if self.session.fits.len() == 1 {
            self.session.to_json()
        } else {
            self.fit().document.to_json()
        }
    }

    /// The document as a dict.
    fn document<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.fit().document)
    }

    /// Write the report (fit.json, curves.csv, report.html, level.svg) into `dir`.
    fn write_report(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        let session = self.session.clone();
        let index = self.index;
        detached(py, move || {
            if session.fits.len() == 1 {
                session.write_report(&dir)
            } else {
                let one = session::FitResult {
                    frf: session.frf.clone(),
                    source: session.source.clone(),
                    fits: vec![session.fits[index].clone()],
                    skipped: Vec::new(),
                    best_by_band: Vec::new(),
                };
                one.write_report(&dir)
            }
        })
    }

    /// Raise TyrefitError when the optimiser did not converge.
    fn require_converged(&self) -> PyResult<()> {
        let o = self.outcome();
        if o.convergence.converged {
            return Ok(());
        }
        Err(error(Error::NotConverged {
            input: self.session.source.path.clone(),
            fits: vec![tyrefit::error::Unconverged {
                model: o.model,
                reason: o.convergence.reason.clone(),
                iterations: o.convergence.iterations,
            }],
        }))
    }

    fn __repr__(&self) -> String {
        let o = self.outcome();
        let free: Vec<String> = o
            .free
            .iter()
            .map(|k| {
                format!(
                    "{k}={:.6e}",
                    o.parameters.get(k).copied().unwrap_or(f64::NAN)
                )
            })
            .collect();
        format!(
            "FitResult({}, {}{})",
            o.model,
            free.join(", "),
            o.residuals
                .as_ref()
                .map(|r| format!(", rms {:.2} dB", r.rms_db))
                .unwrap_or_default()
        )
    }

    /// Pickling (multiprocessing, Dask): the session's documents and data.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let me = slf.get();
        let state = state_of(&me.session, &me.model_options, me.index)?;
        Ok((slf.get_type().getattr("_from_state")?, (state,)))
    }

    /// Rebuild from [`FitResult::__reduce__`]'s state.
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, PyType>, state: &str) -> PyResult<FitResult> {
        let (session, model_options, index) = session_of(state)?;
        if index >= session.fits.len() {
            return Err(error_msg("FitResult state: index out of range"));
        }
        Ok(FitResult {
            session: Arc::new(session),
            index,
            model_options,
        })
    }
}

/// Several models fitted to the same data: a mapping from model name to
/// [`FitResult`], with the skipped models and the best model per band.
#[pyclass(module = "tyrefit", name = "FitCollection", frozen)]
pub struct FitCollection {
    session: Arc<session::FitResult>,
    model_options: ModelOptions,
}

impl FitCollection {
    fn result(&self, index: usize) -> FitResult {
        FitResult {
            session: self.session.clone(),
            index,
            model_options: self.model_options.clone(),
        }
    }

    fn names(&self) -> Vec<&'static str> {
        self.session
            .fits
            .iter()
            .map(|f| f.outcome.model.name())
            .collect()
    }
}

#[pymethods]
impl FitCollection {
    /// The fitted models by name.
    #[getter]
    fn fits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (i, name) in self.names().into_iter().enumerate() {
            d.set_item(name, Bound::new(py, self.result(i))?)?;
        }
        Ok(d)
    }

    /// The models that were not fitted, with the reason.
    #[getter]
    fn skipped(&self) -> std::collections::BTreeMap<String, String> {
        self.session
            .skipped
            .iter()
            .map(|s| (s.model.name().to_string(), s.reason.clone()))
            .collect()
    }

    /// The best model per one-third-octave band (dicts: centre_hz, nominal_hz,
    /// lo_hz, hi_hz, points, best, best_any, rms_db, within_validity).
    #[getter]
    fn best_by_band<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.session.best_by_band)
    }

    /// The data fitted, or None for a list of natural frequencies.
    #[getter]
    fn data(&self) -> Option<Frf> {
        self.session.frf.clone().map(|inner| Frf { inner })
    }

    /// Whether every optimiser converged.
    #[getter]
    fn converged(&self) -> bool {
        self.session.unconverged().is_empty()
    }

    /// Raise TyrefitError naming the models whose optimiser did not converge.
    fn require_converged(&self) -> PyResult<()> {
        self.session.require_converged().map_err(error)
    }

    /// The `fit.json` text of `tyrefit fit --model all` (without the final newline).
    fn to_json(&self) -> String {
        self.session.to_json()
    }

    /// Write the report (fit.json, curves.csv, report.html, level.svg) into `dir`.
    fn write_report(&self, py: Python<'_>, dir: PathBuf) -> PyResult<()> {
        let session = self.session.clone();
        detached(py, move || session.write_report(&dir))
    }

    /// The names of the fitted models, in the command line's order.
    fn keys(&self) -> Vec<&'static str> {
        self.names()
    }

    /// The fitted models' results, in the order of `keys()`.
    fn values(&self, py: Python<'_>) -> PyResult<Vec<Py<FitResult>>> {
        (0..self.session.fits.len())
            .map(|i| Py::new(py, self.result(i)))
            .collect()
    }

    /// `(name, FitResult)` pairs, in the order of `keys()`.
    fn items(&self, py: Python<'_>) -> PyResult<Vec<(&'static str, Py<FitResult>)>> {
        self.names()
            .into_iter()
            .enumerate()
            .map(|(i, n)| Ok((n, Py::new(py, self.result(i))?)))
            .collect()
    }

    fn __getitem__(&self, name: &str) -> PyResult<FitResult> {
        self.names()
            .iter()
            .position(|n| n.eq_ignore_ascii_case(name.trim()))
            .map(|i| self.result(i))
            .ok_or_else(|| {
                let why = self
                    .session
                    .skipped
                    .iter()
                    .find(|s| s.model.name().eq_ignore_ascii_case(name.trim()))
                    .map(|s| format!("{name}: skipped: {}", s.reason))
                    .unwrap_or_else(|| format!("{name}: not fitted"));
                PyKeyError::new_err(why)
            })
    }

    fn __contains__(&self, name: &str) -> bool {
        self.names()
            .iter()
            .any(|n| n.eq_ignore_ascii_case(name.trim()))
    }

    fn __len__(&self) -> usize {
        self.session.fits.len()
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        PyList::new(py, self.names())?.call_method0("__iter__")
    }

    fn __repr__(&self) -> String {
        format!(
            "FitCollection(fits: {}; skipped: {})",
            self.names().join(", "),
            self.session
                .skipped
                .iter()
                .map(|s| s.model.name())
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    /// Pickling (multiprocessing, Dask).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let me = slf.get();
        let state = state_of(&me.session, &me.model_options, 0)?;
        Ok((slf.get_type().getattr("_from_state")?, (state,)))
    }

    /// Rebuild from [`FitCollection::__reduce__`]'s state.
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, PyType>, state: &str) -> PyResult<FitCollection> {
        let (session, model_options, _) = session_of(state)?;
        Ok(FitCollection {
            session: Arc::new(session),
            model_options,
        })
    }
}
