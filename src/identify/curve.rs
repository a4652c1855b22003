//! Whole-curve refinement shared by every model.
//!
//! The free parameters `p_j` (all positive: stiffnesses, tensions, loss
//! factors) are fitted in log space, `x_j = ln p_j`, so that the model's level
//! matches the measured one over a band:
//!
//! `r_i = w_i · (20 log10 |Y_model(f_i)| − 20 log10 |Y_meas(f_i)|)`,
//!
//! with `w_i = √γ²_i` (coherence) when the data carry coherence, else 1,
//! and `w_i = 0` on lines whose measured |Y| is 0 (a dropout: no level, as in
//! the residual tables), minimised by [`crate::identify::lsq::solve`] (Levenberg–Marquardt).
//! Standard errors map back as `σ_p = p · σ_x`.

use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::identify::lsq::{self, LsqResult, LsqSettings};
use crate::model::MobilityModel;

/// Floor on |Y| before taking the logarithm (m/(N s)); keeps an exact zero finite.
const MIN_MOBILITY: f64 = 1e-300;

/// Level residuals (dB) of `model` against `measured` mobility lines, weighted.
pub fn level_residuals(
    model: &dyn MobilityModel,
    frequency_hz: &[f64],
    measured_level_db: &[f64],
    weights: &[f64],
) -> Vec<f64> {
    model
        .mobility(frequency_hz)
        .iter()
        .zip(measured_level_db)
        .zip(weights)
        .map(|((y, lm), w)| w * (20.0 * y.norm().max(MIN_MOBILITY).log10() - lm))
        .collect()
}

/// Refine `free` parameters of `model` against `measured` (any quantity; converted to
/// mobility) over `band_hz`. Returns the refined model and the optimiser's result
/// (`x` = ln p; `std_error` already mapped to parameter units, NaN where undetermined).
pub fn refine(
    model: &dyn MobilityModel,
    measured: &Frf,
    band_hz: (f64, f64),
    free: &[String],
    settings: &LsqSettings,
) -> Result<(Box<dyn MobilityModel>, LsqResult)> {
    let y = measured.mobility()?.band(band_hz.0, band_hz.1)?;
    let params = model.parameters();
    let mut x0 = Vec::with_capacity(free.len());
    for name in free {
        let v = *params.get(name).ok_or_else(|| {
            Error::parameter(
                name.clone(),
                format!("not a parameter of the {} model", model.kind()),
            )
        })?;
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::parameter(
                name.clone(),
                format!("needs a positive starting value to be refined (got {v})"),
            ));
        }
        x0.push(v.ln());
    }
    if y.len() <= free.len() {
        return Err(Error::fit(
            None,
            format!(
                "{} lines in {}–{} Hz for {} free parameters",
                y.len(),
                band_hz.0,
                band_hz.1,
                free.len()
            ),
        ));
    }
    let measured_db: Vec<f64> = y
        .values()
        .iter()
        .map(|v| 20.0 * v.norm().max(MIN_MOBILITY).log10())
        .collect();
    let mut weights: Vec<f64> = match y.coherence() {
        Some(c) => c.iter().map(|g| g.clamp(0.0, 1.0).sqrt()).collect(),
        None => vec![1.0; y.len()],
    };
    for (w, v) in weights.iter_mut().zip(y.values()) {
        let m = v.norm();
        if !(m.is_finite() && m > 0.0) {
            *w = 0.0;
        }
    }
    let usable = weights.iter().filter(|w| **w > 0.0).count();
    if usable <= free.len() {
        return Err(Error::fit(
            None,
            format!(
                "{usable} lines with a level in {}–{} Hz for {} free parameters",
                band_hz.0,
                band_hz.1,
                free.len()
            ),
        ));
    }
    let f = y.frequency_hz().to_vec();
    let base = model.clone_box();
    let apply = |x: &[f64]| -> Result<Box<dyn MobilityModel>> {
        let mut m = base.clone_box();
        for (name, xi) in free.iter().zip(x) {
            m.set_parameter(name, xi.exp())?;
        }
        Ok(m)
    };
    let residual = |x: &[f64]| -> Result<Vec<f64>> {
        let m = apply(x)?;
        Ok(level_residuals(m.as_ref(), &f, &measured_db, &weights))
    };
    let mut out = lsq::solve(&residual, &x0, settings)?;
    let refined = apply(&out.x)?;
    for (se, x) in out.std_error.iter_mut().zip(&out.x) {
        *se *= x.exp();
    }
    Ok((refined, out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::Quantity;
    use crate::model::{Mode, ModelKind, Parameters};
    use num_complex::Complex64;
    use std::f64::consts::PI;

    /// A minimal SDOF model, only for testing the engine independently of the real models.
    #[derive(Clone)]
    struct TestSdof(Parameters);

    impl MobilityModel for TestSdof {
        fn kind(&self) -> ModelKind {
            ModelKind::Sdof
        }
        fn mobility(&self, f: &[f64]) -> Vec<Complex64> {
            let (m, k, c) = (self.0["m"], self.0["k"], self.0["c"]);
            f.iter()
                .map(|f| {
                    let w = 2.0 * PI * f;
                    Complex64::new(0.0, w) / Complex64::new(k - m * w * w, c * w)
                })
                .collect()
        }
        fn parameters(&self) -> Parameters {
            self.0.clone()
        }
        fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
            if !self.0.contains_key(key) {
                return Err(Error::parameter(key, "unknown"));
            }
            self.0.insert(key.into(), value);
            Ok(())
        }
        fn validity_band_hz(&self) -> (f64, f64) {
            (0.0, f64::INFINITY)
        }
        fn modes(&self, _: usize) -> Vec<Mode> {
            Vec::new()
        }
        fn clone_box(&self) -> Box<dyn MobilityModel> {
            Box::new(self.clone())
        }
    }

    fn params(m: f64, k: f64, c: f64) -> Parameters {
        [("m", m), ("k", k), ("c", c)]
            .iter()
            .map(|(a, b)| (a.to_string(), *b))
            .collect()
    }

    #[test]
    fn recovers_stiffness_and_damping() {
        let truth = TestSdof(params(10.0, 1e6, 50.0));
        let f: Vec<f64> = (20..=400).map(|i| i as f64).collect();
        let frf = Frf::new(f.clone(), truth.mobility(&f), Quantity::Mobility).unwrap();
        let start = TestSdof(params(10.0, 0.9e6, 80.0));
        let free = vec!["k".to_string(), "c".to_string()];
        let (m, res) = refine(&start, &frf, (20.0, 400.0), &free, &LsqSettings::default()).unwrap();
        let p = m.parameters();
        assert!((p["k"] / 1e6 - 1.0).abs() < 1e-7, "{p:?}");
        assert!((p["c"] / 50.0 - 1.0).abs() < 1e-6, "{p:?}");
        assert!(res.convergence.converged);
        assert!(res.convergence.cost < 1e-12);
    }

    #[test]
    fn accepts_accelerance_and_rejects_bad_free() {
        let truth = TestSdof(params(10.0, 1e6, 50.0));
        let f: Vec<f64> = (20..=400).map(|i| i as f64).collect();
        let acc = Frf::new(f.clone(), truth.mobility(&f), Quantity::Mobility)
            .unwrap()
            .to_quantity(Quantity::Accelerance)
            .unwrap();
        let start = TestSdof(params(10.0, 1.2e6, 50.0));
        let (m, _) = refine(
            &start,
            &acc,
            (20.0, 400.0),
            &["k".to_string()],
            &LsqSettings::default(),
        )
        .unwrap();
        assert!((m.parameters()["k"] / 1e6 - 1.0).abs() < 1e-7);
        let err = refine(
            &start,
            &acc,
            (20.0, 400.0),
            &["kr".to_string()],
            &LsqSettings::default(),
        );
        assert!(err.is_err());
        let zero = TestSdof(params(10.0, 1e6, 0.0));
        assert!(refine(
            &zero,
            &acc,
            (20.0, 400.0),
            &["c".to_string()],
            &LsqSettings::default()
        )
        .is_err());
    }
}
