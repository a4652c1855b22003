//! PLACEHOLDER: the `modes` subcommand, to be built.

use crate::error::{Error, Result};

/// Arguments of `tyrefit modes` (placeholder).
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Run `tyrefit modes` (placeholder).
pub fn run(_args: &Args) -> Result<()> {
    Err(Error::Usage("`tyrefit modes` is not built yet".into()))
}
