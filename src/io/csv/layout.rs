//! Layout: the header row (names with units in `[...]`/`(...)`, or a row of
//! units under the names), each column's role (frequency, real/imaginary
//! part, magnitude, level, phase, coherence, complex values), and from the
//! roles the [`Layout`]: the frequency column and the column group that
//! holds the values.

use std::path::Path;

use super::lex::{split_text_line, Lexed};
use super::number::parse_complex;
use crate::error::{Error, Result};
use crate::io::units;

/// One header field: lower-case name tokens and unit text.
#[derive(Debug, Clone)]
pub(super) struct HeaderField {
    /// The field as written (with a units-row unit appended as `[unit]`).
    pub text: String,
    /// Lower-case name tokens.
    pub tokens: Vec<String>,
    /// The unit text in brackets, if any.
    pub unit: Option<String>,
}

fn split_name_unit(field: &str) -> (String, Option<String>) {
    let f = field.trim().trim_matches('"').trim();
    let close = match f.chars().last() {
        Some(']') => Some(('[', ']')),
        Some(')') => Some(('(', ')')),
        _ => None,
    };
    if let Some((open, close)) = close {
        let chars: Vec<(usize, char)> = f.char_indices().collect();
        let mut depth = 0;
        for &(pos, c) in chars.iter().rev() {
            if c == close {
                depth += 1;
            } else if c == open {
                depth -= 1;
                if depth == 0 {
                    let name = f[..pos].trim().to_string();
                    let unit = f[pos + open.len_utf8()..f.len() - close.len_utf8()]
                        .trim()
                        .to_string();
                    return (name, Some(unit));
                }
            }
        }
    }
    (f.to_string(), None)
}

pub(super) fn tokens_of(name: &str) -> Vec<String> {
    name.to_lowercase()
        .split(|c: char| !(c.is_alphanumeric() || c == '²'))
        .filter(|t| !t.is_empty())
        .map(str::to_string)
        .collect()
}

/// Quantity symbols and words that may appear in brackets instead of a unit (`Re(Y)`).
fn is_quantity_symbol(s: &str) -> bool {
    matches!(
        s.trim().to_lowercase().as_str(),
        "y" | "h"
            | "a"
            | "frf"
            | "h1"
            | "h2"
            | "mobility"
            | "accelerance"
            | "receptance"
            | "inertance"
    )
}

/// What a header column holds.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Role {
    Freq,
    Re,
    Im,
    Mag,
    Phase,
    Level,
    Coherence,
    Other,
}

fn role_of(f: &HeaderField) -> Role {
    let has = |list: &[&str]| f.tokens.iter().any(|t| list.contains(&t.as_str()));
    if let Some(u) = &f.unit {
        if u.trim().to_lowercase().starts_with("db") {
            return Role::Level;
        }
    }
    if has(&["coherence", "coh", "gamma2", "γ²", "coh2", "cohere"]) {
        Role::Coherence
    } else if has(&["phase", "phi", "arg", "angle", "ph", "pha"]) {
        Role::Phase
    } else if has(&["re", "real"]) {
        Role::Re
    } else if has(&["im", "imag", "imaginary"]) {
        Role::Im
    } else if has(&[
        "mag",
        "magnitude",
        "abs",
        "amplitude",
        "amp",
        "modulus",
        "mod",
    ]) {
        Role::Mag
    } else if has(&["db", "level", "lvl"]) {
        Role::Level
    } else if has(&[
        "f",
        "freq",
        "frequency",
        "frequencies",
        "frequenz",
        "fréquence",
        "frecuencia",
        "hz",
        "fhz",
        "khz",
    ]) {
        Role::Freq
    } else {
        Role::Other
    }
}

/// Phase in radians when the column says so (unit or name), else degrees.
fn phase_is_rad(f: &HeaderField) -> Result<bool> {
    let name_rad = f.tokens.iter().any(|t| t == "rad" || t == "radians");
    match &f.unit {
        Some(u) => match u.trim().to_lowercase().as_str() {
            "rad" | "radian" | "radians" => Ok(true),
            "deg" | "°" | "degree" | "degrees" | "grad" => Ok(false),
            _ => Err(Error::UnknownUnit(u.clone())),
        },
        None => Ok(name_rad),
    }
}

fn strip_brackets(cell: &str) -> &str {
    let t = cell.trim().trim_matches('"').trim();
    let t = t
        .strip_prefix('[')
        .and_then(|x| x.strip_suffix(']'))
        .or_else(|| t.strip_prefix('(').and_then(|x| x.strip_suffix(')')))
        .unwrap_or(t);
    t.trim()
}

/// A cell of a units row: empty, `-`, a unit, a frequency unit, an angle unit or dB.
fn is_unit_cell(cell: &str) -> bool {
    let t = strip_brackets(cell);
    let l = t.to_lowercase();
    t.is_empty()
        || matches!(
            l.as_str(),
            "-" | "deg" | "°" | "rad" | "degree" | "degrees" | "1"
        )
        || l.starts_with("db")
        || units::parse_frequency_unit(t).is_ok()
        || units::parse_dims(t).is_ok()
}

/// The header row of a file: its line, its fields, and whether a row of units
/// under the names was merged into them.
#[derive(Debug, Clone)]
pub(super) struct Header {
    /// The line of the names.
    pub line: usize,
    /// One field per data column.
    pub fields: Vec<HeaderField>,
    /// True when the line after the names is a row of units.
    pub units_row: bool,
}

/// The header of a file: the last text line before the data when it has as
/// many fields as the data (with a row of units under the names merged in);
/// None when there is none. A last text line that looks like a header with
/// another column count is an error naming both lines.
pub(super) fn header(lexed: &Lexed, path: &Path) -> Result<Option<Header>> {
    let text_lines = &lexed.text_lines;
    let Some(&(last_l, hline)) = text_lines.last() else {
        return Ok(None);
    };
    let d = lexed.dialect;
    let ncol = d.columns;
    let mut hl = last_l;
    let mut raw_fields = split_text_line(hline, d.delimiter);
    let mut units_row = false;
    // a row of units under the names (`Frequency,Real,Imag` then `Hz,m/(N s),m/(N s)`)
    if raw_fields.len() == ncol
        && text_lines.len() >= 2
        && raw_fields.iter().all(|f| is_unit_cell(f))
    {
        let (pl, prev) = text_lines[text_lines.len() - 2];
        let names = split_text_line(prev, d.delimiter);
        if names.len() == ncol {
            raw_fields = names
                .iter()
                .zip(&raw_fields)
                .map(|(n, u)| {
                    let u = strip_brackets(u);
                    if u.is_empty() {
                        n.clone()
                    } else {
                        format!("{n} [{u}]")
                    }
                })
                .collect();
            units_row = true;
            hl = pl;
        }
    }
    if raw_fields.len() == ncol {
        let fields = raw_fields
            .into_iter()
            .map(|rf| {
                let (name, mut unit) = split_name_unit(&rf);
                let mut tokens = tokens_of(&name);
                if let Some(u) = &unit {
                    if is_quantity_symbol(u) {
                        tokens.extend(tokens_of(u));
                        unit = None;
                    }
                }
                HeaderField {
                    text: rf,
                    tokens,
                    unit,
                }
            })
            .collect();
        return Ok(Some(Header {
            line: hl,
            fields,
            units_row,
        }));
    }
    let looks_like_header = raw_fields.len() >= 2
        && !hline.contains(':')
        && !hline.contains('=')
        && raw_fields
            .iter()
            .filter(|rf| {
                let (name, unit) = split_name_unit(rf);
                let h = HeaderField {
                    text: (*rf).clone(),
                    tokens: tokens_of(&name),
                    unit,
                };
                role_of(&h) != Role::Other
            })
            .count()
            >= 2;
    if looks_like_header {
        return Err(Error::parse(
            path,
            Some(hl),
            format!(
                "header has {} columns but the data (line {}) has {} ({} delimited)",
                raw_fields.len(),
                d.first_data_line,
                ncol,
                d.delimiter.name()
            ),
        ));
    }
    Ok(None)
}

/// How the complex values of a column group are spread over its columns
/// (0-based column indices).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Values {
    /// `Y = re + i im`.
    ReIm {
        /// The real-part column.
        re: usize,
        /// The imaginary-part column.
        im: usize,
    },
    /// `Y = |Y| e^{iφ}`.
    MagPhase {
        /// The magnitude column.
        mag: usize,
        /// The phase column.
        phase: usize,
        /// True when the phase is in radians (else degrees).
        rad: bool,
    },
    /// `|Y| = ref·10^{L/20}`, phase φ.
    DbPhase {
        /// The level (dB) column.
        db: usize,
        /// The phase column.
        phase: usize,
        /// True when the phase is in radians (else degrees).
        rad: bool,
    },
    /// One column of complex numbers (`a+bj`).
    Complex {
        /// The column.
        col: usize,
    },
}

impl Values {
    /// The columns whose header may give the unit and quantity of the values.
    pub(super) fn unit_columns(self) -> Vec<usize> {
        match self {
            Values::ReIm { re, im } => vec![re, im],
            Values::MagPhase { mag, .. } => vec![mag],
            Values::DbPhase { db, .. } => vec![db],
            Values::Complex { col } => vec![col],
        }
    }

    /// The representation's name in `labels["columns"]`.
    pub fn describe(self) -> &'static str {
        match self {
            Values::ReIm { .. } => "re/im",
            Values::MagPhase { rad: false, .. } => "magnitude/phase (deg)",
            Values::MagPhase { rad: true, .. } => "magnitude/phase (rad)",
            Values::DbPhase { rad: false, .. } => "level (dB)/phase (deg)",
            Values::DbPhase { rad: true, .. } => "level (dB)/phase (rad)",
            Values::Complex { .. } => "complex",
        }
    }
}

/// One FRF's columns: its values and, when present, its coherence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnGroup {
    /// How the values are spread over the columns.
    pub values: Values,
    /// The coherence column (0-based).
    pub coherence: Option<usize>,
}

/// The frequency column and its unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrequencyColumn {
    /// The column (0-based).
    pub column: usize,
    /// Factor from the column's unit to Hz (`kHz`: 1000).
    pub scale_to_hz: f64,
}

/// The column layout of a delimited file.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The line of the header row (None: a headerless file read by column count).
    pub header_line: Option<usize>,
    /// The header fields as written (empty when headerless).
    pub header: Vec<String>,
    /// True when a row of units under the names was merged into the header.
    pub units_row: bool,
    /// The frequency column; None when the grid comes from `f0`/`df` or is given.
    pub frequency: Option<FrequencyColumn>,
    /// The column groups of the values, one FRF each.
    pub groups: Vec<ColumnGroup>,
    /// Columns ignored and why, in column order.
    pub warnings: Vec<String>,
}

/// True when the first data line's field `i` is a complex number (not a real).
fn first_is_complex(lexed: &Lexed, i: usize) -> bool {
    let f = lexed.first_fields[i];
    let f = if lexed.dialect.decimal_comma {
        f.replace(',', ".")
    } else {
        f.to_string()
    };
    f.parse::<f64>().is_err() && parse_complex(&f).is_some()
}

/// The layout of a file from its header (see [`header`]) or, without one,
/// from its column count: 3 columns are frequency, real, imaginary; 2 with a
/// complex second are frequency and complex values; 1 complex column has its
/// grid from `f0`/`df`. Ambiguous or missing columns are errors naming the
/// header line.
pub(super) fn columns(header: Option<&Header>, lexed: &Lexed, path: &Path) -> Result<Layout> {
    match header {
        Some(h) => from_header(h, lexed, path),
        None => headerless(lexed, path),
    }
}

fn headerless(lexed: &Lexed, path: &Path) -> Result<Layout> {
    let d = lexed.dialect;
    let ncol = d.columns;
    let complex_cols: Vec<usize> = (0..ncol).filter(|&i| first_is_complex(lexed, i)).collect();
    let (frequency, values) = match (ncol, complex_cols.as_slice()) {
        (3, []) => (Some(0), Values::ReIm { re: 1, im: 2 }),
        (2, [1]) => (Some(0), Values::Complex { col: 1 }),
        (1, [0]) => (None, Values::Complex { col: 0 }),
        _ => {
            return Err(Error::parse(
                path,
                Some(d.first_data_line),
                format!(
                    "no header row and {ncol} {} column{}: add a header naming the columns (e.g. `frequency_hz,re,im`); only a 3-column file (frequency, real, imaginary) or a frequency + complex column is read without one",
                    d.delimiter.name(),
                    if ncol == 1 { "" } else { "s" }
                ),
            ))
        }
    };
    Ok(Layout {
        header_line: None,
        header: Vec::new(),
        units_row: false,
        frequency: frequency.map(|column| FrequencyColumn {
            column,
            scale_to_hz: 1.0,
        }),
        groups: vec![ColumnGroup {
            values,
            coherence: None,
        }],
        warnings: Vec::new(),
    })
}

fn from_header(h: &Header, lexed: &Lexed, path: &Path) -> Result<Layout> {
    let hl = h.line;
    let hf = &h.fields;
    let perr = |msg: String| Error::parse(path, Some(hl), msg);
    let roles: Vec<Role> = hf.iter().map(role_of).collect();
    let find = |r: Role| -> Result<Option<usize>> {
        let idx: Vec<usize> = (0..roles.len()).filter(|&i| roles[i] == r).collect();
        match idx.len() {
            0 => Ok(None),
            1 => Ok(Some(idx[0])),
            _ => Err(perr(
                format!(
                    "ambiguous columns: {} look like {:?} (`{}`); keep one",
                    idx.len(),
                    r,
                    idx.iter()
                        .map(|&i| hf[i].text.as_str())
                        .collect::<Vec<_>>()
                        .join("`, `")
                )
                .replace("Freq", "frequency")
                .replace("Re ", "real part ")
                .replace("Im ", "imaginary part "),
            )),
        }
    };
    let fc = find(Role::Freq)?;
    let re = find(Role::Re)?;
    let im = find(Role::Im)?;
    let mag = find(Role::Mag)?;
    let ph = find(Role::Phase)?;
    let lv = find(Role::Level)?;
    let coherence = find(Role::Coherence)?;
    let fc = fc.ok_or_else(|| {
        perr(format!(
            "no frequency column (expected a header named f, freq, frequency or Hz; found `{}`)",
            hf.iter()
                .map(|h| h.text.as_str())
                .collect::<Vec<_>>()
                .join("`, `")
        ))
    })?;
    let scale_to_hz = if let Some(u) = &hf[fc].unit {
        units::parse_frequency_unit(u).map_err(|e| perr(e.to_string()))?
    } else if hf[fc].tokens.iter().any(|t| t == "khz") {
        1e3
    } else {
        1.0
    };
    let reps = [re.is_some() || im.is_some(), mag.is_some(), lv.is_some()];
    if reps.iter().filter(|&&b| b).count() > 1 {
        return Err(perr(
            "ambiguous columns: more than one of re/im, magnitude and level (dB) present; keep one representation".into(),
        ));
    }
    let others: Vec<usize> = (0..roles.len())
        .filter(|&i| roles[i] == Role::Other)
        .collect();
    let values = if re.is_some() || im.is_some() {
        match (re, im) {
            (Some(re), Some(im)) => Values::ReIm { re, im },
            (Some(_), None) => {
                return Err(perr(
                    "missing column: a real-part column but no imaginary part (`im`/`imag`)".into(),
                ))
            }
            _ => {
                return Err(perr(
                    "missing column: an imaginary-part column but no real part (`re`/`real`)"
                        .into(),
                ))
            }
        }
    } else if let Some(mag) = mag {
        let phase =
            ph.ok_or_else(|| perr("missing column: magnitude but no phase column".into()))?;
        Values::MagPhase {
            mag,
            phase,
            rad: phase_is_rad(&hf[phase]).map_err(|e| perr(e.to_string()))?,
        }
    } else if let Some(db) = lv {
        let phase =
            ph.ok_or_else(|| perr("missing column: level (dB) but no phase column".into()))?;
        Values::DbPhase {
            db,
            phase,
            rad: phase_is_rad(&hf[phase]).map_err(|e| perr(e.to_string()))?,
        }
    } else {
        let cands: Vec<usize> = others
            .iter()
            .copied()
            .filter(|&i| first_is_complex(lexed, i))
            .collect();
        match cands.len() {
            1 => Values::Complex { col: cands[0] },
            0 => {
                return Err(perr(format!(
                    "missing columns: no re/im, magnitude/phase, level/phase or complex-valued column (found `{}`)",
                    hf.iter().map(|h| h.text.as_str()).collect::<Vec<_>>().join("`, `")
                )))
            }
            _ => {
                return Err(perr(
                    "ambiguous columns: more than one column of complex numbers".into(),
                ))
            }
        }
    };
    let mut warnings = Vec::new();
    for &c in &others {
        if !matches!(values, Values::Complex { col } if col == c) {
            warnings.push(format!(
                "column {} `{}` not recognised; ignored",
                c + 1,
                hf[c].text
            ));
        }
    }
    if ph.is_some() && matches!(values, Values::ReIm { .. } | Values::Complex { .. }) {
        warnings.push("phase column ignored (values come from re/im)".into());
    }
    Ok(Layout {
        header_line: Some(hl),
        header: hf.iter().map(|f| f.text.clone()).collect(),
        units_row: h.units_row,
        frequency: Some(FrequencyColumn {
            column: fc,
            scale_to_hz,
        }),
        groups: vec![ColumnGroup { values, coherence }],
        warnings,
    })
}
