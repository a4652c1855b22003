//! Residual measures of a model against a measured mobility: RMS and max
//! |ΔL| in dB, per one-third-octave band, and the frequency response
//! assurance criterion `FRAC = |Σ Y_m* Y_a|² / (Σ|Y_m|² Σ|Y_a|²)`.
//!
//! With `L = 20 log10 |Y|` (dB re 1 m/(N s)) and `ΔL_i = L_model,i − L_measured,i`
//! over the `N` lines `i` with `lo ≤ f_i ≤ hi`:
//!
//! - `rms_db = √(Σ ΔL_i² / N)`, `max_abs_db = max |ΔL_i|`, `mean_db = Σ ΔL_i / N`;
//! - `FRAC = |Σ conj(Y_m,i) Y_a,i|² / (Σ |Y_m,i|² · Σ |Y_a,i|²)` ∈ [0, 1]
//!   (1 when the model is the measurement times a real or complex constant).
//!
//! One-third-octave bands use the base-10 system (IEC 61260-1): exact centres
//! `f_k = 10^(k/10)` Hz, edges `f_k · 10^(±1/20)`. A line belongs to the band
//! `k = round(10 log10 f)`, i.e. bands are half-open `[lo, hi)`; a line exactly
//! on an edge goes to the upper band. The table lists only bands that hold at
//! least one line of the fit band; their `lo_hz`/`hi_hz` are the nominal band
//! edges (not clipped to the fit band).
//!
//! Lines whose measured or model value is exactly zero have no level; they
//! are left out of the dB measures (and counted nowhere) but kept in FRAC.
//! A measure with no line to average is NaN in memory and `null` in JSON.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

/// Residuals in one band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandResidual {
    /// Band centre (Hz; nominal one-third-octave centre for the table rows).
    pub centre_hz: f64,
    /// Lower band edge, Hz.
    pub lo_hz: f64,
    /// Upper band edge, Hz.
    pub hi_hz: f64,
    /// Number of frequency lines in the band.
    pub points: usize,
    /// RMS of `L_model − L_measured`, dB.
    #[serde(with = "nan_as_null")]
    pub rms_db: f64,
    /// Max |L_model − L_measured|, dB.
    #[serde(with = "nan_as_null")]
    pub max_abs_db: f64,
    /// Mean `L_model − L_measured` (bias), dB.
    #[serde(with = "nan_as_null")]
    pub mean_db: f64,
    /// FRAC over the band, in [0, 1].
    #[serde(with = "nan_as_null")]
    pub frac: f64,
}

/// Residuals over the fit band and per one-third-octave band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residuals {
    /// Fit band `[lo, hi]` in Hz.
    pub band_hz: (f64, f64),
    /// RMS level difference over the band, dB.
    #[serde(with = "nan_as_null")]
    pub rms_db: f64,
    /// Max absolute level difference over the band, dB.
    #[serde(with = "nan_as_null")]
    pub max_abs_db: f64,
    /// FRAC over the band.
    #[serde(with = "nan_as_null")]
    pub frac: f64,
    /// Points used.
    pub points: usize,
    /// One-third-octave table (bands that hold at least one line).
    pub third_octave: Vec<BandResidual>,
}

/// Serialise a non-finite `f64` as JSON `null` and read `null` back as NaN,
/// so that a residual without data survives a JSON round trip.
pub mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    /// `null` for NaN/∞, the number otherwise.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    /// `null` → NaN.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Index `k` of the base-10 one-third-octave band holding `f_hz` (> 0):
/// `k = round(10 log10 f)`, centre `10^(k/10)`.
pub fn third_octave_index(f_hz: f64) -> i32 {
    (10.0 * f_hz.log10()).round() as i32
}

/// Exact centre `10^(k/10)` and edges `10^((k ∓ ½)/10)` of band `k`, Hz.
pub fn third_octave_band(k: i32) -> (f64, f64, f64) {
    let c = 10f64.powf(k as f64 / 10.0);
    let e = 10f64.powf(1.0 / 20.0);
    (c / e, c, c * e)
}

/// The nominal (preferred-number) label of band `k` as printed in tables:
/// 10, 12.5, 16, 20, 25, 31.5, 40, 50, 63, 80 times a power of ten.
pub fn third_octave_nominal(k: i32) -> f64 {
    const MANTISSA: [f64; 10] = [10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0];
    let e = k.div_euclid(10) - 1;
    let m = MANTISSA[k.rem_euclid(10) as usize];
    if e >= 0 {
        m * 10f64.powi(e)
    } else {
        m / 10f64.powi(-e)
    }
}

/// Accumulates the sums one band needs.
#[derive(Default, Clone, Copy)]
struct Acc {
    n_db: usize,
    sum: f64,
    sum_sq: f64,
    max_abs: f64,
    cross: Complex64,
    norm_m: f64,
    norm_a: f64,
    lines: usize,
}

impl Acc {
    fn add(&mut self, m: Complex64, a: Complex64) {
        self.lines += 1;
        self.cross += m.conj() * a;
        self.norm_m += m.norm_sqr();
        self.norm_a += a.norm_sqr();
        let dl = 20.0 * a.norm().log10() - 20.0 * m.norm().log10();
        if dl.is_finite() {
            self.n_db += 1;
            self.sum += dl;
            self.sum_sq += dl * dl;
            self.max_abs = self.max_abs.max(dl.abs());
        }
    }

    fn rms(&self) -> f64 {
        if self.n_db == 0 {
            f64::NAN
        } else {
            (self.sum_sq / self.n_db as f64).sqrt()
        }
    }

    fn mean(&self) -> f64 {
        if self.n_db == 0 {
            f64::NAN
        } else {
            self.sum / self.n_db as f64
        }
    }

    fn max_abs(&self) -> f64 {
        if self.n_db == 0 {
            f64::NAN
        } else {
            self.max_abs
        }
    }

    fn frac(&self) -> f64 {
        let den = self.norm_m * self.norm_a;
        if self.lines == 0 || den <= 0.0 || !den.is_finite() {
            f64::NAN
        } else {
            (self.cross.norm_sqr() / den).clamp(0.0, 1.0)
        }
    }
}

/// Residuals of `model` (mobility at `frequency_hz`) against `measured` mobility, over `band_hz`.
///
/// The three slices are read pairwise up to the shortest length; lines with a
/// non-finite frequency or value are ignored. `points` counts the lines with
/// a level on both sides (the lines behind `rms_db`).
pub fn compute(
    frequency_hz: &[f64],
    measured: &[Complex64],
    model: &[Complex64],
    band_hz: (f64, f64),
) -> Residuals {
    let (lo, hi) = band_hz;
    let mut total = Acc::default();
    let mut bands: Vec<(i32, Acc)> = Vec::new();
    for ((&f, &m), &a) in frequency_hz.iter().zip(measured).zip(model) {
        let finite = f.is_finite() && m.re.is_finite() && m.im.is_finite() && a.re.is_finite();
        if !finite || !a.im.is_finite() || f < lo || f > hi {
            continue;
        }
        total.add(m, a);
        if f > 0.0 {
            let k = third_octave_index(f);
            match bands.iter_mut().find(|(kk, _)| *kk == k) {
                Some((_, acc)) => acc.add(m, a),
                None => {
                    let mut acc = Acc::default();
                    acc.add(m, a);
                    bands.push((k, acc));
                }
            }
        }
    }
    bands.sort_by_key(|(k, _)| *k);
    let third_octave = bands
        .into_iter()
        .map(|(k, acc)| {
            let (lo_hz, centre_hz, hi_hz) = third_octave_band(k);
            BandResidual {
                centre_hz,
                lo_hz,
                hi_hz,
                points: acc.n_db,
                rms_db: acc.rms(),
                max_abs_db: acc.max_abs(),
                mean_db: acc.mean(),
                frac: acc.frac(),
            }
        })
        .collect();
    Residuals {
        band_hz,
        rms_db: total.rms(),
        max_abs_db: total.max_abs(),
        frac: total.frac(),
        points: total.n_db,
        third_octave,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(lo: f64, hi: f64, step: f64) -> Vec<f64> {
        let n = ((hi - lo) / step).round() as usize + 1;
        (0..n).map(|i| lo + i as f64 * step).collect()
    }

    fn curve(f: &[f64]) -> Vec<Complex64> {
        // A damped SDOF mobility: Y = iω / (K − ω² M + iωC).
        f.iter()
            .map(|&f| {
                let w = 2.0 * std::f64::consts::PI * f;
                let iw = Complex64::new(0.0, w);
                iw / Complex64::new(1e6 - w * w * 10.0, w * 50.0)
            })
            .collect()
    }

    #[test]
    fn identical_curves_give_zero_and_frac_one() {
        let f = grid(20.0, 2000.0, 1.0);
        let y = curve(&f);
        let r = compute(&f, &y, &y, (20.0, 2000.0));
        assert_eq!(r.points, f.len());
        assert_eq!(r.rms_db, 0.0);
        assert_eq!(r.max_abs_db, 0.0);
        assert!((r.frac - 1.0).abs() < 1e-12);
        let total: usize = r.third_octave.iter().map(|b| b.points).sum();
        assert_eq!(total, f.len());
        for b in &r.third_octave {
            assert_eq!(b.rms_db, 0.0);
            assert_eq!(b.mean_db, 0.0);
            assert!((b.frac - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn constant_factor_two_is_six_db_everywhere() {
        let f = grid(20.0, 2000.0, 0.5);
        let y = curve(&f);
        let y2: Vec<Complex64> = y.iter().map(|v| v * 2.0).collect();
        let r = compute(&f, &y, &y2, (50.0, 1000.0));
        let six = 20.0 * 2f64.log10();
        assert!((six - 6.0206).abs() < 1e-4);
        assert!((r.rms_db - six).abs() < 1e-12);
        assert!((r.max_abs_db - six).abs() < 1e-12);
        assert!((r.frac - 1.0).abs() < 1e-12, "FRAC is scale-invariant");
        for b in &r.third_octave {
            assert!((b.mean_db - six).abs() < 1e-12);
            assert!((b.rms_db - six).abs() < 1e-12);
            assert!((b.frac - 1.0).abs() < 1e-12);
        }
        // The band limits are respected: 50..=1000 Hz at 0.5 Hz steps.
        assert_eq!(r.points, 1901);
        // A complex constant (phase shift) also keeps FRAC = 1 but changes no level.
        let yi: Vec<Complex64> = y.iter().map(|v| v * Complex64::new(0.0, 1.0)).collect();
        let r = compute(&f, &y, &yi, (50.0, 1000.0));
        assert!(r.rms_db < 1e-12 && (r.frac - 1.0).abs() < 1e-12);
    }

    #[test]
    fn orthogonal_pieces_give_zero_frac() {
        // Measured lives on the first half, model on the second: Σ Y_m* Y_a = 0.
        let f = grid(100.0, 199.0, 1.0);
        let m: Vec<Complex64> = (0..100)
            .map(|i| Complex64::new(if i < 50 { 1.0 } else { 0.0 }, 0.0))
            .collect();
        let a: Vec<Complex64> = (0..100)
            .map(|i| Complex64::new(if i < 50 { 0.0 } else { 1.0 }, 0.0))
            .collect();
        let r = compute(&f, &m, &a, (0.0, 1e9));
        assert_eq!(r.frac, 0.0);
        // Levels are undefined on every line (one side is zero): no dB points.
        assert_eq!(r.points, 0);
        assert!(r.rms_db.is_nan());
        // Real vs imaginary of equal magnitude with alternating sign: also orthogonal.
        let m: Vec<Complex64> = (0..100).map(|_| Complex64::new(1.0, 0.0)).collect();
        let a: Vec<Complex64> = (0..100)
            .map(|i| Complex64::new(0.0, if i % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        let r = compute(&f, &m, &a, (0.0, 1e9));
        assert!(r.frac.abs() < 1e-30);
        assert_eq!(r.rms_db, 0.0, "same magnitudes, same levels");
        // Half-overlap: m = (1,1,0,0)-like, a = (1,0,..): FRAC = |1|²/(2·1) pattern.
        let f4 = [1.0, 2.0, 3.0, 4.0];
        let m4 = [1.0, 1.0, 0.0, 0.0].map(|x| Complex64::new(x, 0.0));
        let a4 = [1.0, 0.0, 0.0, 0.0].map(|x| Complex64::new(x, 0.0));
        let r = compute(&f4, &m4, &a4, (0.0, 10.0));
        assert!((r.frac - 0.5).abs() < 1e-15);
    }

    #[test]
    fn band_edges_and_centres() {
        // Centres are 10^(k/10): band 20 is 100 Hz, edges 89.125 and 112.20 Hz.
        let (lo, c, hi) = third_octave_band(20);
        assert!((c - 100.0).abs() < 1e-12);
        assert!((lo - 89.125_093_813_374_56).abs() < 1e-9);
        assert!((hi - 112.201_845_430_196_3).abs() < 1e-9);
        // Adjacent bands share edges; three bands make one octave (×10^0.3 ≈ 1.995).
        assert!((third_octave_band(21).0 - hi).abs() < 1e-12);
        assert!((third_octave_band(23).1 / c - 10f64.powf(0.3)).abs() < 1e-12);
        assert_eq!(third_octave_index(112.2), 20);
        assert_eq!(third_octave_index(112.21), 21);
        assert_eq!(third_octave_index(89.13), 20);
        assert_eq!(third_octave_index(89.12), 19);
        assert_eq!(third_octave_nominal(20), 100.0);
        assert_eq!(third_octave_nominal(25), 315.0);
        assert_eq!(third_octave_nominal(15), 31.5);
        assert_eq!(third_octave_nominal(-1), 0.8);
        // Lines on both sides of an edge go to different rows, rows list only
        // bands with lines, each with the right count.
        let f = [95.0, 105.0, 112.2, 112.21, 130.0, 400.0];
        let y = vec![Complex64::new(1.0, 0.0); f.len()];
        let r = compute(&f, &y, &y, (0.0, 300.0));
        let rows: Vec<(f64, usize)> = r
            .third_octave
            .iter()
            .map(|b| {
                (
                    third_octave_nominal(third_octave_index(b.centre_hz)),
                    b.points,
                )
            })
            .collect();
        assert_eq!(rows, vec![(100.0, 3), (125.0, 2)]);
        assert_eq!(r.points, 5);
        for b in &r.third_octave {
            assert!(b.lo_hz < b.centre_hz && b.centre_hz < b.hi_hz);
        }
    }

    #[test]
    fn bias_sign_and_max() {
        // Model 1 dB above on one line and 3 dB below on another.
        let f = [100.0, 101.0];
        let m = [Complex64::new(1.0, 0.0); 2];
        let up = 10f64.powf(1.0 / 20.0);
        let down = 10f64.powf(-3.0 / 20.0);
        let a = [Complex64::new(up, 0.0), Complex64::new(down, 0.0)];
        let r = compute(&f, &m, &a, (0.0, 1e3));
        assert!((r.max_abs_db - 3.0).abs() < 1e-12);
        assert!((r.rms_db - (5.0f64).sqrt()).abs() < 1e-12);
        assert!((r.third_octave[0].mean_db + 1.0).abs() < 1e-12);
    }

    #[test]
    fn json_round_trip_keeps_missing_values() {
        let r = compute(
            &[1.0],
            &[Complex64::new(0.0, 0.0)],
            &[Complex64::new(1.0, 0.0)],
            (0.0, 2.0),
        );
        let text = serde_json::to_string(&r).unwrap();
        assert!(text.contains("\"rms_db\":null"));
        let back: Residuals = serde_json::from_str(&text).unwrap();
        assert!(back.rms_db.is_nan());
        assert_eq!(back.points, 0);
    }
}
