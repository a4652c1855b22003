//! PLACEHOLDER: the `batch` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit batch` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit batch` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit batch` is not built yet".into()))
}
