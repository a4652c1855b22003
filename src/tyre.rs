//! Tyre description files (`--tyre FILE`, TOML or JSON by extension).
//!
//! Sections: `ring`, `plate`, `timoshenko`, `sdof` (model parameters by their
//! JSON keys), `geometry` (`rim_radius_m`, `section_width_m`,
//! `sidewall_height_m`, `tread_thickness_m`), `material` (`young_pa`,
//! `poisson`, `density_kg_m3`), `rig` (`pressure_pa`, `rim_mass_kg`,
//! `tyre_mass_kg`), and `fe` (finite-element settings). Each model module
//! derives what it needs from these (see `RingModel::from_tyre` etc.).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};
use crate::model::Parameters;

/// Sections every tyre file may have; anything else is rejected as a typo.
pub const KNOWN_SECTIONS: [&str; 10] = [
    "name",
    "notes",
    "ring",
    "plate",
    "timoshenko",
    "sdof",
    "geometry",
    "material",
    "rig",
    "fe",
];

/// A parsed tyre description.
#[derive(Debug, Clone, Default)]
pub struct TyreDescription {
    /// File it was read from (empty for an in-memory description).
    pub path: Option<PathBuf>,
    /// The whole document as JSON (TOML is converted).
    pub document: BTreeMap<String, Value>,
}

impl TyreDescription {
    /// Read a TOML (`.toml`) or JSON (`.json`) tyre file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let document: BTreeMap<String, Value> = match ext.as_str() {
            "toml" => {
                let v: toml::Table = toml::from_str(&text).map_err(|e| {
                    let line = e
                        .span()
                        .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
                    Error::parse(path, line, format!("invalid TOML: {}", e.message()))
                })?;
                let json =
                    serde_json::to_value(v).map_err(|e| Error::parse(path, None, e.to_string()))?;
                match json {
                    Value::Object(m) => m.into_iter().collect(),
                    _ => return Err(Error::parse(path, None, "expected a table at top level")),
                }
            }
            "json" => {
                let v: Value = serde_json::from_str(&text).map_err(|e| {
                    Error::parse(path, Some(e.line()), format!("invalid JSON: {e}"))
                })?;
                match v {
                    Value::Object(m) => m.into_iter().collect(),
                    _ => return Err(Error::parse(path, None, "expected an object at top level")),
                }
            }
            _ => {
                return Err(Error::Usage(format!(
                    "{}: tyre files must end in .toml or .json",
                    path.display()
                )))
            }
        };
        for k in document.keys() {
            if !KNOWN_SECTIONS.contains(&k.as_str()) {
                return Err(Error::parse(
                    path,
                    None,
                    format!(
                        "unknown section `{k}` (known: {})",
                        KNOWN_SECTIONS.join(", ")
                    ),
                ));
            }
        }
        Ok(TyreDescription {
            path: Some(path.to_path_buf()),
            document,
        })
    }

    /// An in-memory description from sections of numbers (tests, batch).
    pub fn from_sections(sections: &[(&str, &Parameters)]) -> Self {
        let mut document = BTreeMap::new();
        for (name, p) in sections {
            let obj: serde_json::Map<String, Value> = p
                .iter()
                .map(|(k, v)| (k.clone(), Value::from(*v)))
                .collect();
            document.insert(name.to_string(), Value::Object(obj));
        }
        TyreDescription {
            path: None,
            document,
        }
    }

    /// The file's path for messages, or `tyre description` for an in-memory one.
    pub fn label(&self) -> String {
        self.path
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "tyre description".into())
    }

    /// True when the section exists.
    pub fn has_section(&self, section: &str) -> bool {
        self.document.contains_key(section)
    }

    /// The numeric entries of a section (empty when absent). A non-numeric
    /// value is an error naming the file, section and key.
    pub fn section_numbers(&self, section: &str) -> Result<Parameters> {
        let mut out = Parameters::new();
        match self.document.get(section) {
            None => {}
            Some(Value::Object(m)) => {
                for (k, v) in m {
                    match v.as_f64() {
                        Some(x) if x.is_finite() => {
                            out.insert(k.clone(), x);
                        }
                        _ => {
                            return Err(Error::parse(
                                self.label(),
                                None,
                                format!("[{section}] {k}: expected a finite number, got {v}"),
                            ))
                        }
                    }
                }
            }
            Some(other) => {
                return Err(Error::parse(
                    self.label(),
                    None,
                    format!("`{section}` must be a section (table), got {other}"),
                ))
            }
        }
        Ok(out)
    }

    /// One number from a section, if present.
    pub fn number(&self, section: &str, key: &str) -> Result<Option<f64>> {
        Ok(self.section_numbers(section)?.get(key).copied())
    }

    /// Set (or override) one number, e.g. the pressure of a batch file.
    pub fn set_number(&mut self, section: &str, key: &str, value: f64) {
        let entry = self
            .document
            .entry(section.to_string())
            .or_insert_with(|| Value::Object(Default::default()));
        if let Value::Object(m) = entry {
            m.insert(key.to_string(), Value::from(value));
        }
    }

    /// The raw value of a section (for non-numeric settings such as FE mesh paths).
    pub fn raw_section(&self, section: &str) -> Option<&Value> {
        self.document.get(section)
    }
}
