//! PLACEHOLDER: the `simulate` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit simulate` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit simulate` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit simulate` is not built yet".into()))
}
