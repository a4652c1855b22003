//! The finite-difference beam of the paper (Eq. 12): matrices, modal basis, the FRF
//! by modal superposition or direct solves, its circulant symbol, and which
//! harmonics it resolves. See the module documentation of [`super`].

use std::f64::consts::PI;
use std::sync::Arc;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::{Method, TimoshenkoModel};
use crate::error::{Error, Result};
use crate::params::keys::ROTARY_INERTIA_KG_M;

/// Shift σ (rad²/s², = (2π·50 Hz)²) of the shift-invert FD eigen-decomposition.
const SHIFT_RAD2_S2: f64 = 4.0 * PI * PI * 2500.0;

/// Most finite-difference nodes the dense `fd` / `fd-direct` solvers take:
/// their 3N × 3N matrices (real for the modal basis, complex for the direct
/// solve) would need more than ≈2 GB beyond it. (`modes` evaluates the FD
/// beam through its circulant symbol and has no such limit.)
pub const MAX_DENSE_FD_NODES: usize = 4000;

/// Check a node count for the dense FD solvers: 6 ≤ N ≤ [`MAX_DENSE_FD_NODES`].
pub fn check_fd_nodes(nodes: usize, method: Method) -> Result<()> {
    match fd_nodes_problem(nodes, method) {
        Some(why) => Err(Error::InvalidOption {
            option: "nodes",
            value: None,
            why,
        }),
        None => Ok(()),
    }
}

/// What is wrong with `nodes` for the dense FD solver `method`, if anything.
pub fn fd_nodes_problem(nodes: usize, method: Method) -> Option<String> {
    if nodes < 6 {
        return Some(format!(
            "the finite-difference beam needs at least 6 nodes (got {nodes})"
        ));
    }
    if nodes > MAX_DENSE_FD_NODES {
        let n = 3.0 * nodes as f64;
        let bytes = n
            * n
            * if method == Method::FdDirect {
                16.0
            } else {
                8.0
            };
        return Some(format!(
                "{nodes} nodes: the dense {} solve needs a {}×{} matrix ({:.1} GB); at most {MAX_DENSE_FD_NODES} nodes (use the harmonic method for the converged beam)",
                if method == Method::FdDirect { "fd-direct" } else { "fd (modal)" },
                3 * nodes,
                3 * nodes,
                bytes / 1e9
        ));
    }
    None
}

/// The finite-difference matrices of the beam (3N DOFs, node-major:
/// DOF `3i + 0` = u_r, `3i + 1` = u_θ, `3i + 2` = ψ at node i), as triplets.
#[derive(Debug, Clone)]
pub struct FdMatrices {
    /// Number of nodes N.
    pub nodes: usize,
    /// Node spacing h = 2π/N, rad.
    pub spacing_rad: f64,
    /// Belt part (EA, EI, K_s, p·b), real, symmetric, triplets (row, col, value).
    pub k_belt: Vec<(usize, usize, f64)>,
    /// Radial foundation part (kr), diagonal.
    pub k_radial: Vec<(usize, usize, f64)>,
    /// Tangential foundation part (kθ), diagonal.
    pub k_tangential: Vec<(usize, usize, f64)>,
    /// Centrifugal part (ρAΩ² terms), symmetric.
    pub k_rotation: Vec<(usize, usize, f64)>,
    /// Gyroscopic matrix G (skew): the Coriolis term enters as `iωG`.
    pub gyroscopic: Vec<(usize, usize, f64)>,
    /// Diagonal mass matrix (ρA, ρA, ρI per node).
    pub mass: Vec<f64>,
}

impl FdMatrices {
    /// Undamped stiffness K = K_belt + K_r + K_θ + K_Ω as triplets.
    pub fn stiffness(&self) -> Vec<(usize, usize, f64)> {
        let mut k = self.k_belt.clone();
        k.extend_from_slice(&self.k_radial);
        k.extend_from_slice(&self.k_tangential);
        k.extend_from_slice(&self.k_rotation);
        k
    }
}

/// Modal basis of the finite-difference beam (undamped, mass-normalised).
#[derive(Debug, Clone)]
pub struct FdModalBasis {
    /// Number of nodes.
    pub nodes: usize,
    /// Eigenvalues λ_m = ω_m² (rad²/s²), non-decreasing.
    pub eigenvalues: Vec<f64>,
    /// `φ_m(u_r at node 0)²` of the mass-normalised modes, 1/kg·m.
    pub drive_point_sq: Vec<f64>,
    /// `φ_m(u_r at node 0) · φ_m(u_r at the receiver)` (linear interpolation between the
    /// two nodes around the receiver angle; `drive_point_sq` at θ = 0), 1/kg·m.
    pub receiver_product: Vec<f64>,
    /// Modal loss stiffness `μ_m = φ_mᵀ K_η φ_m` (rad²/s²).
    pub modal_loss: Vec<f64>,
    /// Share of each mode's (mass-weighted) energy in the odd–even pattern `(−1)^i`.
    pub alternating_share: Vec<f64>,
    /// Share of each mode's (mass-weighted) norm in the radial DOFs.
    pub radial_share: Vec<f64>,
}

/// A mode of the finite-difference beam with the odd–even (Nyquist) pattern.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NyquistMode {
    /// Natural frequency, Hz.
    pub frequency_hz: f64,
    /// Share of the mode in the pattern `(−1)^i` (1 = pure odd–even).
    pub alternating_share: f64,
    /// Share of the radial DOFs in the mode.
    pub radial_share: f64,
}

impl FdModalBasis {
    /// Natural frequencies `√λ_m / 2π`, Hz.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.eigenvalues
            .iter()
            .map(|l| l.max(0.0).sqrt() / (2.0 * PI))
            .collect()
    }

    /// Modes whose shape is the odd–even pattern `(−1)^i` (the Nyquist
    /// harmonic n = N/2, where the central first difference `i sin(nh)/h`
    /// vanishes) to within `threshold` (e.g. 0.99).
    pub fn nyquist_modes(&self, threshold: f64) -> Vec<NyquistMode> {
        (0..self.eigenvalues.len())
            .filter(|&m| self.alternating_share[m] >= threshold)
            .map(|m| NyquistMode {
                frequency_hz: self.eigenvalues[m].max(0.0).sqrt() / (2.0 * PI),
                alternating_share: self.alternating_share[m],
                radial_share: self.radial_share[m],
            })
            .collect()
    }
}

/// Which circumferential harmonics a finite-difference beam resolves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FdResolution {
    /// Number of nodes N.
    pub nodes: usize,
    /// The Nyquist harmonic N/2 (odd–even pattern), where the first-difference
    /// symbol `sin(nh)/h` vanishes and the couplings S12, S13 disappear.
    pub nyquist_harmonic: usize,
    /// Relative natural-frequency tolerance used.
    pub tolerance: f64,
    /// Largest K such that every branch of every harmonic 0..=K has its FD
    /// natural frequency within `tolerance` of the exact one.
    pub max_resolved_harmonic: usize,
    /// Below this frequency (Hz) every FD mode belongs to a resolved harmonic.
    pub resolved_below_hz: f64,
    /// FD natural frequencies (Hz) of the Nyquist harmonic, ascending.
    pub nyquist_frequencies_hz: Vec<f64>,
}

impl TimoshenkoModel {
    /// Receptance of the N-node finite-difference beam evaluated exactly through
    /// its circulant structure: `H = 1/(2πR) Σ_k e^{ikθ_j} [A_FD(k)⁻¹]₁₁` over N
    /// consecutive harmonics k, with `n → sin(kh)/h` in the first-difference terms and
    /// `n² → (2 sin(kh/2)/h)²` in the second-difference terms, at the receiver node(s)
    /// θ_j (see [`TimoshenkoModel::fd_receiver`]). Equals the FD matrix solve to rounding
    /// (a test oracle and a fast FD evaluator).
    pub fn receptance_fd_symbol(&self, frequency_hz: &[f64], nodes: usize) -> Vec<Complex64> {
        let h = 2.0 * PI / nodes as f64;
        let scale = 1.0 / (2.0 * PI * self.radius_m);
        let ks: Vec<i64> = (0..nodes as i64)
            .map(|k| k - (nodes as i64 - 1) / 2)
            .collect();
        let rec = self.fd_receiver(nodes);
        let phases: Vec<Complex64> = ks
            .iter()
            .map(|&k| {
                rec.iter()
                    .map(|&(j, w)| Complex64::from_polar(w, (k * j as i64) as f64 * h))
                    .sum()
            })
            .collect();
        frequency_hz
            .iter()
            .map(|&f| {
                let c = self.coef(2.0 * PI * f, true);
                let mut s = Complex64::new(0.0, 0.0);
                for (&k, e) in ks.iter().zip(&phases) {
                    let n1 = (k as f64 * h).sin() / h;
                    let n2 = (2.0 * (0.5 * k as f64 * h).sin() / h).powi(2);
                    s += if rec[1].1 == 0.0 && rec[0].0 == 0 {
                        c.g11(n1, n2)
                    } else {
                        e * c.g11(n1, n2)
                    };
                }
                s * scale
            })
            .collect()
    }

    /// The finite-difference nodes around the receiver angle θ = `receiver_theta_rad`
    /// and their linear-interpolation weights: node `j = ⌊θ/h⌋` with `1 − t` and
    /// `j + 1` with `t`, `t = θ/h − j` (θ reduced to [0, 2π), h = 2π/N); the driving
    /// point is node 0 with weight 1, and an angle within 1e-9 h of a node is that node.
    /// The interpolation error is O(h²), the FD scheme's own.
    pub fn fd_receiver(&self, nodes: usize) -> [(usize, f64); 2] {
        let h = 2.0 * PI / nodes as f64;
        let at = self.receiver_theta_rad.rem_euclid(2.0 * PI) / h;
        // on a node to rounding (θ = 2πj/N computed in floating point): that node
        let nearest = at.round();
        let (j, t) = if (at - nearest).abs() <= 1e-9 {
            (nearest, 0.0)
        } else {
            (at.floor(), at - at.floor())
        };
        let j = (j as usize) % nodes;
        [(j, 1.0 - t), ((j + 1) % nodes, t)]
    }

    /// Assemble the finite-difference matrices of docs/timoshenko.md §3 on `nodes` nodes:
    /// `d/dθ → (u_{i+1} − u_{i−1})/(2h)`, `d²/dθ² → (u_{i+1} − 2u_i + u_{i−1})/h²`
    /// (periodic), each `i n` of S one first difference and each `n²` one
    /// negative second difference. Undamped parts; damping is applied by the solvers.
    pub fn fd_matrices(&self, nodes: usize) -> Result<FdMatrices> {
        if nodes < 6 {
            return Err(Error::parameter(
                "nodes",
                format!("the finite-difference beam needs at least 6 nodes (got {nodes})"),
            ));
        }
        let h = 2.0 * PI / nodes as f64;
        let r = self.radius_m;
        let r2 = r * r;
        let (ea, ei, ks, p) = (self.ea_n, self.ei_n_m2, self.shear_stiffness_n, self.pb_r());
        let rho_a = self.mass_per_length_kg_m;
        let cent = rho_a * self.rotation_rad_s * self.rotation_rad_s;
        let idx = |i: usize, c: usize| 3 * (i % nodes) + c;
        let d1 = 1.0 / (2.0 * h);
        let d2 = 1.0 / (h * h);
        let mut belt = Vec::new();
        let mut rot = Vec::new();
        let mut kr = Vec::new();
        let mut kt = Vec::new();
        let mut gyro = Vec::new();
        // −a D2 at (row dof, col dof component)
        let neg_d2 = |t: &mut Vec<(usize, usize, f64)>, i: usize, c: usize, a: f64| {
            t.push((idx(i, c), idx(i, c), 2.0 * a * d2));
            t.push((idx(i, c), idx(i + 1, c), -a * d2));
            t.push((idx(i, c), idx(i + nodes - 1, c), -a * d2));
        };
        // a D1 from row (i, cr) on column component cc
        let first = |t: &mut Vec<(usize, usize, f64)>, i: usize, cr: usize, cc: usize, a: f64| {
            t.push((idx(i, cr), idx(i + 1, cc), a * d1));
            t.push((idx(i, cr), idx(i + nodes - 1, cc), -a * d1));
        };
        for i in 0..nodes {
            // Radial row: S11 = EA/R² + kr + P + (K_s/R² + P + ρAΩ²) n²,
            // S12 = i n ((EA+K_s)/R² + 2P + 2ρAΩ²) − 2iρAΩω, S13 = i n K_s/R.
            belt.push((idx(i, 0), idx(i, 0), ea / r2 + p));
            kr.push((idx(i, 0), idx(i, 0), self.kr_n_m2));
            neg_d2(&mut belt, i, 0, ks / r2 + p);
            neg_d2(&mut rot, i, 0, cent);
            first(&mut belt, i, 0, 1, (ea + ks) / r2 + 2.0 * p);
            first(&mut rot, i, 0, 1, 2.0 * cent);
            first(&mut belt, i, 0, 2, ks / r);
            gyro.push((idx(i, 0), idx(i, 1), -2.0 * rho_a * self.rotation_rad_s));
            // Tangential row: S21 = −S12, S22 = K_s/R² + kθ + P + (EA/R² + P + ρAΩ²) n², S23 = K_s/R.
            first(&mut belt, i, 1, 0, -((ea + ks) / r2 + 2.0 * p));
            first(&mut rot, i, 1, 0, -2.0 * cent);
            belt.push((idx(i, 1), idx(i, 1), ks / r2 + p));
            kt.push((idx(i, 1), idx(i, 1), self.ktheta_n_m2));
            neg_d2(&mut belt, i, 1, ea / r2 + p);
            neg_d2(&mut rot, i, 1, cent);
            belt.push((idx(i, 1), idx(i, 2), ks / r));
            gyro.push((idx(i, 1), idx(i, 0), 2.0 * rho_a * self.rotation_rad_s));
            // Rotation row: S31 = −S13, S32 = K_s/R, S33 = K_s + EI n²/R².
            first(&mut belt, i, 2, 0, -ks / r);
            belt.push((idx(i, 2), idx(i, 1), ks / r));
            belt.push((idx(i, 2), idx(i, 2), ks));
            neg_d2(&mut belt, i, 2, ei / r2);
        }
        let mut mass = vec![0.0; 3 * nodes];
        for i in 0..nodes {
            mass[3 * i] = rho_a;
            mass[3 * i + 1] = rho_a;
            mass[3 * i + 2] = self.rotary_inertia_kg_m;
        }
        Ok(FdMatrices {
            nodes,
            spacing_rad: h,
            k_belt: belt,
            k_radial: kr,
            k_tangential: kt,
            k_rotation: rot,
            gyroscopic: gyro,
            mass,
        })
    }

    /// Modal basis of the FD beam: eigen-decomposition (faer, self-adjoint) of
    /// `M^{-1/2} K M^{-1/2}`; mass-normalised modes `φ = M^{-1/2} v`.
    pub fn fd_modal_basis(&self, nodes: usize) -> Result<FdModalBasis> {
        if self.rotary_inertia_kg_m <= 0.0 {
            return Err(Error::parameter(
                ROTARY_INERTIA_KG_M,
                "fd modal superposition needs ρI > 0 (a positive definite mass matrix)",
            ));
        }
        let fd = self.fd_matrices(nodes)?;
        let n = 3 * nodes;
        let s: Vec<f64> = fd.mass.iter().map(|m| 1.0 / m.sqrt()).collect();
        // Shift-invert: decompose (K̃ + σI)⁻¹, whose largest eigenvalues are the
        // low modes, so that they come out to working precision relative to
        // themselves (decomposing K̃ itself leaves the low modes with an error
        // relative to the stiff rotation modes, ~1e-5 here).
        let sigma = SHIFT_RAD2_S2;
        let mut k = faer::Mat::<f64>::zeros(n, n);
        for (i, j, v) in fd.stiffness() {
            k[(i, j)] += v * s[i] * s[j];
        }
        for i in 0..n {
            k[(i, i)] += sigma;
        }
        let llt = k.llt(faer::Side::Lower).map_err(|e| {
            Error::fit(
                None,
                format!(
                "FD stiffness is not positive definite after the shift ({e:?}): check kr, kθ, p"
            ),
            )
        })?;
        let kinv = faer::linalg::solvers::DenseSolveCore::inverse(&llt);
        let evd = kinv
            .self_adjoint_eigen(faer::Side::Lower)
            .map_err(|e| Error::fit(None, format!("FD eigen-decomposition failed: {e:?}")))?;
        let u_inv = evd.U();
        let mu_inv = evd.S().column_vector();
        // Ascending λ = 1/μ − σ ↔ descending μ.
        let order: Vec<usize> = (0..n).rev().collect();
        let u = faer::Mat::<f64>::from_fn(n, n, |i, m| u_inv[(i, order[m])]);
        let eigenvalues: Vec<f64> = order.iter().map(|&m| 1.0 / mu_inv[m] - sigma).collect();
        let drive_point_sq: Vec<f64> = (0..n).map(|m| (u[(0, m)] * s[0]).powi(2)).collect();
        let receiver_product: Vec<f64> = if self.receiver_theta_rad == 0.0 {
            drive_point_sq.clone()
        } else {
            let rec = self.fd_receiver(nodes);
            (0..n)
                .map(|m| {
                    let at: f64 = rec.iter().map(|&(j, w)| w * u[(3 * j, m)] * s[3 * j]).sum();
                    u[(0, m)] * s[0] * at
                })
                .collect()
        };
        // Loss stiffness K_η = η_b K_belt + η_r K_r + η_θ K_θ, scaled by M^{-1/2}.
        let mut loss: Vec<(usize, usize, f64)> = Vec::new();
        for &(i, j, v) in &fd.k_belt {
            loss.push((i, j, self.eta_belt * v * s[i] * s[j]));
        }
        for &(i, j, v) in &fd.k_radial {
            loss.push((i, j, self.eta_r * v * s[i] * s[j]));
        }
        for &(i, j, v) in &fd.k_tangential {
            loss.push((i, j, self.eta_theta * v * s[i] * s[j]));
        }
        let mut modal_loss = vec![0.0; n];
        let mut alternating_share = vec![0.0; n];
        let mut radial_share = vec![0.0; n];
        for m in 0..n {
            let col = u.col(m);
            let mut mu = 0.0;
            for &(i, j, v) in &loss {
                mu += col[i] * v * col[j];
            }
            modal_loss[m] = mu;
            let mut total = 0.0;
            let mut radial = 0.0;
            let mut alt = [0.0f64; 3];
            for i in 0..nodes {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                for (c, a) in alt.iter_mut().enumerate() {
                    let x = col[3 * i + c];
                    *a += sign * x;
                    total += x * x;
                    if c == 0 {
                        radial += x * x;
                    }
                }
            }
            let alt_energy: f64 = alt.iter().map(|a| a * a).sum::<f64>() / nodes as f64;
            alternating_share[m] = if total > 0.0 { alt_energy / total } else { 0.0 };
            radial_share[m] = if total > 0.0 { radial / total } else { 0.0 };
        }
        Ok(FdModalBasis {
            nodes,
            eigenvalues,
            drive_point_sq,
            receiver_product,
            modal_loss,
            alternating_share,
            radial_share,
        })
    }

    /// FD receptance by modal superposition over every mode of `basis`:
    /// `H = 1/(R h) Σ_m φ_m(0) φ_m(θ) / [(1+iωβ)(λ_m + iμ_m) − ω² + iωα]`
    /// (θ the receiver, `receiver_product`).
    pub fn receptance_fd_modal(
        &self,
        basis: &FdModalBasis,
        frequency_hz: &[f64],
    ) -> Vec<Complex64> {
        let h = 2.0 * PI / basis.nodes as f64;
        let scale = 1.0 / (self.radius_m * h);
        frequency_hz
            .iter()
            .map(|&f| {
                let w = 2.0 * PI * f;
                let sb = Complex64::new(1.0, w * self.beta_s);
                let mw = Complex64::new(-w * w, w * self.alpha_per_s);
                let mut s = Complex64::new(0.0, 0.0);
                for m in 0..basis.eigenvalues.len() {
                    let d = sb * Complex64::new(basis.eigenvalues[m], basis.modal_loss[m]) + mw;
                    s += basis.receiver_product[m] / d;
                }
                s * scale
            })
            .collect()
    }

    /// FD receptance by a dense complex LU solve (faer) per frequency of
    /// `[(1+iωβ)K_c + iωG − (ω² − iωα)M] u = F/(R h) e_0`, with
    /// `K_c = (1+iη_belt)K_belt + (1+iη_r)K_r + (1+iη_θ)K_θ + K_Ω` (exact for every damping).
    pub fn receptance_fd_direct(
        &self,
        frequency_hz: &[f64],
        nodes: usize,
    ) -> Result<Vec<Complex64>> {
        use faer::prelude::Solve;
        let fd = self.fd_matrices(nodes)?;
        let n = 3 * nodes;
        let h = fd.spacing_rad;
        let mut out = Vec::with_capacity(frequency_hz.len());
        for &f in frequency_hz {
            let w = 2.0 * PI * f;
            let sb = Complex64::new(1.0, w * self.beta_s);
            let mut z = faer::Mat::<faer::c64>::zeros(n, n);
            let mut add = |t: &[(usize, usize, f64)], factor: Complex64| {
                for &(i, j, v) in t {
                    z[(i, j)] += factor * v;
                }
            };
            add(&fd.k_belt, sb * Complex64::new(1.0, self.eta_belt));
            add(&fd.k_radial, sb * Complex64::new(1.0, self.eta_r));
            add(&fd.k_tangential, sb * Complex64::new(1.0, self.eta_theta));
            add(&fd.k_rotation, sb);
            add(&fd.gyroscopic, Complex64::new(0.0, w));
            for (i, m) in fd.mass.iter().enumerate() {
                z[(i, i)] += Complex64::new(-w * w, w * self.alpha_per_s) * *m;
            }
            let mut rhs = faer::Mat::<faer::c64>::zeros(n, 1);
            rhs[(0, 0)] = Complex64::new(1.0 / (self.radius_m * h), 0.0);
            let x = z.partial_piv_lu().solve(&rhs);
            out.push(
                self.fd_receiver(nodes)
                    .iter()
                    .map(|&(j, w)| x[(3 * j, 0)] * w)
                    .sum(),
            );
        }
        Ok(out)
    }

    pub(super) fn fd_basis_cached(&self) -> Result<Arc<FdModalBasis>> {
        if let Some(b) = self.fd_cache.get() {
            return Ok(b.clone());
        }
        let b = Arc::new(self.fd_modal_basis(self.options.nodes)?);
        let _ = self.fd_cache.set(b.clone());
        Ok(b)
    }

    /// FD resolution: which harmonics the `nodes`-node FD beam reproduces to
    /// `tolerance` (relative natural frequency, every branch), and the odd–even
    /// (Nyquist) harmonic N/2 where `sin(nh)/h = 0` decouples u_r from (u_θ, ψ).
    /// (`nodes` below 6 is taken as 6, the smallest FD beam built.)
    pub fn fd_resolution(&self, nodes: usize, tolerance: f64) -> FdResolution {
        let nodes = nodes.max(6);
        let nyq = nodes / 2;
        let mut max_resolved = 0usize;
        let mut resolved = true;
        let mut below = f64::INFINITY;
        for k in 0..=nyq {
            let exact = self.order_modes(k as i64, None);
            let fd = self.order_modes(k as i64, Some(nodes));
            let ok = exact.len() == fd.len()
                && exact
                    .iter()
                    .zip(&fd)
                    .all(|(e, f)| (f.0 - e.0).abs() <= tolerance * e.0.max(1e-12));
            if resolved && ok {
                max_resolved = k;
            } else {
                resolved = false;
                let lowest = fd
                    .first()
                    .map(|m| m.0)
                    .unwrap_or(f64::INFINITY)
                    .min(exact.first().map(|m| m.0).unwrap_or(f64::INFINITY));
                below = below.min(lowest / (2.0 * PI));
            }
        }
        let nyquist_frequencies_hz = self
            .order_modes(nyq as i64, Some(nodes))
            .iter()
            .map(|m| m.0 / (2.0 * PI))
            .collect();
        FdResolution {
            nodes,
            nyquist_harmonic: nyq,
            tolerance,
            max_resolved_harmonic: max_resolved,
            resolved_below_hz: below,
            nyquist_frequencies_hz,
        }
    }
}
