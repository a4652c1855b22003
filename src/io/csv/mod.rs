//! Delimited text FRF files (test-rig and FE exports) and the canonical CSV.
//!
//! Reading: delimiter `,` `;` tab or whitespace, detected from the first data
//! line; decimal comma when the delimiter is `;` (or tab); comment lines
//! `#`, `%`, `//` (a comment may carry `key=value` pairs, as the canonical
//! `# quantity=mobility unit=m/(N s)` line does); a preamble of `key: value` /
//! `key;value` lines before the header row (kept in `metadata.labels`).
//! Columns are found by header name (case-insensitive, units in `[...]` or
//! `(...)`): frequency, `re`/`im`, magnitude with phase, level (dB) with
//! phase, coherence, or one column of complex numbers (`a+bj`, `a+bi`,
//! `(a+bj)`).
//!
//! Values are converted to SI: `Y = scale·(re + i im)`,
//! `Y = scale·|Y| e^{iφ}`, `|Y| = ref·10^{L/20}` (dB re `ref`).
//!
//! The canonical CSV written by [`write_canonical`] is
//! `# quantity=<q> unit=<SI unit>`, then `frequency_hz,re,im[,coherence]`,
//! then one line per frequency with every f64 written in its shortest
//! round-trip form.
//!
//! The reader runs in stages, each a function with a typed result:
//! `lex::lex` (lines, comments, first data line → [`Dialect`]),
//! `layout::header` and `layout::columns` (header row,
//! units row, column roles → [`Layout`]), the preamble (`key: value` lines and
//! comment pairs → labels, quantity, unit, `f0`/`df`),
//! `quantity::resolve` (quantity and unit → factor to SI), then
//! `rows::read` (numbers → values, checked with their line numbers).
//! [`detect`] runs the first stages alone, for a caller that wants to show
//! what was detected.

use std::path::Path;

use super::LoadOptions;
use crate::error::{Error, Result};
use crate::frf::{Frf, FrfMetadata};

mod layout;
mod lex;
mod number;
mod preamble;
mod quantity;
mod rows;
mod write;

pub use layout::{ColumnGroup, FrequencyColumn, Layout, Values};
pub use lex::{Delimiter, Dialect};
pub use number::{fast_f64, parse_complex};
pub use quantity::Resolved;
pub use write::{to_canonical_string, write_canonical};

use lex::decode;
use preamble::Preamble;
use quantity::FileShape;

/// What the reader detects in a delimited file before it reads the rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Detected {
    /// Delimiter, decimal comma, first data line, column count.
    pub dialect: Dialect,
    /// Header, frequency column, column groups.
    pub layout: Layout,
}

/// The dialect and column layout of CSV bytes (the stages before the rows),
/// with the errors the full reader gives for them.
pub fn detect(bytes: &[u8], path: &Path) -> Result<Detected> {
    let text = decode(bytes);
    let lexed = lex::lex(&text, path)?;
    let header = layout::header(&lexed, path)?;
    let layout = layout::columns(header.as_ref(), &lexed, path)?;
    Ok(Detected {
        dialect: lexed.dialect,
        layout,
    })
}

/// Read a CSV file. See [`parse`].
pub fn read(path: &Path, options: &LoadOptions) -> Result<Frf> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes, path, options)
}

/// Parse CSV bytes (`path` names the file in messages and metadata).
pub fn parse(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Frf> {
    parse_with_grid(bytes, path, options, None)
}

/// Parse CSV bytes; a file with a single column of complex values and no
/// frequency column gets the grid `f_k = start + k·step` from `grid`
/// (`(start_hz, step_hz)`), or from `f0=`/`df=` keys in its comments/preamble.
pub fn parse_with_grid(
    bytes: &[u8],
    path: &Path,
    options: &LoadOptions,
    grid: Option<(f64, f64)>,
) -> Result<Frf> {
    let mut all = parse_all_with_grid(bytes, path, options, grid)?;
    Ok(all.swap_remove(0))
}

/// Every dataset of CSV bytes, one per column group of the layout, in
/// column order; see [`parse_with_grid`] for `grid`.
fn parse_all_with_grid(
    bytes: &[u8],
    path: &Path,
    options: &LoadOptions,
    grid: Option<(f64, f64)>,
) -> Result<Vec<Frf>> {
    let text = decode(bytes);
    let lexed = lex::lex(&text, path)?;
    let dialect = lexed.dialect;
    let header = layout::header(&lexed, path)?;
    let n_pre = lexed.text_lines.len()
        - usize::from(header.is_some())
        - usize::from(header.as_ref().is_some_and(|h| h.units_row));
    let pre = Preamble::collect(&lexed.comments, &lexed.text_lines[..n_pre], path)?;
    let layout = layout::columns(header.as_ref(), &lexed, path)?;
    let shape = FileShape {
        headerless: header.is_none(),
        columns: dialect.columns,
        has_frequency: layout.frequency.is_some(),
        grid_given: grid.is_some(),
    };
    let mut resolved = Vec::with_capacity(layout.groups.len());
    for group in &layout.groups {
        let columns = quantity::column_units(header.as_ref(), group, path)?;
        resolved.push(quantity::resolve(
            columns,
            group.values,
            &pre,
            options,
            shape,
            path,
        )?);
    }
    let mut rows = rows::read(lexed.data, dialect, &layout, &resolved, path)?;
    let grid_warning = match layout.frequency {
        None => Some(rows.set_grid(grid, &pre, dialect.first_data_line, path)?),
        Some(_) => None,
    };
    let truncated = lex::unterminated_last_line(&text);
    if rows.frequency_hz.is_empty() {
        return Err(Error::parse(
            path,
            Some(dialect.first_data_line),
            "no data rows",
        ));
    }

    let mut labels = pre.labels;
    labels.insert("delimiter".into(), dialect.delimiter.name().into());
    if dialect.decimal_comma {
        labels.insert("decimal".into(), "comma".into());
    }
    if let Some(h) = &header {
        labels.insert(
            "header".into(),
            format!(
                "line {}: {}",
                h.line,
                h.fields
                    .iter()
                    .map(|f| f.text.as_str())
                    .collect::<Vec<_>>()
                    .join(" | ")
            ),
        );
    }
    labels.insert("kind".into(), "frf".into());
    let mut out = Vec::with_capacity(layout.groups.len());
    let n_groups = layout.groups.len();
    for (index, ((group, values), res)) in layout
        .groups
        .iter()
        .zip(rows.groups)
        .zip(resolved)
        .enumerate()
    {
        let mut warnings = layout.warnings.clone();
        warnings.extend(res.warnings);
        warnings.extend(grid_warning.clone());
        warnings.extend(values.warnings(res.quantity));
        warnings.extend(truncated.clone());
        let mut labels = labels.clone();
        labels.insert("columns".into(), group.values.describe().into());
        let frequency_hz = if index + 1 == n_groups {
            std::mem::take(&mut rows.frequency_hz)
        } else {
            rows.frequency_hz.clone()
        };
        let mut frf = Frf::with_parts(
            frequency_hz,
            values.values,
            res.quantity,
            values.coherence,
            FrfMetadata {
                source_path: Some(path.display().to_string()),
                format: "csv".into(),
                dataset_index: Some(index),
                original_unit: Some(res.unit_text),
                labels,
                warnings,
                ..FrfMetadata::default()
            },
        )?;
        if let Some(w) = super::zero_value_warning(&frf, |_| values.first_zero_line) {
            frf.metadata_mut().warnings.push(w);
        }
        frf.metadata_mut().warnings.dedup();
        out.push(frf);
    }
    Ok(out)
}

/// The first `n` characters of `s`, with `…` when cut.
fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let t: String = s.chars().take(n).collect();
        format!("{t}…")
    }
}
