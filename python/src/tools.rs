//! `tyrefit.simulate`, `tyrefit.modes`, `tyrefit.resonances`,
//! `tyrefit.batch` and `tyrefit.summarize`.

use std::path::PathBuf;

use num_complex::Complex64;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyString;

use tyrefit::batch::{self as libbatch, BatchEntry, BatchSettings};
use tyrefit::frf::{parse_band, Quantity};
use tyrefit::identify::resonances::{find_peaks, PeakSettings};
use tyrefit::io::LoadOptions;
use tyrefit::model::timoshenko::{fd_nodes_problem, Method};
use tyrefit::model::{build_model, ModelKind, ModelOptions, Parameters};

use crate::fit::{fit_options, search_options, FitResult};
use crate::frf::{floats, frf_or_path};
use crate::{convert, detached, error, error_msg};

/// The model and parameters of a `(model, parameters)` pair: a dict of
/// parameters (the model by name), or a FitResult (its model and parameters).
fn model_parameters(
    model: Option<&str>,
    parameters: &Bound<'_, PyAny>,
) -> PyResult<(ModelKind, Parameters)> {
    let named: Option<ModelKind> = model.map(|m| m.parse().map_err(error)).transpose()?;
    if let Ok(r) = parameters.extract::<PyRef<'_, FitResult>>() {
        let o = r.outcome();
        if let Some(k) = named {
            if k != o.model {
                return Err(error_msg(format!(
                    "model {k}, but the FitResult holds {} parameters",
                    o.model
                )));
            }
        }
        return Ok((o.model, o.parameters.clone()));
    }
    let p: Parameters = parameters.extract().map_err(|_| {
        error_msg(
            "parameters: expected a dict of parameter values by key (SI units) or a FitResult",
        )
    })?;
    let Some(kind) = named else {
        return Err(error_msg("model: give the model of these parameters"));
    };
    if let Some((k, v)) = p.iter().find(|(_, v)| !v.is_finite()) {
        return Err(error(tyrefit::Error::parameter(
            k.clone(),
            format!("value {v} is not finite"),
        )));
    }
    Ok((kind, p))
}

/// The model options of `method`, `nodes`, `max_harmonic`, `tolerance`,
/// checked as `tyrefit simulate` checks its flags (`dense`: the FD methods
/// build dense matrices, whose size `simulate` limits).
fn model_options(
    kind: ModelKind,
    method: &str,
    nodes: usize,
    max_harmonic: Option<usize>,
    tolerance: Option<f64>,
    dense: bool,
) -> PyResult<ModelOptions> {
    let m = Method::parse(method).map_err(error)?;
    if kind != ModelKind::Timoshenko && m != Method::Harmonic {
        return Err(error_msg(format!(
            "method {method}: only the timoshenko model has finite-difference methods"
        )));
    }
    if m != Method::Harmonic {
        if nodes < 6 {
            return Err(error_msg(format!(
                "nodes {nodes}: the finite-difference beam needs at least 6 nodes"
            )));
        }
        if dense {
            if let Some(why) = fd_nodes_problem(nodes, m) {
                return Err(error_msg(format!("nodes {why}")));
            }
        }
    }
    let mut options = ModelOptions {
        max_harmonic,
        method: m,
        nodes,
        ..ModelOptions::default()
    };
    if let Some(t) = tolerance {
        if !(t.is_finite() && t > 0.0 && t < 1.0) {
            return Err(error_msg(format!(
                "tolerance {t}: a relative tolerance in (0, 1), e.g. 1e-8"
            )));
        }
        options.tolerance = t;
    }
    Ok(options)
}

/// Put the receiver `theta` rad from the drive, as `tyrefit simulate
/// --receiver-theta-rad` does: the ring's and beam's `receiver_theta_rad`,
/// the plate's `x_m = x0_m + θ lx_m/2π` (docs/ring.md, docs/plate.md).
fn place_receiver(kind: ModelKind, params: &mut Parameters, theta: f64) -> PyResult<()> {
    use tyrefit::params::keys::{LX_M, RECEIVER_THETA_RAD, X0_M, X_M};
    if !theta.is_finite() {
        return Err(error_msg(format!(
            "receiver_theta_rad {theta}: expected a finite angle in rad"
        )));
    }
    match kind {
        ModelKind::Ring | ModelKind::Timoshenko => {
            params.insert(RECEIVER_THETA_RAD.into(), theta);
        }
        ModelKind::Plate => {
            let lx = params.get(LX_M).copied().ok_or_else(|| {
                error_msg("receiver_theta_rad: the plate has no lx_m to place the receiver on")
            })?;
            let x0 = params.get(X0_M).copied().unwrap_or(0.0);
            params.insert(X_M.into(), x0 + theta * lx / (2.0 * std::f64::consts::PI));
        }
        ModelKind::Sdof => {
            return Err(error_msg(
                "receiver_theta_rad: the sdof model has no receiver position",
            ))
        }
    }
    Ok(())
}

/// A model's mobility (or accelerance, receptance) at `frequency_hz`
/// (complex128, same shape), as `tyrefit simulate`: `parameters` a dict
/// (SI, by key; give `model`) or a :class:`FitResult` (`model` may be
/// None). `method`/`nodes`: the Timoshenko beam's `fd`/`fd-exact`
/// finite-difference forms; `receiver_theta_rad` moves the receiver that
/// many rad from the drive (ring, beam; the plate's `x_m`).
#[pyfunction]
#[pyo3(signature = (
    model, parameters, frequency_hz, *, quantity = "mobility", max_harmonic = None,
    tolerance = None, method = "harmonic", nodes = 360, receiver_theta_rad = None
))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    model: Option<&str>,
    parameters: &Bound<'py, PyAny>,
    frequency_hz: PyArrayLike1<'py, f64, AllowTypeChange>,
    quantity: &str,
    max_harmonic: Option<usize>,
    tolerance: Option<f64>,
    method: &str,
    nodes: usize,
    receiver_theta_rad: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let (kind, mut params) = model_parameters(model, parameters)?;
    if let Some(theta) = receiver_theta_rad {
        place_receiver(kind, &mut params, theta)?;
    }
    let options = model_options(kind, method, nodes, max_harmonic, tolerance, true)?;
    let q = crate::frf::quantity(quantity)?;
    let f = floats(&frequency_hz);
    if let Some(i) = f.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
        return Err(error_msg(format!(
            "frequency_hz: point {}: {} Hz is not a finite non-negative number",
            i + 1,
            f[i]
        )));
    }
    if q == Quantity::Receptance && f.contains(&0.0) {
        return Err(error_msg(
            "frequency_hz: 0 Hz: the receptance Y/(iω) is not defined from the mobility at zero frequency",
        ));
    }
    let y = detached(py, || {
        let m = build_model(kind, &params, &options)?;
        Ok(m.mobility(&f))
    })?;
    let out: Vec<Complex64> = y
        .iter()
        .zip(&f)
        .map(|(y, f)| {
            let iw = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
            match q {
                Quantity::Mobility => *y,
                Quantity::Accelerance => y * iw,
                Quantity::Receptance => y / iw,
            }
        })
        .collect();
    Ok(PyArray1::from_vec(py, out))
}

/// Natural frequencies (dicts: order, lateral_order, branch,
/// frequency_hz, radial_share, loss_factor) up to circumferential order
/// `max_order` (the plate's lateral orders up to `max_lateral_order`),
/// as `tyrefit modes --json`.
#[pyfunction]
#[pyo3(signature = (
    model, parameters, *, max_order = 10, max_lateral_order = None,
    method = "harmonic", nodes = 360
))]
pub fn modes<'py>(
    py: Python<'py>,
    model: Option<&str>,
    parameters: &Bound<'py, PyAny>,
    max_order: usize,
    max_lateral_order: Option<usize>,
    method: &str,
    nodes: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let (kind, params) = model_parameters(model, parameters)?;
    if max_order > tyrefit::model::MAX_ORDER {
        return Err(error_msg(format!(
            "max_order {max_order}: at most {}",
            tyrefit::model::MAX_ORDER
        )));
    }
    if let Some(n) = max_lateral_order {
        if kind != ModelKind::Plate {
            return Err(error_msg(format!(
                "max_lateral_order: a plate option; the {kind} model has none"
            )));
        }
        if n == 0 || n > 100 {
            return Err(error_msg(format!(
                "max_lateral_order {n}: between 1 and 100"
            )));
        }
    }
    let options = model_options(kind, method, nodes, None, None, false)?;
    let modes = detached(py, || match max_lateral_order {
        Some(n) => Ok(
            tyrefit::model::plate::PlateModel::from_parameters(&params, &options)?
                .modes_with_lateral(max_order, n),
        ),
        None => Ok(build_model(kind, &params, &options)?.modes(max_order)),
    })?;
    convert::to_py(py, &modes)
}

/// The peaks of |Y| (dicts: frequency_hz, level_db, loss_factor (the
/// half-power one, or None), prominence_db, bandwidth_lines), as
/// `tyrefit resonances --json`.
#[pyfunction]
#[pyo3(signature = (frf, *, band = None, prominence_db = 1.0))]
pub fn resonances<'py>(
    py: Python<'py>,
    frf: &Bound<'py, PyAny>,
    band: Option<&Bound<'py, PyAny>>,
    prominence_db: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let data = frf_or_path(py, frf)?;
    let band_hz = band
        .filter(|b| !b.is_none())
        .map(|b| convert::option_text(b, ":", "band"))
        .transpose()?
        .as_deref()
        .map(parse_band)
        .transpose()
        .map_err(error)?;
    let settings = PeakSettings {
        band_hz,
        prominence_db,
    };
    let peaks = detached(py, || find_peaks(&data, &settings))?;
    convert::to_py(py, &peaks)
}

/// Fit one model to a series of files in parallel, as `tyrefit batch`:
/// the `tyrefit.summary/1` document (schema, model, tyre, failed, rows,
/// trends) as a dict; with `out` the reports, summary.csv/json,
/// trend.svg and index.html are written there. `progress(done, total)`
/// is called as files finish. The GIL is released meanwhile.
#[pyfunction]
#[pyo3(signature = (
    model, files_or_manifest, tyre, *, out = None, band = None, free = None, orders = None,
    refine = true, prominence_db = 1.0, radial_share_threshold = 0.3, quantity = None,
    unit = None, progress = None, starts = None, seed = None, ambiguity_db = None
))]
#[allow(clippy::too_many_arguments)]
pub fn batch<'py>(
    py: Python<'py>,
    model: &str,
    files_or_manifest: &Bound<'py, PyAny>,
    tyre: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    band: Option<&Bound<'py, PyAny>>,
    free: Option<&Bound<'py, PyAny>>,
    orders: Option<&Bound<'py, PyAny>>,
    refine: bool,
    prominence_db: f64,
    radial_share_threshold: f64,
    quantity: Option<&str>,
    unit: Option<String>,
    progress: Option<Py<PyAny>>,
    starts: Option<usize>,
    seed: Option<u64>,
    ambiguity_db: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let kind: ModelKind = model.parse().map_err(error)?;
    let fit = fit_options(
        band,
        free,
        orders,
        refine,
        None,
        2.0,
        prominence_db,
        radial_share_threshold,
        search_options(starts, seed, ambiguity_db)?,
        None,
        None,
    )?;
    let (manifest, files) = if files_or_manifest.is_instance_of::<PyString>()
        || files_or_manifest.hasattr("__fspath__")?
    {
        (Some(files_or_manifest.extract::<PathBuf>()?), Vec::new())
    } else {
        let files: Vec<PathBuf> = files_or_manifest.extract().map_err(|_| {
            error_msg("files_or_manifest: expected a manifest path or a list of file paths")
        })?;
        (None, files)
    };
    let description = convert::tyre(Some(tyre))?;
    let label = convert::tyre_label(Some(tyre));
    let temp = match &out {
        Some(_) => None,
        None => {
            Some(tempfile::tempdir().map_err(|e| error_msg(format!("temporary directory: {e}")))?)
        }
    };
    let out_dir = out.clone().unwrap_or_else(|| {
        temp.as_ref()
            .map(|t| t.path().to_path_buf())
            .unwrap_or_default()
    });
    let settings = BatchSettings {
        model: kind,
        tyre: label.clone().map(PathBuf::from).unwrap_or_default(),
        manifest,
        files,
        out: out_dir,
        fit,
        load: LoadOptions {
            quantity: quantity.map(crate::frf::quantity).transpose()?,
            unit,
        },
    };
    let (entries, warnings) = libbatch::entries(&settings).map_err(error)?;
    let warn = py.import("warnings")?;
    for w in &warnings {
        warn.call_method1("warn", (w.as_str(),))?;
    }
    let report = |done: usize, total: usize| {
        if let Some(cb) = &progress {
            Python::attach(|py| {
                if let Err(e) = cb.call1(py, (done, total)) {
                    e.print(py);
                }
            });
        }
    };
    let mut summary = detached(py, || {
        libbatch::run_entries_with(&settings, &description, label.clone(), &entries, &report)
    })?;
    if out.is_none() {
        for r in &mut summary.rows {
            r.output_dir = None;
        }
    }
    drop(temp);
    convert::to_py(py, &summary)
}

/// Gather fits (e.g. from Dask tasks) into the batch summary
/// (`tyrefit.summary/1`, with trends against pressure); an exception in
/// `results` is a failed row with its message. `out`: write
/// summary.csv/json, trend.svg and index.html there.
#[pyfunction]
#[pyo3(signature = (
    results, *, model = None, labels = None, files = None, pressures_bar = None,
    tyre = None, out = None
))]
#[allow(clippy::too_many_arguments)]
pub fn summarize<'py>(
    py: Python<'py>,
    results: Vec<Bound<'py, PyAny>>,
    model: Option<&str>,
    labels: Option<Vec<String>>,
    files: Option<Vec<String>>,
    pressures_bar: Option<Vec<Option<f64>>>,
    tyre: Option<String>,
    out: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let n = results.len();
    for (name, len) in [
        ("labels", labels.as_ref().map(Vec::len)),
        ("files", files.as_ref().map(Vec::len)),
        ("pressures_bar", pressures_bar.as_ref().map(Vec::len)),
    ] {
        if let Some(l) = len {
            if l != n {
                return Err(error_msg(format!("{name}: {l} values for {n} results")));
            }
        }
    }
    let mut kind: Option<ModelKind> = model.map(|m| m.parse().map_err(error)).transpose()?;
    for r in &results {
        if let Ok(f) = r.extract::<PyRef<'_, FitResult>>() {
            let k = f.outcome().model;
            match kind {
                None => kind = Some(k),
                Some(m) if m != k => {
                    return Err(error_msg(format!(
                        "results: a {k} fit among {m} fits (a summary holds one model)"
                    )))
                }
                _ => {}
            }
        }
    }
    let Some(kind) = kind else {
        return Err(error_msg("model: no result names the model: give model="));
    };
    let mut rows = Vec::with_capacity(n);
    for (i, r) in results.iter().enumerate() {
        let fitted = r.extract::<PyRef<'_, FitResult>>().ok();
        let source = fitted
            .as_ref()
            .and_then(|f| f.session().source.path.clone());
        let file = files
            .as_ref()
            .map(|f| f[i].clone())
            .or(source)
            .unwrap_or_default();
        let label = labels.as_ref().map(|l| l[i].clone()).unwrap_or_else(|| {
            std::path::Path::new(&file)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| format!("result {}", i + 1))
        });
        let pressure_bar = pressures_bar
            .as_ref()
            .and_then(|p| p[i])
            .or_else(|| libbatch::pressure_from_name(&file))
            .unwrap_or(f64::NAN);
        let entry = BatchEntry {
            dir: libbatch::safe_label(&label),
            origin: file.clone(),
            path: PathBuf::from(&file),
            file,
            label,
            pressure_bar,
            error: None,
        };
        let mut row = libbatch::empty_row(&entry, kind);
        match &fitted {
            Some(f) => {
                let one = tyrefit::session::FitResult {
                    frf: None,
                    source: f.session().source.clone(),
                    fits: vec![f
                        .session()
                        .fits
                        .iter()
                        .find(|x| x.outcome.model == f.outcome().model)
                        .cloned()
                        .ok_or_else(|| error_msg("internal error: fit not found"))?],
                    skipped: Vec::new(),
                    best_by_band: Vec::new(),
                };
                row = libbatch::fitted_row(row, &entry, &one);
                row.output_dir = None;
            }
            None => {
                let text = r.str()?.to_string();
                row.error = Some(if text.is_empty() {
                    r.get_type().name()?.to_string()
                } else {
                    text
                });
            }
        }
        rows.push(row);
    }
    let summary = libbatch::summarize(kind, tyre, rows);
    if let Some(dir) = &out {
        detached(py, || {
            std::fs::create_dir_all(dir).map_err(|e| tyrefit::Error::io(dir, e))?;
            libbatch::write_summary(dir, &summary)
        })?;
    }
    convert::to_py(py, &summary)
}

/// The pressure in bar a file name carries (`tyre_2.0bar.csv` → 2.0),
/// as `tyrefit batch` reads it, or None.
#[pyfunction]
pub fn pressure_from_name(name: &str) -> Option<f64> {
    libbatch::pressure_from_name(name)
}
