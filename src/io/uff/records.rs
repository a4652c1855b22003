//! Records: the file split into datasets between `-1` lines, line by line
//! (1-based line numbers, CR/LF tolerated), and the field readers every
//! record uses: fixed-width columns, integers, and a number scanner for
//! Fortran output (`D` exponents, exponents without the letter, numbers run
//! together in fixed-width columns).

use std::path::Path;

use crate::error::{Error, Result};

/// A byte cursor over lines, counting 1-based line numbers.
pub(super) struct Cursor<'a> {
    /// The whole file.
    pub b: &'a [u8],
    /// Byte offset of the next line.
    pub pos: usize,
    /// Number of the last line read (0 before the first).
    pub line: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `b`.
    pub fn new(b: &'a [u8]) -> Self {
        Self { b, pos: 0, line: 0 }
    }

    /// The next line without its terminator (`\n`, `\r\n`); None at the end.
    pub fn next_line(&mut self) -> Option<(usize, &'a [u8])> {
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

pub(super) fn is_minus_one(l: &[u8]) -> bool {
    l.trim_ascii() == b"-1"
}

/// Decode a label line: UTF-8 when valid, else Latin-1.
pub(super) fn decode_line(b: &[u8]) -> String {
    match std::str::from_utf8(b) {
        Ok(s) => s.to_string(),
        Err(_) => b.iter().map(|&c| c as char).collect(),
    }
}

/// Fixed-width field `[a, b)` in characters, trimmed.
pub(super) fn fixed(chars: &[char], a: usize, b: usize) -> String {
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
pub(super) fn scan_numbers(
    line: &[u8],
    out: &mut Vec<f64>,
    limit: usize,
) -> std::result::Result<(), usize> {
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
            crate::io::csv::fast_f64(t).or_else(|| {
                std::str::from_utf8(t)
                    .ok()
                    .and_then(|s| s.parse::<f64>().ok())
            })
        } else {
            crate::io::csv::fast_f64(tok).or_else(|| {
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

pub(super) fn parse_int(s: &str) -> Option<i64> {
    let t = s.trim();
    t.parse::<i64>().ok().or_else(|| {
        t.parse::<f64>()
            .ok()
            .filter(|v| v.fract() == 0.0 && v.abs() < 1e15)
            .map(|v| v as i64)
    })
}

/// One dataset's start, as [`next_block`] finds it.
#[derive(Debug)]
pub(super) enum Block<'a> {
    /// `-1` then `-1`: an empty dataset.
    Empty,
    /// A dataset 164 (units): its start line and its non-blank lines.
    Units {
        /// The line of its `-1`.
        start_line: usize,
        /// Its records.
        lines: Vec<(usize, &'a [u8])>,
    },
    /// Another dataset type, skipped: its type and the line of its type line.
    Other {
        /// The dataset type as written (`15`, `2411`, ...).
        kind: String,
        /// The line of its type line.
        line: usize,
    },
    /// A dataset 58 or 58b; the cursor is at its record 1.
    Function {
        /// The line of its `-1`.
        start_line: usize,
        /// The line of its type line (`58`, `58b …`).
        type_line: usize,
        /// `58`, `58b` or `58B`.
        kind: String,
        /// The numbers after `58b` (byte order, floating-point format, ASCII
        /// lines, bytes, …); None for ASCII 58.
        binary: Option<Vec<i64>>,
    },
}

/// The next dataset of the file: find its `-1` start marker (an error for
/// anything else but blank lines; `first` says no dataset was found yet), read
/// its type line, and skip a dataset that is not 58/58b to its closing `-1`
/// (keeping the lines of a 164). None at the end of the file.
pub(super) fn next_block<'a>(
    c: &mut Cursor<'a>,
    first: bool,
    path: &Path,
) -> Result<Option<Block<'a>>> {
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let start_line = loop {
        let Some((ln, l)) = c.next_line() else {
            return Ok(None);
        };
        if l.trim_ascii().is_empty() {
            continue;
        }
        if is_minus_one(l) {
            break ln;
        }
        if first {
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
    };
    // dataset type line
    let (tl, tline) = loop {
        match c.next_line() {
            None => {
                return Err(perr(
                    start_line,
                    "truncated: `-1` at the end of the file with no dataset after it".into(),
                ))
            }
            Some((_, l)) if l.trim_ascii().is_empty() => continue,
            Some(x) => break x,
        }
    };
    let tstr = decode_line(tline);
    let mut toks = tstr.split_whitespace();
    let kind = toks.next().unwrap_or("").to_string();
    match kind.as_str() {
        "-1" => Ok(Some(Block::Empty)),
        "58" => Ok(Some(Block::Function {
            start_line,
            type_line: tl,
            kind,
            binary: None,
        })),
        "58b" | "58B" => Ok(Some(Block::Function {
            start_line,
            type_line: tl,
            binary: Some(toks.filter_map(parse_int).collect()),
            kind,
        })),
        other => {
            // skip to the end marker (keeping the lines of a 164)
            let mut lines: Vec<(usize, &[u8])> = Vec::new();
            let mut closed = false;
            while let Some((ln, l)) = c.next_line() {
                if is_minus_one(l) {
                    closed = true;
                    break;
                }
                if other == "164" && !l.trim_ascii().is_empty() {
                    lines.push((ln, l));
                }
            }
            if !closed {
                return Err(perr(
                    start_line,
                    format!("truncated: dataset {other} (line {tl}) has no closing `-1`"),
                ));
            }
            Ok(Some(if other == "164" {
                Block::Units { start_line, lines }
            } else {
                Block::Other {
                    kind: other.to_string(),
                    line: tl,
                }
            }))
        }
    }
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
}
