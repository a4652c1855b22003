//! The log of an identification: one typed record per procedure step
//! ([`Step`]), with what the step used and found, written to the
//! `steps` array of a `tyrefit.fit/1` document (`docs/identification.md`).
//!
//! Each record serialises to an object with its name under `"step"` (and,
//! for the plate's Appendix A steps, `"done"`), its fields in alphabetical
//! order, non-finite numbers as `null` — the documents written before the
//! steps were typed, unchanged.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::{Map, Value};

use crate::identify::resonances::Resonance;
use crate::identify::Convergence;
use crate::params::Parameters;

/// `tyre`: the parameters the tyre description gives or implies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TyreStep {
    /// The model's parameters from the description (kr, kθ absent unless given).
    pub given: Parameters,
    /// What was derived from the geometry and material (Timoshenko beam).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub derived: Option<Vec<String>>,
}

/// `resonances`: where the resonances fitted come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "source", rename_all = "lowercase")]
pub enum ResonancesStep {
    /// A given list of natural frequencies.
    List {
        /// The frequencies, Hz.
        frequencies_hz: Vec<f64>,
    },
    /// The peaks of the mobility in the band.
    Peaks {
        /// Band searched, Hz.
        band_hz: (f64, f64),
        /// Prominence threshold, dB.
        prominence_db: f64,
        /// The peaks found.
        peaks: Vec<Resonance>,
    },
    /// The physical poles of an LSCF estimate of the mobility in the band
    /// (their hysteretic frequencies and loss factors), used instead of the
    /// peaks ([`crate::identify::resonances::fit_resonances`]).
    Poles {
        /// Band, Hz.
        band_hz: (f64, f64),
        /// Highest model order of the LSCF sweep.
        max_order: usize,
        /// What was asked for: `poles`, or `auto` (the poles find a mode the peaks miss).
        asked: String,
        /// The modes used, in frequency order.
        poles: Vec<Resonance>,
        /// Prominence threshold of the peaks, dB.
        prominence_db: f64,
        /// The peaks of |Y| in the band, for comparison.
        peaks: Vec<Resonance>,
        /// Pole frequencies no peak matches, Hz.
        missed_by_peaks_hz: Vec<f64>,
    },
}

/// One start of the resonance fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartCandidate {
    /// Where it comes from (`closed form, n = 1, 2`, `tyre description`).
    pub from: String,
    /// kr, N/m².
    pub kr_n_m2: f64,
    /// kθ, N/m².
    pub ktheta_n_m2: f64,
}

/// `start`: the start values tried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartStep {
    /// Every start tried, in order.
    pub candidates: Vec<StartCandidate>,
}

/// `resonance_fit`: the best start's frequency least squares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResonanceFitStep {
    /// The winning start.
    pub start: String,
    /// Rounds of assignment and least squares.
    pub rounds: usize,
    /// True when the assignment stopped changing.
    pub stable: bool,
    /// RMS of `ln(f_model/f_measured)`.
    pub rms_log_residual: f64,
    /// Condition number of the scaled Jacobian (`null` when not finite).
    pub condition_number: Option<f64>,
    /// How the optimiser ended.
    pub convergence: Convergence,
}

/// `loss_factors`: the half-power loss factors of the matched peaks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LossFactorsStep {
    /// Half-power loss factors of the matched peaks, ascending.
    pub half_power: Vec<f64>,
    /// Their median.
    pub median: Option<f64>,
    /// The value set (None when every loss factor is given).
    pub used: Option<f64>,
    /// The loss factors set to it.
    pub set: Vec<String>,
    /// The loss factors kept at the tyre description's value.
    pub held_as_given: Vec<String>,
}

/// `curve_refinement` of the ring and beam: least squares on the level curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurveRefinementStep {
    /// Band, Hz.
    pub band_hz: (f64, f64),
    /// Parameters refined.
    pub free: Vec<String>,
    /// Lines used.
    pub lines: usize,
    /// RMS level difference at the end, dB.
    pub rms_db: f64,
    /// Condition number of the scaled Jacobian (`null` when not finite).
    pub condition_number: Option<f64>,
    /// How the optimiser ended.
    pub convergence: Convergence,
}

/// `curve_refinement` of the SDOF model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SdofRefinementStep {
    /// Band, Hz.
    pub band_hz: (f64, f64),
    /// Parameters refined.
    pub free: Vec<String>,
    /// Iterations used.
    pub iterations: u64,
    /// True when a convergence criterion stopped the optimiser.
    pub converged: bool,
}

/// `first_resonance` of the SDOF fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FirstResonanceStep {
    /// Peak frequency, Hz.
    pub frequency_hz: f64,
    /// Level, dB re 1 m/(N s).
    pub level_db: f64,
    /// Prominence, dB.
    pub prominence_db: f64,
    /// Half-power loss factor, when measured.
    pub half_power_loss_factor: Option<f64>,
    /// Number of peaks found in the band.
    pub peaks_found: usize,
}

/// `mass` of the SDOF fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MassStep {
    /// Where the mass comes from.
    pub source: String,
    /// Band of the mass line, Hz (absent when the mass is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<(f64, f64)>,
    /// Lines of the mass line used (absent when the mass is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<usize>,
    /// Mass, kg.
    pub mass_kg: f64,
}

/// `closed_form` of the SDOF fit to a mobility: K and C from f0, η and M.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SdofClosedFormStep {
    /// K, N/m.
    pub stiffness_n_m: f64,
    /// C, N s/m.
    pub damping_n_s_m: f64,
    /// The equations used.
    pub equations: String,
}

/// `closed_form` of the SDOF fit to a given natural frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SdofFrequencyStep {
    /// The natural frequency used, Hz.
    pub frequency_hz: f64,
    /// The given mass, kg.
    pub mass_kg: f64,
    /// Where they come from.
    pub source: String,
}

/// A plate procedure step that was done (with what it used and found) or
/// skipped (with why); serialised with `"done": true` / `false`.
#[derive(Debug, Clone, PartialEq)]
pub enum Stage<T> {
    /// Done.
    Done(T),
    /// Skipped.
    Skipped(Skipped),
}

/// Why a plate procedure step was skipped, and the band it looked at.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Skipped {
    /// Why.
    pub reason: String,
    /// The band searched (foundation step), Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search_band_hz: Option<(f64, f64)>,
    /// The high band (bending step), Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high_band_hz: Option<(f64, f64)>,
    /// The fit band (tension step), Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<(f64, f64)>,
    /// The loss factors per resonance that were computed (η_t step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub per_resonance: Option<Vec<f64>>,
}

impl Skipped {
    /// Skipped for `reason`, no band.
    pub fn because(reason: impl Into<String>) -> Self {
        Skipped {
            reason: reason.into(),
            ..Skipped::default()
        }
    }
}

/// `foundation` (plate, Appendix A step 1): s from the rim anti-resonance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FoundationStep {
    /// Band searched for the anti-resonance, Hz.
    pub search_band_hz: (f64, f64),
    /// The anti-resonance, Hz.
    pub antiresonance_hz: f64,
    /// Rim mass, kg.
    pub rim_mass_kg: f64,
    /// Plate length, m.
    pub lx_m: f64,
    /// Plate width, m.
    pub ly_m: f64,
    /// s, N/m³.
    pub s_n_m3: f64,
    /// η_s from the anti-resonance's half-power width, when inside the data.
    pub eta_s: Option<f64>,
    /// The equation used.
    pub equation: String,
}

/// `bending` (plate, step 2): Bxy from the high band's mean of Re Y.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BendingStep {
    /// The high band, Hz.
    pub high_band_hz: (f64, f64),
    /// Lines in it.
    pub lines: usize,
    /// Mean of Re Y over it, m/(N s).
    pub mean_re_mobility_m_n_s: f64,
    /// Bxy, N m.
    pub bxy_n_m: f64,
    /// The assumed Bx/By.
    pub bx_by_ratio: f64,
    /// Bx, N m.
    pub bx_n_m: f64,
    /// By, N m.
    pub by_n_m: f64,
    /// Peaks of the high band whose loss factors give η_b, Hz.
    pub eta_b_peaks_hz: Vec<f64>,
    /// Their median loss factor.
    pub eta_b: Option<f64>,
    /// The equation used.
    pub equation: String,
}

/// `tensions` (plate, step 3): T0x, T0y from resonances of lateral order 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TensionsStep {
    /// Fit band, Hz.
    pub band_hz: (f64, f64),
    /// The resonances used, Hz.
    pub resonances_hz: Vec<f64>,
    /// Their circumferential orders.
    pub orders: Vec<i64>,
    /// Their lateral order (1).
    pub lateral_order: i64,
    /// How the orders were assigned.
    pub assignment: String,
    /// Resonances above this were left out (not lateral order 1), Hz.
    pub kept_below_hz: Option<f64>,
    /// Rank of the least-squares system (1: T0x and T0y not separated).
    pub rank: usize,
    /// T0x, N/m.
    pub t0x_n_m: f64,
    /// T0y, N/m.
    pub t0y_n_m: f64,
    /// The s used, N/m³.
    pub s_n_m3_used: f64,
    /// The equation used.
    pub equation: String,
}

/// `eta_t` (plate, step 4): η_t from the half-power loss factors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EtaTStep {
    /// η_t per resonance.
    pub per_resonance: Vec<f64>,
    /// Their median.
    pub eta_t: f64,
    /// The equation used.
    pub equation: String,
}

/// `refinement` (plate, step 5): least squares on the level curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlateRefinementStep {
    /// Band, Hz.
    pub band_hz: (f64, f64),
    /// Lines used.
    pub lines: usize,
    /// Lines in the band.
    pub lines_in_band: usize,
    /// Parameters refined.
    pub free: Vec<String>,
    /// Parameters identified by a step and held.
    pub held_from_steps: Vec<String>,
    /// Iterations used.
    pub iterations: u64,
    /// True when a convergence criterion stopped the optimiser.
    pub converged: bool,
    /// Final cost `½ Σ r²`.
    pub cost: f64,
    /// Condition number of the scaled Jacobian (`null` when not finite).
    pub condition_number: Option<f64>,
}

/// One step of an identification procedure, as logged in a fit document.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// `tyre` (ring, beam).
    Tyre(TyreStep),
    /// `resonances` (ring, beam).
    Resonances(ResonancesStep),
    /// `start` (ring, beam).
    Start(StartStep),
    /// `resonance_fit` (ring, beam).
    ResonanceFit(ResonanceFitStep),
    /// `loss_factors` (ring, beam).
    LossFactors(LossFactorsStep),
    /// `curve_refinement` (ring, beam).
    CurveRefinement(CurveRefinementStep),
    /// `first_resonance` (SDOF).
    FirstResonance(FirstResonanceStep),
    /// `mass` (SDOF).
    Mass(MassStep),
    /// `closed_form` (SDOF, from a mobility).
    SdofClosedForm(SdofClosedFormStep),
    /// `closed_form` (SDOF, from a given natural frequency).
    SdofFrequency(SdofFrequencyStep),
    /// `curve_refinement` (SDOF).
    SdofRefinement(SdofRefinementStep),
    /// `foundation` (plate).
    Foundation(Stage<FoundationStep>),
    /// `bending` (plate).
    Bending(Stage<BendingStep>),
    /// `tensions` (plate).
    Tensions(Stage<TensionsStep>),
    /// `eta_t` (plate).
    EtaT(Stage<EtaTStep>),
    /// `refinement` (plate).
    Refinement(Stage<PlateRefinementStep>),
    /// A step read from a document that this version does not know, or
    /// whose numbers were written as `null` where it expects a number: kept
    /// as it was written.
    Other(Value),
}

fn object<T: Serialize>(t: &T) -> Map<String, Value> {
    match serde_json::to_value(t) {
        Ok(Value::Object(m)) => m,
        _ => Map::new(),
    }
}

fn stage<T: Serialize>(s: &Stage<T>) -> (Map<String, Value>, bool) {
    match s {
        Stage::Done(t) => (object(t), true),
        Stage::Skipped(k) => (object(k), false),
    }
}

impl Step {
    /// The step's name in the document (`"step"`).
    pub fn name(&self) -> &'static str {
        match self {
            Step::Tyre(_) => "tyre",
            Step::Resonances(_) => "resonances",
            Step::Start(_) => "start",
            Step::ResonanceFit(_) => "resonance_fit",
            Step::LossFactors(_) => "loss_factors",
            Step::CurveRefinement(_) | Step::SdofRefinement(_) => "curve_refinement",
            Step::FirstResonance(_) => "first_resonance",
            Step::Mass(_) => "mass",
            Step::SdofClosedForm(_) | Step::SdofFrequency(_) => "closed_form",
            Step::Foundation(_) => "foundation",
            Step::Bending(_) => "bending",
            Step::Tensions(_) => "tensions",
            Step::EtaT(_) => "eta_t",
            Step::Refinement(_) => "refinement",
            Step::Other(_) => "other",
        }
    }

    /// The record as a JSON object: its fields, `step`, and `done` for a
    /// plate step (keys sorted, as `serde_json` maps are).
    pub fn to_value(&self) -> Value {
        let (mut m, done) = match self {
            Step::Other(v) => return v.clone(),
            Step::Tyre(s) => (object(s), None),
            Step::Resonances(s) => (object(s), None),
            Step::Start(s) => (object(s), None),
            Step::ResonanceFit(s) => (object(s), None),
            Step::LossFactors(s) => (object(s), None),
            Step::CurveRefinement(s) => (object(s), None),
            Step::FirstResonance(s) => (object(s), None),
            Step::Mass(s) => (object(s), None),
            Step::SdofClosedForm(s) => (object(s), None),
            Step::SdofFrequency(s) => (object(s), None),
            Step::SdofRefinement(s) => (object(s), None),
            Step::Foundation(s) => stage(s).map_done(),
            Step::Bending(s) => stage(s).map_done(),
            Step::Tensions(s) => stage(s).map_done(),
            Step::EtaT(s) => stage(s).map_done(),
            Step::Refinement(s) => stage(s).map_done(),
        };
        m.insert("step".into(), Value::from(self.name()));
        if let Some(d) = done {
            m.insert("done".into(), Value::from(d));
        }
        Value::Object(m)
    }

    /// Read a record back from its JSON object.
    pub fn from_value(v: Value) -> std::result::Result<Step, serde_json::Error> {
        let name = v
            .get("step")
            .and_then(Value::as_str)
            .ok_or_else(|| serde_json::Error::custom("a step without a `step` name"))?
            .to_string();
        let done = v.get("done").and_then(Value::as_bool);
        fn staged<T: serde::de::DeserializeOwned>(
            v: Value,
            done: Option<bool>,
        ) -> std::result::Result<Stage<T>, serde_json::Error> {
            Ok(if done == Some(false) {
                Stage::Skipped(serde_json::from_value(v)?)
            } else {
                Stage::Done(serde_json::from_value(v)?)
            })
        }
        Ok(match name.as_str() {
            "tyre" => Step::Tyre(serde_json::from_value(v)?),
            "resonances" => Step::Resonances(serde_json::from_value(v)?),
            "start" => Step::Start(serde_json::from_value(v)?),
            "resonance_fit" => Step::ResonanceFit(serde_json::from_value(v)?),
            "loss_factors" => Step::LossFactors(serde_json::from_value(v)?),
            "curve_refinement" if v.get("lines").is_some() => {
                Step::CurveRefinement(serde_json::from_value(v)?)
            }
            "curve_refinement" => Step::SdofRefinement(serde_json::from_value(v)?),
            "first_resonance" => Step::FirstResonance(serde_json::from_value(v)?),
            "mass" => Step::Mass(serde_json::from_value(v)?),
            "closed_form" if v.get("frequency_hz").is_some() => {
                Step::SdofFrequency(serde_json::from_value(v)?)
            }
            "closed_form" => Step::SdofClosedForm(serde_json::from_value(v)?),
            "foundation" => Step::Foundation(staged(v, done)?),
            "bending" => Step::Bending(staged(v, done)?),
            "tensions" => Step::Tensions(staged(v, done)?),
            "eta_t" => Step::EtaT(staged(v, done)?),
            "refinement" => Step::Refinement(staged(v, done)?),
            other => return Err(serde_json::Error::custom(format!("unknown step `{other}`"))),
        })
    }
}

trait MapDone {
    fn map_done(self) -> (Map<String, Value>, Option<bool>);
}

impl MapDone for (Map<String, Value>, bool) {
    fn map_done(self) -> (Map<String, Value>, Option<bool>) {
        (self.0, Some(self.1))
    }
}

impl Serialize for Step {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.to_value().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Step {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        if !v.is_object() {
            return Err(D::Error::custom("a step must be a JSON object"));
        }
        Ok(Step::from_value(v.clone()).unwrap_or(Step::Other(v)))
    }
}

/// `x` when finite, else None (written as `null`).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_serialise_sorted_with_name_and_done_and_read_back() {
        let s = Step::Foundation(Stage::Skipped(Skipped {
            reason: "no anti-resonance in the band".into(),
            search_band_hz: Some((20.0, 106.0)),
            ..Skipped::default()
        }));
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(
            text,
            r#"{"done":false,"reason":"no anti-resonance in the band","search_band_hz":[20.0,106.0],"step":"foundation"}"#
        );
        assert_eq!(serde_json::from_str::<Step>(&text).unwrap(), s);
        let r = Step::CurveRefinement(CurveRefinementStep {
            band_hz: (20.0, 400.0),
            free: vec!["kr_n_m2".into()],
            lines: 96,
            rms_db: 1.5,
            condition_number: finite(f64::INFINITY),
            convergence: Convergence::default(),
        });
        let v = r.to_value();
        assert_eq!(v["condition_number"], Value::Null);
        assert_eq!(v["step"], "curve_refinement");
        assert_eq!(Step::from_value(v).unwrap(), r);
    }
}
