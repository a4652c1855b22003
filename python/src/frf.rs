//! `tyrefit.Frf`, `tyrefit.load` and `tyrefit.write`.

use std::path::{Path, PathBuf};

use num_complex::Complex64;
use numpy::{AllowTypeChange, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyType;

use tyrefit::frf::{FrfMetadata, Quantity};
use tyrefit::io::{self, LoadOptions};

use crate::{convert, detached, error, error_msg};

/// A frequency response function: frequencies (Hz) and complex values in the
/// SI unit of its quantity, validated like a file.
#[pyclass(module = "tyrefit", name = "Frf", frozen)]
#[derive(Clone)]
pub struct Frf {
    pub inner: tyrefit::Frf,
}

/// A quantity name (`mobility`, `accelerance`, `receptance`, or a synonym).
pub fn quantity(text: &str) -> PyResult<Quantity> {
    text.parse().map_err(error)
}

/// Floats of an array-like, copied.
pub fn floats(a: &PyArrayLike1<'_, f64, AllowTypeChange>) -> Vec<f64> {
    a.as_array().to_vec()
}

#[pymethods]
impl Frf {
    /// `Frf(frequency_hz, values, quantity="mobility", unit=None, coherence=None)`.
    #[new]
    #[pyo3(signature = (frequency_hz, values, quantity = "mobility", unit = None, coherence = None))]
    fn new(
        py: Python<'_>,
        frequency_hz: PyArrayLike1<'_, f64, AllowTypeChange>,
        values: PyArrayLike1<'_, Complex64, AllowTypeChange>,
        quantity: &str,
        unit: Option<String>,
        coherence: Option<PyArrayLike1<'_, f64, AllowTypeChange>>,
    ) -> PyResult<Self> {
        let q = self::quantity(quantity)?;
        let f = floats(&frequency_hz);
        let mut v: Vec<Complex64> = values.as_array().to_vec();
        let c = coherence.as_ref().map(floats);
        let mut metadata = FrfMetadata {
            format: "arrays".into(),
            ..FrfMetadata::default()
        };
        if let Some(u) = &unit {
            let options = LoadOptions {
                quantity: Some(q),
                unit: Some(u.clone()),
            };
            if let Some((_, scale)) = options.parsed_unit().map_err(error)? {
                for x in &mut v {
                    *x *= scale;
                }
            }
            metadata.original_unit = Some(u.clone());
        }
        let inner = detached(py, || tyrefit::Frf::with_parts(f, v, q, c, metadata))?;
        Ok(Frf { inner })
    }

    /// Frequencies, Hz (float64, strictly increasing).
    #[getter]
    fn frequency_hz<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.inner.frequency_hz())
    }

    /// Complex values (complex128) in the SI unit of `quantity` (see `unit`).
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        PyArray1::from_slice(py, self.inner.values())
    }

    /// `mobility`, `accelerance` or `receptance`.
    #[getter]
    fn quantity(&self) -> &'static str {
        self.inner.quantity().name()
    }

    /// The SI unit of `values`: `m/(N s)`, `(m/s^2)/N` or `m/N`.
    #[getter]
    fn unit(&self) -> &'static str {
        self.inner.quantity().si_unit()
    }

    /// The unit the source wrote (before conversion to SI), if any.
    #[getter]
    fn original_unit(&self) -> Option<String> {
        self.inner.metadata().original_unit.clone()
    }

    /// Ordinary coherence per line (float64), or None.
    #[getter]
    fn coherence<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.coherence().map(|c| PyArray1::from_slice(py, c))
    }

    /// What the loader had to assume or fix.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.metadata().warnings.clone()
    }

    /// Provenance: source path, format, dataset, nodes, labels, warnings.
    #[getter]
    fn metadata<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::to_py(py, self.inner.metadata())
    }

    /// The file read, if any.
    #[getter]
    fn source_path(&self) -> Option<String> {
        self.inner.metadata().source_path.clone()
    }

    /// Level `20 log10 |value|`, dB re 1 SI unit (for mobility: re 1 m/(N s)).
    fn level_db<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.level_db())
    }

    /// The same FRF as another quantity (`Y = iωH`, `A = iωY`, exact); a
    /// 0 Hz line is dropped, with a warning, when dividing by `iω`.
    fn to(&self, quantity: &str) -> PyResult<Frf> {
        let q = self::quantity(quantity)?;
        Ok(Frf {
            inner: self.inner.to_quantity(q).map_err(error)?,
        })
    }

    /// The lines with `lo_hz ≤ f ≤ hi_hz`.
    fn band(&self, lo_hz: f64, hi_hz: f64) -> PyResult<Frf> {
        Ok(Frf {
            inner: self.inner.band(lo_hz, hi_hz).map_err(error)?,
        })
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        let (lo, hi) = self.inner.range_hz();
        format!(
            "Frf({} lines, {lo}–{hi} Hz, {} in {}{})",
            self.inner.len(),
            self.inner.quantity(),
            self.inner.quantity().si_unit(),
            self.inner
                .metadata()
                .source_path
                .as_ref()
                .map(|p| format!(", from {p}"))
                .unwrap_or_default()
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .extract::<PyRef<'_, Frf>>()
            .is_ok_and(|o| o.inner == self.inner)
    }

    /// Pickling (for multiprocessing and Dask): the FRF as JSON, exact.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let text = serde_json::to_string(&slf.get().inner)
            .map_err(|e| error_msg(format!("internal error: JSON: {e}")))?;
        Ok((slf.get_type().getattr("_from_state")?, (text,)))
    }

    /// Rebuild from [`Frf::__reduce__`]'s state (validated again).
    #[classmethod]
    fn _from_state(_cls: &Bound<'_, PyType>, state: &str) -> PyResult<Frf> {
        let inner: tyrefit::Frf =
            serde_json::from_str(state).map_err(|e| error_msg(format!("Frf state: {e}")))?;
        Ok(Frf { inner })
    }
}

/// Read a CSV/delimited-text or UFF58 file (format from the content) as
/// `tyrefit inspect` understands it; `quantity`/`unit` for a file
/// that does not say (or to override it, with a warning); `dataset` the
/// 0-based UFF dataset (default: the only FRF).
#[pyfunction]
#[pyo3(signature = (path, quantity = None, unit = None, dataset = None))]
pub fn load(
    py: Python<'_>,
    path: PathBuf,
    quantity: Option<&str>,
    unit: Option<String>,
    dataset: Option<usize>,
) -> PyResult<Frf> {
    let options = LoadOptions {
        quantity: quantity.map(self::quantity).transpose()?,
        unit,
    };
    let inner = detached(py, || io::load(&path, dataset, &options))?;
    Ok(Frf { inner })
}

/// The output format of a path by its extension, as `tyrefit convert` chooses it:
/// true for UFF58, false for canonical CSV.
pub fn is_uff_output(path: &Path) -> PyResult<bool> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "csv" | "txt" => Ok(false),
        "uff" | "unv" | "uf" => Ok(true),
        _ => Err(error_msg(format!(
            "{}: output extension `{ext}` not known (use .csv/.txt for canonical CSV or .uff/.unv for UFF58)",
            path.display()
        ))),
    }
}

/// Write canonical CSV (`.csv`, `.txt`) or UFF58 ASCII (`.uff`,
/// `.unv`) by the extension, atomically (as `tyrefit convert`).
#[pyfunction]
pub fn write(py: Python<'_>, frf: PyRef<'_, Frf>, path: PathBuf) -> PyResult<()> {
    let uff = is_uff_output(&path)?;
    let inner = frf.inner.clone();
    detached(py, move || {
        if uff {
            io::uff::write_uff58(&path, std::slice::from_ref(&inner))
        } else {
            io::csv::write_canonical(&path, &inner)
        }
    })
}

/// The FRF of an argument that is an `Frf` or a path (loaded with defaults).
pub fn frf_or_path(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<tyrefit::Frf> {
    if let Ok(f) = obj.extract::<PyRef<'_, Frf>>() {
        return Ok(f.inner.clone());
    }
    let path: PathBuf = obj
        .extract()
        .map_err(|_| error_msg("expected an Frf or a path to a CSV/UFF file"))?;
    detached(py, || io::load(&path, None, &LoadOptions::default()))
}
