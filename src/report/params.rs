//! Reading a fitted model back from tyrefit's own JSON: a fit document, a
//! multi-model fit collection, a batch summary (or one of its rows), or any
//! `{"model", "parameters"}` object (schema `params`). This is what lets
//! `simulate` regenerate a fitted model on another frequency grid.

use std::path::Path;

use serde_json::Value;

use crate::error::{Error, Result};
use crate::model::{ModelKind, Parameters};

/// One model with its parameters, read from a document.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelParameters {
    /// Which model.
    pub model: ModelKind,
    /// Parameters by JSON key, SI.
    pub parameters: Parameters,
}

fn from_object(v: &Value, where_: &str) -> Result<ModelParameters> {
    let model: ModelKind = v
        .get("model")
        .and_then(Value::as_str)
        .ok_or_else(|| Error::Data(format!("{where_}: no `model` name")))?
        .parse()?;
    let obj = v
        .get("parameters")
        .and_then(Value::as_object)
        .ok_or_else(|| Error::Data(format!("{where_}: no `parameters` object")))?;
    let mut parameters = Parameters::new();
    for (k, x) in obj {
        let x = x.as_f64().ok_or_else(|| {
            Error::parameter(k.clone(), format!("{where_}: value {x} is not a number"))
        })?;
        parameters.insert(k.clone(), x);
    }
    // the keys are checked here, where the document is read, so that a
    // misspelt one is named with the file it is in
    crate::params::check_known_keys(&parameters, model).map_err(|e| Error::Parse {
        path: where_.to_string(),
        line: None,
        message: e.to_string(),
    })?;
    Ok(ModelParameters { model, parameters })
}

/// Pick the model parameters out of a parsed document. `model` chooses among
/// the fits of a collection; `label` chooses a batch summary row (by label or
/// file). A summary row must have status `ok`.
pub fn model_parameters(
    doc: &Value,
    model: Option<ModelKind>,
    label: Option<&str>,
    where_: &str,
) -> Result<ModelParameters> {
    if let Some(fits) = doc.get("fits").and_then(Value::as_array) {
        return pick_fit(fits, model, where_);
    }
    if let Some(rows) = doc.get("rows").and_then(Value::as_array) {
        return pick_row(rows, label, where_);
    }
    if doc.get("status").is_some() {
        return row_parameters(doc, where_);
    }
    from_object(doc, where_)
}

/// The fit of `model` among a collection's `fits` (the only one when `model` is None).
fn pick_fit(fits: &[Value], model: Option<ModelKind>, where_: &str) -> Result<ModelParameters> {
    let names: Vec<&str> = fits
        .iter()
        .filter_map(|f| f.get("model").and_then(Value::as_str))
        .collect();
    let chosen = match model {
        Some(m) => fits
            .iter()
            .find(|f| f.get("model").and_then(Value::as_str) == Some(m.name())),
        None if fits.len() == 1 => fits.first(),
        None => {
            return Err(Error::InvalidOption {
                option: "model",
                value: None,
                why: format!(
                    "{where_} holds several fits ({}): choose one",
                    names.join(", ")
                ),
            })
        }
    };
    chosen
        .ok_or_else(|| Error::InvalidOption {
            option: "model",
            value: model.map(|m| m.to_string()),
            why: format!(
                "{where_} has no fit of that model (it has {})",
                names.join(", ")
            ),
        })
        .and_then(|f| from_object(f, where_))
}

/// The row of a batch summary chosen by `label` (the label as written, else
/// the output directory, else the file; the only row when `label` is None).
fn pick_row(rows: &[Value], label: Option<&str>, where_: &str) -> Result<ModelParameters> {
    let labels: Vec<&str> = rows
        .iter()
        .filter_map(|r| r.get("label").and_then(Value::as_str))
        .collect();
    let row = match label {
        // the label as written, else the output directory (unique), else the file
        Some(l) => {
            let is = |r: &&Value, key: &str| r.get(key).and_then(Value::as_str) == Some(l);
            let by_label: Vec<&Value> = rows.iter().filter(|r| is(r, "label")).collect();
            if by_label.len() > 1 {
                let dirs: Vec<&str> = by_label
                    .iter()
                    .filter_map(|r| r.get("output_dir").and_then(Value::as_str))
                    .collect();
                return Err(Error::Data(format!(
                    "{where_}: {} rows have the label `{l}`; choose one by its output directory{}",
                    by_label.len(),
                    if dirs.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", dirs.join(", "))
                    }
                )));
            }
            by_label
                .first()
                .copied()
                .or_else(|| rows.iter().find(|r| is(r, "output_dir")))
                .or_else(|| rows.iter().find(|r| is(r, "file")))
        }
        None if rows.len() == 1 => rows.first(),
        None => {
            return Err(Error::InvalidOption {
                option: "label",
                value: None,
                why: format!(
                    "{where_} is a batch summary with {} rows: choose one by label ({})",
                    rows.len(),
                    labels.join(", ")
                ),
            })
        }
    }
    .ok_or_else(|| Error::InvalidOption {
        option: "label",
        value: label.map(str::to_string),
        why: format!("{where_} has no such row (labels: {})", labels.join(", ")),
    })?;
    row_parameters(row, where_)
}

fn row_parameters(row: &Value, where_: &str) -> Result<ModelParameters> {
    let status = row.get("status").and_then(Value::as_str);
    if status == Some("not converged") {
        let label = row.get("label").and_then(Value::as_str).unwrap_or("?");
        let err = row.get("error").and_then(Value::as_str).unwrap_or("");
        return Err(Error::Data(format!(
            "{where_}: row `{label}` did not converge in the batch ({err}); its parameters are an optimiser's last iterate, not an identification: copy them into a {{\"model\", \"parameters\"}} file to simulate them anyway"
        )));
    }
    if status != Some("ok") {
        let label = row.get("label").and_then(Value::as_str).unwrap_or("?");
        let err = row.get("error").and_then(Value::as_str).unwrap_or("");
        return Err(Error::Data(format!(
            "{where_}: row `{label}` failed in the batch ({err}); it has no parameters"
        )));
    }
    from_object(row, where_)
}

/// Read a JSON file and pick the model parameters (see [`model_parameters`]).
pub fn load_model_parameters(
    path: &Path,
    model: Option<ModelKind>,
    label: Option<&str>,
) -> Result<ModelParameters> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let doc: Value = serde_json::from_str(&text)
        .map_err(|e| Error::parse(path, Some(e.line()), format!("invalid JSON: {e}")))?;
    model_parameters(&doc, model, label, &path.display().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn reads_every_shape() {
        let fit =
            json!({"schema": "tyrefit.fit/1", "model": "ring", "parameters": {"kr_n_m2": 1.2e6}});
        let p = model_parameters(&fit, None, None, "a").unwrap();
        assert_eq!(p.model, ModelKind::Ring);
        assert_eq!(p.parameters["kr_n_m2"], 1.2e6);
        let coll = json!({"fits": [fit, {"model": "sdof", "parameters": {"mass_kg": 3.0}}]});
        assert!(model_parameters(&coll, None, None, "a").is_err());
        let p = model_parameters(&coll, Some(ModelKind::Sdof), None, "a").unwrap();
        assert_eq!(p.parameters["mass_kg"], 3.0);
        assert!(model_parameters(&coll, Some(ModelKind::Plate), None, "a").is_err());
        let summary = json!({"rows": [
            {"label": "p1", "file": "a.csv", "status": "ok", "model": "ring", "parameters": {"kr_n_m2": 1.0}},
            {"label": "p2", "file": "b.csv", "status": "failed", "error": "bad", "model": "ring", "parameters": {}}
        ]});
        assert_eq!(
            model_parameters(&summary, None, Some("p1"), "s")
                .unwrap()
                .parameters["kr_n_m2"],
            1.0
        );
        let e = model_parameters(&summary, None, Some("p2"), "s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("failed") && e.contains("bad"), "{e}");
        assert!(model_parameters(&summary, None, None, "s").is_err());
        // The label as the user wrote it, or the row's output directory; a
        // label that two rows share needs the directory.
        let summary = json!({"rows": [
            {"label": "<b>one</b>&amp", "file": "a.csv", "output_dir": "_b_one__b__amp", "status": "ok", "model": "ring", "parameters": {"kr_n_m2": 1.0}},
            {"label": "dup", "file": "b.csv", "output_dir": "dup", "status": "ok", "model": "ring", "parameters": {"kr_n_m2": 2.0}},
            {"label": "dup", "file": "c.csv", "output_dir": "dup-2", "status": "ok", "model": "ring", "parameters": {"kr_n_m2": 3.0}}
        ]});
        let kr = |l: &str| {
            model_parameters(&summary, None, Some(l), "s").map(|p| p.parameters["kr_n_m2"])
        };
        assert_eq!(kr("<b>one</b>&amp").unwrap(), 1.0);
        assert_eq!(kr("_b_one__b__amp").unwrap(), 1.0);
        assert_eq!(kr("dup-2").unwrap(), 3.0);
        assert_eq!(kr("c.csv").unwrap(), 3.0);
        let e = kr("dup").unwrap_err().to_string();
        assert!(
            e.contains("2 rows have the label `dup`") && e.contains("dup, dup-2"),
            "{e}"
        );
        assert!(model_parameters(&json!({"model": "ring"}), None, None, "x").is_err());
        assert!(model_parameters(
            &json!({"model": "ring", "parameters": {"a": "b"}}),
            None,
            None,
            "x"
        )
        .is_err());
    }
}
