//! The global stage of every fit: many starts, each refined by the
//! Levenberg–Marquardt solver ([`crate::identify::lsq`]), the distinct minima
//! clustered, the lowest one the answer, and the alternatives that fit as well
//! reported as ambiguity (docs/identification.md).
//!
//! The residuals are the level differences of the whole-curve refinement,
//! `r_i = w_i (20 log10 |Y_model(f_i)| − 20 log10 |Y_meas(f_i)|)` (`w_i = √γ²_i`
//! with coherence, else 1; 0 on lines without a level), over the free
//! parameters mapped by [`transform`] (log for positive quantities, logistic
//! into `[0, 2]` for loss factors).
//!
//! Stages ([`run`]):
//!
//! 1. **Starts**: the model's named starts (the procedure or closed-form
//!    estimate first, then the estimates under alternative mode assignments)
//!    and `starts` points of a seeded Sobol design ([`sobol`]) spread
//!    log-uniformly over the free parameters' design ranges.
//! 2. **Scoring**: the cost of every start on a coarse, logarithmically spaced
//!    subset of the lines (`screen`, about [`SCREEN_LINES`]); starts closer than
//!    1 % in every parameter are merged.
//! 3. **Screening runs**: the [`REFINED_STARTS`] best-scoring starts (always
//!    the first named one) are refined on `screen` for at most
//!    [`SCREEN_ITERATIONS`] LM iterations (forward differences).
//! 4. **Polish**: the results are clustered in log-parameter space
//!    ([`cluster`]); the best cluster and every other whose rms lies within
//!    [`POLISH_MARGIN_DB`] (plus the ambiguity threshold) of it, at most
//!    [`POLISHED_MINIMA`], are refined to convergence on the refinement lines
//!    (`fine`); these are clustered again: the distinct minima, best first.
//! 5. **Answer and identifiability**: the lowest-cost minimum, with standard
//!    errors from the central-difference Jacobian there. Minima whose rms is
//!    within `ambiguity_db` of the best's and that differ from it by more than
//!    [`AMBIGUITY_SPREAD`] in a parameter make that parameter ambiguous, with
//!    the range of its values; a parameter that ends at a bound of its map
//!    (a loss factor at 0 or 2, a stiffness driven to 0) is listed.
//!
//! Every start is computed on its own and the results are collected in start
//! order (rayon's ordered `collect`), so the answer depends on the data, the
//! options and the seed only, never on thread scheduling.

pub mod cluster;
pub mod noise;
pub mod orders;
pub mod sobol;
pub mod stage;
pub mod transform;

use num_complex::Complex64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::identify::lsq::{self, LsqPoint, LsqResult, LsqSettings};
use crate::model::{MobilityModel, Parameters};

pub use transform::{FreeParameter, Transform};

/// Default number of space-filling starts (`--starts`).
pub const DEFAULT_STARTS: usize = 32;
/// Default seed of the space-filling design (`--seed`).
pub const DEFAULT_SEED: u64 = 1;
/// Default ambiguity threshold, dB rms (`--ambiguity-db`).
pub const DEFAULT_AMBIGUITY_DB: f64 = 0.1;
/// Relative difference in a parameter above which an equally good minimum makes it ambiguous.
pub const AMBIGUITY_SPREAD: f64 = 0.10;
/// Lines of the scoring/screening subset (logarithmically spaced).
pub const SCREEN_LINES: usize = 128;
/// Starts refined on the screening lines.
pub const REFINED_STARTS: usize = 8;
/// LM iterations of a screening round.
pub const SCREEN_ITERATIONS: u64 = 4;
/// Screening rounds (after each, the better half of the unconverged runs goes on).
pub const SCREEN_ROUNDS: usize = 3;
/// Most minima polished on the refinement lines.
pub const POLISHED_MINIMA: usize = 4;
/// Screened minima within this many dB rms of the best one (plus the ambiguity
/// threshold) are polished.
pub const POLISH_MARGIN_DB: f64 = 0.1;
/// Further screened minima polished while the best is far above the noise floor.
pub const EXTRA_POLISHED: usize = 4;
/// Largest LM step in the optimiser's variables (a factor e³ ≈ 20 in a log
/// parameter); a longer one is shortened to it.
pub const MAX_STEP: f64 = 3.0;
/// Max-norm distance in log space (≈ 1 %) under which two points are one minimum.
pub const CLUSTER_TOLERANCE: f64 = 0.01;

/// Floor on |Y| before taking the logarithm (m/(N s)); keeps an exact zero finite.
const MIN_MOBILITY: f64 = 1e-300;

/// Options of the global stage (`--starts`, `--seed`, `--ambiguity-db`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchOptions {
    /// Number of space-filling starts added to the model's own starts.
    pub starts: usize,
    /// Seed of the space-filling design (its digital shift).
    pub seed: u64,
    /// Alternatives within this rms (dB) of the best minimum count as equally good.
    pub ambiguity_db: f64,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            starts: DEFAULT_STARTS,
            seed: DEFAULT_SEED,
            ambiguity_db: DEFAULT_AMBIGUITY_DB,
        }
    }
}

impl SearchOptions {
    /// Check the values (finite, non-negative threshold).
    pub fn validate(&self) -> Result<()> {
        if !(self.ambiguity_db.is_finite() && self.ambiguity_db >= 0.0) {
            return Err(Error::option(
                "ambiguity_db",
                self.ambiguity_db,
                "must be a non-negative number of dB",
            ));
        }
        Ok(())
    }
}

/// Measured levels on a set of lines, with the weights of the residuals.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelData {
    /// Frequencies, Hz (increasing).
    pub frequency_hz: Vec<f64>,
    /// Measured level `20 log10 |Y|`, dB re 1 m/(N s).
    pub level_db: Vec<f64>,
    /// Residual weight per line (√coherence; 0 where |Y| is 0 or not finite).
    pub weight: Vec<f64>,
}

impl LevelData {
    /// Levels and weights of mobility lines `values` at `frequency_hz`, with
    /// optional coherence.
    pub fn new(frequency_hz: &[f64], values: &[Complex64], coherence: Option<&[f64]>) -> Self {
        let level_db = values
            .iter()
            .map(|v| 20.0 * v.norm().max(MIN_MOBILITY).log10())
            .collect();
        let weight = values
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let m = v.norm();
                if !(m.is_finite() && m > 0.0) {
                    0.0
                } else {
                    coherence.map_or(1.0, |c| c[i].clamp(0.0, 1.0).sqrt())
                }
            })
            .collect();
        LevelData {
            frequency_hz: frequency_hz.to_vec(),
            level_db,
            weight,
        }
    }

    /// Number of lines.
    pub fn len(&self) -> usize {
        self.frequency_hz.len()
    }

    /// True without lines.
    pub fn is_empty(&self) -> bool {
        self.frequency_hz.is_empty()
    }

    /// Lines with a positive weight.
    pub fn usable(&self) -> usize {
        self.weight.iter().filter(|w| **w > 0.0).count()
    }

    /// The lines at `indices`.
    pub fn select(&self, indices: &[usize]) -> Self {
        LevelData {
            frequency_hz: indices.iter().map(|&i| self.frequency_hz[i]).collect(),
            level_db: indices.iter().map(|&i| self.level_db[i]).collect(),
            weight: indices.iter().map(|&i| self.weight[i]).collect(),
        }
    }

    /// Every k-th line, so that at most `max_lines` remain.
    pub fn uniform(&self, max_lines: usize) -> Self {
        let step = self.len().div_ceil(max_lines.max(1)).max(1);
        let idx: Vec<usize> = (0..self.len()).step_by(step).collect();
        self.select(&idx)
    }

    /// About `count` lines nearest to a geometric sequence from the first to the
    /// last frequency (all lines where they are sparser than the sequence).
    pub fn logarithmic(&self, count: usize) -> Self {
        let n = self.len();
        if n <= count || count < 2 {
            return self.clone();
        }
        let (lo, hi) = (self.frequency_hz[0], self.frequency_hz[n - 1]);
        if !(lo > 0.0 && hi > lo) {
            return self.uniform(count);
        }
        let mut idx: Vec<usize> = (0..count)
            .map(|k| {
                let f = lo * (hi / lo).powf(k as f64 / (count - 1) as f64);
                let j = self.frequency_hz.partition_point(|x| *x < f);
                if j == 0 {
                    0
                } else if j >= n {
                    n - 1
                } else if f - self.frequency_hz[j - 1] <= self.frequency_hz[j] - f {
                    j - 1
                } else {
                    j
                }
            })
            .collect();
        idx.dedup();
        self.select(&idx)
    }

    /// Weighted level residuals (dB) of `model` on these lines.
    pub fn residuals(&self, model: &dyn MobilityModel) -> Vec<f64> {
        model
            .mobility(&self.frequency_hz)
            .iter()
            .zip(&self.level_db)
            .zip(&self.weight)
            .map(|((y, l), w)| {
                if *w == 0.0 {
                    0.0
                } else {
                    w * (20.0 * y.norm().max(MIN_MOBILITY).log10() - l)
                }
            })
            .collect()
    }

    /// rms (dB) of residuals over the usable lines.
    pub fn rms_db(&self, residuals: &[f64]) -> f64 {
        let n = self.usable().max(1) as f64;
        (residuals.iter().map(|r| r * r).sum::<f64>() / n).sqrt()
    }
}

/// What the search fits: a model (every parameter that is not free at its
/// value), its free parameters, and the lines to score and refine on.
pub struct Problem<'a> {
    /// The model; free parameters are overwritten at each evaluation.
    pub model: &'a dyn MobilityModel,
    /// The free parameters.
    pub free: &'a [FreeParameter],
    /// Coarse lines for scoring and screening runs.
    pub screen: &'a LevelData,
    /// Lines of the final refinement (its cost, rms and standard errors).
    pub fine: &'a LevelData,
    /// The data's noise floor, dB ([`noise::noise_floor_db`]): while the best
    /// polished minimum is far above it, more screened minima are polished.
    pub noise_floor_db: Option<f64>,
}

impl Problem<'_> {
    /// The model with the free parameters at the optimiser's variables `x`.
    pub fn apply(&self, x: &[f64]) -> Result<Box<dyn MobilityModel>> {
        let mut m = self.model.clone_box();
        for (p, xi) in self.free.iter().zip(x) {
            m.set_parameter(&p.key, p.clamp_to_wall(p.transform.to_p(*xi)))?;
        }
        Ok(m)
    }

    /// Physical values of `x` (as evaluated: inside the wall).
    pub fn values(&self, x: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .zip(x)
            .map(|(p, xi)| p.clamp_to_wall(p.transform.to_p(*xi)))
            .collect()
    }

    /// Optimiser variables of the physical `values`.
    pub fn variables(&self, values: &[f64]) -> Vec<f64> {
        self.free
            .iter()
            .zip(values)
            .map(|(p, v)| p.transform.to_x(*v))
            .collect()
    }

    fn residuals(&self, data: &LevelData, x: &[f64]) -> Result<Vec<f64>> {
        let m = self.apply(x)?;
        let r = data.residuals(m.as_ref());
        if r.iter().any(|v| !v.is_finite()) {
            return Err(Error::fit(None, "residual is not finite"));
        }
        Ok(r)
    }

    fn floors(&self) -> Vec<f64> {
        self.free.iter().map(FreeParameter::log_floor).collect()
    }
}

/// A start of the model's own (procedure estimate, another mode assignment, …).
#[derive(Debug, Clone, PartialEq)]
pub struct NamedStart {
    /// Where it comes from, for the log (`procedure estimate`, `orders 1, 2, 3 …`).
    pub label: String,
    /// Physical values of the free parameters, in the problem's order.
    pub values: Vec<f64>,
}

/// One distinct minimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Minimum {
    /// rms of the weighted level residuals on the refinement lines, dB.
    pub rms_db: f64,
    /// Cost `½ Σ r²` on the refinement lines.
    pub cost: f64,
    /// The free parameters there, SI by key.
    pub parameters: Parameters,
    /// How many refined starts ended in it.
    pub starts: usize,
    /// The start whose refinement led it.
    pub from: String,
    /// Whether its polish converged (rather than stopping at the iteration limit).
    pub converged: bool,
}

/// A parameter that equally good minima do not agree on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ambiguity {
    /// Parameter key.
    pub key: String,
    /// Smallest and largest value among the best minimum and its equally good
    /// alternatives, SI.
    pub range: (f64, f64),
    /// How many minima (the best included) are equally good.
    pub minima: usize,
}

/// A parameter that ended at a bound of its map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AtBound {
    /// Parameter key.
    pub key: String,
    /// Its value, SI.
    pub value: f64,
    /// The bound (0, the loss factors' 2, or ∞ as `null`).
    #[serde(with = "crate::identify::residuals::nan_as_null")]
    pub bound: f64,
}

/// What the search did and found (the `search` block of `fit.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SearchSummary {
    /// Space-filling starts (`--starts`).
    pub starts: usize,
    /// Seed of the design (`--seed`).
    pub seed: u64,
    /// Ambiguity threshold, dB rms (`--ambiguity-db`).
    pub ambiguity_db: f64,
    /// The model's own starts (procedure estimate, alternative assignments).
    pub named_starts: usize,
    /// Starts scored (named and space-filling, after merging duplicates).
    pub scored: usize,
    /// Starts refined on the screening lines.
    pub refined: usize,
    /// Minima polished on the refinement lines.
    pub polished: usize,
    /// The start that led to the answer.
    pub best_start: String,
    /// The distinct minima, best first.
    pub minima: Vec<Minimum>,
    /// Parameters with equally good alternatives more than 10 % away.
    pub ambiguous: Vec<Ambiguity>,
    /// Parameters at a bound of their map in the answer.
    pub at_bound: Vec<AtBound>,
    /// The data's noise floor over the fit band, dB (when it could be estimated).
    pub noise_floor_db: Option<f64>,
}

impl SearchSummary {
    /// The ambiguity record of `key`, if it is ambiguous.
    pub fn ambiguity(&self, key: &str) -> Option<&Ambiguity> {
        self.ambiguous.iter().find(|a| a.key == key)
    }

    /// Notes for the fit: ambiguous parameters with their ranges, parameters at a bound.
    pub fn notes(&self) -> Vec<String> {
        let mut out = Vec::new();
        if !self.ambiguous.is_empty() {
            let alts = self.ambiguous[0].minima - 1;
            out.push(format!(
                "ambiguous: {} other minim{} within {} dB rms of the best disagree{} by more than {:.0} % on {}",
                alts,
                if alts == 1 { "um" } else { "a" },
                self.ambiguity_db,
                if alts == 1 { "s" } else { "" },
                100.0 * AMBIGUITY_SPREAD,
                self.ambiguous
                    .iter()
                    .map(|a| format!("{} ({:.4e} to {:.4e})", a.key, a.range.0, a.range.1))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        for b in &self.at_bound {
            out.push(format!(
                "{} ended at its bound {} ({:.3e}): the data do not hold it inside the physical range",
                b.key,
                if b.bound.is_finite() {
                    format!("{}", b.bound)
                } else {
                    "∞".into()
                },
                b.value
            ));
        }
        out
    }
}

/// The answer of [`run`].
pub struct SearchResult {
    /// The model at the best minimum.
    pub model: Box<dyn MobilityModel>,
    /// The best minimum's least-squares result: `x` in the optimiser's variables,
    /// `std_error` already mapped to parameter units (NaN where undetermined).
    pub lsq: LsqResult,
    /// The free parameters' values at the best minimum, in the problem's order.
    pub values: Vec<f64>,
    /// What the search did and found.
    pub summary: SearchSummary,
}

struct Candidate {
    label: String,
    x: Vec<f64>,
}

fn screening_settings() -> LsqSettings {
    LsqSettings {
        max_iterations: SCREEN_ITERATIONS,
        max_step: Some(MAX_STEP),
        ftol: 1e-6,
        xtol: 1e-6,
        forward_differences: true,
        ..LsqSettings::default()
    }
}

fn polish_settings() -> LsqSettings {
    LsqSettings {
        max_step: Some(MAX_STEP),
        ..LsqSettings::default()
    }
}

/// Run the global stage (see the module documentation). `named` must hold
/// at least one start unless `options.starts > 0`; its first entry (the
/// procedure or closed-form estimate) is always refined.
pub fn run(
    problem: &Problem<'_>,
    named: &[NamedStart],
    options: &SearchOptions,
) -> Result<SearchResult> {
    options.validate()?;
    let n = problem.free.len();
    if n == 0 {
        return Err(Error::fit(None, "no free parameters to fit"));
    }
    let fine_usable = problem.fine.usable();
    if fine_usable <= n {
        return Err(Error::fit(
            None,
            format!("{fine_usable} lines with a level for {n} free parameters"),
        ));
    }
    let screen = if problem.screen.usable() > n {
        problem.screen
    } else {
        problem.fine
    };
    // 1. starts
    let mut candidates: Vec<Candidate> = Vec::new();
    for s in named {
        if s.values.len() != n {
            return Err(Error::fit(
                None,
                format!(
                    "start `{}` has {} values for {n} free parameters",
                    s.label,
                    s.values.len()
                ),
            ));
        }
        if s.values.iter().all(|v| v.is_finite()) {
            candidates.push(Candidate {
                label: s.label.clone(),
                x: problem.variables(&s.values),
            });
        }
    }
    let named_count = candidates.len();
    if options.starts > 0 {
        let design = sobol::sobol_points(n, options.starts, options.seed)?;
        for (k, u) in design.iter().enumerate() {
            let values: Vec<f64> = problem
                .free
                .iter()
                .zip(u)
                .map(|(p, u)| p.design_value(*u))
                .collect();
            candidates.push(Candidate {
                label: format!("design point {k}"),
                x: problem.variables(&values),
            });
        }
    }
    if candidates.is_empty() {
        return Err(Error::fit(None, "the search has no start"));
    }
    // 2. scoring (merged duplicates keep the earliest)
    let floors = problem.floors();
    let start_values: Vec<Vec<f64>> = candidates.iter().map(|c| problem.values(&c.x)).collect();
    let score: Vec<f64> = candidates
        .par_iter()
        .map(|c| {
            problem
                .residuals(screen, &c.x)
                .map(|r| 0.5 * r.iter().map(|v| v * v).sum::<f64>())
                .unwrap_or(f64::INFINITY)
        })
        .collect();
    let mut distinct: Vec<usize> = Vec::new();
    for i in 0..candidates.len() {
        let dup = distinct.iter().any(|&j| {
            start_values[i]
                .iter()
                .zip(&start_values[j])
                .zip(&floors)
                .all(|((a, b), f)| (a.max(*f).ln() - b.max(*f).ln()).abs() <= CLUSTER_TOLERANCE)
        });
        if !dup {
            distinct.push(i);
        }
    }
    let scored = distinct.len();
    let mut ranked: Vec<usize> = distinct
        .iter()
        .copied()
        .filter(|&i| score[i].is_finite())
        .collect();
    ranked.sort_by(|&a, &b| score[a].total_cmp(&score[b]).then(a.cmp(&b)));
    let mut chosen: Vec<usize> = Vec::new();
    if named_count > 0 && score[0].is_finite() {
        chosen.push(0);
    }
    for &i in &ranked {
        if chosen.len() >= REFINED_STARTS {
            break;
        }
        if !chosen.contains(&i) {
            chosen.push(i);
        }
    }
    if chosen.is_empty() {
        return Err(Error::fit(
            None,
            "no start gives a finite model response on the data",
        ));
    }
    // 3. screening runs, in rounds: the better half goes on after each round
    let screen_residual = |x: &[f64]| problem.residuals(screen, x);
    let settings = screening_settings();
    let mut states: Vec<Option<LsqPoint>> = vec![None; chosen.len()];
    let mut active: Vec<usize> = (0..chosen.len()).collect();
    for round in 0..SCREEN_ROUNDS {
        let next: Vec<Option<LsqPoint>> = active
            .par_iter()
            .map(|&k| {
                let x0 = states[k]
                    .as_ref()
                    .map_or(&candidates[chosen[k]].x, |p| &p.x);
                lsq::solve_core(&screen_residual, x0, &settings).ok()
            })
            .collect();
        for (&k, p) in active.iter().zip(next) {
            match p {
                Some(mut p) => {
                    if let Some(prev) = &states[k] {
                        p.convergence.iterations += prev.convergence.iterations;
                    }
                    states[k] = Some(p);
                }
                None => {
                    if round == 0 {
                        states[k] = None;
                    }
                }
            }
        }
        let mut going: Vec<usize> = active
            .iter()
            .copied()
            .filter(|&k| states[k].as_ref().is_some_and(|p| !p.convergence.converged))
            .collect();
        going.sort_by(|&a, &b| {
            let ca = states[a]
                .as_ref()
                .map_or(f64::INFINITY, |p| p.convergence.cost);
            let cb = states[b]
                .as_ref()
                .map_or(f64::INFINITY, |p| p.convergence.cost);
            ca.total_cmp(&cb).then(a.cmp(&b))
        });
        going.truncate(active.len().div_ceil(2).min(going.len()));
        if going.is_empty() {
            break;
        }
        active = going;
    }
    let ok: Vec<(usize, LsqPoint)> = chosen
        .iter()
        .zip(states)
        .filter_map(|(&i, p)| p.map(|p| (i, p)))
        .collect();
    if ok.is_empty() {
        return Err(Error::fit(
            None,
            format!("every refinement failed ({} starts)", chosen.len()),
        ));
    }
    let pts: Vec<Vec<f64>> = ok.iter().map(|(_, p)| problem.values(&p.x)).collect();
    let costs: Vec<f64> = ok.iter().map(|(_, p)| p.convergence.cost).collect();
    let groups = cluster::cluster(&pts, &costs, &floors, CLUSTER_TOLERANCE);
    // 4. polish: the best screened minimum and those near it; more while the best
    // stays far above the data's noise floor
    let screen_rms = |c: f64| (2.0 * c / screen.usable().max(1) as f64).sqrt();
    let best_rms = screen_rms(costs[groups[0].leader]);
    let margin = POLISH_MARGIN_DB + options.ambiguity_db;
    let fine_residual = |x: &[f64]| problem.residuals(problem.fine, x);
    let rms = |c: f64| (2.0 * c / fine_usable as f64).sqrt();
    let settings = polish_settings();
    let last_error = std::sync::Mutex::new(None::<String>);
    let polish = |gs: &[&cluster::Cluster]| -> Vec<Option<LsqPoint>> {
        let out: Vec<Result<LsqPoint>> = gs
            .par_iter()
            .map(|g| lsq::solve_core(&fine_residual, &ok[g.leader].1.x, &settings))
            .collect();
        out.into_iter()
            .map(|r| {
                r.map_err(|e| {
                    if let Ok(mut l) = last_error.lock() {
                        l.get_or_insert(e.to_string());
                    }
                })
                .ok()
            })
            .collect()
    };
    let first: Vec<&cluster::Cluster> = groups
        .iter()
        .enumerate()
        .filter(|(k, g)| *k == 0 || screen_rms(costs[g.leader]) <= best_rms + margin)
        .map(|(_, g)| g)
        .take(POLISHED_MINIMA)
        .collect();
    let mut done: Vec<(&cluster::Cluster, LsqPoint)> = first
        .iter()
        .zip(polish(&first))
        .filter_map(|(g, p)| p.map(|p| (*g, p)))
        .collect();
    if let Some(floor) = problem.noise_floor_db {
        let queue: Vec<&cluster::Cluster> = groups
            .iter()
            .filter(|g| !first.iter().any(|f| f.leader == g.leader))
            .take(EXTRA_POLISHED)
            .collect();
        for more in queue.chunks(2) {
            let best = done
                .iter()
                .map(|(_, p)| rms(p.convergence.cost))
                .fold(f64::INFINITY, f64::min);
            if !noise::is_suspect(best, floor) {
                break;
            }
            for (g, p) in more.iter().zip(polish(more)) {
                if let Some(p) = p {
                    done.push((*g, p));
                }
            }
        }
    }
    // a polish can fail where the screening did not (a line of the refinement set
    // where the model has no finite response): the next screened minima then
    for g in groups.iter() {
        if !done.is_empty() {
            break;
        }
        if first.iter().any(|f| f.leader == g.leader) {
            continue;
        }
        if let Some(p) = polish(&[g]).pop().flatten() {
            done.push((g, p));
        }
    }
    if done.is_empty() {
        let why = last_error.lock().ok().and_then(|l| l.clone());
        return Err(Error::fit(
            None,
            format!(
                "the refinement of every screened minimum failed ({})",
                why.unwrap_or_default()
            ),
        ));
    }
    let pts: Vec<Vec<f64>> = done.iter().map(|(_, p)| problem.values(&p.x)).collect();
    let costs: Vec<f64> = done.iter().map(|(_, p)| p.convergence.cost).collect();
    let final_groups = cluster::cluster(&pts, &costs, &floors, CLUSTER_TOLERANCE);
    let minima: Vec<Minimum> = final_groups
        .iter()
        .map(|g| {
            let (lead, p) = &done[g.leader];
            Minimum {
                rms_db: rms(p.convergence.cost),
                cost: p.convergence.cost,
                parameters: problem
                    .free
                    .iter()
                    .zip(&pts[g.leader])
                    .map(|(f, v)| (f.key.clone(), *v))
                    .collect(),
                starts: g.members.iter().map(|&m| done[m].0.members.len()).sum(),
                from: candidates[ok[lead.leader].0].label.clone(),
                converged: p.convergence.converged,
            }
        })
        .collect();
    // 5. answer and identifiability
    let best_idx = final_groups[0].leader;
    let best_point = done[best_idx].1.clone();
    let values = pts[best_idx].clone();
    let mut lsq_result = lsq::finish(&fine_residual, best_point, LsqSettings::default().fd_step)?;
    for (se, (p, x)) in lsq_result
        .std_error
        .iter_mut()
        .zip(problem.free.iter().zip(&lsq_result.x))
    {
        *se *= p.transform.derivative(*x).abs();
    }
    let best = &minima[0];
    let equal: Vec<&Minimum> = minima
        .iter()
        .filter(|m| m.rms_db <= best.rms_db + options.ambiguity_db)
        .collect();
    let mut ambiguous = Vec::new();
    for (j, p) in problem.free.iter().enumerate() {
        let v0 = values[j];
        let vals: Vec<f64> = equal.iter().map(|m| m.parameters[&p.key]).collect();
        if vals
            .iter()
            .any(|v| (v / v0 - 1.0).abs() > AMBIGUITY_SPREAD || !(v0 > 0.0))
            && vals.len() > 1
        {
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            ambiguous.push(Ambiguity {
                key: p.key.clone(),
                range: (lo, hi),
                minima: equal.len(),
            });
        }
    }
    let at_bound = problem
        .free
        .iter()
        .zip(&values)
        .filter_map(|(p, v)| {
            p.at_bound(*v).map(|b| AtBound {
                key: p.key.clone(),
                value: *v,
                bound: b,
            })
        })
        .collect();
    let model = problem.apply(&lsq_result.x)?;
    let best_start = minima[0].from.clone();
    Ok(SearchResult {
        model,
        lsq: lsq_result,
        values,
        summary: SearchSummary {
            starts: options.starts,
            seed: options.seed,
            ambiguity_db: options.ambiguity_db,
            named_starts: named_count,
            scored,
            refined: chosen.len(),
            polished: done.len(),
            best_start,
            minima,
            ambiguous,
            at_bound,
            noise_floor_db: problem.noise_floor_db,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Mode, ModelKind};
    use std::f64::consts::PI;

    /// Two SDOF modes in parallel (mobilities added): `Y = Σ iω/(k_j − ω² m_j + iωc_j)`,
    /// parameters `k1, k2` (N/m) with fixed masses and dampings: a problem with a
    /// wrong local minimum (the modes swapped onto the wrong peaks).
    #[derive(Clone)]
    struct TwoModes(Parameters);

    impl MobilityModel for TwoModes {
        fn kind(&self) -> ModelKind {
            ModelKind::Sdof
        }
        fn mobility(&self, f: &[f64]) -> Vec<Complex64> {
            let p = &self.0;
            f.iter()
                .map(|f| {
                    let w = 2.0 * PI * f;
                    let one = |k: f64, m: f64, c: f64| {
                        Complex64::new(0.0, w) / Complex64::new(k - m * w * w, c * w)
                    };
                    one(p["k1"], 1.0, 20.0) + one(p["k2"], 3.0, 40.0)
                })
                .collect()
        }
        fn parameters(&self) -> Parameters {
            self.0.clone()
        }
        fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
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

    fn two(k1: f64, k2: f64) -> TwoModes {
        TwoModes([("k1".to_string(), k1), ("k2".to_string(), k2)].into())
    }

    fn free() -> Vec<FreeParameter> {
        ["k1", "k2"]
            .iter()
            .map(|k| FreeParameter {
                key: k.to_string(),
                transform: Transform::Log,
                physical_range: (1e4, 1e8),
                design_range: (1e4, 1e8),
            })
            .collect()
    }

    fn data(truth: &TwoModes) -> LevelData {
        let f: Vec<f64> = (10..=1000).map(|i| i as f64).collect();
        LevelData::new(&f, &truth.mobility(&f), None)
    }

    /// From a start on the wrong peaks, the local refinement stays in a wrong
    /// minimum; the global stage finds the truth, deterministically.
    #[test]
    fn global_stage_leaves_a_wrong_basin() {
        // modes at 100 Hz (k1) and 300 Hz (k2)
        let truth = two(
            (2.0 * PI * 100.0f64).powi(2),
            3.0 * (2.0 * PI * 300.0f64).powi(2),
        );
        let fine = data(&truth);
        let screen = fine.logarithmic(SCREEN_LINES);
        let free = free();
        // wrong start: mode 1 near 300 Hz, mode 2 near 100 Hz
        let wrong = vec![
            (2.0 * PI * 290.0f64).powi(2),
            3.0 * (2.0 * PI * 105.0f64).powi(2),
        ];
        let start = two(1.0, 1.0);
        let problem = Problem {
            model: &start,
            free: &free,
            screen: &screen,
            fine: &fine,
            noise_floor_db: noise::noise_floor_db(&fine.level_db),
        };
        let named = [NamedStart {
            label: "wrong".into(),
            values: wrong,
        }];
        let local = run(
            &problem,
            &named,
            &SearchOptions {
                starts: 0,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(local.summary.minima[0].rms_db > 1.0, "{:?}", local.summary);
        let opts = SearchOptions {
            starts: 16,
            seed: 3,
            ..Default::default()
        };
        let global = run(&problem, &named, &opts).unwrap();
        let p = global.model.parameters();
        assert!((p["k1"] / truth.0["k1"] - 1.0).abs() < 1e-6, "{p:?}");
        assert!((p["k2"] / truth.0["k2"] - 1.0).abs() < 1e-6, "{p:?}");
        assert!(global.summary.minima[0].rms_db < 1e-6);
        assert!(global.summary.ambiguous.is_empty());
        assert!(global.summary.minima.len() >= 2, "{:?}", global.summary);
        assert!(global.summary.minima[1].rms_db > global.summary.minima[0].rms_db);
        // deterministic: the same seed gives the same minima, bit for bit
        let again = run(&problem, &named, &opts).unwrap();
        assert_eq!(again.summary, global.summary);
        assert_eq!(again.lsq.x, global.lsq.x);
    }

    /// Two parameters of which only the product is seen: every minimum fits
    /// equally well, so both are ambiguous with their ranges.
    #[test]
    fn flags_ambiguity_and_bounds() {
        #[derive(Clone)]
        struct Product(Parameters);
        impl MobilityModel for Product {
            fn kind(&self) -> ModelKind {
                ModelKind::Sdof
            }
            fn mobility(&self, f: &[f64]) -> Vec<Complex64> {
                let k = self.0["a"] * self.0["b"];
                f.iter()
                    .map(|f| {
                        let w = 2.0 * PI * f;
                        Complex64::new(0.0, w) / Complex64::new(k - w * w, 30.0 * w)
                    })
                    .collect()
            }
            fn parameters(&self) -> Parameters {
                self.0.clone()
            }
            fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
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
        let k = (2.0 * PI * 100.0f64).powi(2);
        let truth = Product([("a".into(), 100.0), ("b".into(), k / 100.0)].into());
        let f: Vec<f64> = (10..=400).map(|i| i as f64).collect();
        let fine = LevelData::new(&f, &truth.mobility(&f), None);
        let screen = fine.logarithmic(64);
        let free: Vec<FreeParameter> = ["a", "b"]
            .iter()
            .map(|key| FreeParameter {
                key: key.to_string(),
                transform: Transform::Log,
                physical_range: (1.0, 1e6),
                design_range: (1.0, 1e6),
            })
            .collect();
        let problem = Problem {
            model: &truth,
            free: &free,
            screen: &screen,
            fine: &fine,
            noise_floor_db: None,
        };
        let out = run(
            &problem,
            &[],
            &SearchOptions {
                starts: 16,
                seed: 1,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(out.summary.minima[0].rms_db < 1e-6);
        let keys: Vec<&str> = out
            .summary
            .ambiguous
            .iter()
            .map(|a| a.key.as_str())
            .collect();
        assert_eq!(keys, vec!["a", "b"], "{:?}", out.summary);
        let a = out.summary.ambiguity("a").unwrap();
        assert!(a.range.1 > 1.1 * a.range.0 && a.minima >= 2);
        assert!(out.summary.notes()[0].starts_with("ambiguous:"));
    }

    #[test]
    fn level_data_subsets() {
        let f: Vec<f64> = (1..=3000).map(|i| i as f64).collect();
        let y: Vec<Complex64> = f.iter().map(|_| Complex64::new(1e-3, 0.0)).collect();
        let d = LevelData::new(&f, &y, None);
        let l = d.logarithmic(128);
        assert!(l.len() <= 128 && l.len() > 90, "{}", l.len());
        assert_eq!(l.frequency_hz[0], 1.0);
        assert_eq!(*l.frequency_hz.last().unwrap(), 3000.0);
        // all of the first lines are kept where the sequence is denser than the lines
        assert_eq!(&l.frequency_hz[..3], &[1.0, 2.0, 3.0]);
        assert!(l.frequency_hz.windows(2).all(|w| w[1] > w[0]));
        let u = d.uniform(800);
        assert!(u.len() <= 800 && u.len() >= 700);
        // dropouts weigh nothing
        let mut y2 = y.clone();
        y2[5] = Complex64::new(0.0, 0.0);
        let d2 = LevelData::new(&f, &y2, Some(&vec![0.25; f.len()]));
        assert_eq!(d2.weight[5], 0.0);
        assert_eq!(d2.weight[6], 0.5);
        assert_eq!(d2.usable(), 2999);
    }
}
