//! Reading one dataset 58/58b: header records 1–11 (ids, record 6 DOFs,
//! record 7 ordinate type / point count / spacing, records 8–11 axes), the
//! data record 12 (ASCII numbers or 58b binary IEEE values), split into
//! abscissa and ordinate; and dataset 164 (units), which sets the unit system
//! of the datasets after it.

use std::path::Path;

use num_complex::Complex64;

use super::records::{decode_line, fixed, is_minus_one, parse_int, scan_numbers, Cursor};
use crate::error::{Error, Result};

/// One of records 8–11: an axis (specific data type code, label, unit label).
pub(super) struct AxisRecord {
    pub(super) code: i64,
    pub(super) label: String,
    pub(super) unit: String,
}

/// Read an axis record `I10,3I5,2(1X,20A1)`.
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

/// The unit system of a UFF dataset 164: `file value / factor = SI value`
/// for lengths and forces (time is always in seconds).
#[derive(Clone, Debug)]
pub(super) struct UnitSystem {
    pub(super) code: i64,
    pub(super) description: String,
    pub(super) length_factor: f64,
    pub(super) force_factor: f64,
    pub(super) line: usize,
}

impl UnitSystem {
    /// Read records 1 and 2 of a dataset 164: `I10,20A1,I10` (units code,
    /// description, temperature mode) then `3D25.17` (length, force,
    /// temperature factors).
    pub(super) fn parse(lines: &[(usize, &[u8])], start_line: usize, path: &Path) -> Result<Self> {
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

    pub(super) fn is_si(&self) -> bool {
        (self.length_factor - 1.0).abs() <= 1e-12 && (self.force_factor - 1.0).abs() <= 1e-12
    }

    /// Factor from file units to SI for a motion over a force (receptance,
    /// mobility, accelerance): `(1/lf) / (1/ff) = ff/lf`.
    pub(super) fn frf_to_si(&self) -> f64 {
        self.force_factor / self.length_factor
    }

    /// Factor from file units to SI for a motion (displacement, velocity, acceleration).
    pub(super) fn motion_to_si(&self) -> f64 {
        1.0 / self.length_factor
    }

    pub(super) fn describe(&self) -> String {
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
pub(super) struct Raw {
    pub(super) index: usize,
    pub(super) start_line: usize,
    pub(super) binary: Option<String>,
    pub(super) ids: [String; 5],
    pub(super) function_type: i64,
    pub(super) resp: (String, Option<i64>, Option<i64>),
    pub(super) refr: (String, Option<i64>, Option<i64>),
    pub(super) ord_type: i64,
    pub(super) even: bool,
    pub(super) xmin: f64,
    pub(super) dx: f64,
    pub(super) axes: [AxisRecord; 4],
    pub(super) x: Vec<f64>,
    pub(super) y: Vec<Complex64>,
    pub(super) warnings: Vec<String>,
    /// The unit system of the last dataset 164 before this dataset.
    pub(super) units: Option<UnitSystem>,
    /// ASCII data: `(index of the first value on the line, line number)` for
    /// every data line that holds values, in order (empty for 58b).
    pub(super) data_lines: Vec<(usize, usize)>,
}

impl Raw {
    /// Values per point: (x if uneven), re, (im if complex).
    pub(super) fn per_point(&self) -> usize {
        usize::from(matches!(self.ord_type, 5 | 6)) + 1 + usize::from(!self.even)
    }

    /// The line holding value `i` (0-based, in file order): its data line for
    /// ASCII data, the record's first line for binary data.
    pub(super) fn value_line(&self, i: usize) -> usize {
        let i = self.data_lines.partition_point(|&(v, _)| v <= i);
        match i.checked_sub(1) {
            Some(i) => self.data_lines[i].1,
            None => self.start_line,
        }
    }
}

/// Where a dataset 58/58b starts (from [`super::records::Block::Function`]).
#[derive(Debug, Clone)]
pub(super) struct Start {
    /// 0-based index among the file's 58/58b datasets.
    pub index: usize,
    /// The line of its `-1`.
    pub start_line: usize,
    /// The line of its type line.
    pub type_line: usize,
    /// `58`, `58b` or `58B`.
    pub kind: String,
    /// The 58b header numbers; None for ASCII.
    pub binary: Option<Vec<i64>>,
}

impl Start {
    /// The dataset's name in messages.
    fn name(&self) -> String {
        format!(
            "dataset {} (UFF {} at line {})",
            self.index, self.kind, self.start_line
        )
    }
}

/// Record 6: function type and the response and reference DOFs.
struct Record6 {
    function_type: i64,
    resp: (String, Option<i64>, Option<i64>),
    refr: (String, Option<i64>, Option<i64>),
}

/// Record 7: ordinate type, point count, spacing, abscissa minimum and increment.
struct Record7 {
    ord_type: i64,
    n: usize,
    even: bool,
    xmin: f64,
    dx: f64,
}

impl Record7 {
    fn complex(&self) -> bool {
        matches!(self.ord_type, 5 | 6)
    }

    /// Values per point: (x if uneven), re, (im if complex).
    fn per_point(&self) -> usize {
        usize::from(self.complex()) + 1 + usize::from(!self.even)
    }
}

/// Read one dataset 58/58b whose type line the cursor has just passed: its
/// header records, its data, and the points; `units` is the unit system of
/// the last dataset 164 before it.
pub(super) fn dataset(
    c: &mut Cursor<'_>,
    start: &Start,
    units: Option<UnitSystem>,
    path: &Path,
) -> Result<Raw> {
    let dname = start.name();
    let rec = header_lines(c, start, &dname, path)?;
    let mut warnings = Vec::new();
    let ids: [String; 5] = std::array::from_fn(|k| decode_line(rec[k].1).trim().to_string());
    let r6 = record6(rec[5], &dname, &mut warnings, path)?;
    let r7 = record7(rec[6], &dname, path)?;
    let axes: [AxisRecord; 4] = std::array::from_fn(|k| parse_axis(rec[7 + k].1));
    let total =
        r7.n.checked_mul(r7.per_point())
            .ok_or_else(|| too_large(rec[6].0, &dname, r7.n, path))?;
    // record 12: data
    let (vals, data_lines) = match &start.binary {
        Some(h) => (
            binary_data(c, start, h, &r7, total, rec[6].0, &mut warnings, path)?,
            Vec::new(),
        ),
        None => ascii_data(c, start, r7.n, total, &mut warnings, path)?,
    };
    let (x, y) = points(&vals, &r7);
    Ok(Raw {
        index: start.index,
        start_line: start.start_line,
        binary: start.binary.as_ref().map(|h| {
            format!(
                "{}, {}",
                if h.first() == Some(&2) {
                    "big-endian"
                } else {
                    "little-endian"
                },
                if matches!(r7.ord_type, 2 | 5) {
                    "float32"
                } else {
                    "float64"
                }
            )
        }),
        ids,
        function_type: r6.function_type,
        resp: r6.resp,
        refr: r6.refr,
        ord_type: r7.ord_type,
        even: r7.even,
        xmin: r7.xmin,
        dx: r7.dx,
        axes,
        x,
        y,
        warnings,
        units,
        data_lines,
    })
}

fn too_large(line: usize, dname: &str, n: usize, path: &Path) -> Error {
    Error::parse(
        path,
        Some(line),
        format!("{dname}: point count {n} too large"),
    )
}

/// Records 1–11 (an error when the dataset or the file ends before them).
fn header_lines<'a>(
    c: &mut Cursor<'a>,
    start: &Start,
    dname: &str,
    path: &Path,
) -> Result<Vec<(usize, &'a [u8])>> {
    let mut rec: Vec<(usize, &[u8])> = Vec::with_capacity(11);
    for _ in 0..11 {
        let line = match c.next_line() {
            Some((ln, l)) if is_minus_one(l) => ln,
            Some(x) => {
                rec.push(x);
                continue;
            }
            None => c.line.max(start.start_line),
        };
        return Err(Error::parse(
            path,
            Some(line),
            format!(
                "truncated: {dname} ends after {} of its 11 header lines",
                rec.len()
            ),
        ));
    }
    Ok(rec)
}

/// Record 6 `2(I5,I10),2(1X,10A1,I10,I4)`, in fixed columns or, failing that,
/// whitespace-separated (with a warning).
fn record6(
    (l6, r6): (usize, &[u8]),
    dname: &str,
    warnings: &mut Vec<String>,
    path: &Path,
) -> Result<Record6> {
    let s6 = decode_line(r6);
    let ch6: Vec<char> = s6.chars().collect();
    let toks6: Vec<&str> = s6.split_whitespace().collect();
    let function_type = parse_int(&fixed(&ch6, 0, 5))
        .or_else(|| toks6.first().and_then(|t| parse_int(t)))
        .ok_or_else(|| {
            Error::parse(
                path,
                Some(l6),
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
    Ok(Record6 {
        function_type,
        resp,
        refr,
    })
}

/// Record 7 `3I10,3E13.5`, checked: a supported ordinate type, a positive
/// integer point count, even (1) or uneven (0) spacing, a finite increasing
/// even abscissa.
fn record7((l7, r7): (usize, &[u8]), dname: &str, path: &Path) -> Result<Record7> {
    let perr = |msg: String| Error::parse(path, Some(l7), msg);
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
            perr(format!(
                "{dname}: record 7: unreadable number at column {}",
                col + 31
            ))
        })?;
    } else {
        scan_numbers(r7, &mut nums7, 6).map_err(|col| {
            perr(format!(
                "{dname}: record 7: unreadable number at column {}",
                col + 1
            ))
        })?;
    }
    if nums7.len() < 5 {
        return Err(perr(format!(
            "{dname}: record 7 needs ordinate type, point count, spacing, abscissa minimum and increment; found {} numbers",
            nums7.len()
        )));
    }
    let ord_type = nums7[0] as i64;
    let n_f = nums7[1];
    let spacing = nums7[2] as i64;
    let (xmin, dx) = (nums7[3], nums7[4]);
    if !matches!(ord_type, 2 | 4 | 5 | 6) {
        return Err(perr(format!(
            "{dname}: ordinate data type {ord_type} not supported (2 real single, 4 real double, 5 complex single, 6 complex double)"
        )));
    }
    if !(n_f.is_finite() && n_f >= 1.0 && n_f.fract() == 0.0 && n_f < 1e12) {
        return Err(perr(format!(
            "{dname}: point count {n_f} is not a positive integer"
        )));
    }
    let n = n_f as usize;
    let even = match spacing {
        1 => true,
        0 => false,
        s => {
            return Err(perr(format!(
                "{dname}: abscissa spacing {s} (expected 1 even or 0 uneven)"
            )))
        }
    };
    if even && !(xmin.is_finite() && dx.is_finite()) {
        return Err(perr(format!(
            "{dname}: abscissa minimum/increment not finite"
        )));
    }
    if even && n > 1 && dx <= 0.0 {
        return Err(perr(format!(
            "{dname}: even abscissa increment {dx} is not positive (abscissa must be strictly increasing)"
        )));
    }
    Ok(Record7 {
        ord_type,
        n,
        even,
        xmin,
        dx,
    })
}

/// The 58b data: `total` IEEE values after the header (byte order and size
/// from the 58b header and the ordinate type), then the closing `-1`. The
/// point count is trusted over `n_bytes` and over padding (with warnings);
/// ASCII numbers under a 58b header are refused.
#[allow(clippy::too_many_arguments)]
fn binary_data(
    c: &mut Cursor<'_>,
    start: &Start,
    h: &[i64],
    r7: &Record7,
    total: usize,
    l7: usize,
    warnings: &mut Vec<String>,
    path: &Path,
) -> Result<Vec<f64>> {
    let dname = start.name();
    let tl = start.type_line;
    let n = r7.n;
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let bytes = c.b;
    let byte_order = h.first().copied().unwrap_or(1);
    let fp = h.get(1).copied().unwrap_or(2);
    let n_bytes = h.get(3).copied();
    if fp != 2 {
        return Err(perr(
            tl,
            format!("{dname}: floating-point format {fp} not supported (2 = IEEE 754)"),
        ));
    }
    let bpv = if matches!(r7.ord_type, 2 | 5) { 4 } else { 8 };
    let need = total
        .checked_mul(bpv)
        .ok_or_else(|| too_large(l7, &dname, n, path))?;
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
    let mut vals = Vec::with_capacity(total);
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
    match closing_marker(rest) {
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
                    c.line.max(start.start_line),
                    format!("{dname}: no closing `-1` after {n} points of binary data"),
                ));
            }
        }
    }
    Ok(vals)
}

/// The offset of the first `-1` in `rest` that stands alone (whitespace or
/// the start before it, whitespace or the end after it).
fn closing_marker(rest: &[u8]) -> Option<usize> {
    let mut k = 0;
    while k + 1 < rest.len() {
        if rest[k] == b'-' && rest[k + 1] == b'1' {
            let before_ok = k == 0 || matches!(rest[k - 1], b' ' | b'\n' | b'\r' | b'\t' | 0);
            let after_ok =
                k + 2 >= rest.len() || matches!(rest[k + 2], b' ' | b'\n' | b'\r' | b'\t');
            if before_ok && after_ok {
                return Some(k);
            }
        }
        k += 1;
    }
    None
}

/// `(index of the first value on the line, line number)` per data line.
type DataLines = Vec<(usize, usize)>;

/// The ASCII data: `total` numbers from the lines up to the closing `-1`,
/// with the line of each data line's first value. Too few values is an
/// error; extra values and a missing `-1` at the end of the file are warnings.
fn ascii_data(
    c: &mut Cursor<'_>,
    start: &Start,
    n: usize,
    total: usize,
    warnings: &mut Vec<String>,
    path: &Path,
) -> Result<(Vec<f64>, DataLines)> {
    let dname = start.name();
    let mut vals = Vec::with_capacity(total.min(c.b.len() / 2 + 1));
    let mut data_lines: Vec<(usize, usize)> = Vec::new();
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
            Error::parse(
                path,
                Some(ln),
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
        return Err(Error::parse(
            path,
            Some(start.start_line),
            format!(
                "truncated: {dname}: header says {n} points ({total} values) but only {} values {}",
                vals.len(),
                if closed {
                    "before the closing `-1`"
                } else {
                    "before the end of the file"
                }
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
    Ok((vals, data_lines))
}

/// Split the values into abscissa (`x_i = min + i·increment` when even) and
/// ordinate (complex, or real with a zero imaginary part).
fn points(vals: &[f64], r7: &Record7) -> (Vec<f64>, Vec<Complex64>) {
    let per = r7.per_point();
    let complex = r7.complex();
    let mut x = Vec::with_capacity(r7.n);
    let mut y = Vec::with_capacity(r7.n);
    for k in 0..r7.n {
        let row = &vals[k * per..(k + 1) * per];
        let (xa, rest) = if r7.even {
            (r7.xmin + k as f64 * r7.dx, row)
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
    (x, y)
}
