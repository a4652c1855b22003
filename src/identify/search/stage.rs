//! The whole-curve stage of every model's fit, global: the model's estimate
//! and its alternative starts, plus the space-filling design, through
//! [`super::run`], with the results in parameter units by key
//! (docs/identification.md).

use std::collections::BTreeMap;

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::search::{
    self, noise, FreeParameter, LevelData, NamedStart, Problem, SearchOptions, SearchSummary,
};
use crate::identify::Convergence;
use crate::model::{MobilityModel, Parameters};

/// The design range of a free parameter is its physical range narrowed to
/// ×/÷ this factor around the estimate (loss factors keep their full range).
pub const DESIGN_WINDOW: f64 = 10.0;

/// What the global whole-curve stage found.
pub struct CurveStage {
    /// The model at the best minimum (every parameter).
    pub model: Box<dyn MobilityModel>,
    /// Standard errors of the free parameters (finite ones), SI by key.
    pub std_error: Parameters,
    /// Condition number of the scaled Jacobian at the best minimum (when finite).
    pub condition_number: Option<f64>,
    /// Free parameters the data do not determine there.
    pub undetermined: Vec<String>,
    /// How the best minimum's refinement ended.
    pub convergence: Convergence,
    /// Lines of the refinement.
    pub lines: usize,
    /// rms of the level residuals on those lines, dB.
    pub rms_db: f64,
    /// The data's noise floor over the band at full resolution, dB.
    pub noise_floor_db: Option<f64>,
    /// The search's record (the `search` block of `fit.json`).
    pub summary: SearchSummary,
    /// Notes: starts moved inside the physical range, ambiguity, bounds.
    pub notes: Vec<String>,
}

/// Levels of a mobility `frf` (all its lines) for the search.
pub fn level_data(frf: &Frf) -> LevelData {
    LevelData::new(frf.frequency_hz(), frf.values(), frf.coherence())
}

/// Refine `free` parameters of `start` (the model's estimate, every parameter
/// set) against the mobility lines `band` (already the fit band, full
/// resolution) with the global stage: the estimate first, then the `alternatives`
/// (labelled parameter sets; free keys they lack take the estimate's value),
/// then `options.starts` design points; refined on at most `max_lines` lines
/// (every k-th). Errors when no start can be refined.
pub fn refine_globally(
    start: &dyn MobilityModel,
    band: &Frf,
    free: &[String],
    alternatives: &[(String, Parameters)],
    max_lines: usize,
    options: &SearchOptions,
) -> Result<CurveStage> {
    let p0 = start.parameters();
    let mut notes = Vec::new();
    let mut params: Vec<FreeParameter> = Vec::with_capacity(free.len());
    for k in free {
        let v = *p0.get(k).ok_or_else(|| {
            Error::parameter(
                k.clone(),
                format!("not a parameter of the {} model", start.kind()),
            )
        })?;
        params.push(FreeParameter::new(k, Some(v).filter(|v| *v > 0.0))?.around(v, DESIGN_WINDOW));
    }
    // A start value outside the maps' domain (a clamped tension of 0, a loss
    // factor of 0 or above 2) starts at the edge of the physical range instead.
    let mut first = Vec::with_capacity(free.len());
    for (p, k) in params.iter().zip(free) {
        let v = p0[k];
        let ok = match p.transform {
            search::Transform::Log => v > 0.0 && v.is_finite(),
            search::Transform::Logistic { hi } => v > 0.0 && v < hi,
        };
        if ok {
            first.push(v);
        } else {
            let (lo, hi) = p.physical_range;
            let w = if v > 0.0 { hi } else { lo };
            notes.push(format!(
                "refinement: `{k}` started at {w} (the estimate gave {v}, outside its range)"
            ));
            first.push(w);
        }
    }
    let mut named = vec![NamedStart {
        label: "estimate".into(),
        values: first.clone(),
    }];
    for (label, alt) in alternatives {
        named.push(NamedStart {
            label: label.clone(),
            values: free
                .iter()
                .zip(&first)
                .map(|(k, v0)| alt.get(k).copied().filter(|v| *v > 0.0).unwrap_or(*v0))
                .collect(),
        });
    }
    let all = level_data(band);
    let fine = all.uniform(max_lines);
    let screen = all.logarithmic(search::SCREEN_LINES);
    let noise_floor_db = noise::noise_floor_db(&all.level_db);
    let problem = Problem {
        model: start,
        free: &params,
        screen: &screen,
        fine: &fine,
        noise_floor_db,
    };
    let res = search::run(&problem, &named, options)?;
    let std_error: BTreeMap<String, f64> = free
        .iter()
        .zip(&res.lsq.std_error)
        .filter(|(_, s)| s.is_finite())
        .map(|(k, s)| (k.clone(), *s))
        .collect();
    let undetermined = res
        .lsq
        .undetermined
        .iter()
        .map(|&i| free[i].clone())
        .collect();
    notes.extend(res.summary.notes());
    Ok(CurveStage {
        model: res.model,
        std_error,
        condition_number: Some(res.lsq.condition_number).filter(|c| c.is_finite()),
        undetermined,
        convergence: res.lsq.convergence.clone(),
        lines: fine.len(),
        rms_db: fine.rms_db(&res.lsq.residuals),
        noise_floor_db,
        summary: res.summary,
        notes,
    })
}

/// The `suspect minimum` note when a fit's rms `rms_db` (over the band) is far
/// above the data's noise floor ([`noise::is_suspect`]).
pub fn suspect_note(rms_db: f64, noise_floor_db: Option<f64>) -> Option<String> {
    let floor = noise_floor_db?;
    noise::is_suspect(rms_db, floor).then(|| noise::suspect_note(rms_db, floor))
}
