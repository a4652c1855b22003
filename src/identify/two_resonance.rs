//! The paper's two-resonance closed form for the ring's kr, kθ (docs/ring.md §2.1):
//! the start of the ring's and the beam's resonance fit and the test oracle of
//! the optimiser. Its own module so that the shared circumferential flow
//! ([`crate::identify::circumferential`]) and the ring's fit
//! ([`crate::identify::ring`], which re-exports it) do not depend on each other.

use std::f64::consts::PI;

use crate::error::{Error, Result};
use crate::model::ring::RingModel;
use crate::model::{ModelOptions, Parameters};
use crate::params::keys::*;

/// The paper's two-resonance closed form (docs/ring.md §2.1). With `u = kr/ρA`, `v = kθ/ρA` and,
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
/// lower branch of their order (docs/ring.md §2.1).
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
