//! Model parameters by JSON key: the [`Parameters`] map every model, fit and
//! document uses, the [`ModelKind`] that names a model, the key of every
//! parameter as a named constant ([`keys`]), each model's key list, and the
//! checked look-ups that turn a missing or unknown key into an
//! [`Error`](crate::Error) instead of a panic.
//!
//! This module depends on nothing else in the crate but the error type:
//! the tyre description ([`crate::tyre`]), the models ([`crate::model`])
//! and the identification ([`crate::identify`]) all build on it
//! (`docs/conventions.md` §0 for the units the keys name).

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Parameters by JSON key (`kr_n_m2`, `radius_m`, ...), SI values.
pub type Parameters = BTreeMap<String, f64>;

/// Which model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    /// Ring on an elastic foundation (`docs/ring.md` §2).
    Ring,
    /// Orthotropic plate on a Winkler foundation (`docs/plate.md` §4).
    Plate,
    /// Timoshenko circular beam (`docs/timoshenko.md` §3).
    Timoshenko,
    /// Single degree of freedom (`docs/sdof.md` §1).
    Sdof,
}

impl ModelKind {
    /// All models, in the order reports list them.
    pub const ALL: [ModelKind; 4] = [
        ModelKind::Ring,
        ModelKind::Plate,
        ModelKind::Timoshenko,
        ModelKind::Sdof,
    ];

    /// Lower-case name used in JSON, tyre sections and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Ring => "ring",
            ModelKind::Plate => "plate",
            ModelKind::Timoshenko => "timoshenko",
            ModelKind::Sdof => "sdof",
        }
    }

    /// The noun used in sentences (`the beam fit`): the name, `beam` for the
    /// Timoshenko beam.
    pub fn noun(self) -> &'static str {
        match self {
            ModelKind::Timoshenko => "beam",
            k => k.name(),
        }
    }

    /// Every parameter key of the model, in the order documents list them.
    pub fn keys(self) -> &'static [&'static str] {
        match self {
            ModelKind::Ring => &RING_KEYS,
            ModelKind::Plate => &PLATE_KEYS,
            ModelKind::Timoshenko => &TIMOSHENKO_KEYS,
            ModelKind::Sdof => &SDOF_KEYS,
        }
    }

    /// The key `key` of this model as its `'static` constant, or
    /// [`Error::UnknownParameter`] naming the model and its keys.
    pub fn key(self, key: &str) -> Result<&'static str> {
        self.keys()
            .iter()
            .find(|k| **k == key)
            .copied()
            .ok_or_else(|| Error::UnknownParameter {
                model: self,
                key: key.to_string(),
            })
    }
}

impl fmt::Display for ModelKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for ModelKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "ring" => Ok(ModelKind::Ring),
            "plate" => Ok(ModelKind::Plate),
            "timoshenko" | "beam" => Ok(ModelKind::Timoshenko),
            "sdof" => Ok(ModelKind::Sdof),
            other => Err(Error::InvalidOption {
                option: "model",
                value: None,
                why: format!("unknown model `{other}` (expected ring, plate, timoshenko or sdof)"),
            }),
        }
    }
}

/// The JSON key of every model parameter and of the shared tyre-description
/// sections, as named constants: a misspelt key is a compile error. The
/// suffix names the SI unit (`_n_m2` = N/m², `_kg_m` = kg/m, …;
/// [`parameter_unit`] gives it as text).
pub mod keys {
    // ring (docs/ring.md §2) and Timoshenko beam (docs/timoshenko.md §3)
    /// Ring radius R, m.
    pub const RADIUS_M: &str = "radius_m";
    /// Ring (belt) width b, m.
    pub const WIDTH_M: &str = "width_m";
    /// Mass per unit length ρA, kg/m.
    pub const MASS_PER_LENGTH_KG_M: &str = "mass_per_length_kg_m";
    /// Membrane stiffness EA, N.
    pub const EA_N: &str = "ea_n";
    /// Bending stiffness EI, N m².
    pub const EI_N_M2: &str = "ei_n_m2";
    /// Inflation pressure p, Pa (gauge).
    pub const PRESSURE_PA: &str = "pressure_pa";
    /// Rotation speed Ω, rad/s.
    pub const ROTATION_RAD_S: &str = "rotation_rad_s";
    /// Radial foundation stiffness kr, N/m².
    pub const KR_N_M2: &str = "kr_n_m2";
    /// Tangential foundation stiffness kθ, N/m².
    pub const KTHETA_N_M2: &str = "ktheta_n_m2";
    /// Radial foundation loss factor η_r.
    pub const ETA_R: &str = "eta_r";
    /// Tangential foundation loss factor η_θ.
    pub const ETA_THETA: &str = "eta_theta";
    /// Belt loss factor η_belt.
    pub const ETA_BELT: &str = "eta_belt";
    /// Rayleigh mass-proportional damping α, 1/s.
    pub const ALPHA_PER_S: &str = "alpha_per_s";
    /// Rayleigh stiffness-proportional damping β, s.
    pub const BETA_S: &str = "beta_s";
    /// Timoshenko shear stiffness κGA, N.
    pub const SHEAR_STIFFNESS_N: &str = "shear_stiffness_n";
    /// Timoshenko rotary inertia ρI, kg m.
    pub const ROTARY_INERTIA_KG_M: &str = "rotary_inertia_kg_m";

    // plate (docs/plate.md §4)
    /// Plate length lx (the circumference), m.
    pub const LX_M: &str = "lx_m";
    /// Plate width ly, m.
    pub const LY_M: &str = "ly_m";
    /// Mass per unit area m″, kg/m².
    pub const MASS_PER_AREA_KG_M2: &str = "mass_per_area_kg_m2";
    /// Bending stiffness Bx, N m.
    pub const BX_N_M: &str = "bx_n_m";
    /// Bending stiffness By, N m.
    pub const BY_N_M: &str = "by_n_m";
    /// Twisting stiffness Bxy, N m.
    pub const BXY_N_M: &str = "bxy_n_m";
    /// Tension T0x, N/m.
    pub const T0X_N_M: &str = "t0x_n_m";
    /// Tension T0y, N/m.
    pub const T0Y_N_M: &str = "t0y_n_m";
    /// Winkler foundation stiffness s, N/m³.
    pub const S_N_M3: &str = "s_n_m3";
    /// Bending loss factor η_b.
    pub const ETA_B: &str = "eta_b";
    /// Tension loss factor η_t.
    pub const ETA_T: &str = "eta_t";
    /// Foundation loss factor η_s.
    pub const ETA_S: &str = "eta_s";
    /// Excitation point x0, m.
    pub const X0_M: &str = "x0_m";
    /// Excitation point y0, m.
    pub const Y0_M: &str = "y0_m";
    /// Response point x, m.
    pub const X_M: &str = "x_m";
    /// Response point y, m.
    pub const Y_M: &str = "y_m";

    // SDOF (docs/sdof.md §1)
    /// Mass M, kg.
    pub const MASS_KG: &str = "mass_kg";
    /// Stiffness K, N/m.
    pub const STIFFNESS_N_M: &str = "stiffness_n_m";
    /// Viscous damping C, N s/m.
    pub const DAMPING_N_S_M: &str = "damping_n_s_m";

    // shared tyre-description sections
    /// `[rig]` rim mass, kg.
    pub const RIM_MASS_KG: &str = "rim_mass_kg";
    /// `[rig]` tyre mass, kg.
    pub const TYRE_MASS_KG: &str = "tyre_mass_kg";
    /// `[geometry]` rim radius, m.
    pub const RIM_RADIUS_M: &str = "rim_radius_m";
    /// `[geometry]` section (tread) width, m.
    pub const SECTION_WIDTH_M: &str = "section_width_m";
    /// `[geometry]` sidewall height, m.
    pub const SIDEWALL_HEIGHT_M: &str = "sidewall_height_m";
    /// `[geometry]` tread (belt) thickness, m.
    pub const TREAD_THICKNESS_M: &str = "tread_thickness_m";
    /// `[material]` Young's modulus, Pa.
    pub const YOUNG_PA: &str = "young_pa";
    /// `[material]` Poisson's ratio.
    pub const POISSON: &str = "poisson";
    /// `[material]` density, kg/m³.
    pub const DENSITY_KG_M3: &str = "density_kg_m3";
}

use keys::*;

/// Every ring parameter (`docs/ring.md` §2), in document order.
pub const RING_KEYS: [&str; 14] = [
    RADIUS_M,
    WIDTH_M,
    MASS_PER_LENGTH_KG_M,
    EA_N,
    EI_N_M2,
    PRESSURE_PA,
    ROTATION_RAD_S,
    KR_N_M2,
    KTHETA_N_M2,
    ETA_R,
    ETA_THETA,
    ETA_BELT,
    ALPHA_PER_S,
    BETA_S,
];

/// Every Timoshenko-beam parameter: the ring's and κGA, ρI (`docs/timoshenko.md` §3).
pub const TIMOSHENKO_KEYS: [&str; 16] = {
    let mut k = [""; 16];
    let mut i = 0;
    while i < RING_KEYS.len() {
        k[i] = RING_KEYS[i];
        i += 1;
    }
    k[14] = SHEAR_STIFFNESS_N;
    k[15] = ROTARY_INERTIA_KG_M;
    k
};

/// Every plate parameter (`docs/plate.md` §4), in document order.
pub const PLATE_KEYS: [&str; 16] = [
    LX_M,
    LY_M,
    MASS_PER_AREA_KG_M2,
    BX_N_M,
    BY_N_M,
    BXY_N_M,
    T0X_N_M,
    T0Y_N_M,
    S_N_M3,
    ETA_B,
    ETA_T,
    ETA_S,
    X0_M,
    Y0_M,
    X_M,
    Y_M,
];

/// Every SDOF parameter (`docs/sdof.md` §1).
pub const SDOF_KEYS: [&str; 3] = [MASS_KG, STIFFNESS_N_M, DAMPING_N_S_M];

/// The ring's (and beam's) three loss factors.
pub const LOSS_KEYS: [&str; 3] = [ETA_R, ETA_THETA, ETA_BELT];

/// Look up a required parameter: [`Error::MissingParameter`] naming the
/// model and the key when it is absent.
pub fn require(parameters: &Parameters, model: ModelKind, key: &str) -> Result<f64> {
    parameters
        .get(key)
        .copied()
        .ok_or_else(|| Error::MissingParameter {
            model,
            key: key.to_string(),
        })
}

/// Reject keys a model does not know: [`Error::UnknownParameter`] naming the
/// first unknown one (its message lists the known).
pub fn check_known_keys(parameters: &Parameters, model: ModelKind) -> Result<()> {
    match parameters
        .keys()
        .find(|k| !model.keys().contains(&k.as_str()))
    {
        Some(k) => Err(Error::UnknownParameter {
            model,
            key: k.clone(),
        }),
        None => Ok(()),
    }
}

/// Check the names of a list of parameters to identify (`free`) against the
/// model's keys: [`Error::InvalidOption`] (option `free`) naming the first
/// unknown one, or the list being empty.
pub fn check_free(free: &[String], model: ModelKind) -> Result<()> {
    if free.is_empty() {
        return Err(Error::InvalidOption {
            option: "free",
            value: None,
            why: "no parameters given".into(),
        });
    }
    for k in free {
        if !model.keys().contains(&k.as_str()) {
            return Err(Error::InvalidOption {
                option: "free",
                value: None,
                why: format!(
                    "`{k}` is not a {model} parameter (known: {})",
                    model.keys().join(", ")
                ),
            });
        }
    }
    Ok(())
}

/// Check a parameter value is finite (and, when `positive`, > 0; else ≥ 0
/// when `non_negative`): [`Error::InvalidParameter`] otherwise.
pub fn check_value(key: &str, value: f64, positive: bool, non_negative: bool) -> Result<()> {
    let why = if !value.is_finite() {
        format!("value {value} is not finite")
    } else if positive && value <= 0.0 {
        format!("must be > 0 (got {value})")
    } else if non_negative && value < 0.0 {
        format!("must be ≥ 0 (got {value})")
    } else {
        return Ok(());
    };
    Err(Error::InvalidParameter {
        key: key.to_string(),
        why,
    })
}

/// SI unit of a model parameter key, as shown in tables (`""` for loss factors
/// and unknown keys). Keys name their unit (`_n_m2` = N/m², ...) but a few read
/// ambiguously (`bx_n_m` is a bending stiffness in N m, `eta_s` a loss factor),
/// so the table is explicit.
pub fn parameter_unit(key: &str) -> &'static str {
    match key {
        KR_N_M2 | KTHETA_N_M2 => "N/m²",
        EI_N_M2 => "N m²",
        BX_N_M | BY_N_M | BXY_N_M => "N m",
        T0X_N_M | T0Y_N_M | STIFFNESS_N_M => "N/m",
        S_N_M3 => "N/m³",
        EA_N | SHEAR_STIFFNESS_N => "N",
        DAMPING_N_S_M => "N s/m",
        MASS_KG => "kg",
        MASS_PER_LENGTH_KG_M => "kg/m",
        ROTARY_INERTIA_KG_M => "kg m",
        MASS_PER_AREA_KG_M2 => "kg/m²",
        PRESSURE_PA => "Pa",
        ROTATION_RAD_S => "rad/s",
        ALPHA_PER_S => "1/s",
        BETA_S => "s",
        RADIUS_M | WIDTH_M | LX_M | LY_M | X0_M | Y0_M | X_M | Y_M => "m",
        _ => "",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_has_its_unit_and_lookups_do_not_panic() {
        for kind in ModelKind::ALL {
            for k in kind.keys() {
                assert_eq!(kind.key(k).unwrap(), *k);
                let loss = k.starts_with("eta_");
                assert_eq!(parameter_unit(k).is_empty(), loss, "{k}");
            }
            let e = kind.key("kr_n_m").unwrap_err().to_string();
            assert!(e.contains("kr_n_m") && e.contains(kind.name()), "{e}");
        }
        let p = Parameters::new();
        let e = require(&p, ModelKind::Ring, RADIUS_M).unwrap_err();
        assert!(
            matches!(e, Error::MissingParameter { model: ModelKind::Ring, ref key } if key == RADIUS_M)
        );
        assert!(check_free(&["kx".into()], ModelKind::Ring).is_err());
        assert!(check_free(&[KR_N_M2.into()], ModelKind::Ring).is_ok());
    }
}
