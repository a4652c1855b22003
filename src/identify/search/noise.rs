//! The data's own noise floor, in dB: the scatter of each line's level about
//! the cubic through its four neighbours.
//!
//! For equally spaced lines with levels `L_i`, the cubic through
//! `L_{i−2}, L_{i−1}, L_{i+1}, L_{i+2}` predicts
//! `(−L_{i−2} + 4 L_{i−1} + 4 L_{i+1} − L_{i+2}) / 6` at `i`, so the
//! leave-one-out residual is the fourth difference
//! `d_i = (L_{i−2} − 4 L_{i−1} + 6 L_i − 4 L_{i+1} + L_{i+2}) / 6`. For
//! independent level noise of standard deviation σ, `var d_i = (70/36) σ²`;
//! the estimate is robust to the few lines where the curve itself bends
//! sharply (resonances, anti-resonances): `σ = 1.4826 · median |d_i| / √(70/36)`
//! (the median absolute value of a normal variable is 0.6745 σ). A smooth
//! noise-free curve gives nearly 0; relative complex noise of standard deviation
//! ε on `Y` gives `σ ≈ 20/ln 10 · ε/√2` dB.
//!
//! A fit whose rms residual is far above this floor did not reach the data's
//! noise: a wrong minimum, or a model that does not describe the data
//! ([`is_suspect`]).

/// A fit is suspect when its rms residual exceeds this multiple of the noise floor …
pub const SUSPECT_RATIO: f64 = 3.0;
/// … and the floor by at least this much, dB (a noise-free floor is nearly 0).
pub const SUSPECT_MARGIN_DB: f64 = 0.05;

/// Noise floor (dB) of the levels `level_db` of equally spaced lines; `None`
/// with fewer than 5 finite levels in a row. Non-finite levels (dropouts)
/// break the run: only windows of five finite levels count.
pub fn noise_floor_db(level_db: &[f64]) -> Option<f64> {
    let mut d: Vec<f64> = level_db
        .windows(5)
        .filter(|w| w.iter().all(|v| v.is_finite()))
        .map(|w| ((w[0] - 4.0 * w[1] + 6.0 * w[2] - 4.0 * w[3] + w[4]) / 6.0).abs())
        .collect();
    if d.is_empty() {
        return None;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    Some(1.4826 * *m / (70.0f64 / 36.0).sqrt())
}

/// True when a fit's rms residual `rms_db` is far above the noise floor
/// `floor_db`: `rms > SUSPECT_RATIO · floor` and `rms − floor > SUSPECT_MARGIN_DB`.
pub fn is_suspect(rms_db: f64, floor_db: f64) -> bool {
    rms_db > SUSPECT_RATIO * floor_db && rms_db - floor_db > SUSPECT_MARGIN_DB
}

/// The note for a suspect fit (`suspect minimum: rms X dB against a noise floor of Y dB`).
pub fn suspect_note(rms_db: f64, floor_db: f64) -> String {
    format!(
        "suspect minimum: rms {rms_db:.3} dB against a noise floor of {floor_db:.3} dB \
         (a wrong minimum, or a model that does not describe these data)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normal(state: &mut u64) -> f64 {
        let mut u = || {
            *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = *state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (a, b) = (u().max(1e-300), u());
        (-2.0 * a.ln()).sqrt() * (2.0 * std::f64::consts::PI * b).cos()
    }

    /// A cubic is annihilated exactly; white noise of σ = 0.2 dB on a smooth
    /// curve with a sharp resonance is measured to a few per cent.
    #[test]
    fn recovers_white_noise_level() {
        let cubic: Vec<f64> = (0..50)
            .map(|i| 0.01 * (i as f64).powi(3) - i as f64)
            .collect();
        assert!(noise_floor_db(&cubic).unwrap() < 1e-9);
        let mut s = 7u64;
        let f: Vec<f64> = (0..4000).map(|i| 20.0 + i as f64).collect();
        let clean: Vec<f64> = f
            .iter()
            .map(|f| {
                let r: f64 = f / 300.0;
                -20.0 * ((1.0 - r * r).powi(2) + (0.05 * r).powi(2)).sqrt().log10()
            })
            .collect();
        let noisy: Vec<f64> = clean.iter().map(|l| l + 0.2 * normal(&mut s)).collect();
        let floor = noise_floor_db(&noisy).unwrap();
        assert!((floor / 0.2 - 1.0).abs() < 0.05, "{floor}");
        assert!(noise_floor_db(&clean).unwrap() < 1e-3);
        // dropouts break the windows, too few lines give none
        assert!(noise_floor_db(&[1.0, 2.0, f64::NAN, 3.0, 4.0, 5.0]).is_none());
        assert!(noise_floor_db(&[1.0; 4]).is_none());
    }

    #[test]
    fn suspect_needs_ratio_and_margin() {
        assert!(is_suspect(0.5, 0.01));
        assert!(!is_suspect(0.13, 0.12)); // at the noise
        assert!(!is_suspect(0.02, 0.001)); // noise-free, tiny residual
        assert!(suspect_note(0.512, 0.003)
            .starts_with("suspect minimum: rms 0.512 dB against a noise floor of 0.003 dB"));
    }
}
