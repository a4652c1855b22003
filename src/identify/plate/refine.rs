//! Step 5 of the plate identification: the whole-curve refinement of the free
//! parameters from the procedure estimate, the estimates under alternative order
//! assignments and a space-filling design ([`search::stage::refine_globally`],
//! `docs/identification.md`).

use std::f64::consts::PI;

use crate::error::Result;
use crate::identify::search;
use crate::identify::steps::{PlateRefinementStep, Skipped, Stage, Step};
use crate::identify::Convergence;
use crate::model::plate::PlateModel;
use crate::model::{MobilityModel, Parameters};
use crate::params::keys::*;

use super::foundation::Foundation;
use super::tension::{assignment_alternatives, Lateral1};
use super::{Setup, Working, MAX_REFINE_LINES};

/// What step 5 hands on: the final model and what the refinement says of it
/// (the procedure estimate unchanged when the step was skipped or failed).
pub(super) struct Refined {
    /// The final model.
    pub model: PlateModel,
    /// Standard errors of the refined parameters.
    pub std_error: Parameters,
    /// Condition number of the scaled Jacobian at the end.
    pub condition_number: Option<f64>,
    /// Parameters the data do not determine.
    pub undetermined: Vec<String>,
    /// How the refinement ended.
    pub convergence: Convergence,
    /// The global stage's record.
    pub search: Option<search::SearchSummary>,
}

/// Step 5: refine `free` of `model` against the level curve in `band`;
/// s and η_s from a rim anti-resonance below the band are held unless named
/// free. When the winning start is another order assignment, the orders of
/// `used` are updated to it.
pub(super) fn run(
    setup: &Setup<'_>,
    work: &mut Working,
    model: PlateModel,
    free: &[String],
    band: (f64, f64),
    foundation: Foundation,
    used: &mut [Lateral1],
) -> Result<Refined> {
    let options = setup.options;
    let notes = &mut work.notes;
    let steps = &mut work.steps;
    let mut refined = Refined {
        model,
        std_error: Parameters::new(),
        condition_number: None,
        undetermined: Vec::new(),
        convergence: Convergence {
            converged: true,
            iterations: 0,
            reason: "no refinement (the procedure estimate)".into(),
            cost: f64::NAN,
        },
        search: None,
    };
    match (&setup.mobility, options.refine, free.is_empty()) {
        (Some(y), true, false) => {
            // Log-space parameters need positive starting values.
            for k in free {
                let v = refined.model.parameters().get(k).copied().unwrap_or(0.0);
                if !(v > 0.0) {
                    let start = match k.as_str() {
                        T0X_N_M | T0Y_N_M => 1e3,
                        // A tenth of the mass term at the band's lower edge: the
                        // foundation's share there, as the plate's validity needs it small.
                        S_N_M3 => {
                            (0.1 * setup.mass_per_area_kg_m2 * (2.0 * PI * band.0.max(1.0)).powi(2))
                                .max(1e3)
                        }
                        _ => 0.05,
                    };
                    refined.model.set_parameter(k, start)?;
                    notes.push(format!(
                        "refinement: `{k}` started at {start} (the procedure gave {v}, not positive)"
                    ));
                }
            }
            let data = y.band(band.0, band.1)?;
            // s and η_s from the rim anti-resonance (below the fit band, where the
            // foundation acts alone) are held in the refinement: the band carries almost
            // no information on them, and a log-space s left free there can drift to 0
            // and stall the fit. `--free s_n_m3` refines them all the same.
            let held: Vec<&str> = match foundation.antiresonance_hz {
                Some(fa) if fa < band.0 => [S_N_M3, ETA_S]
                    .into_iter()
                    .filter(|k| free.iter().any(|f| f == k) && !setup.named_free(k))
                    .collect(),
                _ => Vec::new(),
            };
            if !held.is_empty() {
                notes.push(format!(
                    "{} from the rim anti-resonance at {:.2} Hz, held in the refinement over {:.0}–{:.0} Hz (name them in the `free` option to refine them)",
                    held.join(", "),
                    foundation.antiresonance_hz.unwrap_or(f64::NAN),
                    band.0,
                    band.1
                ));
            }
            let rfree: Vec<String> = free
                .iter()
                .filter(|k| !held.contains(&k.as_str()))
                .cloned()
                .collect();
            // Global stage (docs/identification.md): the procedure estimate, the
            // estimates under alternative order assignments, the space-filling design.
            let peaks: Vec<(f64, i64)> = used.iter().map(|(r, m)| (r.frequency_hz, *m)).collect();
            let alternatives = if rfree.iter().any(|k| k == T0X_N_M || k == T0Y_N_M) {
                assignment_alternatives(&refined.model.parameters(), &peaks)
            } else {
                Vec::new()
            };
            match search::stage::refine_globally(
                &refined.model,
                &data,
                &rfree,
                &alternatives,
                MAX_REFINE_LINES,
                &options.search,
            ) {
                Ok(st) => {
                    let p = st.model.parameters();
                    let mut fitted = PlateModel::from_parameters(&p, &options.model_options)?;
                    if !setup.is_fixed(BXY_N_M) && !rfree.iter().any(|k| k == BXY_N_M) {
                        fitted.bxy_n_m = None;
                    }
                    refined.model = fitted;
                    refined.std_error = st.std_error;
                    refined.condition_number = st.condition_number;
                    refined.undetermined = st.undetermined;
                    refined.convergence = st.convergence.clone();
                    steps.push(Step::Refinement(Stage::Done(PlateRefinementStep {
                        band_hz: band,
                        lines: st.lines,
                        lines_in_band: data.len(),
                        free: rfree.clone(),
                        held_from_steps: held.iter().map(|k| k.to_string()).collect(),
                        iterations: st.convergence.iterations,
                        converged: st.convergence.converged,
                        cost: st.convergence.cost,
                        condition_number: refined.condition_number,
                    })));
                    notes.extend(st.notes);
                    if !refined.undetermined.is_empty() {
                        notes.push(format!(
                            "the data do not determine: {}",
                            refined.undetermined.join(", ")
                        ));
                    }
                    // the orders of the start that won, when it was another assignment
                    if let Some(orders) = st.summary.best_start.strip_prefix("orders ") {
                        let o: Vec<i64> =
                            orders.split(", ").filter_map(|x| x.parse().ok()).collect();
                        if o.len() == used.len() {
                            notes.push(format!(
                                "the best minimum came from the order assignment {orders} (the procedure's was {}): merged peaks hid orders",
                                used.iter().map(|u| u.1.to_string()).collect::<Vec<_>>().join(", ")
                            ));
                            for (u, m) in used.iter_mut().zip(o) {
                                u.1 = m;
                            }
                        }
                    }
                    refined.search = Some(st.summary);
                }
                Err(e) => {
                    notes.push(format!(
                        "refinement failed ({e}); the result is the procedure estimate"
                    ));
                    refined.convergence.reason = format!("refinement failed: {e}");
                    refined.convergence.converged = false;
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
    Ok(refined)
}
