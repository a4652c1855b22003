//! Plate identification (docs/plate.md §4.1): round trip simulate → fit, the
//! procedure estimate's known biases, skipped steps, the foundation step.

use num_complex::Complex64;
use tyrefit::frf::{Frf, Quantity};
use tyrefit::identify::plate::{bx_by_from_bxy, foundation_step, nnls_tensions};
use tyrefit::identify::FitOptions;
use tyrefit::model::mass_spring::MassSpringMass;
use tyrefit::model::plate::PlateModel;
use tyrefit::model::{MobilityModel, ModelKind, ModelOptions, Parameters};
use tyrefit::tyre::TyreDescription;

fn truth() -> Parameters {
    [
        ("lx_m", 2.0 * std::f64::consts::PI * 0.28),
        ("ly_m", 0.165),
        ("mass_per_area_kg_m2", 11.0),
        ("bx_n_m", 10.1),
        ("by_n_m", 5.1),
        ("t0x_n_m", 5e4),
        ("t0y_n_m", 8.5e4),
        ("s_n_m3", 3e4),
        ("eta_b", 0.3),
        ("eta_t", 0.09),
        ("eta_s", 0.01),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

fn simulate(p: &Parameters) -> Frf {
    let model = PlateModel::from_parameters(p, &ModelOptions::default()).unwrap();
    let f: Vec<f64> = (0..=1960).map(|i| 50.0 + 1.25 * i as f64).collect();
    let y = model.mobility(&f);
    Frf::new(f, y, Quantity::Mobility).unwrap()
}

fn known(keys: &[&str]) -> Parameters {
    let t = truth();
    keys.iter().map(|k| (k.to_string(), t[*k])).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

const IDENTIFIED: [&str; 6] = ["bx_n_m", "by_n_m", "eta_b", "t0x_n_m", "t0y_n_m", "eta_t"];

fn step(out: &tyrefit::identify::FitOutcome, name: &str) -> serde_json::Value {
    out.steps
        .iter()
        .find(|s| s.name() == name)
        .map(|s| s.to_value())
        .unwrap_or_else(|| panic!("no step {name}"))
}

#[test]
fn round_trip_recovers_every_determined_parameter() {
    // Bxy left at its default √(Bx By), the assumption of the procedure.
    let t = truth();
    let data = simulate(&t);
    // s and η_s are known (no rim mass: the anti-resonance step cannot run).
    let plate = known(&["lx_m", "ly_m", "mass_per_area_kg_m2", "s_n_m3", "eta_s"]);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &FitOptions::default()).unwrap();
    let mut free = out.free.clone();
    free.sort();
    let mut want: Vec<String> = IDENTIFIED.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(free, want);
    assert!(out.convergence.converged, "{:?}", out.convergence);
    assert!(out.undetermined.is_empty(), "{:?}", out.undetermined);
    for k in IDENTIFIED {
        let e = rel(out.parameters[k], t[k]);
        assert!(e < 1e-5, "{k}: {} vs {} ({e:e})", out.parameters[k], t[k]);
        assert!(out.std_error[k].is_finite());
    }
    // Given values untouched.
    assert_eq!(out.parameters["s_n_m3"], 3e4);
    assert_eq!(out.parameters["eta_s"], 0.01);
    // The Appendix A steps alone, each where it is known to land: the merged
    // first peak leaves the tension step rank 1, so T0y comes from the m = 0 peak
    // (no kx in it) within 1 % and T0x is set equal to it (the assumption the step
    // states); the mean of Re Y over the top octave lies below Y∞, so Bxy — and Bx,
    // By through the fixed split — come out 12–22 % high (observed 17.7 %, 16.6 %).
    // Before, only "T0x more than 5 % off" was asserted, which a worse bug passes.
    let est = out.estimate.as_ref().unwrap();
    assert_eq!(est.name, "procedure_estimate");
    let tensions = step(&out, "tensions");
    assert_eq!(tensions["rank"], 1, "{tensions}");
    let (t0x, t0y) = (est.parameters["t0x_n_m"], est.parameters["t0y_n_m"]);
    assert!(rel(t0y, t["t0y_n_m"]) < 0.01, "T0y {t0y}");
    assert_eq!(t0x, t0y);
    assert!(
        out.notes.iter().any(|n| n.contains("T0x = T0y assumed")),
        "{:?}",
        out.notes
    );
    for k in ["bx_n_m", "by_n_m"] {
        let ratio = est.parameters[k] / t[k];
        assert!(
            (1.12..1.22).contains(&ratio),
            "{k}: estimate / truth {ratio}"
        );
    }
    let bxy_true = (10.1f64 * 5.1).sqrt();
    let bxy_est = (est.parameters["bx_n_m"] * est.parameters["by_n_m"]).sqrt();
    assert!(bxy_est > 1.05 * bxy_true, "{bxy_est}");
    // Residuals are filled and tiny; resonances carry lateral order 1.
    let r = out.residuals.as_ref().unwrap();
    assert!(r.rms_db < 1e-4 && r.points > 1000, "{r:?}");
    assert!(!out.resonances.is_empty());
    assert!(out.resonances.iter().all(|m| m.lateral_order == Some(1)));
    // The steps say what they used.
    let b = step(&out, "bending");
    assert_eq!(b["high_band_hz"][0], 1250.0);
    assert_eq!(b["high_band_hz"][1], 2500.0);
    assert!(!step(&out, "tensions")["resonances_hz"]
        .as_array()
        .unwrap()
        .is_empty());
}

#[test]
fn round_trip_with_one_percent_noise() {
    let t = truth();
    let data = simulate(&t);
    // Deterministic 1 % complex noise.
    let mut state: u64 = 0x2545F4914F6CDD1D;
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let data = data
        .map_values(|_, v| v + Complex64::new(uniform(), uniform()) * (0.01 * 2.0 * v.norm()))
        .unwrap();
    let plate = known(&["lx_m", "ly_m", "mass_per_area_kg_m2", "s_n_m3", "eta_s"]);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &FitOptions::default()).unwrap();
    for k in IDENTIFIED {
        let e = rel(out.parameters[k], t[k]);
        assert!(e < 0.02, "{k}: {} vs {} ({e:e})", out.parameters[k], t[k]);
    }
}

#[test]
fn missing_rim_mass_skips_the_foundation_step_only() {
    let data = simulate(&truth());
    let plate = known(&["lx_m", "ly_m", "mass_per_area_kg_m2"]);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let opts = FitOptions {
        refine: false,
        ..FitOptions::default()
    };
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &opts).unwrap();
    assert_eq!(step(&out, "foundation")["done"], false);
    assert!(
        out.notes.iter().any(|n| n.contains("rim_mass_kg")),
        "{:?}",
        out.notes
    );
    for s in ["bending", "tensions", "eta_t"] {
        assert_eq!(step(&out, s)["done"], true, "{s}");
    }
    assert!(!out.free.contains(&"s_n_m3".to_string()));
    // The unidentified foundation is said, with the value it is held at.
    assert!(
        out.notes
            .iter()
            .any(|n| n.starts_with("s_n_m3 held at 0 N/m³ (no Winkler foundation)")),
        "{:?}",
        out.notes
    );
    assert_eq!(out.parameter_status("s_n_m3"), "held");
    assert_eq!(step(&out, "refinement")["done"], false);
    // Without refinement the result is the procedure estimate.
    assert_eq!(out.parameters, out.estimate.as_ref().unwrap().parameters);
}

#[test]
fn rim_mass_without_antiresonance_in_the_data_says_so() {
    let data = simulate(&truth());
    let plate = known(&["lx_m", "ly_m", "mass_per_area_kg_m2"]);
    let mut rig = Parameters::new();
    rig.insert("rim_mass_kg".into(), 8.0);
    let tyre = TyreDescription::from_sections(&[("plate", &plate), ("rig", &rig)]);
    let opts = FitOptions {
        refine: false,
        ..FitOptions::default()
    };
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &opts).unwrap();
    let f = step(&out, "foundation");
    assert_eq!(f["done"], false);
    assert!(f["search_band_hz"].is_array());
    assert!(out.notes.iter().any(|n| n.contains("no anti-resonance")));
    assert_eq!(step(&out, "tensions")["done"], true);
}

#[test]
fn foundation_step_recovers_s_and_eta_s_from_the_rim_antiresonance() {
    let (lx, ly) = (2.0 * std::f64::consts::PI * 0.28, 0.165);
    let (s, eta_s, m_rim, m_tyre) = (3e4, 0.02, 8.0, 7.0);
    let msm = MassSpringMass::from_foundation(m_rim, m_tyre, s, lx, ly, eta_s).unwrap();
    let f: Vec<f64> = (0..=5900).map(|i| 1.0 + 0.01 * i as f64).collect();
    let y = msm.mobility(&f);
    let frf = Frf::new(f, y, Quantity::Mobility).unwrap();
    let fe = foundation_step(&frf, m_rim, lx, ly, (1.0, msm.resonance_hz()), 1.0)
        .unwrap()
        .expect("anti-resonance");
    assert!(rel(fe.antiresonance_hz, msm.antiresonance_hz()) < 1e-3);
    assert!(rel(fe.s_n_m3, s) < 2e-3, "{}", fe.s_n_m3);
    let e = fe.eta_s.expect("half-power width");
    assert!(rel(e, eta_s) < 0.05, "{e}");
    // Accelerance input is converted.
    let acc = frf.to_quantity(Quantity::Accelerance).unwrap();
    let fe2 = foundation_step(&acc, m_rim, lx, ly, (1.0, msm.resonance_hz()), 1.0)
        .unwrap()
        .unwrap();
    assert!(rel(fe2.s_n_m3, fe.s_n_m3) < 1e-9);
}

#[test]
fn given_parameters_stay_fixed_unless_named_free() {
    let t = truth();
    let data = simulate(&t);
    // Bending given (slightly wrong) and held; only the tensions are named free.
    let mut plate = known(&[
        "lx_m",
        "ly_m",
        "mass_per_area_kg_m2",
        "s_n_m3",
        "eta_s",
        "eta_t",
        "eta_b",
    ]);
    plate.insert("bx_n_m".into(), 10.1);
    plate.insert("by_n_m".into(), 5.1);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let opts = FitOptions {
        free: Some(vec!["t0x_n_m".into(), "t0y_n_m".into()]),
        ..FitOptions::default()
    };
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &opts).unwrap();
    assert_eq!(out.free, vec!["t0x_n_m".to_string(), "t0y_n_m".to_string()]);
    assert_eq!(out.parameters["bx_n_m"], 10.1);
    assert_eq!(out.parameters["eta_b"], 0.3);
    for k in ["t0x_n_m", "t0y_n_m"] {
        assert!(rel(out.parameters[k], t[k]) < 1e-5, "{k}");
    }
    // Through the model-generic entry, the report's status says where each came from.
    let out = tyrefit::identify::fit(ModelKind::Plate, Some(&data), &tyre, &opts).unwrap();
    assert_eq!(out.parameter_status("t0x_n_m"), "fitted");
    assert_eq!(out.parameter_status("bx_n_m"), "given");
    assert_eq!(out.parameter_status("bxy_n_m"), "derived");
    assert!(out.given.contains(&"eta_s".to_string()), "{:?}", out.given);
    // The default free set leaves out everything the file gives.
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &FitOptions::default()).unwrap();
    let mut free = out.free.clone();
    free.sort();
    assert_eq!(free, vec!["t0x_n_m".to_string(), "t0y_n_m".to_string()]);
    // An unknown --free name is an error naming it.
    let bad = FitOptions {
        free: Some(vec!["kr_n_m2".into()]),
        ..FitOptions::default()
    };
    let e = tyrefit::identify::plate::fit(Some(&data), &tyre, &bad).unwrap_err();
    assert!(e.to_string().contains("kr_n_m2"));
}

#[test]
fn tensions_from_a_resonance_list_are_exact_for_undamped_modes() {
    let mut t = truth();
    for k in ["eta_b", "eta_t", "eta_s"] {
        t.insert(k.into(), 0.0);
    }
    let model = PlateModel::from_parameters(&t, &ModelOptions::default()).unwrap();
    let list: Vec<(f64, Option<i64>)> = (0..4)
        .map(|m| (model.eigenfrequency(m, 1).0, Some(m as i64)))
        .collect();
    let mut plate = known(&[
        "lx_m",
        "ly_m",
        "mass_per_area_kg_m2",
        "s_n_m3",
        "bx_n_m",
        "by_n_m",
    ]);
    for k in ["eta_b", "eta_t", "eta_s"] {
        plate.insert(k.into(), 0.0);
    }
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let opts = FitOptions {
        resonances_hz: Some(list),
        ..FitOptions::default()
    };
    let out = tyrefit::identify::plate::fit(None, &tyre, &opts).unwrap();
    for k in ["t0x_n_m", "t0y_n_m"] {
        assert!(
            rel(out.parameters[k], t[k]) < 1e-9,
            "{k}: {}",
            out.parameters[k]
        );
    }
    assert_eq!(out.resonances.len(), 4);
    for m in &out.resonances {
        assert!(rel(m.model_hz, m.measured_hz) < 1e-9);
    }
    assert!(out.residuals.is_none());
    // Without a mobility file and without bending in the tyre file: a clear error.
    let plate = known(&["lx_m", "ly_m", "mass_per_area_kg_m2"]);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let e = tyrefit::identify::plate::fit(None, &tyre, &opts).unwrap_err();
    assert!(e.to_string().contains("bx_n_m"), "{e}");
}

#[test]
fn procedure_helpers() {
    // Table 3: Bxy = 7.1 → Bx = 10.0, By = 5.0; 1.6 → 2.26, 1.13 (ratio 2).
    let (bx, by) = bx_by_from_bxy(7.1, 2.0);
    assert!((bx - 10.04).abs() < 0.01 && (by - 5.02).abs() < 0.01);
    let (bx, by) = bx_by_from_bxy(1.6, 2.0);
    assert!((bx - 2.26).abs() < 0.01 && (by - 1.13).abs() < 0.01);
    assert!(((bx * by).sqrt() - 1.6).abs() < 1e-12);
    // NNLS: exact solution, and the clamp when the unconstrained one is negative.
    let rows = [(1.0, 2.0, 5.0), (3.0, 1.0, 5.0), (2.0, 2.0, 6.0)];
    let (x, y, rank) = nnls_tensions(&rows, 0.0);
    assert_eq!(rank, 2);
    assert!((x - 1.0).abs() < 1e-12 && (y - 2.0).abs() < 1e-12);
    let rows = [(1.0, 1.0, 1.0), (1.0, 2.0, 3.0)]; // unconstrained x = −1, y = 2
    let (x, y, _) = nnls_tensions(&rows, 0.0);
    assert_eq!(x, 0.0);
    assert!(y > 0.0);
    // Rank 1: T0x held at the fallback.
    let rows = [(1.0, 1.0, 3.0), (2.0, 2.0, 6.0)];
    let (x, y, rank) = nnls_tensions(&rows, 1.0);
    assert_eq!(rank, 1);
    assert_eq!(x, 1.0);
    assert!((y - 2.0).abs() < 1e-12);
}

/// Foreign data: a single-degree-of-freedom mobility has no resonance in the plate's
/// band, so the plate fit must fail with an error that names the file, the band, the
/// reason and the way out (give the tensions) — not return a model, not panic. The
/// shipped ring data do have resonances: the plate fit runs and says how well it
/// matches (finite parameters, residuals over the plate's band, a level misfit of
/// more than 1 dB — the plate's modes are not the ring's).
#[test]
fn fit_on_foreign_data_reports_instead_of_panicking() {
    let load = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("measurements")
            .join(name);
        tyrefit::io::load(&path, None, &tyrefit::io::LoadOptions::default()).unwrap()
    };
    let plate = known(&["lx_m", "ly_m", "mass_per_area_kg_m2"]);
    let mut rig = Parameters::new();
    rig.insert("rim_mass_kg".into(), 8.0);
    let tyre = TyreDescription::from_sections(&[("plate", &plate), ("rig", &rig)]);
    let sdof = load("sdof_mobility_canonical.csv");
    let e = match tyrefit::identify::plate::fit(Some(&sdof), &tyre, &FitOptions::default()) {
        Ok(out) => panic!(
            "a plate fitted to an SDOF mobility without resonances: {:?}",
            out.parameters
        ),
        Err(e) => e.to_string(),
    };
    for want in [
        "sdof_mobility_canonical.csv",
        "no resonance found in 50.0–2000.0 Hz",
        "t0x_n_m",
        "t0y_n_m",
    ] {
        assert!(e.contains(want), "`{want}` not in: {e}");
    }
    let ring = load("ring_2.0bar_synthetic.csv");
    let out = tyrefit::identify::plate::fit(Some(&ring), &tyre, &FitOptions::default()).unwrap();
    assert!(out.parameters.values().all(|v| v.is_finite()), "{out:?}");
    let r = out
        .residuals
        .as_ref()
        .expect("residuals of the fitted plate");
    assert!(r.band_hz.0 >= 50.0 && r.band_hz.1 <= ring.frequency_hz()[ring.len() - 1]);
    assert!(r.rms_db.is_finite() && r.rms_db > 1.0, "{}", r.rms_db);
}

#[test]
fn full_fit_uses_the_rim_antiresonance_for_s() {
    // Composite data: the rim–tyre mass–spring–mass mobility (Eq. 22) below
    // 40 Hz, where a freely suspended tyre on its rim behaves so, and the
    // plate above 50 Hz (the plate model itself has no rim).
    let t = truth();
    let (m_rim, m_tyre) = (8.0, 7.0);
    let msm = MassSpringMass::from_foundation(
        m_rim,
        m_tyre,
        t["s_n_m3"],
        t["lx_m"],
        t["ly_m"],
        t["eta_s"],
    )
    .unwrap();
    let low: Vec<f64> = (0..=3900).map(|i| 1.0 + 0.01 * i as f64).collect();
    let plate = simulate(&t);
    let mut f = low.clone();
    let mut v = msm.mobility(&low);
    f.extend(plate.frequency_hz());
    v.extend(plate.values());
    let data = Frf::new(f, v, Quantity::Mobility).unwrap();
    let section = known(&["lx_m", "ly_m", "mass_per_area_kg_m2"]);
    let mut rig = Parameters::new();
    rig.insert("rim_mass_kg".into(), m_rim);
    let tyre = TyreDescription::from_sections(&[("plate", &section), ("rig", &rig)]);
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &FitOptions::default()).unwrap();
    let fs = step(&out, "foundation");
    assert_eq!(fs["done"], true, "{:?}", out.notes);
    assert!(
        rel(
            fs["antiresonance_hz"].as_f64().unwrap(),
            msm.antiresonance_hz()
        ) < 1e-3
    );
    let est = &out.estimate.as_ref().unwrap().parameters;
    assert!(rel(est["s_n_m3"], t["s_n_m3"]) < 5e-3, "{}", est["s_n_m3"]);
    assert!(rel(est["eta_s"], t["eta_s"]) < 0.1, "{}", est["eta_s"]);
    assert!(out.free.contains(&"s_n_m3".to_string()));
    // s, η_s come from the anti-resonance below the fit band and are held in
    // the refinement (the band hardly sees them), as the report says.
    let refinement = step(&out, "refinement");
    assert_eq!(
        refinement["held_from_steps"],
        serde_json::json!(["s_n_m3", "eta_s"])
    );
    assert_eq!(out.parameters["s_n_m3"], est["s_n_m3"]);
    assert_eq!(out.parameter_status("s_n_m3"), "from step");
    assert_eq!(out.parameter_status("t0x_n_m"), "fitted");
    // The fit band starts above the mass–spring–mass region.
    assert!(out.residuals.as_ref().unwrap().band_hz.0 >= 50.0);
    for k in IDENTIFIED {
        assert!(
            rel(out.parameters[k], t[k]) < 1e-3,
            "{k}: {}",
            out.parameters[k]
        );
    }
}

/// Orders (n = 1) whose model frequency is nearest to each peak of `peaks_hz`.
fn nearest_orders(model: &PlateModel, peaks_hz: &[f64]) -> Vec<i64> {
    peaks_hz
        .iter()
        .map(|f| {
            (0..40usize)
                .min_by(|a, b| {
                    (model.eigenfrequency(*a, 1).0 - f)
                        .abs()
                        .total_cmp(&(model.eigenfrequency(*b, 1).0 - f).abs())
                })
                .unwrap() as i64
        })
        .collect()
}

fn tension_orders(out: &tyrefit::identify::FitOutcome) -> (Vec<f64>, Vec<i64>) {
    let t = step(out, "tensions");
    let f = t["resonances_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let o = t["orders"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    (f, o)
}

/// Issue 16: the automatic assignment (frequency order, m = 0, 1, 2, …) is
/// right when every n = 1 mode has its own peak: a lightly damped plate on
/// 0.1 Hz lines, where each peak's nearest mode has the order assigned to it
/// and the tension step alone gives T0x, T0y within 1 %.
#[test]
fn automatic_assignment_is_right_when_the_peaks_are_separate() {
    let mut t = truth();
    t.insert("eta_b".into(), 0.004);
    t.insert("eta_t".into(), 0.001);
    t.insert("eta_s".into(), 0.001);
    let model = PlateModel::from_parameters(&t, &ModelOptions::default()).unwrap();
    let f: Vec<f64> = (0..=24500).map(|i| 50.0 + 0.1 * i as f64).collect();
    let data = Frf::new(f.clone(), model.mobility(&f), Quantity::Mobility).unwrap();
    let plate = known(&[
        "lx_m",
        "ly_m",
        "mass_per_area_kg_m2",
        "s_n_m3",
        "eta_s",
        "bx_n_m",
        "by_n_m",
    ]);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let opts = FitOptions {
        refine: false,
        ..FitOptions::default()
    };
    let out = tyrefit::identify::plate::fit(Some(&data), &tyre, &opts).unwrap();
    let (peaks, orders) = tension_orders(&out);
    assert!(peaks.len() >= 4, "{peaks:?}");
    assert_eq!(orders, (0..peaks.len() as i64).collect::<Vec<_>>());
    assert_eq!(nearest_orders(&model, &peaks), orders, "{peaks:?}");
    for k in ["t0x_n_m", "t0y_n_m"] {
        assert!(
            rel(out.parameters[k], t[k]) < 0.01,
            "{k}: {} vs {}",
            out.parameters[k],
            t[k]
        );
    }
}

/// Issue 16: where modes closer than their bandwidth merge, the automatic
/// assignment is wrong (a random plate of issue 10's ranges: its first peak
/// holds m = 0 and 1); the global stage recovers — the parameters exactly, the
/// resonance table with the orders of the winning assignment — and says so.
#[test]
fn merged_peaks_make_the_assignment_wrong_and_the_search_recovers() {
    let t: Parameters = [
        ("lx_m", 1.7849566131906396),
        ("ly_m", 0.18),
        ("mass_per_area_kg_m2", 9.0),
        ("bx_n_m", 6.0),
        ("by_n_m", 3.0),
        ("t0x_n_m", 4e4),
        ("t0y_n_m", 7e4),
        ("s_n_m3", 5e4),
        ("eta_b", 0.15),
        ("eta_t", 0.05),
        ("eta_s", 0.02),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let model = PlateModel::from_parameters(&t, &ModelOptions::default()).unwrap();
    let f: Vec<f64> = (20..=3000).map(|i| i as f64).collect();
    let data = Frf::new(f.clone(), model.mobility(&f), Quantity::Mobility).unwrap();
    let mut plate = Parameters::new();
    plate.insert("lx_m".into(), t["lx_m"]);
    plate.insert("ly_m".into(), t["ly_m"]);
    plate.insert("mass_per_area_kg_m2".into(), t["mass_per_area_kg_m2"]);
    plate.insert("s_n_m3".into(), t["s_n_m3"]);
    plate.insert("eta_s".into(), t["eta_s"]);
    let tyre = TyreDescription::from_sections(&[("plate", &plate)]);
    let free: Vec<String> = IDENTIFIED.iter().map(|s| s.to_string()).collect();
    // the procedure alone: a wrong assignment
    let proc = tyrefit::identify::plate::fit(
        Some(&data),
        &tyre,
        &FitOptions {
            free: Some(free.clone()),
            refine: false,
            ..FitOptions::default()
        },
    )
    .unwrap();
    let (peaks, orders) = tension_orders(&proc);
    let truth_orders = nearest_orders(&model, &peaks);
    assert_ne!(orders, truth_orders, "{peaks:?}");
    // the global stage: exact, and the resonance table carries the true orders
    let out = tyrefit::identify::plate::fit(
        Some(&data),
        &tyre,
        &FitOptions {
            free: Some(free),
            ..FitOptions::default()
        },
    )
    .unwrap();
    for k in IDENTIFIED {
        assert!(
            rel(out.parameters[k], t[k]) < 1e-6,
            "{k}: {} vs {}",
            out.parameters[k],
            t[k]
        );
    }
    assert!(
        out.notes
            .iter()
            .any(|n| n.starts_with("the best minimum came from the order assignment")),
        "{:?}",
        out.notes
    );
    // after the merged first peak every peak has its own order; the merged one
    // may carry any order of its group, each within the peak
    let table: Vec<i64> = out.resonances.iter().map(|r| r.order).collect();
    assert_eq!(table[1..], truth_orders[1..]);
    for r in &out.resonances {
        assert!(rel(r.model_hz, r.measured_hz) < 0.03, "{r:?}");
    }
    assert!(!out.notes.iter().any(|n| n.starts_with("suspect minimum")));
    assert!(out.search.as_ref().unwrap().ambiguous.is_empty());
}
