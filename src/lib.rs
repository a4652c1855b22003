//! # tyrefit
//!
//! Identify the physical parameters of the simple tyre models used in
//! tyre/road noise work — the ring on an elastic foundation, the orthotropic
//! plate on a Winkler foundation, the Timoshenko circular beam and the SDOF
//! model — from a measured (test-rig) or finite-element radial driving-point
//! mobility; regenerate the fitted models and report how well each matches.
//!
//! Equations follow Pahlevani, Duhamel, Cumunel & Yin (2018), restated in
//! the project's documents (`docs/`; conventions in `docs/conventions.md`):
//! time dependence `exp(+iωt)`, SI units everywhere.
//!
//! ## A fit in ten lines
//!
//! Fit the ring to the shipped (synthetic) 2 bar measurement of the paper's
//! 165/70R13 tyre, as `tyrefit fit` does, through the one entry point
//! [`session`]:
//!
//! ```
//! use tyrefit::{FitRequest, ModelKind};
//!
//! let result = FitRequest::file("measurements/ring_2.0bar_synthetic.csv")
//!     .tyre_file("measurements/165-70R13.toml")?
//!     .model(ModelKind::Ring)
//!     .run()?;
//! result.require_converged()?; // non-convergence is a status; an error on request
//! let ring = &result.fits[0].outcome;
//! let kr = ring.parameters["kr_n_m2"]; // N/m², paper Table 2: 1.244e6
//! assert!((kr / 1.244e6 - 1.0).abs() < 0.01);
//! println!("{}", tyrefit::report::text::summary(ring));
//! # Ok::<(), tyrefit::Error>(())
//! ```
//!
//! ## Layout
//!
//! - [`session`]: load → fit one, several or all models → documents; what
//!   the command line, the batch and every other caller use.
//! - [`frf`] (the data type, invariants kept by private fields), [`io`] (CSV
//!   and UFF58 loaders and writers), [`tyre`] (tyre description files),
//!   [`params`] (parameter keys, [`ModelKind`], checked look-ups).
//! - [`model`] (forward models), [`identify`] (resonances, least squares,
//!   per-model identification, typed step records), [`report`] (JSON, CSV,
//!   HTML/SVG and text outputs), [`batch`] (a series of files), [`fe`]
//!   (periodic 3D finite elements), [`study`] (the paper's pressure study
//!   from the FE model).
//! - [`error`]: errors that carry data and name no command-line flag.
//!
//! The command-line tool (`src/main.rs`, `src/cli/`) is a thin caller of
//! the library, built with the `cli` feature (on by default); without it
//! (`--no-default-features`) the library builds without clap and indicatif.

// `!(a < b)` is used on purpose: it is also true when a value is NaN, which
// is how invalid inputs are rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![warn(missing_docs)]

pub mod batch;
pub mod error;
pub mod fe;
pub mod frf;
pub mod identify;
pub mod io;
pub mod model;
pub mod params;
pub mod report;
pub mod session;
pub mod study;
pub mod tyre;

pub use error::{Error, Result};
pub use frf::{Frf, Quantity};
pub use identify::{FitOptions, FitOutcome};
pub use params::{ModelKind, Parameters};
pub use session::{FitRequest, FitResult, Input, Models};
pub use tyre::TyreDescription;
