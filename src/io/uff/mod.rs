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

use std::fmt::Write as _;
use std::path::Path;

use num_complex::Complex64;

use super::units;
use super::LoadOptions;
use crate::error::{Error, Result};
use crate::frf::{Frf, FrfMetadata, Quantity};

/// Name of a UFF function type code.
pub fn function_type_name(code: i64) -> &'static str {
    match code {
        0 => "general or unknown",
        1 => "time response",
        2 => "auto spectrum",
        3 => "cross spectrum",
        4 => "frequency response function",
        5 => "transmissibility",
        6 => "coherence",
        7 => "auto correlation",
        8 => "cross correlation",
        9 => "power spectral density",
        10 => "energy spectral density",
        11 => "probability density function",
        12 => "spectrum",
        13 => "cumulative frequency distribution",
        14 => "peaks valley",
        15 => "stress/cycles",
        16 => "strain/cycles",
        17 => "orbit",
        18 => "mode indicator function",
        19 => "force pattern",
        20 => "partial power",
        21 => "partial coherence",
        22 => "eigenvalue",
        23 => "eigenvector",
        24 => "shock response spectrum",
        25 => "finite impulse response filter",
        26 => "multiple coherence",
        27 => "order function",
        _ => "unknown function type",
    }
}

/// Name of a UFF specific data type (axis) code.
pub fn data_type_name(code: i64) -> &'static str {
    match code {
        0 => "unknown",
        1 => "general",
        2 => "stress",
        3 => "strain",
        5 => "temperature",
        6 => "heat flux",
        8 => "displacement",
        9 => "reaction force",
        11 => "velocity",
        12 => "acceleration",
        13 => "excitation force",
        15 => "pressure",
        16 => "mass",
        17 => "time",
        18 => "frequency",
        19 => "rpm",
        20 => "order",
        21 => "sound pressure",
        22 => "sound intensity",
        23 => "sound power",
        _ => "other",
    }
}

/// A byte cursor over lines, counting 1-based line numbers.
struct Cursor<'a> {
    b: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Cursor<'a> {
    /// The next line without its terminator (`\n`, `\r\n`); None at the end.
    fn next_line(&mut self) -> Option<(usize, &'a [u8])> {
        if self.pos >= self.b.len() {
            return None;
        }
        let start = self.pos;
        let end = match memchr_nl(&self.b[start..]) {
            Some(k) => start + k,
            None => self.b.len(),
        };
        self.pos = (end + 1).min(self.b.len());
        if end == self.b.len() {
            self.pos = self.b.len();
        }
        self.line += 1;
        let mut l = &self.b[start..end];
        while let Some((&b'\r', rest)) = l.split_last() {
            l = rest;
        }
        Some((self.line, l))
    }
}

#[inline]
fn memchr_nl(b: &[u8]) -> Option<usize> {
    b.iter().position(|&c| c == b'\n')
}

fn is_minus_one(l: &[u8]) -> bool {
    l.trim_ascii() == b"-1"
}

/// Decode a label line: UTF-8 when valid, else Latin-1.
fn decode_line(b: &[u8]) -> String {
    match std::str::from_utf8(b) {
        Ok(s) => s.to_string(),
        Err(_) => b.iter().map(|&c| c as char).collect(),
    }
}

/// Fixed-width field `[a, b)` in characters, trimmed.
fn fixed(chars: &[char], a: usize, b: usize) -> String {
    if a >= chars.len() {
        return String::new();
    }
    chars[a..b.min(chars.len())]
        .iter()
        .collect::<String>()
        .trim()
        .to_string()
}

/// Scan numbers from a data line; handles `D` exponents, exponents without
/// the letter (`1.234-100`) and numbers run together (`-1.5E-02-2.5E-02`).
/// Returns the 0-based byte column of the first character that is not part
/// of a number.
fn scan_numbers(line: &[u8], out: &mut Vec<f64>, limit: usize) -> std::result::Result<(), usize> {
    let n = line.len();
    let mut i = 0;
    let mut tmp = [0u8; 64];
    while i < n && out.len() < limit {
        let c = line[i];
        if c == b' ' || c == b'\t' || c == b'\r' || c == b',' {
            i += 1;
            continue;
        }
        let start = i;
        if c == b'+' || c == b'-' {
            i += 1;
        }
        let mut digits = 0;
        while i < n && line[i].is_ascii_digit() {
            i += 1;
            digits += 1;
        }
        if i < n && line[i] == b'.' {
            i += 1;
            while i < n && line[i].is_ascii_digit() {
                i += 1;
                digits += 1;
            }
        }
        if digits == 0 {
            // allow NaN/Inf words so that they are reported as non-finite
            let rest = &line[i..];
            let word_len = rest.iter().take_while(|b| b.is_ascii_alphabetic()).count();
            let word = &rest[..word_len];
            if word.eq_ignore_ascii_case(b"nan")
                || word.eq_ignore_ascii_case(b"inf")
                || word.eq_ignore_ascii_case(b"infinity")
            {
                out.push(f64::NAN);
                i += word_len;
                continue;
            }
            return Err(start);
        }
        let mant_end = i;
        let mut has_exp_letter = false;
        let mut exp_end = i;
        if i < n && matches!(line[i], b'e' | b'E' | b'd' | b'D') {
            let mut j = i + 1;
            if j < n && (line[j] == b'+' || line[j] == b'-') {
                j += 1;
            }
            let ds = j;
            while j < n && line[j].is_ascii_digit() {
                j += 1;
            }
            if j == ds {
                return Err(i);
            }
            has_exp_letter = true;
            exp_end = j;
        } else if i + 1 < n && (line[i] == b'+' || line[i] == b'-') && line[i + 1].is_ascii_digit()
        {
            // Fortran `1.234-100`: sign + digits then a separator or another sign
            let mut j = i + 1;
            while j < n && line[j].is_ascii_digit() {
                j += 1;
            }
            if j >= n || matches!(line[j], b' ' | b'\t' | b'+' | b'-' | b'\r') {
                exp_end = j;
            }
        }
        let tok = &line[start..exp_end.max(mant_end)];
        let v = if exp_end > mant_end && tok.len() < 62 {
            // normalise the exponent to `e`
            let m = mant_end - start;
            tmp[..m].copy_from_slice(&line[start..mant_end]);
            tmp[m] = b'e';
            let src = if has_exp_letter {
                &line[mant_end + 1..exp_end]
            } else {
                &line[mant_end..exp_end]
            };
            tmp[m + 1..m + 1 + src.len()].copy_from_slice(src);
            let t = &tmp[..m + 1 + src.len()];
            super::csv::fast_f64(t).or_else(|| {
                std::str::from_utf8(t)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
            })
        } else {
            super::csv::fast_f64(tok).or_else(|| {
                std::str::from_utf8(tok)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
            })
        };
        match v {
            Some(v) => out.push(v),
            None => return Err(start),
        }
        i = exp_end.max(mant_end);
    }
    Ok(())
}

fn parse_int(s: &str) -> Option<i64> {
    let t = s.trim();
    t.parse::<i64>().ok().or_else(|| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.fract() == 0.0 && v.abs() < 1e15)
            .map(|v| v as i64)
    })
}

struct AxisRecord {
    code: i64,
    label: String,
    unit: String,
}

fn parse_axis(line: &[u8]) -> AxisRecord {
    let s = decode_line(line);
    let chars: Vec<char> = s.chars().collect();
    let code = parse_int(&fixed(&chars, 0, 10))
        .or_else(|| s.split_whitespace().next().and_then(parse_int))
        .unwrap_or(0);
    let (label, unit) = if chars.len() > 26 {
        (fixed(&chars, 26, 46), fixed(&chars, 47, chars.len()))
    } else {
        (String::new(), String::new())
    };
    AxisRecord { code, label, unit }
}

fn none_if_empty(s: &str) -> Option<&str> {
    let t = s.trim();
    if t.is_empty() || t.eq_ignore_ascii_case("none") {
        None
    } else {
        Some(t)
    }
}

/// The unit system of a UFF dataset 164: `file value / factor = SI value`
/// for lengths and forces (time is always in seconds).
#[derive(Clone, Debug)]
struct UnitSystem {
    code: i64,
    description: String,
    length_factor: f64,
    force_factor: f64,
    line: usize,
}

impl UnitSystem {
    /// Read records 1 and 2 of a dataset 164: `I10,20A1,I10` (units code,
    /// description, temperature mode) then `3D25.17` (length, force,
    /// temperature factors).
    fn parse(lines: &[(usize, &[u8])], start_line: usize, path: &Path) -> Result<Self> {
        let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
        let Some(&(l1, r1)) = lines.first() else {
            return Err(perr(
                start_line,
                "dataset 164 (units) has no records".into(),
            ));
        };
        let r1 = decode_line(r1);
        let chars: Vec<char> = r1.chars().collect();
        let code = parse_int(&fixed(&chars, 0, 10))
            .or_else(|| r1.split_whitespace().next().and_then(parse_int))
            .ok_or_else(|| {
                perr(
                    l1,
                    format!("dataset 164 record 1: no units code in `{}`", r1.trim()),
                )
            })?;
        let description = fixed(&chars, 10, 30);
        let Some(&(l2, r2)) = lines.get(1) else {
            return Err(perr(
                l1,
                "dataset 164 (units) ends before record 2 (the length, force and temperature factors)"
                    .into(),
            ));
        };
        let mut f = Vec::new();
        let _ = scan_numbers(r2, &mut f, 3);
        if f.len() < 2 {
            return Err(perr(
                l2,
                format!(
                    "dataset 164 record 2: expected the length and force factors, found `{}`",
                    decode_line(r2).trim()
                ),
            ));
        }
        for (name, v) in [("length", f[0]), ("force", f[1])] {
            if !(v.is_finite() && v > 0.0) {
                return Err(perr(
                    l2,
                    format!("dataset 164 record 2: {name} factor {v} must be positive and finite"),
                ));
            }
        }
        Ok(Self {
            code,
            description,
            length_factor: f[0],
            force_factor: f[1],
            line: start_line,
        })
    }

    fn is_si(&self) -> bool {
        (self.length_factor - 1.0).abs() <= 1e-12 && (self.force_factor - 1.0).abs() <= 1e-12
    }

    /// Factor from file units to SI for a motion over a force (receptance,
    /// mobility, accelerance): `(1/lf) / (1/ff) = ff/lf`.
    fn frf_to_si(&self) -> f64 {
        self.force_factor / self.length_factor
    }

    /// Factor from file units to SI for a motion (displacement, velocity, acceleration).
    fn motion_to_si(&self) -> f64 {
        1.0 / self.length_factor
    }

    fn describe(&self) -> String {
        let name = if self.description.is_empty() {
            String::new()
        } else {
            format!(" `{}`", self.description)
        };
        format!(
            "dataset 164 at line {} (units code {}{name}, length factor {}, force factor {})",
            self.line, self.code, self.length_factor, self.force_factor
        )
    }
}

/// Everything read from one dataset before the conversion to an FRF.
struct Raw {
    index: usize,
    start_line: usize,
    binary: Option<String>,
    ids: [String; 5],
    function_type: i64,
    resp: (String, Option<i64>, Option<i64>),
    refr: (String, Option<i64>, Option<i64>),
    ord_type: i64,
    even: bool,
    xmin: f64,
    dx: f64,
    axes: [AxisRecord; 4],
    x: Vec<f64>,
    y: Vec<Complex64>,
    warnings: Vec<String>,
    /// The unit system of the last dataset 164 before this dataset.
    units: Option<UnitSystem>,
    /// ASCII data: `(index of the first value on the line, line number)` for
    /// every data line that holds values, in order (empty for 58b).
    data_lines: Vec<(usize, usize)>,
}

impl Raw {
    /// Values per point: (x if uneven), re, (im if complex).
    fn per_point(&self) -> usize {
        usize::from(matches!(self.ord_type, 5 | 6)) + 1 + usize::from(!self.even)
    }

    /// The line holding value `i` (0-based, in file order): its data line for
    /// ASCII data, the record's first line for binary data.
    fn value_line(&self, i: usize) -> usize {
        let i = self.data_lines.partition_point(|&(v, _)| v <= i);
        match i.checked_sub(1) {
            Some(i) => self.data_lines[i].1,
            None => self.start_line,
        }
    }
}

/// Read all datasets of a UFF file; see [`parse`].
pub fn read(path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse(&bytes, path, options)
}

/// True when the bytes look like a UFF file: the first non-blank line is `-1`.
pub fn looks_like_uff(bytes: &[u8]) -> bool {
    let mut c = Cursor {
        b: bytes,
        pos: 0,
        line: 0,
    };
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
pub fn parse(bytes: &[u8], path: &Path, options: &LoadOptions) -> Result<Vec<Frf>> {
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let mut c = Cursor {
        b: bytes,
        pos: 0,
        line: 0,
    };
    let mut raws: Vec<Raw> = Vec::new();
    let mut skipped: Vec<String> = Vec::new();
    let mut units: Option<UnitSystem> = None;
    let mut saw_any = false;
    loop {
        // find a `-1` start marker
        let start_line = loop {
            match c.next_line() {
                None => break None,
                Some((ln, l)) => {
                    if l.trim_ascii().is_empty() {
                        continue;
                    }
                    if is_minus_one(l) {
                        break Some(ln);
                    }
                    if !saw_any {
                        return Err(perr(
                            ln,
                            "not a UFF file: expected `-1` on the first non-blank line".into(),
                        ));
                    }
                    return Err(perr(
                        ln,
                        format!(
                            "expected `-1` (start of a dataset), found `{}`",
                            decode_line(&l[..l.len().min(40)]).trim()
                        ),
                    ));
                }
            }
        };
        let Some(start_line) = start_line else { break };
        saw_any = true;
        // dataset type line
        let (tl, tline) = loop {
            match c.next_line() {
                None => {
                    return Err(perr(
                        start_line,
                        "truncated: `-1` at the end of the file with no dataset after it".into(),
                    ))
                }
                Some((ln, l)) if l.trim_ascii().is_empty() => {
                    let _ = ln;
                    continue;
                }
                Some(x) => break x,
            }
        };
        let tstr = decode_line(tline);
        let mut toks = tstr.split_whitespace();
        let kind = toks.next().unwrap_or("").to_string();
        if kind == "-1" {
            // empty dataset `-1 -1`
            continue;
        }
        let binary_hdr: Option<Vec<i64>> = match kind.as_str() {
            "58" => None,
            "58b" | "58B" => Some(toks.filter_map(parse_int).collect()),
            other => {
                // skip to the end marker (keeping the lines of a 164)
                let mut body: Vec<(usize, &[u8])> = Vec::new();
                let mut closed = false;
                while let Some((ln, l)) = c.next_line() {
                    if is_minus_one(l) {
                        closed = true;
                        break;
                    }
                    if other == "164" && !l.trim_ascii().is_empty() {
                        body.push((ln, l));
                    }
                }
                if !closed {
                    return Err(perr(
                        start_line,
                        format!("truncated: dataset {other} (line {tl}) has no closing `-1`"),
                    ));
                }
                if other == "164" {
                    units = Some(UnitSystem::parse(&body, start_line, path)?);
                } else {
                    skipped.push(format!("dataset type {other} at line {tl}"));
                }
                continue;
            }
        };
        let index = raws.len();
        let dname = format!("dataset {index} (UFF {kind} at line {start_line})");
        // records 1..11
        let mut rec: Vec<(usize, &[u8])> = Vec::with_capacity(11);
        for _ in 0..11 {
            match c.next_line() {
                Some((ln, l)) if is_minus_one(l) => {
                    return Err(perr(
                        ln,
                        format!(
                            "truncated: {dname} ends after {} of its 11 header lines",
                            rec.len()
                        ),
                    ))
                }
                Some(x) => rec.push(x),
                None => {
                    return Err(perr(
                        c.line.max(start_line),
                        format!(
                            "truncated: {dname} ends after {} of its 11 header lines",
                            rec.len()
                        ),
                    ))
                }
            }
        }
        let mut warnings = Vec::new();
        let ids: [String; 5] = std::array::from_fn(|k| decode_line(rec[k].1).trim().to_string());
        // record 6
        let (l6, r6) = rec[5];
        let s6 = decode_line(r6);
        let ch6: Vec<char> = s6.chars().collect();
        let toks6: Vec<&str> = s6.split_whitespace().collect();
        let function_type = parse_int(&fixed(&ch6, 0, 5))
            .or_else(|| toks6.first().and_then(|t| parse_int(t)))
            .ok_or_else(|| {
                perr(
                    l6,
                    format!("{dname}: record 6: no function type in `{}`", s6.trim()),
                )
            })?;
        let fixed_nodes = (
            parse_int(&fixed(&ch6, 41, 51)),
            parse_int(&fixed(&ch6, 51, 55)),
            parse_int(&fixed(&ch6, 66, 76)),
            parse_int(&fixed(&ch6, 76, 80)),
        );
        let (resp, refr) = match fixed_nodes {
            (Some(a), Some(b), Some(cn), Some(d)) => (
                (fixed(&ch6, 31, 41), Some(a), Some(b)),
                (fixed(&ch6, 56, 66), Some(cn), Some(d)),
            ),
            _ => {
                let n = toks6.len();
                if n >= 10 {
                    let g = |k: usize| parse_int(toks6[k]);
                    warnings.push("record 6 is not in fixed columns; node numbers read from whitespace-separated fields".into());
                    (
                        (toks6[4].to_string(), g(n - 5), g(n - 4)),
                        (toks6[n - 3].to_string(), g(n - 2), g(n - 1)),
                    )
                } else {
                    warnings.push("record 6: response/reference nodes not readable".into());
                    ((String::new(), None, None), (String::new(), None, None))
                }
            }
        };
        // record 7
        let (l7, r7) = rec[6];
        let mut nums7 = Vec::new();
        let s7 = decode_line(r7);
        let ch7: Vec<char> = s7.chars().collect();
        let fixed_ints = (
            parse_int(&fixed(&ch7, 0, 10)),
            parse_int(&fixed(&ch7, 10, 20)),
            parse_int(&fixed(&ch7, 20, 30)),
        );
        if let (Some(a), Some(b), Some(cc)) = fixed_ints {
            nums7.extend([a as f64, b as f64, cc as f64]);
            let rest: String = ch7.iter().skip(30).collect();
            scan_numbers(rest.as_bytes(), &mut nums7, 6).map_err(|col| {
                perr(
                    l7,
                    format!(
                        "{dname}: record 7: unreadable number at column {}",
                        col + 31
                    ),
                )
            })?;
        } else {
            scan_numbers(r7, &mut nums7, 6).map_err(|col| {
                perr(
                    l7,
                    format!("{dname}: record 7: unreadable number at column {}", col + 1),
                )
            })?;
        }
        if nums7.len() < 5 {
            return Err(perr(
                l7,
                format!("{dname}: record 7 needs ordinate type, point count, spacing, abscissa minimum and increment; found {} numbers", nums7.len()),
            ));
        }
        let ord_type = nums7[0] as i64;
        let n_f = nums7[1];
        let spacing = nums7[2] as i64;
        let (xmin, dx) = (nums7[3], nums7[4]);
        if !matches!(ord_type, 2 | 4 | 5 | 6) {
            return Err(perr(
                l7,
                format!("{dname}: ordinate data type {ord_type} not supported (2 real single, 4 real double, 5 complex single, 6 complex double)"),
            ));
        }
        if !(n_f.is_finite() && n_f >= 1.0 && n_f.fract() == 0.0 && n_f < 1e12) {
            return Err(perr(
                l7,
                format!("{dname}: point count {n_f} is not a positive integer"),
            ));
        }
        let n = n_f as usize;
        let even = match spacing {
            1 => true,
            0 => false,
            s => {
                return Err(perr(
                    l7,
                    format!("{dname}: abscissa spacing {s} (expected 1 even or 0 uneven)"),
                ))
            }
        };
        if even && !(xmin.is_finite() && dx.is_finite()) {
            return Err(perr(
                l7,
                format!("{dname}: abscissa minimum/increment not finite"),
            ));
        }
        if even && n > 1 && dx <= 0.0 {
            return Err(perr(
                l7,
                format!("{dname}: even abscissa increment {dx} is not positive (abscissa must be strictly increasing)"),
            ));
        }
        let axes: [AxisRecord; 4] = std::array::from_fn(|k| parse_axis(rec[7 + k].1));
        let complex = matches!(ord_type, 5 | 6);
        let per = usize::from(complex) + 1 + usize::from(!even);
        let total = n
            .checked_mul(per)
            .ok_or_else(|| perr(l7, format!("{dname}: point count {n} too large")))?;
        // record 12: data
        let mut vals: Vec<f64>;
        let mut data_lines: Vec<(usize, usize)> = Vec::new();
        if let Some(h) = &binary_hdr {
            let byte_order = h.first().copied().unwrap_or(1);
            let fp = h.get(1).copied().unwrap_or(2);
            let n_bytes = h.get(3).copied();
            if fp != 2 {
                return Err(perr(
                    tl,
                    format!("{dname}: floating-point format {fp} not supported (2 = IEEE 754)"),
                ));
            }
            let bpv = if matches!(ord_type, 2 | 5) { 4 } else { 8 };
            let need = total
                .checked_mul(bpv)
                .ok_or_else(|| perr(l7, format!("{dname}: point count {n} too large")))?;
            let avail = bytes.len() - c.pos;
            if need > avail {
                return Err(perr(
                    l7,
                    format!(
                        "truncated: {dname}: header says {n} points ({need} bytes of binary data) but only {avail} bytes follow"
                    ),
                ));
            }
            if let Some(nb) = n_bytes {
                if nb != need as i64 {
                    warnings.push(format!(
                        "58b header says {nb} data bytes but {n} points need {need}: read by the point count"
                    ));
                }
            }
            let data = &bytes[c.pos..c.pos + need];
            // ASCII numbers under a 58b header (an edited or mislabelled file)
            // would be read as IEEE garbage: refuse them.
            let numeric_text = |b: &u8| b.is_ascii_digit() || b" \t\r\n+-.eEdD".contains(b);
            if need >= 32 && data.iter().all(numeric_text) {
                return Err(perr(
                    tl,
                    format!(
                        "{dname}: the header says binary 58b but the {need} data bytes are ASCII numbers: the dataset is ASCII 58 under a 58b header (change `58b` to `58` in its header line)"
                    ),
                ));
            }
            let le = match byte_order {
                1 => true,
                2 => false,
                o => {
                    return Err(perr(
                        tl,
                        format!("{dname}: byte order {o} not supported (1 little, 2 big endian)"),
                    ))
                }
            };
            vals = Vec::with_capacity(total);
            if bpv == 4 {
                for ch in data.chunks_exact(4) {
                    let a: [u8; 4] = ch.try_into().expect("4 bytes");
                    vals.push(f64::from(if le {
                        f32::from_le_bytes(a)
                    } else {
                        f32::from_be_bytes(a)
                    }));
                }
            } else {
                for ch in data.chunks_exact(8) {
                    let a: [u8; 8] = ch.try_into().expect("8 bytes");
                    vals.push(if le {
                        f64::from_le_bytes(a)
                    } else {
                        f64::from_be_bytes(a)
                    });
                }
            }
            // count the lines inside the binary block, then find the closing -1
            c.line += data.iter().filter(|&&b| b == b'\n').count();
            c.pos += need;
            let rest = &bytes[c.pos..];
            let mut found = None;
            let mut k = 0;
            while k + 1 < rest.len() {
                if rest[k] == b'-' && rest[k + 1] == b'1' {
                    let before_ok =
                        k == 0 || matches!(rest[k - 1], b' ' | b'\n' | b'\r' | b'\t' | 0);
                    let after_ok =
                        k + 2 >= rest.len() || matches!(rest[k + 2], b' ' | b'\n' | b'\r' | b'\t');
                    if before_ok && after_ok {
                        found = Some(k);
                        break;
                    }
                }
                k += 1;
            }
            match found {
                Some(k) => {
                    if rest[..k].iter().any(|b| !b.is_ascii_whitespace()) {
                        warnings.push(format!(
                            "{k} bytes of padding after the binary data ignored"
                        ));
                    }
                    c.line += rest[..k].iter().filter(|&&b| b == b'\n').count();
                    c.pos += k;
                    // consume the `-1` line
                    let _ = c.next_line();
                }
                None => {
                    if rest.iter().all(|b| b.is_ascii_whitespace()) {
                        warnings.push("no closing `-1` after the binary data".into());
                        c.pos = bytes.len();
                    } else {
                        return Err(perr(
                            c.line.max(start_line),
                            format!("{dname}: no closing `-1` after {n} points of binary data"),
                        ));
                    }
                }
            }
        } else {
            vals = Vec::with_capacity(total.min(bytes.len() / 2 + 1));
            let mut closed = false;
            let mut extra = false;
            while let Some((ln, l)) = c.next_line() {
                if is_minus_one(l) {
                    closed = true;
                    break;
                }
                if vals.len() >= total {
                    if !l.trim_ascii().is_empty() {
                        extra = true;
                    }
                    continue;
                }
                let before = vals.len();
                scan_numbers(l, &mut vals, total).map_err(|col| {
                    perr(
                        ln,
                        format!(
                            "{dname}: column {}: `{}` is not a number",
                            col + 1,
                            decode_line(&l[col..(col + 20).min(l.len())]).trim()
                        ),
                    )
                })?;
                if vals.len() > before {
                    data_lines.push((before, ln));
                }
            }
            if vals.len() < total {
                return Err(perr(
                    start_line,
                    format!(
                        "truncated: {dname}: header says {n} points ({total} values) but only {} values {}",
                        vals.len(),
                        if closed { "before the closing `-1`" } else { "before the end of the file" }
                    ),
                ));
            }
            if extra {
                warnings.push(format!(
                    "values after the {n} points the header announces were ignored"
                ));
            }
            if !closed {
                warnings.push("no closing `-1` at the end of the file".into());
            }
        }
        // split into abscissa and ordinate
        let mut x = Vec::with_capacity(n);
        let mut y = Vec::with_capacity(n);
        for k in 0..n {
            let row = &vals[k * per..(k + 1) * per];
            let (xa, rest) = if even {
                (xmin + k as f64 * dx, row)
            } else {
                (row[0], &row[1..])
            };
            x.push(xa);
            y.push(if complex {
                Complex64::new(rest[0], rest[1])
            } else {
                Complex64::new(rest[0], 0.0)
            });
        }
        raws.push(Raw {
            index,
            start_line,
            binary: binary_hdr.as_ref().map(|h| {
                format!(
                    "{}, {}",
                    if h.first() == Some(&2) {
                        "big-endian"
                    } else {
                        "little-endian"
                    },
                    if matches!(ord_type, 2 | 5) {
                        "float32"
                    } else {
                        "float64"
                    }
                )
            }),
            ids,
            function_type,
            resp,
            refr,
            ord_type,
            even,
            xmin,
            dx,
            axes,
            x,
            y,
            warnings,
            units: units.clone(),
            data_lines,
        });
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
        out.push(to_frf(raw, path, options, &skipped)?);
    }
    attach_coherence(&mut out);
    Ok(out)
}

fn ordinate_type_name(t: i64) -> &'static str {
    match t {
        2 => "real single",
        4 => "real double",
        5 => "complex single",
        6 => "complex double",
        _ => "unknown",
    }
}

/// FRF quantity implied by the axis codes (numerator over force).
fn codes_quantity(function_type: i64, num: i64, den: i64) -> Option<Quantity> {
    let force_den = matches!(den, 13 | 9) || (function_type == 4 && matches!(den, 0 | 1));
    if !force_den {
        return None;
    }
    match num {
        8 => Some(Quantity::Receptance),
        11 => Some(Quantity::Mobility),
        12 => Some(Quantity::Accelerance),
        _ => None,
    }
}

fn to_frf(mut raw: Raw, path: &Path, options: &LoadOptions, skipped: &[String]) -> Result<Frf> {
    let perr = |msg: String| Error::parse(path, Some(raw.start_line), msg);
    let dname = format!("dataset {}", raw.index);
    let mut warnings = std::mem::take(&mut raw.warnings);
    if raw.index == 0 && !skipped.is_empty() {
        warnings.push(format!("skipped non-58 datasets: {}", skipped.join(", ")));
    }
    let [ax, num, den, z] = &raw.axes;
    // (an unknown abscissa code gets the "not frequency" warning below)
    for (rec, what, a) in [
        (9, "ordinate numerator", num),
        (10, "ordinate denominator", den),
        (11, "z axis", z),
    ] {
        if data_type_name(a.code) == "other" {
            warnings.push(format!(
                "record {rec} ({what}): unknown UFF data type code {} ignored (unit label `{}`)",
                a.code,
                none_if_empty(&a.unit).unwrap_or("none")
            ));
        }
    }
    let num_unit = none_if_empty(&num.unit);
    let den_unit = none_if_empty(&den.unit);
    let label_text: Option<String> = match (num_unit, den_unit) {
        (Some(a), Some(b)) => Some(format!("({a})/({b})")),
        (Some(a), None) => Some(a.to_string()),
        (None, Some(b)) => Some(format!("1/({b})")),
        (None, None) => None,
    };
    let shown_unit: Option<String> = match (num_unit, den_unit) {
        (Some(a), Some(b)) => Some(format!("{a}/{b}")),
        (Some(a), None) => Some(a.to_string()),
        (None, Some(b)) => Some(format!("1/{b}")),
        (None, None) => None,
    };
    let label_dims = label_text.as_deref().map(units::parse_dims);
    let label_frf = match &label_dims {
        Some(Ok(d)) => d.quantity().map(|q| (q, d.scale)),
        _ => None,
    };
    // numerator label a motion, denominator a force by code or label
    let label_motion = match (
        num_unit.map(units::parse_dims),
        den_unit.map(units::parse_dims),
    ) {
        (Some(Ok(nd)), None) if matches!(den.code, 13 | 9) => nd.motion().map(|q| (q, nd.scale)),
        (Some(Ok(nd)), Some(Ok(dd))) if dd.is_force() => {
            nd.motion().map(|q| (q, nd.scale / dd.scale))
        }
        _ => None,
    };
    let codes_q = codes_quantity(raw.function_type, num.code, den.code);
    // Where the labels do not give the unit, the last dataset 164 does; without one, SI.
    let units164 = raw.units.clone();
    let assumed_frf_scale = units164.as_ref().map_or(1.0, UnitSystem::frf_to_si);
    let assumed_from = |q: Quantity| match &units164 {
        Some(u) if u.is_si() => format!("SI {} from {}", q.si_unit(), u.describe()),
        Some(u) => format!(
            "{} × {} (file units of {})",
            q.si_unit(),
            u.frf_to_si(),
            u.describe()
        ),
        None => format!("SI {} assumed (no dataset 164)", q.si_unit()),
    };
    let assumed_unit = |q: Quantity| match &units164 {
        Some(u) if !u.is_si() => format!("{} ×{}", q.si_unit(), 1.0 / u.frf_to_si()),
        _ => q.si_unit().to_string(),
    };
    let is_frf = raw.function_type == 4
        || (raw.function_type == 0 && (codes_q.is_some() || label_frf.is_some()));

    let mut labels = std::collections::BTreeMap::new();
    for (k, id) in raw.ids.iter().enumerate() {
        labels.insert(format!("id{}", k + 1), id.clone());
    }
    labels.insert("function_type".into(), raw.function_type.to_string());
    labels.insert(
        "function".into(),
        function_type_name(raw.function_type).into(),
    );
    labels.insert(
        "ordinate_type".into(),
        ordinate_type_name(raw.ord_type).into(),
    );
    labels.insert(
        "abscissa_spacing".into(),
        if raw.even { "even" } else { "uneven" }.into(),
    );
    if raw.even {
        labels.insert("abscissa_min".into(), format!("{:e}", raw.xmin));
        labels.insert("abscissa_increment".into(), format!("{:e}", raw.dx));
    }
    labels.insert(
        "axis_codes".into(),
        format!("{}/{}/{}", ax.code, num.code, den.code),
    );
    for (name, a) in [("abscissa", ax), ("ordinate", num), ("denominator", den)] {
        labels.insert(format!("{name}_label"), a.label.clone());
        labels.insert(format!("{name}_unit"), a.unit.clone());
        labels.insert(format!("{name}_data_type"), data_type_name(a.code).into());
    }
    if let Some(u) = &units164 {
        labels.insert("unit_system".into(), u.describe());
    }
    labels.insert("response_entity".into(), raw.resp.0.clone());
    labels.insert("reference_entity".into(), raw.refr.0.clone());
    labels.insert("record_line".into(), raw.start_line.to_string());
    if let Some(b) = &raw.binary {
        labels.insert("binary".into(), b.clone());
    }

    let (quantity, scale, unit_text): (Quantity, f64, String);
    if is_frf {
        labels.insert("kind".into(), "frf".into());
        if ax.code != 18 && ax.code != 0 {
            warnings.push(format!(
                "abscissa axis code {} ({}) is not frequency (18); read as Hz",
                ax.code,
                data_type_name(ax.code)
            ));
        }
        let file: Option<(Quantity, f64, String)> = match (codes_q, label_frf.or(label_motion)) {
            (Some(q), Some((lq, s))) if lq == q => Some((q, s, shown_unit.clone().unwrap_or_default())),
            (Some(q), Some((lq, _))) => {
                warnings.push(format!(
                    "axis codes {}/{} say {q} but the unit labels `{}` say {lq}: axis codes used, {}",
                    num.code,
                    den.code,
                    shown_unit.as_deref().unwrap_or(""),
                    assumed_from(q)
                ));
                Some((q, assumed_frf_scale, assumed_unit(q)))
            }
            (Some(q), None) => {
                match &label_text {
                    None => warnings.push(format!(
                        "unit labels empty: {} from axis codes {}/{}",
                        assumed_from(q),
                        num.code,
                        den.code
                    )),
                    Some(_) => warnings.push(format!(
                        "unit labels `{}` not understood: {} from axis codes {}/{}",
                        shown_unit.as_deref().unwrap_or(""),
                        assumed_from(q),
                        num.code,
                        den.code
                    )),
                }
                Some((q, assumed_frf_scale, assumed_unit(q)))
            }
            (None, Some((q, s))) => Some((q, s, shown_unit.clone().unwrap_or_default())),
            (None, None) => match (&label_dims, &label_text) {
                (Some(Err(_)), Some(_)) if options.unit.is_none() && options.quantity.is_none() => {
                    return Err(perr(format!(
                        "{dname}: unknown unit `{}` in the ordinate unit labels (axis codes {}/{} do not give the quantity); give the unit to assume",
                        shown_unit.as_deref().unwrap_or(""),
                        num.code,
                        den.code
                    )))
                }
                (Some(Ok(_)), Some(_)) if options.unit.is_none() && options.quantity.is_none() => {
                    return Err(perr(format!(
                        "{dname}: unit `{}` is not a receptance, mobility or accelerance unit; give the quantity or unit to assume",
                        shown_unit.as_deref().unwrap_or("")
                    )))
                }
                _ => None,
            },
        };
        if let (Some(u), Some((_, s, fu)), Some(_)) = (&units164, &file, label_frf.or(label_motion))
        {
            if ((s / u.frf_to_si()) - 1.0).abs() > 1e-9 {
                warnings.push(format!(
                    "unit labels `{fu}` used; they disagree with {} (factor {} to SI, the labels give {s})",
                    u.describe(),
                    u.frf_to_si()
                ));
            }
        }
        let opt = options.parsed_unit()?;
        (quantity, scale, unit_text) = match (opt, options.quantity, file) {
            (Some((q, s)), _, f) => {
                let u = options.unit.clone().unwrap_or_default();
                if let Some((fq, fs, fu)) = f {
                    if (fq, fs) != (q, s) {
                        warnings.push(format!(
                            "the unit `{u}` given overrides the file's `{fu}` ({fq})"
                        ));
                    }
                }
                (q, s, u)
            }
            (None, Some(q), Some((fq, fs, fu))) => {
                if fq == q {
                    (q, fs, fu)
                } else {
                    warnings.push(format!(
                        "the quantity {q} given overrides the file's {fq}; values read in {}",
                        assumed_unit(q)
                    ));
                    (q, assumed_frf_scale, assumed_unit(q))
                }
            }
            (None, Some(q), None) => (q, assumed_frf_scale, assumed_unit(q)),
            (None, None, Some(f)) => f,
            (None, None, None) => {
                warnings.push(format!(
                    "neither axis codes ({}/{}) nor unit labels give the quantity: read as mobility, {} (give the quantity or unit to assume)",
                    num.code,
                    den.code,
                    assumed_from(Quantity::Mobility)
                ));
                (
                    Quantity::Mobility,
                    assumed_frf_scale,
                    assumed_unit(Quantity::Mobility),
                )
            }
        };
    } else {
        let kind = function_type_name(raw.function_type);
        labels.insert("kind".into(), kind.into());
        let motion_scale = units164.as_ref().map_or(1.0, UnitSystem::motion_to_si);
        let motion = match num.code {
            8 => Some((Quantity::Receptance, motion_scale)),
            11 => Some((Quantity::Mobility, motion_scale)),
            12 => Some((Quantity::Accelerance, motion_scale)),
            _ => None,
        };
        let label_m = num_unit
            .and_then(|u| units::parse_dims(u).ok())
            .and_then(|d| d.motion().map(|q| (q, d.scale)));
        let m = match (motion, label_m) {
            (Some((q, _)), Some((lq, s))) if q == lq => Some((q, s)),
            (Some(m), _) => Some(m),
            (None, l) => l,
        };
        let abscissa = if ax.code == 17 || none_if_empty(&ax.unit) == Some("s") {
            "time in s"
        } else {
            "the file's abscissa"
        };
        match m {
            Some((q, s)) => {
                let si = match q {
                    Quantity::Receptance => "m",
                    Quantity::Mobility => "m/s",
                    Quantity::Accelerance => "m/s^2",
                };
                labels.insert("ordinate_si".into(), format!("{si} (converted to SI)"));
                warnings.push(format!(
                    "not an FRF (function type {}, {kind}): the ordinate is {}, values in SI ({si}); `frequency_hz` holds {abscissa}",
                    raw.function_type,
                    data_type_name(match q {
                        Quantity::Receptance => 8,
                        Quantity::Mobility => 11,
                        Quantity::Accelerance => 12,
                    }),
                ));
                (quantity, scale, unit_text) = (q, s, shown_unit.clone().unwrap_or_default());
            }
            None => {
                labels.insert("ordinate_si".into(), "as written (no SI conversion)".into());
                warnings.push(format!(
                    "not an FRF (function type {}, {kind}, unit `{}`): values kept as written; the quantity `mobility` is a placeholder; `frequency_hz` holds {abscissa}",
                    raw.function_type,
                    shown_unit.as_deref().unwrap_or("none")
                ));
                (quantity, scale, unit_text) = (
                    Quantity::Mobility,
                    1.0,
                    shown_unit.clone().unwrap_or_default(),
                );
            }
        }
    }

    // checks with the data line (ASCII) or the record (58b) named
    let per = raw.per_point();
    let x_at = |k: usize| k * per;
    let at = |i: usize, msg: String| Error::parse(path, Some(raw.value_line(i)), msg);
    for k in 0..raw.x.len() {
        let xv = raw.x[k];
        if !xv.is_finite() {
            return Err(at(
                x_at(k),
                format!("{dname}: abscissa point {} is not finite", k + 1),
            ));
        }
        if k > 0 && xv <= raw.x[k - 1] {
            return Err(at(x_at(k), format!(
                "{dname}: abscissa point {} ({xv}) is not above point {} ({}): the abscissa must be strictly increasing",
                k + 1,
                k,
                raw.x[k - 1]
            )));
        }
        let v = raw.y[k];
        if !(v.re.is_finite() && v.im.is_finite()) {
            // the first bad value of the point: re (after x when uneven), then im
            let re_at = x_at(k) + usize::from(!raw.even);
            let bad = if v.re.is_finite() { re_at + 1 } else { re_at };
            return Err(at(
                bad,
                format!(
                    "{dname}: point {} (x = {xv}): value is NaN or infinite",
                    k + 1
                ),
            ));
        }
    }
    if raw.x[0] < 0.0 {
        return Err(perr(format!(
            "{dname}: abscissa starts at {} (negative){}",
            raw.x[0],
            if is_frf {
                " frequency"
            } else {
                "; tyrefit stores the abscissa as a non-negative axis"
            }
        )));
    }
    let binary = raw.binary.is_some();
    // the data line of the first zero point's real part (ASCII; a 58b record has
    // no data lines), for the zero-value warning
    let zero_line = raw
        .y
        .iter()
        .position(|v| {
            let v = v * scale;
            v.re == 0.0 && v.im == 0.0
        })
        .filter(|_| !binary)
        .map(|k| raw.value_line(k * per + usize::from(!raw.even)));
    let values: Vec<Complex64> = raw.y.into_iter().map(|v| v * scale).collect();
    if let Some(i) = values
        .iter()
        .position(|v| !(v.re.is_finite() && v.im.is_finite()))
    {
        return Err(perr(format!(
            "{dname}: point {}: value overflows after unit conversion",
            i + 1
        )));
    }
    let mut frf = Frf::with_parts(
        raw.x,
        values,
        quantity,
        None,
        FrfMetadata {
            source_path: Some(path.display().to_string()),
            format: if binary { "uff58b" } else { "uff58" }.into(),
            dataset_index: Some(raw.index),
            response_node: raw.resp.1,
            response_direction: raw.resp.2,
            reference_node: raw.refr.1,
            reference_direction: raw.refr.2,
            original_unit: Some(unit_text),
            labels,
            warnings,
        },
    )
    .map_err(|e| perr(format!("{dname}: {e}")))?;
    if is_frf {
        if let Some(w) = super::zero_value_warning(&frf, |_| zero_line) {
            frf.metadata_mut().warnings.push(w);
        }
    }
    Ok(frf)
}

fn attach_coherence(all: &mut [Frf]) {
    let dof = |f: &Frf| {
        (
            f.metadata().response_node,
            f.metadata().response_direction,
            f.metadata().reference_node,
            f.metadata().reference_direction,
        )
    };
    let cohs: Vec<usize> = (0..all.len())
        .filter(|&i| {
            all[i]
                .metadata()
                .labels
                .get("function_type")
                .map(String::as_str)
                == Some("6")
        })
        .collect();
    for ci in cohs {
        let target = (0..all.len()).find(|&j| {
            super::is_frf(&all[j])
                && all[j].coherence().is_none()
                && dof(&all[j]) == dof(&all[ci])
                && all[j].frequency_hz() == all[ci].frequency_hz()
        });
        if let Some(j) = target {
            let c: Vec<f64> = all[ci].values().iter().map(|v| v.re).collect();
            // same grid, finite values: the coherence is valid for dataset j
            if let Ok(with) = all[j].clone().with_coherence(c) {
                all[j] = with;
                all[j]
                    .metadata_mut()
                    .labels
                    .insert("coherence_from_dataset".into(), ci.to_string());
            }
        }
    }
}

/// Fortran-like `E` format: `width` characters, `decimals` digits after the
/// point, exponent with sign and at least two digits (` 1.23456789012e-06`).
fn fmt_e(v: f64, width: usize, decimals: usize) -> String {
    let s = format!("{:.*e}", decimals, v);
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let ev: i32 = e.parse().unwrap_or(0);
    let t = format!("{m}e{}{:02}", if ev < 0 { '-' } else { '+' }, ev.abs());
    format!("{t:>width$}")
}

fn pad80(s: &str) -> String {
    let t: String = s
        .chars()
        .filter(|c| *c != '\n' && *c != '\r')
        .take(80)
        .collect();
    format!("{t:<80}")
}

fn entity(s: &str) -> String {
    let t: String = s
        .chars()
        .filter(|c| c.is_ascii() && !c.is_ascii_control())
        .take(10)
        .collect();
    if t.trim().is_empty() {
        "NONE".to_string()
    } else {
        t
    }
}

/// The UFF58 ASCII text (complex double, function type 4) of FRFs, one
/// dataset each. Values are written in SI (`4E20.12`, 12 significant digits,
/// UFF's double-precision format); axis codes 18 / (8, 11 or 12) / 13.
/// An even grid (abscissa `min + i·inc` reproduced to 1e-9 of the
/// resolution from the `E13.5` header fields) is written as even abscissa;
/// any other grid is written uneven as `x, re, im` triplets in `3E20.12`
/// (wider than the standard `E13.5` abscissa field, so no precision is lost).
/// Coherence, when present, follows its FRF as a function type 6 dataset
/// (real double, same DOFs), which the reader attaches back.
pub fn to_uff58_string(frfs: &[Frf]) -> String {
    let mut s = String::new();
    write_si_units(&mut s);
    for frf in frfs {
        write_dataset(&mut s, frf, false);
        if frf.coherence().is_some() {
            write_dataset(&mut s, frf, true);
        }
    }
    s
}

/// A dataset 164 declaring SI units (factors 1), so that a reader that honours
/// 164 does not apply its own default unit system to the values.
fn write_si_units(s: &mut String) {
    let _ = writeln!(s, "{:>6}", -1);
    let _ = writeln!(s, "{:>6}", 164);
    let _ = writeln!(s, "{:>10}{:<20}{:>10}", 1, "SI: Meter (newton)", 2);
    let _ = writeln!(
        s,
        "{}{}{}",
        fortran_d25(1.0),
        fortran_d25(1.0),
        fortran_d25(1.0)
    );
    let _ = writeln!(s, "{}", fortran_d25(273.15));
    let _ = writeln!(s, "{:>6}", -1);
}

/// `D25.17`-style field: 25 characters, 17 significant digits after the point.
fn fortran_d25(v: f64) -> String {
    let t = format!("{v:.16e}");
    let (m, e) = t.split_once('e').unwrap_or((&t, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    format!(
        "{:>25}",
        format!("{m}D{}{:02}", if e < 0 { '-' } else { '+' }, e.abs())
    )
}

/// One dataset: the FRF (function type 4, complex double) or, with
/// `coherence`, its coherence (function type 6, real double, same DOFs).
fn write_dataset(s: &mut String, frf: &Frf, coherence: bool) {
    let md = &frf.metadata();
    let id = |k: &str, default: &str| -> String {
        md.labels
            .get(k)
            .filter(|v| !v.trim().is_empty())
            .cloned()
            .unwrap_or_else(|| default.to_string())
    };
    let _ = writeln!(s, "{:>6}", -1);
    let _ = writeln!(s, "{:>6}", 58);
    let _ = writeln!(s, "{}", pad80(&id("id1", "tyrefit export")));
    let _ = writeln!(
        s,
        "{}",
        pad80(
            &md.source_path
                .clone()
                .map(|p| format!("from {p}"))
                .unwrap_or_else(|| "NONE".into())
        )
    );
    let _ = writeln!(s, "{}", pad80("NONE"));
    let what = if coherence {
        format!("coherence of the {}", frf.quantity())
    } else {
        format!("{} in {}", frf.quantity(), frf.quantity().si_unit())
    };
    let _ = writeln!(s, "{}", pad80(&what));
    let _ = writeln!(s, "{}", pad80("NONE"));
    let _ = writeln!(
        s,
        "{:>5}{:>10}{:>5}{:>10} {:<10}{:>10}{:>4} {:<10}{:>10}{:>4}",
        if coherence { 6 } else { 4 },
        0,
        0,
        0,
        entity(
            md.labels
                .get("response_entity")
                .map(String::as_str)
                .unwrap_or("")
        ),
        md.response_node.unwrap_or(0),
        md.response_direction.unwrap_or(0),
        entity(
            md.labels
                .get("reference_entity")
                .map(String::as_str)
                .unwrap_or("")
        ),
        md.reference_node.unwrap_or(0),
        md.reference_direction.unwrap_or(0)
    );
    let n = frf.len();
    let f = &frf.frequency_hz();
    let xmin_txt = fmt_e(f[0], 13, 5);
    let dx = if n > 1 {
        (f[n - 1] - f[0]) / (n - 1) as f64
    } else {
        1.0
    };
    let dx_txt = fmt_e(dx, 13, 5);
    let even = {
        let x0: f64 = xmin_txt.trim().parse().unwrap_or(f64::NAN);
        let d0: f64 = dx_txt.trim().parse().unwrap_or(f64::NAN);
        let tol = 1e-9 * d0.abs().max(f64::MIN_POSITIVE);
        d0 > 0.0 && (0..n).all(|i| (x0 + i as f64 * d0 - f[i]).abs() <= tol)
    };
    let zero = fmt_e(0.0, 13, 5);
    let _ = writeln!(
        s,
        "{:>10}{:>10}{:>10}{}{}{}",
        if coherence { 4 } else { 6 },
        n,
        if even { 1 } else { 0 },
        if even { &xmin_txt } else { &zero },
        if even { &dx_txt } else { &zero },
        zero
    );
    let (code, label, unit) = match (coherence, frf.quantity()) {
        (true, _) => (0, "Coherence", "NONE"),
        (false, Quantity::Receptance) => (8, "Displacement", "m"),
        (false, Quantity::Mobility) => (11, "Velocity", "m/s"),
        (false, Quantity::Accelerance) => (12, "Acceleration", "m/s^2"),
    };
    let axis = |s: &mut String, code: i64, le: i64, fe: i64, label: &str, unit: &str| {
        let _ = writeln!(s, "{code:>10}{le:>5}{fe:>5}{:>5} {label:<20} {unit:<20}", 0);
    };
    axis(s, 18, 0, 0, "Frequency", "Hz");
    if coherence {
        axis(s, 0, 0, 0, label, unit);
        axis(s, 0, 0, 0, "NONE", "NONE");
    } else {
        axis(s, code, 1, 0, label, unit);
        axis(s, 13, 0, 1, "Force", "N");
    }
    axis(s, 0, 0, 0, "NONE", "NONE");
    // values per point: (x if uneven), re, (im if complex); 4 per line even, one point per line uneven
    let coh = frf.coherence().unwrap_or(&[]);
    let mut k = 0;
    for (i, &fi) in f.iter().enumerate() {
        let mut row: Vec<f64> = Vec::with_capacity(3);
        if !even {
            row.push(fi);
        }
        if coherence {
            row.push(coh.get(i).copied().unwrap_or(0.0));
        } else {
            row.push(frf.values()[i].re);
            row.push(frf.values()[i].im);
        }
        for x in row {
            s.push_str(&fmt_e(x, 20, 11));
            k += 1;
            if even && k % 4 == 0 {
                s.push('\n');
            }
        }
        if !even {
            s.push('\n');
        }
    }
    if even && k % 4 != 0 {
        s.push('\n');
    }
    let _ = writeln!(s, "{:>6}", -1);
}

/// Write FRFs as UFF58 ASCII ([`to_uff58_string`]) atomically.
pub fn write_uff58(path: &Path, frfs: &[Frf]) -> Result<()> {
    if frfs.is_empty() {
        return Err(Error::Data(format!("{}: nothing to write", path.display())));
    }
    super::write_atomic(path, to_uff58_string(frfs).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scanner_handles_fortran_forms() {
        let mut v = Vec::new();
        scan_numbers(
            b" -1.47553E-02-1.72957E-02 1.0D+03 0.00000E+000 2.5-100 7",
            &mut v,
            100,
        )
        .unwrap();
        assert_eq!(v, vec![-1.47553e-2, -1.72957e-2, 1e3, 0.0, 2.5e-100, 7.0]);
        v.clear();
        assert_eq!(scan_numbers(b" 1.0 x2", &mut v, 100), Err(5));
        v.clear();
        scan_numbers(b"1.0 2.0 3.0", &mut v, 2).unwrap();
        assert_eq!(v.len(), 2);
    }

    #[test]
    fn e_format() {
        assert_eq!(fmt_e(1.11340282863e-06, 20, 11), "   1.11340282863e-06");
        assert_eq!(fmt_e(20.0, 13, 5), "  2.00000e+01");
        assert_eq!(fmt_e(-1e-100, 20, 11), " -1.00000000000e-100");
    }
}
