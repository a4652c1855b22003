//! Nonlinear least squares: a Levenberg–Marquardt solver implemented as an
//! argmin `Solver`, plus standard errors and the condition number.
//!
//! IN PROGRESS on main: the signatures below are the contract.

use crate::error::{Error, Result};
use crate::identify::Convergence;

/// Settings of a least-squares run.
#[derive(Debug, Clone)]
pub struct LsqSettings {
    /// Iteration limit.
    pub max_iterations: u64,
    /// Stop when the relative cost decrease falls below this.
    pub ftol: f64,
    /// Stop when the relative step falls below this.
    pub xtol: f64,
    /// Relative finite-difference step for the Jacobian.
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
    /// Standard errors of `x`: `sqrt(diag((JᵀJ)⁻¹) · Σr²/(m − n))` (NaN where undetermined).
    pub std_error: Vec<f64>,
    /// Condition number of the column-scaled Jacobian.
    pub condition_number: f64,
    /// Indices of parameters the data do not determine.
    pub undetermined: Vec<usize>,
    /// How it ended.
    pub convergence: Convergence,
}

/// Minimise `½ Σ r_i(x)²` from `x0` with Levenberg–Marquardt (argmin `Executor`),
/// Jacobian by central finite differences. `residual` returns an error for an
/// invalid `x`, which the solver treats as an infinitely bad step.
pub fn solve(
    residual: &(dyn Fn(&[f64]) -> Result<Vec<f64>> + Sync),
    x0: &[f64],
    settings: &LsqSettings,
) -> Result<LsqResult> {
    let _ = (residual, x0, settings);
    Err(Error::Fit("least squares not built yet".into()))
}
