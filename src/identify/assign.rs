//! Model-agnostic mode assignment and natural-frequency least squares, for any
//! [`MobilityModel`] that lists its modes (ring, Timoshenko beam, ...).
//!
//! Assignment (docs/identification.md §3): measured peaks are matched to the model's modes that
//! are visible in a radial mobility (radial share ≥ a threshold, or no share
//! defined), in frequency order: a monotone alignment (dynamic programming) that
//! minimises `Σ (ln f_meas − ln f_model)²`, may leave model modes unmatched (two
//! modes merged in one peak, an upper branch without a peak) and leaves a
//! measured peak unmatched only when there are not enough modes. Peaks with a
//! given order are only matched to modes of that order. Frequency least squares:
//! `r_j = ln(f_model,j / f_meas,j)` over `x = ln p` of the free parameters,
//! solved by [`lsq::solve`], re-matching after each solve until the assignment is stable.

use crate::error::{Error, Result};
use crate::identify::lsq::{self, LsqResult, LsqSettings};
use crate::model::{MobilityModel, Mode};

/// Cost of leaving a measured peak unmatched, against `(ln ratio)²` of a match.
const SKIP_COST: f64 = 100.0;

/// Identity of a mode that survives parameter changes: (order, lateral order, branch).
pub type ModeKey = (i64, Option<i64>, Option<String>);

/// The key of a mode.
pub fn mode_key(m: &Mode) -> ModeKey {
    (m.order, m.lateral_order, m.branch.clone())
}

/// A measured resonance to be matched: frequency (Hz) and, optionally, its order.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Measured natural frequency or peak, Hz.
    pub frequency_hz: f64,
    /// Circumferential order given by the user (`--orders`, `f:order`).
    pub order: Option<i64>,
}

/// Smallest circumferential order limit N (≥ 4, doubling, ≤ 1024) such that every
/// mode of the model below `f_hi_hz` has |order| < N.
pub fn order_limit(model: &dyn MobilityModel, f_hi_hz: f64) -> usize {
    let mut n = 4usize;
    while n < 1024 {
        let modes = model.modes(n);
        let top = modes
            .iter()
            .filter(|m| m.order.unsigned_abs() as usize == n)
            .any(|m| m.frequency_hz < f_hi_hz);
        if !top {
            break;
        }
        n *= 2;
    }
    n
}

/// Modes of `model` below `f_hi_hz` with radial share (times the receiver's
/// visibility, [`MobilityModel::receiver_visibility`]: 1 at the driving point) ≥
/// `threshold` (modes without a share count as visible), sorted by frequency.
pub fn visible_modes(model: &dyn MobilityModel, f_hi_hz: f64, threshold: f64) -> Vec<Mode> {
    let n = order_limit(model, f_hi_hz);
    let mut v: Vec<Mode> = model
        .modes(n)
        .into_iter()
        .filter(|m| m.frequency_hz > 0.0 && m.frequency_hz <= f_hi_hz)
        .filter(|m| {
            m.radial_share
                .is_none_or(|s| s * model.receiver_visibility(m) >= threshold)
        })
        .collect();
    v.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    v
}

/// Monotone assignment of `targets` (any order; matched in frequency order) to `modes`
/// (sorted by frequency). Returns, per target, the index of its mode or None.
pub fn assign_in_order(targets: &[Target], modes: &[Mode]) -> Vec<Option<usize>> {
    let mut idx: Vec<usize> = (0..targets.len()).collect();
    idx.sort_by(|a, b| {
        targets[*a]
            .frequency_hz
            .total_cmp(&targets[*b].frequency_hz)
    });
    let (m, k) = (idx.len(), modes.len());
    let inf = f64::INFINITY;
    // dp[i][j]: best cost with the first i sorted targets and the first j modes used.
    let mut dp = vec![vec![inf; k + 1]; m + 1];
    let mut from = vec![vec![0u8; k + 1]; m + 1]; // 1 skip mode, 2 skip target, 3 match
    dp[0][0] = 0.0;
    for i in 0..=m {
        for j in 0..=k {
            let c = dp[i][j];
            if !c.is_finite() {
                continue;
            }
            if j < k && c < dp[i][j + 1] {
                dp[i][j + 1] = c;
                from[i][j + 1] = 1;
            }
            if i < m {
                if c + SKIP_COST < dp[i + 1][j] {
                    dp[i + 1][j] = c + SKIP_COST;
                    from[i + 1][j] = 2;
                }
                if j < k {
                    let t = &targets[idx[i]];
                    let ok = t.order.is_none_or(|o| o == modes[j].order);
                    if ok {
                        let r = (t.frequency_hz / modes[j].frequency_hz).ln();
                        let cc = c + r * r;
                        if cc < dp[i + 1][j + 1] {
                            dp[i + 1][j + 1] = cc;
                            from[i + 1][j + 1] = 3;
                        }
                    }
                }
            }
        }
    }
    let mut out = vec![None; m];
    let (mut i, mut j) = (m, k);
    while i > 0 || j > 0 {
        match from[i][j] {
            1 => j -= 1,
            2 => i -= 1,
            3 => {
                out[idx[i - 1]] = Some(j - 1);
                i -= 1;
                j -= 1;
            }
            _ => break,
        }
    }
    out
}

/// `r_j = ln(f_model,j / f_meas,j)` for targets matched to mode keys (docs/identification.md §4).
/// A key the model no longer has is an error (the optimiser rejects the step).
pub fn frequency_residuals(
    model: &dyn MobilityModel,
    matches: &[(f64, ModeKey)],
    max_order: usize,
) -> Result<Vec<f64>> {
    let modes = model.modes(max_order);
    matches
        .iter()
        .map(|(f, key)| {
            modes
                .iter()
                .find(|m| &mode_key(m) == key)
                .map(|m| (m.frequency_hz / f).ln())
                .ok_or_else(|| Error::fit(None, format!("mode {key:?} vanished")))
        })
        .collect()
}

/// Set `free` parameters to `exp(x)` on a copy of `model`.
pub fn apply_log(
    model: &dyn MobilityModel,
    free: &[String],
    x: &[f64],
) -> Result<Box<dyn MobilityModel>> {
    let mut m = model.clone_box();
    for (k, v) in free.iter().zip(x) {
        m.set_parameter(k, v.exp())?;
    }
    Ok(m)
}

/// Least squares of natural frequencies over `x = ln p` of `free` for a fixed
/// assignment; `std_error` is returned in parameter units (`σ_p = p σ_x`).
pub fn fit_frequencies(
    model: &dyn MobilityModel,
    free: &[String],
    matches: &[(f64, ModeKey)],
    settings: &LsqSettings,
) -> Result<(Box<dyn MobilityModel>, LsqResult)> {
    let p = model.parameters();
    let mut x0 = Vec::with_capacity(free.len());
    for k in free {
        let v = *p.get(k).ok_or_else(|| {
            Error::parameter(k.clone(), format!("not a {} parameter", model.kind()))
        })?;
        if !(v > 0.0 && v.is_finite()) {
            return Err(Error::parameter(
                k.clone(),
                format!("needs a positive starting value to be fitted (got {v})"),
            ));
        }
        x0.push(v.ln());
    }
    let max_order = matches
        .iter()
        .map(|(_, k)| k.0.unsigned_abs() as usize)
        .max()
        .unwrap_or(0)
        + 1;
    let residual = |x: &[f64]| -> Result<Vec<f64>> {
        let m = apply_log(model, free, x)?;
        frequency_residuals(m.as_ref(), matches, max_order)
    };
    let mut res = lsq::solve(&residual, &x0, settings)?;
    let fitted = apply_log(model, free, &res.x)?;
    for (se, x) in res.std_error.iter_mut().zip(&res.x) {
        *se *= x.exp();
    }
    Ok((fitted, res))
}

/// Result of [`fit_with_rematching`].
#[derive(Clone)]
pub struct RematchOutcome {
    /// Fitted model.
    pub model: Box<dyn MobilityModel>,
    /// Least-squares result of the last round (std errors in parameter units).
    pub lsq: LsqResult,
    /// Per target: the matched mode of the fitted model (None: unmatched).
    pub assignment: Vec<Option<Mode>>,
    /// Rounds of assign → solve until the assignment stopped changing.
    pub rounds: usize,
    /// True when the assignment was stable (did not change in the last round).
    pub stable: bool,
}

impl std::fmt::Debug for RematchOutcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RematchOutcome")
            .field("parameters", &self.model.parameters())
            .field("lsq", &self.lsq)
            .field("assignment", &self.assignment)
            .field("rounds", &self.rounds)
            .field("stable", &self.stable)
            .finish()
    }
}

/// Assign targets to visible modes, solve the frequency least squares, re-assign with
/// the fitted model and repeat until the assignment is stable (at most `max_rounds`).
/// Errors when fewer targets are matched than there are free parameters.
pub fn fit_with_rematching(
    start: &dyn MobilityModel,
    free: &[String],
    targets: &[Target],
    f_hi_hz: f64,
    threshold: f64,
    settings: &LsqSettings,
    max_rounds: usize,
) -> Result<RematchOutcome> {
    let mut model = start.clone_box();
    let mut last: Option<Vec<Option<ModeKey>>> = None;
    let mut rounds = 0;
    loop {
        rounds += 1;
        let modes = candidate_modes(model.as_ref(), targets, f_hi_hz, threshold);
        let a = assign_in_order(targets, &modes);
        let keys: Vec<Option<ModeKey>> = a.iter().map(|o| o.map(|j| mode_key(&modes[j]))).collect();
        let matches: Vec<(f64, ModeKey)> = targets
            .iter()
            .zip(&keys)
            .filter_map(|(t, k)| k.clone().map(|k| (t.frequency_hz, k)))
            .collect();
        if matches.len() < free.len() {
            let unmatched: Vec<String> = targets
                .iter()
                .zip(&keys)
                .filter(|(_, k)| k.is_none())
                .map(|(t, _)| format!("{} Hz", t.frequency_hz))
                .collect();
            return Err(Error::fit(None, format!(
                "impossible assignment: {} of {} resonances match a model mode ({} unmatched: {}) for {} free parameters",
                matches.len(),
                targets.len(),
                unmatched.len(),
                unmatched.join(", "),
                free.len()
            )));
        }
        let (fitted, lsq) = fit_frequencies(model.as_ref(), free, &matches, settings)?;
        let fp = fitted.parameters();
        if let Some(k) = free
            .iter()
            .find(|k| fp.get(*k).is_none_or(|v| !(v.is_finite() && *v > 0.0)))
        {
            return Err(Error::fit(
                None,
                format!(
                    "diverged ({k} → {:e})",
                    fp.get(k).copied().unwrap_or(f64::NAN)
                ),
            ));
        }
        let stable = last.as_ref() == Some(&keys);
        model = fitted;
        if stable || rounds >= max_rounds {
            let max_order = order_limit(
                model.as_ref(),
                f_hi_hz.max(targets.iter().map(|t| t.frequency_hz).fold(0.0, f64::max) * 1.5),
            );
            let all = model.modes(max_order);
            let assignment = keys
                .iter()
                .map(|k| {
                    k.as_ref()
                        .and_then(|k| all.iter().find(|m| &mode_key(m) == k).cloned())
                })
                .collect();
            return Ok(RematchOutcome {
                model,
                lsq,
                assignment,
                rounds,
                stable,
            });
        }
        last = Some(keys);
    }
}

/// Visible modes, plus every mode of an explicitly given order (any share).
fn candidate_modes(
    model: &dyn MobilityModel,
    targets: &[Target],
    f_hi_hz: f64,
    threshold: f64,
) -> Vec<Mode> {
    let fmax = targets
        .iter()
        .map(|t| t.frequency_hz)
        .fold(f_hi_hz, f64::max)
        * 1.5;
    let mut modes = visible_modes(model, fmax, threshold);
    let given: Vec<i64> = targets.iter().filter_map(|t| t.order).collect();
    if !given.is_empty() {
        let n = order_limit(model, fmax).max(
            given
                .iter()
                .map(|o| o.unsigned_abs() as usize)
                .max()
                .unwrap_or(0)
                + 1,
        );
        for m in model.modes(n) {
            if given.contains(&m.order)
                && m.frequency_hz > 0.0
                && !modes.iter().any(|x| mode_key(x) == mode_key(&m))
                && m.radial_share.is_none_or(|s| s > 0.0)
            {
                modes.push(m);
            }
        }
        modes.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    }
    modes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mode(order: i64, f: f64) -> Mode {
        Mode {
            order,
            lateral_order: None,
            branch: Some("lower".into()),
            frequency_hz: f,
            radial_share: Some(1.0),
            loss_factor: None,
        }
    }

    fn t(f: f64) -> Target {
        Target {
            frequency_hz: f,
            order: None,
        }
    }

    #[test]
    fn monotone_assignment_skips_merged_modes() {
        let modes = vec![
            mode(1, 100.0),
            mode(2, 120.0),
            mode(3, 121.0),
            mode(4, 160.0),
        ];
        // one peak for the merged pair 120/121
        let a = assign_in_order(&[t(101.0), t(120.5), t(158.0)], &modes);
        assert_eq!(a[0], Some(0));
        assert!(a[1] == Some(1) || a[1] == Some(2));
        assert_eq!(a[2], Some(3));
        // given orders are respected even when another mode is nearer
        let a = assign_in_order(
            &[Target {
                frequency_hz: 119.0,
                order: Some(3),
            }],
            &modes,
        );
        assert_eq!(a[0], Some(2));
        // more peaks than modes: one stays unmatched
        let a = assign_in_order(&[t(100.0), t(101.0)], &modes[..1]);
        assert_eq!(a.iter().filter(|x| x.is_some()).count(), 1);
    }
}
