//! Resonance peaks (and anti-resonances) of a mobility.
//!
//! A peak is a local maximum of `|Y|` whose topographic prominence — its
//! level above the higher of the lowest points between it and the nearest
//! higher ground on either side — reaches a threshold (default 1 dB), which
//! keeps measurement noise (1 % complex noise moves the level by ≈ 0.09 dB)
//! from creating peaks. Lines with coherence below 0.5 cannot be peaks.
//!
//! Location between lines: a local SDOF fit, exact for an isolated SDOF
//! mobility (`1/|Y|² = k²/ω² + (c² − 2km) + m²ω²` is linear in its three
//! coefficients), gives the natural frequency, damping and the level at that
//! frequency; it uses every line within 1 dB of the top when there are at
//! least five (so that measurement noise averages out on a finely sampled
//! peak), else the two lines either side of the peak. The loss factor
//! `η = Δf/f₀` is taken from the measured −3 dB crossings (linear
//! interpolation of |Y|², searched out to the higher ground on either side, so
//! that noise dips near the top do not stop the search) when the band holds at
//! least three lines, else from the local SDOF fit (see `local_sdof_fit`).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::frf::Frf;

/// One peak of |Y| (or of 1/|Y| for an anti-resonance).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Resonance {
    /// Peak frequency, interpolated between lines, Hz.
    pub frequency_hz: f64,
    /// Mobility level at the peak frequency (from the local SDOF fit; the peak
    /// line's level when there is none), dB re 1 m/(N s).
    pub level_db: f64,
    /// Half-power loss factor `η = Δf/f0`, when it could be measured.
    pub loss_factor: Option<f64>,
    /// Prominence, dB.
    pub prominence_db: f64,
    /// Half-power bandwidth `η f0` in frequency lines (local spacing): below 1
    /// the peak is narrower than the resolution and η comes from the local
    /// SDOF fit through a few lines only — exact on clean data, a rough value
    /// (an upper bound, typically) on noisy data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bandwidth_lines: Option<f64>,
}

/// Peak-picking settings.
#[derive(Debug, Clone)]
pub struct PeakSettings {
    /// Band (Hz) to search (None: all data).
    pub band_hz: Option<(f64, f64)>,
    /// Minimum prominence in dB.
    pub prominence_db: f64,
}

impl Default for PeakSettings {
    fn default() -> Self {
        PeakSettings {
            band_hz: None,
            prominence_db: 1.0,
        }
    }
}

/// Depth below the peak (dB) of the lines the wide local SDOF fit uses.
/// Rise (dB) above the lowest level passed that ends a half-power search: a
/// neighbouring mode (measurement noise of a few per cent moves levels by
/// well under 1 dB).
const RISE_DB: f64 = 1.0;

const TOP_DB: f64 = 1.0;

/// Peaks of |Y| (the FRF is converted to mobility), in frequency order.
pub fn find_peaks(frf: &Frf, settings: &PeakSettings) -> Result<Vec<Resonance>> {
    let (f, mag2, coh) = prepare(frf, settings)?;
    Ok(extrema(
        &f,
        &mag2,
        coh.as_deref(),
        settings.prominence_db,
        false,
    ))
}

/// Anti-resonances: peaks of 1/|Y| (minima of the mobility), same fields
/// (`level_db` is that of Y at the minimum; loss factor from the half-power width of 1/|Y|).
pub fn find_antiresonances(frf: &Frf, settings: &PeakSettings) -> Result<Vec<Resonance>> {
    let (f, mag2, coh) = prepare(frf, settings)?;
    Ok(extrema(
        &f,
        &mag2,
        coh.as_deref(),
        settings.prominence_db,
        true,
    ))
}

type Prepared = (Vec<f64>, Vec<f64>, Option<Vec<f64>>);

fn prepare(frf: &Frf, settings: &PeakSettings) -> Result<Prepared> {
    if !(settings.prominence_db.is_finite() && settings.prominence_db >= 0.0) {
        return Err(Error::parameter(
            "prominence_db",
            format!(
                "must be a finite number of dB ≥ 0 (got {})",
                settings.prominence_db
            ),
        ));
    }
    let y = frf.mobility()?;
    let y = match settings.band_hz {
        Some((lo, hi)) => y.band(lo, hi)?,
        None => y,
    };
    if y.len() < 3 {
        return Err(Error::fit(
            None,
            format!(
                "only {} frequency lines in the band: at least 3 are needed to find a peak",
                y.len()
            ),
        )
        .with_input_opt(y.metadata().source_path.as_deref()));
    }
    // Lines without a finite positive level (|Y| = 0: a dropout; overflow)
    // are left out: a one-line notch would otherwise make its neighbours
    // prominent "peaks" and a dip of −∞ dB an anti-resonance.
    let keep: Vec<usize> = (0..y.len())
        .filter(|&i| {
            let m = y.values()[i].norm_sqr();
            m.is_finite() && m > 0.0
        })
        .collect();
    let mag2: Vec<f64> = keep.iter().map(|&i| y.values()[i].norm_sqr()).collect();
    let f: Vec<f64> = keep.iter().map(|&i| y.frequency_hz()[i]).collect();
    let coh = y
        .coherence()
        .as_ref()
        .map(|c| keep.iter().map(|&i| c[i]).collect());
    if f.len() < 3 {
        return Err(Error::fit(
            None,
            format!("only {} frequency lines with a non-zero level in the band: at least 3 are needed to find a peak", f.len()),
        )
        .with_input_opt(y.metadata().source_path.as_deref()));
    }
    Ok((f, mag2, coh))
}

/// Prominent maxima of `mag2` (or of `1/mag2` when `invert`).
fn extrema(
    f: &[f64],
    mag2: &[f64],
    coh: Option<&[f64]>,
    min_prominence_db: f64,
    invert: bool,
) -> Vec<Resonance> {
    let n = f.len();
    // Work in dB of the quantity whose maxima we want.
    let l: Vec<f64> = mag2
        .iter()
        .map(|m| {
            let db = 10.0 * m.max(1e-300).log10();
            if invert {
                -db
            } else {
                db
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut i = 1;
    while i + 1 < n {
        // Plateaus: treat a run of equal values as one candidate at its centre.
        if !(l[i] > l[i - 1]) {
            i += 1;
            continue;
        }
        let mut j = i;
        while j + 1 < n && l[j + 1] == l[i] {
            j += 1;
        }
        if j + 1 >= n || !(l[j + 1] < l[i]) {
            i = j + 1;
            continue;
        }
        let peak = (i + j) / 2;
        i = j + 1;
        if let Some(c) = coh {
            if c[peak] < 0.5 {
                continue;
            }
        }
        // Prominence: walk out to higher ground on each side.
        let (mut left_min, mut a) = (l[peak], peak);
        while a > 0 && l[a - 1] <= l[peak] {
            a -= 1;
            left_min = left_min.min(l[a]);
        }
        let (mut right_min, mut b) = (l[peak], peak);
        while b + 1 < n && l[b + 1] <= l[peak] {
            b += 1;
            right_min = right_min.min(l[b]);
        }
        let prominence = l[peak] - left_min.max(right_min);
        if prominence < min_prominence_db {
            continue;
        }
        // Basin of this peak: down to the nearest minima on each side.
        let mut lo = peak;
        while lo > 0 && l[lo - 1] < l[lo] {
            lo -= 1;
        }
        let mut hi = peak;
        while hi + 1 < n && l[hi + 1] < l[hi] {
            hi += 1;
        }
        // The −3 dB crossings are searched out to higher ground (a, b), not only in the
        // basin: on a finely sampled noisy peak the basin ends at the first noise dip,
        // a line or two from the top.
        // A peak less than 3 dB above its surroundings has no half-power points
        // of its own (a crossing found would lie on the background's slope).
        let crossings = if prominence >= 3.0 {
            half_power_crossings(f, &l, peak, a, b)
        } else {
            None
        };
        // With the top 1 dB of the peak resolved by at least 5 lines, the local SDOF
        // fit uses all of them (noise averages out, and the top of the peak is where
        // neighbouring modes skew it least); otherwise the ±2 lines around the peak.
        let wide = {
            let (mut s, mut e) = (peak, peak);
            while s > a && l[s - 1] >= l[peak] - TOP_DB {
                s -= 1;
            }
            while e < b && l[e + 1] >= l[peak] - TOP_DB {
                e += 1;
            }
            (e >= s + 4).then_some((s, e))
        };
        let (f0, eta_fit, q0) = match wide {
            Some((s, e)) => local_sdof_fit(f, &l, peak, (s, e), (f[s], f[e])),
            None => local_sdof_fit(
                f,
                &l,
                peak,
                (peak.saturating_sub(2).max(lo), (peak + 2).min(hi)),
                (f[peak.saturating_sub(1).max(lo)], f[(peak + 1).min(hi)]),
            ),
        };
        // Below 3 dB of prominence neither the crossings nor the local fit's
        // curvature measure the mode's damping (a shallow bump fits any width).
        let eta = crossings
            .and_then(|(left, right)| half_power_eta(f, left, right, f0))
            .or(eta_fit)
            .filter(|_| prominence >= 3.0);
        // Level at the fitted frequency (the fit's 1/|Y|² there, relative to the peak
        // line's); the peak line's own level when there is no fit.
        let line_db = 10.0 * mag2[peak].max(1e-300).log10();
        let level = match q0 {
            Some(q) if !invert && q > 0.0 && q <= 1.0 => line_db - 10.0 * q.log10(),
            _ => line_db,
        };
        let spacing = 0.5 * (f[(peak + 1).min(n - 1)] - f[peak.saturating_sub(1)]);
        out.push(Resonance {
            frequency_hz: f0,
            level_db: level,
            loss_factor: eta,
            prominence_db: prominence,
            bandwidth_lines: eta.filter(|_| spacing > 0.0).map(|e| e * f0 / spacing),
        });
    }
    out
}

/// Local SDOF fit around the peak. For `Y = iω/(k − mω² + icω)`,
/// `1/|Y|² = α/ω² + β + γω²` exactly, with `γ = m²`, `α = k²`,
/// `β = c² − 2km`: linear in (α, β, γ). A least-squares fit on the lines
/// `window` (inclusive indices) gives `ω₀ = (α/γ)^¼` and
/// `η = c/(mω₀) = √((β + 2√(αγ))/γ)/ω₀`; the vertex must lie within `bounds_hz`.
/// Returns (f₀, η, q₀) with q₀ = 1/|Y(f₀)|² relative to the peak line's.
fn local_sdof_fit(
    f: &[f64],
    l: &[f64],
    peak: usize,
    window: (usize, usize),
    bounds_hz: (f64, f64),
) -> (f64, Option<f64>, Option<f64>) {
    let (s, e) = window;
    if e < s + 2 || f[s] <= 0.0 {
        return (f[peak], None, None);
    }
    // Scale ω by the peak line and q by its value for conditioning.
    let wpk = f[peak];
    let qpk = 10f64.powf(-l[peak] / 10.0);
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for k in s..=e {
        let x = f[k] / wpk;
        let q = 10f64.powf(-l[k] / 10.0) / qpk;
        let row = [1.0 / (x * x), 1.0, x * x];
        for r in 0..3 {
            for c in 0..3 {
                ata[r][c] += row[r] * row[c];
            }
            atb[r] += row[r] * q;
        }
    }
    let Some([alpha, beta, gamma]) = solve3(ata, atb) else {
        return (f[peak], None, None);
    };
    if !(alpha > 0.0 && gamma > 0.0) {
        return (f[peak], None, None);
    }
    let x0 = (alpha / gamma).powf(0.25);
    if !(x0 >= bounds_hz.0 / wpk && x0 <= bounds_hz.1 / wpk) {
        return (f[peak], None, None);
    }
    let b = beta + 2.0 * (alpha * gamma).sqrt();
    let eta = if b > 0.0 {
        Some((b / gamma).sqrt() / x0)
    } else {
        None
    };
    let q0 = alpha / (x0 * x0) + beta + gamma * x0 * x0;
    (x0 * wpk, eta, Some(q0))
}

/// Half-power (−3 dB) crossings by linear interpolation of |·|², searched outward
/// from the peak within `lo..=hi` (the ground below the peak on each side).
fn half_power_crossings(
    f: &[f64],
    l: &[f64],
    peak: usize,
    lo: usize,
    hi: usize,
) -> Option<(f64, f64)> {
    let p = |k: usize| 10f64.powf(l[k] / 10.0);
    let target = p(peak) / 2.0;
    // Walking out, a climb of more than RISE_DB above the lowest level passed
    // is a neighbouring mode, not noise: the dip to it is shallower than 3 dB
    // and this side has no half-power point of its own.
    let mut k = peak;
    let mut lowest = l[peak];
    let left = loop {
        if k == lo || l[k - 1] > lowest + RISE_DB {
            break None;
        }
        if p(k - 1) <= target {
            let t = (p(k) - target) / (p(k) - p(k - 1));
            break Some(f[k] - t * (f[k] - f[k - 1]));
        }
        k -= 1;
        lowest = lowest.min(l[k]);
    }?;
    let mut k = peak;
    let mut lowest = l[peak];
    let right = loop {
        if k == hi || l[k + 1] > lowest + RISE_DB {
            break None;
        }
        if p(k + 1) <= target {
            let t = (p(k) - target) / (p(k) - p(k + 1));
            break Some(f[k] + t * (f[k + 1] - f[k]));
        }
        k += 1;
        lowest = lowest.min(l[k]);
    }?;
    Some((left, right))
}

/// `η = Δf/f₀` from the crossings. A crossing is measured, not guessed, only when
/// the half-power band holds at least three lines; narrower peaks use the local
/// SDOF fit.
fn half_power_eta(f: &[f64], left: f64, right: f64, f0: f64) -> Option<f64> {
    let inside = f.iter().filter(|&&x| x > left && x < right).count();
    if inside < 3 || right - left <= 0.0 || f0 <= 0.0 {
        return None;
    }
    Some((right - left) / f0)
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let m = nalgebra::Matrix3::from_fn(|r, c| a[r][c]);
    let v = nalgebra::Vector3::new(b[0], b[1], b[2]);
    m.lu().solve(&v).map(|x| [x[0], x[1], x[2]])
}

/// Where a fit takes its measured resonances from (`docs/poles.md` §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ResonanceSource {
    /// The poles when they find every peak and a mode the peaks miss (two
    /// modes merged into one peak, a mode on the flank of another) — at most
    /// as many missed modes as peaks — else the peaks.
    #[default]
    Auto,
    /// The physical poles of a rational-fraction fit ([`crate::identify::poles`]).
    Poles,
    /// The peaks of |Y| with half-power loss factors ([`find_peaks`]).
    Peaks,
}

impl ResonanceSource {
    /// `auto`, `poles` or `peaks`.
    pub fn name(self) -> &'static str {
        match self {
            ResonanceSource::Auto => "auto",
            ResonanceSource::Poles => "poles",
            ResonanceSource::Peaks => "peaks",
        }
    }
}

impl std::fmt::Display for ResonanceSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ResonanceSource {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(ResonanceSource::Auto),
            "poles" => Ok(ResonanceSource::Poles),
            "peaks" => Ok(ResonanceSource::Peaks),
            _ => Err(Error::option(
                "resonance_source",
                s,
                "expected poles, peaks or auto",
            )),
        }
    }
}

/// Highest model order of the pole estimate behind a fit's resonances.
pub const FIT_POLE_MAX_ORDER: usize = 80;

/// The resonances a fit's first stage uses, in frequency order, with where
/// they come from.
#[derive(Debug, Clone, PartialEq)]
pub struct FitResonances {
    /// The resonances (for poles: the hysteretic reading `ω² = ω_h²(1 + iη_h)`
    /// of each physical pole, `frequency_hz` = f_h, `loss_factor` = η_h, the
    /// measured level at f_h, and the prominence of the peak it matches, 0 dB
    /// for a mode no peak shows).
    pub resonances: Vec<Resonance>,
    /// [`ResonanceSource::Poles`] or [`ResonanceSource::Peaks`]: what was used.
    pub used: ResonanceSource,
    /// What was asked for.
    pub asked: ResonanceSource,
    /// The peaks of |Y| in the band (always searched).
    pub peaks: Vec<Resonance>,
    /// The pole modes (empty when the poles were not estimated or failed).
    pub poles: Vec<Resonance>,
    /// Pole frequencies (Hz) that no peak matches.
    pub missed_by_peaks_hz: Vec<f64>,
    /// Why the source was chosen, for the fit's notes.
    pub note: String,
}

/// The resonances of the mobility `y` in `band_hz` for a fit's first stage,
/// from `source` ([`ResonanceSource`]): the peaks (prominence
/// `prominence_db`, [`find_peaks`]) and, unless `Peaks`, the physical poles of
/// the LSCF estimate ([`crate::identify::poles::estimate`], orders 2…
/// [`FIT_POLE_MAX_ORDER`], default criteria). Peaks and poles are paired one
/// to one, nearest first, within `max(η f, 2 Δf)` of the pole (its half-power
/// bandwidth, at least two lines); `Auto` takes the poles when every peak has
/// its pole and some pole has no peak, but no more of those than there are
/// peaks (far more modes than peaks are groups of modes under each peak, as
/// on a 3D FE tyre), else the peaks. A pole no peak matches is left out when
/// its half-power bandwidth `η f` reaches past the band. An estimate that fails
/// falls back to the peaks under `Auto`, and is the error under `Poles`.
pub fn fit_resonances(
    y: &Frf,
    band_hz: (f64, f64),
    prominence_db: f64,
    source: ResonanceSource,
) -> Result<FitResonances> {
    let peaks = find_peaks(
        y,
        &PeakSettings {
            band_hz: Some(band_hz),
            prominence_db,
        },
    )?;
    let mut out = FitResonances {
        resonances: peaks.clone(),
        used: ResonanceSource::Peaks,
        asked: source,
        peaks,
        poles: Vec::new(),
        missed_by_peaks_hz: Vec::new(),
        note: "resonances from the peaks of |Y| (asked for)".into(),
    };
    if source == ResonanceSource::Peaks {
        return Ok(out);
    }
    let settings = crate::identify::poles::PoleSettings {
        band_hz: Some(band_hz),
        max_order: FIT_POLE_MAX_ORDER,
        ..Default::default()
    };
    let est = match crate::identify::poles::estimate(std::slice::from_ref(y), &settings) {
        Ok(e) => e,
        Err(e) if source == ResonanceSource::Auto => {
            out.note = format!("resonances from the peaks of |Y|: the pole estimate failed ({e})");
            return Ok(out);
        }
        Err(e) => return Err(e),
    };
    let mobility = y.mobility()?;
    let (f, v) = (mobility.frequency_hz(), mobility.values());
    let df = if f.len() > 1 {
        (f[f.len() - 1] - f[0]) / (f.len() - 1) as f64
    } else {
        1.0
    };
    let mut poles: Vec<Resonance> = est
        .modes
        .iter()
        .filter(|m| {
            m.hysteretic_frequency_hz.is_finite()
                && (band_hz.0..=band_hz.1).contains(&m.hysteretic_frequency_hz)
                && m.hysteretic_loss_factor.is_finite()
                && m.hysteretic_loss_factor > 0.0
        })
        .map(|m| {
            let fh = m.hysteretic_frequency_hz;
            let eta = m.hysteretic_loss_factor;
            Resonance {
                frequency_hz: fh,
                level_db: level_at(f, v, fh),
                loss_factor: Some(eta),
                prominence_db: 0.0,
                bandwidth_lines: Some(eta * fh / df),
            }
        })
        .collect();
    poles.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    // pair peaks and poles one to one, nearest first
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, p) in out.peaks.iter().enumerate() {
        for (j, q) in poles.iter().enumerate() {
            let d = (p.frequency_hz - q.frequency_hz).abs();
            let tol = (q.loss_factor.unwrap_or(0.0) * q.frequency_hz).max(2.0 * df);
            if d <= tol {
                pairs.push((d, i, j));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut peak_of_pole: Vec<Option<usize>> = vec![None; poles.len()];
    let mut pole_of_peak: Vec<Option<usize>> = vec![None; out.peaks.len()];
    for (_, i, j) in pairs {
        if pole_of_peak[i].is_none() && peak_of_pole[j].is_none() {
            pole_of_peak[i] = Some(j);
            peak_of_pole[j] = Some(i);
        }
    }
    for (q, i) in poles.iter_mut().zip(&peak_of_pole) {
        if let Some(i) = i {
            q.prominence_db = out.peaks[*i].prominence_db;
        }
    }
    // A mode no peak shows whose half-power bandwidth reaches past the band
    // is not measured well enough to use (its pole is biased by the cut).
    let inside = |q: &Resonance| {
        let w = q.loss_factor.unwrap_or(0.0) * q.frequency_hz;
        q.frequency_hz - w > band_hz.0 && q.frequency_hz + w < band_hz.1
    };
    let keep: Vec<bool> = poles
        .iter()
        .zip(&peak_of_pole)
        .map(|(q, i)| i.is_some() || inside(q))
        .collect();
    let mut k = keep.iter();
    poles.retain(|_| *k.next().unwrap_or(&true));
    let mut k = keep.iter();
    peak_of_pole.retain(|_| *k.next().unwrap_or(&true));
    out.missed_by_peaks_hz = poles
        .iter()
        .zip(&peak_of_pole)
        .filter(|(_, i)| i.is_none())
        .map(|(q, _)| q.frequency_hz)
        .collect();
    let unpaired_peaks: Vec<f64> = out
        .peaks
        .iter()
        .zip(&pole_of_peak)
        .filter(|(_, j)| j.is_none())
        .map(|(p, _)| p.frequency_hz)
        .collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|f| format!("{f:.2} Hz"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let n_modes = poles.len();
    out.poles = poles;
    let use_poles = match source {
        ResonanceSource::Poles => {
            out.note = format!(
                "resonances from the poles (LSCF, orders 2…{FIT_POLE_MAX_ORDER}; asked for): {n_modes} modes, {} peaks",
                out.peaks.len()
            );
            true
        }
        _ if !unpaired_peaks.is_empty() => {
            out.note = format!(
                "resonances from the peaks of |Y|: the poles (LSCF) have no mode at the peak{} {}",
                if unpaired_peaks.len() == 1 { "" } else { "s" },
                list(&unpaired_peaks)
            );
            false
        }
        _ if out.missed_by_peaks_hz.is_empty() => {
            out.note =
                "resonances from the peaks of |Y|: the poles (LSCF) find no mode the peaks miss"
                    .into();
            false
        }
        // Far more modes than peaks: the peaks are groups of modes (a 3D FE
        // tyre's, several per circumferential order), which a model with one
        // mode per order fits as groups, by their peaks.
        _ if out.missed_by_peaks_hz.len() > out.peaks.len() => {
            out.note = format!(
                "resonances from the peaks of |Y|: the poles (LSCF) find {n_modes} modes where the peaks show {}, groups of modes rather than modes the peaks miss",
                out.peaks.len()
            );
            false
        }
        _ => {
            out.note = format!(
                "resonances from the poles (LSCF, orders 2…{FIT_POLE_MAX_ORDER}): {n_modes} modes where the peaks show {}; the peaks miss {}",
                out.peaks.len(),
                list(&out.missed_by_peaks_hz)
            );
            true
        }
    };
    if use_poles {
        out.used = ResonanceSource::Poles;
        out.resonances = out.poles.clone();
    }
    Ok(out)
}

impl FitResonances {
    /// The `resonances` step of the fit: the peaks (as without poles), or the
    /// poles with the peaks beside them.
    pub fn step(&self, band_hz: (f64, f64), prominence_db: f64) -> crate::identify::Step {
        use crate::identify::steps::ResonancesStep;
        crate::identify::Step::Resonances(match self.used {
            ResonanceSource::Poles => ResonancesStep::Poles {
                band_hz,
                max_order: FIT_POLE_MAX_ORDER,
                asked: self.asked.name().into(),
                poles: self.poles.clone(),
                prominence_db,
                peaks: self.peaks.clone(),
                missed_by_peaks_hz: self.missed_by_peaks_hz.clone(),
            },
            _ => ResonancesStep::Peaks {
                band_hz,
                prominence_db,
                peaks: self.peaks.clone(),
            },
        })
    }
}

/// `20 log10 |Y|` at `f_hz`, linear in |Y| between the lines around it.
fn level_at(f: &[f64], v: &[num_complex::Complex64], f_hz: f64) -> f64 {
    let k = f
        .partition_point(|&x| x < f_hz)
        .clamp(1, f.len().max(2) - 1);
    if f.len() < 2 {
        return 20.0 * v.first().map_or(0.0, |x| x.norm()).log10();
    }
    let t = ((f_hz - f[k - 1]) / (f[k] - f[k - 1])).clamp(0.0, 1.0);
    let m = v[k - 1].norm() * (1.0 - t) + v[k].norm() * t;
    20.0 * m.max(1e-300).log10()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::Quantity;
    use num_complex::Complex64;
    use std::f64::consts::PI;

    fn sdof(m: f64, k: f64, c: f64, f: &[f64]) -> Vec<Complex64> {
        f.iter()
            .map(|f| {
                let w = 2.0 * PI * f;
                Complex64::new(0.0, w) / Complex64::new(k - m * w * w, c * w)
            })
            .collect()
    }

    /// `y (1 + 0.01 ε)`, ε with uniform real and imaginary parts in [−1, 1]
    /// (xorshift64 from `seed`): 1 % complex noise, deterministic.
    fn with_noise(y: Vec<Complex64>, seed: u64) -> Vec<Complex64> {
        let mut state = seed;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state as f64 / u64::MAX as f64) * 2.0 - 1.0
        };
        y.into_iter()
            .map(|y| y * (1.0 + 0.01 * Complex64::new(rnd(), rnd())))
            .collect()
    }

    #[test]
    fn sdof_peak_and_loss_factor() {
        let (m, k, c) = (10.0, 1e6, 50.0);
        let f: Vec<f64> = (20..=2000).map(|i| i as f64).collect();
        let frf = Frf::new(f.clone(), sdof(m, k, c, &f), Quantity::Mobility).unwrap();
        let p = find_peaks(&frf, &PeakSettings::default()).unwrap();
        assert_eq!(p.len(), 1);
        let f0 = (k / m).sqrt() / (2.0 * PI);
        // Mobility peaks exactly at the undamped natural frequency.
        assert!(
            (p[0].frequency_hz - f0).abs() < 1e-3,
            "{} vs {f0}",
            p[0].frequency_hz
        );
        let eta = c / (m * 2.0 * PI * f0); // Δω/ω0 = c/(m ω0)
        let got = p[0].loss_factor.unwrap();
        assert!((got - eta).abs() < 0.02 * eta, "{got} vs {eta}");
        // 0.8 Hz half-power band on 1 Hz lines: said to be below the resolution
        let b = p[0].bandwidth_lines.unwrap();
        assert!((b - 0.8).abs() < 0.05, "{b}");
    }

    #[test]
    fn coarse_grid_parabola_vertex() {
        let (m, k, c) = (1.0, 4e5, 40.0);
        let f: Vec<f64> = (0..200).map(|i| 10.0 + 2.7 * i as f64).collect();
        let frf = Frf::new(f.clone(), sdof(m, k, c, &f), Quantity::Mobility).unwrap();
        let p = find_peaks(&frf, &PeakSettings::default()).unwrap();
        let f0 = (k / m).sqrt() / (2.0 * PI);
        assert_eq!(p.len(), 1);
        assert!(
            (p[0].frequency_hz - f0).abs() < 0.02,
            "{} vs {f0}",
            p[0].frequency_hz
        );
    }

    #[test]
    fn noise_creates_no_peaks() {
        let (m, k, c) = (10.0, 1e6, 50.0);
        let f: Vec<f64> = (20..=2000).map(|i| i as f64).collect();
        let v = with_noise(sdof(m, k, c, &f), 0x9E3779B97F4A7C15);
        let frf = Frf::new(f, v, Quantity::Mobility).unwrap();
        assert_eq!(find_peaks(&frf, &PeakSettings::default()).unwrap().len(), 1);
    }

    #[test]
    fn noisy_fine_resolution_keeps_frequency_and_loss_factor() {
        // 1 % complex noise on a fine grid (0.02 Hz, 40 lines in the 0.8 Hz half-power band):
        // single noisy lines must not pull the half-power points in (which would
        // understate η) nor shift the peak off the natural frequency.
        let (m, k, c): (f64, f64, f64) = (10.0, 1e6, 50.0);
        let f0 = (k / m).sqrt() / (2.0 * PI);
        let eta = c / (m * 2.0 * PI * f0);
        let f: Vec<f64> = (0..=2500).map(|i| 30.0 + 0.02 * i as f64).collect();
        for seed in [
            0x9E3779B97F4A7C15_u64,
            0x2545F4914F6CDD1D,
            0xD1B54A32D192ED03,
        ] {
            let v = with_noise(sdof(m, k, c, &f), seed);
            let frf = Frf::new(f.clone(), v, Quantity::Mobility).unwrap();
            let p = find_peaks(&frf, &PeakSettings::default()).unwrap();
            assert_eq!(p.len(), 1, "{p:?}");
            assert!(
                (p[0].frequency_hz - f0).abs() < 1e-3 * f0,
                "{} vs {f0}",
                p[0].frequency_hz
            );
            let got = p[0].loss_factor.unwrap();
            assert!((got - eta).abs() < 0.1 * eta, "η {got} vs {eta}");
            let b = p[0].bandwidth_lines.unwrap();
            assert!((b - 40.0).abs() < 4.0, "{b}");
        }
    }

    #[test]
    fn a_zero_line_is_neither_a_peak_nor_an_antiresonance() {
        // A dropout (|Y| = 0) between two resonances: the same peaks as without it.
        let f: Vec<f64> = (20..=400).map(|i| i as f64).collect();
        let mut v: Vec<Complex64> = sdof(10.0, 1e6, 50.0, &f)
            .into_iter()
            .zip(sdof(2.0, 1e6, 20.0, &f))
            .map(|(a, b)| a + b)
            .collect();
        let frf = Frf::new(f.clone(), v.clone(), Quantity::Mobility).unwrap();
        let clean = find_peaks(&frf, &PeakSettings::default()).unwrap();
        assert_eq!(clean.len(), 2, "{clean:?}");
        v[85] = Complex64::new(0.0, 0.0); // 105 Hz, on the rise to the peak at 112.5 Hz
        let frf = Frf::new(f, v, Quantity::Mobility).unwrap();
        let p = find_peaks(&frf, &PeakSettings::default()).unwrap();
        assert_eq!(p.len(), clean.len(), "{p:?}");
        for (a, b) in p.iter().zip(&clean) {
            assert!((a.frequency_hz - b.frequency_hz).abs() < 1e-9);
        }
        let a = find_antiresonances(&frf, &PeakSettings::default()).unwrap();
        assert!(
            a.iter().all(|r| (r.frequency_hz - 105.0).abs() > 1.0),
            "{a:?}"
        );
    }

    #[test]
    fn close_modes_do_not_share_a_half_power_band() {
        // η = 0.04 at 100 and 104 Hz: the dip between them is shallower than
        // 3 dB; the first mode's loss factor must not span both (it was 0.085).
        let f: Vec<f64> = (0..=4000).map(|i| 80.0 + 0.01 * i as f64).collect();
        let mode = |f0: f64| {
            let w0 = 2.0 * PI * f0;
            sdof(1.0, w0 * w0, 0.04 * w0, &f)
        };
        let v: Vec<Complex64> = mode(100.0)
            .into_iter()
            .zip(mode(104.0))
            .map(|(a, b)| a + b)
            .collect();
        let frf = Frf::new(f, v, Quantity::Mobility).unwrap();
        let p = find_peaks(
            &frf,
            &PeakSettings {
                band_hz: None,
                prominence_db: 0.1,
            },
        )
        .unwrap();
        assert!(!p.is_empty(), "{p:?}");
        for r in &p {
            if let Some(eta) = r.loss_factor {
                assert!(eta < 0.06, "{r:?}");
            }
        }
    }

    #[test]
    fn antiresonance_of_mass_spring_mass() {
        // Receptance-type antiresonance: Y = iω (k − ω² m1) / (ω² [ω² m1 m2 − k (m1 + m2)]).
        let (m1, m2, k) = (8.0, 7.0, 3e5);
        let f: Vec<f64> = (1..=4000).map(|i| i as f64 * 0.1).collect();
        let v: Vec<Complex64> = f
            .iter()
            .map(|f| {
                let w = 2.0 * PI * f * Complex64::new(1.0, 0.0);
                let kc = Complex64::new(k, 0.05 * k);
                Complex64::new(0.0, 1.0) * w * (kc - w * w * m1)
                    / (w * w * (w * w * m1 * m2 - kc * (m1 + m2)))
            })
            .collect();
        let frf = Frf::new(f, v, Quantity::Mobility).unwrap();
        let a = find_antiresonances(&frf, &PeakSettings::default()).unwrap();
        let fa = (k / m1).sqrt() / (2.0 * PI);
        assert_eq!(a.len(), 1, "{a:?}");
        assert!(
            (a[0].frequency_hz - fa).abs() < 0.05,
            "{} vs {fa}",
            a[0].frequency_hz
        );
        assert!((a[0].loss_factor.unwrap() - 0.05).abs() < 0.005, "{a:?}");
        let p = find_peaks(&frf, &PeakSettings::default()).unwrap();
        let fr = (k * (m1 + m2) / (m1 * m2)).sqrt() / (2.0 * PI);
        assert_eq!(p.len(), 1);
        assert!(
            (p[0].frequency_hz - fr).abs() < 2e-3 * fr,
            "{} vs {fr}",
            p[0].frequency_hz
        );
    }

    #[test]
    fn too_few_lines_is_an_error() {
        let frf = Frf::new(
            vec![1.0, 2.0],
            vec![Complex64::new(1.0, 0.0); 2],
            Quantity::Mobility,
        )
        .unwrap();
        assert!(find_peaks(&frf, &PeakSettings::default()).is_err());
    }
}
