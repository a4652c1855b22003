//! Rows: every data line split as the first one was, its numbers read and
//! converted to SI (`Y = scale·(re + i im)`, `Y = scale·|Y| e^{iφ}`,
//! `|Y| = ref·10^{L/20}`), with the checks that name the line and column:
//! field count, numbers, finite values, strictly increasing non-negative
//! frequencies. A file without a frequency column gets its grid here.

use std::path::Path;

use num_complex::Complex64;

use super::layout::{Layout, Values};
use super::lex::{is_comment, split_fields, Dialect};
use super::number::{parse_complex, parse_real};
use super::preamble::Preamble;
use super::quantity::Resolved;
use super::truncate;
use crate::error::{Error, Result};
use crate::frf::Quantity;

/// The values of one column group, with what the checks noticed.
#[derive(Debug, Default)]
pub(super) struct GroupRows {
    /// The values in SI.
    pub values: Vec<Complex64>,
    /// The coherence, when the group has a coherence column.
    pub coherence: Option<Vec<f64>>,
    /// The first line whose value is exactly 0 (a dropout).
    pub first_zero_line: Option<usize>,
    /// The first line whose coherence is outside [0, 1], and the value.
    pub coherence_out_of_range: Option<(usize, f64)>,
    /// Negative magnitudes: count, first line and value.
    pub negative_magnitude: (usize, usize, f64),
}

/// The data rows of a file.
#[derive(Debug)]
pub(super) struct Rows {
    /// The frequencies in Hz (NaN until [`Rows::set_grid`] without a frequency column).
    pub frequency_hz: Vec<f64>,
    /// One entry per column group of the layout.
    pub groups: Vec<GroupRows>,
}

/// Read every data line of `data` (which starts at the dialect's first data
/// line) into frequencies and the values of each group of `layout`, converted
/// with `resolved` (one per group).
pub(super) fn read(
    data: &str,
    dialect: Dialect,
    layout: &Layout,
    resolved: &[Resolved],
    path: &Path,
) -> Result<Rows> {
    let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
    let ncol = dialect.columns;
    let delim = dialect.delimiter;
    let decimal_comma = dialect.decimal_comma;
    let first_data_line = dialect.first_data_line;
    let est = data.len() / (ncol.max(1) * 8 + 2) + 1;
    let mut freq: Vec<f64> = Vec::with_capacity(est);
    let mut groups: Vec<GroupRows> = layout
        .groups
        .iter()
        .map(|g| GroupRows {
            values: Vec::with_capacity(est),
            coherence: g.coherence.map(|_| Vec::with_capacity(est)),
            ..GroupRows::default()
        })
        .collect();
    let freq_col = layout.frequency.map(|f| (f.column, f.scale_to_hz));
    let mut fields: Vec<&str> = Vec::with_capacity(ncol);
    let mut prev_line = 0usize;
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
    for raw in data.split('\n') {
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
            Some((c, scale)) => num(fields[c], ln, c, &mut buf)? * scale,
            None => f64::NAN,
        };
        for ((group, out), res) in layout.groups.iter().zip(&mut groups).zip(resolved) {
            let scale = res.scale;
            let v = match group.values {
                Values::ReIm { re, im } => {
                    Complex64::new(
                        num(fields[re], ln, re, &mut buf)?,
                        num(fields[im], ln, im, &mut buf)?,
                    ) * scale
                }
                Values::MagPhase { mag, phase, rad } => {
                    let m = num(fields[mag], ln, mag, &mut buf)?;
                    let p = num(fields[phase], ln, phase, &mut buf)?;
                    if m < 0.0 {
                        if out.negative_magnitude.0 == 0 {
                            out.negative_magnitude = (0, ln, m);
                        }
                        out.negative_magnitude.0 += 1;
                    }
                    Complex64::from_polar(m * scale, if rad { p } else { p.to_radians() })
                }
                Values::DbPhase { db, phase, rad } => {
                    let l = num(fields[db], ln, db, &mut buf)?;
                    let p = num(fields[phase], ln, phase, &mut buf)?;
                    Complex64::from_polar(
                        res.db_ref * 10f64.powf(l / 20.0),
                        if rad { p } else { p.to_radians() },
                    )
                }
                Values::Complex { col } => {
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
            if let (Some(c), Some(coh)) = (group.coherence, &mut out.coherence) {
                let g = num(fields[c], ln, c, &mut buf)?;
                if out.coherence_out_of_range.is_none() && !(-1e-9..=1.0 + 1e-6).contains(&g) {
                    out.coherence_out_of_range = Some((ln, g));
                }
                coh.push(g);
            }
            if out.first_zero_line.is_none() && v.re == 0.0 && v.im == 0.0 {
                out.first_zero_line = Some(ln);
            }
            out.values.push(v);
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
        freq.push(f);
        prev_line = ln;
    }
    Ok(Rows {
        frequency_hz: freq,
        groups,
    })
}

impl Rows {
    /// Give a file without a frequency column its grid `f_k = f0 + k·df`:
    /// `grid` (`(start_hz, step_hz)`) when given, else the preamble's
    /// `f0=`/`df=` (f0 defaults to 0). Returns the warning saying so. Errors
    /// name the line of a bad or missing key.
    pub fn set_grid(
        &mut self,
        grid: Option<(f64, f64)>,
        pre: &Preamble,
        first_data_line: usize,
        path: &Path,
    ) -> Result<String> {
        let perr = |line: usize, msg: String| Error::parse(path, Some(line), msg);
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
        for (k, f) in self.frequency_hz.iter_mut().enumerate() {
            *f = f0 + k as f64 * df;
        }
        Ok(format!(
            "no frequency column: frequencies set to {f0} + k·{df} Hz"
        ))
    }
}

impl GroupRows {
    /// The warnings about this group's rows: coherence outside [0, 1], negative
    /// magnitudes (read as a 180° phase turn).
    pub fn warnings(&self, quantity: Quantity) -> Vec<String> {
        let mut out = Vec::new();
        if let Some((l, g)) = self.coherence_out_of_range {
            out.push(format!("line {l}: coherence {g} is outside [0, 1]"));
        }
        if let (n @ 1.., l, m) = self.negative_magnitude {
            let s = quantity.symbol();
            out.push(if n == 1 {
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
        out
    }
}
