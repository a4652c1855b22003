//! The preamble: `key: value` / `key;value` lines before the header row and
//! `# key=value` comment pairs, kept as labels; the quantity, unit and
//! frequency grid (`f0=`, `df=`) they may give.

use std::collections::BTreeMap;
use std::path::Path;

use super::layout::tokens_of;
use super::quantity::{quantity_word, KNOWN_QUANTITIES};
use super::truncate;
use crate::error::{Error, Result};
use crate::frf::Quantity;
use crate::io::units;

/// Everything the reader learnt before the data rows.
#[derive(Debug, Default)]
pub(super) struct Preamble {
    /// Every pair as a label (a key given twice keeps both values, one a line).
    pub labels: BTreeMap<String, String>,
    /// The quantity, the text the file gives for it, and its line.
    pub quantity: Option<(Quantity, String, usize)>,
    /// A `# quantity=…` comment value that names no known quantity, and its line
    /// (an error: it is tyrefit's own header syntax).
    pub bad_quantity: Option<(String, usize)>,
    /// A `Quantity: …` preamble value that names no known quantity (vendor metadata
    /// such as `FRF` or `H1`): ignored with a warning when a unit decides, else an error.
    pub vague_quantity: Option<(String, usize)>,
    /// The unit text and its line.
    pub unit: Option<(String, usize)>,
    /// The start of the frequency grid of a file without a frequency column:
    /// the key and value as written, and the line (parsed only when used).
    pub f0: Option<GridKey>,
    /// The step of that grid.
    pub df: Option<GridKey>,
}

/// A `f0=`/`df=` entry as the file writes it.
#[derive(Debug, Clone)]
pub(super) struct GridKey {
    /// The key as written (`f0`, `df_hz`, ...).
    pub key: String,
    /// The value as written.
    pub value: String,
    /// Its line.
    pub line: usize,
}

impl GridKey {
    /// The value in Hz: a number, optionally followed by a frequency unit
    /// (`20`, `20Hz`, `0.5 Hz`, `1.5kHz`). `step`: must be > 0, else ≥ 0.
    pub fn hz(&self, path: &Path, step: bool) -> Result<f64> {
        let v = self.value.trim();
        let k = &self.key;
        let bad = |why: String| Error::parse(path, Some(self.line), why);
        let value = match number_with_frequency_unit(v) {
            Some(x) => x,
            None => {
                let hint = match number_with_frequency_unit(&v.replace(',', ".")) {
                    Some(x) if x.is_finite() => format!("write {k}={x} with a decimal point"),
                    _ => leading_number(v)
                        .map(|_| {
                            "a unit after the number that tyrefit does not know: give the value in Hz (Hz, kHz, … as the frequency column accepts)".to_string()
                        })
                        .unwrap_or_else(|| {
                            format!("write e.g. {k}={}", if step { "1" } else { "0" })
                        }),
                };
                return Err(bad(format!(
                    "{k} = `{}` is not a number in Hz ({hint})",
                    truncate(v, 40)
                )));
            }
        };
        if !value.is_finite() {
            return Err(bad(format!("{k} = `{v}` is not a finite number of Hz")));
        }
        if step && value <= 0.0 {
            return Err(bad(format!(
                "{k} = `{v}`: the frequency step must be greater than 0 Hz"
            )));
        }
        if !step && value < 0.0 {
            return Err(bad(format!(
                "{k} = `{v}`: the start frequency must not be negative"
            )));
        }
        Ok(value)
    }
}

/// `20` → 20, `20Hz` / `20 Hz` → 20, `1.5kHz` → 1500 (any unit
/// [`units::parse_frequency_unit`] knows); None when it is not of that form.
fn number_with_frequency_unit(v: &str) -> Option<f64> {
    if let Ok(x) = v.parse::<f64>() {
        return Some(x);
    }
    // the longest numeric prefix followed by a frequency unit
    let cut = v
        .char_indices()
        .map(|(i, _)| i)
        .filter(|&i| i > 0)
        .rev()
        .find(|&i| v[..i].trim().parse::<f64>().is_ok())?;
    let unit = v[cut..].trim();
    let scale = units::parse_frequency_unit(unit).ok()?;
    Some(v[..cut].trim().parse::<f64>().ok()? * scale)
}

/// The number a value starts with (`20` of `20 Hertz`), for a hint.
fn leading_number(v: &str) -> Option<&str> {
    v.char_indices()
        .map(|(i, c)| i + c.len_utf8())
        .rev()
        .find(|&i| {
            let t = &v[..i];
            t.parse::<f64>().is_ok_and(f64::is_finite)
                && t.bytes()
                    .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b))
        })
        .map(|i| &v[..i])
}

impl Preamble {
    /// The preamble of a file: its comment pairs (`# key=value`, strict), then
    /// its free `key: value` lines before the header, in file order; an error
    /// for a `# quantity=` comment that names no known quantity.
    pub fn collect(
        comments: &[(String, String, usize)],
        lines: &[(usize, &str)],
        path: &Path,
    ) -> Result<Self> {
        let mut pre = Self::default();
        for (k, v, line) in comments {
            pre.add(k, v, *line, true);
        }
        for &(line, text) in lines {
            let (k, v) = preamble_pair(text);
            pre.add(&k, &v, line, false);
        }
        if let Some((v, l)) = &pre.bad_quantity {
            return Err(Error::parse(
                path,
                Some(*l),
                format!("unknown quantity `{v}` (known: {KNOWN_QUANTITIES})"),
            ));
        }
        Ok(pre)
    }

    /// Record a `key`/`value` pair of line `line_no`; `strict` for the `# key=value`
    /// comment syntax, false for a free `key: value` preamble line.
    fn add(&mut self, key: &str, value: &str, line_no: usize, strict: bool) {
        let k = key.trim().to_lowercase();
        let v = value.trim();
        match k.as_str() {
            "quantity" => {
                // a known name or synonym (`velocity`), or a value that contains one
                // (`driving-point mobility`); anything else is an error, as an unknown unit is
                let found = match v.parse::<Quantity>() {
                    Ok(q) => Some((q, v.to_string())),
                    Err(_) => quantity_word(&tokens_of(v)).map(|(q, _)| (q, v.to_string())),
                };
                match found {
                    Some((q, text)) => self.quantity = Some((q, text, line_no)),
                    None => {
                        let slot = if strict {
                            &mut self.bad_quantity
                        } else {
                            &mut self.vague_quantity
                        };
                        if slot.is_none() {
                            *slot = Some((v.to_string(), line_no));
                        }
                    }
                }
            }
            "unit" | "units" | "frf_unit" => self.unit = Some((v.to_string(), line_no)),
            "df" | "df_hz" | "frequency_step_hz" | "delta_f" => {
                self.df = Some(GridKey {
                    key: key.trim().to_string(),
                    value: v.to_string(),
                    line: line_no,
                })
            }
            "f0" | "f0_hz" | "frequency_start_hz" | "fmin" => {
                self.f0 = Some(GridKey {
                    key: key.trim().to_string(),
                    value: v.to_string(),
                    line: line_no,
                })
            }
            _ => {}
        }
        let mut key_out = key.trim().to_string();
        if key_out.is_empty() {
            key_out = format!("line{line_no}");
        }
        if let Some(old) = self.labels.get_mut(&key_out) {
            old.push('\n');
            old.push_str(v);
        } else {
            self.labels.insert(key_out, v.to_string());
        }
    }
}

fn preamble_pair(line: &str) -> (String, String) {
    for sep in [':', '=', ';', '\t', ','] {
        if let Some((k, v)) = line.split_once(sep) {
            if !k.trim().is_empty() {
                return (
                    k.trim().trim_matches('"').trim().to_string(),
                    v.trim()
                        .trim_matches(';')
                        .trim()
                        .trim_matches('"')
                        .trim()
                        .to_string(),
                );
            }
        }
    }
    (String::new(), line.trim().to_string())
}
