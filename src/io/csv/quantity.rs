//! Quantity and unit resolution: the unit and quantity a column group's
//! header gives (`re [m/(N s)]`, `Mobility magnitude`, `Level [dB re 1 m/s/N]`),
//! else the preamble's (`unit: g/N`, `# quantity=accelerance`), else the
//! options' (which override the file, with a warning), else mobility in SI
//! with a warning. The result is the factor to SI and, for levels, the dB
//! reference.

use std::path::Path;

use super::layout::{ColumnGroup, Header, Values};
use super::preamble::Preamble;
use crate::error::{Error, Result};
use crate::frf::Quantity;
use crate::io::{units, LoadOptions};

/// Quantity words in a column name or a `quantity` value: the quantity and
/// the word as written (lower case).
pub(super) fn quantity_word(tokens: &[String]) -> Option<(Quantity, String)> {
    for t in tokens {
        let q = match t.as_str() {
            "mobility" | "admittance" | "velocity" => Quantity::Mobility,
            "accelerance" | "inertance" | "acceleration" => Quantity::Accelerance,
            "receptance" | "compliance" | "displacement" | "dynamic_compliance" => {
                Quantity::Receptance
            }
            _ => continue,
        };
        return Some((q, t.clone()));
    }
    None
}

/// The quantity names a file may give (`quantity=...`), for messages.
pub(super) const KNOWN_QUANTITIES: &str = "mobility (velocity, admittance), accelerance (acceleration, inertance), receptance (displacement, compliance)";

/// What the header of a column group says about its unit and quantity.
#[derive(Debug, Clone, Default)]
pub(super) struct ColumnUnits {
    /// The unit text and the header line.
    pub unit: Option<(String, usize)>,
    /// The quantity and the word the file uses for it.
    pub quantity: Option<(Quantity, String)>,
    /// The SI reference of a level column (`dB re 1 m/(N s)`); None: 1 unit of the values.
    pub db_ref: Option<f64>,
}

/// The unit and quantity in the header of a group's value columns; an error
/// for an unknown dB reference unit or value columns whose units differ.
pub(super) fn column_units(
    header: Option<&Header>,
    group: &ColumnGroup,
    path: &Path,
) -> Result<ColumnUnits> {
    let mut out = ColumnUnits::default();
    let Some(header) = header else {
        return Ok(out);
    };
    let hl = header.line;
    let hf = &header.fields;
    let perr = |e: Error| Error::parse(path, Some(hl), e.to_string());
    for c in group.values.unit_columns() {
        if let Some(q) = quantity_word(&hf[c].tokens) {
            out.quantity = Some(q);
        }
        let unit = match &hf[c].unit {
            Some(u) => u.trim().to_string(),
            None => continue,
        };
        if let Values::DbPhase { .. } = group.values {
            // `dB`, `dB re 1 m/(N s)`, `dB re m/s/N`
            let rest = match unit.get(..2) {
                Some(p) if p.eq_ignore_ascii_case("db") => unit[2..].trim(),
                _ => unit.as_str(),
            };
            let rest = rest
                .strip_prefix("re ")
                .or_else(|| rest.strip_prefix("re"))
                .unwrap_or(rest)
                .trim();
            if !rest.is_empty() {
                let (q, s) = units::parse_frf_unit(rest).map_err(perr)?;
                out.db_ref = Some(s);
                out.quantity = Some((q, q.name().to_string()));
                out.unit = Some((rest.to_string(), hl));
            }
            continue;
        }
        match &out.unit {
            Some((u0, _)) if u0 != &unit => {
                let a = units::parse_frf_unit(u0).map_err(perr)?;
                let b = units::parse_frf_unit(&unit).map_err(perr)?;
                if a != b {
                    return Err(Error::parse(
                        path,
                        Some(hl),
                        format!("ambiguous columns: units `{u0}` and `{unit}` differ"),
                    ));
                }
            }
            Some(_) => {}
            None => out.unit = Some((unit, hl)),
        }
    }
    Ok(out)
}

/// What the default-quantity warning says about the file: whether it has a
/// header, its column count, whether it has a frequency column and whether a
/// grid was given.
#[derive(Debug, Clone, Copy)]
pub(super) struct FileShape {
    /// True when the file has no header row.
    pub headerless: bool,
    /// Number of columns.
    pub columns: usize,
    /// True when the file has a frequency column.
    pub has_frequency: bool,
    /// True when the caller gave the frequency grid.
    pub grid_given: bool,
}

/// The quantity of a column group's values and their factor to SI.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The quantity of the values.
    pub quantity: Quantity,
    /// Factor from the file's unit to SI.
    pub scale: f64,
    /// The SI value of 0 dB for a level column (`|Y| = db_ref·10^{L/20}`).
    pub db_ref: f64,
    /// The unit as the file (or the options) wrote it (`dB re 1 …` for levels).
    pub unit_text: String,
    /// What was assumed or overridden.
    pub warnings: Vec<String>,
}

/// Resolve the quantity and unit of a group: its header's, else the
/// preamble's; the options override both (with a warning); with none, the
/// values are mobility in SI (with a warning). Errors: an unknown unit (named
/// with its line), a vague `Quantity:` preamble value with nothing to decide,
/// an option unit that contradicts the option quantity.
pub(super) fn resolve(
    columns: ColumnUnits,
    values: Values,
    pre: &Preamble,
    options: &LoadOptions,
    shape: FileShape,
    path: &Path,
) -> Result<Resolved> {
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let mut warnings = Vec::new();
    let ColumnUnits {
        unit: mut file_unit,
        quantity: mut file_quantity,
        db_ref,
    } = columns;
    if file_unit.is_none() {
        if let Some((u, l)) = &pre.unit {
            file_unit = Some((u.clone(), *l));
        }
    }
    if file_quantity.is_none() {
        file_quantity = pre.quantity.clone().map(|(q, text, _)| (q, text));
    }
    let file_parsed = match &file_unit {
        Some((u, l)) => Some(units::parse_frf_unit(u).map_err(|e| perr(*l, e.to_string()))?),
        None => None,
    };
    if let Some((v, l)) = &pre.vague_quantity {
        if file_quantity.is_none()
            && file_parsed.is_none()
            && options.unit.is_none()
            && options.quantity.is_none()
        {
            return Err(perr(
                *l,
                format!(
                    "unknown quantity `{v}` (known: {KNOWN_QUANTITIES}) and no unit to decide it: give the unit in the header or the quantity or unit to assume"
                ),
            ));
        }
        warnings.push(format!(
            "line {l}: quantity `{v}` names no known quantity; ignored ({} decides)",
            if file_parsed.is_some() {
                "the file's unit"
            } else if file_quantity.is_some() {
                "the file's other quantity line"
            } else {
                "the quantity or unit given"
            }
        ));
    }
    if let (Some((q, _)), Some((fq, said))) = (file_parsed, &file_quantity) {
        if q != *fq {
            let named = if said.eq_ignore_ascii_case(fq.name()) {
                format!("`{said}`")
            } else {
                format!("`{said}` ({fq})")
            };
            warnings.push(format!(
                "the file names the quantity {named} but its unit `{}` is {} {q} unit; the unit wins",
                file_unit.as_ref().map(|u| u.0.as_str()).unwrap_or(""),
                units::article(q.name())
            ));
        }
    }
    let file_quantity = file_quantity.map(|(q, _)| q);
    let opt_parsed = options.parsed_unit()?;
    let (quantity, scale, unit_text): (Quantity, f64, String) = if let Some((q, s)) = opt_parsed {
        let u = options.unit.clone().unwrap_or_default();
        if let (Some((fq, fs)), Some((fu, _))) = (file_parsed, &file_unit) {
            if (fq, fs) != (q, s) {
                warnings.push(format!(
                    "the unit `{u}` given overrides the file's unit `{fu}`"
                ));
            }
        }
        (q, s, u)
    } else if let Some(q) = options.quantity {
        match (file_parsed, &file_unit) {
            (Some((fq, fs)), Some((fu, _))) if fq == q => (q, fs, fu.clone()),
            (Some(_), Some((fu, _))) => {
                warnings.push(format!(
                    "the quantity {q} given overrides the file's unit `{fu}`; values read in {}",
                    q.si_unit()
                ));
                (q, 1.0, q.si_unit().to_string())
            }
            _ => (q, 1.0, q.si_unit().to_string()),
        }
    } else if let (Some((q, s)), Some((u, _))) = (file_parsed, &file_unit) {
        (q, s, u.clone())
    } else if let Some(q) = file_quantity {
        warnings.push(format!(
            "no unit given: {q} values read in SI ({})",
            q.si_unit()
        ));
        (q, 1.0, q.si_unit().to_string())
    } else {
        warnings.push(default_quantity_warning(values, shape));
        (
            Quantity::Mobility,
            1.0,
            Quantity::Mobility.si_unit().to_string(),
        )
    };
    // level reference: given in the dB column unit, else 1 unit of the values
    let db_ref = match (opt_parsed, db_ref) {
        (Some((_, s)), _) => s,
        (None, Some(r)) => r,
        (None, None) => scale,
    };
    let unit_text = if matches!(values, Values::DbPhase { .. }) {
        let t = unit_text.trim();
        if t.starts_with(|c: char| c.is_ascii_digit()) {
            format!("dB re {t}")
        } else {
            format!("dB re 1 {t}")
        }
    } else {
        unit_text
    };
    Ok(Resolved {
        quantity,
        scale,
        db_ref,
        unit_text,
        warnings,
    })
}

/// The warning for values read as mobility in SI because nothing gave the
/// quantity or unit: what the columns were read as.
fn default_quantity_warning(values: Values, shape: FileShape) -> String {
    let what = match values {
        Values::ReIm { .. } => "frequency, real, imaginary",
        Values::Complex { .. } if !shape.has_frequency => "",
        Values::Complex { .. } => "frequency, complex value",
        Values::MagPhase { .. } => "frequency, magnitude, phase",
        Values::DbPhase { .. } => "frequency, level, phase",
    };
    let ncol = shape.columns;
    if what.is_empty() {
        format!(
            "headerless 1-column file read as one column of complex mobility values in m/(N s), frequencies from {} (no quantity or unit given; give the quantity or unit to assume)",
            if shape.grid_given { "the given grid" } else { "f0/df" }
        )
    } else if shape.headerless {
        format!(
            "headerless {ncol}-column file read as {what} mobility in m/(N s) (no quantity or unit given; give the quantity or unit to assume)"
        )
    } else {
        format!(
            "no quantity or unit in the header: {what} read as mobility in m/(N s) (give the quantity or unit to assume)"
        )
    }
}
