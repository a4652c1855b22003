//! Error type shared by the library and the command-line tool.
//!
//! Every error is one line that names what was wrong and where (file, line,
//! record, parameter). The binary prints it and exits with status 2.

use std::path::Path;

/// All failures tyrefit reports to a user.
#[derive(Debug, thiserror::Error)]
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
    /// Data that was read correctly but is unusable (NaN, non-increasing frequency, ...).
    #[error("{0}")]
    Input(String),
    /// A unit string that tyrefit does not know.
    #[error("unknown unit `{0}` (known: m/(N s), m/s/N, (m/s^2)/N, g/N, m/N, mm/N, ...)")]
    UnknownUnit(String),
    /// A model parameter that is missing, unknown or out of range.
    #[error("parameter `{name}`: {message}")]
    Parameter {
        /// JSON key of the parameter.
        name: String,
        /// What was wrong.
        message: String,
    },
    /// Identification failed (no resonance found, optimiser did not converge, ...).
    #[error("identification: {0}")]
    Fit(String),
    /// A batch finished with failed files (each one is a row of the summary).
    #[error("batch: {0}")]
    Batch(String),
    /// Wrong combination of command-line options.
    #[error("{0}")]
    Usage(String),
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

    /// Parameter error.
    pub fn parameter(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Parameter {
            name: name.into(),
            message: message.into(),
        }
    }
}
