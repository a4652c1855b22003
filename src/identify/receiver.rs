//! Where the fitted response was taken: the driving point, or a receiver away from
//! it (a transfer mobility, the paper's position 2; `docs/ring.md` §2).
//!
//! The ring and the beam take the receiver angle as their `receiver_theta_rad`
//! parameter, the plate as its receiver point `x_m`, `y_m`; each model's
//! `from_tyre` reads them from its own section or from `[rig] receiver_theta_rad`,
//! `receiver_z_m`. A fit is always of one response, so before the model is set up
//! [`resolve`] settles which, first found of:
//!
//! 1. the caller's `FitOptions::receiver_theta_rad` (0: the driving point);
//! 2. what the data file says it is: `tyrefit fe` writes `# response: driving point …`
//!    or `# response: receiver (θ = … rad, z = … m)`. A driving-point file is fitted
//!    as the driving point whatever the tyre file's receiver; for a receiver file the
//!    receiver is the tyre file's — the model section's or `[rig]`'s, else `[fe]`'s
//!    (where the FE put it), else the file's own statement — and a disagreement
//!    with the file is said in the notes;
//! 3. the tyre file as it is (a measured file says nothing: `[rig]`, else the
//!    driving point).

use crate::error::Result;
use crate::frf::Frf;
use crate::params::keys::{RECEIVER_THETA_RAD, RECEIVER_Z_M, X_M, Y_M};
use crate::tyre::TyreDescription;

/// What a data file says about its response point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DataResponse {
    /// The driving point (`# response: driving point …`).
    DrivingPoint,
    /// A receiver at θ (rad from the drive) and z (m across the tread).
    Receiver {
        /// Angle from the driving point, rad.
        theta_rad: f64,
        /// Axial position from the tread centre, m.
        z_m: f64,
    },
    /// Nothing (a measurement, or a file from elsewhere).
    Unknown,
}

/// The `response` provenance of a file written by `tyrefit fe`: the `response`
/// label (UFF) or the `response: …` line of a CSV's `#` preamble (kept in the
/// `comment` label).
pub fn data_response(frf: &Frf) -> DataResponse {
    let labels = &frf.metadata().labels;
    let from_comment = labels.get("comment").and_then(|c| {
        c.lines()
            .find_map(|l| l.trim().strip_prefix("response:").map(str::to_string))
    });
    let Some(text) = labels.get("response").cloned().or(from_comment) else {
        return DataResponse::Unknown;
    };
    let text = text.trim();
    if text.starts_with("driving point") {
        return DataResponse::DrivingPoint;
    }
    // receiver (θ = 0.52 rad, z = 0 m)
    let number_after = |tag: &str| -> Option<f64> {
        let at = text.find(tag)? + tag.len();
        let rest = text[at..].trim_start();
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
            .unwrap_or(rest.len());
        rest[..end].parse().ok()
    };
    match (
        text.starts_with("receiver"),
        number_after("θ ="),
        number_after("z ="),
    ) {
        (true, Some(theta_rad), z) => DataResponse::Receiver {
            theta_rad,
            z_m: z.unwrap_or(0.0),
        },
        _ => DataResponse::Unknown,
    }
}

/// The model sections that may give a receiver, with their keys.
const MODEL_RECEIVER_KEYS: [(&str, &str); 4] = [
    ("ring", RECEIVER_THETA_RAD),
    ("timoshenko", RECEIVER_THETA_RAD),
    ("plate", X_M),
    ("plate", Y_M),
];

fn remove(tyre: &mut TyreDescription, section: &str, key: &str) -> bool {
    tyre.remove_key(section, key)
}

/// A number of the `[fe]` section (which also holds arrays and tables, so it is read
/// key by key; `FeConfig::from_tyre` checks the section).
fn fe_number(tyre: &TyreDescription, key: &str) -> Option<f64> {
    tyre.raw_section("fe")?.get(key)?.as_f64()
}

/// The receiver angle the tyre file gives: a model section's, else `[rig]`'s.
fn tyre_receiver(tyre: &TyreDescription) -> Result<Option<f64>> {
    for section in ["ring", "timoshenko", "rig"] {
        if let Some(v) = tyre.number(section, RECEIVER_THETA_RAD)? {
            return Ok(Some(v));
        }
    }
    Ok(None)
}

/// Put the receiver at θ (and z, when given) for every model: `[rig]`, with the
/// model sections' own receiver keys removed so that they do not override it.
fn place(tyre: &mut TyreDescription, theta_rad: f64, z_m: Option<f64>) {
    for (section, key) in MODEL_RECEIVER_KEYS {
        remove(tyre, section, key);
    }
    if theta_rad == 0.0 && z_m.is_none_or(|z| z == 0.0) {
        remove(tyre, "rig", RECEIVER_THETA_RAD);
        remove(tyre, "rig", RECEIVER_Z_M);
        return;
    }
    tyre.set_number("rig", RECEIVER_THETA_RAD, theta_rad);
    match z_m {
        Some(z) => tyre.set_number("rig", RECEIVER_Z_M, z),
        None => {
            remove(tyre, "rig", RECEIVER_Z_M);
        }
    }
}

/// The tyre description a fit of `frf` uses, with the receiver settled as the
/// module documentation says, and the notes that say how (empty when the tyre file
/// is used as it is and nothing disagrees).
pub fn resolve(
    frf: Option<&Frf>,
    tyre: &TyreDescription,
    override_theta_rad: Option<f64>,
) -> Result<(TyreDescription, Vec<String>)> {
    let mut out = tyre.clone();
    let mut notes = Vec::new();
    let data = frf.map(data_response).unwrap_or(DataResponse::Unknown);
    let given = tyre_receiver(tyre)?;
    if let Some(theta) = override_theta_rad {
        place(&mut out, theta, tyre.number("rig", RECEIVER_Z_M)?);
        notes.push(if theta == 0.0 {
            "receiver: the driving point (as asked)".to_string()
        } else {
            format!("receiver: θ = {theta} rad from the drive (as asked)")
        });
        match data {
            DataResponse::DrivingPoint if theta != 0.0 => notes.push(format!(
                "the data file says it is the driving-point response, but the fit puts the receiver at θ = {theta} rad"
            )),
            DataResponse::Receiver { theta_rad, .. } if (theta_rad - theta).abs() > 1e-6 => {
                notes.push(format!(
                    "the data file says its receiver is at θ = {theta_rad} rad, but the fit puts it at θ = {theta} rad"
                ))
            }
            _ => {}
        }
        return Ok((out, notes));
    }
    match data {
        DataResponse::Unknown => {}
        DataResponse::DrivingPoint => {
            let plate_receiver = tyre.number("plate", X_M)?.is_some()
                || tyre.number("plate", Y_M)?.is_some()
                || tyre.number("rig", RECEIVER_Z_M)?.is_some();
            if given.is_some_and(|t| t != 0.0) || plate_receiver {
                place(&mut out, 0.0, None);
                notes.push(format!(
                    "receiver: the data file is the driving-point response (tyrefit fe), fitted as such; \
                     the tyre file's receiver{} is not used",
                    given.map(|t| format!(" (θ = {t} rad)")).unwrap_or_default()
                ));
            }
        }
        DataResponse::Receiver { theta_rad, z_m } => {
            let (theta, from) = match given {
                Some(t) => (t, "the tyre file"),
                None => match fe_number(tyre, RECEIVER_THETA_RAD) {
                    Some(t) => (t, "[fe] receiver_theta_rad, where the FE put it"),
                    None => (theta_rad, "the data file"),
                },
            };
            let z = match tyre.number("rig", RECEIVER_Z_M)? {
                Some(z) => z,
                None => fe_number(tyre, RECEIVER_Z_M).unwrap_or(z_m),
            };
            if given.is_none() {
                place(&mut out, theta, Some(z));
            }
            notes.push(format!(
                "receiver: the data file is the FE response at a receiver; fitted as the transfer \
                 mobility to θ = {theta} rad, z = {z} m (from {from})"
            ));
            if (theta - theta_rad).abs() > 1e-6 || (z - z_m).abs() > 1e-9 {
                notes.push(format!(
                    "the data file says its receiver is at θ = {theta_rad} rad, z = {z_m} m, not where the fit puts it"
                ));
            }
        }
    }
    Ok((out, notes))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frf::Quantity;
    use num_complex::Complex64;

    fn labelled(text: Option<&str>) -> Frf {
        let mut f = Frf::new(
            vec![10.0, 20.0],
            vec![Complex64::new(1.0, 0.0); 2],
            Quantity::Mobility,
        )
        .unwrap();
        if let Some(t) = text {
            f.metadata_mut()
                .labels
                .insert("response".into(), t.to_string());
        }
        f
    }

    #[test]
    fn the_fe_provenance_is_read() {
        assert_eq!(
            data_response(&labelled(Some("receiver (θ = 0.52 rad, z = -0.01 m)"))),
            DataResponse::Receiver {
                theta_rad: 0.52,
                z_m: -0.01
            }
        );
        assert_eq!(
            data_response(&labelled(Some("driving point (tread centre, θ = 0)"))),
            DataResponse::DrivingPoint
        );
        assert_eq!(data_response(&labelled(None)), DataResponse::Unknown);
        // a CSV's preamble lines
        let mut csv = labelled(None);
        csv.metadata_mut().labels.insert(
            "comment".into(),
            "response: receiver (θ = 1.1 rad, z = 0 m)\nsource: computed by tyrefit".into(),
        );
        assert_eq!(
            data_response(&csv),
            DataResponse::Receiver {
                theta_rad: 1.1,
                z_m: 0.0
            }
        );
        assert_eq!(
            data_response(&labelled(Some("receiver somewhere"))),
            DataResponse::Unknown
        );
    }

    #[test]
    fn receiver_resolution() {
        let mut rig = crate::params::Parameters::new();
        rig.insert(RECEIVER_THETA_RAD.into(), 0.7);
        let mut fe = crate::params::Parameters::new();
        fe.insert(RECEIVER_THETA_RAD.into(), 0.52);
        let with_rig = TyreDescription::from_sections(&[("rig", &rig)]);
        let with_fe = TyreDescription::from_sections(&[("fe", &fe)]);
        let theta = |t: &TyreDescription| t.number("rig", RECEIVER_THETA_RAD).unwrap();
        // a measurement: the tyre file as it is
        let (t, n) = resolve(Some(&labelled(None)), &with_rig, None).unwrap();
        assert_eq!((theta(&t), n.len()), (Some(0.7), 0));
        // the FE's driving point: the tyre's receiver dropped, said
        let dp = labelled(Some("driving point (tread centre, θ = 0)"));
        let (t, n) = resolve(Some(&dp), &with_rig, None).unwrap();
        assert_eq!(theta(&t), None);
        assert!(n[0].contains("not used"), "{n:?}");
        // the FE's receiver: [fe]'s angle when the tyre gives none; agreement is quiet
        let rec = labelled(Some("receiver (θ = 0.52 rad, z = 0 m)"));
        let (t, n) = resolve(Some(&rec), &with_fe, None).unwrap();
        assert_eq!(theta(&t), Some(0.52));
        assert_eq!(n.len(), 1, "{n:?}");
        // … the tyre's [rig] wins over the file, and the disagreement is said
        let (t, n) = resolve(Some(&rec), &with_rig, None).unwrap();
        assert_eq!(theta(&t), Some(0.7));
        assert!(n[1].contains("θ = 0.52 rad"), "{n:?}");
        // the caller's override wins over everything
        let (t, n) = resolve(Some(&rec), &with_rig, Some(0.0)).unwrap();
        assert_eq!(theta(&t), None);
        assert!(n.iter().any(|x| x.contains("driving point")), "{n:?}");
    }
}
