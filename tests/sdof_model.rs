//! SDOF model (docs/sdof.md §1): closed forms and the identification round trip.

use std::f64::consts::PI;

use num_complex::Complex64;
use tyrefit::frf::{Frf, Quantity};
use tyrefit::identify::{self, FitOptions};
use tyrefit::model::sdof::SdofModel;
use tyrefit::model::{build_model, MobilityModel, ModelKind, ModelOptions, Parameters};
use tyrefit::tyre::TyreDescription;

/// The synthetic case of `data/sdof_mobility_ascii.uff`: m = 10 kg, k = 1e6 N/m, c = 50 N s/m.
fn params(m: f64, k: f64, c: f64) -> Parameters {
    [("mass_kg", m), ("stiffness_n_m", k), ("damping_n_s_m", c)]
        .iter()
        .map(|(a, b)| (a.to_string(), *b))
        .collect()
}

fn model() -> SdofModel {
    SdofModel::from_parameters(&params(10.0, 1e6, 50.0), &ModelOptions::default()).unwrap()
}

fn synthetic() -> Frf {
    let f: Vec<f64> = (20..=2000).map(|i| i as f64).collect();
    let y = model().mobility(&f);
    Frf::new(f, y, Quantity::Mobility).unwrap()
}

#[test]
fn closed_forms() {
    let m = model();
    let f0 = (1e6f64 / 10.0).sqrt() / (2.0 * PI);
    assert!((m.natural_frequency_hz() - f0).abs() < 1e-12 * f0);
    // At ω0 the mobility is real and equal to 1/C.
    let y0 = m.mobility(&[f0])[0];
    assert!((y0 - Complex64::new(1.0 / 50.0, 0.0)).norm() < 1e-12 / 50.0);
    // Half-power points: ωM − K/ω = ±C exactly, so Δω = C/M.
    let w0 = 2.0 * PI * f0;
    let half = 50.0 / (2.0 * 10.0);
    let wp = half + (half * half + w0 * w0).sqrt();
    let wm = -half + (half * half + w0 * w0).sqrt();
    for w in [wp, wm] {
        let y = m.mobility(&[w / (2.0 * PI)])[0];
        assert!((y.norm_sqr() * 50.0 * 50.0 - 0.5).abs() < 1e-10);
    }
    assert!(((wp - wm) - 5.0).abs() < 1e-9);
    // Mass line and spring line.
    let y_hi = m.mobility(&[1e5])[0];
    assert!((y_hi.norm() * 2.0 * PI * 1e5 * 10.0 - 1.0).abs() < 1e-4);
    let y_lo = m.mobility(&[0.01])[0];
    assert!((y_lo.norm() * 1e6 / (2.0 * PI * 0.01) - 1.0).abs() < 1e-6);
    // Y = iωH.
    let h = m.receptance(123.0);
    let y = m.mobility(&[123.0])[0];
    assert!((y - Complex64::new(0.0, 2.0 * PI * 123.0) * h).norm() < 1e-15);
}

#[test]
fn one_mode_with_its_loss_factor_and_a_band_around_it() {
    let m = model();
    let modes = m.modes(10);
    assert_eq!(modes.len(), 1);
    let eta = 50.0 / (1e6f64 * 10.0).sqrt();
    assert!((modes[0].loss_factor.unwrap() - eta).abs() < 1e-15);
    let (lo, hi) = m.validity_band_hz();
    let f0 = m.natural_frequency_hz();
    assert!(lo < f0 && f0 < hi && lo > 0.0 && hi.is_finite());
}

#[test]
fn bad_parameters_are_named() {
    let o = ModelOptions::default();
    let mut p = params(10.0, 1e6, 50.0);
    p.remove("mass_kg");
    let e = SdofModel::from_parameters(&p, &o).unwrap_err().to_string();
    assert!(e.contains("mass_kg"), "{e}");
    let e = SdofModel::from_parameters(&params(10.0, -1.0, 50.0), &o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stiffness_n_m"), "{e}");
    let mut p = params(10.0, 1e6, 50.0);
    p.insert("kr_n_m2".into(), 1.0);
    let e = SdofModel::from_parameters(&p, &o).unwrap_err().to_string();
    assert!(e.contains("kr_n_m2"), "{e}");
    let mut m = model();
    assert!(m.set_parameter("damping_n_s_m", -1.0).is_err());
    assert!(m.set_parameter("damping_n_s_m", f64::NAN).is_err());
    assert_eq!(m.damping_n_s_m, 50.0);
}

#[test]
fn built_through_the_engine_and_from_a_tyre_file() {
    let p = params(10.0, 1e6, 50.0);
    let b = build_model(ModelKind::Sdof, &p, &ModelOptions::default()).unwrap();
    assert_eq!(b.parameters(), p);
    let tyre = TyreDescription::from_sections(&[("sdof", &p)]);
    let t = SdofModel::from_tyre(&tyre, &ModelOptions::default()).unwrap();
    assert_eq!(t, model());
}

#[test]
fn identification_round_trip_mass_from_the_mass_line() {
    let frf = synthetic();
    let tyre = TyreDescription::default();
    // Resonance estimate alone (closed forms).
    let opts = FitOptions {
        refine: false,
        ..FitOptions::default()
    };
    let est = identify::fit(ModelKind::Sdof, Some(&frf), &tyre, &opts).unwrap();
    let p = &est.parameters;
    assert!((p["mass_kg"] / 10.0 - 1.0).abs() < 1e-3, "{p:?}");
    assert!((p["stiffness_n_m"] / 1e6 - 1.0).abs() < 1e-3, "{p:?}");
    assert!((p["damping_n_s_m"] / 50.0 - 1.0).abs() < 0.05, "{p:?}");
    assert!(est
        .notes
        .iter()
        .any(|n| n.contains("valid only near the first resonance")));
    // With whole-curve refinement: the exact parameters.
    let fit = identify::fit(ModelKind::Sdof, Some(&frf), &tyre, &FitOptions::default()).unwrap();
    let p = &fit.parameters;
    for (k, v) in [
        ("mass_kg", 10.0),
        ("stiffness_n_m", 1e6),
        ("damping_n_s_m", 50.0),
    ] {
        assert!((p[k] / v - 1.0).abs() < 1e-6, "{k}: {} vs {v}", p[k]);
    }
    assert_eq!(fit.free.len(), 3);
    assert_eq!(fit.estimate.as_ref().unwrap().name, "resonance_estimate");
    let r = fit.residuals.as_ref().unwrap();
    assert!(r.rms_db < 1e-4 && r.frac > 1.0 - 1e-9, "{r:?}");
    assert_eq!(fit.resonances.len(), 1);
    assert!((fit.resonances[0].measured_hz - 50.329).abs() < 0.01);
    assert!(fit.condition_number.unwrap().is_finite());
}

#[test]
fn identification_with_a_given_mass_and_from_natural_frequencies() {
    let frf = synthetic();
    let given = params(10.0, 1.0, 0.0);
    let mut mass_only = Parameters::new();
    mass_only.insert("mass_kg".into(), given["mass_kg"]);
    let tyre = TyreDescription::from_sections(&[("sdof", &mass_only)]);
    let fit = identify::fit(ModelKind::Sdof, Some(&frf), &tyre, &FitOptions::default()).unwrap();
    assert_eq!(fit.parameters["mass_kg"], 10.0);
    assert!(!fit.free.contains(&"mass_kg".to_string()));
    assert!((fit.parameters["stiffness_n_m"] / 1e6 - 1.0).abs() < 1e-6);
    assert!((fit.parameters["damping_n_s_m"] / 50.0 - 1.0).abs() < 1e-6);
    // Natural frequency only.
    let opts = FitOptions {
        resonances_hz: Some(vec![(50.0, None)]),
        ..FitOptions::default()
    };
    let fit = identify::fit(ModelKind::Sdof, None, &tyre, &opts).unwrap();
    let k = 10.0 * (2.0 * PI * 50.0f64).powi(2);
    assert!((fit.parameters["stiffness_n_m"] / k - 1.0).abs() < 1e-12);
    // Without a mass that is an error naming the key.
    let e = identify::fit(ModelKind::Sdof, None, &TyreDescription::default(), &opts)
        .unwrap_err()
        .to_string();
    assert!(e.contains("mass_kg"), "{e}");
}

#[test]
fn identifies_the_shipped_sdof_measurements() {
    // measurements/sdof_mobility_{ascii,58b}.uff: written by pyuff from m = 10 kg,
    // k = 1e6 N/m, c = 50 N s/m (20–2000 Hz, 1 Hz).
    for name in ["sdof_mobility_ascii.uff", "sdof_mobility_58b.uff"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("measurements")
            .join(name);
        let frf = tyrefit::io::load(&path, None, &tyrefit::io::LoadOptions::default()).unwrap();
        let fit = identify::fit(
            ModelKind::Sdof,
            Some(&frf),
            &TyreDescription::default(),
            &FitOptions::default(),
        )
        .unwrap();
        for (k, v) in [
            ("mass_kg", 10.0),
            ("stiffness_n_m", 1e6),
            ("damping_n_s_m", 50.0),
        ] {
            assert!(
                (fit.parameters[k] / v - 1.0).abs() < 1e-5,
                "{name} {k}: {}",
                fit.parameters[k]
            );
        }
    }
}
