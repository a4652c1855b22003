//! File formats: CSV test-rig/FE exports ([`csv`]) and Universal File Format
//! dataset 58 ([`uff`]), unit parsing ([`units`]), format detection
//! ([`detect`]) and atomic output ([`atomic`]).
//!
//! Every loader returns values in SI units of the quantity the file holds
//! (receptance m/N, mobility m/(N s), accelerance (m/s²)/N) on a strictly
//! increasing frequency grid, with what it understood and assumed in
//! [`crate::frf::FrfMetadata`].

use std::path::Path;

use crate::error::{Error, Result};
use crate::frf::{Frf, Quantity};

pub mod atomic;
pub mod csv;
pub mod uff;
pub mod units;

pub use atomic::write_atomic;

/// How to interpret a file when its header does not say.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Quantity to assume; overrides the file's, with a warning.
    pub quantity: Option<Quantity>,
    /// Unit text to assume, e.g. `g/N`; overrides the file's, with a warning.
    pub unit: Option<String>,
}

impl LoadOptions {
    /// The unit to assume, parsed (quantity and factor to SI), checked
    /// against the quantity to assume: [`Error::InvalidOption`] (`unit`)
    /// when they disagree, [`Error::UnknownUnit`] for an unknown unit.
    pub fn parsed_unit(&self) -> Result<Option<(Quantity, f64)>> {
        let Some(u) = &self.unit else {
            return Ok(None);
        };
        let (uq, scale) = units::parse_frf_unit(u)?;
        match self.quantity {
            Some(q) if q != uq => Err(Error::InvalidOption {
                option: "unit",
                value: None,
                why: format!(
                    "`{u}` is {} {uq} unit, but the quantity given is {q}",
                    units::article(uq.name())
                ),
            }),
            _ => Ok(Some((uq, scale))),
        }
    }
}

/// The loader warning for lines whose value is exactly zero (a dropout: no
/// level, −∞ dB), or None when there is none: the file, how many, and the
/// first one's frequency and, when `line_of(point index)` knows it, its file line.
pub(crate) fn zero_value_warning(
    frf: &Frf,
    line_of: impl FnOnce(usize) -> Option<usize>,
) -> Option<String> {
    let mut zeros = frf
        .values()
        .iter()
        .enumerate()
        .filter(|(_, v)| v.re == 0.0 && v.im == 0.0)
        .map(|(i, _)| i);
    let first = zeros.next()?;
    let n = 1 + zeros.count();
    let at = match line_of(first) {
        Some(l) => format!("line {l}"),
        None => format!("point {}", first + 1),
    };
    let file = frf
        .metadata()
        .source_path
        .as_deref()
        .map(|p| format!("{p}: "))
        .unwrap_or_default();
    let f = frf.frequency_hz()[first];
    let s = frf.quantity().symbol();
    Some(if n == 1 {
        format!(
            "{file}1 line with |{s}| = 0 ({at}, {f} Hz): it has no level and is skipped by the peak finder and the dB residuals"
        )
    } else {
        format!(
            "{file}{n} lines with |{s}| = 0 (first: {at}, {f} Hz): they have no level and are skipped by the peak finder and the dB residuals"
        )
    })
}

/// A file format tyrefit reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Delimited text (CSV, TSV, whitespace columns).
    Csv,
    /// Universal File Format (datasets 58 / 58b).
    Uff,
}

/// Detect the format from the content (a UFF file's first non-blank line is
/// `-1`); the extension (`.uff`, `.unv`, `.uf`) only decides for an empty file.
pub fn detect(path: &Path, bytes: &[u8]) -> Format {
    if uff::looks_like_uff(bytes) {
        return Format::Uff;
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if bytes.iter().all(|b| b.is_ascii_whitespace()) && matches!(ext.as_str(), "uff" | "unv" | "uf")
    {
        return Format::Uff;
    }
    Format::Csv
}

/// True when the FRF is a frequency response function (not a time signal,
/// spectrum or PSD read from a UFF file): `metadata.labels["kind"]` is `frf`
/// or absent (FRFs built in memory, model output).
pub fn is_frf(frf: &Frf) -> bool {
    frf.metadata()
        .labels
        .get("kind")
        .map(|k| k == "frf")
        .unwrap_or(true)
}

/// Read every dataset of a CSV or UFF58 file (format detected from content and extension).
/// Values are converted to SI; the quantity is what the file holds.
/// A UFF file gives one entry per dataset 58/58b in file order, non-FRF
/// datasets included (see [`is_frf`] and the [`uff`] module notes); a CSV
/// file gives one entry per FRF column group (see [`csv::parse_all`]).
pub fn load_all(path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_all(&bytes, path, options)
}

/// [`load_all`] on bytes already in memory (`path` names them in messages).
pub fn parse_all(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(Error::parse(path, Some(1), "empty file"));
    }
    match detect(path, bytes) {
        Format::Uff => uff::parse(bytes, path, options),
        Format::Csv => csv::parse_all(bytes, path, options),
    }
}

/// Read one dataset (`dataset`: 0-based index; None: the only or first FRF dataset).
/// A dataset that is not an FRF (time signal, PSD, ...) is refused with a
/// message saying what it is.
pub fn load(path: &Path, dataset: Option<usize>, options: &LoadOptions) -> Result<Frf> {
    let mut all = load_all(path, options)?;
    let n = all.len();
    let describe = |f: &Frf| {
        format!(
            "{} (function type {})",
            f.metadata()
                .labels
                .get("kind")
                .map(String::as_str)
                .unwrap_or("?"),
            f.metadata()
                .labels
                .get("function_type")
                .map(String::as_str)
                .unwrap_or("?")
        )
    };
    match dataset {
        Some(i) if i < n => {
            if !is_frf(&all[i]) {
                let what = describe(&all[i]);
                return Err(Error::Data(format!(
                    "{}: dataset {i} is {} {what}, not a frequency response function; tyrefit fits FRFs only",
                    path.display(),
                    units::article(&what)
                )));
            }
            Ok(all.swap_remove(i))
        }
        Some(i) => Err(Error::Data(format!(
            "{}: dataset {i} out of range (the file has {n} dataset{}, 0..{})",
            path.display(),
            if n == 1 { "" } else { "s" },
            n.saturating_sub(1)
        ))),
        None => match all.iter().position(is_frf) {
            Some(i) => Ok(all.swap_remove(i)),
            None => Err(Error::Data(format!(
                "{}: no FRF dataset in the file ({})",
                path.display(),
                all.iter()
                    .enumerate()
                    .map(|(i, f)| format!("dataset {i}: {}", describe(f)))
                    .collect::<Vec<_>>()
                    .join("; ")
            ))),
        },
    }
}
