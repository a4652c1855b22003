//! Frequency response functions: the data every loader produces and every
//! model is compared with.
//!
//! Conventions (docs/conventions.md §0): time dependence `exp(+iωt)`, `ω = 2πf`.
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
            other => Err(Error::InvalidOption {
                option: "quantity",
                value: None,
                why: format!(
                    "unknown quantity `{other}` (expected mobility, accelerance or receptance)"
                ),
            }),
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
///
/// The fields are private: every `Frf` satisfies the invariants of
/// [`Frf::new`] (at least one line, equal lengths, finite values, finite
/// frequencies ≥ 0 that strictly increase, finite coherence of the same
/// length), so code that takes one never checks them again. Read it through
/// the accessors; build a changed copy through the methods, which keep the
/// invariants ([`Frf::band`], [`Frf::to_quantity`], [`Frf::map_values`], …).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FrfData")]
pub struct Frf {
    /// Frequencies in Hz, finite, non-negative, strictly increasing.
    frequency_hz: Vec<f64>,
    /// Complex values in the SI unit of `quantity`.
    values: Vec<Complex64>,
    /// What the values are.
    quantity: Quantity,
    /// Ordinary coherence per line, when the source had it.
    coherence: Option<Vec<f64>>,
    /// Provenance.
    metadata: FrfMetadata,
}

/// The serialised form of an [`Frf`], validated into one on deserialisation.
#[derive(Deserialize)]
struct FrfData {
    frequency_hz: Vec<f64>,
    values: Vec<Complex64>,
    quantity: Quantity,
    coherence: Option<Vec<f64>>,
    #[serde(default)]
    metadata: FrfMetadata,
}

impl TryFrom<FrfData> for Frf {
    type Error = Error;
    fn try_from(d: FrfData) -> Result<Self> {
        let frf = Frf {
            frequency_hz: d.frequency_hz,
            values: d.values,
            quantity: d.quantity,
            coherence: d.coherence,
            metadata: d.metadata,
        };
        frf.validate()?;
        Ok(frf)
    }
}

impl Frf {
    /// Build and validate an FRF: equal lengths, at least one line, finite
    /// values, frequencies finite, ≥ 0 and strictly increasing.
    pub fn new(frequency_hz: Vec<f64>, values: Vec<Complex64>, quantity: Quantity) -> Result<Self> {
        Frf::with_parts(frequency_hz, values, quantity, None, FrfMetadata::default())
    }

    /// Build and validate an FRF from all its parts (coherence of the same
    /// length and finite; messages name `metadata.source_path`).
    pub fn with_parts(
        frequency_hz: Vec<f64>,
        values: Vec<Complex64>,
        quantity: Quantity,
        coherence: Option<Vec<f64>>,
        metadata: FrfMetadata,
    ) -> Result<Self> {
        let frf = Frf {
            frequency_hz,
            values,
            quantity,
            coherence,
            metadata,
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

    /// Replace the provenance (it carries no invariant).
    pub fn with_metadata(mut self, metadata: FrfMetadata) -> Self {
        self.metadata = metadata;
        self
    }

    /// Frequencies in Hz: finite, ≥ 0, strictly increasing.
    pub fn frequency_hz(&self) -> &[f64] {
        &self.frequency_hz
    }

    /// Complex values in the SI unit of [`Frf::quantity`], one per frequency.
    pub fn values(&self) -> &[Complex64] {
        &self.values
    }

    /// What the values are.
    pub fn quantity(&self) -> Quantity {
        self.quantity
    }

    /// Ordinary coherence per line, when the source had it.
    pub fn coherence(&self) -> Option<&[f64]> {
        self.coherence.as_deref()
    }

    /// Provenance: source file, format, dataset, labels, loader warnings.
    pub fn metadata(&self) -> &FrfMetadata {
        &self.metadata
    }

    /// The provenance, to add a label or a warning (it carries no invariant).
    pub fn metadata_mut(&mut self) -> &mut FrfMetadata {
        &mut self.metadata
    }

    /// The parts: (frequencies, values, quantity, coherence, metadata).
    pub fn into_parts(
        self,
    ) -> (
        Vec<f64>,
        Vec<Complex64>,
        Quantity,
        Option<Vec<f64>>,
        FrfMetadata,
    ) {
        (
            self.frequency_hz,
            self.values,
            self.quantity,
            self.coherence,
            self.metadata,
        )
    }

    /// The same grid with each value replaced by `f(frequency_hz, value)`
    /// (same quantity, coherence and metadata); an error when a new value is
    /// not finite.
    pub fn map_values(&self, mut f: impl FnMut(f64, Complex64) -> Complex64) -> Result<Frf> {
        let mut out = self.clone();
        for (v, fr) in out.values.iter_mut().zip(&self.frequency_hz) {
            *v = f(*fr, *v);
        }
        out.validate()?;
        Ok(out)
    }

    /// The first and last frequency, Hz.
    pub fn range_hz(&self) -> (f64, f64) {
        (self.frequency_hz[0], self.frequency_hz[self.len() - 1])
    }

    /// Check the invariants listed at [`Frf::new`]; the message names the line (1-based point index).
    fn validate(&self) -> Result<()> {
        let n = self.frequency_hz.len();
        let src = self
            .metadata
            .source_path
            .as_deref()
            .map(|p| format!("{p}: "))
            .unwrap_or_default();
        if n == 0 {
            return Err(Error::Data(format!("{src}no data points")));
        }
        if self.values.len() != n {
            return Err(Error::Data(format!(
                "{src}{} frequencies but {} values",
                n,
                self.values.len()
            )));
        }
        if let Some(c) = &self.coherence {
            if c.len() != n {
                return Err(Error::Data(format!(
                    "{src}{} frequencies but {} coherence values",
                    n,
                    c.len()
                )));
            }
            if let Some(i) = c.iter().position(|v| !v.is_finite()) {
                return Err(Error::Data(format!(
                    "{src}point {}: coherence is not finite",
                    i + 1
                )));
            }
        }
        for (i, f) in self.frequency_hz.iter().enumerate() {
            if !f.is_finite() || *f < 0.0 {
                return Err(Error::Data(format!(
                    "{src}point {}: frequency {f} Hz is not a finite non-negative number",
                    i + 1
                )));
            }
            if i > 0 && *f <= self.frequency_hz[i - 1] {
                return Err(Error::Data(format!(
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
            return Err(Error::Data(format!(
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
    /// (docs/conventions.md §0: `Y = iωH`, `A = iωY`). A 0 Hz line cannot be divided by `iω`;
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
                return Err(Error::Data(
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
            return Err(Error::option(
                "band",
                format!("{lo_hz}:{hi_hz}"),
                "empty (LO must not exceed HI)",
            ));
        }
        let idx: Vec<usize> = (0..self.len())
            .filter(|&i| self.frequency_hz[i] >= lo_hz && self.frequency_hz[i] <= hi_hz)
            .collect();
        if idx.is_empty() {
            return Err(Error::Data(format!(
                "no data between {lo_hz} and {hi_hz} Hz (data cover {} to {} Hz)",
                self.frequency_hz[0],
                self.frequency_hz[self.len() - 1]
            )));
        }
        Ok(self.select(&idx))
    }

    /// The lines at `indices` (valid and strictly increasing, so that the
    /// frequencies keep increasing; not empty), with coherence and metadata
    /// carried over. Panics on indices that break the invariants: they are a
    /// programming error.
    pub fn select(&self, indices: &[usize]) -> Frf {
        assert!(
            !indices.is_empty() && indices.windows(2).all(|w| w[0] < w[1]),
            "Frf::select: indices must be strictly increasing and not empty"
        );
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

    /// Every k-th line (the first included), k the smallest step that leaves
    /// at most `max_lines` (≥ 1) lines; the FRF itself when it has no more.
    pub fn thin(&self, max_lines: usize) -> Frf {
        if self.len() <= max_lines.max(1) {
            return self.clone();
        }
        let step = self.len().div_ceil(max_lines.max(1));
        let idx: Vec<usize> = (0..self.len()).step_by(step).collect();
        self.select(&idx)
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

/// Parse a band `LO:HI` in Hz (the option `band`, e.g. `20:400`).
pub fn parse_band(text: &str) -> Result<(f64, f64)> {
    parse_band_named(text, "band")
}

/// [`parse_band`] for the option called `option` (`band`, `high_band`).
pub fn parse_band_named(text: &str, option: &'static str) -> Result<(f64, f64)> {
    let bad = |why: String| Error::option(option, text, why);
    let (a, b) = text
        .split_once(':')
        .ok_or_else(|| bad("expected LO:HI in Hz, e.g. 20:400".into()))?;
    let lo: f64 = a
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{a}` is not a number")))?;
    let hi: f64 = b
        .trim()
        .parse()
        .map_err(|_| bad(format!("`{b}` is not a number")))?;
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && lo < hi) {
        return Err(bad("need 0 ≤ LO < HI".into()));
    }
    Ok((lo, hi))
}

/// Parse a frequency grid `LO:HI:STEP` in Hz (the option `frequency_grid`;
/// inclusive of HI when it falls on the grid).
pub fn parse_grid(text: &str) -> Result<Vec<f64>> {
    let bad = |why: &str| Error::option("frequency_grid", text, why);
    let parts: Vec<&str> = text.split(':').collect();
    let form = "expected LO:HI:STEP in Hz, e.g. 20:2000:1";
    if parts.len() != 3 {
        return Err(bad(form));
    }
    let v: Vec<f64> = parts
        .iter()
        .map(|p| p.trim().parse::<f64>().map_err(|_| bad(form)))
        .collect::<Result<_>>()?;
    let (lo, hi, step) = (v[0], v[1], v[2]);
    if !(lo.is_finite() && hi.is_finite() && step.is_finite() && lo >= 0.0 && hi > lo && step > 0.0)
    {
        return Err(bad("need 0 ≤ LO < HI and STEP > 0"));
    }
    let n = ((hi - lo) / step + 1e-9).floor() as usize + 1;
    if n > 10_000_000 {
        return Err(bad(&format!("{n} points (limit 10 000 000)")));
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
