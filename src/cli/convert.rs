//! PLACEHOLDER: the `convert` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit convert` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit convert` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit convert` is not built yet".into()))
}
