//! Lexing: decoding, blank and comment lines (`#`, `%`, `//`, with their
//! `key=value` pairs), the text lines before the data (preamble, header,
//! units row), the first data line, and from it the [`Dialect`]: delimiter
//! (`,` `;` tab or whitespace), decimal comma, column count. Fields are split
//! here too (double quotes, whitespace headers with bracketed units).

use std::path::Path;

use super::number::{parse_complex, parse_real};
use super::truncate;
use crate::error::{Error, Result};

/// The field delimiter of a delimited file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Delimiter {
    /// `,`
    Comma,
    /// `;` (a decimal comma is then allowed)
    Semicolon,
    /// A tab (a decimal comma is then allowed)
    Tab,
    /// Runs of spaces or tabs.
    Whitespace,
}

impl Delimiter {
    /// The delimiter's name in messages and in `labels["delimiter"]`.
    pub fn name(self) -> &'static str {
        match self {
            Delimiter::Comma => "comma",
            Delimiter::Semicolon => "semicolon",
            Delimiter::Tab => "tab",
            Delimiter::Whitespace => "whitespace",
        }
    }
    /// True when a `,` in a number is its decimal separator (`;` or tab delimiters).
    pub fn decimal_comma_allowed(self) -> bool {
        matches!(self, Delimiter::Semicolon | Delimiter::Tab)
    }
}

pub(super) fn detect_delim(line: &str) -> Delimiter {
    if line.contains(';') {
        Delimiter::Semicolon
    } else if line.contains('\t') {
        Delimiter::Tab
    } else if line.contains(',') {
        Delimiter::Comma
    } else {
        Delimiter::Whitespace
    }
}

/// Split a line into trimmed fields. A trailing empty field (line ending in a
/// delimiter) is dropped. A field in double quotes (Excel, pandas `QUOTE_ALL`:
/// `"10","1.5e-6"`) is its text between the quotes, and a delimiter inside the
/// quotes does not split it (`""` inside stays as written).
pub(super) fn split_fields<'a>(line: &'a str, d: Delimiter, out: &mut Vec<&'a str>) {
    out.clear();
    let quoted = line.as_bytes().contains(&b'"');
    match d {
        Delimiter::Whitespace if quoted => {
            out.extend(line.split_ascii_whitespace().map(unquote));
        }
        Delimiter::Whitespace => out.extend(line.split_ascii_whitespace()),
        _ => {
            let c = match d {
                Delimiter::Comma => b',',
                Delimiter::Semicolon => b';',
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
pub(super) fn split_header_ws(line: &str) -> Vec<String> {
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

pub(super) fn is_comment(line: &str) -> bool {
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
pub(super) fn decode(bytes: &[u8]) -> std::borrow::Cow<'_, str> {
    let b = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(b) {
        Ok(s) => std::borrow::Cow::Borrowed(s),
        Err(_) => std::borrow::Cow::Owned(b.iter().map(|&c| c as char).collect()),
    }
}

/// The dialect of a delimited file, detected from its first data line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dialect {
    /// The field delimiter.
    pub delimiter: Delimiter,
    /// True when numbers are read with a decimal comma: the delimiter allows
    /// one ([`Delimiter::decimal_comma_allowed`]) and the data hold a `,`.
    pub decimal_comma: bool,
    /// The 1-based line number of the first data line.
    pub first_data_line: usize,
    /// Number of fields on the first data line (every data line must have as many).
    pub columns: usize,
}

/// A file split into its parts by [`lex`].
#[derive(Debug)]
pub(super) struct Lexed<'t> {
    /// What was detected from the first data line.
    pub dialect: Dialect,
    /// `key`/`value` pairs of the comment lines before the data, with their
    /// line, in file order (a comment without pairs is the key `comment`).
    pub comments: Vec<(String, String, usize)>,
    /// The other non-blank lines before the data (preamble, header, units
    /// row), with their line numbers.
    pub text_lines: Vec<(usize, &'t str)>,
    /// The text from the first data line to the end.
    pub data: &'t str,
    /// The fields of the first data line.
    pub first_fields: Vec<&'t str>,
}

/// Split decoded text into comments, text lines and data, and detect the
/// dialect from the first line whose fields are all numbers. An error names
/// the line when there are no data rows (empty file, only comments, text).
pub(super) fn lex<'t>(text: &'t str, path: &Path) -> Result<Lexed<'t>> {
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let mut comments: Vec<(String, String, usize)> = Vec::new();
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
                comments.push(("comment".into(), body.to_string(), line_no));
            } else {
                comments.extend(pairs.into_iter().map(|(k, v)| (k, v, line_no)));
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
    let Some((data_offset, first_data_line)) = data_start else {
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
        });
    };
    let data = &text[data_offset..];
    let first_line = data
        .split('\n')
        .next()
        .unwrap_or("")
        .trim_end_matches('\r')
        .trim();
    let delimiter = detect_delim(first_line);
    let mut first_fields: Vec<&str> = Vec::new();
    split_fields(first_line, delimiter, &mut first_fields);
    Ok(Lexed {
        dialect: Dialect {
            delimiter,
            decimal_comma: delimiter.decimal_comma_allowed() && data.contains(','),
            first_data_line,
            columns: first_fields.len(),
        },
        comments,
        text_lines,
        data,
        first_fields,
    })
}

/// The fields of a text line (header or units row) before the data: split as
/// the data are, except that whitespace-delimited headers keep bracketed
/// units with their names ([`split_header_ws`]).
pub(super) fn split_text_line(line: &str, delimiter: Delimiter) -> Vec<String> {
    match delimiter {
        Delimiter::Whitespace => split_header_ws(line),
        _ => {
            let mut v = Vec::new();
            split_fields(line, delimiter, &mut v);
            v.iter().map(|s| s.to_string()).collect()
        }
    }
}

/// The warning for a last line without a line ending, or None. Such a line
/// may be a file cut off mid-number (`2.373239415` of `2.37323941512e-6` is
/// still a number): not an error, hand-written files often lack it.
pub(super) fn unterminated_last_line(text: &str) -> Option<String> {
    let last = text.rsplit('\n').next()?;
    if last.trim().is_empty() {
        return None;
    }
    let n = text.split('\n').count();
    Some(format!(
        "last line {n} has no line ending: the file may be truncated"
    ))
}
