//! `tyrefit.poles` and `tyrefit.Poles`: natural frequencies, damping ratios
//! and modal constants as the poles of a rational-fraction model fitted to
//! one or more FRFs at once (poly-reference LSCF, stabilisation, automatic
//! selection, LSFD; docs/poles.md §7), as `tyrefit poles` computes them.

use std::path::PathBuf;

use num_complex::Complex64;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyString;
use serde_json::{json, Value};

use tyrefit::error::Error;
use tyrefit::frf::parse_band;
use tyrefit::identify::poles::{estimate, Denominator, PoleEstimate, PoleSettings};
use tyrefit::io::{is_frf, load_all, LoadOptions};
use tyrefit::report::poles as out;

use crate::frf::Frf;
use crate::{convert, detached, error, error_msg};

/// The FRFs of `datasets` among those of a file: `all` (every FRF dataset),
/// or 0-based indices, each of which must be an FRF (as `tyrefit poles
/// --datasets` chooses them, with the library's wording).
fn choose(file: &str, all: Vec<tyrefit::Frf>, spec: &Selection) -> PyResult<Vec<tyrefit::Frf>> {
    let n = all.len();
    let file = if file.is_empty() { "the data" } else { file };
    let idx = match spec {
        Selection::All => {
            let frfs: Vec<tyrefit::Frf> = all.into_iter().filter(is_frf).collect();
            if frfs.is_empty() {
                return Err(error(Error::Data(format!(
                    "{file}: no FRF dataset in the file"
                ))));
            }
            return Ok(frfs);
        }
        Selection::Indices(idx) => idx,
    };
    let mut seen = Vec::new();
    for &i in idx {
        if i >= n {
            return Err(error_msg(format!(
                "datasets: dataset {i} out of range ({file} has {n} dataset{}, 0..{})",
                if n == 1 { "" } else { "s" },
                n.saturating_sub(1)
            )));
        }
        if seen.contains(&i) {
            return Err(error_msg(format!("datasets: dataset {i} given twice")));
        }
        if !is_frf(&all[i]) {
            return Err(error(Error::Data(format!(
                "{file}: dataset {i} is not a frequency response function ({}); poles need FRFs",
                all[i]
                    .metadata()
                    .labels
                    .get("kind")
                    .map(String::as_str)
                    .unwrap_or("?")
            ))));
        }
        seen.push(i);
    }
    Ok(seen.into_iter().map(|i| all[i].clone()).collect())
}

/// Which datasets of a file.
enum Selection {
    All,
    Indices(Vec<usize>),
}

/// A `datasets` argument: `"all"`, `"0,2"`, or a sequence of indices.
fn selection(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Selection> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(Selection::All);
    };
    let text = convert::option_text(obj, ",", "datasets")?;
    if text.trim().eq_ignore_ascii_case("all") {
        return Ok(Selection::All);
    }
    text.split(',')
        .map(|part| {
            part.trim().parse::<usize>().map_err(|_| {
                error_msg(format!(
                    "datasets `{text}`: `{}` is not a dataset index (give \"all\" or 0-based indices such as [0, 2])",
                    part.trim()
                ))
            })
        })
        .collect::<PyResult<Vec<_>>>()
        .map(Selection::Indices)
}

/// The modes of FRFs (poly-reference LSCF over orders 2, 4, …, N, stability
/// selection, LSFD modal constants): what `tyrefit poles FILE` prints and
/// writes as `tyrefit.poles/1`.
#[pyclass(module = "tyrefit", name = "Poles", frozen)]
pub struct Poles {
    estimate: PoleEstimate,
    settings: PoleSettings,
    file: String,
    datasets: Vec<Value>,
    labels: Vec<String>,
}

#[pymethods]
impl Poles {
    /// Natural frequencies `f_n = |s|/2π` of the selected modes, Hz
    /// (float64, by frequency).
    #[getter]
    fn frequency_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.estimate.modes.iter().map(|m| m.frequency_hz))
    }

    /// Damping ratios `ζ = −Re s/|s|` (float64).
    #[getter]
    fn damping_ratio<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.estimate.modes.iter().map(|m| m.damping_ratio))
    }

    /// Loss factors `η = 2ζ` (float64).
    #[getter]
    fn loss_factor<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.estimate.modes.iter().map(|m| m.loss_factor))
    }

    /// The poles `s = −ζω_n + iω_n√(1−ζ²)`, rad/s (complex128).
    #[getter]
    fn pole_rad_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_iter(py, self.estimate.modes.iter().map(|m| m.pole_rad_s))
    }

    /// Number of model orders at which each mode is stable (int64).
    #[getter]
    fn stability_count<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_iter(
            py,
            self.estimate.modes.iter().map(|m| m.stability_count as i64),
        )
    }

    /// LSFD modal constants (residues) `r_om` of the receptance form
    /// `H_o(ω) = Σ_m [r_om/(iω − s_m) + r*_om/(iω − s*_m)] + LR_o/ω² + UR_o`
    /// (docs/poles.md §7), complex128 of shape (modes, FRFs): one column per
    /// FRF in the order given.
    #[getter]
    fn modal_constants<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
        let modes = &self.estimate.modes;
        let nf = self.estimate.frfs.len();
        let a = Array2::from_shape_fn((modes.len(), nf), |(i, j)| {
            modes[i]
                .modal_constants
                .get(j)
                .copied()
                .unwrap_or(Complex64::new(f64::NAN, f64::NAN))
        });
        Ok(PyArray2::from_owned_array(py, a))
    }

    /// Every selected mode as a dict (frequency_hz, damping_ratio,
    /// loss_factor, damped_frequency_hz, hysteretic_frequency_hz,
    /// hysteretic_loss_factor, pole_rad_s, stability_count, order,
    /// first_order, frequency_spread_hz, damping_spread, modal_constants),
    /// complex numbers as `[re, im]` as in the JSON document.
    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.estimate.modes)
    }

    /// Per FRF: quantity, lower and upper residual, relative_error and
    /// level_error_db of the LSFD reconstruction.
    #[getter]
    fn frfs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.estimate.frfs)
    }

    /// The LSFD reconstruction of each FRF on the band's lines, in its own quantity.
    #[getter]
    fn reconstructed(&self) -> Vec<Frf> {
        self.estimate
            .reconstructed
            .iter()
            .map(|f| Frf { inner: f.clone() })
            .collect()
    }

    /// A label per FRF (`dataset i (ref r, resp p)` where the file says).
    #[getter]
    fn labels(&self) -> Vec<String> {
        self.labels.clone()
    }

    /// First and last line used, Hz.
    #[getter]
    fn band_hz(&self) -> (f64, f64) {
        self.estimate.band_hz
    }

    /// Number of lines used.
    #[getter]
    fn lines(&self) -> usize {
        self.estimate.lines
    }

    /// `Δt = 1/(2 f_max)`, s.
    #[getter]
    fn sampling_time_s(&self) -> f64 {
        self.estimate.sampling_time_s
    }

    /// The smallest stability count a selected mode has.
    #[getter]
    fn min_count(&self) -> usize {
        self.estimate.min_count
    }

    /// Every model order's poles (dicts: order, poles with their stability
    /// class), the stabilisation diagram's points.
    #[getter]
    fn orders<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.estimate.orders)
    }

    /// The `tyrefit.poles/1` document as `tyrefit poles --json` writes it
    /// (without the final newline); `all_poles=True` adds every order's
    /// poles (`--all-poles`).
    #[pyo3(signature = (all_poles = false))]
    fn to_json(&self, all_poles: bool) -> PyResult<String> {
        serde_json::to_string_pretty(&self.document_value(all_poles))
            .map_err(|e| error_msg(format!("internal error: JSON: {e}")))
    }

    /// The document as a dict.
    #[pyo3(signature = (all_poles = false))]
    fn document<'py>(&self, py: Python<'py>, all_poles: bool) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, &self.document_value(all_poles))
    }

    fn __len__(&self) -> usize {
        self.estimate.modes.len()
    }

    fn __repr__(&self) -> String {
        let f: Vec<String> = self
            .estimate
            .modes
            .iter()
            .map(|m| format!("{:.2}", m.frequency_hz))
            .collect();
        format!(
            "Poles({} modes at [{}] Hz, {} FRF{}, {}–{} Hz)",
            self.estimate.modes.len(),
            f.join(", "),
            self.estimate.frfs.len(),
            if self.estimate.frfs.len() == 1 {
                ""
            } else {
                "s"
            },
            self.estimate.band_hz.0,
            self.estimate.band_hz.1
        )
    }
}

impl Poles {
    fn document_value(&self, all_poles: bool) -> Value {
        out::poles_json(
            &self.estimate,
            &self.settings,
            &self.file,
            self.datasets.clone(),
            all_poles,
        )
    }
}

/// A short label per FRF: `dataset i (ref r, resp p)` where known.
fn label(i: usize, f: &tyrefit::Frf) -> String {
    let d = f.metadata().dataset_index.unwrap_or(i);
    match (f.metadata().reference_node, f.metadata().response_node) {
        (Some(r), Some(p)) => format!("dataset {d} (ref {r}, resp {p})"),
        _ => format!("dataset {d}"),
    }
}

/// Natural frequencies, damping ratios and modal constants of every FRF
/// dataset of a file at once (or of the :class:`Frf` objects given, on one
/// grid), as `tyrefit poles`: `band`, `max_order` (even, ≤ 400),
/// `datasets` (`"all"` or 0-based indices), `min_count`,
/// `denominator` (`tls` or `ls`), `quantity`/`unit` for a file.
#[pyfunction]
#[pyo3(signature = (
    data, *, band = None, max_order = 80, datasets = None, min_count = None,
    denominator = "tls", quantity = None, unit = None
))]
#[allow(clippy::too_many_arguments)]
pub fn poles(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    band: Option<&Bound<'_, PyAny>>,
    max_order: usize,
    datasets: Option<&Bound<'_, PyAny>>,
    min_count: Option<usize>,
    denominator: &str,
    quantity: Option<&str>,
    unit: Option<String>,
) -> PyResult<Poles> {
    let band_hz = band
        .filter(|b| !b.is_none())
        .map(|b| convert::option_text(b, ":", "band"))
        .transpose()?
        .as_deref()
        .map(parse_band)
        .transpose()
        .map_err(error)?;
    let denominator = match denominator.trim().to_ascii_lowercase().as_str() {
        "tls" => Denominator::Tls,
        "ls" => Denominator::Ls,
        other => {
            return Err(error_msg(format!(
                "denominator `{other}`: expected tls or ls"
            )))
        }
    };
    let spec = selection(datasets)?;
    // a path: every FRF dataset of the file (or those chosen); an Frf or a
    // list of Frf: those, in order
    let (file, frfs) = if data.is_instance_of::<PyString>() || data.hasattr("__fspath__")? {
        let path: PathBuf = data.extract()?;
        let options = LoadOptions {
            quantity: quantity.map(crate::frf::quantity).transpose()?,
            unit,
        };
        let all = detached(py, || load_all(&path, &options))?;
        let file = path.display().to_string();
        let frfs = choose(&file, all, &spec)?;
        (file, frfs)
    } else {
        if quantity.is_some() || unit.is_some() {
            return Err(error_msg(
                "quantity, unit: for a file; an Frf already has its quantity and SI unit",
            ));
        }
        let given: Vec<tyrefit::Frf> = if let Ok(f) = data.extract::<PyRef<'_, Frf>>() {
            vec![f.inner.clone()]
        } else {
            let list: Vec<PyRef<'_, Frf>> = data.extract().map_err(|_| {
                error_msg("data: expected a path to a CSV/UFF file, an Frf or a list of Frf")
            })?;
            list.iter().map(|f| f.inner.clone()).collect()
        };
        let file = given
            .first()
            .and_then(|f| f.metadata().source_path.clone())
            .unwrap_or_default();
        let frfs = match spec {
            Selection::All => given,
            Selection::Indices(_) => choose(&file, given, &spec)?,
        };
        (file, frfs)
    };
    let mut settings = PoleSettings {
        band_hz,
        max_order,
        denominator,
        ..PoleSettings::default()
    };
    settings.criteria.min_count = min_count;
    let est = detached(py, || {
        estimate(&frfs, &settings).map_err(|e| match e {
            Error::Data(m) if !file.is_empty() => Error::Data(format!("{file}: {m}")),
            other => other.with_input_opt((!file.is_empty()).then_some(file.as_str())),
        })
    })?;
    let datasets: Vec<Value> = frfs
        .iter()
        .enumerate()
        .map(|(i, f)| {
            json!({
                "index": f.metadata().dataset_index.unwrap_or(i),
                "quantity": f.quantity(),
                "reference_node": f.metadata().reference_node,
                "reference_direction": f.metadata().reference_direction,
                "response_node": f.metadata().response_node,
                "response_direction": f.metadata().response_direction,
            })
        })
        .collect();
    let labels = frfs.iter().enumerate().map(|(i, f)| label(i, f)).collect();
    Ok(Poles {
        estimate: est,
        settings,
        file,
        datasets,
        labels,
    })
}
