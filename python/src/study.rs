//! `tyrefit.study`: the paper's pressure study (FE mobility at each
//! inflation pressure, the models fitted to each, trends against pressure),
//! as `tyrefit study` runs it ([`tyrefit::study`]); Ctrl-C stops it between
//! frequency lines.

use std::path::PathBuf;

use pyo3::prelude::*;

use tyrefit::fe::{Method, PrestressMethod};
use tyrefit::frf::parse_grid;
use tyrefit::identify::FitOptions;
use tyrefit::model::ModelKind;
use tyrefit::study::{parse_pressures, StudyProgress, StudyRequest};

use crate::fe::interruptible;
use crate::fit::search_options;
use crate::frf::floats;
use crate::{convert, error, error_msg};
use numpy::{AllowTypeChange, PyArrayLike1};

/// Run the paper's pressure study of a tyre, as `tyrefit study`: at each of
/// `pressures_bar` (a list, or text `"0,1,2"`) the FE mobility about the
/// inflated state (`method` `periodic` or `harmonic`, `grooved`,
/// `frequency_hz` a grid `"LO:HI:STEP"` or an array, `sectors`,
/// `prestress` `linear`/`nonlinear`), then `models` (default ring and
/// plate) fitted to it (`starts`, `seed`, `ambiguity_db` as `fit`), the
/// fitted parameters against pressure with their trends, the model
/// comparison at `reference_bar` and, with `compare_prestress`, the other
/// pre-stress method's level difference there. Everything is written into
/// `out` (summary.json, summary.csv, the plots, index.html, each
/// pressure's fe.csv and fit; `fit_reports=False`: only fit.json except at
/// the reference pressure). `model_pressure=False` fits the ring and beam
/// without their own pressure terms. Returns the `tyrefit.study/1` summary
/// as a dict; `progress(done, total, pressure_bar, stage)` is called after
/// each stage. The GIL is released; Ctrl-C stops the FE sweep between
/// frequency lines (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (
    tyre, pressures_bar, out, *, method = "periodic", grooved = false, frequency_hz = None,
    sectors = None, prestress = None, compare_prestress = false, reference_bar = 2.0,
    models = None, model_pressure = true, fit_reports = true, starts = None, seed = None,
    ambiguity_db = None, progress = None
))]
#[allow(clippy::too_many_arguments)]
pub fn study<'py>(
    py: Python<'py>,
    tyre: &Bound<'py, PyAny>,
    pressures_bar: &Bound<'py, PyAny>,
    out: PathBuf,
    method: &str,
    grooved: bool,
    frequency_hz: Option<&Bound<'py, PyAny>>,
    sectors: Option<usize>,
    prestress: Option<&str>,
    compare_prestress: bool,
    reference_bar: f64,
    models: Option<Vec<String>>,
    model_pressure: bool,
    fit_reports: bool,
    starts: Option<usize>,
    seed: Option<u64>,
    ambiguity_db: Option<f64>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let method = match method.trim().to_ascii_lowercase().as_str() {
        "periodic" => Method::Periodic,
        "harmonic" => Method::Harmonic,
        "full" => Method::Full,
        other => {
            return Err(error_msg(format!(
                "method `{other}`: expected periodic or harmonic"
            )))
        }
    };
    let pressures = parse_pressures(&convert::option_text(pressures_bar, ",", "pressures_bar")?)
        .map_err(error)?;
    let freqs: Vec<f64> = match frequency_hz.filter(|f| !f.is_none()) {
        None => parse_grid("20:2000:4").map_err(error)?,
        Some(f) => match f.extract::<String>() {
            Ok(text) => parse_grid(&text).map_err(error)?,
            Err(_) => {
                let a: PyArrayLike1<'_, f64, AllowTypeChange> = f.extract()?;
                floats(&a)
            }
        },
    };
    let description = convert::tyre(Some(tyre))?;
    let mut req = StudyRequest::new(description, pressures, out)
        .method(method)
        .grooved(grooved)
        .frequency_hz(freqs);
    if let Some(names) = models {
        let mut kinds: Vec<ModelKind> = Vec::new();
        for n in &names {
            let k: ModelKind = n.parse().map_err(error)?;
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
        req = req.models(kinds);
    }
    if let Some(m) = prestress {
        let name = m.trim().to_ascii_lowercase();
        req = req.prestress(PrestressMethod::from_name(&name).ok_or_else(|| {
            error_msg(format!("prestress `{name}`: expected linear or nonlinear"))
        })?);
    }
    req.sectors = sectors;
    req.compare_prestress = compare_prestress;
    req.reference_bar = reference_bar;
    req.model_pressure = model_pressure;
    req.fit_reports = fit_reports;
    req.fit = FitOptions {
        search: search_options(starts, seed, ambiguity_db)?,
        ..FitOptions::default()
    };
    req.command = convert::tyre_label(Some(tyre)).map(|t| format!("tyrefit.study({t:?}, …)"));
    req.check().map_err(error)?;
    let report = |p: &StudyProgress| {
        if let Some(cb) = &progress {
            Python::attach(|py| {
                let args = (p.done, p.total, p.pressure_bar, p.stage.to_string());
                if let Err(e) = cb.call1(py, args) {
                    e.print(py);
                }
            });
        }
    };
    let cancel = req.cancel.clone();
    let result = interruptible(py, &cancel, || req.run(&report))?;
    convert::to_py(py, &result)
}
