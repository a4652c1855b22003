//! Seeded randomised round-trip cases for the identification tests (issue 10's
//! acceptance ranges): plates and rings drawn log-uniformly, their mobility
//! computed by the model, optional complex noise.
#![allow(dead_code)]

use std::f64::consts::PI;

use num_complex::Complex64;
use tyrefit::frf::{Frf, Quantity};
use tyrefit::model::plate::PlateModel;
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};

/// SplitMix64: a small seeded generator (reproducible on every platform).
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Log-uniform in [lo, hi].
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + self.uniform() * (hi / lo).ln()).exp()
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

pub fn params(kv: &[(&str, f64)]) -> Parameters {
    kv.iter().map(|(k, v)| (k.to_string(), *v)).collect()
}

/// A random plate inside issue 10's ranges (Bxy = √(Bx By), not stored).
pub fn random_plate(rng: &mut SplitMix) -> Parameters {
    let bx = rng.log_uniform(4.0, 12.0);
    let ratio = rng.log_uniform(1.5, 2.5);
    params(&[
        ("lx_m", 2.0 * PI * rng.log_uniform(0.27, 0.33)),
        ("ly_m", rng.log_uniform(0.15, 0.22)),
        ("mass_per_area_kg_m2", rng.log_uniform(8.0, 12.0)),
        ("bx_n_m", bx),
        ("by_n_m", bx / ratio),
        ("t0x_n_m", rng.log_uniform(3e4, 9e4)),
        ("t0y_n_m", rng.log_uniform(5e4, 1e5)),
        ("s_n_m3", rng.log_uniform(1e4, 3e5)),
        ("eta_b", rng.log_uniform(0.1, 0.3)),
        ("eta_t", rng.log_uniform(0.03, 0.1)),
        ("eta_s", 0.02),
    ])
}

/// The plate keys the fits take from the tyre file.
pub const PLATE_GIVEN: [&str; 5] = ["lx_m", "ly_m", "mass_per_area_kg_m2", "s_n_m3", "eta_s"];
/// The plate keys the fits identify (`--free`).
pub const PLATE_FREE: [&str; 6] = ["t0x_n_m", "t0y_n_m", "bx_n_m", "by_n_m", "eta_b", "eta_t"];

/// 20–3000 Hz in 1 Hz lines (2 981 lines).
pub fn plate_grid() -> Vec<f64> {
    (20..=3000).map(|i| i as f64).collect()
}

/// Ring ranges of issue 10 (5–600 Hz).
pub fn random_ring(rng: &mut SplitMix) -> Parameters {
    params(&[
        ("radius_m", rng.log_uniform(0.27, 0.34)),
        ("width_m", rng.log_uniform(0.14, 0.24)),
        ("mass_per_length_kg_m", rng.log_uniform(1.5, 3.5)),
        ("ea_n", rng.log_uniform(1e5, 2e6)),
        ("ei_n_m2", rng.log_uniform(0.8, 4.0)),
        ("pressure_pa", rng.log_uniform(1.2e5, 3e5)),
        ("kr_n_m2", rng.log_uniform(5e5, 2.5e6)),
        ("ktheta_n_m2", rng.log_uniform(2e5, 1.3e6)),
        ("eta_r", rng.log_uniform(0.02, 0.1)),
        ("eta_theta", rng.log_uniform(0.02, 0.1)),
        ("eta_belt", rng.log_uniform(0.02, 0.1)),
    ])
}

/// 5–600 Hz in 0.5 Hz lines.
pub fn ring_grid() -> Vec<f64> {
    (10..=1200).map(|i| 0.5 * i as f64).collect()
}

/// Mobility of `model` on `f` with complex noise of relative standard deviation `noise`
/// (`Y (1 + e)`, `e` complex normal with `E|e|² = noise²`).
pub fn mobility_with_noise(model: &dyn MobilityModel, f: &[f64], noise: f64, seed: u64) -> Frf {
    let mut y = model.mobility(f);
    if noise > 0.0 {
        let mut rng = SplitMix(seed);
        for v in &mut y {
            let e = Complex64::new(rng.normal(), rng.normal()) * (noise / 2f64.sqrt());
            *v *= Complex64::new(1.0, 0.0) + e;
        }
    }
    Frf::new(f.to_vec(), y, Quantity::Mobility).unwrap()
}

pub fn plate_model(p: &Parameters) -> PlateModel {
    PlateModel::from_parameters(p, &ModelOptions::default()).unwrap()
}

pub fn ring_model(p: &Parameters) -> RingModel {
    RingModel::from_parameters(p, &ModelOptions::default()).unwrap()
}

pub fn subset(p: &Parameters, keys: &[&str]) -> Parameters {
    keys.iter().map(|k| (k.to_string(), p[*k])).collect()
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}
