//! PLACEHOLDER: the `resonances` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit resonances` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit resonances` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit resonances` is not built yet".into()))
}
