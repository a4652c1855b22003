//! Conversion of a dataset read from the file to an [`Frf`]: the quantity and
//! the factor to SI from the axis codes, the unit labels and the last dataset
//! 164 (or the options), the labels kept in the metadata, the checks on the
//! points (finite, strictly increasing, non-negative abscissa) with the data
//! line named, and the attachment of coherence datasets to their FRFs.

use std::collections::BTreeMap;
use std::path::Path;

use num_complex::Complex64;

use super::read::{AxisRecord, Raw, UnitSystem};
use crate::error::{Error, Result};
use crate::frf::{Frf, FrfMetadata, Quantity};
use crate::io::{units, LoadOptions};

/// Name of a UFF function type code.
pub fn function_type_name(code: i64) -> &'static str {
    match code {
        0 => "general or unknown",
        1 => "time response",
        2 => "auto spectrum",
        3 => "cross spectrum",
        4 => "frequency response function",
        5 => "transmissibility",
        6 => "coherence",
        7 => "auto correlation",
        8 => "cross correlation",
        9 => "power spectral density",
        10 => "energy spectral density",
        11 => "probability density function",
        12 => "spectrum",
        13 => "cumulative frequency distribution",
        14 => "peaks valley",
        15 => "stress/cycles",
        16 => "strain/cycles",
        17 => "orbit",
        18 => "mode indicator function",
        19 => "force pattern",
        20 => "partial power",
        21 => "partial coherence",
        22 => "eigenvalue",
        23 => "eigenvector",
        24 => "shock response spectrum",
        25 => "finite impulse response filter",
        26 => "multiple coherence",
        27 => "order function",
        _ => "unknown function type",
    }
}

/// Name of a UFF specific data type (axis) code.
pub fn data_type_name(code: i64) -> &'static str {
    match code {
        0 => "unknown",
        1 => "general",
        2 => "stress",
        3 => "strain",
        5 => "temperature",
        6 => "heat flux",
        8 => "displacement",
        9 => "reaction force",
        11 => "velocity",
        12 => "acceleration",
        13 => "excitation force",
        15 => "pressure",
        16 => "mass",
        17 => "time",
        18 => "frequency",
        19 => "rpm",
        20 => "order",
        21 => "sound pressure",
        22 => "sound intensity",
        23 => "sound power",
        _ => "other",
    }
}

fn none_if_empty(s: &str) -> Option<&str> {
    let t = s.trim();
    if t.is_empty() || t.eq_ignore_ascii_case("none") {
        None
    } else {
        Some(t)
    }
}

fn ordinate_type_name(t: i64) -> &'static str {
    match t {
        2 => "real single",
        4 => "real double",
        5 => "complex single",
        6 => "complex double",
        _ => "unknown",
    }
}

/// FRF quantity implied by the axis codes (numerator over force).
fn codes_quantity(function_type: i64, num: i64, den: i64) -> Option<Quantity> {
    let force_den = matches!(den, 13 | 9) || (function_type == 4 && matches!(den, 0 | 1));
    if !force_den {
        return None;
    }
    match num {
        8 => Some(Quantity::Receptance),
        11 => Some(Quantity::Mobility),
        12 => Some(Quantity::Accelerance),
        _ => None,
    }
}

/// The unit labels of the ordinate (records 9 and 10) and what they say.
struct UnitLabels {
    /// `(num)/(den)` as [`units::parse_dims`] reads it.
    text: Option<String>,
    /// `num/den` as shown in messages and kept as the original unit.
    shown: Option<String>,
    /// The labels parsed (None when both are empty).
    dims: Option<std::result::Result<units::Dims, Error>>,
    /// The FRF quantity and factor to SI the labels give.
    frf: Option<(Quantity, f64)>,
    /// A motion over a force (by code or label): its quantity and factor to SI.
    motion: Option<(Quantity, f64)>,
    /// The numerator label alone, when it is a motion (non-FRF datasets).
    numerator_motion: Option<(Quantity, f64)>,
}

impl UnitLabels {
    fn new(num: &AxisRecord, den: &AxisRecord) -> Self {
        let num_unit = none_if_empty(&num.unit);
        let den_unit = none_if_empty(&den.unit);
        let text: Option<String> = match (num_unit, den_unit) {
            (Some(a), Some(b)) => Some(format!("({a})/({b})")),
            (Some(a), None) => Some(a.to_string()),
            (None, Some(b)) => Some(format!("1/({b})")),
            (None, None) => None,
        };
        let shown: Option<String> = match (num_unit, den_unit) {
            (Some(a), Some(b)) => Some(format!("{a}/{b}")),
            (Some(a), None) => Some(a.to_string()),
            (None, Some(b)) => Some(format!("1/{b}")),
            (None, None) => None,
        };
        let dims = text.as_deref().map(units::parse_dims);
        let frf = match &dims {
            Some(Ok(d)) => d.quantity().map(|q| (q, d.scale)),
            _ => None,
        };
        // numerator label a motion, denominator a force by code or label
        let motion = match (
            num_unit.map(units::parse_dims),
            den_unit.map(units::parse_dims),
        ) {
            (Some(Ok(nd)), None) if matches!(den.code, 13 | 9) => {
                nd.motion().map(|q| (q, nd.scale))
            }
            (Some(Ok(nd)), Some(Ok(dd))) if dd.is_force() => {
                nd.motion().map(|q| (q, nd.scale / dd.scale))
            }
            _ => None,
        };
        let numerator_motion = num_unit
            .and_then(|u| units::parse_dims(u).ok())
            .and_then(|d| d.motion().map(|q| (q, d.scale)));
        Self {
            text,
            shown,
            dims,
            frf,
            motion,
            numerator_motion,
        }
    }

    fn shown(&self) -> &str {
        self.shown.as_deref().unwrap_or("")
    }
}

/// Where the labels do not give the unit, the last dataset 164 does; without one, SI.
struct Assumed<'a>(Option<&'a UnitSystem>);

impl Assumed<'_> {
    /// The factor to SI of an FRF in the file's units.
    fn frf_scale(&self) -> f64 {
        self.0.map_or(1.0, UnitSystem::frf_to_si)
    }

    /// Where the unit of `q` comes from, for messages.
    fn from(&self, q: Quantity) -> String {
        match self.0 {
            Some(u) if u.is_si() => format!("SI {} from {}", q.si_unit(), u.describe()),
            Some(u) => format!(
                "{} × {} (file units of {})",
                q.si_unit(),
                u.frf_to_si(),
                u.describe()
            ),
            None => format!("SI {} assumed (no dataset 164)", q.si_unit()),
        }
    }

    /// The unit of `q` in the file's units, as kept as the original unit.
    fn unit(&self, q: Quantity) -> String {
        match self.0 {
            Some(u) if !u.is_si() => format!("{} ×{}", q.si_unit(), 1.0 / u.frf_to_si()),
            _ => q.si_unit().to_string(),
        }
    }
}

/// The metadata labels of a dataset: its ids, function and ordinate types,
/// abscissa, axes, unit system, entities and where it is in the file.
fn dataset_labels(raw: &Raw) -> BTreeMap<String, String> {
    let [ax, num, den, _] = &raw.axes;
    let mut labels = BTreeMap::new();
    for (k, id) in raw.ids.iter().enumerate() {
        labels.insert(format!("id{}", k + 1), id.clone());
    }
    labels.insert("function_type".into(), raw.function_type.to_string());
    labels.insert(
        "function".into(),
        function_type_name(raw.function_type).into(),
    );
    labels.insert(
        "ordinate_type".into(),
        ordinate_type_name(raw.ord_type).into(),
    );
    labels.insert(
        "abscissa_spacing".into(),
        if raw.even { "even" } else { "uneven" }.into(),
    );
    if raw.even {
        labels.insert("abscissa_min".into(), format!("{:e}", raw.xmin));
        labels.insert("abscissa_increment".into(), format!("{:e}", raw.dx));
    }
    labels.insert(
        "axis_codes".into(),
        format!("{}/{}/{}", ax.code, num.code, den.code),
    );
    for (name, a) in [("abscissa", ax), ("ordinate", num), ("denominator", den)] {
        labels.insert(format!("{name}_label"), a.label.clone());
        labels.insert(format!("{name}_unit"), a.unit.clone());
        labels.insert(format!("{name}_data_type"), data_type_name(a.code).into());
    }
    if let Some(u) = &raw.units {
        labels.insert("unit_system".into(), u.describe());
    }
    labels.insert("response_entity".into(), raw.resp.0.clone());
    labels.insert("reference_entity".into(), raw.refr.0.clone());
    labels.insert("record_line".into(), raw.start_line.to_string());
    if let Some(b) = &raw.binary {
        labels.insert("binary".into(), b.clone());
    }
    labels
}

/// The quantity, factor to SI and original unit of an FRF dataset: from the
/// axis codes and the unit labels (the codes win when they disagree), then
/// the unit or quantity the options give.
fn frf_quantity(
    raw: &Raw,
    lab: &UnitLabels,
    options: &LoadOptions,
    warnings: &mut Vec<String>,
    perr: &dyn Fn(String) -> Error,
) -> Result<(Quantity, f64, String)> {
    let dname = format!("dataset {}", raw.index);
    let [ax, num, den, _] = &raw.axes;
    let assumed = Assumed(raw.units.as_ref());
    let codes_q = codes_quantity(raw.function_type, num.code, den.code);
    if ax.code != 18 && ax.code != 0 {
        warnings.push(format!(
            "abscissa axis code {} ({}) is not frequency (18); read as Hz",
            ax.code,
            data_type_name(ax.code)
        ));
    }
    let file: Option<(Quantity, f64, String)> = match (codes_q, lab.frf.or(lab.motion)) {
        (Some(q), Some((lq, s))) if lq == q => Some((q, s, lab.shown.clone().unwrap_or_default())),
        (Some(q), Some((lq, _))) => {
            warnings.push(format!(
                "axis codes {}/{} say {q} but the unit labels `{}` say {lq}: axis codes used, {}",
                num.code,
                den.code,
                lab.shown(),
                assumed.from(q)
            ));
            Some((q, assumed.frf_scale(), assumed.unit(q)))
        }
        (Some(q), None) => {
            match &lab.text {
                None => warnings.push(format!(
                    "unit labels empty: {} from axis codes {}/{}",
                    assumed.from(q),
                    num.code,
                    den.code
                )),
                Some(_) => warnings.push(format!(
                    "unit labels `{}` not understood: {} from axis codes {}/{}",
                    lab.shown(),
                    assumed.from(q),
                    num.code,
                    den.code
                )),
            }
            Some((q, assumed.frf_scale(), assumed.unit(q)))
        }
        (None, Some((q, s))) => Some((q, s, lab.shown.clone().unwrap_or_default())),
        (None, None) => match (&lab.dims, &lab.text) {
            (Some(Err(_)), Some(_)) if options.unit.is_none() && options.quantity.is_none() => {
                return Err(perr(format!(
                    "{dname}: unknown unit `{}` in the ordinate unit labels (axis codes {}/{} do not give the quantity); give the unit to assume",
                    lab.shown(),
                    num.code,
                    den.code
                )))
            }
            (Some(Ok(_)), Some(_)) if options.unit.is_none() && options.quantity.is_none() => {
                return Err(perr(format!(
                    "{dname}: unit `{}` is not a receptance, mobility or accelerance unit; give the quantity or unit to assume",
                    lab.shown()
                )))
            }
            _ => None,
        },
    };
    if let (Some(u), Some((_, s, fu)), Some(_)) = (&raw.units, &file, lab.frf.or(lab.motion)) {
        if ((s / u.frf_to_si()) - 1.0).abs() > 1e-9 {
            warnings.push(format!(
                "unit labels `{fu}` used; they disagree with {} (factor {} to SI, the labels give {s})",
                u.describe(),
                u.frf_to_si()
            ));
        }
    }
    let opt = options.parsed_unit()?;
    Ok(match (opt, options.quantity, file) {
        (Some((q, s)), _, f) => {
            let u = options.unit.clone().unwrap_or_default();
            if let Some((fq, fs, fu)) = f {
                if (fq, fs) != (q, s) {
                    warnings.push(format!(
                        "the unit `{u}` given overrides the file's `{fu}` ({fq})"
                    ));
                }
            }
            (q, s, u)
        }
        (None, Some(q), Some((fq, fs, fu))) => {
            if fq == q {
                (q, fs, fu)
            } else {
                warnings.push(format!(
                    "the quantity {q} given overrides the file's {fq}; values read in {}",
                    assumed.unit(q)
                ));
                (q, assumed.frf_scale(), assumed.unit(q))
            }
        }
        (None, Some(q), None) => (q, assumed.frf_scale(), assumed.unit(q)),
        (None, None, Some(f)) => f,
        (None, None, None) => {
            warnings.push(format!(
                "neither axis codes ({}/{}) nor unit labels give the quantity: read as mobility, {} (give the quantity or unit to assume)",
                num.code,
                den.code,
                assumed.from(Quantity::Mobility)
            ));
            (
                Quantity::Mobility,
                assumed.frf_scale(),
                assumed.unit(Quantity::Mobility),
            )
        }
    })
}

/// The quantity, factor and unit of a dataset that is not an FRF: a motion
/// ordinate (by code or label) in SI, anything else as written under the
/// placeholder quantity `mobility`; the `kind` and `ordinate_si` labels.
fn other_quantity(
    raw: &Raw,
    lab: &UnitLabels,
    labels: &mut BTreeMap<String, String>,
    warnings: &mut Vec<String>,
) -> (Quantity, f64, String) {
    let [ax, num, _, _] = &raw.axes;
    let kind = function_type_name(raw.function_type);
    labels.insert("kind".into(), kind.into());
    let motion_scale = raw.units.as_ref().map_or(1.0, UnitSystem::motion_to_si);
    let motion = match num.code {
        8 => Some((Quantity::Receptance, motion_scale)),
        11 => Some((Quantity::Mobility, motion_scale)),
        12 => Some((Quantity::Accelerance, motion_scale)),
        _ => None,
    };
    let m = match (motion, lab.numerator_motion) {
        (Some((q, _)), Some((lq, s))) if q == lq => Some((q, s)),
        (Some(m), _) => Some(m),
        (None, l) => l,
    };
    let abscissa = if ax.code == 17 || none_if_empty(&ax.unit) == Some("s") {
        "time in s"
    } else {
        "the file's abscissa"
    };
    match m {
        Some((q, s)) => {
            let si = match q {
                Quantity::Receptance => "m",
                Quantity::Mobility => "m/s",
                Quantity::Accelerance => "m/s^2",
            };
            labels.insert("ordinate_si".into(), format!("{si} (converted to SI)"));
            warnings.push(format!(
                "not an FRF (function type {}, {kind}): the ordinate is {}, values in SI ({si}); `frequency_hz` holds {abscissa}",
                raw.function_type,
                data_type_name(match q {
                    Quantity::Receptance => 8,
                    Quantity::Mobility => 11,
                    Quantity::Accelerance => 12,
                }),
            ));
            (q, s, lab.shown.clone().unwrap_or_default())
        }
        None => {
            labels.insert("ordinate_si".into(), "as written (no SI conversion)".into());
            warnings.push(format!(
                "not an FRF (function type {}, {kind}, unit `{}`): values kept as written; the quantity `mobility` is a placeholder; `frequency_hz` holds {abscissa}",
                raw.function_type,
                lab.shown.as_deref().unwrap_or("none")
            ));
            (
                Quantity::Mobility,
                1.0,
                lab.shown.clone().unwrap_or_default(),
            )
        }
    }
}

/// The points checked, with the data line (ASCII) or the record (58b) named:
/// finite, strictly increasing abscissa starting at or above 0, finite values.
fn check_points(raw: &Raw, is_frf: bool, path: &Path) -> Result<()> {
    let dname = format!("dataset {}", raw.index);
    let per = raw.per_point();
    let x_at = |k: usize| k * per;
    let at = |i: usize, msg: String| Error::parse(path, Some(raw.value_line(i)), msg);
    for k in 0..raw.x.len() {
        let xv = raw.x[k];
        if !xv.is_finite() {
            return Err(at(
                x_at(k),
                format!("{dname}: abscissa point {} is not finite", k + 1),
            ));
        }
        if k > 0 && xv <= raw.x[k - 1] {
            return Err(at(x_at(k), format!(
                "{dname}: abscissa point {} ({xv}) is not above point {} ({}): the abscissa must be strictly increasing",
                k + 1,
                k,
                raw.x[k - 1]
            )));
        }
        let v = raw.y[k];
        if !(v.re.is_finite() && v.im.is_finite()) {
            // the first bad value of the point: re (after x when uneven), then im
            let re_at = x_at(k) + usize::from(!raw.even);
            let bad = if v.re.is_finite() { re_at + 1 } else { re_at };
            return Err(at(
                bad,
                format!(
                    "{dname}: point {} (x = {xv}): value is NaN or infinite",
                    k + 1
                ),
            ));
        }
    }
    if raw.x[0] < 0.0 {
        return Err(Error::parse(
            path,
            Some(raw.start_line),
            format!(
                "{dname}: abscissa starts at {} (negative){}",
                raw.x[0],
                if is_frf {
                    " frequency"
                } else {
                    "; tyrefit stores the abscissa as a non-negative axis"
                }
            ),
        ));
    }
    Ok(())
}

/// Convert one dataset read from the file to an [`Frf`]: warnings for
/// unknown axis codes, the metadata labels, the quantity and factor to SI
/// ([`frf_quantity`] or [`other_quantity`]), the points checked, the values
/// scaled.
pub(super) fn to_frf(
    mut raw: Raw,
    path: &Path,
    options: &LoadOptions,
    skipped: &[String],
) -> Result<Frf> {
    let start_line = raw.start_line;
    let perr = |msg: String| Error::parse(path, Some(start_line), msg);
    let dname = format!("dataset {}", raw.index);
    let mut warnings = std::mem::take(&mut raw.warnings);
    if raw.index == 0 && !skipped.is_empty() {
        warnings.push(format!("skipped non-58 datasets: {}", skipped.join(", ")));
    }
    let [_, num, den, z] = &raw.axes;
    // (an unknown abscissa code gets the "not frequency" warning below)
    for (rec, what, a) in [
        (9, "ordinate numerator", num),
        (10, "ordinate denominator", den),
        (11, "z axis", z),
    ] {
        if data_type_name(a.code) == "other" {
            warnings.push(format!(
                "record {rec} ({what}): unknown UFF data type code {} ignored (unit label `{}`)",
                a.code,
                none_if_empty(&a.unit).unwrap_or("none")
            ));
        }
    }
    let lab = UnitLabels::new(num, den);
    let codes_q = codes_quantity(raw.function_type, num.code, den.code);
    let is_frf = raw.function_type == 4
        || (raw.function_type == 0 && (codes_q.is_some() || lab.frf.is_some()));
    let mut labels = dataset_labels(&raw);
    let (quantity, scale, unit_text) = if is_frf {
        labels.insert("kind".into(), "frf".into());
        frf_quantity(&raw, &lab, options, &mut warnings, &perr)?
    } else {
        other_quantity(&raw, &lab, &mut labels, &mut warnings)
    };
    check_points(&raw, is_frf, path)?;
    let per = raw.per_point();
    let binary = raw.binary.is_some();
    // the data line of the first zero point's real part (ASCII; a 58b record has
    // no data lines), for the zero-value warning
    let zero_line = raw
        .y
        .iter()
        .position(|v| {
            let v = v * scale;
            v.re == 0.0 && v.im == 0.0
        })
        .filter(|_| !binary)
        .map(|k| raw.value_line(k * per + usize::from(!raw.even)));
    let values: Vec<Complex64> = raw.y.into_iter().map(|v| v * scale).collect();
    if let Some(i) = values
        .iter()
        .position(|v| !(v.re.is_finite() && v.im.is_finite()))
    {
        return Err(perr(format!(
            "{dname}: point {}: value overflows after unit conversion",
            i + 1
        )));
    }
    let mut frf = Frf::with_parts(
        raw.x,
        values,
        quantity,
        None,
        FrfMetadata {
            source_path: Some(path.display().to_string()),
            format: if binary { "uff58b" } else { "uff58" }.into(),
            dataset_index: Some(raw.index),
            response_node: raw.resp.1,
            response_direction: raw.resp.2,
            reference_node: raw.refr.1,
            reference_direction: raw.refr.2,
            original_unit: Some(unit_text),
            labels,
            warnings,
        },
    )
    .map_err(|e| perr(format!("{dname}: {e}")))?;
    if is_frf {
        if let Some(w) = crate::io::zero_value_warning(&frf, |_| zero_line) {
            frf.metadata_mut().warnings.push(w);
        }
    }
    Ok(frf)
}

/// Attach each coherence dataset (function type 6) to the FRF with the same
/// DOFs and abscissa, as its coherence.
pub(super) fn attach_coherence(all: &mut [Frf]) {
    let dof = |f: &Frf| {
        (
            f.metadata().response_node,
            f.metadata().response_direction,
            f.metadata().reference_node,
            f.metadata().reference_direction,
        )
    };
    let cohs: Vec<usize> = (0..all.len())
        .filter(|&i| {
            all[i]
                .metadata()
                .labels
                .get("function_type")
                .map(String::as_str)
                == Some("6")
        })
        .collect();
    for ci in cohs {
        let target = (0..all.len()).find(|&j| {
            crate::io::is_frf(&all[j])
                && all[j].coherence().is_none()
                && dof(&all[j]) == dof(&all[ci])
                && all[j].frequency_hz() == all[ci].frequency_hz()
        });
        if let Some(j) = target {
            let c: Vec<f64> = all[ci].values().iter().map(|v| v.re).collect();
            // same grid, finite values: the coherence is valid for dataset j
            if let Ok(with) = all[j].clone().with_coherence(c) {
                all[j] = with;
                all[j]
                    .metadata_mut()
                    .labels
                    .insert("coherence_from_dataset".into(), ci.to_string());
            }
        }
    }
}
