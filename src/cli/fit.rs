//! PLACEHOLDER: the `fit` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit fit` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit fit` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit fit` is not built yet".into()))
}
