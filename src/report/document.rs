//! The `tyrefit.fit/1` JSON document: one fitted model with its provenance.

use std::path::Path;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::{Convergence, FitOutcome, MatchedResonance, Residuals};
use crate::model::{ModelKind, Parameters};

/// Schema name written in every fit document.
pub const FIT_SCHEMA: &str = "tyrefit.fit/1";

/// The file a fit was made from.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SourceInfo {
    /// Path as given.
    pub path: Option<String>,
    /// `csv`, `uff58`, `uff58b`, `resonances` (a list of frequencies), ...
    pub format: Option<String>,
    /// SHA-256 of the file's bytes, hex.
    pub sha256: Option<String>,
    /// Dataset index within the file.
    pub dataset: Option<usize>,
    /// Quantity of the file's values (`mobility`, `accelerance`, `receptance`)
    /// before tyrefit converted them to mobility.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    /// The file's unit text, as written (e.g. `g/N`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
}

impl SourceInfo {
    /// Describe a loaded FRF, hashing its file.
    pub fn from_frf(frf: &Frf) -> Result<Self> {
        let sha256 = match &frf.metadata().source_path {
            Some(p) => Some(sha256_file(Path::new(p))?),
            None => None,
        };
        Ok(SourceInfo {
            path: frf.metadata().source_path.clone(),
            format: Some(frf.metadata().format.clone()),
            sha256,
            dataset: frf.metadata().dataset_index,
            quantity: Some(frf.quantity().name().to_string()),
            unit: frf.metadata().original_unit.clone(),
        })
    }
}

/// Hex SHA-256 of a file.
pub fn sha256_file(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let digest = Sha256::digest(&bytes);
    Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
}

/// Name and version of the tool that wrote a document.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToolInfo {
    /// `tyrefit`.
    pub name: String,
    /// Crate version.
    pub version: String,
}

impl Default for ToolInfo {
    fn default() -> Self {
        ToolInfo {
            name: env!("CARGO_PKG_NAME").into(),
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// One fitted model as written to `fit.json` / `--json` (schema `tyrefit.fit/1`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitDocument {
    /// Always [`FIT_SCHEMA`].
    pub schema: String,
    /// Model name.
    pub model: ModelKind,
    /// Every parameter of the fitted model, SI, by key.
    #[serde(with = "nan_map")]
    pub parameters: Parameters,
    /// Standard errors of the identified parameters (`null` when not computable).
    #[serde(with = "nan_map")]
    pub std_error: Parameters,
    /// Identified parameter names.
    pub free: Vec<String>,
    /// Condition number of the scaled Jacobian.
    pub condition_number: Option<f64>,
    /// Parameters the data do not determine.
    pub undetermined: Vec<String>,
    /// Parameters held at the value given in the tyre file's model section.
    #[serde(default)]
    pub given: Vec<String>,
    /// Measured vs model resonances.
    pub resonances: Vec<MatchedResonance>,
    /// Where the measured resonances came from: `poles` or `peaks`
    /// ([`FitOutcome::resonance_source`]); absent for a given list.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub resonance_source: Option<crate::identify::resonances::ResonanceSource>,
    /// Ring/beam: the resonance (Eq. 10) solution with the half-power loss
    /// factors, the start of the refinement.
    #[serde(skip_serializing_if = "Option::is_none", default, with = "nan_map_opt")]
    pub resonance_estimate: Option<Parameters>,
    /// Plate: the Appendix A step-by-step estimate before refinement.
    #[serde(skip_serializing_if = "Option::is_none", default, with = "nan_map_opt")]
    pub procedure_estimate: Option<Parameters>,
    /// Residuals over the fit band.
    pub residuals: Option<Residuals>,
    /// Optimiser status.
    pub convergence: Convergence,
    /// Procedure steps and what each used.
    pub steps: Vec<crate::identify::Step>,
    /// Remarks.
    pub notes: Vec<String>,
    /// The global stage: starts, seed and the distinct minima, best first
    /// (absent when no whole-curve stage ran).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub search: Option<crate::identify::search::SearchSummary>,
    /// Input provenance.
    pub source: SourceInfo,
    /// Writer.
    pub tool: ToolInfo,
}

impl FitDocument {
    /// Wrap an outcome with its source.
    pub fn new(outcome: &FitOutcome, source: SourceInfo) -> Self {
        let (mut resonance_estimate, mut procedure_estimate) = (None, None);
        if let Some(e) = &outcome.estimate {
            if e.name == "procedure_estimate" {
                procedure_estimate = Some(e.parameters.clone());
            } else {
                resonance_estimate = Some(e.parameters.clone());
            }
        }
        FitDocument {
            schema: FIT_SCHEMA.into(),
            model: outcome.model,
            parameters: outcome.parameters.clone(),
            std_error: outcome.std_error.clone(),
            free: outcome.free.clone(),
            condition_number: outcome.condition_number,
            undetermined: outcome.undetermined.clone(),
            given: outcome.given.clone(),
            resonances: outcome.resonances.clone(),
            resonance_source: outcome.resonance_source(),
            resonance_estimate,
            procedure_estimate,
            residuals: outcome.residuals.clone(),
            convergence: outcome.convergence.clone(),
            steps: outcome.steps.clone(),
            notes: outcome.notes.clone(),
            search: outcome.search.clone(),
            source,
            tool: ToolInfo::default(),
        }
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("fit document serialises")
    }
}

/// Serde for [`Parameters`] maps that may hold NaN/∞ (an undetermined
/// standard error): written as JSON `null`, read back as NaN, so documents
/// round-trip.
pub mod nan_map {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    use crate::model::Parameters;

    /// NaN/∞ → `null`.
    pub fn serialize<S: Serializer>(m: &Parameters, s: S) -> Result<S::Ok, S::Error> {
        let out: std::collections::BTreeMap<&String, Option<f64>> = m
            .iter()
            .map(|(k, v)| (k, v.is_finite().then_some(*v)))
            .collect();
        out.serialize(s)
    }

    /// `null` → NaN.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Parameters, D::Error> {
        let m = std::collections::BTreeMap::<String, Option<f64>>::deserialize(d)?;
        Ok(m.into_iter()
            .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
            .collect())
    }
}

/// [`nan_map`] for an optional map.
pub mod nan_map_opt {
    use serde::{Deserialize, Deserializer, Serializer};

    use crate::model::Parameters;

    /// None → `null`; values as [`super::nan_map`].
    pub fn serialize<S: Serializer>(m: &Option<Parameters>, s: S) -> Result<S::Ok, S::Error> {
        match m {
            Some(m) => super::nan_map::serialize(m, s),
            None => s.serialize_none(),
        }
    }

    /// `null` → None.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Parameters>, D::Error> {
        let m = Option::<std::collections::BTreeMap<String, Option<f64>>>::deserialize(d)?;
        Ok(m.map(|m| {
            m.into_iter()
                .map(|(k, v)| (k, v.unwrap_or(f64::NAN)))
                .collect()
        }))
    }
}
