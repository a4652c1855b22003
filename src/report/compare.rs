//! Comparing several fitted models band by band, and the multi-model
//! `fit.json` document.
//!
//! For the comparison every model is evaluated on the whole measured grid
//! (all lines with f > 0), not only on its own fit band, and
//! [`crate::identify::residuals::compute`] gives each model's
//! one-third-octave table. In every band the model with the smallest RMS
//! level difference `√(mean (L_model − L_measured)²)` among the models whose
//! validity band contains the band centre is the best one (`best`); the
//! smallest over all models regardless of validity is `best_any`, so a model
//! that happens to match outside its range is shown but not chosen. This is
//! the paper's comparison (ring below ≈400 Hz, plate above) measured on the
//! user's own data.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::frf::Frf;
use crate::identify::residuals::{self, third_octave_index, third_octave_nominal};
use crate::model::{MobilityModel, ModelKind};
use crate::report::document::{FitDocument, SourceInfo, ToolInfo, FIT_SCHEMA};

/// A model `fit --model all` could not fit, with the reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedModel {
    /// Model name.
    pub model: ModelKind,
    /// Why it was skipped (missing tyre section, failed fit, ...).
    pub reason: String,
}

/// Which model fits best in one one-third-octave band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandWinner {
    /// Exact band centre `10^(k/10)`, Hz.
    pub centre_hz: f64,
    /// Nominal centre as printed (IEC 61260 preferred number), Hz.
    pub nominal_hz: f64,
    /// Lower band edge, Hz.
    pub lo_hz: f64,
    /// Upper band edge, Hz.
    pub hi_hz: f64,
    /// Lines of the measurement in the band.
    pub points: usize,
    /// Model with the smallest RMS level difference among those valid in
    /// this band (None when no valid model has a level there).
    pub best: Option<ModelKind>,
    /// Model with the smallest RMS level difference regardless of validity
    /// (None when no model has a level there).
    #[serde(default)]
    pub best_any: Option<ModelKind>,
    /// RMS level difference per model name in this band, dB (models without a value are absent).
    pub rms_db: BTreeMap<String, f64>,
    /// Models whose validity band contains the band centre.
    pub within_validity: Vec<ModelKind>,
}

/// `fit.json` when several models were fitted (or some were skipped):
/// schema `tyrefit.fit/1`, one [`FitDocument`] per fitted model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FitCollection {
    /// Always [`FIT_SCHEMA`].
    pub schema: String,
    /// Input provenance (shared by all fits).
    pub source: SourceInfo,
    /// Writer.
    pub tool: ToolInfo,
    /// One document per fitted model, in `ModelKind::ALL` order of the input.
    pub fits: Vec<FitDocument>,
    /// Models that were not fitted, with the reason.
    pub skipped: Vec<SkippedModel>,
    /// Per one-third-octave band of the measurement, the best model.
    pub best_by_band: Vec<BandWinner>,
}

impl FitCollection {
    /// Assemble a collection.
    pub fn new(
        fits: Vec<FitDocument>,
        source: SourceInfo,
        skipped: &[(ModelKind, String)],
        best_by_band: Vec<BandWinner>,
    ) -> Self {
        FitCollection {
            schema: FIT_SCHEMA.into(),
            source,
            tool: ToolInfo::default(),
            fits,
            skipped: skipped
                .iter()
                .map(|(m, r)| SkippedModel {
                    model: *m,
                    reason: r.clone(),
                })
                .collect(),
            best_by_band,
        }
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("fit collection serialises")
    }
}

/// Best model per one-third-octave band of `measured` (mobility, any
/// quantity converted by the caller) among `models`, over all lines with
/// f > 0. Returns an empty table when there is nothing to compare.
pub fn best_by_band(measured: &Frf, models: &[&dyn MobilityModel]) -> Vec<BandWinner> {
    let curves: Vec<Vec<num_complex::Complex64>> = models
        .iter()
        .map(|m| m.mobility(measured.frequency_hz()))
        .collect();
    best_by_band_curves(measured, models, &curves)
}

/// [`best_by_band`] with each model's mobility already evaluated on the
/// measured grid (`curves[i]` for `models[i]`, one value per measured line).
pub fn best_by_band_curves(
    measured: &Frf,
    models: &[&dyn MobilityModel],
    curves: &[Vec<num_complex::Complex64>],
) -> Vec<BandWinner> {
    let idx: Vec<usize> = (0..measured.len())
        .filter(|&i| measured.frequency_hz()[i] > 0.0)
        .collect();
    if idx.is_empty() || models.is_empty() {
        return Vec::new();
    }
    let f: Vec<f64> = idx.iter().map(|&i| measured.frequency_hz()[i]).collect();
    let ym: Vec<_> = idx.iter().map(|&i| measured.values()[i]).collect();
    let band = (f[0], f[f.len() - 1]);
    let tables: Vec<(ModelKind, (f64, f64), residuals::Residuals)> = models
        .iter()
        .zip(curves)
        .map(|(m, y)| {
            let ya: Vec<_> = idx.iter().map(|&i| y[i]).collect();
            (
                m.kind(),
                m.validity_band_hz(),
                residuals::compute(&f, &ym, &ya, band),
            )
        })
        .collect();
    // Band indices present in the measurement.
    let mut ks: Vec<i32> = f.iter().map(|&x| third_octave_index(x)).collect();
    ks.dedup();
    ks.iter()
        .map(|&k| {
            let (lo_hz, centre_hz, hi_hz) = residuals::third_octave_band(k);
            let points = f.iter().filter(|&&x| third_octave_index(x) == k).count();
            let mut rms_db = BTreeMap::new();
            let mut best: Option<(ModelKind, f64)> = None;
            let mut best_any: Option<(ModelKind, f64)> = None;
            let mut within_validity = Vec::new();
            for (kind, valid, table) in &tables {
                let is_valid = centre_hz >= valid.0 && centre_hz <= valid.1;
                if is_valid {
                    within_validity.push(*kind);
                }
                let row = table
                    .third_octave
                    .iter()
                    .find(|b| third_octave_index(b.centre_hz) == k);
                if let Some(b) = row {
                    if b.rms_db.is_finite() {
                        rms_db.insert(kind.name().to_string(), b.rms_db);
                        if best_any.is_none_or(|(_, r)| b.rms_db < r) {
                            best_any = Some((*kind, b.rms_db));
                        }
                        if is_valid && best.is_none_or(|(_, r)| b.rms_db < r) {
                            best = Some((*kind, b.rms_db));
                        }
                    }
                }
            }
            BandWinner {
                centre_hz,
                nominal_hz: third_octave_nominal(k),
                lo_hz,
                hi_hz,
                points,
                best: best.map(|(k, _)| k),
                best_any: best_any.map(|(k, _)| k),
                rms_db,
                within_validity,
            }
        })
        .collect()
}

/// Contiguous runs of bands won by the same model: (model, lo_hz, hi_hz), for
/// a one-line conclusion such as "ring 20–400 Hz, plate 400–2000 Hz".
pub fn winner_runs(table: &[BandWinner]) -> Vec<(ModelKind, f64, f64)> {
    let mut out: Vec<(ModelKind, f64, f64)> = Vec::new();
    for b in table {
        let Some(m) = b.best else { continue };
        match out.last_mut() {
            Some((lm, _, hi)) if *lm == m => *hi = b.hi_hz,
            _ => out.push((m, b.lo_hz, b.hi_hz)),
        }
    }
    out
}
