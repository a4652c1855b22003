//! PLACEHOLDER: the `fe` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit fe` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit fe` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit fe` is not built yet".into()))
}
