//! Periodic (wave/cyclic) 3D finite-element tyre model, with the
//! semi-analytical harmonic model and the full 3D model as its checks
//! (docs/fe.md §5; paper §2.5–2.6).
//!
//! * [`mesh`]: the (r, z) cross-section mesh; generator for the paper's tyre
//!   (smooth and grooved) and simple shapes; `gmsh` imports a user's mesh.
//! * [`element`]: quadratic cylindrical elements (9-node 2D, 27-node sector).
//! * [`harmonic`]: exact `e^{inθ}` dependence (N → ∞ limit).
//! * [`periodic`]: one sector, Bloch phase `u_R = e^{−iμ_k} u_L`, sum over
//!   harmonics k = 0..N/2 with conjugate symmetry.
//! * [`full`]: the N sectors assembled, solved directly (the check).
//! * [`excitation`]: radial force over a circular patch (default radius
//!   5 mm) and the patch-averaged radial response.
//! * [`prestress`]: the inflation pre-stress (docs/prestress.md §5.1): the
//!   static inflated state (`static_solve`) and the stiffness about it,
//!   `K + K_σ − L` ([`geometric`]), in every method.
//!
//! Damping: `D(ω) = (1 + iη + iωβ)K + (iωα − ω²)M` (paper: α = 14.4 s⁻¹,
//! β = 8e-5 s). Mobility `Y = iω H`.

pub mod assembly;
pub mod config;
pub mod element;
pub mod excitation;
pub mod full;
pub mod geometric;
pub mod gmsh;
pub mod gmsh_sector;
pub mod harmonic;
pub mod material;
pub mod mesh;
pub mod modal;
pub mod pattern;
pub mod periodic;
pub mod prestress;
pub mod sector_mesh;
pub mod sector_prestress;
pub(crate) mod static_solve;

use num_complex::Complex64;
use serde::Serialize;

pub use assembly::Damping;
pub use config::{FeConfig, Method};
pub use element::Material;
pub use excitation::Patch;
pub use material::{Elastic, MaterialAxes, Orthotropic};
pub use mesh::{Grooves, Mesh2d, TyreSection};
pub use prestress::{PrestressMethod, PrestressOptions, PrestressState};

/// A request to stop a sweep, shared by the caller and the solvers: the
/// periodic, harmonic and full models look at it before each frequency line
/// and each harmonic and return [`crate::error::FeError::Cancelled`] once it
/// is set (e.g. from another thread, on Ctrl-C). Clones share the flag; the
/// default is never set.
#[derive(Debug, Clone, Default)]
pub struct Cancel(std::sync::Arc<std::sync::atomic::AtomicBool>);

impl Cancel {
    /// Ask the sweeps that hold this flag (or a clone) to stop.
    pub fn cancel(&self) {
        self.0.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// `Err(FeError::Cancelled)` once cancelled.
    pub fn check(&self) -> crate::error::Result<()> {
        if self.is_cancelled() {
            Err(crate::error::FeError::Cancelled.into())
        } else {
            Ok(())
        }
    }
}

/// How each harmonic is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Solver {
    /// One sparse LU per harmonic and frequency (exact for the mesh).
    Direct,
    /// One sparse Cholesky of K per harmonic, Lanczos modes up to the cut-off
    /// plus a second-order static residual (the default; see the `modal` module).
    Modal,
}

/// Solver choice, the modal cut-off and the parallelism of each
/// factorisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// Direct or modal.
    pub solver: Solver,
    /// Modal cut-off as a multiple of the highest frequency computed.
    pub cutoff_factor: f64,
    /// Parallelism inside each sparse factorisation, solve and dense
    /// eigen-solve (faer's `Par`). The solvers already run harmonics and
    /// frequencies in parallel with rayon, so the default is sequential
    /// (nested parallelism thrashes); the library never reads or sets
    /// faer's global parallelism.
    pub parallelism: faer::Par,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            solver: Solver::Modal,
            cutoff_factor: 2.5,
            parallelism: faer::Par::Seq,
        }
    }
}

impl SolveOptions {
    /// `λ_cut = (2π · factor · f_max)²`.
    pub fn lambda_cut(&self, frequency_hz: &[f64]) -> f64 {
        let fmax = frequency_hz.iter().cloned().fold(1.0, f64::max);
        (2.0 * std::f64::consts::PI * self.cutoff_factor * fmax).powi(2)
    }
}

/// One natural frequency of a circumferential order (harmonic n or Bloch
/// harmonic k).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mode {
    /// Circumferential order n (harmonic) or wavenumber index k (periodic).
    pub order: i64,
    /// Index within the order, ascending frequency (0-based).
    pub index: usize,
    /// Natural frequency, Hz (undamped).
    pub frequency_hz: f64,
    /// Share of the kinetic energy in u_r (diagonal-mass estimate).
    pub share_r: f64,
    /// Share in u_θ.
    pub share_theta: f64,
    /// Share in u_z.
    pub share_z: f64,
}

impl Mode {
    /// A mode from its eigenvalue `λ = ω²` (negative round-off clamped to 0)
    /// and the kinetic-energy sums per component `[u_r, u_θ, u_z]`, normalised
    /// to shares.
    pub fn from_eigenvalue(order: i64, index: usize, lambda: f64, energy: [f64; 3]) -> Self {
        let t = energy.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        Mode {
            order,
            index,
            frequency_hz: lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI),
            share_r: energy[0] / t,
            share_theta: energy[1] / t,
            share_z: energy[2] / t,
        }
    }
}

/// Receptances computed by one of the solvers.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// Frequencies, Hz.
    pub frequency_hz: Vec<f64>,
    /// Per receiver, receptance `H = u/F` (m/N) at each frequency.
    pub receptance: Vec<Vec<Complex64>>,
    /// Circumferential orders (harmonic) or Bloch harmonics (periodic) summed.
    pub harmonics: usize,
}

impl Response {
    /// Mobility `Y = iωH` (m/(N s)) of receiver `i`.
    pub fn mobility(&self, i: usize) -> Vec<Complex64> {
        self.receptance[i]
            .iter()
            .zip(&self.frequency_hz)
            .map(|(h, f)| h * Complex64::new(0.0, 2.0 * std::f64::consts::PI * f))
            .collect()
    }
}
