//! JSON Schemas (draft 2020-12) of tyrefit's output documents, and a small
//! validator for the subset of the vocabulary they use.
//!
//! - `fit` — `fit.json` / `fit --json`: a single fit document, or a
//!   collection (`fits`, `skipped`, `best_by_band`) when several models were
//!   fitted; both carry `"schema": "tyrefit.fit/1"`.
//! - `params` — what `simulate` reads back: any object with `model` and
//!   `parameters` (SI values by key). Every fit document and every row of a
//!   batch summary is one.
//! - `summary` — the batch `summary.json` (`"schema": "tyrefit.summary/1"`).
//!
//! The validator understands `type` (one name or a list; `integer` = a
//! number without fractional part), `const`, `enum`, `required`,
//! `properties`, `additionalProperties` (bool or schema), `items`,
//! `minItems`/`maxItems`, `minimum`/`maximum`, `anyOf` and local `$ref`s
//! (`#/$defs/NAME`). Other keywords (`$schema`, `$id`, `title`,
//! `description`) are annotations and ignored.

use serde_json::{json, Value};

use crate::error::{Error, Result};

/// Schema name of the batch summary.
pub const SUMMARY_SCHEMA: &str = "tyrefit.summary/1";

/// Names accepted by [`schema`].
pub const SCHEMA_NAMES: [&str; 3] = ["fit", "params", "summary"];

fn num_or_null() -> Value {
    json!({"type": ["number", "null"]})
}

fn numbers_by_key() -> Value {
    json!({
        "type": "object",
        "description": "SI values by JSON key (kr_n_m2, radius_m, ...); null when not computable",
        "additionalProperties": {"type": ["number", "null"]}
    })
}

fn model_enum() -> Value {
    json!({"enum": ["ring", "plate", "timoshenko", "sdof"]})
}

fn common_defs() -> Value {
    json!({
        "parameters": numbers_by_key(),
        "model": model_enum(),
        "source": {
            "type": "object",
            "required": ["path", "format", "sha256", "dataset"],
            "properties": {
                "path": {"type": ["string", "null"]},
                "format": {"type": ["string", "null"]},
                "sha256": {"type": ["string", "null"]},
                "dataset": {"type": ["integer", "null"], "minimum": 0},
                "quantity": {"enum": ["mobility", "accelerance", "receptance"], "description": "the file's quantity before conversion to mobility"},
                "unit": {"type": "string", "description": "the file's unit text as written"}
            }
        },
        "tool": {
            "type": "object",
            "required": ["name", "version"],
            "properties": {"name": {"type": "string"}, "version": {"type": "string"}}
        },
        "band": {
            "type": "object",
            "required": ["centre_hz", "lo_hz", "hi_hz", "points", "rms_db", "max_abs_db", "mean_db", "frac"],
            "properties": {
                "centre_hz": {"type": "number"},
                "lo_hz": {"type": "number"},
                "hi_hz": {"type": "number"},
                "points": {"type": "integer", "minimum": 0},
                "rms_db": num_or_null(),
                "max_abs_db": num_or_null(),
                "mean_db": num_or_null(),
                "frac": {"type": ["number", "null"], "minimum": 0, "maximum": 1}
            }
        },
        "residuals": {
            "type": ["object", "null"],
            "required": ["band_hz", "rms_db", "max_abs_db", "frac", "points", "third_octave"],
            "properties": {
                "band_hz": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
                "rms_db": num_or_null(),
                "max_abs_db": num_or_null(),
                "frac": {"type": ["number", "null"], "minimum": 0, "maximum": 1},
                "points": {"type": "integer", "minimum": 0},
                "third_octave": {"type": "array", "items": {"$ref": "#/$defs/band"}}
            }
        }
    })
}

/// Schema of `fit.json`.
pub fn fit_schema() -> Value {
    let mut defs = common_defs();
    let d = defs.as_object_mut().expect("defs object");
    d.insert(
        "resonance".into(),
        json!({
            "type": "object",
            "required": ["measured_hz", "model_hz", "order", "branch", "loss_factor"],
            "properties": {
                "measured_hz": {"type": "number", "description": "measured peak or given natural frequency, Hz"},
                "model_hz": {"type": "number", "description": "fitted model's natural frequency of the assigned mode, Hz"},
                "order": {"type": "integer"},
                "lateral_order": {"type": "integer"},
                "branch": {"type": "string"},
                "loss_factor": num_or_null()
            }
        }),
    );
    d.insert(
        "fit_document".into(),
        json!({
            "type": "object",
            "required": ["schema", "model", "parameters", "std_error", "free", "condition_number",
                         "undetermined", "resonances", "residuals", "convergence", "steps", "notes",
                         "source", "tool"],
            "properties": {
                "schema": {"const": "tyrefit.fit/1"},
                "model": {"$ref": "#/$defs/model"},
                "parameters": {"$ref": "#/$defs/parameters"},
                "std_error": {"$ref": "#/$defs/parameters"},
                "free": {"type": "array", "items": {"type": "string"}},
                "condition_number": num_or_null(),
                "undetermined": {"type": "array", "items": {"type": "string"}},
                "given": {"type": "array", "items": {"type": "string"}},
                "resonances": {"type": "array", "items": {"$ref": "#/$defs/resonance"}},
                "resonance_estimate": {"$ref": "#/$defs/parameters"},
                "procedure_estimate": {"$ref": "#/$defs/parameters"},
                "residuals": {"$ref": "#/$defs/residuals"},
                "convergence": {
                    "type": "object",
                    "required": ["converged", "iterations", "reason", "cost"],
                    "properties": {
                        "converged": {"type": "boolean"},
                        "iterations": {"type": "integer", "minimum": 0},
                        "reason": {"type": "string"},
                        "cost": num_or_null()
                    }
                },
                "steps": {"type": "array"},
                "notes": {"type": "array", "items": {"type": "string"}},
                "search": {"$ref": "#/$defs/search"},
                "resonance_source": {"enum": ["poles", "peaks"], "description": "where the fit took its measured resonances from (absent for a given list)"},
                "source": {"$ref": "#/$defs/source"},
                "tool": {"$ref": "#/$defs/tool"}
            }
        }),
    );
    d.insert(
        "search".into(),
        json!({
            "type": "object",
            "description": "The global stage (docs/identification.md): the model's own starts and a seeded space-filling design, each refined by least squares; the distinct minima (clustered in log-parameter space) best first; parameters that equally good minima (within ambiguity_db rms) put more than 10 % apart are ambiguous.",
            "required": ["starts", "seed", "ambiguity_db", "named_starts", "scored", "refined", "polished",
                         "best_start", "minima", "ambiguous", "at_bound", "noise_floor_db"],
            "properties": {
                "starts": {"type": "integer", "minimum": 0, "description": "space-filling starts"},
                "seed": {"type": "integer", "minimum": 0, "description": "seed of the design"},
                "ambiguity_db": {"type": "number", "minimum": 0, "description": "ambiguity threshold, dB rms"},
                "named_starts": {"type": "integer", "minimum": 0, "description": "the model's own starts: its estimate, alternative order assignments"},
                "scored": {"type": "integer", "minimum": 0},
                "refined": {"type": "integer", "minimum": 0},
                "polished": {"type": "integer", "minimum": 0},
                "best_start": {"type": "string"},
                "minima": {"type": "array", "items": {
                    "type": "object",
                    "required": ["rms_db", "cost", "parameters", "starts", "from", "converged"],
                    "properties": {
                        "rms_db": {"type": "number", "description": "rms of the level residuals on the refinement lines, dB"},
                        "cost": {"type": "number", "description": "½ Σ r² on the refinement lines"},
                        "parameters": {"$ref": "#/$defs/parameters"},
                        "starts": {"type": "integer", "minimum": 0},
                        "from": {"type": "string"},
                        "converged": {"type": "boolean"}
                    }
                }},
                "ambiguous": {"type": "array", "items": {
                    "type": "object",
                    "required": ["key", "range", "minima"],
                    "properties": {
                        "key": {"type": "string"},
                        "range": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
                        "minima": {"type": "integer", "minimum": 2}
                    }
                }},
                "at_bound": {"type": "array", "items": {
                    "type": "object",
                    "required": ["key", "value", "bound"],
                    "properties": {
                        "key": {"type": "string"},
                        "value": {"type": "number"},
                        "bound": {"type": ["number", "null"], "description": "0, the loss factors' 2, or null for ∞"}
                    }
                }},
                "noise_floor_db": num_or_null()
            }
        }),
    );
    d.insert(
        "fit_collection".into(),
        json!({
            "type": "object",
            "required": ["schema", "source", "tool", "fits", "skipped", "best_by_band"],
            "properties": {
                "schema": {"const": "tyrefit.fit/1"},
                "source": {"$ref": "#/$defs/source"},
                "tool": {"$ref": "#/$defs/tool"},
                "fits": {"type": "array", "items": {"$ref": "#/$defs/fit_document"}},
                "skipped": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["model", "reason"],
                        "properties": {"model": {"$ref": "#/$defs/model"}, "reason": {"type": "string"}}
                    }
                },
                "best_by_band": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "required": ["centre_hz", "nominal_hz", "lo_hz", "hi_hz", "points", "best", "rms_db", "within_validity"],
                        "properties": {
                            "centre_hz": {"type": "number"},
                            "nominal_hz": {"type": "number"},
                            "lo_hz": {"type": "number"},
                            "hi_hz": {"type": "number"},
                            "points": {"type": "integer", "minimum": 0},
                            "best": {"anyOf": [{"$ref": "#/$defs/model"}, {"type": "null"}]},
                            "best_any": {"anyOf": [{"$ref": "#/$defs/model"}, {"type": "null"}]},
                            "rms_db": {"type": "object", "additionalProperties": {"type": "number"}},
                            "within_validity": {"type": "array", "items": {"$ref": "#/$defs/model"}}
                        }
                    }
                }
            }
        }),
    );
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://tyrefit.invalid/schema/fit-1.json",
        "title": "tyrefit.fit/1",
        "description": "A fitted tyre model (or several fitted to the same data). SI units; levels in dB re 1 m/(N s).",
        "anyOf": [{"$ref": "#/$defs/fit_document"}, {"$ref": "#/$defs/fit_collection"}],
        "$defs": defs
    })
}

/// Schema of what `simulate` reads back (a fit document or a summary row).
pub fn params_schema() -> Value {
    use crate::model::{parameter_unit, plate, ring, sdof, timoshenko};
    // Per model: every key (SI unit in its description) and the keys
    // `simulate` cannot do without; the others default (0, or as documented).
    let timoshenko_required: Vec<&str> = timoshenko::KEYS
        .iter()
        .copied()
        .filter(|k| !timoshenko::OPTIONAL_ZERO.contains(k))
        .collect();
    let per_model = |name: &str, keys: &[&str], required: &[&str]| {
        let props: serde_json::Map<String, Value> = keys
            .iter()
            .map(|k| {
                let unit = parameter_unit(k);
                let d = if unit.is_empty() {
                    "dimensionless".to_string()
                } else {
                    unit.to_string()
                };
                (k.to_string(), json!({"type": "number", "description": d}))
            })
            .collect();
        json!({
            "type": "object",
            "properties": {
                "model": {"const": name},
                "parameters": {
                    "type": "object",
                    "required": required,
                    "properties": props,
                    "additionalProperties": false
                }
            }
        })
    };
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://tyrefit.invalid/schema/params-1.json",
        "title": "tyrefit parameters",
        "description": "A model and its parameters (SI, by JSON key): any fit document or successful batch summary row; what the simulate command reads as its parameters.",
        "type": "object",
        "required": ["model", "parameters"],
        "properties": {
            "model": model_enum(),
            "parameters": {"type": "object"}
        },
        "anyOf": [
            per_model("ring", &ring::RING_KEYS, &ring::RING_REQUIRED),
            per_model("plate", &plate::KEYS, &["lx_m", "ly_m", "mass_per_area_kg_m2", "bx_n_m", "by_n_m"]),
            per_model("timoshenko", &timoshenko::KEYS, &timoshenko_required),
            per_model("sdof", &sdof::KEYS, &["mass_kg", "stiffness_n_m"])
        ]
    })
}

/// Schema of the batch `summary.json`.
pub fn summary_schema() -> Value {
    let mut defs = common_defs();
    let d = defs.as_object_mut().expect("defs object");
    d.insert(
        "row".into(),
        json!({
            "type": "object",
            "required": ["label", "file", "pressure_bar", "pressure_pa", "model", "status", "error",
                         "parameters", "std_error", "rms_db", "max_abs_db", "frac", "output_dir"],
            "properties": {
                "label": {"type": "string", "description": "the label as the user wrote it (manifest `label`, else the file's stem)"},
                "file": {"type": "string", "description": "the file as given (manifest cell or argument)"},
                "pressure_bar": {"type": ["number", "null"], "description": "null when the file has no usable pressure (a failed row)"},
                "pressure_pa": {"type": ["number", "null"]},
                "model": {"$ref": "#/$defs/model"},
                "status": {"enum": ["ok", "failed", "not converged"]},
                "error": {"type": ["string", "null"]},
                "parameters": {"$ref": "#/$defs/parameters"},
                "std_error": {"$ref": "#/$defs/parameters"},
                "free": {"type": "array", "items": {"type": "string"}},
                "ambiguous": {"type": "array", "items": {"type": "string"}, "description": "parameters the global stage found ambiguous (equally good minima more than 10 % apart; ranges in the row's fit.json)"},
                "rms_db": num_or_null(),
                "max_abs_db": num_or_null(),
                "frac": num_or_null(),
                "output_dir": {
                    "type": ["string", "null"],
                    "description": "the row's report directory in the batch directory: the label with characters outside [A-Za-z0-9._-] replaced by `_`, never starting with `.`, `-2`, `-3`, … on repeats; null when no report was written"
                }
            }
        }),
    );
    d.insert(
        "trend".into(),
        json!({
            "type": "object",
            "required": ["parameter", "points", "slope_per_bar", "slope_per_pa", "intercept", "r_squared"],
            "properties": {
                "parameter": {"type": "string"},
                "points": {"type": "integer", "minimum": 0},
                "slope_per_bar": num_or_null(),
                "slope_per_pa": num_or_null(),
                "intercept": num_or_null(),
                "r_squared": num_or_null()
            }
        }),
    );
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://tyrefit.invalid/schema/summary-1.json",
        "title": "tyrefit.summary/1",
        "description": "One row per file of a batch, and each fitted parameter's least-squares line against pressure.",
        "type": "object",
        "required": ["schema", "tool", "model", "tyre", "rows", "trends", "failed"],
        "properties": {
            "schema": {"const": SUMMARY_SCHEMA},
            "tool": {"$ref": "#/$defs/tool"},
            "model": {"$ref": "#/$defs/model"},
            "tyre": {"type": ["string", "null"]},
            "rows": {"type": "array", "items": {"$ref": "#/$defs/row"}},
            "trends": {"type": "array", "items": {"$ref": "#/$defs/trend"}},
            "failed": {"type": "integer", "minimum": 0}
        },
        "$defs": defs
    })
}

/// The schema called `name` (`fit`, `params` or `summary`).
pub fn schema(name: &str) -> Result<Value> {
    match name {
        "fit" => Ok(fit_schema()),
        "params" => Ok(params_schema()),
        "summary" => Ok(summary_schema()),
        other => Err(Error::option(
            "schema",
            other,
            format!("unknown schema (expected {})", SCHEMA_NAMES.join(", ")),
        )),
    }
}

/// Validate `doc` against `schema`; returns every violation as
/// `"/json/pointer: message"` (empty when valid).
pub fn validate(schema: &Value, doc: &Value) -> Vec<String> {
    let mut errors = Vec::new();
    check(schema, schema, doc, "", &mut errors);
    errors
}

fn type_matches(t: &str, v: &Value) -> bool {
    match t {
        "null" => v.is_null(),
        "boolean" => v.is_boolean(),
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64() || v.as_f64().is_some_and(|x| x.fract() == 0.0),
        _ => false,
    }
}

fn resolve<'a>(root: &'a Value, reference: &str) -> Option<&'a Value> {
    let path = reference.strip_prefix("#")?;
    if path.is_empty() {
        return Some(root);
    }
    root.pointer(path)
}

fn check(root: &Value, schema: &Value, doc: &Value, at: &str, errors: &mut Vec<String>) {
    let Some(s) = schema.as_object() else {
        if schema == &Value::Bool(false) {
            errors.push(format!("{at}: no value is allowed here"));
        }
        return;
    };
    if let Some(r) = s.get("$ref").and_then(Value::as_str) {
        match resolve(root, r) {
            Some(target) => check(root, target, doc, at, errors),
            None => errors.push(format!("{at}: unresolvable $ref {r}")),
        }
    }
    if let Some(t) = s.get("type") {
        let ok = match t {
            Value::String(t) => type_matches(t, doc),
            Value::Array(ts) => ts
                .iter()
                .filter_map(Value::as_str)
                .any(|t| type_matches(t, doc)),
            _ => true,
        };
        if !ok {
            errors.push(format!("{at}: expected type {t}, got {}", short(doc)));
            return;
        }
    }
    if let Some(c) = s.get("const") {
        if c != doc {
            errors.push(format!("{at}: expected {c}, got {}", short(doc)));
        }
    }
    if let Some(Value::Array(options)) = s.get("enum") {
        if !options.contains(doc) {
            errors.push(format!(
                "{at}: {} is not one of {}",
                short(doc),
                Value::Array(options.clone())
            ));
        }
    }
    if let Some(Value::Array(options)) = s.get("anyOf") {
        let mut all = Vec::new();
        let ok = options.iter().any(|o| {
            let mut e = Vec::new();
            check(root, o, doc, at, &mut e);
            let pass = e.is_empty();
            all.extend(e);
            pass
        });
        if !ok {
            errors.push(format!(
                "{at}: matches none of the {} alternatives ({})",
                options.len(),
                all.join("; ")
            ));
        }
    }
    if let Some(x) = doc.as_f64() {
        if let Some(m) = s.get("minimum").and_then(Value::as_f64) {
            if x < m {
                errors.push(format!("{at}: {x} is below the minimum {m}"));
            }
        }
        if let Some(m) = s.get("maximum").and_then(Value::as_f64) {
            if x > m {
                errors.push(format!("{at}: {x} is above the maximum {m}"));
            }
        }
    }
    if let Some(obj) = doc.as_object() {
        if let Some(Value::Array(req)) = s.get("required") {
            for k in req.iter().filter_map(Value::as_str) {
                if !obj.contains_key(k) {
                    errors.push(format!("{at}: missing required key `{k}`"));
                }
            }
        }
        let props = s.get("properties").and_then(Value::as_object);
        for (k, v) in obj {
            let child = format!("{at}/{k}");
            match props.and_then(|p| p.get(k)) {
                Some(ps) => check(root, ps, v, &child, errors),
                None => {
                    if let Some(ap) = s.get("additionalProperties") {
                        check(root, ap, v, &child, errors);
                    }
                }
            }
        }
    }
    if let Some(arr) = doc.as_array() {
        if let Some(n) = s.get("minItems").and_then(Value::as_u64) {
            if (arr.len() as u64) < n {
                errors.push(format!("{at}: {} items, at least {n} required", arr.len()));
            }
        }
        if let Some(n) = s.get("maxItems").and_then(Value::as_u64) {
            if (arr.len() as u64) > n {
                errors.push(format!("{at}: {} items, at most {n} allowed", arr.len()));
            }
        }
        if let Some(items) = s.get("items") {
            for (i, v) in arr.iter().enumerate() {
                check(root, items, v, &format!("{at}/{i}"), errors);
            }
        }
    }
}

fn short(v: &Value) -> String {
    let t = v.to_string();
    if t.chars().count() > 60 {
        format!("{}…", t.chars().take(60).collect::<String>())
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validator_catches_each_keyword() {
        let s = json!({
            "type": "object",
            "required": ["a", "b"],
            "properties": {
                "a": {"type": "integer", "minimum": 0},
                "b": {"enum": ["x", "y"]},
                "c": {"type": "array", "items": {"$ref": "#/$defs/n"}, "maxItems": 2},
                "d": {"anyOf": [{"type": "string"}, {"type": "null"}]},
                "e": {"const": "k"}
            },
            "additionalProperties": false,
            "$defs": {"n": {"type": "number"}}
        });
        assert!(validate(
            &s,
            &json!({"a": 1, "b": "x", "c": [1.5], "d": null, "e": "k"})
        )
        .is_empty());
        let bad = json!({"a": 1.5, "b": "z", "c": [1, "q", 3], "d": 3, "e": "j", "f": 0});
        let e = validate(&s, &bad);
        let joined = e.join("\n");
        for needle in [
            "/a: expected type",
            "/b: \"z\" is not one of",
            "/c/1: expected type",
            "/c: 3 items",
            "/d: matches none",
            "/e: expected \"k\"",
            "/f: no value",
        ] {
            assert!(joined.contains(needle), "{needle} not in {joined}");
        }
        assert!(validate(&s, &json!({"a": -1, "b": "x"}))[0].contains("below the minimum"));
        assert!(validate(&s, &json!({"b": "x"}))[0].contains("missing required key `a`"));
    }

    #[test]
    fn schemas_are_self_consistent() {
        for name in SCHEMA_NAMES {
            let s = schema(name).unwrap();
            // Every $ref resolves.
            let text = s.to_string();
            for part in text.split("\"$ref\":\"").skip(1) {
                let r = &part[..part.find('"').unwrap()];
                assert!(resolve(&s, r).is_some(), "{name}: {r}");
            }
        }
        assert!(schema("nope").is_err());
    }
}
