//! Python values to the library's inputs and back: JSON-like values, tyre
//! descriptions, options given as text or as Python sequences.

use std::collections::BTreeMap;
use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::Value;

use tyrefit::tyre::TyreDescription;

use crate::{error, error_msg};

/// A serialisable value as Python objects (dicts, lists, floats, …), through
/// JSON: what the `tyrefit.fit/1` and `tyrefit.summary/1` documents hold
/// (non-finite numbers are `None`, as in the documents).
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| error_msg(format!("internal error: JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A Python value (dict, list, tuple, str, bool, int, float) as JSON; `what`
/// names it in messages (`[ring] radius_m`).
pub fn to_json_value(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Value> {
    if obj.is_instance_of::<PyDict>() {
        let d = obj.cast::<PyDict>()?;
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                error_msg(format!(
                    "{what}: keys must be strings, got {}",
                    k.repr().map_or_else(|_| "?".into(), |r| r.to_string())
                ))
            })?;
            let name = if what.is_empty() {
                key.clone()
            } else if what.starts_with('[') {
                format!("{what} {key}")
            } else {
                format!("[{what}] {key}")
            };
            map.insert(key, to_json_value(&v, &name)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.extract()?;
        return items
            .iter()
            .enumerate()
            .map(|(i, v)| to_json_value(v, &format!("{what}[{i}]")))
            .collect::<PyResult<Vec<_>>>()
            .map(Value::Array);
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
    }
    if obj.is_instance_of::<PyFloat>() || obj.hasattr("__float__")? {
        let x: f64 = obj.extract()?;
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| error_msg(format!("{what}: expected a finite number, got {x}")));
    }
    Err(error_msg(format!(
        "{what}: expected a number, a string, a list or a table (dict), got {}",
        obj.get_type().name()?
    )))
}

/// A tyre description: a path to a TOML/JSON tyre file, or a dict with the
/// sections of one (`{"ring": {...}, "geometry": {...}}`), checked like a file.
pub fn tyre(obj: Option<&Bound<'_, PyAny>>) -> PyResult<TyreDescription> {
    let Some(obj) = obj else {
        return Ok(TyreDescription::default());
    };
    if obj.is_none() {
        return Ok(TyreDescription::default());
    }
    if obj.is_instance_of::<PyDict>() {
        let Value::Object(map) = to_json_value(obj, "")? else {
            unreachable!("a dict converts to an object")
        };
        let document: BTreeMap<String, Value> = map.into_iter().collect();
        return TyreDescription::from_document(document).map_err(error);
    }
    let path: PathBuf = obj
        .extract()
        .map_err(|_| error_msg("tyre: expected a tyre file (a path) or a dict of its sections"))?;
    TyreDescription::load(&path).map_err(error)
}

/// The label of a tyre argument for summaries: the path, or None for a dict.
pub fn tyre_label(obj: Option<&Bound<'_, PyAny>>) -> Option<String> {
    obj.and_then(|o| o.extract::<PathBuf>().ok())
        .map(|p| p.display().to_string())
}

/// An option given as text (`"20:400"`, `"1,2,3"`) or as a sequence
/// (`(20, 400)`, `[1, 2, 3]`), as the text the command line's parser reads
/// (`sep` joins the items).
pub fn option_text(obj: &Bound<'_, PyAny>, sep: &str, option: &str) -> PyResult<String> {
    if let Ok(s) = obj.extract::<String>() {
        return Ok(s);
    }
    let items: Vec<Bound<'_, PyAny>> = obj
        .extract()
        .map_err(|_| error_msg(format!("{option}: expected a string or a sequence")))?;
    let parts = items
        .iter()
        .map(|x| {
            if let Ok(t) = x.extract::<(f64, i64)>() {
                return Ok(format!("{}:{}", t.0, t.1));
            }
            if let Ok(i) = x.extract::<i64>() {
                if !x.is_instance_of::<PyFloat>() {
                    return Ok(i.to_string());
                }
            }
            if let Ok(f) = x.extract::<f64>() {
                return Ok(f.to_string());
            }
            x.extract::<String>()
                .map_err(|_| error_msg(format!("{option}: `{}` is not a number or a name", x)))
        })
        .collect::<PyResult<Vec<String>>>()?;
    Ok(parts.join(sep))
}
