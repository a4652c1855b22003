//! `tyrefit schema [fit|params|summary]`: print the JSON Schema (draft
//! 2020-12) of an output document; without a name, an object holding all three.

use super::Result;
use tyrefit::report::schema::{schema, SCHEMA_NAMES};

/// Arguments of `tyrefit schema`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which document: `fit` (fit.json), `params` (what simulate reads back) or
    /// `summary` (batch summary.json). Omitted: all three, keyed by name.
    #[arg(value_parser = ["fit", "params", "summary"])]
    pub document: Option<String>,
}

/// The text `tyrefit schema` prints.
pub fn schema_text(args: &Args) -> Result<String> {
    let value = match &args.document {
        Some(name) => schema(name)?,
        None => {
            let mut all = serde_json::Map::new();
            for n in SCHEMA_NAMES {
                all.insert(n.to_string(), schema(n)?);
            }
            serde_json::Value::Object(all)
        }
    };
    Ok(serde_json::to_string_pretty(&value).expect("schema serialises"))
}

/// Run `tyrefit schema`.
pub fn run(args: &Args) -> Result<()> {
    super::print_stdout(&format!("{}\n", schema_text(args)?))
}
