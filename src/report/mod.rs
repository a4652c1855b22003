//! Outputs: the fit JSON document ([`document`]) and, to be built, the
//! curves CSV, HTML report and SVG plots.

pub mod document;

pub use document::{FitDocument, SourceInfo, ToolInfo};
