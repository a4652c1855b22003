//! # tyrefit
//!
//! Identify the physical parameters of the simple tyre models used in
//! tyre/road noise work — the ring on an elastic foundation, the orthotropic
//! plate on a Winkler foundation, the Timoshenko circular beam and the SDOF
//! model — from a measured (test-rig) or finite-element radial driving-point
//! mobility; regenerate the fitted models and report how well each matches.
//!
//! Equations follow `SPEC.md` (Pahlevani, Duhamel, Cumunel & Yin 2018,
//! cleaned up). Time dependence `exp(+iωt)`; SI units everywhere.
//!
//! Layout: [`frf`] (the data type), [`io`] (CSV and UFF58 loaders and
//! writers), [`tyre`] (tyre description files), [`model`] (forward models),
//! [`identify`] (resonances, least squares, per-model identification),
//! [`report`] (JSON, CSV, HTML/SVG outputs), [`batch`], [`fe`] (periodic 3D
//! finite elements); [`session`] is the one entry point of a fit. The
//! command-line tool (`src/main.rs`, `src/cli/`) is a thin caller of the
//! library, built with the `cli` feature (on by default).

// `!(a < b)` is used on purpose: it is also true when a value is NaN, which
// is how invalid inputs are rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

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
pub mod tyre;

pub use error::{Error, Result};
pub use frf::{Frf, Quantity};
pub use identify::{FitOptions, FitOutcome};
pub use params::{ModelKind, Parameters};
pub use session::{FitRequest, FitResult, Input, Models};
pub use tyre::TyreDescription;
