//! Tyre description files (`--tyre FILE`, TOML or JSON by extension).
//!
//! Sections: `ring`, `plate`, `timoshenko`, `sdof` (model parameters by their
//! JSON keys), `geometry` (`rim_radius_m`, `section_width_m`,
//! `sidewall_height_m`, `tread_thickness_m`), `material` (`young_pa`,
//! `poisson`, `density_kg_m3`), `rig` (`pressure_pa`, `rim_mass_kg`,
//! `tyre_mass_kg`, and the receiver of a transfer measurement, the paper's position 2:
//! `receiver_theta_rad` from the drive, `receiver_z_m` across the tread from its
//! centre), and `fe` (finite-element settings). Each model module
//! derives what it needs from these (see `RingModel::from_tyre` etc.).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};
use crate::params::keys::*;
use crate::params::{ModelKind, Parameters};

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

/// Keys of the shared sections (`[rig]`, `[geometry]`, `[material]`); any
/// other key there is an error at load.
pub const SHARED_KEYS: [(&str, &[&str]); 3] = [
    (
        "rig",
        &[
            PRESSURE_PA,
            RIM_MASS_KG,
            TYRE_MASS_KG,
            RECEIVER_THETA_RAD,
            RECEIVER_Z_M,
        ],
    ),
    (
        "geometry",
        &[
            RIM_RADIUS_M,
            SECTION_WIDTH_M,
            SIDEWALL_HEIGHT_M,
            TREAD_THICKNESS_M,
        ],
    ),
    ("material", &[YOUNG_PA, POISSON, DENSITY_KG_M3]),
];

/// A parsed tyre description: its sections are known ones, the keys of its
/// shared and model sections are checked (the fields are private so that
/// this holds; build one with [`TyreDescription::load`],
/// [`TyreDescription::from_json`] or [`TyreDescription::from_sections`]).
#[derive(Debug, Clone, Default)]
pub struct TyreDescription {
    /// File it was read from (empty for an in-memory description).
    path: Option<PathBuf>,
    /// The whole document as JSON (TOML is converted).
    document: BTreeMap<String, Value>,
}

impl TyreDescription {
    /// Read a TOML (`.toml`) or JSON (`.json`) tyre file: parse it, then
    /// check its sections, the keys of the shared and model sections and the
    /// ranges of the shared values, each error located in the file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let document = read_document(path, &text, &ext)?;
        check_sections(path, &document)?;
        let toml_text = (ext == "toml").then_some(text.as_str());
        check_keys(path, &document, toml_text)?;
        let tyre = TyreDescription {
            path: Some(path.to_path_buf()),
            document,
        };
        if let Some((section, key, why)) = tyre.out_of_range() {
            return Err(Error::TyreValue {
                path: path.display().to_string(),
                line: toml_text.and_then(|t| toml_key_line(t, section, key)),
                section: section.into(),
                key: key.into(),
                why,
            });
        }
        Ok(tyre)
    }

    /// The first value of the shared sections (`rig`, `geometry`, `material`) outside
    /// its physical range: (section, key, what it must be). Model sections are checked
    /// by their models.
    fn out_of_range(&self) -> Option<(&'static str, &'static str, String)> {
        type Rule = (&'static str, &'static str, fn(f64) -> bool, &'static str);
        const RULES: [Rule; 10] = [
            (
                "rig",
                PRESSURE_PA,
                |v| v >= 0.0,
                "must be ≥ 0 Pa (gauge pressure)",
            ),
            ("rig", RIM_MASS_KG, |v| v > 0.0, "must be > 0 kg"),
            ("rig", TYRE_MASS_KG, |v| v > 0.0, "must be > 0 kg"),
            ("geometry", RIM_RADIUS_M, |v| v > 0.0, "must be > 0 m"),
            ("geometry", SECTION_WIDTH_M, |v| v > 0.0, "must be > 0 m"),
            ("geometry", SIDEWALL_HEIGHT_M, |v| v > 0.0, "must be > 0 m"),
            ("geometry", TREAD_THICKNESS_M, |v| v > 0.0, "must be > 0 m"),
            ("material", YOUNG_PA, |v| v > 0.0, "must be > 0 Pa"),
            ("material", DENSITY_KG_M3, |v| v > 0.0, "must be > 0 kg/m³"),
            (
                "material",
                POISSON,
                |v| v > -1.0 && v < 0.5,
                "must be in (−1, 0.5)",
            ),
        ];
        for (section, key, ok, what) in RULES {
            let v = self
                .document
                .get(section)
                .and_then(|s| s.get(key))
                .and_then(Value::as_f64);
            if let Some(v) = v {
                if !ok(v) {
                    return Some((section, key, format!("{what} (got {v})")));
                }
            }
        }
        None
    }

    /// An in-memory description from a JSON object of sections, checked as
    /// a file is (messages name it `tyre description`).
    pub fn from_json(value: Value) -> Result<Self> {
        let Value::Object(map) = value else {
            let label = Path::new("tyre description");
            return Err(Error::parse(label, None, "expected an object of sections"));
        };
        Self::from_document(map.into_iter().collect())
    }

    /// A description from its sections (e.g. a Python dict converted to JSON
    /// values), checked exactly as [`TyreDescription::load`] checks a file:
    /// unknown sections, unknown keys of the shared and model sections, shared
    /// values out of range. Messages name `tyre description`.
    pub fn from_document(document: BTreeMap<String, Value>) -> Result<Self> {
        let label = Path::new("tyre description");
        check_sections(label, &document)?;
        check_keys(label, &document, None)?;
        let tyre = TyreDescription {
            path: None,
            document,
        };
        if let Some((section, key, why)) = tyre.out_of_range() {
            return Err(Error::TyreValue {
                path: label.display().to_string(),
                line: None,
                section: section.into(),
                key: key.into(),
                why,
            });
        }
        Ok(tyre)
    }

    /// The file it was read from (None for an in-memory description).
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// Remove a section (e.g. to see what a model derives without it).
    pub fn remove_section(&mut self, section: &str) -> Option<Value> {
        self.document.remove(section)
    }

    /// Remove one key of a section; true if it was there.
    pub fn remove_key(&mut self, section: &str, key: &str) -> bool {
        match self.document.get_mut(section) {
            Some(Value::Object(m)) => m.remove(key).is_some(),
            _ => false,
        }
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
                            return Err(Error::TyreValue {
                                path: self.label(),
                                line: None,
                                section: section.into(),
                                key: k.clone(),
                                why: format!("expected a finite number, got {v}"),
                            })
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

    /// A parameter error about a value of `section`, located in this file
    /// ([`Error::TyreValue`]): `parameter `radius_m`: must be > 0` becomes
    /// `t.toml: [ring] radius_m: must be > 0`. Other errors pass unchanged.
    /// For code that checks the numbers of [`Self::section_numbers`].
    pub fn locate(&self, section: &str, error: Error) -> Error {
        let (key, why) = match error {
            Error::InvalidParameter { key, why } => (key, why),
            Error::UnknownParameter { model, key } => (
                key,
                format!(
                    "not a {model} parameter (known: {})",
                    model.keys().join(", ")
                ),
            ),
            other => return other,
        };
        Error::TyreValue {
            path: self.label(),
            line: None,
            section: section.into(),
            key,
            why,
        }
    }
}

/// The document of a tyre file's text, as JSON (TOML converted; a NaN or
/// infinite TOML float refused where the file wrote it).
fn read_document(path: &Path, text: &str, ext: &str) -> Result<BTreeMap<String, Value>> {
    let document: BTreeMap<String, Value> = match ext {
        "toml" => {
            let v: toml::Table = toml::from_str(text).map_err(|e| {
                let line = e
                    .span()
                    .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
                Error::parse(path, line, format!("invalid TOML: {}", e.message()))
            })?;
            // JSON has no NaN or infinity (they would turn into `null`): refuse them
            // here, where the TOML value still says what the file wrote
            if let Some((section, key, x)) = non_finite_float(&v) {
                let shown = if x.is_nan() {
                    "nan".to_string()
                } else {
                    format!("{x}")
                };
                let name = if section.is_empty() {
                    key.clone()
                } else {
                    format!("[{section}] {key}")
                };
                return Err(Error::parse(
                    path,
                    toml_key_line(text, &section, &key),
                    format!("{name}: expected a finite number, got {shown}"),
                ));
            }
            let json =
                serde_json::to_value(v).map_err(|e| Error::parse(path, None, e.to_string()))?;
            match json {
                Value::Object(m) => m.into_iter().collect(),
                _ => return Err(Error::parse(path, None, "expected a table at top level")),
            }
        }
        "json" => {
            let v: Value = serde_json::from_str(text)
                .map_err(|e| Error::parse(path, Some(e.line()), format!("invalid JSON: {e}")))?;
            match v {
                Value::Object(m) => m.into_iter().collect(),
                _ => return Err(Error::parse(path, None, "expected an object at top level")),
            }
        }
        _ => {
            return Err(Error::parse(
                path,
                None,
                "tyre files must end in .toml or .json",
            ))
        }
    };
    Ok(document)
}

/// Every top-level key is a known section.
fn check_sections(path: &Path, document: &BTreeMap<String, Value>) -> Result<()> {
    match document
        .keys()
        .find(|k| !KNOWN_SECTIONS.contains(&k.as_str()))
    {
        Some(k) => Err(Error::parse(
            path,
            None,
            format!(
                "unknown section `{k}` (known: {})",
                KNOWN_SECTIONS.join(", ")
            ),
        )),
        None => Ok(()),
    }
}

/// The shared sections have a fixed set of keys (a misspelt one, say
/// `rim_mas_kg`, would otherwise be ignored and its default used), and the
/// model sections hold their model's parameters by key: an unknown key is
/// refused here, with its line, whichever model is fitted.
fn check_keys(
    path: &Path,
    document: &BTreeMap<String, Value>,
    toml_text: Option<&str>,
) -> Result<()> {
    let unknown = |section: &str, key: &str, known: &[&str], what: String| Error::TyreValue {
        path: path.display().to_string(),
        line: toml_text.and_then(|t| toml_key_line(t, section, key)),
        section: section.into(),
        key: key.into(),
        why: format!("{what} (known: {})", known.join(", ")),
    };
    let keys_of = |section: &str| match document.get(section) {
        Some(Value::Object(map)) => map.keys().cloned().collect(),
        _ => Vec::new(),
    };
    for (section, known) in SHARED_KEYS {
        if let Some(k) = keys_of(section)
            .iter()
            .find(|k| !known.contains(&k.as_str()))
        {
            return Err(unknown(section, k, known, "unknown key".into()));
        }
    }
    for kind in ModelKind::ALL {
        let known = kind.keys();
        if let Some(k) = keys_of(kind.name())
            .iter()
            .find(|k| !known.contains(&k.as_str()))
        {
            return Err(unknown(
                kind.name(),
                k,
                known,
                format!("not a {kind} parameter"),
            ));
        }
    }
    Ok(())
}

/// The first NaN or infinite float in a TOML document: (section, key, value).
/// A top-level key is reported with an empty section; nested tables and arrays
/// are named with dots and `[i]` (`fe.grooves[1]`).
fn non_finite_float(doc: &toml::Table) -> Option<(String, String, f64)> {
    fn walk(v: &toml::Value, name: String, out: &mut Option<(String, f64)>) {
        if out.is_some() {
            return;
        }
        match v {
            toml::Value::Float(x) if !x.is_finite() => *out = Some((name, *x)),
            toml::Value::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    walk(e, format!("{name}[{i}]"), out);
                }
            }
            toml::Value::Table(t) => {
                for (k, e) in t {
                    walk(e, format!("{name}.{k}"), out);
                }
            }
            _ => {}
        }
    }
    for (section, v) in doc {
        let mut found = None;
        match v {
            toml::Value::Table(t) => {
                for (k, e) in t {
                    walk(e, k.clone(), &mut found);
                    if let Some((key, x)) = found {
                        return Some((section.clone(), key, x));
                    }
                }
            }
            other => {
                walk(other, section.clone(), &mut found);
                if let Some((key, x)) = found {
                    return Some((String::new(), key, x));
                }
            }
        }
    }
    None
}

/// 1-based line of `key = ...` inside `[section]` of a TOML text (best effort:
/// plain `[section]` headers and bare or quoted keys; None when not found).
fn toml_key_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[') {
            if let Some(end) = h.find(']') {
                current = h[..end].trim().to_string();
                continue;
            }
        }
        if current != section {
            continue;
        }
        if let Some((k, _)) = t.split_once('=') {
            if k.trim().trim_matches(['"', '\'']) == key {
                return Some(i + 1);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<TyreDescription> {
        let dir = tempfile::tempdir().expect("tempdir");
        let p = dir.path().join("t.toml");
        std::fs::write(&p, text).expect("write");
        TyreDescription::load(&p)
    }

    #[test]
    fn nan_and_inf_are_named_as_written() {
        for (v, shown) in [("nan", "got nan"), ("inf", "got inf"), ("-inf", "got -inf")] {
            let e = load(&format!("[ring]\nradius_m = 0.3\nei_n_m2 = {v}\n"))
                .expect_err(v)
                .to_string();
            assert!(
                e.contains("t.toml:3: [ring] ei_n_m2: expected a finite number"),
                "{e}"
            );
            assert!(e.ends_with(shown), "{e}");
            assert!(!e.contains("null"), "{e}");
        }
        let e = load("[fe]\ngrooves = [0.1, nan]\n")
            .expect_err("array")
            .to_string();
        assert!(
            e.contains("[fe] grooves[1]: expected a finite number, got nan"),
            "{e}"
        );
    }

    #[test]
    fn shared_sections_out_of_range_are_refused_with_their_line() {
        for (section, line, want) in [
            (
                "[rig]\npressure_pa = -2e5\n",
                2,
                "[rig] pressure_pa: must be ≥ 0 Pa",
            ),
            (
                "[rig]\nrim_mass_kg = 8\n\ntyre_mass_kg = -1\n",
                4,
                "[rig] tyre_mass_kg: must be > 0 kg",
            ),
            (
                "[material]\npoisson = 0.5\n",
                2,
                "[material] poisson: must be in (−1, 0.5)",
            ),
            (
                "[geometry]\nrim_radius_m = 0\n",
                2,
                "[geometry] rim_radius_m: must be > 0 m",
            ),
        ] {
            let e = load(section).unwrap_err().to_string();
            assert!(e.contains(&format!(":{line}: {want}")), "{e}");
        }
        // in range: fine (0 Pa is an uninflated tyre)
        load("[rig]\npressure_pa = 0\nrim_mass_kg = 8\n").unwrap();
    }

    #[test]
    fn parameter_errors_are_located_in_the_file() {
        let t = load("[ring]\nradius_m = -0.275\n").expect("loads");
        let e = t
            .locate(
                "ring",
                Error::parameter(RADIUS_M, "must be > 0 (got -0.275)"),
            )
            .to_string();
        assert!(
            e.ends_with("t.toml: [ring] radius_m: must be > 0 (got -0.275)"),
            "{e}"
        );
        let other = t.locate("ring", Error::fit(None, "x")).to_string();
        assert_eq!(other, "identification: x");
    }
}
