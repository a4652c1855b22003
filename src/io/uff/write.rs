//! Writing UFF58 ASCII: one dataset 164 declaring SI units, then one
//! dataset 58 (complex double, function type 4) per FRF, and its coherence as
//! a function type 6 dataset the reader attaches back.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, Result};
use crate::frf::{Frf, Quantity};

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
    crate::io::write_atomic(path, to_uff58_string(frfs).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn e_format() {
        assert_eq!(fmt_e(1.11340282863e-06, 20, 11), "   1.11340282863e-06");
        assert_eq!(fmt_e(20.0, 13, 5), "  2.00000e+01");
        assert_eq!(fmt_e(-1e-100, 20, 11), " -1.00000000000e-100");
    }
}
