//! Stabilisation of the LSCF poles across model orders and the automatic
//! selection of the physical ones (`docs/poles.md §7`).
//!
//! **Stability.** A pole of order n with natural frequency `f = |s|/2π`,
//! damping ratio `ζ = −Re s/|s|` and modal vector `ψ` (its residues in the
//! FRFs) is compared with the pole of the previous order nearest in frequency
//! (`f′`, `ζ′`, `ψ′`). It is
//! - *frequency-stable* when `|f − f′| ≤ δ_f f′` (δ_f = 1 %),
//! - *damping-stable* when `|ζ − ζ′| ≤ δ_ζ ζ′` (δ_ζ = 5 %),
//! - *vector-stable* when `MAC(ψ, ψ′) = |ψᴴψ′|² / (ψᴴψ ψ′ᴴψ′) ≥ MAC_min`
//!   (0.95; always true for a single FRF, where ψ is a number),
//!
//! and *stable* when all three hold and `0 < ζ < ζ_max` (0.5).
//!
//! **Selection by clustering.** Physical poles persist from order to order,
//! computational ones wander. The stable poles are clustered as follows:
//! 1. *Chains.* Between consecutive orders, stable poles are linked one to one,
//!    closest pairs first, when their frequencies are within δ_f. Each chain is
//!    the track of one pole through the orders; two modes closer than δ_f
//!    remain two chains, since a pole is never linked twice.
//! 2. *Merging.* A chain that broke (the pole was unstable at one order)
//!    resumes as a new chain; two chains are merged when they have no order in
//!    common, their median frequencies are within δ_f, their median damping
//!    ratios within 4 δ_ζ and their modal vectors agree (MAC ≥ MAC_min) —
//!    closest pairs first, repeated until nothing merges. Two modes that are
//!    seen at the same order are never merged, however close they are.
//! 3. *Counting.* A cluster is a physical mode when it holds at least
//!    `min_count` poles (its stability count); the default is a quarter of the
//!    orders computed, at least 3.
//! 4. *Representative.* The mode is the member pole nearest to the cluster's
//!    median frequency and damping, in units of the tolerances
//!    `|f − f̃|/(δ_f f̃) + |ζ − ζ̃|/(δ_ζ ζ̃)`: an actual pole of one order, so its
//!    frequency, damping and residues belong together. The spread of the
//!    members (standard deviations of f and ζ) is reported with it.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::lscf::LscfSweep;

/// Tolerances of the stabilisation test and the selection.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StabilityCriteria {
    /// Relative frequency tolerance δ_f between consecutive orders (0.01).
    pub frequency_tolerance: f64,
    /// Relative damping-ratio tolerance δ_ζ between consecutive orders (0.05).
    pub damping_tolerance: f64,
    /// Smallest MAC between the modal vectors of consecutive orders (0.95).
    pub mac_threshold: f64,
    /// A physical pole has `0 < ζ < max_damping_ratio` (0.5).
    pub max_damping_ratio: f64,
    /// Smallest stability count of a selected mode (None: a quarter of the
    /// orders computed, at least 3).
    pub min_count: Option<usize>,
}

impl Default for StabilityCriteria {
    fn default() -> Self {
        StabilityCriteria {
            frequency_tolerance: 0.01,
            damping_tolerance: 0.05,
            mac_threshold: 0.95,
            max_damping_ratio: 0.5,
            min_count: None,
        }
    }
}

/// One pole of one order with its stability flags.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pole {
    /// Model order n.
    pub order: usize,
    /// Natural frequency `|s|/2π`, Hz.
    pub frequency_hz: f64,
    /// Damping ratio `ζ = −Re s/|s|`.
    pub damping_ratio: f64,
    /// The pole `s` (rad/s) as `[Re, Im]`.
    pub pole_rad_s: Complex64,
    /// Frequency within δ_f of the previous order's nearest pole.
    pub stable_frequency: bool,
    /// Damping within δ_ζ as well.
    pub stable_damping: bool,
    /// Modal vector MAC ≥ MAC_min against that pole.
    pub stable_vector: bool,
    /// `0 < ζ < ζ_max`.
    pub physical: bool,
    /// Residues per FRF (rational model's numerator), in the fitted quantity.
    #[serde(skip)]
    pub residues: Vec<Complex64>,
}

impl Pole {
    /// Stable in frequency, damping and modal vector, and physically damped.
    pub fn is_stable(&self) -> bool {
        self.stable_frequency && self.stable_damping && self.stable_vector && self.physical
    }

    /// Stabilisation-diagram class: `s` stable, `v` frequency + vector,
    /// `d` frequency + damping, `f` frequency only, `o` none (or not physical).
    pub fn class(&self) -> char {
        if !self.physical || !self.stable_frequency {
            'o'
        } else if self.is_stable() {
            's'
        } else if self.stable_vector {
            'v'
        } else if self.stable_damping {
            'd'
        } else {
            'f'
        }
    }
}

/// The poles of one order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrderPoles {
    /// Model order n.
    pub order: usize,
    /// Poles in the band, by frequency.
    pub poles: Vec<Pole>,
}

/// `MAC(a, b) = |aᴴb|² / (aᴴa · bᴴb)` (1 for empty or single-entry vectors with
/// non-zero entries; 0 when either is zero).
pub fn mac(a: &[Complex64], b: &[Complex64]) -> f64 {
    let ab: Complex64 = a.iter().zip(b).map(|(x, y)| x.conj() * y).sum();
    let aa: f64 = a.iter().map(|x| x.norm_sqr()).sum();
    let bb: f64 = b.iter().map(|x| x.norm_sqr()).sum();
    if aa > 0.0 && bb > 0.0 {
        (ab.norm_sqr() / (aa * bb)).min(1.0)
    } else {
        0.0
    }
}

/// Natural frequency (Hz) and damping ratio of a pole: `(|s|/2π, −Re s/|s|)`.
pub fn frequency_and_damping(s: Complex64) -> (f64, f64) {
    let w = s.norm();
    (w / (2.0 * std::f64::consts::PI), -s.re / w)
}

/// Attach the stability flags to every pole of the sweep.
pub fn classify(sweep: &LscfSweep, criteria: &StabilityCriteria) -> Vec<OrderPoles> {
    let mut out: Vec<OrderPoles> = Vec::with_capacity(sweep.orders.len());
    for ord in &sweep.orders {
        let prev = out.last();
        let poles = ord
            .poles
            .iter()
            .map(|p| {
                let (f, zeta) = frequency_and_damping(p.s);
                let physical = zeta > 0.0 && zeta < criteria.max_damping_ratio;
                let mut pole = Pole {
                    order: ord.order,
                    frequency_hz: f,
                    damping_ratio: zeta,
                    pole_rad_s: p.s,
                    stable_frequency: false,
                    stable_damping: false,
                    stable_vector: false,
                    physical,
                    residues: p.residues.clone(),
                };
                if let Some(q) = prev.and_then(|pr| nearest(&pr.poles, f)) {
                    pole.stable_frequency =
                        (f - q.frequency_hz).abs() <= criteria.frequency_tolerance * q.frequency_hz;
                    pole.stable_damping = q.damping_ratio > 0.0
                        && (zeta - q.damping_ratio).abs()
                            <= criteria.damping_tolerance * q.damping_ratio;
                    pole.stable_vector = mac(&pole.residues, &q.residues) >= criteria.mac_threshold;
                }
                pole
            })
            .collect();
        out.push(OrderPoles {
            order: ord.order,
            poles,
        });
    }
    out
}

/// The pole nearest in frequency to `f` (poles sorted by frequency).
fn nearest(poles: &[Pole], f: f64) -> Option<&Pole> {
    let i = poles.partition_point(|p| p.frequency_hz < f);
    let lo = i.checked_sub(1).map(|j| &poles[j]);
    let hi = poles.get(i);
    match (lo, hi) {
        (Some(a), Some(b)) => Some(if f - a.frequency_hz <= b.frequency_hz - f {
            a
        } else {
            b
        }),
        (a, b) => a.or(b),
    }
}

/// A selected physical mode: a cluster of stable poles across orders.
#[derive(Debug, Clone, PartialEq)]
pub struct Cluster {
    /// `(order index, pole index)` of every member in [`OrderPoles`] order.
    pub members: Vec<(usize, usize)>,
    /// The representative member.
    pub representative: (usize, usize),
    /// Standard deviation of the members' natural frequencies, Hz.
    pub frequency_spread_hz: f64,
    /// Standard deviation of the members' damping ratios.
    pub damping_spread: f64,
}

struct Chain {
    members: Vec<(usize, usize)>,
    f: f64,
    zeta: f64,
    vector: Vec<Complex64>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn summarise(orders: &[OrderPoles], members: Vec<(usize, usize)>) -> Chain {
    let pole = |&(u, i): &(usize, usize)| &orders[u].poles[i];
    let f = median(members.iter().map(|m| pole(m).frequency_hz).collect());
    let zeta = median(members.iter().map(|m| pole(m).damping_ratio).collect());
    // modal vector of the highest-order member
    let vector = members
        .iter()
        .max_by_key(|m| m.0)
        .map(|m| pole(m).residues.clone())
        .unwrap_or_default();
    Chain {
        members,
        f,
        zeta,
        vector,
    }
}

/// Default smallest stability count for a sweep of `n_orders` orders.
pub fn default_min_count(n_orders: usize) -> usize {
    n_orders.div_ceil(4).max(3)
}

/// Cluster the stable poles into physical modes (see the module notes),
/// sorted by frequency.
pub fn select(orders: &[OrderPoles], criteria: &StabilityCriteria) -> Vec<Cluster> {
    let tol_f = criteria.frequency_tolerance;
    let min_count = criteria
        .min_count
        .unwrap_or_else(|| default_min_count(orders.len()));
    // 1. chains
    let mut chain_of: Vec<Vec<Option<usize>>> =
        orders.iter().map(|o| vec![None; o.poles.len()]).collect();
    let mut chains: Vec<Vec<(usize, usize)>> = Vec::new();
    for u in 0..orders.len() {
        let here: Vec<usize> = (0..orders[u].poles.len())
            .filter(|&i| orders[u].poles[i].is_stable())
            .collect();
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        if u > 0 {
            for &i in &here {
                let f = orders[u].poles[i].frequency_hz;
                for (j, q) in orders[u - 1].poles.iter().enumerate() {
                    if chain_of[u - 1][j].is_some() {
                        let d = (f - q.frequency_hz).abs() / q.frequency_hz;
                        if d <= tol_f {
                            pairs.push((d, i, j));
                        }
                    }
                }
            }
        }
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut taken_prev = vec![false; if u > 0 { orders[u - 1].poles.len() } else { 0 }];
        for (_, i, j) in pairs {
            if chain_of[u][i].is_some() || taken_prev[j] {
                continue;
            }
            let c = chain_of[u - 1][j].expect("linked poles have chains");
            taken_prev[j] = true;
            chain_of[u][i] = Some(c);
            chains[c].push((u, i));
        }
        for &i in &here {
            if chain_of[u][i].is_none() {
                chain_of[u][i] = Some(chains.len());
                chains.push(vec![(u, i)]);
            }
        }
    }
    // 2. merge broken chains
    let mut groups: Vec<Chain> = chains.into_iter().map(|m| summarise(orders, m)).collect();
    loop {
        groups.sort_by(|x, y| x.f.total_cmp(&y.f));
        let mut best: Option<(f64, usize, usize)> = None;
        for a in 0..groups.len() {
            for b in a + 1..groups.len() {
                let (ga, gb) = (&groups[a], &groups[b]);
                let d = (gb.f - ga.f) / ga.f;
                if d > tol_f {
                    break;
                }
                if (ga.zeta - gb.zeta).abs()
                    > 4.0 * criteria.damping_tolerance * ga.zeta.min(gb.zeta)
                    || mac(&ga.vector, &gb.vector) < criteria.mac_threshold
                    || ga
                        .members
                        .iter()
                        .any(|x| gb.members.iter().any(|y| y.0 == x.0))
                {
                    continue;
                }
                if best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, a, b));
                }
            }
        }
        let Some((_, a, b)) = best else { break };
        let gb = groups.swap_remove(b);
        let mut members = std::mem::take(&mut groups[a].members);
        members.extend(gb.members);
        members.sort();
        groups[a] = summarise(orders, members);
    }
    // 3–4. count and representative
    let mut out: Vec<Cluster> = groups
        .into_iter()
        .filter(|g| g.members.len() >= min_count)
        .map(|g| {
            let pole = |&(u, i): &(usize, usize)| &orders[u].poles[i];
            let score = |m: &(usize, usize)| {
                let p = pole(m);
                (p.frequency_hz - g.f).abs() / (tol_f * g.f)
                    + (p.damping_ratio - g.zeta).abs() / (criteria.damping_tolerance * g.zeta)
            };
            let representative = *g
                .members
                .iter()
                .min_by(|x, y| score(x).total_cmp(&score(y)))
                .expect("clusters are not empty");
            let sd = |v: Vec<f64>| {
                let n = v.len() as f64;
                let mean = v.iter().sum::<f64>() / n;
                (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt()
            };
            Cluster {
                frequency_spread_hz: sd(g.members.iter().map(|m| pole(m).frequency_hz).collect()),
                damping_spread: sd(g.members.iter().map(|m| pole(m).damping_ratio).collect()),
                representative,
                members: g.members,
            }
        })
        .collect();
    out.sort_by(|a, b| {
        let fa = orders[a.representative.0].poles[a.representative.1].frequency_hz;
        let fb = orders[b.representative.0].poles[b.representative.1].frequency_hz;
        fa.total_cmp(&fb)
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::poles::lscf::{LscfOrder, LscfPole, LscfSweep};

    fn pole(f_hz: f64, zeta: f64, vector: &[f64]) -> LscfPole {
        let w = 2.0 * std::f64::consts::PI * f_hz;
        LscfPole {
            s: Complex64::new(-zeta * w, w * (1.0 - zeta * zeta).sqrt()),
            residues: vector.iter().map(|v| Complex64::new(0.0, *v)).collect(),
        }
    }

    /// Orders 2…40; `modes(order)` gives the poles of each order.
    fn sweep(modes: impl Fn(usize) -> Vec<LscfPole>) -> LscfSweep {
        LscfSweep {
            sampling_time_s: 1e-3,
            orders: (2..=40)
                .step_by(2)
                .map(|n| {
                    let mut poles = modes(n);
                    poles.sort_by(|a, b| a.s.norm().total_cmp(&b.s.norm()));
                    LscfOrder {
                        order: n,
                        poles,
                        aberth_sweeps: None,
                    }
                })
                .collect(),
            companion_fallbacks: 0,
            singular_orders: Vec::new(),
        }
    }

    #[test]
    fn mac_is_one_for_parallel_and_zero_for_orthogonal_vectors() {
        let a = [Complex64::new(1.0, 2.0), Complex64::new(-0.5, 0.1)];
        let b: Vec<Complex64> = a.iter().map(|v| v * Complex64::new(0.0, -3.0)).collect();
        assert!((mac(&a, &b) - 1.0).abs() < 1e-15);
        let c = [Complex64::new(2.0, 0.0), Complex64::new(0.0, 0.0)];
        let d = [Complex64::new(0.0, 0.0), Complex64::new(0.0, 1.0)];
        assert_eq!(mac(&c, &d), 0.0);
        assert_eq!(mac(&c, &[Complex64::new(0.0, 0.0); 2]), 0.0);
    }

    #[test]
    fn two_modes_half_a_percent_apart_stay_two_modes() {
        // jitter 1e-5 relative from order to order; the modes are 0.5 % apart,
        // inside the 1 % frequency tolerance
        let s = sweep(|n| {
            let j = 1.0 + 1e-5 * ((n % 3) as f64 - 1.0);
            let mut p = vec![];
            if n >= 6 {
                p.push(pole(100.0 * j, 0.01 * j, &[1.0, 0.2]));
                p.push(pole(100.5 * j, 0.01, &[0.3, -1.0]));
            }
            // a computational pole that wanders
            p.push(pole(150.0 + 7.0 * n as f64, 0.05, &[1.0, 1.0]));
            p
        });
        let orders = classify(&s, &StabilityCriteria::default());
        let clusters = select(&orders, &StabilityCriteria::default());
        assert_eq!(clusters.len(), 2, "{clusters:?}");
        for c in &clusters {
            // stable from order 8 (compared with 6) to 40
            assert_eq!(c.members.len(), 17);
        }
        let f: Vec<f64> = clusters
            .iter()
            .map(|c| orders[c.representative.0].poles[c.representative.1].frequency_hz)
            .collect();
        assert!(
            (f[0] - 100.0).abs() < 0.01 && (f[1] - 100.5).abs() < 0.01,
            "{f:?}"
        );
    }

    #[test]
    fn a_chain_broken_at_one_order_is_merged() {
        let s = sweep(|n| {
            let mut p = vec![pole(80.0, 0.02, &[1.0])];
            if n != 20 {
                p.push(pole(200.0, 0.01, &[1.0]));
            } else {
                p.push(pole(200.0 * 1.05, 0.01, &[1.0])); // off by 5 % at one order
            }
            p
        });
        let orders = classify(&s, &StabilityCriteria::default());
        let clusters = select(&orders, &StabilityCriteria::default());
        assert_eq!(clusters.len(), 2, "{clusters:?}");
        // 19 comparisons; the 200 Hz mode is unstable at orders 20 and 22
        assert_eq!(clusters[0].members.len(), 19);
        assert_eq!(clusters[1].members.len(), 17);
    }

    #[test]
    fn short_clusters_and_unphysical_poles_are_not_modes() {
        let s = sweep(|n| {
            let mut p = vec![pole(50.0, -0.01, &[1.0])]; // growing: ζ < 0
            p.push(pole(300.0, 0.6, &[1.0])); // ζ above 0.5
            if n >= 36 {
                p.push(pole(120.0, 0.01, &[1.0])); // stable at 3 orders only
            }
            p
        });
        let orders = classify(&s, &StabilityCriteria::default());
        assert!(orders
            .iter()
            .flat_map(|o| &o.poles)
            .all(|p| !p.is_stable() || (p.frequency_hz - 120.0).abs() < 1e-9));
        // default minimum: a quarter of 20 orders = 5 > 2 stable members
        assert!(select(&orders, &StabilityCriteria::default()).is_empty());
        let low = StabilityCriteria {
            min_count: Some(2),
            ..StabilityCriteria::default()
        };
        assert_eq!(select(&orders, &low).len(), 1);
    }
}
