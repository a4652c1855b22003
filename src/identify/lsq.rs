//! Nonlinear least squares: a Levenberg–Marquardt solver written as an
//! argmin [`Solver`], plus standard errors and the condition number.
//!
//! argmin 0.11 has no Levenberg–Marquardt, so [`LevenbergMarquardt`]
//! implements one (Marquardt's diagonal scaling, Nielsen's damping update):
//! each iteration solves `(JᵀJ + λ diag(JᵀJ)) δ = −Jᵀr`, accepts the step when
//! the cost `½‖r‖²` falls (λ ← λ/3) and otherwise raises λ (×4) and retries.
//! The Jacobian is by central finite differences.
//!
//! Standard errors follow from the Jacobian at the solution:
//! `cov = s² (JᵀJ)⁻¹`, `s² = ‖r‖²/(m − n)`, computed through the SVD of the
//! column-scaled Jacobian, whose singular-value ratio is the reported
//! condition number. Directions with a relative singular value below 1e-8
//! are "undetermined": the parameters that load them are listed and get no
//! standard error.

use argmin::core::{
    Error as ArgminError, Executor, IterState, Jacobian, Operator, Problem, Solver, State,
    TerminationReason, TerminationStatus, KV,
};
use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result};
use crate::identify::Convergence;

/// Settings of a least-squares run.
#[derive(Debug, Clone)]
pub struct LsqSettings {
    /// Iteration limit (accepted or rejected LM iterations).
    pub max_iterations: u64,
    /// Stop when the relative cost decrease of an accepted step falls below this.
    pub ftol: f64,
    /// Stop when the step is below `xtol·(‖x‖ + xtol)`.
    pub xtol: f64,
    /// Finite-difference step for the Jacobian (absolute, in the solver's variables).
    pub fd_step: f64,
}

impl Default for LsqSettings {
    fn default() -> Self {
        LsqSettings {
            max_iterations: 200,
            ftol: 1e-12,
            xtol: 1e-10,
            fd_step: 1e-6,
        }
    }
}

/// Result of a least-squares run on `r(x)`.
#[derive(Debug, Clone)]
pub struct LsqResult {
    /// Solution.
    pub x: Vec<f64>,
    /// Residuals at the solution.
    pub residuals: Vec<f64>,
    /// Standard errors of `x`: `sqrt(diag((JᵀJ)⁻¹) · Σr²/(m − n))`; NaN where undetermined
    /// or when there are no more residuals than parameters.
    pub std_error: Vec<f64>,
    /// Condition number of the column-scaled Jacobian (∞ when rank deficient).
    pub condition_number: f64,
    /// Indices of parameters the data do not determine.
    pub undetermined: Vec<usize>,
    /// How it ended.
    pub convergence: Convergence,
}

type ResidualFn<'a> = dyn Fn(&[f64]) -> Result<Vec<f64>> + Sync + 'a;

/// The problem handed to argmin: residuals and their finite-difference Jacobian.
struct LsqProblem<'a> {
    residual: &'a ResidualFn<'a>,
    fd_step: f64,
}

impl LsqProblem<'_> {
    fn eval(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        let r = (self.residual)(x.as_slice())?;
        if r.iter().any(|v| !v.is_finite()) {
            return Err(Error::fit(None, "residual is not finite"));
        }
        Ok(DVector::from_vec(r))
    }

    fn jacobian_fd(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        let n = x.len();
        let mut cols: Vec<DVector<f64>> = Vec::with_capacity(n);
        for j in 0..n {
            let h = self.fd_step * (1.0 + x[j].abs());
            let mut xp = x.clone();
            xp[j] += h;
            let mut xm = x.clone();
            xm[j] -= h;
            let rp = self.eval(&xp)?;
            let rm = self.eval(&xm)?;
            cols.push((rp - rm) / (2.0 * h));
        }
        Ok(DMatrix::from_columns(&cols))
    }
}

fn to_argmin(e: Error) -> ArgminError {
    ArgminError::msg(e.to_string())
}

impl Operator for LsqProblem<'_> {
    type Param = DVector<f64>;
    type Output = DVector<f64>;
    fn apply(&self, p: &Self::Param) -> std::result::Result<Self::Output, ArgminError> {
        self.eval(p).map_err(to_argmin)
    }
}

impl Jacobian for LsqProblem<'_> {
    type Param = DVector<f64>;
    type Jacobian = DMatrix<f64>;
    fn jacobian(&self, p: &Self::Param) -> std::result::Result<Self::Jacobian, ArgminError> {
        self.jacobian_fd(p).map_err(to_argmin)
    }
}

type LmState = IterState<DVector<f64>, (), DMatrix<f64>, (), DVector<f64>, f64>;

/// Levenberg–Marquardt as an argmin solver (see the module docs).
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    lambda: f64,
    ftol: f64,
    xtol: f64,
    stop: Option<String>,
}

impl LevenbergMarquardt {
    /// A solver with initial damping 1e-3 and the given tolerances.
    pub fn new(ftol: f64, xtol: f64) -> Self {
        LevenbergMarquardt {
            lambda: 1e-3,
            ftol,
            xtol,
            stop: None,
        }
    }
}

impl<O> Solver<O, LmState> for LevenbergMarquardt
where
    O: Operator<Param = DVector<f64>, Output = DVector<f64>>
        + Jacobian<Param = DVector<f64>, Jacobian = DMatrix<f64>>,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> std::result::Result<(LmState, Option<KV>), ArgminError> {
        let x = state
            .take_param()
            .ok_or_else(|| ArgminError::msg("Levenberg-Marquardt needs a starting point"))?;
        let r = problem.apply(&x)?;
        let cost = 0.5 * r.norm_squared();
        Ok((state.param(x).residuals(r).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        mut state: LmState,
    ) -> std::result::Result<(LmState, Option<KV>), ArgminError> {
        let x = state
            .take_param()
            .ok_or_else(|| ArgminError::msg("LM: no parameter"))?;
        let r = state
            .take_residuals()
            .ok_or_else(|| ArgminError::msg("LM: no residuals"))?;
        let cost = 0.5 * r.norm_squared();
        let j = problem.jacobian(&x)?;
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        let n = x.len();
        if g.amax() <= 1e-15 * (1.0 + cost) {
            self.stop = Some("gradient vanished".into());
            return Ok((state.param(x).residuals(r).cost(cost), None));
        }
        let diag: Vec<f64> = (0..n)
            .map(|i| jtj[(i, i)].max(1e-12 * (1.0 + jtj.diagonal().amax())))
            .collect();
        loop {
            let mut a = jtj.clone();
            for (i, d) in diag.iter().enumerate() {
                a[(i, i)] += self.lambda * d;
            }
            let step = a
                .clone()
                .cholesky()
                .map(|c| c.solve(&(-&g)))
                .or_else(|| a.lu().solve(&(-&g)));
            if let Some(delta) = step {
                let x_new = &x + &delta;
                if let Ok(r_new) = problem.apply(&x_new) {
                    let cost_new = 0.5 * r_new.norm_squared();
                    if cost_new.is_finite() && cost_new < cost {
                        self.lambda = (self.lambda / 3.0).max(1e-12);
                        let small_step = delta.norm() <= self.xtol * (x.norm() + self.xtol);
                        let small_gain = (cost - cost_new) <= self.ftol * cost;
                        if small_step || small_gain {
                            self.stop = Some(if small_step {
                                "step below xtol".into()
                            } else {
                                "cost decrease below ftol".into()
                            });
                        }
                        return Ok((state.param(x_new).residuals(r_new).cost(cost_new), None));
                    }
                }
            }
            self.lambda *= 4.0;
            if self.lambda > 1e16 {
                self.stop = Some("no step lowers the cost (local minimum)".into());
                return Ok((state.param(x).residuals(r).cost(cost), None));
            }
        }
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        match &self.stop {
            Some(_) => TerminationStatus::Terminated(TerminationReason::SolverConverged),
            None => TerminationStatus::NotTerminated,
        }
    }
}

/// Minimise `½ Σ r_i(x)²` from `x0` with [`LevenbergMarquardt`] under argmin's
/// `Executor`, Jacobian by central finite differences. `residual` returns an
/// error for an invalid `x`, which the solver treats as a rejected step; an
/// error at `x0` is returned as is.
pub fn solve(residual: &ResidualFn<'_>, x0: &[f64], settings: &LsqSettings) -> Result<LsqResult> {
    if x0.is_empty() {
        return Err(Error::fit(None, "no free parameters to fit"));
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(Error::fit(
            None,
            format!("starting value {i} is not finite"),
        ));
    }
    let problem = LsqProblem {
        residual,
        fd_step: settings.fd_step,
    };
    let r0 = problem.eval(&DVector::from_column_slice(x0))?;
    if r0.len() < x0.len() {
        return Err(Error::fit(
            None,
            format!(
                "{} data for {} free parameters: the problem is under-determined",
                r0.len(),
                x0.len()
            ),
        ));
    }
    let solver = LevenbergMarquardt::new(settings.ftol, settings.xtol);
    let res = Executor::new(problem, solver)
        .configure(|s| {
            s.param(DVector::from_column_slice(x0))
                .max_iters(settings.max_iterations)
        })
        .run()
        .map_err(|e| Error::fit(None, format!("optimiser failed: {e}")))?;
    let reason =
        res.solver()
            .stop
            .clone()
            .unwrap_or_else(|| match res.state().get_termination_reason() {
                Some(TerminationReason::MaxItersReached) => {
                    format!("iteration limit {} reached", settings.max_iterations)
                }
                Some(r) => r.text().to_string(),
                None => "stopped".into(),
            });
    let converged = res.solver().stop.is_some();
    let state = res.state();
    let iterations = state.get_iter();
    let x = state
        .get_best_param()
        .or(state.get_param())
        .cloned()
        .ok_or_else(|| Error::fit(None, "optimiser returned no solution"))?;
    let problem = LsqProblem {
        residual,
        fd_step: settings.fd_step,
    };
    let r = problem.eval(&x)?;
    let j = problem.jacobian_fd(&x)?;
    let stats = statistics(&j, &r);
    Ok(LsqResult {
        x: x.as_slice().to_vec(),
        residuals: r.as_slice().to_vec(),
        std_error: stats.0,
        condition_number: stats.1,
        undetermined: stats.2,
        convergence: Convergence {
            converged,
            iterations,
            reason,
            cost: 0.5 * r.norm_squared(),
        },
    })
}

/// Standard errors, condition number and undetermined parameters from the
/// Jacobian `j` and residuals `r` (see the module docs).
pub fn statistics(j: &DMatrix<f64>, r: &DVector<f64>) -> (Vec<f64>, f64, Vec<usize>) {
    let (m, n) = j.shape();
    let scale: Vec<f64> = (0..n)
        .map(|c| {
            let s = j.column(c).norm();
            if s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    let mut js = j.clone();
    for (c, s) in scale.iter().enumerate() {
        js.column_mut(c).scale_mut(1.0 / s);
    }
    let svd = js.svd(false, true);
    let sv = &svd.singular_values;
    let smax = sv.max();
    let smin = sv.min();
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    let vt = svd.v_t.as_ref().expect("v_t requested");
    let mut undetermined = Vec::new();
    let weak: Vec<usize> = (0..sv.len()).filter(|&k| !(sv[k] > 1e-8 * smax)).collect();
    for &k in &weak {
        for c in 0..n {
            if vt[(k, c)].abs() > 0.3 && !undetermined.contains(&c) {
                undetermined.push(c);
            }
        }
    }
    undetermined.sort_unstable();
    let s2 = if m > n {
        r.norm_squared() / (m - n) as f64
    } else {
        f64::NAN
    };
    let mut std_error = vec![f64::NAN; n];
    for (c, se) in std_error.iter_mut().enumerate() {
        if undetermined.contains(&c) {
            continue;
        }
        let mut var = 0.0;
        for k in 0..sv.len() {
            if weak.contains(&k) {
                continue;
            }
            var += (vt[(k, c)] / sv[k]).powi(2);
        }
        *se = (var * s2).sqrt() / scale[c];
    }
    (std_error, condition, undetermined)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exponential decay y = a exp(−b t): LM must find (a, b) exactly on noise-free data.
    #[test]
    fn fits_exponential_exactly() {
        let t: Vec<f64> = (0..30).map(|i| i as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.5 * (-1.3 * t).exp()).collect();
        let res = |x: &[f64]| -> Result<Vec<f64>> {
            Ok(t.iter()
                .zip(&y)
                .map(|(t, y)| x[0] * (-x[1] * t).exp() - y)
                .collect())
        };
        let out = solve(&res, &[1.0, 0.1], &LsqSettings::default()).unwrap();
        assert!(out.convergence.converged, "{:?}", out.convergence);
        assert!(
            (out.x[0] - 2.5).abs() < 1e-8 && (out.x[1] - 1.3).abs() < 1e-8,
            "{:?}",
            out.x
        );
        assert!(out.condition_number.is_finite());
    }

    /// Rosenbrock as residuals (10(y − x²), 1 − x): minimum at (1, 1).
    #[test]
    fn rosenbrock() {
        let res =
            |x: &[f64]| -> Result<Vec<f64>> { Ok(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]]) };
        let out = solve(&res, &[-1.2, 1.0], &LsqSettings::default()).unwrap();
        assert!((out.x[0] - 1.0).abs() < 1e-6 && (out.x[1] - 1.0).abs() < 1e-6);
    }

    /// Linear regression: standard errors equal the closed-form OLS ones.
    #[test]
    fn standard_errors_match_ols() {
        let xs: Vec<f64> = (0..20).map(|i| i as f64).collect();
        let noise = [0.3, -0.2, 0.1, 0.4, -0.5, 0.2, -0.1, 0.0, 0.3, -0.3];
        let ys: Vec<f64> = xs
            .iter()
            .enumerate()
            .map(|(i, x)| 1.0 + 2.0 * x + noise[i % 10])
            .collect();
        let res = |p: &[f64]| -> Result<Vec<f64>> {
            Ok(xs
                .iter()
                .zip(&ys)
                .map(|(x, y)| p[0] + p[1] * x - y)
                .collect())
        };
        let out = solve(&res, &[0.0, 0.0], &LsqSettings::default()).unwrap();
        let n = xs.len() as f64;
        let mx = xs.iter().sum::<f64>() / n;
        let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
        let s2 = out.residuals.iter().map(|r| r * r).sum::<f64>() / (n - 2.0);
        let se_b = (s2 / sxx).sqrt();
        let se_a = (s2 * (1.0 / n + mx * mx / sxx)).sqrt();
        assert!((out.std_error[1] - se_b).abs() < 1e-6 * se_b);
        assert!((out.std_error[0] - se_a).abs() < 1e-6 * se_a);
    }

    /// A parameter the residuals do not depend on is reported undetermined.
    #[test]
    fn flags_undetermined() {
        let res = |p: &[f64]| -> Result<Vec<f64>> { Ok((0..5).map(|i| p[0] - i as f64).collect()) };
        let out = solve(&res, &[0.0, 3.0], &LsqSettings::default()).unwrap();
        assert_eq!(out.undetermined, vec![1]);
        assert!(out.std_error[1].is_nan());
        assert!(!out.condition_number.is_finite() || out.condition_number > 1e8);
    }

    #[test]
    fn rejects_underdetermined_and_bad_start() {
        let res = |p: &[f64]| -> Result<Vec<f64>> { Ok(vec![p[0] + p[1]]) };
        assert!(solve(&res, &[0.0, 0.0], &LsqSettings::default()).is_err());
        let res2 = |p: &[f64]| -> Result<Vec<f64>> { Ok(vec![p[0], p[0]]) };
        assert!(solve(&res2, &[f64::NAN], &LsqSettings::default()).is_err());
    }

    /// The iteration limit is reported as not converged.
    #[test]
    fn reports_iteration_limit() {
        let res =
            |x: &[f64]| -> Result<Vec<f64>> { Ok(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]]) };
        let s = LsqSettings {
            max_iterations: 2,
            ..Default::default()
        };
        let out = solve(&res, &[-1.2, 1.0], &s).unwrap();
        assert!(!out.convergence.converged);
        assert!(
            out.convergence.reason.contains("iteration limit"),
            "{}",
            out.convergence.reason
        );
    }
}
