//! PLACEHOLDER: the `inspect` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit inspect` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit inspect` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit inspect` is not built yet".into()))
}
