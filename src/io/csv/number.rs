//! Numbers in delimited text: reals (decimal comma, Fortran `D` exponents,
//! Clinger's fast path) and complex values (`a+bj`, `a+bi`, `(a+bj)`).

use num_complex::Complex64;

/// Parse a real number; `decimal_comma` turns one `,` into `.`.
#[inline]
pub(super) fn parse_real(field: &str, decimal_comma: bool, buf: &mut String) -> Option<f64> {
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
