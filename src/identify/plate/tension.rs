//! Steps 3 and 4 of the plate identification (`docs/plate.md` §4.1): the
//! tensions T0x, T0y from resonances taken as lateral order 1, solved by
//! non-negative least squares, then η_t from their half-power loss factors.

use std::f64::consts::PI;

use crate::error::{Error, Result};
use crate::identify::resonances::{fit_resonances, Resonance, ResonanceSource};
use crate::identify::search;
use crate::identify::steps::{EtaTStep, Skipped, Stage, Step, TensionsStep};
use crate::model::{ModelKind, Parameters};
use crate::params::keys::*;

use super::{median, Setup, Working, LATERAL_ONE_SPAN};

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

/// Parts of `D_{n=1,m}` (real parts of the stiffnesses): (tension, bending, foundation).
pub(super) fn d_parts(p: &Parameters, m: i64) -> (f64, f64, f64) {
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

/// Step 3's rows `(kx²/S, ky₁²/S, (S − bending − s)/S)`, `S = m″(2πf_j)²`, for
/// resonances `(f_j, m_j)` taken as lateral order 1 (scaled so that each row
/// weighs its resonance alike).
fn tension_rows(est: &Parameters, peaks: &[(f64, i64)]) -> Vec<(f64, f64, f64)> {
    let (lx, ly, mpp) = (est[LX_M], est[LY_M], est[MASS_PER_AREA_KG_M2]);
    let ky = PI / ly;
    peaks
        .iter()
        .map(|(f, m)| {
            let w = 2.0 * PI * f;
            let scale = mpp * w * w;
            let kx = 2.0 * PI * *m as f64 / lx;
            let (_, bend, s) = d_parts(est, *m);
            (
                (kx * kx) / scale,
                (ky * ky) / scale,
                (scale - bend - s) / scale,
            )
        })
        .collect()
}

/// Starts of the global stage under alternative order assignments
/// ([`search::orders::variants`] of the orders used by step 3): the tensions of
/// step 3 solved again for each (T0x = T0y when they are not separated).
pub(super) fn assignment_alternatives(
    est: &Parameters,
    peaks: &[(f64, i64)],
) -> Vec<(String, Parameters)> {
    let orders: Vec<i64> = peaks.iter().map(|p| p.1).collect();
    search::orders::variants(&orders)
        .into_iter()
        .map(|v| {
            let alt: Vec<(f64, i64)> = peaks.iter().zip(&v).map(|(p, m)| (p.0, *m)).collect();
            let (t0x, t0y, rank) = nnls_tensions(&tension_rows(est, &alt), -1.0);
            let t0x = if rank == 1 { t0y } else { t0x };
            let label = format!(
                "orders {}",
                v.iter()
                    .map(|m| m.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            let p: Parameters = [(T0X_N_M.to_string(), t0x), (T0Y_N_M.to_string(), t0y)]
                .into_iter()
                .collect();
            (label, p)
        })
        .collect()
}

/// A resonance taken as lateral order 1 with its circumferential order m.
pub(super) type Lateral1 = (Resonance, i64);

/// What step 3 hands on: the resonances it used, each with its order (empty
/// when the step was skipped).
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Tensions {
    /// The resonances taken as lateral order 1 and their orders m.
    pub used: Vec<Lateral1>,
}

/// The resonances step 3 may use: the given list, or the peaks or poles of
/// the mobility in the fit band ([`fit_resonances`], recorded in `work`'s
/// steps), each with its given order if any.
fn candidate_resonances(
    setup: &Setup<'_>,
    work: &mut Working,
    band: (f64, f64),
) -> Vec<(Resonance, Option<i64>)> {
    let options = setup.options;
    match (&options.resonances_hz, &setup.mobility) {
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
        (None, Some(y)) => {
            match fit_resonances(y, band, options.prominence_db, options.resonance_source) {
                Ok(found) => {
                    work.steps.push(found.step(band, options.prominence_db));
                    if found.used == ResonanceSource::Poles {
                        work.notes.push(found.note.clone());
                    }
                    found.resonances.into_iter().map(|r| (r, None)).collect()
                }
                Err(_) => Vec::new(),
            }
        }
        (None, None) => Vec::new(),
    }
}

/// Step 3 on the working estimate: the resonances below
/// [`LATERAL_ONE_SPAN`] × the first one, their orders (given, listed or in
/// frequency order), and T0x, T0y from
/// `kx² T0x + ky₁² T0y = m″(2πf_j)² − bending − s`.
pub(super) fn run(setup: &Setup<'_>, work: &mut Working, band: (f64, f64)) -> Result<Tensions> {
    let options = setup.options;
    let resonances = candidate_resonances(setup, work, band);
    let first = resonances.first().map(|r| r.0.frequency_hz);
    let mut used: Vec<Lateral1> = Vec::new();
    let assignment;
    if let Some(f1) = first {
        let kept: Vec<&(Resonance, Option<i64>)> = resonances
            .iter()
            .filter(|r| r.0.frequency_hz <= LATERAL_ONE_SPAN * f1)
            .collect();
        if let Some(orders) = &options.orders {
            assignment = "given (the `orders` option)";
            if orders.len() > kept.len() {
                work.notes.push(format!(
                    "the `orders` option lists {} orders but only {} resonances were found below {:.0} Hz; the extra orders are ignored",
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
    if used.is_empty()
        && setup.mobility.is_some()
        && !(setup.is_fixed(T0X_N_M) && setup.is_fixed(T0Y_N_M))
    {
        return Err(Error::fit(
            ModelKind::Plate,
            format!(
                "no resonance found in {:.1}–{:.1} Hz with a prominence of at least {} dB: the plate's \
                 tension step needs at least one (is this a tyre mobility? give t0x_n_m and t0y_n_m in \
                 the [plate] section to fit without)",
                band.0, band.1, options.prominence_db
            ),
        )
        .with_input_opt(setup.frf.and_then(|f| f.metadata().source_path.as_deref())));
    }
    if used.is_empty() {
        work.notes
            .push("tension step skipped: no resonance found in the fit band".into());
        work.steps.push(Step::Tensions(Stage::Skipped(Skipped {
            band_hz: Some(band),
            ..Skipped::because("no resonance")
        })));
        return Ok(Tensions { used });
    }
    let est = &work.est;
    let t0x_start = est
        .get(T0X_N_M)
        .copied()
        .or_else(|| est.get(T0Y_N_M).copied());
    let peaks: Vec<(f64, i64)> = used.iter().map(|(r, m)| (r.frequency_hz, *m)).collect();
    let rows = tension_rows(est, &peaks);
    // Rank-1 fallback for T0x: the given value, else isotropic tension (T0x = T0y).
    let (mut t0x, t0y, rank) = nnls_tensions(&rows, t0x_start.unwrap_or(-1.0));
    if rank == 1 && t0x_start.is_none() {
        t0x = t0y;
    }
    if rank == 1 {
        work.notes.push(format!(
            "tensions: the resonances used ({}) do not separate T0x from T0y; T0x starts at {} ({}), the refinement determines it",
            used.len(),
            t0x,
            if t0x_start.is_some() { "given" } else { "T0x = T0y assumed" }
        ));
    }
    work.put(setup, T0X_N_M, t0x);
    work.put(setup, T0Y_N_M, t0y);
    work.determined.extend([T0X_N_M, T0Y_N_M]);
    work.steps.push(Step::Tensions(Stage::Done(TensionsStep {
        band_hz: band,
        resonances_hz: used.iter().map(|r| r.0.frequency_hz).collect(),
        orders: used.iter().map(|r| r.1).collect(),
        lateral_order: 1,
        assignment: assignment.into(),
        kept_below_hz: first.map(|f| LATERAL_ONE_SPAN * f),
        rank,
        t0x_n_m: t0x,
        t0y_n_m: t0y,
        s_n_m3_used: work.est.get(S_N_M3).copied().unwrap_or(0.0),
        equation: "kx² T0x + ky1² T0y = m'' w² - bending - s, non-negative least squares".into(),
    })));
    Ok(Tensions { used })
}

/// Step 4 on the working estimate: η_t as the median over the resonances
/// `used` of `(η_j D − η_b D_B − η_s s)/D_T`; without a usable half-power
/// width, the refinement starts from η_t = 0.05 (or the given value).
pub(super) fn eta_t(setup: &Setup<'_>, work: &mut Working, used: &[Lateral1]) {
    let eta_b = work.est.get(ETA_B).copied().unwrap_or(0.0);
    let eta_s = work.est.get(ETA_S).copied().unwrap_or(0.0);
    let mut per_peak = Vec::new();
    for (r, m) in used {
        if let Some(eta) = r.loss_factor {
            let (t, b, s) = d_parts(&work.est, *m);
            if t > 0.0 {
                per_peak.push((eta * (t + b + s) - eta_b * b - eta_s * s) / t);
            }
        }
    }
    let mut v = per_peak.clone();
    match median(&mut v) {
        Some(e) if e > 0.0 => {
            work.put(setup, ETA_T, e);
            work.determined.push(ETA_T);
            work.steps.push(Step::EtaT(Stage::Done(EtaTStep {
                per_resonance: per_peak.clone(),
                eta_t: e,
                equation: "eta_j D = eta_t D_T + eta_b D_B + eta_s s".into(),
            })));
        }
        _ => {
            if !work.est.contains_key(ETA_T) {
                work.put(setup, ETA_T, 0.05);
            }
            if setup.mobility.is_some() {
                work.determined.push(ETA_T); // the refinement determines it
            }
            work.notes.push(format!(
                "η_t: no usable half-power width at the resonances; the refinement starts from η_t = {}",
                work.est.get(ETA_T).copied().unwrap_or(0.05)
            ));
            work.steps.push(Step::EtaT(Stage::Skipped(Skipped {
                per_resonance: Some(per_peak.clone()),
                ..Skipped::because("no usable half-power width")
            })));
        }
    }
}
