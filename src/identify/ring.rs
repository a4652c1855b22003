//! Identification of the ring's foundation stiffnesses kr, kθ (and loss factors)
//! from resonances and the whole mobility curve (SPEC §2.1).

use std::f64::consts::PI;

use crate::identify::steps::{Step, TyreStep};

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::circumferential::{self, Circumferential};
use crate::identify::{FitOptions, FitOutcome};
use crate::model::ring::{RingModel, RING_VALIDITY_HI_HZ};
use crate::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use crate::params::keys::*;
use crate::tyre::TyreDescription;

/// Default fit band of the ring, Hz (its validity, SPEC §2).
pub const DEFAULT_BAND_HZ: (f64, f64) = (20.0, RING_VALIDITY_HI_HZ);

/// Most lines used by the whole-curve refinement (the band is thinned to this).
const REFINE_LINES: usize = 400;

/// The paper's two-resonance closed form (SPEC §2.1). With `u = kr/ρA`, `v = kθ/ρA` and,
/// for each resonance j (order n_j, frequency ω_j assumed on the lower branch),
/// `X_j = a3_j − ω_j²`, `Y_j = a2_j − ω_j²` (a2, a3 = d2, d3 without the foundation), the
/// natural-frequency equation at Ω = 0 is `(X_j + u)(Y_j + v) = d1_j²`. Eliminating
/// `v = d1_1²/(X_1 + u) − Y_1` gives the quadratic
/// `(Y2−Y1) u² + [d1_1² + (Y2−Y1)(X1+X2) − d1_2²] u + X2 d1_1² + (Y2−Y1) X1 X2 − d1_2² X1 = 0`.
/// Returns every real root `(kr_n_m2, ktheta_n_m2)`, physical or not; `first`, `second`
/// are `(order, frequency_hz)`. `given` holds the other ring parameters (kr, kθ ignored).
pub fn closed_form_two_resonances(
    given: &Parameters,
    first: (i64, f64),
    second: (i64, f64),
) -> Result<Vec<(f64, f64)>> {
    let mut p = given.clone();
    p.insert(KR_N_M2.into(), 0.0);
    p.insert(KTHETA_N_M2.into(), 0.0);
    p.insert(ROTATION_RAD_S.into(), 0.0);
    let ring = RingModel::from_parameters(&p, &ModelOptions::default())?;
    if first.0 == second.0 {
        return Err(Error::fit(
            None,
            format!(
                "the two-resonance closed form needs two different orders (both are n = {})",
                first.0
            ),
        ));
    }
    for (n, f) in [first, second] {
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::fit(
                None,
                format!("resonance of order {n}: {f} Hz is not positive"),
            ));
        }
    }
    let rho_a = ring.params.mass_per_length_kg_m;
    let term = |(n, f): (i64, f64)| {
        let (d1, a2, a3) = ring.params.coefficients(n);
        let w2 = (2.0 * PI * f).powi(2);
        (a3 - w2, a2 - w2, d1 * d1)
    };
    let (x1, y1, q1) = term(first);
    let (x2, y2, q2) = term(second);
    let a = y2 - y1;
    let b = q1 + (y2 - y1) * (x1 + x2) - q2;
    let c = x2 * q1 + (y2 - y1) * x1 * x2 - q2 * x1;
    let mut us = Vec::new();
    let scale = b.abs().max((a * c).abs().sqrt());
    if a.abs() <= 1e-14 * scale / x1.abs().max(x2.abs()).max(1.0) {
        if b != 0.0 {
            us.push(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // numerically stable pair of roots
            let s = disc.sqrt();
            let qq = -0.5 * (b + b.signum() * s);
            if qq != 0.0 {
                us.push(qq / a);
                us.push(c / qq);
            } else {
                us.push(0.0);
            }
        }
    }
    let mut roots = Vec::new();
    for u in us {
        if (x1 + u) == 0.0 {
            continue;
        }
        let v = q1 / (x1 + u) - y1;
        roots.push((u * rho_a, v * rho_a));
    }
    Ok(roots)
}

/// Physical (kr, kθ > 0) closed-form roots for which both resonances are indeed the
/// lower branch of their order (SPEC §2.1).
pub fn physical_two_resonance_roots(
    given: &Parameters,
    first: (i64, f64),
    second: (i64, f64),
) -> Result<Vec<(f64, f64)>> {
    let roots = closed_form_two_resonances(given, first, second)?;
    let mut out = Vec::new();
    for (kr, kt) in roots {
        if !(kr > 0.0 && kt > 0.0) {
            continue;
        }
        let mut p = given.clone();
        p.insert(KR_N_M2.into(), kr);
        p.insert(KTHETA_N_M2.into(), kt);
        p.insert(ROTATION_RAD_S.into(), 0.0);
        let m = RingModel::from_parameters(&p, &ModelOptions::default())?;
        let on_lower = [first, second].iter().all(|&(n, f)| {
            m.modes_of_order(n)
                .iter()
                .find(|x| x.branch.as_deref() == Some(if n == 0 { "breathing" } else { "lower" }))
                .is_some_and(|x| (x.frequency_hz / f - 1.0).abs() < 1e-6)
        });
        if on_lower {
            out.push((kr, kt));
        }
    }
    Ok(out)
}

/// Fit the ring (SPEC §2.1) to a mobility `frf` (any quantity) or to
/// `options.resonances_hz`: ring parameters from the tyre description
/// (`RingModel::from_tyre`), then the shared circumferential flow
/// ([`circumferential::fit`]: peaks in the band, default 20–400 Hz; closed-form starts
/// for the given orders or several order hypotheses, plus the tyre's kr, kθ;
/// assignment and frequency least squares from each start, the best one being the
/// `resonance_estimate`; half-power loss factors; whole-curve refinement of the free
/// parameters and the three loss factors over the band, thinned to 400 lines).
pub fn fit(frf: Option<&Frf>, tyre: &TyreDescription, options: &FitOptions) -> Result<FitOutcome> {
    let (given, notes) = RingModel::from_tyre(tyre)?;
    let model_options = ModelOptions {
        tolerance: options.model_options.tolerance.max(1e-6),
        ..options.model_options.clone()
    };
    let build = |p: &Parameters| -> Result<Box<dyn MobilityModel>> {
        Ok(Box::new(RingModel::from_parameters(p, &model_options)?))
    };
    let tyre_step = Step::Tyre(TyreStep {
        given: given.clone(),
        derived: None,
    });
    circumferential::fit(
        Circumferential {
            kind: ModelKind::Ring,
            noun: "ring",
            given,
            notes,
            tyre_step,
            default_band_hz: DEFAULT_BAND_HZ,
            validity_hi_hz: RING_VALIDITY_HI_HZ,
            start_label: "closed form",
            refine_lines: REFINE_LINES,
            build: &build,
        },
        frf,
        options,
    )
    .map(|o| super::finish(ModelKind::Ring, tyre, o))
}
