//! The error type of the library.
//!
//! Every error carries the data a caller needs to act on it — which file and
//! line, which model and parameter, how many resonances were found and how
//! many were needed, why an optimiser stopped — and displays as one line
//! that names what was wrong and where. The library speaks in its own terms
//! (`band`, `free`, `orders`): it never names a command-line flag. The
//! `tyrefit` command turns an error into a message with the flag to change
//! and an exit status (in one place, `src/cli/mod.rs`).

use std::fmt;
use std::path::Path;

use crate::params::ModelKind;

/// One model whose optimiser stopped without converging.
#[derive(Debug, Clone, PartialEq)]
pub struct Unconverged {
    /// Which model.
    pub model: ModelKind,
    /// Why the optimiser stopped, in words (e.g. `maximum iterations reached`).
    pub reason: String,
    /// Iterations used.
    pub iterations: u64,
}

/// A failure of the finite-element model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeError {
    /// The mesh cannot be used (no elements, an inverted element, no free DOF, …).
    #[error("{0}")]
    Mesh(String),
    /// A factorisation or eigen-solve failed.
    #[error("{0}")]
    Solver(String),
    /// The problem is too large for the chosen method.
    #[error("{0}")]
    TooLarge(String),
    /// The caller stopped the sweep ([`crate::fe::Cancel`]).
    #[error("the finite-element sweep was cancelled")]
    Cancelled,
}

/// All failures tyrefit reports.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be parsed: `path:line: message` (line is 1-based when known).
    #[error("{path}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    Parse {
        /// File that failed.
        path: String,
        /// 1-based line (or record start line) where the problem was found.
        line: Option<usize>,
        /// What was wrong.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// File that failed.
        path: String,
        /// Underlying error.
        source: std::io::Error,
    },
    /// Data that was read correctly but is unusable (an FRF whose frequencies
    /// do not increase, a dataset that is not an FRF, a manifest row, …).
    #[error("{0}")]
    Data(String),
    /// A unit string that tyrefit does not know.
    #[error("unknown unit `{0}` (known: m/(N s), m/s/N, (m/s^2)/N, g/N, m/N, mm/N, ...)")]
    UnknownUnit(String),
    /// A parameter a model needs is not in its parameter set.
    #[error("parameter `{key}`: missing")]
    MissingParameter {
        /// Which model.
        model: ModelKind,
        /// JSON key of the parameter.
        key: String,
    },
    /// A parameter a fit needs is neither in the tyre description's model
    /// section nor derivable from its other sections.
    #[error("parameter `{key}`: {why}")]
    NotInTyre {
        /// Which model.
        model: ModelKind,
        /// JSON key of the parameter.
        key: String,
        /// What the description lacks.
        why: String,
    },
    /// A key that is not a parameter of the model.
    #[error("parameter `{key}`: not a {model} parameter (known: {})", model.keys().join(", "))]
    UnknownParameter {
        /// Which model.
        model: ModelKind,
        /// The key as given.
        key: String,
    },
    /// A parameter value out of its range.
    #[error("parameter `{key}`: {why}")]
    InvalidParameter {
        /// JSON key of the parameter.
        key: String,
        /// What it must be (with the value given).
        why: String,
    },
    /// A value of a tyre-description section that is wrong, located in the file.
    #[error("{path}{}: [{section}] {key}: {why}", line.map(|l| format!(":{l}")).unwrap_or_default())]
    TyreValue {
        /// The tyre file (or `tyre description` for one built in memory).
        path: String,
        /// 1-based line when known.
        line: Option<usize>,
        /// Section (`ring`, `geometry`, …).
        section: String,
        /// Key within the section.
        key: String,
        /// What was wrong.
        why: String,
    },
    /// An option of a library call that is invalid, in the library's own
    /// terms (`band`, `orders`, `free`, `prominence_db`, …).
    #[error("{option}{}: {why}", value.as_ref().map(|v| format!(" `{v}`")).unwrap_or_default())]
    InvalidOption {
        /// The option's name.
        option: &'static str,
        /// The value given, as text, when there is one to show.
        value: Option<String>,
        /// Why it is refused.
        why: String,
    },
    /// Fewer resonances were found than the fit needs.
    #[error(
        "identification: {}{} found in {}–{} Hz; the {} fit needs at least {needed} (lower the prominence threshold or widen the band)",
        input.as_ref().map(|p| format!("{p}: ")).unwrap_or_default(),
        match found { 0 => "no resonance".to_string(), 1 => "1 resonance".to_string(), n => format!("{n} resonances") },
        band_hz.0,
        band_hz.1,
        model.noun()
    )]
    TooFewResonances {
        /// Which model.
        model: ModelKind,
        /// The data file, when known.
        input: Option<String>,
        /// Resonances found.
        found: usize,
        /// Resonances needed.
        needed: usize,
        /// The band searched, Hz.
        band_hz: (f64, f64),
    },
    /// One or more fits whose optimiser stopped without converging: their
    /// results are the last iterate, not an identification.
    #[error(
        "{}the optimiser did not converge for {}: the parameters written are its last iterate, not an identification",
        input.as_ref().map(|p| format!("{p}: ")).unwrap_or_default(),
        fits.iter().map(|u| format!("{} ({}; {} iterations)", u.model, u.reason, u.iterations)).collect::<Vec<_>>().join("; ")
    )]
    NotConverged {
        /// The data file, when known.
        input: Option<String>,
        /// The fits that did not converge.
        fits: Vec<Unconverged>,
    },
    /// No model could be fitted (each skipped one with its reason).
    #[error(
        "identification: no model could be fitted ({})",
        skipped.iter().map(|(k, r)| format!("{k}: {r}")).collect::<Vec<_>>().join("; ")
    )]
    NoModelFitted {
        /// The models tried, with the reason each failed.
        skipped: Vec<(ModelKind, String)>,
    },
    /// Another identification failure (no physical start, an impossible
    /// assignment, an optimiser failure, …).
    #[error("identification: {}{message}", input.as_ref().map(|p| format!("{p}: ")).unwrap_or_default())]
    Fit {
        /// Which model, when known.
        model: Option<ModelKind>,
        /// The data file, when known.
        input: Option<String>,
        /// What went wrong.
        message: String,
    },
    /// A failure of the finite-element model.
    #[error(transparent)]
    Fe(#[from] FeError),
}

/// Result alias used throughout the crate.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Parse error at a 1-based line of `path`.
    pub fn parse(path: impl AsRef<Path>, line: Option<usize>, message: impl Into<String>) -> Self {
        Error::Parse {
            path: path.as_ref().display().to_string(),
            line,
            message: message.into(),
        }
    }

    /// I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().display().to_string(),
            source,
        }
    }

    /// A parameter value out of range.
    pub fn parameter(key: impl Into<String>, why: impl Into<String>) -> Self {
        Error::InvalidParameter {
            key: key.into(),
            why: why.into(),
        }
    }

    /// An invalid option (`band`, `orders`, …) with the value given.
    pub fn option(option: &'static str, value: impl fmt::Display, why: impl Into<String>) -> Self {
        Error::InvalidOption {
            option,
            value: Some(value.to_string()),
            why: why.into(),
        }
    }

    /// A finite-element mesh that cannot be used.
    pub fn fe_mesh(message: impl Into<String>) -> Self {
        Error::Fe(FeError::Mesh(message.into()))
    }

    /// A finite-element factorisation or eigen-solve that failed.
    pub fn fe_solver(message: impl Into<String>) -> Self {
        Error::Fe(FeError::Solver(message.into()))
    }

    /// An identification failure of `model`.
    pub fn fit(model: impl Into<Option<ModelKind>>, message: impl Into<String>) -> Self {
        Error::Fit {
            model: model.into(),
            input: None,
            message: message.into(),
        }
    }

    /// [`Error::with_input`] when `path` is known.
    pub fn with_input_opt(self, path: Option<&str>) -> Self {
        match path {
            Some(p) => self.with_input(p),
            None => self,
        }
    }

    /// Name the data file in an identification error that does not name one
    /// yet; other errors pass unchanged.
    pub fn with_input(mut self, path: &str) -> Self {
        match &mut self {
            Error::TooFewResonances { input, .. }
            | Error::NotConverged { input, .. }
            | Error::Fit { input, .. }
                if input.is_none() =>
            {
                *input = Some(path.to_string());
            }
            _ => {}
        }
        self
    }
}
