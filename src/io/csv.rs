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

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use num_complex::Complex64;

use super::units;
use super::LoadOptions;
use crate::error::{Error, Result};
use crate::frf::{Frf, FrfMetadata, Quantity};

/// How the complex values are spread over the columns.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Repr {
    ReIm { re: usize, im: usize },
    MagPhase { mag: usize, phase: usize, rad: bool },
    DbPhase { db: usize, phase: usize, rad: bool },
    Complex { col: usize },
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Delim {
    Comma,
    Semicolon,
    Tab,
    Whitespace,
}

impl Delim {
    fn name(self) -> &'static str {
        match self {
            Delim::Comma => "comma",
            Delim::Semicolon => "semicolon",
            Delim::Tab => "tab",
            Delim::Whitespace => "whitespace",
        }
    }
    fn decimal_comma_allowed(self) -> bool {
        matches!(self, Delim::Semicolon | Delim::Tab)
    }
}

fn detect_delim(line: &str) -> Delim {
    if line.contains(';') {
        Delim::Semicolon
    } else if line.contains('\t') {
        Delim::Tab
    } else if line.contains(',') {
        Delim::Comma
    } else {
        Delim::Whitespace
    }
}

/// Split a line into trimmed fields. A trailing empty field (line ending in a
/// delimiter) is dropped. A field in double quotes (Excel, pandas `QUOTE_ALL`:
/// `"10","1.5e-6"`) is its text between the quotes, and a delimiter inside the
/// quotes does not split it (`""` inside stays as written).
fn split_fields<'a>(line: &'a str, d: Delim, out: &mut Vec<&'a str>) {
    out.clear();
    let quoted = line.as_bytes().contains(&b'"');
    match d {
        Delim::Whitespace if quoted => {
            out.extend(line.split_ascii_whitespace().map(unquote));
        }
        Delim::Whitespace => out.extend(line.split_ascii_whitespace()),
        _ => {
            let c = match d {
                Delim::Comma => b',',
                Delim::Semicolon => b';',
                _ => b'\t',
            };
            if quoted {
                split_quoted(line, c, out);
            } else {
                out.extend(line.split(char::from(c)).map(str::trim_ascii));
            }
            if out.len() > 1 && out.last() == Some(&"") {
                out.pop();
            }
        }
    }
}

/// A field without one pair of surrounding double quotes (trimmed inside).
fn unquote(field: &str) -> &str {
    let f = field.trim_ascii();
    match f.strip_prefix('"').and_then(|x| x.strip_suffix('"')) {
        Some(inner) => inner.trim_ascii(),
        None => f,
    }
}

/// [`split_fields`] for a line with double quotes: a field that starts with `"`
/// runs to the closing quote (a doubled `""` does not close it), the delimiter
/// inside it does not split.
fn split_quoted<'a>(line: &'a str, delim: u8, out: &mut Vec<&'a str>) {
    let b = line.as_bytes();
    let mut i = 0;
    loop {
        while i < b.len() && b[i] != delim && b[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        if i < b.len() && b[i] == b'"' {
            i += 1;
            while i < b.len() {
                if b[i] == b'"' {
                    if b.get(i + 1) == Some(&b'"') {
                        i += 2;
                        continue;
                    }
                    break;
                }
                i += 1;
            }
            i = (i + 1).min(b.len());
        }
        while i < b.len() && b[i] != delim {
            i += 1;
        }
        out.push(unquote(&line[start..i]));
        if i >= b.len() {
            break;
        }
        i += 1;
    }
}

/// Header fields for whitespace-delimited files: tokens inside `[...]`/`(...)`
/// and tokens that start with a bracket stay with the previous token
/// (`Re [m/(N s)]` is one field).
fn split_header_ws(line: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut depth: i32 = 0;
    for tok in line.split_whitespace() {
        let starts_bracket = tok.starts_with('[') || tok.starts_with('(');
        if (depth > 0 || starts_bracket) && !out.is_empty() {
            let last = out.last_mut().expect("non-empty");
            last.push(' ');
            last.push_str(tok);
        } else {
            out.push(tok.to_string());
        }
        for ch in tok.chars() {
            match ch {
                '[' | '(' => depth += 1,
                ']' | ')' => depth -= 1,
                _ => {}
            }
        }
        depth = depth.max(0);
    }
    out
}

/// Parse a real number; `decimal_comma` turns one `,` into `.`.
#[inline]
fn parse_real(field: &str, decimal_comma: bool, buf: &mut String) -> Option<f64> {
    if decimal_comma && field.as_bytes().contains(&b',') {
        buf.clear();
        buf.extend(field.chars().map(|c| if c == ',' { '.' } else { c }));
        return buf.parse::<f64>().ok();
    }
    if let Some(v) = fast_f64(field.as_bytes()) {
        return Some(v);
    }
    if let Ok(v) = field.parse::<f64>() {
        return Some(v);
    }
    // Fortran D exponent
    if field.contains(['d', 'D']) {
        let s = field.replace(['d', 'D'], "e");
        return s.parse::<f64>().ok();
    }
    None
}

/// Exact powers of ten representable in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Clinger's fast path: a decimal `[+-]digits[.digits][e[+-]digits]` whose
/// significand `m` fits in 53 bits and whose decimal exponent `e` satisfies
/// |e| ≤ 22 is `m · 10^e` (or `m / 10^−e`), one correctly rounded IEEE
/// operation on two exact operands, hence bit-identical to `str::parse`.
/// Anything else returns None (the caller falls back to `str::parse`).
#[inline]
pub fn fast_f64(b: &[u8]) -> Option<f64> {
    let n = b.len();
    let mut i = 0;
    let neg = match b.first() {
        Some(b'-') => {
            i = 1;
            true
        }
        Some(b'+') => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut m: u64 = 0;
    let mut digits = 0u32; // significant digits accumulated (after leading zeros)
    let mut any = false;
    let mut frac: i32 = 0;
    while i < n && b[i].is_ascii_digit() {
        any = true;
        let d = u64::from(b[i] - b'0');
        if m != 0 || d != 0 {
            digits += 1;
            if digits > 19 {
                return None;
            }
        }
        m = m * 10 + d;
        i += 1;
    }
    if i < n && b[i] == b'.' {
        i += 1;
        while i < n && b[i].is_ascii_digit() {
            any = true;
            let d = u64::from(b[i] - b'0');
            if m != 0 || d != 0 {
                digits += 1;
                if digits > 19 {
                    return None;
                }
            }
            m = m * 10 + d;
            frac += 1;
            i += 1;
        }
    }
    if !any {
        return None;
    }
    let mut e: i32 = 0;
    if i < n && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        let eneg = match b.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        while i < n && b[i].is_ascii_digit() {
            if e > 10_000 {
                return None;
            }
            e = e * 10 + i32::from(b[i] - b'0');
            i += 1;
        }
        if i == start {
            return None;
        }
        if eneg {
            e = -e;
        }
    }
    if i != n || m > (1u64 << 53) {
        return None;
    }
    let e = e - frac;
    let v = if m == 0 {
        0.0
    } else if (0..=22).contains(&e) {
        m as f64 * POW10[e as usize]
    } else if (-22..0).contains(&e) {
        m as f64 / POW10[(-e) as usize]
    } else {
        return None;
    };
    Some(if neg { -v } else { v })
}

/// Parse a complex number written `a+bj`, `a+bi`, `(a+bj)`, `a-bj`, `bj`;
/// a plain real number is `a+0j`.
pub fn parse_complex(field: &str) -> Option<Complex64> {
    let mut s = field.trim();
    if s.starts_with('(') && s.ends_with(')') && s.len() >= 2 {
        s = s[1..s.len() - 1].trim();
    }
    if s.is_empty() {
        return None;
    }
    let last = s.chars().last()?;
    if last != 'j' && last != 'i' && last != 'J' && last != 'I' {
        // plain real (reject words like "nan+..." handled by parse)
        return s.parse::<f64>().ok().map(|r| Complex64::new(r, 0.0));
    }
    let body = &s[..s.len() - 1];
    let bytes = body.as_bytes();
    // split at the last sign not at position 0 and not following an exponent marker
    let mut split = None;
    for k in (1..bytes.len()).rev() {
        let c = bytes[k];
        if (c == b'+' || c == b'-') && !matches!(bytes[k - 1], b'e' | b'E') {
            split = Some(k);
            break;
        }
    }
    match split {
        Some(k) => {
            let re = body[..k].trim().parse::<f64>().ok()?;
            let im_txt = body[k..].trim();
            let im = match im_txt {
                "+" => 1.0,
                "-" => -1.0,
                t => t.replace(' ', "").parse::<f64>().ok()?,
            };
            Some(Complex64::new(re, im))
        }
        None => {
            let im = match body.trim() {
                "" | "+" => 1.0,
                "-" => -1.0,
                t => t.parse::<f64>().ok()?,
            };
            Some(Complex64::new(0.0, im))
        }
    }
}

fn is_comment(line: &str) -> bool {
    line.starts_with('#') || line.starts_with('%') || line.starts_with("//")
}

fn comment_body(line: &str) -> &str {
    line.trim_start_matches("//")
        .trim_start_matches(['#', '%'])
        .trim()
}

/// `key=value` pairs in a comment: a key is a word followed by `=`; its value
/// runs to the next key.
fn comment_pairs(body: &str) -> Vec<(String, String)> {
    let b = body.as_bytes();
    let mut keys: Vec<(usize, usize, usize)> = Vec::new(); // (key start, key end, value start)
    let mut i = 0;
    while i < b.len() {
        if (i == 0 || b[i - 1].is_ascii_whitespace())
            && (b[i].is_ascii_alphabetic() || b[i] == b'_')
        {
            let start = i;
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                j += 1;
            }
            if j < b.len() && b[j] == b'=' {
                keys.push((start, j, j + 1));
                i = j + 1;
                continue;
            }
            i = j.max(i + 1);
        } else {
            i += 1;
        }
    }
    let mut out = Vec::new();
    for (n, &(ks, ke, vs)) in keys.iter().enumerate() {
        let ve = keys.get(n + 1).map(|k| k.0).unwrap_or(b.len());
        out.push((
            body[ks..ke].to_ascii_lowercase(),
            body[vs..ve].trim().to_string(),
        ));
    }
    out
}

/// One header field: lower-case name tokens and unit text.
#[derive(Debug, Clone)]
struct HeaderField {
    text: String,
    tokens: Vec<String>,
    unit: Option<String>,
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

fn tokens_of(name: &str) -> Vec<String> {
    name.to_lowercase()
        .split(|c: char| !(c.is_alphanumeric() || c == '²'))
        .filter(|t| !t.is_empty())
        .map(str::to_string)
        .collect()
}

/// Quantity words in a column name or a `quantity` value: the quantity and
/// the word as written (lower case).
fn quantity_word(tokens: &[String]) -> Option<(Quantity, String)> {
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
const KNOWN_QUANTITIES: &str = "mobility (velocity, admittance), accelerance (acceleration, inertance), receptance (displacement, compliance)";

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

/// Everything the reader learnt before the data rows.
#[derive(Debug, Default)]
struct Preamble {
    labels: BTreeMap<String, String>,
    /// The quantity, the text the file gives for it, and its line.
    quantity: Option<(Quantity, String, usize)>,
    /// A `# quantity=…` comment value that names no known quantity, and its line
    /// (an error: it is tyrefit's own header syntax).
    bad_quantity: Option<(String, usize)>,
    /// A `Quantity: …` preamble value that names no known quantity (vendor metadata
    /// such as `FRF` or `H1`): ignored with a warning when a unit decides, else an error.
    vague_quantity: Option<(String, usize)>,
    unit: Option<(String, usize)>,
    /// The start of the frequency grid of a file without a frequency column:
    /// the key and value as written, and the line (parsed only when used).
    f0: Option<GridKey>,
    /// The step of that grid.
    df: Option<GridKey>,
}

/// A `f0=`/`df=` entry as the file writes it.
#[derive(Debug, Clone)]
struct GridKey {
    key: String,
    value: String,
    line: usize,
}

impl GridKey {
    /// The value in Hz: a number, optionally followed by a frequency unit
    /// (`20`, `20Hz`, `0.5 Hz`, `1.5kHz`). `step`: must be > 0, else ≥ 0.
    fn hz(&self, path: &Path, step: bool) -> Result<f64> {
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

fn is_numeric_line(line: &str) -> bool {
    let d = detect_delim(line);
    let mut fields = Vec::new();
    split_fields(line, d, &mut fields);
    let mut buf = String::new();
    !fields.is_empty()
        && fields.iter().all(|f| {
            parse_real(f, d.decimal_comma_allowed(), &mut buf).is_some()
                || parse_complex(&if d.decimal_comma_allowed() {
                    f.replace(',', ".")
                } else {
                    f.to_string()
                })
                .is_some()
        })
}

/// Decode bytes: UTF-8 when valid (BOM stripped), else Latin-1.
pub(crate) fn decode(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let b = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(b) {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(_) => std::borrow::Cow::Owned(b.iter().map(|&c| c as char).collect()),
    }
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
    let text = decode(bytes);
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);

    // ---- preamble, header, first data line -------------------------------
    let mut pre = Preamble::default();
    let mut text_lines: Vec<(usize, &str)> = Vec::new();
    let mut data_start: Option<(usize, usize)> = None; // (byte offset, line number)
    let mut offset = 0usize;
    let mut line_no = 0usize;
    for raw in text.split_inclusive('\n') {
        line_no += 1;
        let line = raw.trim_end_matches(['\n', '\r']).trim();
        if line.is_empty() {
            offset += raw.len();
            continue;
        }
        if is_comment(line) {
            let body = comment_body(line);
            let pairs = comment_pairs(body);
            if pairs.is_empty() {
                pre.add("comment", body, line_no, true);
            } else {
                for (k, v) in pairs {
                    pre.add(&k, &v, line_no, true);
                }
            }
            offset += raw.len();
            continue;
        }
        if is_numeric_line(line) {
            data_start = Some((offset, line_no));
            break;
        }
        text_lines.push((line_no, line));
        offset += raw.len();
    }
    let (data_offset, first_data_line) = match data_start {
        Some(x) => x,
        None => {
            return Err(if text_lines.is_empty() && line_no == 0 {
                perr(1, "empty file".into())
            } else if text_lines.is_empty() {
                perr(
                    line_no.max(1),
                    "no data rows (only blank or comment lines)".into(),
                )
            } else {
                perr(
                    text_lines[0].0,
                    format!(
                        "no numeric data rows found (first text line: `{}`)",
                        truncate(text_lines[0].1, 60)
                    ),
                )
            })
        }
    };
    let data_text = &text[data_offset..];
    let first_line = data_text
        .split('\n')
        .next()
        .unwrap_or("")
        .trim_end_matches('\r')
        .trim();
    let delim = detect_delim(first_line);
    let mut fields: Vec<&str> = Vec::new();
    split_fields(first_line, delim, &mut fields);
    let ncol = fields.len();
    let decimal_comma = delim.decimal_comma_allowed();

    // header = last text line if its column count matches
    let mut header: Option<(usize, Vec<HeaderField>)> = None;
    let mut units_row = false;
    let split_h = |line: &str| -> Vec<String> {
        match delim {
            Delim::Whitespace => split_header_ws(line),
            _ => {
                let mut v = Vec::new();
                split_fields(line, delim, &mut v);
                v.iter().map(|s| s.to_string()).collect()
            }
        }
    };
    if let Some(&(last_l, last_line)) = text_lines.last() {
        let mut hl = last_l;
        let hline = last_line;
        let mut raw_fields = split_h(hline);
        // a row of units under the names (`Frequency,Real,Imag` then `Hz,m/(N s),m/(N s)`)
        if raw_fields.len() == ncol
            && text_lines.len() >= 2
            && raw_fields.iter().all(|f| is_unit_cell(f))
        {
            let (pl, prev) = text_lines[text_lines.len() - 2];
            let names = split_h(prev);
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
            let mut hf = Vec::new();
            for rf in raw_fields {
                let (name, unit) = split_name_unit(&rf);
                let (mut tokens, mut unit) = (tokens_of(&name), unit);
                if let Some(u) = &unit {
                    if is_quantity_symbol(u) {
                        tokens.extend(tokens_of(u));
                        unit = None;
                    }
                }
                hf.push(HeaderField {
                    text: rf.clone(),
                    tokens,
                    unit,
                });
            }
            header = Some((hl, hf));
        } else {
            let looks_like_header = {
                let hf: Vec<HeaderField> = raw_fields
                    .iter()
                    .map(|rf| {
                        let (name, unit) = split_name_unit(rf);
                        HeaderField {
                            text: rf.clone(),
                            tokens: tokens_of(&name),
                            unit,
                        }
                    })
                    .collect();
                raw_fields.len() >= 2
                    && !hline.contains(':')
                    && !hline.contains('=')
                    && hf.iter().filter(|h| role_of(h) != Role::Other).count() >= 2
            };
            if looks_like_header {
                return Err(perr(
                    hl,
                    format!(
                        "header has {} columns but the data (line {}) has {} ({} delimited)",
                        raw_fields.len(),
                        first_data_line,
                        ncol,
                        delim.name()
                    ),
                ));
            }
        }
    }
    let n_pre = text_lines.len() - usize::from(header.is_some()) - usize::from(units_row);
    for &(ln, l) in &text_lines[..n_pre] {
        let (k, v) = preamble_pair(l);
        pre.add(&k, &v, ln, false);
    }
    if let Some((v, l)) = &pre.bad_quantity {
        return Err(perr(
            *l,
            format!("unknown quantity `{v}` (known: {KNOWN_QUANTITIES})"),
        ));
    }

    // ---- layout -----------------------------------------------------------
    let mut warnings: Vec<String> = Vec::new();
    let mut freq_col: Option<usize> = None;
    let mut freq_scale = 1.0;
    let mut coh_col: Option<usize> = None;
    let repr: Option<Repr>;
    let mut file_unit: Option<(String, usize)> = None; // (unit text, line)
    let mut file_quantity: Option<(Quantity, String)> = None; // (quantity, as the file says it)
    let mut db_ref: Option<f64> = None; // SI reference of the level column (None: 1 file unit)
    let mut headerless = false;

    let first_is_complex = |i: usize| -> bool {
        let f = fields[i];
        let f = if decimal_comma {
            f.replace(',', ".")
        } else {
            f.to_string()
        };
        f.parse::<f64>().is_err() && parse_complex(&f).is_some()
    };

    if let Some((hl, hf)) = &header {
        let hl = *hl;
        let roles: Vec<Role> = hf.iter().map(role_of).collect();
        let find = |r: Role| -> Result<Option<usize>> {
            let idx: Vec<usize> = (0..roles.len()).filter(|&i| roles[i] == r).collect();
            match idx.len() {
                0 => Ok(None),
                1 => Ok(Some(idx[0])),
                _ => Err(perr(
                    hl,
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
        coh_col = find(Role::Coherence)?;
        let fc = fc.ok_or_else(|| {
            perr(
                hl,
                format!(
                    "no frequency column (expected a header named f, freq, frequency or Hz; found `{}`)",
                    hf.iter().map(|h| h.text.as_str()).collect::<Vec<_>>().join("`, `")
                ),
            )
        })?;
        freq_col = Some(fc);
        if let Some(u) = &hf[fc].unit {
            freq_scale = units::parse_frequency_unit(u).map_err(|e| perr(hl, e.to_string()))?;
        } else if hf[fc].tokens.iter().any(|t| t == "khz") {
            freq_scale = 1e3;
        }
        let reps = [re.is_some() || im.is_some(), mag.is_some(), lv.is_some()];
        if reps.iter().filter(|&&b| b).count() > 1 {
            return Err(perr(
                hl,
                "ambiguous columns: more than one of re/im, magnitude and level (dB) present; keep one representation".into(),
            ));
        }
        let others: Vec<usize> = (0..roles.len())
            .filter(|&i| roles[i] == Role::Other)
            .collect();
        repr = Some(if re.is_some() || im.is_some() {
            match (re, im) {
                (Some(re), Some(im)) => Repr::ReIm { re, im },
                (Some(_), None) => {
                    return Err(perr(
                        hl,
                        "missing column: a real-part column but no imaginary part (`im`/`imag`)"
                            .into(),
                    ))
                }
                _ => {
                    return Err(perr(
                        hl,
                        "missing column: an imaginary-part column but no real part (`re`/`real`)"
                            .into(),
                    ))
                }
            }
        } else if let Some(mag) = mag {
            let phase =
                ph.ok_or_else(|| perr(hl, "missing column: magnitude but no phase column".into()))?;
            Repr::MagPhase {
                mag,
                phase,
                rad: phase_is_rad(&hf[phase]).map_err(|e| perr(hl, e.to_string()))?,
            }
        } else if let Some(db) = lv {
            let phase = ph
                .ok_or_else(|| perr(hl, "missing column: level (dB) but no phase column".into()))?;
            Repr::DbPhase {
                db,
                phase,
                rad: phase_is_rad(&hf[phase]).map_err(|e| perr(hl, e.to_string()))?,
            }
        } else {
            let cands: Vec<usize> = others
                .iter()
                .copied()
                .filter(|&i| first_is_complex(i))
                .collect();
            match cands.len() {
                1 => Repr::Complex { col: cands[0] },
                0 => {
                    return Err(perr(
                        hl,
                        format!(
                            "missing columns: no re/im, magnitude/phase, level/phase or complex-valued column (found `{}`)",
                            hf.iter().map(|h| h.text.as_str()).collect::<Vec<_>>().join("`, `")
                        ),
                    ))
                }
                _ => {
                    return Err(perr(
                        hl,
                        "ambiguous columns: more than one column of complex numbers".into(),
                    ))
                }
            }
        });
        // unit and quantity from the value columns
        let value_cols: Vec<usize> = match repr.expect("set") {
            Repr::ReIm { re, im } => vec![re, im],
            Repr::MagPhase { mag, .. } => vec![mag],
            Repr::DbPhase { db, .. } => vec![db],
            Repr::Complex { col } => vec![col],
        };
        for &c in &value_cols {
            if let Some(q) = quantity_word(&hf[c].tokens) {
                file_quantity = Some(q);
            }
            let unit = match &hf[c].unit {
                Some(u) => u.trim().to_string(),
                None => continue,
            };
            if let Repr::DbPhase { .. } = repr.expect("set") {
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
                    let (q, s) =
                        units::parse_frf_unit(rest).map_err(|e| perr(hl, e.to_string()))?;
                    db_ref = Some(s);
                    file_quantity = Some((q, q.name().to_string()));
                    file_unit = Some((rest.to_string(), hl));
                }
                continue;
            }
            match &file_unit {
                Some((u0, _)) if u0 != &unit => {
                    let a = units::parse_frf_unit(u0).map_err(|e| perr(hl, e.to_string()))?;
                    let b = units::parse_frf_unit(&unit).map_err(|e| perr(hl, e.to_string()))?;
                    if a != b {
                        return Err(perr(
                            hl,
                            format!("ambiguous columns: units `{u0}` and `{unit}` differ"),
                        ));
                    }
                }
                Some(_) => {}
                None => file_unit = Some((unit, hl)),
            }
        }
        for &c in &others {
            if Some(c) != value_cols.first().copied() || !matches!(repr, Some(Repr::Complex { .. }))
            {
                warnings.push(format!(
                    "column {} `{}` not recognised; ignored",
                    c + 1,
                    hf[c].text
                ));
            }
        }
        if let (Some(_), Repr::ReIm { .. } | Repr::Complex { .. }) = (ph, repr.expect("set")) {
            warnings.push("phase column ignored (values come from re/im)".into());
        }
    } else {
        headerless = true;
        let complex_cols: Vec<usize> = (0..ncol).filter(|&i| first_is_complex(i)).collect();
        match (ncol, complex_cols.as_slice()) {
            (3, []) => {
                freq_col = Some(0);
                repr = Some(Repr::ReIm { re: 1, im: 2 });
            }
            (2, [1]) => {
                freq_col = Some(0);
                repr = Some(Repr::Complex { col: 1 });
            }
            (1, [0]) => {
                repr = Some(Repr::Complex { col: 0 });
            }
            _ => {
                return Err(perr(
                    first_data_line,
                    format!(
                        "no header row and {ncol} {} column{}: add a header naming the columns (e.g. `frequency_hz,re,im`); only a 3-column file (frequency, real, imaginary) or a frequency + complex column is read without one",
                        delim.name(),
                        if ncol == 1 { "" } else { "s" }
                    ),
                ))
            }
        }
    }
    let repr = repr.expect("set");

    // ---- quantity and unit ------------------------------------------------
    if file_unit.is_none() {
        if let Some((u, l)) = &pre.unit {
            file_unit = Some((u.clone(), *l));
        }
    }
    if file_quantity.is_none() {
        file_quantity = pre.quantity.map(|(q, text, _)| (q, text));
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
        let what = match repr {
            Repr::ReIm { .. } => "frequency, real, imaginary",
            Repr::Complex { .. } if freq_col.is_none() => "",
            Repr::Complex { .. } => "frequency, complex value",
            Repr::MagPhase { .. } => "frequency, magnitude, phase",
            Repr::DbPhase { .. } => "frequency, level, phase",
        };
        warnings.push(if what.is_empty() {
            format!(
                "headerless 1-column file read as one column of complex mobility values in m/(N s), frequencies from {} (no quantity or unit given; give the quantity or unit to assume)",
                if grid.is_some() { "the given grid" } else { "f0/df" }
            )
        } else if headerless {
            format!(
                "headerless {ncol}-column file read as {what} mobility in m/(N s) (no quantity or unit given; give the quantity or unit to assume)"
            )
        } else {
            format!(
                "no quantity or unit in the header: {what} read as mobility in m/(N s) (give the quantity or unit to assume)"
            )
        });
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
    let unit_text = if matches!(repr, Repr::DbPhase { .. }) {
        let t = unit_text.trim();
        if t.starts_with(|c: char| c.is_ascii_digit()) {
            format!("dB re {t}")
        } else {
            format!("dB re 1 {t}")
        }
    } else {
        unit_text
    };

    // ---- data rows ----------------------------------------------------------
    let est = data_text.len() / (ncol.max(1) * 8 + 2) + 1;
    let mut freq: Vec<f64> = Vec::with_capacity(est);
    let mut vals: Vec<Complex64> = Vec::with_capacity(est);
    let mut coh: Vec<f64> = if coh_col.is_some() {
        Vec::with_capacity(est)
    } else {
        Vec::new()
    };
    let mut prev_line = 0usize;
    let mut coh_out_of_range: Option<(usize, f64)> = None;
    // negative magnitudes: count, first line and value
    let mut negative_mag: (usize, usize, f64) = (0, 0, 0.0);
    // lines whose value is exactly 0 (a dropout): the first one's line
    let mut first_zero_line: Option<usize> = None;
    let mut buf = String::new();
    let mut ln = first_data_line - 1;
    let num = |f: &str, ln: usize, col: usize, buf: &mut String| -> Result<f64> {
        if f.is_empty() {
            return Err(perr(ln, format!("column {}: empty field", col + 1)));
        }
        let v = parse_real(f, decimal_comma, buf).ok_or_else(|| {
            perr(
                ln,
                format!("column {}: `{}` is not a number", col + 1, truncate(f, 40)),
            )
        })?;
        if !v.is_finite() {
            return Err(perr(
                ln,
                format!("column {}: value `{f}` is NaN or infinite", col + 1),
            ));
        }
        Ok(v)
    };
    for raw in data_text.split('\n') {
        ln += 1;
        let line = raw.trim_ascii();
        if line.is_empty() || is_comment(line) {
            continue;
        }
        split_fields(line, delim, &mut fields);
        if fields.len() != ncol {
            return Err(perr(
                ln,
                format!(
                    "{} fields, expected {ncol} ({} delimited, as on line {first_data_line})",
                    fields.len(),
                    delim.name()
                ),
            ));
        }
        let f = match freq_col {
            Some(c) => num(fields[c], ln, c, &mut buf)? * freq_scale,
            None => f64::NAN,
        };
        let v = match repr {
            Repr::ReIm { re, im } => {
                Complex64::new(
                    num(fields[re], ln, re, &mut buf)?,
                    num(fields[im], ln, im, &mut buf)?,
                ) * scale
            }
            Repr::MagPhase { mag, phase, rad } => {
                let m = num(fields[mag], ln, mag, &mut buf)?;
                let p = num(fields[phase], ln, phase, &mut buf)?;
                if m < 0.0 {
                    if negative_mag.0 == 0 {
                        negative_mag = (0, ln, m);
                    }
                    negative_mag.0 += 1;
                }
                Complex64::from_polar(m * scale, if rad { p } else { p.to_radians() })
            }
            Repr::DbPhase { db, phase, rad } => {
                let l = num(fields[db], ln, db, &mut buf)?;
                let p = num(fields[phase], ln, phase, &mut buf)?;
                Complex64::from_polar(
                    db_ref * 10f64.powf(l / 20.0),
                    if rad { p } else { p.to_radians() },
                )
            }
            Repr::Complex { col } => {
                let t = fields[col];
                let c = if decimal_comma && t.contains(',') {
                    parse_complex(&t.replace(',', "."))
                } else {
                    parse_complex(t)
                }
                .ok_or_else(|| {
                    perr(
                        ln,
                        format!(
                            "column {}: `{}` is not a complex number",
                            col + 1,
                            truncate(t, 40)
                        ),
                    )
                })?;
                if !(c.re.is_finite() && c.im.is_finite()) {
                    return Err(perr(
                        ln,
                        format!("column {}: value `{t}` is NaN or infinite", col + 1),
                    ));
                }
                c * scale
            }
        };
        if !(v.re.is_finite() && v.im.is_finite()) {
            return Err(perr(
                ln,
                "value overflows to infinity after unit conversion".into(),
            ));
        }
        if let Some(c) = coh_col {
            let g = num(fields[c], ln, c, &mut buf)?;
            if coh_out_of_range.is_none() && !(-1e-9..=1.0 + 1e-6).contains(&g) {
                coh_out_of_range = Some((ln, g));
            }
            coh.push(g);
        }
        if freq_col.is_some() {
            if f < 0.0 {
                return Err(perr(ln, format!("frequency {f} Hz is negative")));
            }
            if let Some(&prev) = freq.last() {
                if f <= prev {
                    return Err(perr(
                        ln,
                        format!(
                            "frequency {f} Hz is {} the previous line's {prev} Hz (line {}): frequencies must be strictly increasing",
                            if f == prev { "equal to (duplicate of)" } else { "below" },
                            prev_line
                        ),
                    ));
                }
            }
        }
        if first_zero_line.is_none() && v.re == 0.0 && v.im == 0.0 {
            first_zero_line = Some(ln);
        }
        freq.push(f);
        vals.push(v);
        prev_line = ln;
    }
    if freq_col.is_none() {
        let (f0, df) = match (grid, &pre.f0, &pre.df) {
            (Some(g), _, _) => g,
            (None, f0, Some(df)) => (
                match f0 {
                    Some(f0) => f0.hz(path, false)?,
                    None => 0.0,
                },
                df.hz(path, true)?,
            ),
            (None, Some(f0), None) => {
                return Err(perr(
                    f0.line,
                    format!(
                        "a single column of complex values and no frequency column: `{}` gives the start but no step; add `df=…` (Hz) on that line, e.g. `# {}={} df=1`",
                        f0.key, f0.key, f0.value
                    ),
                ))
            }
            (None, None, None) => {
                return Err(perr(
                    first_data_line,
                    "a single column of complex values and no frequency column: add a frequency column, or `# f0=0 df=1` (start and step in Hz) before the data".into(),
                ))
            }
        };
        if !(f0.is_finite() && f0 >= 0.0 && df.is_finite() && df > 0.0) {
            return Err(perr(
                first_data_line,
                format!("frequency grid f0={f0} df={df}: need f0 ≥ 0 and df > 0"),
            ));
        }
        for (k, f) in freq.iter_mut().enumerate() {
            *f = f0 + k as f64 * df;
        }
        warnings.push(format!(
            "no frequency column: frequencies set to {f0} + k·{df} Hz"
        ));
    }
    if let Some((l, g)) = coh_out_of_range {
        warnings.push(format!("line {l}: coherence {g} is outside [0, 1]"));
    }
    if let (n @ 1.., l, m) = negative_mag {
        let s = quantity.symbol();
        warnings.push(if n == 1 {
            format!(
                "line {l}: magnitude {m} is negative; read as |{s}| = {} with the phase turned by 180°",
                -m
            )
        } else {
            format!(
                "{n} lines have a negative magnitude (first: line {l}, {m}); each is read as |{s}| = −magnitude with the phase turned by 180°"
            )
        });
    }
    // a last line without `\n` may be a file cut off mid-number (`2.373239415` of
    // `2.37323941512e-6` is still a number): not an error, hand-written files often lack it
    if let Some(last) = text.rsplit('\n').next() {
        if !last.trim().is_empty() {
            let n = text.split('\n').count();
            warnings.push(format!(
                "last line {n} has no line ending: the file may be truncated"
            ));
        }
    }

    let mut labels = pre.labels;
    labels.insert("delimiter".into(), delim.name().into());
    if decimal_comma && data_text.contains(',') {
        labels.insert("decimal".into(), "comma".into());
    }
    if let Some((hl, hf)) = &header {
        labels.insert(
            "header".into(),
            format!(
                "line {hl}: {}",
                hf.iter()
                    .map(|h| h.text.as_str())
                    .collect::<Vec<_>>()
                    .join(" | ")
            ),
        );
    }
    labels.insert(
        "columns".into(),
        match repr {
            Repr::ReIm { .. } => "re/im",
            Repr::MagPhase { rad: false, .. } => "magnitude/phase (deg)",
            Repr::MagPhase { rad: true, .. } => "magnitude/phase (rad)",
            Repr::DbPhase { rad: false, .. } => "level (dB)/phase (deg)",
            Repr::DbPhase { rad: true, .. } => "level (dB)/phase (rad)",
            Repr::Complex { .. } => "complex",
        }
        .into(),
    );
    labels.insert("kind".into(), "frf".into());

    if freq.is_empty() {
        return Err(perr(first_data_line, "no data rows".into()));
    }
    let mut frf = Frf::with_parts(
        freq,
        vals,
        quantity,
        coh_col.map(|_| coh),
        FrfMetadata {
            source_path: Some(path.display().to_string()),
            format: "csv".into(),
            dataset_index: Some(0),
            original_unit: Some(unit_text),
            labels,
            warnings,
            ..FrfMetadata::default()
        },
    )?;
    if let Some(w) = super::zero_value_warning(&frf, |_| first_zero_line) {
        frf.metadata_mut().warnings.push(w);
    }
    frf.metadata_mut().warnings.dedup();
    Ok(frf)
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let t: String = s.chars().take(n).collect();
        format!("{t}…")
    }
}

/// The canonical CSV text of an FRF: `# quantity=<q> unit=<SI unit>`, then
/// `frequency_hz,re,im[,coherence]`, then the values in SI, every f64 in its
/// shortest round-trip form (exact).
pub fn to_canonical_string(frf: &Frf) -> String {
    let mut s = String::with_capacity(frf.len() * 64 + 64);
    let _ = writeln!(
        s,
        "# quantity={} unit={}",
        frf.quantity().name(),
        frf.quantity().si_unit()
    );
    if frf.coherence().is_some() {
        s.push_str("frequency_hz,re,im,coherence\n");
    } else {
        s.push_str("frequency_hz,re,im\n");
    }
    for i in 0..frf.len() {
        let v = frf.values()[i];
        let _ = write!(s, "{:?},{:e},{:e}", frf.frequency_hz()[i], v.re, v.im);
        if let Some(c) = &frf.coherence() {
            let _ = write!(s, ",{:?}", c[i]);
        }
        s.push('\n');
    }
    s
}

/// Write the canonical CSV ([`to_canonical_string`]) atomically.
pub fn write_canonical(path: &Path, frf: &Frf) -> Result<()> {
    super::write_atomic(path, to_canonical_string(frf).as_bytes())
}
