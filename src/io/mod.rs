//! File formats: CSV test-rig/FE exports ([`csv`]) and Universal File Format
//! dataset 58 ([`uff`]), plus atomic output ([`atomic`]).

use std::path::Path;

use crate::error::{Error, Result};
use crate::frf::{Frf, Quantity};

pub mod atomic;

pub use atomic::write_atomic;

/// How to interpret a file when its header does not say.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// Quantity to assume (`--quantity`).
    pub quantity: Option<Quantity>,
    /// Unit text to assume (`--unit`), e.g. `g/N`.
    pub unit: Option<String>,
}

/// Read every dataset of a CSV or UFF58 file (format detected from content and extension).
/// Values are converted to SI; the quantity is what the file holds.
pub fn load_all(path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    let _ = options;
    Err(Error::Usage(format!(
        "{}: loaders are not built yet",
        path.display()
    )))
}

/// Read one dataset (`dataset`: 0-based index; None: the only or first FRF dataset).
pub fn load(path: &Path, dataset: Option<usize>, options: &LoadOptions) -> Result<Frf> {
    let mut all = load_all(path, options)?;
    let n = all.len();
    match dataset {
        Some(i) if i < n => Ok(all.swap_remove(i)),
        Some(i) => Err(Error::Usage(format!(
            "{}: dataset {i} out of range (the file has {n} dataset{}, 0..{})",
            path.display(),
            if n == 1 { "" } else { "s" },
            n.saturating_sub(1)
        ))),
        None => all
            .into_iter()
            .next()
            .ok_or_else(|| Error::Input(format!("{}: no datasets", path.display()))),
    }
}
