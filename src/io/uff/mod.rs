//! Universal File Format dataset 58 (function at a node), ASCII `58` and
//! binary `58b`.
//!
//! Record layout (one dataset, between `-1` lines):
//! - `58` or `58b <byte order 1=LE 2=BE> <fp 2=IEEE> <ascii lines> <bytes> ...`
//! - records 1–5: free id lines (kept as labels `id1`..`id5`);
//! - record 6 `2(I5,I10),2(1X,10A1,I10,I4)`: function type, ids, response
//!   entity/node/direction, reference entity/node/direction;
//! - record 7 `3I10,3E13.5`: ordinate type (2 real single, 4 real double,
//!   5 complex single, 6 complex double), point count, spacing (1 even,
//!   0 uneven), abscissa minimum, increment, z value;
//! - records 8–11 `I10,3I5,2(1X,20A1)`: abscissa, ordinate numerator,
//!   ordinate denominator, z axis: specific data type code, unit exponents,
//!   axis label, unit label;
//! - record 12: the data (even: ordinates; uneven: abscissa then ordinate).
//!
//! Even abscissa: `x_i = min + i·increment`. The quantity comes from the
//! axis codes (numerator 8 displacement / 11 velocity / 12 acceleration over
//! 13 force → receptance / mobility / accelerance), else from the unit
//! labels (`(1/N)*(m/s²)`, `g` over `N`, ...).
//!
//! Tolerances: the point count is trusted over padding and over a wrong
//! `n_bytes`; CR/LF and spaces around `-1`; `D` exponents, three-digit
//! exponents, numbers that run together in fixed-width columns, short last
//! data lines; labels decoded as UTF-8 when valid, else Latin-1.
//!
//! Dataset 164 (units) sets the unit system of the datasets that follow it:
//! its length and force factors (file value ÷ factor = SI) convert an
//! ordinate whose unit labels are empty or not understood, where tyrefit
//! would otherwise have to assume SI. Unit labels that are understood win
//! over a 164 that disagrees with them, with a warning.
//!
//! Non-FRF datasets (time response, spectra, PSD, coherence, ...) are read
//! too, with `labels["kind"]` naming what they are (see [`super::is_frf`]).
//! Their abscissa (time in s for a time response) is stored in
//! `frequency_hz`; an ordinate that is a motion (displacement, velocity,
//! acceleration) is converted to SI and given the quantity with that motion
//! in the numerator, anything else (sound pressure, PSD) keeps its values as
//! written with the placeholder quantity `mobility`. A coherence dataset
//! (function type 6) with the same response/reference DOFs and abscissa as
//! an FRF is attached to that FRF as its coherence.
//!
//! The reader runs in stages, one file each: `records` splits the file into
//! datasets between `-1` lines and holds the field readers (fixed columns,
//! Fortran numbers); `read` reads one dataset 58/58b (header records 1–11,
//! data record 12) or a 164 into a raw record; `convert` turns a raw record
//! into an [`Frf`] (quantity and factor to SI, labels, checks on the points)
//! and attaches coherences; `write` writes UFF58 ASCII.

use std::path::Path;

use super::LoadOptions;
use crate::error::{Error, Result};
use crate::frf::Frf;

mod convert;
mod read;
mod records;
mod write;

pub use convert::{data_type_name, function_type_name};
pub use write::{to_uff58_string, write_uff58};

use read::{Raw, Start, UnitSystem};
use records::{is_minus_one, Block, Cursor};

/// Read all datasets of a UFF file; see [`parse`].
pub fn read(path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes, path, options)
}

/// True when the bytes look like a UFF file: the first non-blank line is `-1`.
pub fn looks_like_uff(bytes: &[u8]) -> bool {
    let mut c = Cursor::new(bytes);
    while let Some((_, l)) = c.next_line() {
        if l.trim_ascii().is_empty() {
            continue;
        }
        return is_minus_one(l);
    }
    false
}

/// Parse the bytes of a UFF file into one [`Frf`] per dataset 58/58b (other
/// dataset types are skipped with a warning on the next dataset read).
///
/// Stages: the datasets one by one (`records::next_block`; a 164 sets the
/// unit system of the datasets after it, a 58/58b is read by
/// `read::dataset`), then each raw dataset converted (`convert::to_frf`)
/// and the coherences attached to their FRFs.
pub fn parse(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let mut c = Cursor::new(bytes);
    let mut raws: Vec<Raw> = Vec::new();
    let mut skipped: Vec<String> = Vec::new();
    let mut units: Option<UnitSystem> = None;
    let mut saw_any = false;
    while let Some(block) = records::next_block(&mut c, !saw_any, path)? {
        saw_any = true;
        match block {
            Block::Empty => {}
            Block::Units { start_line, lines } => {
                units = Some(UnitSystem::parse(&lines, start_line, path)?);
            }
            Block::Other { kind, line } => {
                skipped.push(format!("dataset type {kind} at line {line}"));
            }
            Block::Function {
                start_line,
                type_line,
                kind,
                binary,
            } => {
                let start = Start {
                    index: raws.len(),
                    start_line,
                    type_line,
                    kind,
                    binary,
                };
                raws.push(read::dataset(&mut c, &start, units.clone(), path)?);
            }
        }
    }
    if !saw_any {
        return Err(perr(1, "empty file".into()));
    }
    if raws.is_empty() {
        return Err(perr(
            1,
            format!(
                "no dataset 58/58b in the file ({})",
                if skipped.is_empty() {
                    "no datasets".to_string()
                } else {
                    skipped.join(", ")
                }
            ),
        ));
    }
    let mut out = Vec::with_capacity(raws.len());
    for raw in raws {
        out.push(convert::to_frf(raw, path, options, &skipped)?);
    }
    convert::attach_coherence(&mut out);
    Ok(out)
}
