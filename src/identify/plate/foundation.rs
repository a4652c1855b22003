//! Step 1 of the plate identification: the Winkler foundation s (and η_s) from
//! the rim–tyre anti-resonance (mass–spring–mass, paper Eq. 22–23,
//! `docs/plate.md` §4.1).

use crate::error::Result;
use crate::frf::Frf;
use crate::identify::resonances::{find_antiresonances, PeakSettings};
use crate::identify::steps::{FoundationStep, Skipped, Stage, Step};
use crate::model::mass_spring::foundation_from_antiresonance;
use crate::params::keys::*;

use super::{Setup, Working};

/// Result of the foundation step.
#[derive(Debug, Clone, PartialEq)]
pub struct FoundationEstimate {
    /// Anti-resonance found, Hz.
    pub antiresonance_hz: f64,
    /// Foundation stiffness s, N/m³ (Eq. 23).
    pub s_n_m3: f64,
    /// Half-power loss factor of 1/|Y| around the anti-resonance.
    pub eta_s: Option<f64>,
    /// Band searched, Hz.
    pub search_band_hz: (f64, f64),
}

/// Step 1: s (and η_s) from the lowest anti-resonance of `mobility` in
/// `search_band_hz` with the rim mass (Eq. 22–23). `Ok(None)` when there is none.
pub fn foundation_step(
    mobility: &Frf,
    rim_mass_kg: f64,
    lx_m: f64,
    ly_m: f64,
    search_band_hz: (f64, f64),
    prominence_db: f64,
) -> Result<Option<FoundationEstimate>> {
    let anti = find_antiresonances(
        mobility,
        &PeakSettings {
            band_hz: Some(search_band_hz),
            prominence_db,
        },
    )?;
    let Some(first) = anti.first() else {
        return Ok(None);
    };
    let s = foundation_from_antiresonance(first.frequency_hz, rim_mass_kg, lx_m, ly_m)?;
    Ok(Some(FoundationEstimate {
        antiresonance_hz: first.frequency_hz,
        s_n_m3: s,
        eta_s: first.loss_factor,
        search_band_hz,
    }))
}

/// What step 1 hands on: the anti-resonance it used (it bounds the fit band
/// from below and decides whether s, η_s are held in the refinement).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Foundation {
    /// The rim anti-resonance, Hz (`None` when the step was skipped).
    pub antiresonance_hz: Option<f64>,
}

/// Step 1 on the working estimate: s, η_s from the anti-resonance below the
/// first resonance peak, or the step skipped with a note saying why.
pub(super) fn run(setup: &Setup<'_>, work: &mut Working) -> Foundation {
    let mut antiresonance_hz = None;
    match (&setup.mobility, setup.rim_mass_kg) {
        (None, _) => {
            work.notes
                .push("foundation step skipped: no mobility data (resonances only)".into());
            work.steps
                .push(Step::Foundation(Stage::Skipped(Skipped::because(
                    "no mobility data",
                ))));
        }
        (Some(_), None) => {
            work.notes.push(
                "foundation step skipped: rig.rim_mass_kg is missing from the tyre description \
                 (s = ω₁² m_rim/(lx ly) needs the rim mass)"
                    .into(),
            );
            work.steps
                .push(Step::Foundation(Stage::Skipped(Skipped::because(
                    "rig.rim_mass_kg missing",
                ))));
        }
        (Some(y), Some(m_rim)) => {
            let (data_lo, data_hi) = setup.data_band_hz;
            let hi = setup.first_peak_hz.unwrap_or(data_hi);
            let band = (data_lo, hi);
            let found = if hi > data_lo {
                foundation_step(
                    y,
                    m_rim,
                    setup.lx_m,
                    setup.ly_m,
                    band,
                    setup.options.prominence_db,
                )
            } else {
                Ok(None)
            };
            match found {
                Ok(Some(fe)) => {
                    antiresonance_hz = Some(fe.antiresonance_hz);
                    work.put(setup, S_N_M3, fe.s_n_m3);
                    work.determined.push(S_N_M3);
                    if let Some(eta) = fe.eta_s {
                        work.put(setup, ETA_S, eta);
                        work.determined.push(ETA_S);
                    } else {
                        work.notes.push(
                            "η_s: the half-power width of the anti-resonance is not inside the data"
                                .into(),
                        );
                    }
                    work.steps
                        .push(Step::Foundation(Stage::Done(FoundationStep {
                            search_band_hz: band,
                            antiresonance_hz: fe.antiresonance_hz,
                            rim_mass_kg: m_rim,
                            lx_m: setup.lx_m,
                            ly_m: setup.ly_m,
                            s_n_m3: fe.s_n_m3,
                            eta_s: fe.eta_s,
                            equation: "s = (2π f1)² m_rim / (lx ly) (Eq. 22-23)".into(),
                        })));
                }
                Ok(None) | Err(_) => {
                    work.notes.push(format!(
                        "foundation step skipped: no anti-resonance found between {:.1} and {:.1} Hz \
                         (below the first resonance)",
                        band.0, band.1
                    ));
                    work.steps.push(Step::Foundation(Stage::Skipped(Skipped {
                        search_band_hz: Some(band),
                        ..Skipped::because("no anti-resonance in the band")
                    })));
                }
            }
        }
    }

    if setup.mobility.is_some()
        && !work.determined.contains(&S_N_M3)
        && !setup.plate_section.contains_key(S_N_M3)
    {
        let named = setup.named_free(S_N_M3);
        let s = work.est.get(S_N_M3).copied().unwrap_or(0.0);
        work.notes.push(if named {
            "s_n_m3: not identified by the foundation step; the refinement (the `free` option) determines it"
                .to_string()
        } else {
            format!(
                "s_n_m3 held at {} N/m³ ({}): the foundation step did not identify it; give s_n_m3 in [plate] or name it in the `free` option to fit it",
                s,
                if s == 0.0 {
                    "no Winkler foundation"
                } else {
                    "from the tyre description"
                }
            )
        });
    }
    Foundation { antiresonance_hz }
}
