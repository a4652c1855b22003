//! Step 2 of the plate identification: the bending stiffnesses from the
//! high-band mean of Re Y, `Y∞ = 1/(8 √(m″ Bxy))` (paper Eq. 24,
//! `docs/plate.md` §4.1), and η_b from the half-power widths of peaks there.

use crate::error::{Error, Result};
use crate::identify::resonances::fit_resonances;
use crate::identify::steps::{BendingStep, Skipped, Stage, Step};
use crate::model::ModelKind;
use crate::params::keys::*;

use super::{median, Setup, Working};

/// Step 2: `Bxy = 1/(64 m″ ⟨Re Y⟩²)` from the mean real part of the mobility (Eq. 24 inverted).
pub fn bxy_from_mean_real_mobility(mean_re_mobility: f64, mass_per_area_kg_m2: f64) -> f64 {
    1.0 / (64.0 * mass_per_area_kg_m2 * mean_re_mobility * mean_re_mobility)
}

/// Step 2: `Bx = √r Bxy`, `By = Bxy/√r` for the ratio `r = Bx/By` (so `√(Bx By) = Bxy`).
pub fn bx_by_from_bxy(bxy_n_m: f64, ratio: f64) -> (f64, f64) {
    (ratio.sqrt() * bxy_n_m, bxy_n_m / ratio.sqrt())
}

/// Step 2 on the working estimate: Bx, By (and η_b) from the high band
/// (`FitOptions::high_band_hz`, default the top octave of the data). Fails
/// when Bx or By is then neither determined nor given; η_b falls back to 0.1.
pub(super) fn run(setup: &Setup<'_>, work: &mut Working) -> Result<()> {
    let options = setup.options;
    if let Some(y) = &setup.mobility {
        let data_hi = setup.data_band_hz.1;
        let hb = options.high_band_hz.unwrap_or((0.5 * data_hi, data_hi));
        match y.band(hb.0, hb.1) {
            Ok(h) => {
                let mean_re: f64 = h.values().iter().map(|v| v.re).sum::<f64>() / h.len() as f64;
                if mean_re > 0.0 {
                    let bxy = bxy_from_mean_real_mobility(mean_re, setup.mass_per_area_kg_m2);
                    let (bx, by) = bx_by_from_bxy(bxy, options.bx_by_ratio);
                    work.put(setup, BX_N_M, bx);
                    work.put(setup, BY_N_M, by);
                    if !setup.is_fixed(BXY_N_M) {
                        work.est.remove(BXY_N_M);
                    }
                    work.determined.extend([BX_N_M, BY_N_M]);
                    // η_b from the resonances (peaks or poles) in the high band.
                    let peaks =
                        fit_resonances(y, hb, options.prominence_db, options.resonance_source)
                            .map(|found| found.resonances)
                            .unwrap_or_default();
                    let mut etas: Vec<f64> = peaks.iter().filter_map(|r| r.loss_factor).collect();
                    let eta_b = median(&mut etas);
                    if let Some(e) = eta_b {
                        work.put(setup, ETA_B, e);
                    } else {
                        work.notes.push(format!(
                            "η_b: no resonance peak with a half-power width in the high band {:.0}–{:.0} Hz; \
                             the refinement starts from η_b = {}",
                            hb.0,
                            hb.1,
                            work.est.get(ETA_B).copied().unwrap_or(0.1)
                        ));
                    }
                    work.determined.push(ETA_B);
                    work.steps.push(Step::Bending(Stage::Done(BendingStep {
                        high_band_hz: hb,
                        lines: h.len(),
                        mean_re_mobility_m_n_s: mean_re,
                        bxy_n_m: bxy,
                        bx_by_ratio: options.bx_by_ratio,
                        bx_n_m: bx,
                        by_n_m: by,
                        eta_b_peaks_hz: peaks.iter().map(|r| r.frequency_hz).collect(),
                        eta_b,
                        equation: "Re Y -> 1/(8 sqrt(m'' Bxy)) (Eq. 24)".into(),
                    })));
                } else {
                    work.notes.push(format!(
                        "bending step failed: mean Re Y over {:.0}–{:.0} Hz is {mean_re:e} (not positive)",
                        hb.0, hb.1
                    ));
                    work.steps.push(Step::Bending(Stage::Skipped(Skipped {
                        high_band_hz: Some(hb),
                        ..Skipped::because("mean Re Y not positive")
                    })));
                }
            }
            Err(e) if options.high_band_hz.is_some() => {
                return Err(Error::option(
                    "high_band",
                    format!("{}–{} Hz", hb.0, hb.1),
                    e.to_string(),
                ));
            }
            Err(e) => {
                work.notes.push(format!("bending step skipped: {e}"));
                work.steps
                    .push(Step::Bending(Stage::Skipped(Skipped::because(
                        e.to_string(),
                    ))));
            }
        }
    } else {
        work.steps
            .push(Step::Bending(Stage::Skipped(Skipped::because(
                "no mobility data",
            ))));
    }
    for k in [BX_N_M, BY_N_M] {
        if !work.est.contains_key(k) {
            return Err(Error::NotInTyre {
                model: ModelKind::Plate,
                key: k.into(),
                why: if setup.mobility.is_some() {
                    "not determined: the bending step failed (see the mean of Re Y in the high band) \
                     and it is not given in the [plate] section"
                } else {
                    "not determined (no mobility data) and not given in the [plate] section"
                }
                .into(),
            });
        }
    }
    if !work.est.contains_key(ETA_B) {
        work.put(setup, ETA_B, 0.1);
    }
    Ok(())
}
