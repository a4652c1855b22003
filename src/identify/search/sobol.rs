//! A deterministic space-filling design: the Sobol sequence (Bratley & Fox's
//! construction with the direction numbers of Joe & Kuo's `new-joe-kuo-6.21201`
//! table, first 16 dimensions), digitally shifted by a seeded random vector.
//!
//! For dimension j the direction numbers `v_i = m_i / 2^i` follow from the
//! primitive polynomial `x^s + a_1 x^{s−1} + … + a_{s−1} x + 1` over GF(2) and the
//! initial odd `m_1 … m_s` (`m_i < 2^i`) by
//! `m_i = 2 a_1 m_{i−1} ⊕ 2² a_2 m_{i−2} ⊕ … ⊕ 2^{s−1} a_{s−1} m_{i−s+1} ⊕ 2^s m_{i−s} ⊕ m_{i−s}`;
//! point k is `x_k = ⊕_{bits b of gray(k)} v_b` (`gray(k) = k ⊕ (k >> 1)`), and
//! the digital shift XORs every coordinate with a fixed 32-bit word per dimension,
//! which keeps the (t, m, s)-net structure: among the first 2^m points every
//! one-dimensional interval `[i/2^m, (i+1)/2^m)` holds exactly one point, and
//! dimensions 1 and 2 form a (0, m, 2)-net (checked in the tests).

use crate::error::{Error, Result};

/// Bits per coordinate.
const BITS: u32 = 32;

/// `(s, a, [m_1 … m_s])` for dimensions 2 … 16 (dimension 1 is the van der
/// Corput sequence, all `m_i = 1`).
const JOE_KUO: [(u32, u32, &[u32]); 15] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
];

/// Most dimensions the table supports.
pub const MAX_DIMENSIONS: usize = 1 + JOE_KUO.len();

/// The 32 direction numbers (as 32-bit fractions) of dimension `d` (0-based).
fn direction_numbers(d: usize) -> [u32; BITS as usize] {
    let mut v = [0u32; BITS as usize];
    if d == 0 {
        for (i, vi) in v.iter_mut().enumerate() {
            *vi = 1u32 << (BITS - 1 - i as u32);
        }
        return v;
    }
    let (s, a, m0) = JOE_KUO[d - 1];
    let s = s as usize;
    let mut m = vec![0u64; BITS as usize];
    for i in 0..BITS as usize {
        m[i] = if i < s {
            m0[i] as u64
        } else {
            let mut x = m[i - s] ^ (m[i - s] << s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= m[i - k] << k;
                }
            }
            x
        };
    }
    for (i, vi) in v.iter_mut().enumerate() {
        *vi = (m[i] << (BITS as usize - 1 - i)) as u32;
    }
    v
}

/// SplitMix64, the seeded generator of the digital shift (and of the Latin
/// hypercube fallback, and of `simulate`'s noise): `z = (x += φ); z = (z ⊕ z≫30)·c1; z = (z ⊕ z≫27)·c2; z ⊕ z≫31`.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1): the top 53 bits of [`SplitMix64::next_u64`].
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal by Box–Muller, `√(−2 ln u₁) cos 2πu₂` (reproducible
    /// synthetic noise, e.g. `tyrefit simulate --noise`).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// The first `count` points of the `dimensions`-dimensional Sobol sequence in
/// `[0, 1)^d`, digitally shifted by words drawn from `seed` (seed 0: no shift,
/// the plain sequence starting at the origin).
pub fn sobol_points(dimensions: usize, count: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
    if dimensions == 0 || dimensions > MAX_DIMENSIONS {
        return Err(Error::fit(None, format!(
            "the space-filling design supports 1 to {MAX_DIMENSIONS} free parameters (got {dimensions})"
        )));
    }
    if count as u64 > u32::MAX as u64 {
        return Err(Error::fit(None, format!("{count} starts: too many")));
    }
    let dirs: Vec<[u32; BITS as usize]> = (0..dimensions).map(direction_numbers).collect();
    let mut rng = SplitMix64(seed);
    let shift: Vec<u32> = (0..dimensions)
        .map(|_| {
            if seed == 0 {
                0
            } else {
                (rng.next_u64() >> 32) as u32
            }
        })
        .collect();
    let scale = 1.0 / (1u64 << BITS) as f64;
    Ok((0..count as u32)
        .map(|k| {
            let g = k ^ (k >> 1);
            (0..dimensions)
                .map(|d| {
                    let mut x = shift[d];
                    for (b, v) in dirs[d].iter().enumerate() {
                        if (g >> b) & 1 == 1 {
                            x ^= v;
                        }
                    }
                    x as f64 * scale
                })
                .collect()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Multiply polynomials over GF(2) (bit i = coefficient of x^i) modulo `p` of degree `s`.
    fn mulmod(a: u64, b: u64, p: u64, s: u32) -> u64 {
        let mut r = 0u64;
        let mut a = a;
        let mut b = b;
        while b != 0 {
            if b & 1 == 1 {
                r ^= a;
            }
            b >>= 1;
            a <<= 1;
            if (a >> s) & 1 == 1 {
                a ^= p;
            }
        }
        r
    }

    /// Every polynomial of the table is primitive over GF(2): x has order 2^s − 1
    /// modulo it (so it is irreducible and its root generates the field).
    #[test]
    fn polynomials_are_primitive_and_initial_numbers_valid() {
        for (s, a, m) in JOE_KUO {
            assert_eq!(m.len(), s as usize);
            for (i, mi) in m.iter().enumerate() {
                assert!(mi % 2 == 1 && *mi < (1 << (i + 1)), "m_{} = {mi}", i + 1);
            }
            let p: u64 = (1 << s) | ((a as u64) << 1) | 1;
            let order = (1u64 << s) - 1;
            let mut x = 1u64;
            for k in 1..=order {
                x = mulmod(x, 2, p, s);
                if x == 1 {
                    assert_eq!(k, order, "x^{k} = 1 mod {p:b}: not primitive");
                }
            }
            assert_eq!(x, 1);
        }
    }

    /// Known first points of the plain sequence (dimensions 1–3).
    #[test]
    fn first_points() {
        let p = sobol_points(3, 8, 0).unwrap();
        let want = [
            [0.0, 0.0, 0.0],
            [0.5, 0.5, 0.5],
            [0.75, 0.25, 0.25],
            [0.25, 0.75, 0.75],
            [0.375, 0.375, 0.625],
            [0.875, 0.875, 0.125],
            [0.625, 0.125, 0.875],
            [0.125, 0.625, 0.375],
        ];
        for (a, b) in p.iter().zip(want) {
            for (x, y) in a.iter().zip(b) {
                assert!((x - y).abs() < 1e-12, "{p:?}");
            }
        }
    }

    /// Net properties survive the digital shift: one point per 1-D interval of
    /// width 2^−m in every dimension, one per elementary 2-D box in dims 1, 2.
    #[test]
    fn stratification_with_and_without_shift() {
        for seed in [0u64, 1, 12345] {
            let m = 6;
            let n = 1usize << m;
            let p = sobol_points(MAX_DIMENSIONS, n, seed).unwrap();
            for d in 0..MAX_DIMENSIONS {
                let mut seen = vec![false; n];
                for x in &p {
                    let i = (x[d] * n as f64) as usize;
                    assert!(!seen[i], "dimension {d}, seed {seed}: interval {i} twice");
                    seen[i] = true;
                }
            }
            for k in 0..=m {
                let (nx, ny) = (1usize << k, 1usize << (m - k));
                let mut seen = vec![false; n];
                for x in &p {
                    let i = (x[0] * nx as f64) as usize * ny + (x[1] * ny as f64) as usize;
                    assert!(!seen[i], "2-D box {i} ({nx}×{ny}) twice, seed {seed}");
                    seen[i] = true;
                }
            }
        }
        // The same seed gives the same points; another seed other points.
        assert_eq!(
            sobol_points(4, 10, 7).unwrap(),
            sobol_points(4, 10, 7).unwrap()
        );
        assert_ne!(
            sobol_points(4, 10, 7).unwrap(),
            sobol_points(4, 10, 8).unwrap()
        );
        assert!(sobol_points(MAX_DIMENSIONS + 1, 4, 0).is_err());
    }
}
