//! Resonances as poles: poly-reference LSCF over model orders, a
//! stabilisation diagram, automatic selection of the physical poles and
//! LSFD modal constants (`docs/poles.md §7`).
//!
//! Stages, each a module:
//! 1. [`lscf`] — the common-denominator rational model of all FRFs in the
//!    z-domain, `z = exp(−iωΔt)`, `Δt = 1/(2 f_max)`, with real coefficients,
//!    fitted by the reduced normal equations at orders `n = 2, 4, …, N`
//!    (normalised to `a_n = 1`; least squares, or by default the generalised
//!    total-least-squares solution that removes the noise bias of the
//!    damping, [`Denominator`]); poles `s = −ln(z)/Δt` from the roots of the
//!    denominator ([`roots`]: Aberth–Ehrlich warm-started from the previous
//!    order, faer's companion-matrix eigenvalues for the first order and as
//!    the fallback).
//! 2. [`stabilisation`] — frequency (1 %), damping (5 %) and modal-vector
//!    (MAC ≥ 0.95) stability between consecutive orders, `0 < ζ < 0.5`, and
//!    the clustering that picks the physical poles.
//! 3. [`lsfd`] — modal constants, lower and upper residuals with the selected
//!    poles fixed, the reconstructed FRFs and their error.
//!
//! **Conventions.** A pole `s = −ζω_n + iω_n√(1−ζ²)` (rad/s) gives the natural
//! frequency `f_n = |s|/2π`, the damping ratio `ζ = −Re s/|s|` and the loss
//! factor `η = 2ζ` (the viscous–hysteretic equivalence at resonance). The
//! exact hysteretic reading of the same pole, `ω² = ω_h²(1 + iη_h)` with
//! `ω = −is`, i.e. `ω_h² = Re(−s²)`, `η_h = Im(−s²)/Re(−s²)`, is given too; it
//! differs from `(f_n, 2ζ)` at second order in ζ.
//!
//! **Quantity.** The FRFs may be receptance, mobility or accelerance. Every FRF
//! is converted exactly to mobility (`Y = iωH = A/(iω)`) before the
//! estimation, so the poles, the modal constants and the residual terms do not
//! depend on which quantity the file holds (only the weighting of the least
//! squares is that of mobility). Modal constants and residual terms are
//! reported in receptance form (see [`lsfd`]): `r_m` in m/(N s), `LR` in
//! m/(N s²), `UR` in m/N; the modal term of an FRF of quantity `q` is
//! `(iω)^q r_m/(iω − s_m)`. The reconstructed FRFs are in each FRF's own
//! quantity.

use std::f64::consts::PI;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frf::{Frf, Quantity};

pub mod lscf;
pub mod lsfd;
pub mod roots;
pub mod stabilisation;

pub use lscf::{Denominator, RootSolver};
pub use stabilisation::{OrderPoles, Pole, StabilityCriteria};

/// Highest model order accepted.
pub const MAX_MODEL_ORDER: usize = 400;

/// Settings of a pole estimation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PoleSettings {
    /// Band in Hz (None: every line above 0 Hz).
    pub band_hz: Option<(f64, f64)>,
    /// Highest model order N (even, 2…[`MAX_MODEL_ORDER`]); orders 2, 4, …, N are fitted.
    pub max_order: usize,
    /// Stabilisation and selection tolerances.
    pub criteria: StabilityCriteria,
    /// Root solver of the LSCF denominators.
    pub roots: RootSolver,
    /// Least squares or total least squares for the LSCF denominators.
    pub denominator: Denominator,
    /// Fit the lower residual `LR/ω²` in the LSFD.
    pub lower_residual: bool,
    /// Fit the upper residual `UR` in the LSFD.
    pub upper_residual: bool,
}

impl Default for PoleSettings {
    fn default() -> Self {
        PoleSettings {
            band_hz: None,
            max_order: 80,
            criteria: StabilityCriteria::default(),
            roots: RootSolver::Aberth,
            denominator: Denominator::Tls,
            lower_residual: true,
            upper_residual: true,
        }
    }
}

/// One physical mode: a selected pole with its LSFD modal constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PhysicalMode {
    /// Natural frequency `f_n = |s|/2π`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio `ζ = −Re s/|s|`.
    pub damping_ratio: f64,
    /// Loss factor `η = 2ζ`.
    pub loss_factor: f64,
    /// Damped natural frequency `Im s/2π`, Hz.
    pub damped_frequency_hz: f64,
    /// Hysteretic natural frequency `√Re(−s²)/2π`, Hz.
    pub hysteretic_frequency_hz: f64,
    /// Hysteretic loss factor `Im(−s²)/Re(−s²)`.
    pub hysteretic_loss_factor: f64,
    /// The pole `s`, rad/s, as `[Re, Im]`.
    pub pole_rad_s: Complex64,
    /// Number of model orders at which the mode is stable (cluster size).
    pub stability_count: usize,
    /// Model order of the representative pole.
    pub order: usize,
    /// Lowest model order in the cluster.
    pub first_order: usize,
    /// Standard deviation of the cluster's natural frequencies, Hz.
    pub frequency_spread_hz: f64,
    /// Standard deviation of the cluster's damping ratios.
    pub damping_spread: f64,
    /// LSFD modal constant per FRF (receptance form, m/(N s)) as `[Re, Im]`.
    pub modal_constants: Vec<Complex64>,
}

/// Per-FRF LSFD residual terms and reconstruction quality.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrfFit {
    /// Quantity of the FRF as given.
    pub quantity: Quantity,
    /// Lower residual `LR` (receptance form, `+LR/ω²`), m/(N s²), as `[Re, Im]`.
    pub lower_residual: Complex64,
    /// Upper residual `UR` (receptance form), m/N, as `[Re, Im]`.
    pub upper_residual: Complex64,
    /// `‖X̂ − X‖/‖X‖` over the band (the same in every quantity up to the
    /// weighting; computed in mobility, the fitted quantity).
    pub relative_error: f64,
    /// RMS level difference `20 log10 |X̂/X|` over the band, dB.
    pub level_error_db: f64,
}

/// The result of [`estimate`].
#[derive(Debug, Clone, PartialEq)]
pub struct PoleEstimate {
    /// First and last line used, Hz.
    pub band_hz: (f64, f64),
    /// Number of lines used.
    pub lines: usize,
    /// `Δt = 1/(2 f_max)`, s.
    pub sampling_time_s: f64,
    /// Every order's poles in the band, with stability flags.
    pub orders: Vec<OrderPoles>,
    /// The selected physical modes, by frequency.
    pub modes: Vec<PhysicalMode>,
    /// Per FRF: residual terms and reconstruction error.
    pub frfs: Vec<FrfFit>,
    /// Reconstructed FRFs on the band lines, each in its own quantity.
    pub reconstructed: Vec<Frf>,
    /// The smallest stability count used for the selection.
    pub min_count: usize,
    /// Orders whose roots came from the companion matrix after the Aberth
    /// iteration did not converge.
    pub companion_fallbacks: usize,
    /// Orders skipped because their reduced normal equations were singular.
    pub singular_orders: Vec<usize>,
}

/// `(frequencies in Hz, values in mobility per FRF)` of the band lines.
type Prepared = (Vec<f64>, Vec<Vec<Complex64>>);

/// Check the FRFs share one grid, keep the band's lines above 0 Hz and
/// convert them to mobility.
fn prepare(frfs: &[Frf], band_hz: Option<(f64, f64)>) -> Result<Prepared> {
    let first = frfs
        .first()
        .ok_or_else(|| Error::Data("poles: no FRF given".into()))?;
    let name = |i: usize| match frfs[i].metadata().dataset_index {
        Some(d) => format!("FRF {i} (dataset {d})"),
        None => format!("FRF {i}"),
    };
    let grid = first.frequency_hz();
    for (i, f) in frfs.iter().enumerate().skip(1) {
        let fi = f.frequency_hz();
        let same = fi.len() == grid.len()
            && fi
                .iter()
                .zip(grid)
                .all(|(a, b)| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()));
        if !same {
            return Err(Error::InvalidOption {
                option: "datasets",
                value: None,
                why: format!(
                "{} has a different frequency grid from {} ({} lines, {}–{} Hz, against {} lines, {}–{} Hz): poly-reference poles need FRFs on one grid",
                name(i),
                name(0),
                fi.len(),
                fi[0],
                fi[fi.len() - 1],
                grid.len(),
                grid[0],
                grid[grid.len() - 1],
            ),
            });
        }
    }
    let (lo, hi) = band_hz.unwrap_or((0.0, f64::INFINITY));
    let idx: Vec<usize> = (0..grid.len())
        .filter(|&i| {
            let f = grid[i];
            f > 0.0 && f >= lo && f <= hi
        })
        .collect();
    if idx.len() < 4 {
        return Err(Error::option(
            "band",
            format!("{lo}:{hi}"),
            format!(
                "{} lines above 0 Hz in the band: too few for poles (data cover {}–{} Hz)",
                idx.len(),
                grid[0],
                grid[grid.len() - 1]
            ),
        ));
    }
    let freq: Vec<f64> = idx.iter().map(|&i| grid[i]).collect();
    let values = frfs
        .iter()
        .map(|f| {
            Ok(f.select(&idx)
                .to_quantity(Quantity::Mobility)?
                .values()
                .to_vec())
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((freq, values))
}

/// Power of `iω` of a quantity relative to receptance.
fn power(q: Quantity) -> i32 {
    match q {
        Quantity::Receptance => 0,
        Quantity::Mobility => 1,
        Quantity::Accelerance => 2,
    }
}

/// Poles, stabilisation diagram, physical modes and LSFD of FRFs that share
/// one frequency grid (e.g. every FRF dataset of a UFF file, references and
/// responses alike).
pub fn estimate(frfs: &[Frf], settings: &PoleSettings) -> Result<PoleEstimate> {
    let n = settings.max_order;
    if !(2..=MAX_MODEL_ORDER).contains(&n) || !n.is_multiple_of(2) {
        return Err(Error::option(
            "max_order",
            n,
            format!("must be even, 2 to {MAX_MODEL_ORDER} (orders 2, 4, …, N are fitted)"),
        ));
    }
    let c = &settings.criteria;
    for (key, v, ok) in [
        (
            "frequency_tolerance",
            c.frequency_tolerance,
            c.frequency_tolerance > 0.0 && c.frequency_tolerance < 1.0,
        ),
        (
            "damping_tolerance",
            c.damping_tolerance,
            c.damping_tolerance > 0.0 && c.damping_tolerance < 1.0,
        ),
        (
            "mac_threshold",
            c.mac_threshold,
            c.mac_threshold >= 0.0 && c.mac_threshold <= 1.0,
        ),
        (
            "max_damping_ratio",
            c.max_damping_ratio,
            c.max_damping_ratio > 0.0 && c.max_damping_ratio <= 1.0,
        ),
    ] {
        if !ok {
            return Err(Error::option(key, v, "out of range"));
        }
    }
    let (freq, values) = prepare(frfs, settings.band_hz)?;
    let sweep = lscf::sweep(
        &freq,
        &values,
        &lscf::LscfOptions {
            max_order: n,
            roots: settings.roots,
            denominator: settings.denominator,
        },
    )?;
    let orders = stabilisation::classify(&sweep, c);
    let min_count = c
        .min_count
        .unwrap_or_else(|| stabilisation::default_min_count(orders.len()));
    let clusters = stabilisation::select(&orders, c);
    let poles: Vec<Complex64> = clusters
        .iter()
        .map(|cl| orders[cl.representative.0].poles[cl.representative.1].pole_rad_s)
        .collect();
    let fit = lsfd::fit(
        &freq,
        &values,
        1,
        &poles,
        settings.lower_residual,
        settings.upper_residual,
    )?;
    let modes = clusters
        .iter()
        .enumerate()
        .map(|(m, cl)| {
            let p = &orders[cl.representative.0].poles[cl.representative.1];
            let s = p.pole_rad_s;
            let lam = -(s * s);
            PhysicalMode {
                frequency_hz: p.frequency_hz,
                damping_ratio: p.damping_ratio,
                loss_factor: 2.0 * p.damping_ratio,
                damped_frequency_hz: s.im / (2.0 * PI),
                hysteretic_frequency_hz: lam.re.max(0.0).sqrt() / (2.0 * PI),
                hysteretic_loss_factor: lam.im / lam.re,
                pole_rad_s: s,
                stability_count: cl.members.len(),
                order: p.order,
                first_order: cl
                    .members
                    .iter()
                    .map(|&(u, _)| orders[u].order)
                    .min()
                    .unwrap_or(p.order),
                frequency_spread_hz: cl.frequency_spread_hz,
                damping_spread: cl.damping_spread,
                modal_constants: fit.modal_constants.iter().map(|r| r[m]).collect(),
            }
        })
        .collect();
    let mut fits = Vec::with_capacity(frfs.len());
    let mut reconstructed = Vec::with_capacity(frfs.len());
    for (o, frf) in frfs.iter().enumerate() {
        fits.push(FrfFit {
            quantity: frf.quantity(),
            lower_residual: fit.lower_residual[o],
            upper_residual: fit.upper_residual[o],
            relative_error: lsfd::relative_error(&values[o], &fit.reconstructed[o]),
            level_error_db: lsfd::level_error_db(&values[o], &fit.reconstructed[o]),
        });
        // back to the FRF's own quantity: X_q = Y (iω)^(q−1)
        let k = power(frf.quantity()) - 1;
        let v: Vec<Complex64> = fit.reconstructed[o]
            .iter()
            .zip(&freq)
            .map(|(y, f)| y * Complex64::new(0.0, 2.0 * PI * f).powi(k))
            .collect();
        let mut rec = Frf::new(freq.clone(), v, frf.quantity())?;
        let (src, dst) = (frf.metadata(), rec.metadata_mut());
        dst.format = "lsfd".into();
        dst.dataset_index = src.dataset_index;
        dst.response_node = src.response_node;
        dst.response_direction = src.response_direction;
        dst.reference_node = src.reference_node;
        dst.reference_direction = src.reference_direction;
        reconstructed.push(rec);
    }
    Ok(PoleEstimate {
        band_hz: (freq[0], freq[freq.len() - 1]),
        lines: freq.len(),
        sampling_time_s: sweep.sampling_time_s,
        orders,
        modes,
        frfs: fits,
        reconstructed,
        min_count,
        companion_fallbacks: sweep.companion_fallbacks,
        singular_orders: sweep.singular_orders,
    })
}
