//! Plain-text renderings of fit results, as `tyrefit fit` prints them: the
//! summary of one fit (parameters with units, standard errors and status,
//! matched resonances, residuals, notes) and the best-model-per-band table.
//! Library callers (the Python module, a study) print the same text.

use crate::identify::FitOutcome;
use crate::report::compare::BandWinner;

/// The best-by-band table as text: RMS level difference of each model per band, dB.
pub fn best_by_band_table(bands: &[BandWinner]) -> String {
    let mut names: Vec<String> = Vec::new();
    for b in bands {
        for k in b.rms_db.keys() {
            if !names.contains(k) {
                names.push(k.clone());
            }
        }
    }
    let mut s = String::from(
        "\nbest model per one-third-octave band (RMS level difference, dB; * within the model's validity band;\nbest = smallest among the valid models, (x) = smaller but outside its validity)\n  band_hz",
    );
    for n in &names {
        s.push_str(&format!(" {n:>11}"));
    }
    s.push_str("  best\n");
    for b in bands {
        s.push_str(&format!("  {:>7}", format_nominal(b.nominal_hz)));
        for n in &names {
            let cell = match b.rms_db.get(n) {
                Some(v) => {
                    let valid = b.within_validity.iter().any(|k| k.to_string() == *n);
                    format!("{v:.2}{}", if valid { "*" } else { " " })
                }
                None => "-".into(),
            };
            s.push_str(&format!(" {cell:>11}"));
        }
        let best = b.best.map(|k| k.to_string()).unwrap_or_else(|| "-".into());
        match b.best_any.filter(|a| Some(*a) != b.best) {
            Some(a) => s.push_str(&format!("  {best} ({a})\n")),
            None => s.push_str(&format!("  {best}\n")),
        }
    }
    s
}

fn format_nominal(f: f64) -> String {
    if f >= 1000.0 {
        format!("{}k", f / 1000.0)
    } else {
        format!("{f}")
    }
}

/// Human summary: parameters with units and standard errors, matched resonances,
/// residuals and notes.
pub fn summary(outcome: &FitOutcome) -> String {
    let mut s = format!("model: {}\n\nparameters\n", outcome.model);
    let est = outcome.estimate.as_ref();
    s.push_str(&format!(
        "  {:<22} {:>14} {:>12} {:<6} {:>14}\n",
        "key",
        "value",
        "std_error",
        "unit",
        est.map(|e| e.name.as_str()).unwrap_or("")
    ));
    for (k, v) in &outcome.parameters {
        let fitted = outcome.free.contains(k);
        let se = outcome
            .std_error
            .get(k)
            .filter(|e| e.is_finite())
            .map(|e| format!("{e:.4e}"))
            .unwrap_or_else(|| outcome.parameter_status(k).into());
        let e = est
            .and_then(|e| e.parameters.get(k))
            .filter(|_| fitted)
            .map(|x| format!("{x:.6e}"))
            .unwrap_or_default();
        s.push_str(&format!(
            "{} {:<22} {:>14.6e} {:>12} {:<6} {:>14}\n",
            if fitted { "*" } else { " " },
            k,
            v,
            se,
            crate::params::parameter_unit(k),
            e
        ));
    }
    if let Some(c) = outcome.condition_number {
        s.push_str(&format!("  condition number {c:.3e}\n"));
    }
    if !outcome.undetermined.is_empty() {
        s.push_str(&format!(
            "  NOT DETERMINED by the data: {}\n",
            outcome.undetermined.join(", ")
        ));
    }
    s.push_str(&format!(
        "  convergence: {} after {} iterations ({})\n",
        if outcome.convergence.converged {
            "converged"
        } else {
            "NOT converged"
        },
        outcome.convergence.iterations,
        outcome.convergence.reason
    ));
    if !outcome.resonances.is_empty() {
        s.push_str(
            "\nresonances\n  measured_hz   model_hz   diff_%  order  branch      loss_factor\n",
        );
        for r in &outcome.resonances {
            s.push_str(&format!(
                "  {:>11.3} {:>10.3} {:>8.3} {:>6}  {:<10}  {:>11}\n",
                r.measured_hz,
                r.model_hz,
                // rounded to the digits shown, + 0.0 turning −0 into 0 (no "-0.000")
                (1e5 * (r.model_hz / r.measured_hz - 1.0)).round() / 1e3 + 0.0,
                r.order,
                r.branch,
                r.loss_factor
                    .map(|e| format!("{e:.4}"))
                    .unwrap_or_else(|| "-".into())
            ));
        }
    }
    if let Some(r) = &outcome.residuals {
        s.push_str(&format!(
            "\nresiduals {:.0}–{:.0} Hz: rms {:.3} dB, max |ΔL| {:.3} dB, FRAC {:.4} ({} lines)\n",
            r.band_hz.0, r.band_hz.1, r.rms_db, r.max_abs_db, r.frac, r.points
        ));
    }
    for n in &outcome.notes {
        s.push_str(&format!("note: {n}\n"));
    }
    s
}
