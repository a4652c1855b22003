//! Frequency response functions: the data every loader produces and every
//! model is compared with.
//!
//! Conventions (SPEC.md §0): time dependence `exp(+iωt)`, `ω = 2πf`.
//! Receptance `H = u/F` (m/N), mobility `Y = iωH` (m/(N s)),
//! accelerance `A = −ω²H = iωY` ((m/s²)/N). Level
//! `L = 20 log10(|Y| / 1 m/(N s))` in dB re 1 m/(N s).

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Which ratio an FRF holds. Values are always stored in SI units.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    /// Displacement over force, m/N.
    Receptance,
    /// Velocity over force, m/(N s).
    Mobility,
    /// Acceleration over force, (m/s²)/N.
    Accelerance,
}

impl Quantity {
    /// SI unit text as written in canonical files.
    pub fn si_unit(self) -> &'static str {
        match self {
            Quantity::Receptance => "m/N",
            Quantity::Mobility => "m/(N s)",
            Quantity::Accelerance => "(m/s^2)/N",
        }
    }

    /// Power of `iω` relative to receptance: H → 0, Y → 1, A → 2.
    fn order(self) -> i32 {
        match self {
            Quantity::Receptance => 0,
            Quantity::Mobility => 1,
            Quantity::Accelerance => 2,
        }
    }

    /// Symbol used in messages: `H` (receptance), `Y` (mobility), `A` (accelerance).
    pub fn symbol(self) -> &'static str {
        match self {
            Quantity::Receptance => "H",
            Quantity::Mobility => "Y",
            Quantity::Accelerance => "A",
        }
    }

    /// Lower-case name (`receptance`, `mobility`, `accelerance`).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Receptance => "receptance",
            Quantity::Mobility => "mobility",
            Quantity::Accelerance => "accelerance",
        }
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Quantity {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "receptance" | "displacement" | "compliance" => Ok(Quantity::Receptance),
            "mobility" | "velocity" | "admittance" => Ok(Quantity::Mobility),
            "accelerance" | "acceleration" | "inertance" => Ok(Quantity::Accelerance),
            other => Err(Error::Usage(format!(
                "unknown quantity `{other}` (expected mobility, accelerance or receptance)"
            ))),
        }
    }
}

/// Where an FRF came from and what its file said about it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FrfMetadata {
    /// Path of the file it was read from.
    pub source_path: Option<String>,
    /// File format (`csv`, `uff58`, `uff58b`, `model`, ...).
    pub format: String,
    /// Index of the dataset within the file (0-based).
    pub dataset_index: Option<usize>,
    /// Response node number.
    pub response_node: Option<i64>,
    /// Response direction code (UFF: 1 = +X, −1 = −X, 3 = +Z, ...).
    pub response_direction: Option<i64>,
    /// Reference (excitation) node number.
    pub reference_node: Option<i64>,
    /// Reference direction code.
    pub reference_direction: Option<i64>,
    /// The unit text as the file wrote it, before conversion to SI.
    pub original_unit: Option<String>,
    /// Free-form labels (UFF id lines, CSV preamble `key: value` lines, ...).
    pub labels: BTreeMap<String, String>,
    /// Things the loader had to assume or fix.
    pub warnings: Vec<String>,
}

/// A frequency response function on a strictly increasing frequency grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frf {
    /// Frequencies in Hz, finite, non-negative, strictly increasing.
    pub frequency_hz: Vec<f64>,
    /// Complex values in the SI unit of `quantity`.
    pub values: Vec<Complex64>,
    /// What the values are.
    pub quantity: Quantity,
    /// Ordinary coherence per line, in [0, 1], when the source had it.
    pub coherence: Option<Vec<f64>>,
    /// Provenance.
    pub metadata: FrfMetadata,
}

impl Frf {
    /// Build and validate an FRF: equal lengths, at least one line, finite
    /// values, frequencies finite, ≥ 0 and strictly increasing, coherence finite.
    pub fn new(frequency_hz: Vec<f64>, values: Vec<Complex64>, quantity: Quantity) -> Result<Self> {
        let frf = Frf {
            frequency_hz,
            values,
            quantity,
            coherence: None,
            metadata: FrfMetadata::default(),
        };
        frf.validate()?;
        Ok(frf)
    }

    /// Attach coherence (validated).
    pub fn with_coherence(mut self, coherence: Vec<f64>) -> Result<Self> {
        self.coherence = Some(coherence);
        self.validate()?;
        Ok(self)
    }

    /// Check the invariants listed at [`Frf::new`]; the message names the line (1-based point index).
    pub fn validate(&self) -> Result<()> {
        let n = self.frequency_hz.len();
        let src = self
            .metadata
            .source_path
            .as_deref()
            .map(|p| format!("{p}: "))
            .unwrap_or_default();
        if n == 0 {
            return Err(Error::Input(format!("{src}no data points")));
        }
        if self.values.len() != n {
            return Err(Error::Input(format!(
                "{src}{} frequencies but {} values",
                n,
                self.values.len()
            )));
        }
        if let Some(c) = &self.coherence {
            if c.len() != n {
                return Err(Error::Input(format!(
                    "{src}{} frequencies but {} coherence values",
                    n,
                    c.len()
                )));
            }
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(Error::Input(format!(
                    "{src}point {}: coherence is not finite",
                    i + 1
                )));
            }
        }
        for (i, f) in self.frequency_hz.iter().enumerate() {
            if !f.is_finite() || *f < 0.0 {
                return Err(Error::Input(format!(
                    "{src}point {}: frequency {f} Hz is not a finite non-negative number",
                    i + 1
                )));
            }
            if i > 0 && *f <= self.frequency_hz[i - 1] {
                return Err(Error::Input(format!(
                    "{src}point {}: frequency {f} Hz is not above the previous {} Hz (frequencies must be strictly increasing)",
                    i + 1,
                    self.frequency_hz[i - 1]
                )));
            }
        }
        if let Some(i) = self
            .values
            .iter()
            .position(|v| !v.re.is_finite() || !v.im.is_finite())
        {
            return Err(Error::Input(format!(
                "{src}point {} ({} Hz): value is NaN or infinite",
                i + 1,
                self.frequency_hz[i]
            )));
        }
        Ok(())
    }

    /// Number of frequency lines.
    pub fn len(&self) -> usize {
        self.frequency_hz.len()
    }

    /// True when there are no lines (never for a validated FRF).
    pub fn is_empty(&self) -> bool {
        self.frequency_hz.is_empty()
    }

    /// Convert exactly to another quantity: each step multiplies or divides by `iω`
    /// (SPEC §0: `Y = iωH`, `A = iωY`). A 0 Hz line cannot be divided by `iω`;
    /// it is dropped and a warning is recorded.
    pub fn to_quantity(&self, target: Quantity) -> Result<Frf> {
        let k = target.order() - self.quantity.order();
        if k == 0 {
            return Ok(self.clone());
        }
        let mut out = self.clone();
        out.quantity = target;
        if k < 0 && self.frequency_hz.first() == Some(&0.0) {
            out.frequency_hz.remove(0);
            out.values.remove(0);
            if let Some(c) = &mut out.coherence {
                c.remove(0);
            }
            out.metadata.warnings.push(format!(
                "the 0 Hz line was dropped: {} cannot be converted to {} at zero frequency",
                self.quantity, target
            ));
            if out.frequency_hz.is_empty() {
                return Err(Error::Input(
                    "no data left after dropping the 0 Hz line".into(),
                ));
            }
        }
        for (v, f) in out.values.iter_mut().zip(&out.frequency_hz) {
            let iw = Complex64::new(0.0, 2.0 * PI * f);
            *v = if k > 0 {
                *v * iw.powi(k)
            } else {
                *v / iw.powi(-k)
            };
        }
        Ok(out)
    }

    /// The FRF as mobility (m/(N s)).
    pub fn mobility(&self) -> Result<Frf> {
        self.to_quantity(Quantity::Mobility)
    }

    /// Level `20 log10 |value|` of the stored values (dB re 1 SI unit of the
    /// quantity; for mobility: dB re 1 m/(N s)). A zero value gives −∞.
    pub fn level_db(&self) -> Vec<f64> {
        self.values.iter().map(|v| level_db(*v)).collect()
    }

    /// The lines with `lo_hz ≤ f ≤ hi_hz`. Error when none are left.
    pub fn band(&self, lo_hz: f64, hi_hz: f64) -> Result<Frf> {
        if !(lo_hz <= hi_hz) {
            return Err(Error::Usage(format!(
                "band {lo_hz}:{hi_hz} Hz is empty (LO must not exceed HI)"
            )));
        }
        let idx: Vec<usize> = (0..self.len())
            .filter(|&i| self.frequency_hz[i] >= lo_hz && self.frequency_hz[i] <= hi_hz)
            .collect();
        if idx.is_empty() {
            return Err(Error::Input(format!(
                "no data between {lo_hz} and {hi_hz} Hz (data cover {} to {} Hz)",
                self.frequency_hz[0],
                self.frequency_hz[self.len() - 1]
            )));
        }
        Ok(self.select(&idx))
    }

    /// The lines at `indices` (in the order given; they must be valid and keep the
    /// frequencies increasing), with coherence and metadata carried over.
    pub fn select(&self, indices: &[usize]) -> Frf {
        Frf {
            frequency_hz: indices.iter().map(|&i| self.frequency_hz[i]).collect(),
            values: indices.iter().map(|&i| self.values[i]).collect(),
            quantity: self.quantity,
            coherence: self
                .coherence
                .as_ref()
                .map(|c| indices.iter().map(|&i| c[i]).collect()),
            metadata: self.metadata.clone(),
        }
    }

    /// Mean line spacing in Hz (0 for a single line).
    pub fn resolution_hz(&self) -> f64 {
        let n = self.len();
        if n < 2 {
            0.0
        } else {
            (self.frequency_hz[n - 1] - self.frequency_hz[0]) / (n - 1) as f64
        }
    }
}

/// `20 log10 |v|`.
pub fn level_db(v: Complex64) -> f64 {
    20.0 * v.norm().log10()
}

/// Parse a band `LO:HI` in Hz (as given to `--band`).
pub fn parse_band(text: &str) -> Result<(f64, f64)> {
    let (a, b) = text
        .split_once(':')
        .ok_or_else(|| Error::Usage(format!("band `{text}`: expected LO:HI in Hz, e.g. 20:400")))?;
    let lo: f64 = a
        .trim()
        .parse()
        .map_err(|_| Error::Usage(format!("band `{text}`: `{a}` is not a number")))?;
    let hi: f64 = b
        .trim()
        .parse()
        .map_err(|_| Error::Usage(format!("band `{text}`: `{b}` is not a number")))?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(Error::Usage(format!("band `{text}`: need 0 ≤ LO < HI")));
    }
    Ok((lo, hi))
}

/// Parse a frequency grid `LO:HI:STEP` in Hz (inclusive of HI when it falls on the grid).
pub fn parse_grid(text: &str) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    let bad = || {
        Error::Usage(format!(
            "frequency grid `{text}`: expected LO:HI:STEP in Hz, e.g. 20:2000:1"
        ))
    };
    if parts.len() != 3 {
        return Err(bad());
    }
    let v: Vec<f64> = parts
        .iter()
        .map(|p| p.trim().parse::<f64>().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    let (lo, hi, step) = (v[0], v[1], v[2]);
    if !(lo.is_finite() && hi.is_finite() && step.is_finite() && lo >= 0.0 && hi > lo && step > 0.0)
    {
        return Err(Error::Usage(format!(
            "frequency grid `{text}`: need 0 ≤ LO < HI and STEP > 0"
        )));
    }
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    if n > 10_000_000 {
        return Err(Error::Usage(format!(
            "frequency grid `{text}` has {n} points (limit 10 000 000)"
        )));
    }
    Ok((0..n).map(|i| lo + i as f64 * step).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(q: Quantity) -> Frf {
        let f = vec![0.0, 10.0, 100.0];
        let v = vec![
            Complex64::new(1.0, 0.0),
            Complex64::new(2.0, -1.0),
            Complex64::new(0.5, 3.0),
        ];
        Frf::new(f, v, q).unwrap()
    }

    #[test]
    fn conversions_are_exact_inverses() {
        let h = sample(Quantity::Mobility).band(1.0, 1e9).unwrap();
        for q in [Quantity::Receptance, Quantity::Accelerance] {
            let back = h
                .to_quantity(q)
                .unwrap()
                .to_quantity(Quantity::Mobility)
                .unwrap();
            for (a, b) in back.values.iter().zip(&h.values) {
                assert!((a - b).norm() <= 1e-15 * b.norm());
            }
        }
    }

    #[test]
    fn mobility_is_i_omega_receptance() {
        let h = Frf::new(
            vec![1.0],
            vec![Complex64::new(1.0, 0.0)],
            Quantity::Receptance,
        )
        .unwrap();
        let y = h.mobility().unwrap();
        assert!((y.values[0] - Complex64::new(0.0, 2.0 * PI)).norm() < 1e-15);
        let a = h.to_quantity(Quantity::Accelerance).unwrap();
        assert!((a.values[0] - Complex64::new(-(2.0 * PI).powi(2), 0.0)).norm() < 1e-12);
    }

    #[test]
    fn dc_line_dropped_when_dividing() {
        let a = sample(Quantity::Accelerance);
        let y = a.mobility().unwrap();
        assert_eq!(y.len(), 2);
        assert_eq!(y.metadata.warnings.len(), 1);
    }

    #[test]
    fn rejects_bad_frequencies() {
        let v = vec![Complex64::new(1.0, 0.0); 2];
        assert!(Frf::new(vec![1.0, 1.0], v.clone(), Quantity::Mobility).is_err());
        assert!(Frf::new(vec![2.0, 1.0], v.clone(), Quantity::Mobility).is_err());
        assert!(Frf::new(vec![f64::NAN, 1.0], v.clone(), Quantity::Mobility).is_err());
        assert!(Frf::new(
            vec![1.0, 2.0],
            vec![Complex64::new(f64::NAN, 0.0); 2],
            Quantity::Mobility
        )
        .is_err());
        assert!(Frf::new(vec![], vec![], Quantity::Mobility).is_err());
    }

    #[test]
    fn grid_and_band_parsing() {
        assert_eq!(parse_grid("20:22:1").unwrap(), vec![20.0, 21.0, 22.0]);
        assert!(parse_grid("20:10:1").is_err());
        assert_eq!(parse_band("20:400").unwrap(), (20.0, 400.0));
        assert!(parse_band("x:1").is_err());
    }
}
