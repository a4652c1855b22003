//! Identification of the orthotropic plate (SPEC §4.1, paper Appendix A after
//! Andersson et al. 2001), then a whole-curve refinement.
//!
//! Steps, each recorded in `FitOutcome::steps` with what it used:
//!
//! 1. **Foundation s** from the rim–tyre anti-resonance f₁ (mass–spring–mass,
//!    Eq. 22–23): `s = (2πf₁)² m_rim / (lx ly)`, `m_rim = rig.rim_mass_kg`; η_s
//!    from the half-power width of 1/|Y| around f₁. The anti-resonance is sought
//!    below the first resonance peak of the data.
//! 2. **Bending**: `Y∞ = 1/(8 √(m″ Bxy))` (Eq. 24) fitted to the mean of Re Y over
//!    the high band (default: the top octave of the data):
//!    `Bxy = 1/(64 m″ ⟨Re Y⟩²)`, `Bx = √r Bxy`, `By = Bxy/√r` with `r = Bx/By`
//!    (`FitOptions::bx_by_ratio`, default 2); η_b from the half-power widths of
//!    peaks in the high band when there are any.
//! 3. **Tensions**: each resonance f_j below 1.9× the first one is taken as
//!    lateral order 1, circumferential order m_j (frequency order, or
//!    `FitOptions::orders`), giving
//!    `kx² T0x + ky₁² T0y = m″(2πf_j)² − (Bx kx⁴ + 2 Bxy kx² ky₁² + By ky₁⁴) − s`;
//!    solved by non-negative least squares (rows scaled by `m″(2πf_j)²`).
//! 4. **η_t** from the resonances' half-power loss factors:
//!    `η_j D = η_t D_T + η_b D_B + η_s s` per resonance (D_T, D_B the tension and
//!    bending parts of D_{1,m}), median over the resonances.
//! 5. **Refinement** of the free parameters against the whole level curve
//!    ([`crate::identify::curve::refine`], on by default).
//!
//! Parameters given in the tyre file's `plate` section are held fixed unless
//! named in `FitOptions::free`; the default free set is what steps 1–4 could
//! determine from the data at hand.

use std::f64::consts::PI;

use crate::identify::steps::{
    BendingStep, EtaTStep, FoundationStep, PlateRefinementStep, Skipped, Stage, Step, TensionsStep,
};
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::curve;
use crate::identify::lsq::LsqSettings;
use crate::identify::residuals;
use crate::identify::resonances::{find_antiresonances, find_peaks, PeakSettings, Resonance};
use crate::identify::{Convergence, FitOptions, FitOutcome, MatchedResonance, NamedEstimate};
use crate::model::mass_spring::foundation_from_antiresonance;
use crate::model::plate::PlateModel;
use crate::model::{MobilityModel, ModelKind, Parameters};
use crate::params::keys::*;
use crate::params::require;
use crate::tyre::TyreDescription;

/// Most lines passed to the whole-curve refinement (every k-th line of the band is kept).
pub const MAX_REFINE_LINES: usize = 800;

/// Resonances above this multiple of the first one are not taken as lateral order 1.
pub const LATERAL_ONE_SPAN: f64 = 1.9;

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

/// Step 2: `Bxy = 1/(64 m″ ⟨Re Y⟩²)` from the mean real part of the mobility (Eq. 24 inverted).
pub fn bxy_from_mean_real_mobility(mean_re_mobility: f64, mass_per_area_kg_m2: f64) -> f64 {
    1.0 / (64.0 * mass_per_area_kg_m2 * mean_re_mobility * mean_re_mobility)
}

/// Step 2: `Bx = √r Bxy`, `By = Bxy/√r` for the ratio `r = Bx/By` (so `√(Bx By) = Bxy`).
pub fn bx_by_from_bxy(bxy_n_m: f64, ratio: f64) -> (f64, f64) {
    (ratio.sqrt() * bxy_n_m, bxy_n_m / ratio.sqrt())
}

/// Step 3: non-negative least squares for (T0x, T0y) from rows
/// `a_j T0x + b_j T0y = c_j` (already weighted). Returns `(t0x, t0y, rank)`;
/// with rank 1 (all `a_j/b_j` equal) T0x is held at `t0x_fallback`.
pub fn nnls_tensions(rows: &[(f64, f64, f64)], t0x_fallback: f64) -> (f64, f64, usize) {
    let (mut saa, mut sab, mut sbb, mut sac, mut sbc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for &(a, b, c) in rows {
        saa += a * a;
        sab += a * b;
        sbb += b * b;
        sac += a * c;
        sbc += b * c;
    }
    let det = saa * sbb - sab * sab;
    let cost = |x: f64, y: f64| -> f64 {
        rows.iter()
            .map(|&(a, b, c)| (a * x + b * y - c).powi(2))
            .sum()
    };
    let only_y = |x: f64| -> f64 {
        if sbb > 0.0 {
            ((sbc - sab * x) / sbb).max(0.0)
        } else {
            0.0
        }
    };
    if det <= 1e-10 * saa.max(1e-300) * sbb {
        let x = t0x_fallback.max(0.0);
        return (x, only_y(x), 1);
    }
    let x = (sbb * sac - sab * sbc) / det;
    let y = (saa * sbc - sab * sac) / det;
    if x >= 0.0 && y >= 0.0 {
        return (x, y, 2);
    }
    // Active set: one of the two at zero.
    let cand = [
        (0.0, only_y(0.0)),
        (if saa > 0.0 { (sac / saa).max(0.0) } else { 0.0 }, 0.0),
    ];
    let best = if cost(cand[0].0, cand[0].1) <= cost(cand[1].0, cand[1].1) {
        cand[0]
    } else {
        cand[1]
    };
    (best.0, best.1, 2)
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Parts of `D_{n=1,m}` (real parts of the stiffnesses): (tension, bending, foundation).
fn d_parts(p: &Parameters, m: i64) -> (f64, f64, f64) {
    let g = |k: &str| p.get(k).copied().unwrap_or(0.0);
    let kx = 2.0 * PI * m as f64 / g(LX_M);
    let ky = PI / g(LY_M);
    let bxy = p
        .get(BXY_N_M)
        .copied()
        .unwrap_or_else(|| (g(BX_N_M) * g(BY_N_M)).sqrt());
    let (kx2, ky2) = (kx * kx, ky * ky);
    let bend = g(BX_N_M) * kx2 * kx2 + 2.0 * bxy * kx2 * ky2 + g(BY_N_M) * ky2 * ky2;
    let tens = g(T0X_N_M) * kx2 + g(T0Y_N_M) * ky2;
    (tens, bend, g(S_N_M3))
}

/// Keep every k-th line so that at most `max_lines` remain.
fn decimate(frf: &Frf, max_lines: usize) -> Frf {
    frf.thin(max_lines)
}

/// The plate parameters a fit starts from ([`PlateModel::from_tyre`]), with
/// the dimensions and surface mass it cannot do without.
pub fn given_for_fit(tyre: &TyreDescription) -> Result<(Parameters, Vec<String>)> {
    let (given, derived) = PlateModel::from_tyre(tyre)?;
    for key in [LX_M, LY_M, MASS_PER_AREA_KG_M2] {
        if !given.contains_key(key) {
            return Err(Error::NotInTyre {
                model: ModelKind::Plate,
                key: key.into(),
                why: "needed to fit the plate: give it in the [plate] section, or give a [ring] section \
                 (radius_m, width_m, mass_per_length_kg_m) or geometry + material"
                    .into(),
            });
        }
    }
    Ok((given, derived))
}

/// Fit the plate model (SPEC §4.1): `frf` is a measured mobility (any quantity;
/// converted), or `None` with `options.resonances_hz` (tension step only).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    fit_procedure(frf, tyre, options).map(|o| super::finish(ModelKind::Plate, tyre, o))
}

fn fit_procedure(
    frf: Option<&Frf>,
    tyre: &TyreDescription,
    options: &FitOptions,
) -> Result<FitOutcome> {
    let (given, derived) = given_for_fit(tyre)?;
    let mut notes: Vec<String> = derived
        .iter()
        .map(|d| format!("derived from the tyre description: {d}"))
        .collect();
    let mut steps: Vec<Step> = Vec::new();
    if !(options.bx_by_ratio.is_finite() && options.bx_by_ratio > 0.0) {
        return Err(Error::option(
            "bx_by_ratio",
            options.bx_by_ratio,
            "must be a positive number",
        ));
    }
    let lx = require(&given, ModelKind::Plate, LX_M)?;
    let ly = require(&given, ModelKind::Plate, LY_M)?;
    let mpp = require(&given, ModelKind::Plate, MASS_PER_AREA_KG_M2)?;
    // Keys the tyre file fixed (its own plate section, and derived dimensions).
    let plate_section = tyre.section_numbers("plate")?;
    let rim_mass = tyre.number("rig", RIM_MASS_KG)?;
    if let Some(m) = rim_mass {
        if !(m.is_finite() && m > 0.0) {
            return Err(tyre.locate(
                "rig",
                Error::parameter(RIM_MASS_KG, format!("must be > 0 kg (got {m})")),
            ));
        }
    }
    // A parameter given in the plate section and not named free keeps its value.
    let is_fixed = |k: &str| {
        plate_section.contains_key(k)
            && !options
                .free
                .as_ref()
                .is_some_and(|f| f.iter().any(|x| x == k))
    };
    let put = |est: &mut Parameters, k: &str, v: f64| {
        if !is_fixed(k) {
            est.insert(k.to_string(), v);
        }
    };

    let y = match frf {
        Some(f) => Some(f.mobility()?),
        None => None,
    };
    // Working estimate: given values, then the steps' results.
    let mut est = given.clone();
    let mut determined: Vec<&'static str> = Vec::new();

    let (data_lo, data_hi) = match &y {
        Some(y) => (y.frequency_hz()[0], y.frequency_hz()[y.len() - 1]),
        None => (0.0, 0.0),
    };
    let first_peak_hz = match &y {
        Some(y) => find_peaks(
            y,
            &PeakSettings {
                band_hz: None,
                prominence_db: options.prominence_db,
            },
        )
        .ok()
        .and_then(|p| p.first().map(|r| r.frequency_hz)),
        None => None,
    };

    // ---- Step 1: foundation s from the rim anti-resonance.
    let mut antiresonance_hz = None;
    match (&y, rim_mass) {
        (None, _) => {
            notes.push("foundation step skipped: no mobility data (resonances only)".into());
            steps.push(Step::Foundation(Stage::Skipped(Skipped::because(
                "no mobility data",
            ))));
        }
        (Some(_), None) => {
            notes.push(
                "foundation step skipped: rig.rim_mass_kg is missing from the tyre description \
                 (s = ω₁² m_rim/(lx ly) needs the rim mass)"
                    .into(),
            );
            steps.push(Step::Foundation(Stage::Skipped(Skipped::because(
                "rig.rim_mass_kg missing",
            ))));
        }
        (Some(y), Some(m_rim)) => {
            let hi = first_peak_hz.unwrap_or(data_hi);
            let band = (data_lo, hi);
            let found = if hi > data_lo {
                foundation_step(y, m_rim, lx, ly, band, options.prominence_db)
            } else {
                Ok(None)
            };
            match found {
                Ok(Some(fe)) => {
                    antiresonance_hz = Some(fe.antiresonance_hz);
                    put(&mut est, S_N_M3, fe.s_n_m3);
                    determined.push(S_N_M3);
                    if let Some(eta) = fe.eta_s {
                        put(&mut est, ETA_S, eta);
                        determined.push(ETA_S);
                    } else {
                        notes.push(
                            "η_s: the half-power width of the anti-resonance is not inside the data"
                                .into(),
                        );
                    }
                    steps.push(Step::Foundation(Stage::Done(FoundationStep {
                        search_band_hz: band,
                        antiresonance_hz: fe.antiresonance_hz,
                        rim_mass_kg: m_rim,
                        lx_m: lx,
                        ly_m: ly,
                        s_n_m3: fe.s_n_m3,
                        eta_s: fe.eta_s,
                        equation: "s = (2π f1)² m_rim / (lx ly) (Eq. 22-23)".into(),
                    })));
                }
                Ok(None) | Err(_) => {
                    notes.push(format!(
                        "foundation step skipped: no anti-resonance found between {:.1} and {:.1} Hz \
                         (below the first resonance)",
                        band.0, band.1
                    ));
                    steps.push(Step::Foundation(Stage::Skipped(Skipped {
                        search_band_hz: Some(band),
                        ..Skipped::because("no anti-resonance in the band")
                    })));
                }
            }
        }
    }

    if y.is_some() && !determined.contains(&S_N_M3) && !plate_section.contains_key(S_N_M3) {
        let named = options
            .free
            .as_ref()
            .is_some_and(|f| f.iter().any(|x| x == S_N_M3));
        notes.push(if named {
            "s_n_m3: not identified by the foundation step; the refinement (--free) determines it"
                .to_string()
        } else {
            format!(
                "s_n_m3 held at {} N/m³ ({}): the foundation step did not identify it; give s_n_m3 in [plate] or name it in --free to fit it",
                est.get(S_N_M3).copied().unwrap_or(0.0),
                if est.get(S_N_M3).copied().unwrap_or(0.0) == 0.0 {
                    "no Winkler foundation"
                } else {
                    "from the tyre description"
                }
            )
        });
    }

    // Fit band: the data (or the option), above the plate's lower validity limit
    // and above the rim–tyre mass–spring–mass region.
    let band = match (options.band_hz, &y) {
        (Some(b), _) => b,
        (None, Some(_)) => {
            let mut lo = data_lo.max(50.0);
            if let Some(fa) = antiresonance_hz {
                lo = lo.max(3.0 * fa);
            }
            (lo.min(data_hi), data_hi)
        }
        (None, None) => (0.0, f64::INFINITY),
    };

    // ---- Step 2: bending from the high-band mean of Re Y.
    if let Some(y) = &y {
        let hb = options.high_band_hz.unwrap_or((0.5 * data_hi, data_hi));
        match y.band(hb.0, hb.1) {
            Ok(h) => {
                let mean_re: f64 = h.values().iter().map(|v| v.re).sum::<f64>() / h.len() as f64;
                if mean_re > 0.0 {
                    let bxy = bxy_from_mean_real_mobility(mean_re, mpp);
                    let (bx, by) = bx_by_from_bxy(bxy, options.bx_by_ratio);
                    put(&mut est, BX_N_M, bx);
                    put(&mut est, BY_N_M, by);
                    if !is_fixed(BXY_N_M) {
                        est.remove(BXY_N_M);
                    }
                    determined.extend([BX_N_M, BY_N_M]);
                    // η_b from peaks in the high band.
                    let peaks = find_peaks(
                        y,
                        &PeakSettings {
                            band_hz: Some(hb),
                            prominence_db: options.prominence_db,
                        },
                    )
                    .unwrap_or_default();
                    let mut etas: Vec<f64> = peaks.iter().filter_map(|r| r.loss_factor).collect();
                    let eta_b = median(&mut etas);
                    if let Some(e) = eta_b {
                        put(&mut est, ETA_B, e);
                    } else {
                        notes.push(format!(
                            "η_b: no resonance peak with a half-power width in the high band {:.0}–{:.0} Hz; \
                             the refinement starts from η_b = {}",
                            hb.0,
                            hb.1,
                            est.get(ETA_B).copied().unwrap_or(0.1)
                        ));
                    }
                    determined.push(ETA_B);
                    steps.push(Step::Bending(Stage::Done(BendingStep {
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
                    notes.push(format!(
                        "bending step failed: mean Re Y over {:.0}–{:.0} Hz is {mean_re:e} (not positive)",
                        hb.0, hb.1
                    ));
                    steps.push(Step::Bending(Stage::Skipped(Skipped {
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
                notes.push(format!("bending step skipped: {e}"));
                steps.push(Step::Bending(Stage::Skipped(Skipped::because(
                    e.to_string(),
                ))));
            }
        }
    } else {
        steps.push(Step::Bending(Stage::Skipped(Skipped::because(
            "no mobility data",
        ))));
    }
    for k in [BX_N_M, BY_N_M] {
        if !est.contains_key(k) {
            return Err(Error::NotInTyre {
                model: ModelKind::Plate,
                key: k.into(),
                why: if y.is_some() {
                    "not determined: the bending step failed (see the mean of Re Y in the high band) \
                     and it is not given in the [plate] section"
                } else {
                    "not determined (no mobility data) and not given in the [plate] section"
                }
                .into(),
            });
        }
    }
    if !est.contains_key(ETA_B) {
        put(&mut est, ETA_B, 0.1);
    }

    // ---- Step 3: tensions from resonances taken as lateral order 1.
    let resonances: Vec<(Resonance, Option<i64>)> = match (&options.resonances_hz, &y) {
        (Some(list), _) => list
            .iter()
            .map(|(f, o)| {
                (
                    Resonance {
                        frequency_hz: *f,
                        level_db: f64::NAN,
                        loss_factor: None,
                        prominence_db: f64::NAN,
                        bandwidth_lines: None,
                    },
                    *o,
                )
            })
            .collect(),
        (None, Some(y)) => find_peaks(
            y,
            &PeakSettings {
                band_hz: Some(band),
                prominence_db: options.prominence_db,
            },
        )
        .unwrap_or_default()
        .into_iter()
        .map(|r| (r, None))
        .collect(),
        (None, None) => Vec::new(),
    };
    let first = resonances.first().map(|r| r.0.frequency_hz);
    let mut used: Vec<(Resonance, i64)> = Vec::new();
    let assignment;
    if let Some(f1) = first {
        let kept: Vec<&(Resonance, Option<i64>)> = resonances
            .iter()
            .filter(|r| r.0.frequency_hz <= LATERAL_ONE_SPAN * f1)
            .collect();
        if let Some(orders) = &options.orders {
            assignment = "given (--orders)";
            if orders.len() > kept.len() {
                notes.push(format!(
                    "--orders lists {} orders but only {} resonances were found below {:.0} Hz; the extra orders are ignored",
                    orders.len(),
                    kept.len(),
                    LATERAL_ONE_SPAN * f1
                ));
            }
            for (r, o) in kept.iter().zip(orders) {
                used.push((r.0.clone(), *o));
            }
        } else if kept.iter().any(|r| r.1.is_some()) {
            assignment = "given with the resonance list";
            let mut next = 0;
            for r in &kept {
                let o = r.1.unwrap_or(next);
                next = o + 1;
                used.push((r.0.clone(), o));
            }
        } else {
            assignment = "frequency order (m = 0, 1, 2, ...)";
            for (i, r) in kept.iter().enumerate() {
                used.push((r.0.clone(), i as i64));
            }
        }
    } else {
        assignment = "none";
    }
    if used.is_empty() && y.is_some() && !(is_fixed(T0X_N_M) && is_fixed(T0Y_N_M)) {
        return Err(Error::fit(
            ModelKind::Plate,
            format!(
                "no resonance found in {:.1}–{:.1} Hz with a prominence of at least {} dB: the plate's \
                 tension step needs at least one (is this a tyre mobility? give t0x_n_m and t0y_n_m in \
                 the [plate] section to fit without)",
                band.0, band.1, options.prominence_db
            ),
        )
        .with_input_opt(frf.and_then(|f| f.metadata().source_path.as_deref())));
    }
    if used.is_empty() {
        notes.push("tension step skipped: no resonance found in the fit band".into());
        steps.push(Step::Tensions(Stage::Skipped(Skipped {
            band_hz: Some(band),
            ..Skipped::because("no resonance")
        })));
    } else {
        let ky = PI / ly;
        let t0x_start = est
            .get(T0X_N_M)
            .copied()
            .or_else(|| est.get(T0Y_N_M).copied());
        let rows: Vec<(f64, f64, f64)> = used
            .iter()
            .map(|(r, m)| {
                let w = 2.0 * PI * r.frequency_hz;
                let scale = mpp * w * w;
                let kx = 2.0 * PI * *m as f64 / lx;
                let (_, bend, s) = d_parts(&est, *m);
                (
                    (kx * kx) / scale,
                    (ky * ky) / scale,
                    (scale - bend - s) / scale,
                )
            })
            .collect();
        // Rank-1 fallback for T0x: the given value, else isotropic tension (T0x = T0y).
        let (mut t0x, t0y, rank) = nnls_tensions(&rows, t0x_start.unwrap_or(-1.0));
        if rank == 1 && t0x_start.is_none() {
            t0x = t0y;
        }
        if rank == 1 {
            notes.push(format!(
                "tensions: the resonances used ({}) do not separate T0x from T0y; T0x starts at {} ({}), the refinement determines it",
                used.len(),
                t0x,
                if t0x_start.is_some() { "given" } else { "T0x = T0y assumed" }
            ));
        }
        put(&mut est, T0X_N_M, t0x);
        put(&mut est, T0Y_N_M, t0y);
        determined.extend([T0X_N_M, T0Y_N_M]);
        steps.push(Step::Tensions(Stage::Done(TensionsStep {
            band_hz: band,
            resonances_hz: used.iter().map(|r| r.0.frequency_hz).collect(),
            orders: used.iter().map(|r| r.1).collect(),
            lateral_order: 1,
            assignment: assignment.into(),
            kept_below_hz: first.map(|f| LATERAL_ONE_SPAN * f),
            rank,
            t0x_n_m: t0x,
            t0y_n_m: t0y,
            s_n_m3_used: est.get(S_N_M3).copied().unwrap_or(0.0),
            equation: "kx² T0x + ky1² T0y = m'' w² - bending - s, non-negative least squares"
                .into(),
        })));

        // ---- Step 4: η_t from the half-power loss factors.
        let eta_b = est.get(ETA_B).copied().unwrap_or(0.0);
        let eta_s = est.get(ETA_S).copied().unwrap_or(0.0);
        let mut per_peak = Vec::new();
        for (r, m) in &used {
            if let Some(eta) = r.loss_factor {
                let (t, b, s) = d_parts(&est, *m);
                if t > 0.0 {
                    per_peak.push((eta * (t + b + s) - eta_b * b - eta_s * s) / t);
                }
            }
        }
        let mut v = per_peak.clone();
        match median(&mut v) {
            Some(e) if e > 0.0 => {
                put(&mut est, ETA_T, e);
                determined.push(ETA_T);
                steps.push(Step::EtaT(Stage::Done(EtaTStep {
                    per_resonance: per_peak.clone(),
                    eta_t: e,
                    equation: "eta_j D = eta_t D_T + eta_b D_B + eta_s s".into(),
                })));
            }
            _ => {
                if !est.contains_key(ETA_T) {
                    put(&mut est, ETA_T, 0.05);
                }
                if y.is_some() {
                    determined.push(ETA_T); // the refinement determines it
                }
                notes.push(format!(
                    "η_t: no usable half-power width at the resonances; the refinement starts from η_t = {}",
                    est.get(ETA_T).copied().unwrap_or(0.05)
                ));
                steps.push(Step::EtaT(Stage::Skipped(Skipped {
                    per_resonance: Some(per_peak.clone()),
                    ..Skipped::because("no usable half-power width")
                })));
            }
        }
    }

    // Given values win for parameters not named free.
    let free: Vec<String> = match &options.free {
        Some(f) => f.clone(),
        None => determined
            .iter()
            .filter(|k| !plate_section.contains_key(**k))
            .map(|k| k.to_string())
            .collect(),
    };
    for (k, v) in &plate_section {
        if !free.iter().any(|f| f == k) {
            est.insert(k.clone(), *v);
        }
    }
    crate::params::check_free(&free, ModelKind::Plate)?;
    let mut model = PlateModel::from_parameters(&est, &options.model_options)?;
    let procedure = NamedEstimate {
        name: "procedure_estimate".into(),
        parameters: model.parameters(),
    };

    // ---- Step 5: whole-curve refinement.
    let mut std_error = Parameters::new();
    let mut condition_number = None;
    let mut undetermined = Vec::new();
    let mut convergence = Convergence {
        converged: true,
        iterations: 0,
        reason: "no refinement (the procedure estimate)".into(),
        cost: f64::NAN,
    };
    match (&y, options.refine, free.is_empty()) {
        (Some(y), true, false) => {
            // Log-space parameters need positive starting values.
            for k in &free {
                let v = model.parameters().get(k).copied().unwrap_or(0.0);
                if !(v > 0.0) {
                    let start = match k.as_str() {
                        T0X_N_M | T0Y_N_M => 1e3,
                        // A tenth of the mass term at the band's lower edge: the
                        // foundation's share there, as the plate's validity needs it small.
                        S_N_M3 => (0.1 * mpp * (2.0 * PI * band.0.max(1.0)).powi(2)).max(1e3),
                        _ => 0.05,
                    };
                    model.set_parameter(k, start)?;
                    notes.push(format!(
                        "refinement: `{k}` started at {start} (the procedure gave {v}, not positive)"
                    ));
                }
            }
            let data = y.band(band.0, band.1)?;
            let coarse = decimate(&data, MAX_REFINE_LINES);
            // s and η_s from the rim anti-resonance (below the fit band, where the
            // foundation acts alone) are held in the refinement: the band carries almost
            // no information on them, and a log-space s left free there can drift to 0
            // and stall the fit. `--free s_n_m3` refines them all the same.
            let named = |k: &str| {
                options
                    .free
                    .as_ref()
                    .is_some_and(|f| f.iter().any(|x| x == k))
            };
            let held: Vec<&str> = match antiresonance_hz {
                Some(fa) if fa < band.0 => [S_N_M3, ETA_S]
                    .into_iter()
                    .filter(|k| free.iter().any(|f| f == k) && !named(k))
                    .collect(),
                _ => Vec::new(),
            };
            if !held.is_empty() {
                notes.push(format!(
                    "{} from the rim anti-resonance at {:.2} Hz, held in the refinement over {:.0}–{:.0} Hz (name them in --free to refine them)",
                    held.join(", "),
                    antiresonance_hz.unwrap_or(f64::NAN),
                    band.0,
                    band.1
                ));
            }
            let rfree: Vec<String> = free
                .iter()
                .filter(|k| !held.contains(&k.as_str()))
                .cloned()
                .collect();
            match curve::refine(&model, &coarse, band, &rfree, &LsqSettings::default()) {
                Ok((refined, res)) => {
                    let p = refined.parameters();
                    model = PlateModel::from_parameters(&p, &options.model_options)?;
                    for (i, k) in rfree.iter().enumerate() {
                        std_error.insert(k.clone(), res.std_error[i]);
                    }
                    condition_number = Some(res.condition_number);
                    undetermined = res.undetermined.iter().map(|&i| rfree[i].clone()).collect();
                    convergence = res.convergence.clone();
                    steps.push(Step::Refinement(Stage::Done(PlateRefinementStep {
                        band_hz: band,
                        lines: coarse.len(),
                        lines_in_band: data.len(),
                        free: rfree.clone(),
                        held_from_steps: held.iter().map(|k| k.to_string()).collect(),
                        iterations: res.convergence.iterations,
                        converged: res.convergence.converged,
                        cost: res.convergence.cost,
                        condition_number: crate::identify::steps::finite(res.condition_number),
                    })));
                    if !undetermined.is_empty() {
                        notes.push(format!(
                            "the data do not determine: {}",
                            undetermined.join(", ")
                        ));
                    }
                }
                Err(e) => {
                    notes.push(format!(
                        "refinement failed ({e}); the result is the procedure estimate"
                    ));
                    convergence.reason = format!("refinement failed: {e}");
                    convergence.converged = false;
                    steps.push(Step::Refinement(Stage::Skipped(Skipped::because(
                        e.to_string(),
                    ))));
                }
            }
        }
        (Some(_), false, _) => {
            steps.push(Step::Refinement(Stage::Skipped(Skipped::because(
                "turned off",
            ))));
        }
        (Some(_), true, true) => {
            notes.push("refinement skipped: no free parameter".into());
            steps.push(Step::Refinement(Stage::Skipped(Skipped::because(
                "no free parameter",
            ))));
        }
        (None, _, _) => {
            steps.push(Step::Refinement(Stage::Skipped(Skipped::because(
                "no mobility data",
            ))));
        }
    }

    // Matched resonances against the final model (lateral order 1), with a
    // re-match to the nearest n = 1 mode when that is another order.
    let modes = model.modes_with_lateral(60, 1);
    let mut matched = Vec::new();
    for (r, m) in &used {
        let (fm, _) = model.eigenfrequency((*m).max(0) as usize, 1);
        if let Some(near) = modes.iter().min_by(|a, b| {
            (a.frequency_hz - r.frequency_hz)
                .abs()
                .total_cmp(&(b.frequency_hz - r.frequency_hz).abs())
        }) {
            if near.order != *m {
                notes.push(format!(
                    "resonance at {:.1} Hz was assigned m = {m}; the fitted model's nearest n = 1 mode is m = {} at {:.1} Hz \
                     (modes closer than their bandwidth merge into one peak)",
                    r.frequency_hz, near.order, near.frequency_hz
                ));
            }
        }
        matched.push(MatchedResonance {
            measured_hz: r.frequency_hz,
            model_hz: fm,
            order: *m,
            lateral_order: Some(1),
            branch: "lateral n=1".into(),
            loss_factor: r.loss_factor,
        });
    }

    let residuals = y.as_ref().and_then(|y| {
        let data = y.band(band.0, band.1).ok()?;
        let model_y: Vec<Complex64> = model.mobility(data.frequency_hz());
        Some(residuals::compute(
            data.frequency_hz(),
            data.values(),
            &model_y,
            band,
        ))
    });
    let (vlo, vhi) = model.validity_band_hz();
    if band.0 < vlo || band.1 > vhi {
        notes.push(format!(
            "fit band {:.0}–{:.0} Hz extends beyond the plate model's validity ({vlo:.0}–{vhi:.0} Hz)",
            band.0, band.1
        ));
    }

    Ok(FitOutcome {
        given: Vec::new(),
        model: ModelKind::Plate,
        parameters: model.parameters(),
        free,
        std_error,
        condition_number,
        undetermined,
        resonances: matched,
        estimate: Some(procedure),
        residuals,
        convergence,
        steps,
        notes,
    })
}
