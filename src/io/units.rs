//! Unit text → dimensions and SI scale.
//!
//! A small dimensional parser: a unit is a product of powers of length (L),
//! time (T) and force (F) times an SI scale. `m/(N s)` is `L¹ T⁻¹ F⁻¹`, scale 1;
//! `g/N` is `L¹ T⁻² F⁻¹`, scale 9.80665 (standard gravity); `mm/N` is
//! `L¹ F⁻¹`, scale 10⁻³; `1/kg` is `L¹ T⁻² F⁻¹` (1 kg = 1 N s²/m).
//! The FRF quantities are receptance `L F⁻¹`, mobility `L T⁻¹ F⁻¹` and
//! accelerance `L T⁻² F⁻¹`; a value `x` in the unit is `x · scale` in SI.
//!
//! Grammar: `expr := term (('/' | '*' | '·' | '.') term)*` (left to right);
//! `term := factor+` (juxtaposition, e.g. `N s`, binds tighter than `/`,
//! so `m/N s` = `m/(N s)`); `factor := atom [('^' | '**') int | superscript | int]`;
//! `atom := symbol | number | '(' expr ')' | '[' expr ']'`.
//! Symbols: m mm cm µm um nm km in ft s sec ms-free (`ms` is not accepted:
//! ambiguous) N kN mN lbf kgf kg g (gravity) Hz Pa.

use crate::error::{Error, Result};
use crate::frf::Quantity;

/// Standard gravity in m/s², used for `g` (`g/N` accelerance).
pub const STANDARD_GRAVITY_M_S2: f64 = 9.80665;

/// Dimensions `L^length T^time F^force` and the factor to SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dims {
    /// Exponent of length.
    pub length: i32,
    /// Exponent of time.
    pub time: i32,
    /// Exponent of force.
    pub force: i32,
    /// Multiply a value in this unit by `scale` to get SI.
    pub scale: f64,
}

impl Dims {
    const ONE: Dims = Dims {
        length: 0,
        time: 0,
        force: 0,
        scale: 1.0,
    };

    fn mul(self, o: Dims) -> Dims {
        Dims {
            length: self.length + o.length,
            time: self.time + o.time,
            force: self.force + o.force,
            scale: self.scale * o.scale,
        }
    }

    fn pow(self, n: i32) -> Dims {
        Dims {
            length: self.length * n,
            time: self.time * n,
            force: self.force * n,
            scale: self.scale.powi(n),
        }
    }

    fn inv(self) -> Dims {
        self.pow(-1)
    }

    /// The FRF quantity with these dimensions, if any (`L F⁻¹ T^{0,−1,−2}`).
    pub fn quantity(&self) -> Option<Quantity> {
        match (self.length, self.force, self.time) {
            (1, -1, 0) => Some(Quantity::Receptance),
            (1, -1, -1) => Some(Quantity::Mobility),
            (1, -1, -2) => Some(Quantity::Accelerance),
            _ => None,
        }
    }

    /// The motion these dimensions describe (`L`, `L T⁻¹`, `L T⁻²`), as the
    /// FRF quantity with that motion in the numerator.
    pub fn motion(&self) -> Option<Quantity> {
        match (self.length, self.force, self.time) {
            (1, 0, 0) => Some(Quantity::Receptance),
            (1, 0, -1) => Some(Quantity::Mobility),
            (1, 0, -2) => Some(Quantity::Accelerance),
            _ => None,
        }
    }

    /// True for a force (`F`).
    pub fn is_force(&self) -> bool {
        (self.length, self.force, self.time) == (0, 1, 0)
    }
}

fn sym(l: i32, t: i32, f: i32, scale: f64) -> Dims {
    Dims {
        length: l,
        time: t,
        force: f,
        scale,
    }
}

/// Known unit symbols, longest first within a letter run.
/// (symbol, length, time, force exponents, scale to SI).
const SYMBOLS: &[(&str, i32, i32, i32, f64)] = &[
    ("lbf", 0, 0, 1, 4.448_221_615_260_5),
    ("kgf", 0, 0, 1, STANDARD_GRAVITY_M_S2),
    ("sec", 0, 1, 0, 1.0),
    ("kHz", 0, -1, 0, 1e3),
    ("Hz", 0, -1, 0, 1.0),
    ("Pa", -2, 0, 1, 1.0),
    ("kg", -1, 2, 1, 1.0),
    ("kN", 0, 0, 1, 1e3),
    ("mN", 0, 0, 1, 1e-3),
    ("mm", 1, 0, 0, 1e-3),
    ("cm", 1, 0, 0, 1e-2),
    ("µm", 1, 0, 0, 1e-6),
    ("μm", 1, 0, 0, 1e-6),
    ("um", 1, 0, 0, 1e-6),
    ("nm", 1, 0, 0, 1e-9),
    ("km", 1, 0, 0, 1e3),
    ("in", 1, 0, 0, 0.0254),
    ("ft", 1, 0, 0, 0.3048),
    ("m", 1, 0, 0, 1.0),
    ("s", 0, 1, 0, 1.0),
    ("N", 0, 0, 1, 1.0),
    ("g", 1, -2, 0, STANDARD_GRAVITY_M_S2),
];

struct Parser<'a> {
    chars: Vec<char>,
    pos: usize,
    text: &'a str,
    lowercase: bool,
}

impl Parser<'_> {
    fn err(&self) -> Error {
        Error::UnknownUnit(self.text.trim().to_string())
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while matches!(self.peek(), Some(c) if c.is_whitespace()) {
            self.pos += 1;
        }
    }

    fn expr(&mut self) -> Result<Dims> {
        let mut acc = self.term()?;
        loop {
            self.skip_ws();
            match self.peek() {
                Some('/') => {
                    self.pos += 1;
                    acc = acc.mul(self.term()?.inv());
                }
                Some('*') if self.chars.get(self.pos + 1) != Some(&'*') => {
                    self.pos += 1;
                    acc = acc.mul(self.term()?);
                }
                Some('·') | Some('.') | Some('×') => {
                    self.pos += 1;
                    acc = acc.mul(self.term()?);
                }
                _ => return Ok(acc),
            }
        }
    }

    fn starts_factor(&self) -> bool {
        matches!(self.peek(), Some(c) if c.is_alphabetic() || c.is_ascii_digit() || c == '(' || c == '[' || c == 'µ' || c == 'μ')
    }

    fn term(&mut self) -> Result<Dims> {
        self.skip_ws();
        if !self.starts_factor() {
            return Err(self.err());
        }
        let mut acc = Dims::ONE;
        loop {
            self.skip_ws();
            if !self.starts_factor() {
                return Ok(acc);
            }
            let f = self.factor()?;
            acc = acc.mul(f);
        }
    }

    fn int_exponent(&mut self) -> Result<i32> {
        let mut sign = 1;
        if let Some(c @ ('-' | '+' | '−')) = self.peek() {
            sign = if c == '+' { 1 } else { -1 };
            self.pos += 1;
        }
        let start = self.pos;
        while matches!(self.peek(), Some(c) if c.is_ascii_digit()) {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.err());
        }
        let s: String = self.chars[start..self.pos].iter().collect();
        s.parse::<i32>()
            .ok()
            .filter(|n| n.abs() <= 12)
            .map(|n| n * sign)
            .ok_or_else(|| self.err())
    }

    fn superscript(&mut self) -> Option<i32> {
        let mut sign = 1;
        let save = self.pos;
        if self.peek() == Some('⁻') {
            sign = -1;
            self.pos += 1;
        }
        let mut n: Option<i32> = None;
        while let Some(c) = self.peek() {
            let d = match c {
                '⁰' => 0,
                '¹' => 1,
                '²' => 2,
                '³' => 3,
                '⁴' => 4,
                '⁵' => 5,
                '⁶' => 6,
                '⁷' => 7,
                '⁸' => 8,
                '⁹' => 9,
                _ => break,
            };
            n = Some(n.unwrap_or(0) * 10 + d);
            self.pos += 1;
            if n.unwrap_or(0) > 12 {
                break;
            }
        }
        match n {
            Some(v) => Some(v * sign),
            None => {
                self.pos = save;
                None
            }
        }
    }

    fn factor(&mut self) -> Result<Dims> {
        let (base, is_symbol) = self.atom()?;
        // exponent
        if self.peek() == Some('^') {
            self.pos += 1;
            let n = self.int_exponent()?;
            return Ok(base.pow(n));
        }
        if self.peek() == Some('*') && self.chars.get(self.pos + 1) == Some(&'*') {
            self.pos += 2;
            let n = self.int_exponent()?;
            return Ok(base.pow(n));
        }
        if let Some(n) = self.superscript() {
            return Ok(base.pow(n));
        }
        if is_symbol {
            // `s2`, `s-2` directly after a symbol
            let digit_next = matches!(self.peek(), Some(c) if c.is_ascii_digit());
            let signed_digit_next = matches!(self.peek(), Some('-'))
                && matches!(self.chars.get(self.pos + 1), Some(c) if c.is_ascii_digit());
            if digit_next || signed_digit_next {
                let n = self.int_exponent()?;
                return Ok(base.pow(n));
            }
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<(Dims, bool)> {
        match self.peek() {
            Some(open @ ('(' | '[')) => {
                self.pos += 1;
                let inner = self.expr()?;
                self.skip_ws();
                let close = if open == '(' { ')' } else { ']' };
                if self.peek() != Some(close) {
                    return Err(self.err());
                }
                self.pos += 1;
                Ok((inner, false))
            }
            Some(c) if c.is_ascii_digit() => {
                let start = self.pos;
                while matches!(self.peek(), Some(c) if c.is_ascii_digit() || c == '.' || c == 'e' || c == 'E')
                {
                    // exponent sign
                    if matches!(self.peek(), Some('e' | 'E')) {
                        if matches!(self.chars.get(self.pos + 1), Some('-' | '+')) {
                            self.pos += 1;
                        } else if !matches!(self.chars.get(self.pos + 1), Some(c) if c.is_ascii_digit())
                        {
                            break;
                        }
                    }
                    self.pos += 1;
                }
                let s: String = self.chars[start..self.pos].iter().collect();
                let v: f64 = s.parse().map_err(|_| self.err())?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.err());
                }
                Ok((
                    Dims {
                        scale: v,
                        ..Dims::ONE
                    },
                    false,
                ))
            }
            Some(_) => {
                // longest known symbol at this position
                for &(name, l, t, f, scale) in SYMBOLS {
                    let n: Vec<char> = name.chars().collect();
                    if self.pos + n.len() <= self.chars.len() {
                        let here = &self.chars[self.pos..self.pos + n.len()];
                        let hit = if self.lowercase {
                            here.iter()
                                .zip(&n)
                                .all(|(a, b)| a.to_lowercase().eq(b.to_lowercase()))
                        } else {
                            here == n.as_slice()
                        };
                        if hit {
                            self.pos += n.len();
                            return Ok((sym(l, t, f, scale), true));
                        }
                    }
                }
                Err(self.err())
            }
            None => Err(self.err()),
        }
    }
}

fn parse_with(text: &str, lowercase: bool) -> Result<Dims> {
    let mut p = Parser {
        chars: text.trim().chars().collect(),
        pos: 0,
        text,
        lowercase,
    };
    let d = p.expr()?;
    p.skip_ws();
    if p.pos != p.chars.len() {
        return Err(p.err());
    }
    Ok(d)
}

/// Parse any unit text into its [`Dims`]. Unknown symbols or syntax give
/// [`Error::UnknownUnit`]. All-upper-case text (`M/S/N`, some UFF writers) is
/// retried case-insensitively.
pub fn parse_dims(text: &str) -> Result<Dims> {
    match parse_with(text, false) {
        Ok(d) => Ok(d),
        Err(e) => {
            let has_lower = text.chars().any(|c| c.is_lowercase());
            if !has_lower {
                parse_with(text, true).map_err(|_| e)
            } else {
                Err(e)
            }
        }
    }
}

/// Parse an FRF unit: `(quantity, scale)` with `value_SI = value · scale`.
/// `m/(N s)` → (mobility, 1); `g/N` → (accelerance, 9.80665); `mm/N` →
/// (receptance, 1e-3). Text whose dimensions are not a displacement,
/// velocity or acceleration over a force is an error.
pub fn parse_frf_unit(text: &str) -> Result<(Quantity, f64)> {
    let d = parse_dims(text)?;
    match d.quantity() {
        Some(q) => Ok((q, d.scale)),
        None => Err(Error::Data(format!(
            "unit `{}` is not a receptance (m/N), mobility (m/(N s)) or accelerance ((m/s^2)/N) unit",
            text.trim()
        ))),
    }
}

/// Frequency unit → factor to Hz (`Hz` 1, `kHz` 1000, `rad/s` 1/2π).
pub fn parse_frequency_unit(text: &str) -> Result<f64> {
    let t: String = text.trim().chars().filter(|c| !c.is_whitespace()).collect();
    match t.to_ascii_lowercase().as_str() {
        "hz" | "1/s" | "s^-1" | "cps" => Ok(1.0),
        "khz" => Ok(1e3),
        "rad/s" | "rad/sec" | "rads^-1" => Ok(1.0 / (2.0 * std::f64::consts::PI)),
        _ => Err(Error::UnknownUnit(text.trim().to_string())),
    }
}

/// The indefinite article for a word in a message: `an` before a vowel
/// (`an accelerance unit`, `an auto spectrum`), else `a` (`a mobility unit`).
pub fn article(word: &str) -> &'static str {
    match word.trim_start().chars().next() {
        Some(c) if "aeiouAEIOU".contains(c) => "an",
        _ => "a",
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn article_before_vowels() {
        use super::article;
        assert_eq!(article("accelerance"), "an");
        assert_eq!(article("auto spectrum (function type 2)"), "an");
        assert_eq!(article("mobility"), "a");
        assert_eq!(article("receptance"), "a");
        assert_eq!(article(""), "a");
    }

    use super::*;

    fn q(t: &str) -> (Quantity, f64) {
        parse_frf_unit(t).unwrap_or_else(|e| panic!("{t}: {e}"))
    }

    #[test]
    fn common_frf_units() {
        use Quantity::*;
        for t in [
            "m/(N s)",
            "m/s/N",
            "(m/s)/N",
            "m/Ns",
            "m/(N*s)",
            "m/(N.s)",
            "m s^-1 N^-1",
            "m/N s",
            "s/kg",
            "m/N/s",
            "M/S/N",
        ] {
            assert_eq!(q(t), (Mobility, 1.0), "{t}");
        }
        for t in [
            "(m/s^2)/N",
            "m/s²/N",
            "m/s^2/N",
            "(1/N)*(m/s²)",
            "1/kg",
            "m/s2/N",
            "m s⁻² N⁻¹",
            "m/s**2/N",
        ] {
            assert_eq!(q(t), (Accelerance, 1.0), "{t}");
        }
        assert_eq!(q("g/N"), (Accelerance, 9.80665));
        assert_eq!(q("m/N"), (Receptance, 1.0));
        let (qq, s) = q("mm/N");
        assert_eq!(qq, Receptance);
        assert!((s - 1e-3).abs() < 1e-18);
        let (qq, s) = q("mm/s/N");
        assert_eq!(qq, Mobility);
        assert!((s - 1e-3).abs() < 1e-18);
        let (qq, s) = q("µm/N");
        assert_eq!(qq, Receptance);
        assert!((s - 1e-6).abs() < 1e-21);
        let (qq, s) = q("in/s/lbf");
        assert_eq!(qq, Mobility);
        assert!((s - 0.0254 / 4.4482216152605).abs() < 1e-15);
    }

    #[test]
    fn unknown_and_wrong_units() {
        for t in ["furlong/N", "", "m/(N s", "m//N", "V/N", "m/ms"] {
            assert!(parse_frf_unit(t).is_err(), "{t}");
        }
        assert!(matches!(
            parse_frf_unit("parsec/N"),
            Err(Error::UnknownUnit(_))
        ));
        assert!(matches!(parse_frf_unit("Pa"), Err(Error::Data(_))));
        assert!(matches!(parse_frf_unit("m/s"), Err(Error::Data(_))));
    }

    #[test]
    fn motions_and_psd() {
        assert_eq!(
            parse_dims("m/s²").unwrap().motion(),
            Some(Quantity::Accelerance)
        );
        assert_eq!(
            parse_dims("g").unwrap().motion(),
            Some(Quantity::Accelerance)
        );
        let psd = parse_dims("g²/Hz").unwrap();
        assert_eq!((psd.length, psd.time, psd.force), (2, -3, 0));
        assert!(parse_dims("N").unwrap().is_force());
        assert_eq!(parse_frequency_unit("kHz").unwrap(), 1e3);
        assert!(parse_frequency_unit("rpm").is_err());
    }
}
