//! PLACEHOLDER: the `schema` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit schema` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit schema` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit schema` is not built yet".into()))
}
