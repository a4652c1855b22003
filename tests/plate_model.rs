//! Plate model (docs/plate.md §4) and the mass–spring–mass model (Eq. 22): reference
//! values, closed form vs double sum, convergence, infinite-plate limit,
//! reciprocity.

use std::f64::consts::PI;

use num_complex::Complex64;
use tyrefit::model::mass_spring::{
    foundation_from_antiresonance, stiffness_from_antiresonance, MassSpringMass,
};
use tyrefit::model::plate::{infinite_plate_mobility, infinite_plate_mobility_damped, PlateModel};
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};

fn reference() -> serde_json::Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/plate.json"
    ))
    .expect("tests/reference/plate.json (a copy of shared/reference/plate.json)");
    serde_json::from_str(&text).expect("valid JSON")
}

fn params(v: &serde_json::Value) -> Parameters {
    v.as_object()
        .unwrap()
        .iter()
        .map(|(k, x)| (k.clone(), x.as_f64().unwrap()))
        .collect()
}

fn table3() -> Parameters {
    let r = reference();
    params(&r["cases"][0]["parameters"])
}

fn rel(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

fn opts(n: Option<usize>) -> ModelOptions {
    ModelOptions {
        max_harmonic: n,
        ..ModelOptions::default()
    }
}

#[test]
fn reproduces_reference_cases() {
    let r = reference();
    for case in r["cases"].as_array().unwrap() {
        let mut p = params(&case["parameters"]);
        if let Some(rc) = case.get("receiver_m") {
            p.insert("x_m".into(), rc[0].as_f64().unwrap());
            p.insert("y_m".into(), rc[1].as_f64().unwrap());
        }
        let f: Vec<f64> = case["frequency_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let want: Vec<Complex64> = case["mobility"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| Complex64::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap()))
            .collect();
        // The reference sums n = 1..4000 exactly in m.
        let truncated = PlateModel::from_parameters(&p, &opts(Some(4000))).unwrap();
        let auto = PlateModel::from_parameters(&p, &opts(None)).unwrap();
        let yt = truncated.mobility(&f);
        let ya = auto.mobility(&f);
        for i in 0..f.len() {
            assert!(
                rel(yt[i], want[i]) < 1e-6,
                "{} at {} Hz",
                case["name"],
                f[i]
            );
            // The automatic sum is converged (see `lateral_truncation_converges`);
            // the reference's own n ≤ 4000 truncation error is ≈ 1.3e-6 at 2.5 kHz.
            assert!(
                rel(ya[i], want[i]) < 3e-6,
                "{} auto at {} Hz",
                case["name"],
                f[i]
            );
        }
    }
}

#[test]
fn reproduces_reference_eigenfrequencies_and_infinite_plate() {
    let r = reference();
    let model = PlateModel::from_parameters(&table3(), &ModelOptions::default()).unwrap();
    for e in r["eigenfrequencies_hz"].as_array().unwrap() {
        let n = e["n"].as_u64().unwrap() as usize;
        let m = e["m"].as_u64().unwrap() as usize;
        let want = e["frequency_hz"].as_f64().unwrap();
        let (f, eta) = model.eigenfrequency(m, n);
        assert!((f - want).abs() < 1e-9 * want, "n={n} m={m}: {f} vs {want}");
        assert!(eta > 0.0 && eta < 0.3);
        let listed = model
            .modes_with_lateral(5, 3)
            .into_iter()
            .find(|md| md.order == m as i64 && md.lateral_order == Some(n as i64))
            .unwrap();
        assert_eq!(listed.frequency_hz, f);
    }
    let want = r["infinite_plate_mobility"].as_f64().unwrap();
    let y = infinite_plate_mobility(11.0, 7.1);
    assert!((y - want).abs() < 1e-12 * want);
    assert!((model.infinite_plate_mobility() - want).abs() < 1e-12 * want);
}

#[test]
fn modal_loss_factor_limits() {
    // Tension-only (n=1, m=0 dominated by T0y) mode: η → η_t; foundation-only: η → η_s/2·2.
    let mut p = table3();
    p.insert("eta_b".into(), 0.0);
    p.insert("eta_s".into(), 0.0);
    let model = PlateModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    let (_, eta) = model.eigenfrequency(0, 1);
    // √(D(1+iη)) = √D (1 + iη/2 + ...): Im/Re → tan(atan(η)/2)·2 … exactly tan(½ atan η_eff)
    let ky: f64 = PI / 0.165;
    let t = 85000.0 * ky * ky;
    let total = 5.1 * ky.powi(4) + t + 30000.0;
    let eta_eff = 0.09 * t / total;
    let want = (0.5 * eta_eff.atan()).tan();
    assert!((eta - want).abs() < 1e-12, "{eta} vs {want}");
}

#[test]
fn closed_form_agrees_with_truncated_double_sum() {
    // Driving point and a transfer point; the double sum converges slowly in m
    // (terms ~ m⁻⁴ for the driving point), so truncate it far out.
    for (x, y) in [
        (None, None),
        (Some(0.1), Some(0.05)),
        (Some(1.5), Some(0.12)),
    ] {
        let mut p = table3();
        if let (Some(x), Some(y)) = (x, y) {
            p.insert("x_m".into(), x);
            p.insert("y_m".into(), y);
        }
        let model = PlateModel::from_parameters(&p, &opts(Some(30))).unwrap();
        let f = [60.0, 271.0, 450.0, 900.0];
        let closed = model.mobility(&f);
        // The m-tail of the double sum decays like M⁻³ (terms ~ m⁻⁴): the
        // difference must be small and shrink eightfold when M doubles.
        let d1 = model.mobility_double_sum(&f, 30, 2000);
        let d2 = model.mobility_double_sum(&f, 30, 4000);
        for i in 0..f.len() {
            let (e1, e2) = (rel(closed[i], d1[i]), rel(closed[i], d2[i]));
            assert!(e2 < 1e-6, "x={x:?} f={}: {e2:e}", f[i]);
            if x.is_none() {
                let rate = e1 / e2;
                assert!(rate > 7.0 && rate < 9.0, "rate {rate} at {} Hz", f[i]);
            }
        }
    }
}

#[test]
fn lateral_truncation_converges_at_second_order() {
    // Driving point: the lateral terms decay like n⁻³, so the truncation error
    // falls like N⁻²; the automatic sum is its limit.
    let p = table3();
    let f = [100.0, 800.0, 2000.0];
    let auto = PlateModel::from_parameters(&p, &opts(None))
        .unwrap()
        .mobility(&f);
    let err = |n: usize| -> Vec<f64> {
        let y = PlateModel::from_parameters(&p, &opts(Some(n)))
            .unwrap()
            .mobility(&f);
        y.iter().zip(&auto).map(|(a, b)| rel(*a, *b)).collect()
    };
    let (e1, e2, e3) = (err(1000), err(2000), err(4000));
    for i in 0..f.len() {
        let r1 = e1[i] / e2[i];
        let r2 = e2[i] / e3[i];
        assert!(r1 > 3.6 && r1 < 4.4, "rate {r1} at {} Hz", f[i]);
        assert!(r2 > 3.6 && r2 < 4.4, "rate {r2} at {} Hz", f[i]);
        assert!(e3[i] < 3e-6);
    }
    // A tighter tolerance changes the automatic result by less than the looser one's tolerance.
    let tight = PlateModel::from_parameters(
        &p,
        &ModelOptions {
            tolerance: 1e-11,
            ..ModelOptions::default()
        },
    )
    .unwrap()
    .mobility(&f);
    for i in 0..f.len() {
        assert!(rel(auto[i], tight[i]) < 1e-8);
    }
}

#[test]
fn automatic_sum_is_independent_of_the_frequency_set() {
    // The head/tail split depends on the highest frequency requested; the result must not.
    let model = PlateModel::from_parameters(&table3(), &ModelOptions::default()).unwrap();
    let a = model.mobility(&[300.0]);
    let b = model.mobility(&[300.0, 5000.0]);
    let c = model.mobility(&(1..=2000).map(|i| i as f64).collect::<Vec<_>>());
    assert!(rel(a[0], b[0]) < 1e-8);
    assert!(rel(a[0], c[299]) < 1e-8);
}

#[test]
fn high_frequency_limit_is_the_infinite_plate() {
    // A large, well-damped plate without tension or foundation: the driving-point
    // mobility is that of the infinite plate (Eq. 24 with complex bending stiffness).
    let mut p = Parameters::new();
    for (k, v) in [
        ("lx_m", 6.0),
        ("ly_m", 3.0),
        ("mass_per_area_kg_m2", 11.0),
        ("bx_n_m", 10.0),
        ("by_n_m", 5.0),
        ("eta_b", 0.3),
    ] {
        p.insert(k.into(), v);
    }
    let model = PlateModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    let bxy = (10.0f64 * 5.0).sqrt();
    let want = infinite_plate_mobility_damped(11.0, bxy, 0.3);
    let y = model.mobility(&[3000.0, 5000.0]);
    for v in &y {
        assert!(rel(*v, want) < 5e-3, "{v} vs {want}");
    }
    // And the Table 3 belt: mean Re Y over the top octave sits a few % below the real Y∞.
    let belt = PlateModel::from_parameters(&table3(), &ModelOptions::default()).unwrap();
    let f: Vec<f64> = (0..200).map(|i| 1250.0 + 6.25 * i as f64).collect();
    let mean_re: f64 = belt.mobility(&f).iter().map(|v| v.re).sum::<f64>() / f.len() as f64;
    let yinf = belt.infinite_plate_mobility();
    assert!(
        mean_re < yinf && mean_re > 0.8 * yinf,
        "{mean_re} vs {yinf}"
    );
}

#[test]
fn transfer_mobility_is_reciprocal() {
    let mut a = table3();
    a.insert("x0_m".into(), 0.03);
    a.insert("y0_m".into(), 0.06);
    a.insert("x_m".into(), 0.21);
    a.insert("y_m".into(), 0.11);
    let mut b = table3();
    b.insert("x0_m".into(), 0.21);
    b.insert("y0_m".into(), 0.11);
    b.insert("x_m".into(), 0.03);
    b.insert("y_m".into(), 0.06);
    let f = [80.0, 280.0, 700.0, 1800.0];
    let ya = PlateModel::from_parameters(&a, &opts(None))
        .unwrap()
        .mobility(&f);
    let yb = PlateModel::from_parameters(&b, &opts(None))
        .unwrap()
        .mobility(&f);
    for i in 0..f.len() {
        assert!(rel(ya[i], yb[i]) < 1e-10);
    }
    // Periodicity in x: x − x0 and x − x0 + lx are the same point.
    let mut c = a.clone();
    c.insert("x_m".into(), 0.21 + a["lx_m"]);
    let yc = PlateModel::from_parameters(&c, &opts(None))
        .unwrap()
        .mobility(&f);
    for i in 0..f.len() {
        assert!(rel(ya[i], yc[i]) < 1e-10);
    }
}

#[test]
fn bad_parameters_are_errors() {
    let mut p = table3();
    p.insert("bx_n_m".into(), -1.0);
    let e = PlateModel::from_parameters(&p, &ModelOptions::default()).unwrap_err();
    assert!(e.to_string().contains("bx_n_m"), "{e}");
    let mut p = table3();
    p.insert("kr_n_m2".into(), 1.0);
    assert!(PlateModel::from_parameters(&p, &ModelOptions::default()).is_err());
    let mut p = table3();
    p.insert("y_m".into(), 1.0);
    let e = PlateModel::from_parameters(&p, &ModelOptions::default()).unwrap_err();
    assert!(e.to_string().contains("y_m"), "{e}");
    let mut model = PlateModel::from_parameters(&table3(), &ModelOptions::default()).unwrap();
    assert!(model.set_parameter("s_n_m3", f64::NAN).is_err());
    assert!(model.set_parameter("nonsense", 1.0).is_err());
    model.set_parameter("s_n_m3", 4e4).unwrap();
    assert_eq!(model.parameters()["s_n_m3"], 4e4);
}

#[test]
fn bxy_defaults_to_geometric_mean_and_tracks_bx_by() {
    let mut p = table3();
    p.remove("bxy_n_m");
    let mut model = PlateModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    assert!((model.bxy() - (10.1f64 * 5.1).sqrt()).abs() < 1e-12);
    model.set_parameter("bx_n_m", 20.0).unwrap();
    assert!((model.bxy() - (20.0f64 * 5.1).sqrt()).abs() < 1e-12);
    assert_eq!(model.parameters()["y0_m"], 0.165 / 2.0);
}

#[test]
fn from_tyre_derives_dimensions_from_ring_or_geometry() {
    use tyrefit::tyre::TyreDescription;
    let mut plate = Parameters::new();
    plate.insert("bx_n_m".into(), 10.0);
    let mut ring = Parameters::new();
    ring.insert("radius_m".into(), 0.28);
    ring.insert("width_m".into(), 0.165);
    ring.insert("mass_per_length_kg_m".into(), 1.815);
    let t = TyreDescription::from_sections(&[("plate", &plate), ("ring", &ring)]);
    let (p, derived) = PlateModel::from_tyre(&t).unwrap();
    assert!((p["lx_m"] - 2.0 * PI * 0.28).abs() < 1e-15);
    assert_eq!(p["ly_m"], 0.165);
    assert!((p["mass_per_area_kg_m2"] - 1.815 / 0.165).abs() < 1e-12);
    assert_eq!(derived.len(), 3);
    assert!(derived.iter().all(|d| d.contains("ring.")));
    let mut geo = Parameters::new();
    geo.insert("rim_radius_m".into(), 0.1651);
    geo.insert("sidewall_height_m".into(), 0.1155);
    geo.insert("section_width_m".into(), 0.165);
    geo.insert("tread_thickness_m".into(), 0.01);
    let mut mat = Parameters::new();
    mat.insert("density_kg_m3".into(), 1100.0);
    let t = TyreDescription::from_sections(&[("geometry", &geo), ("material", &mat)]);
    let (p, derived) = PlateModel::from_tyre(&t).unwrap();
    assert!((p["lx_m"] - 2.0 * PI * (0.1651 + 0.1155 - 0.005)).abs() < 1e-12);
    assert!((p["mass_per_area_kg_m2"] - 11.0).abs() < 1e-12);
    assert!(derived
        .iter()
        .all(|d| d.contains("geometry.") || d.contains("material.")));
}

#[test]
fn mass_spring_mass_antiresonance_and_limits() {
    let (mr, mt, k) = (12.0, 7.0, 5.0e5);
    let msm = MassSpringMass::new(mr, mt, k, 0.0).unwrap();
    // Anti-resonance at k = ω₁² m_rim: Y = 0 there.
    let f1 = msm.antiresonance_hz();
    assert!((stiffness_from_antiresonance(f1, mr) - k).abs() < 1e-9 * k);
    assert!(msm.mobility(&[f1])[0].norm() < 1e-12);
    // Resonance: the denominator vanishes.
    let fr = msm.resonance_hz();
    assert!(fr > f1);
    assert!(msm.mobility(&[fr * (1.0 + 1e-9)])[0].norm() > 1e3);
    // Limits: whole wheel as one mass well below, tyre mass alone well above.
    for (f, m) in [(f1 * 1e-3, mr + mt), (fr * 1e3, mt)] {
        let y = msm.mobility(&[f])[0];
        let want = 1.0 / Complex64::new(0.0, 2.0 * PI * f * m);
        assert!(rel(y, want) < 1e-5, "f={f}");
    }
    // Eq. 23 round trip through the plate foundation.
    let (lx, ly) = (1.759, 0.165);
    let s = foundation_from_antiresonance(f1, mr, lx, ly).unwrap();
    let back = MassSpringMass::from_foundation(mr, mt, s, lx, ly, 0.02).unwrap();
    assert!((back.antiresonance_hz() - f1).abs() < 1e-12 * f1);
    // With a loss factor the minimum of |Y| stays at f1 and is no longer zero.
    let grid: Vec<f64> = (0..20001)
        .map(|i| f1 * (0.9 + 0.2 * i as f64 / 20000.0))
        .collect();
    let y = back.mobility(&grid);
    let imin = (0..grid.len())
        .min_by(|a, b| y[*a].norm().total_cmp(&y[*b].norm()))
        .unwrap();
    assert!((grid[imin] / f1 - 1.0).abs() < 1e-3);
    assert!(y[imin].norm() > 0.0);
    assert!(MassSpringMass::new(-1.0, mt, k, 0.0).is_err());
    assert!(foundation_from_antiresonance(0.0, mr, lx, ly).is_err());
}

#[test]
fn automatic_sum_matches_richardson_extrapolated_truncation() {
    // For a = 0 the truncation error of the n-sum is c/N² + O(N⁻³): Richardson
    // on N = 20 000 and 40 000 gives the limit to ≈1e-10, independently of the
    // tail model of the automatic sum. Driving points on and off the centre
    // line and a lateral transfer point (oscillating lateral weights).
    for (y0, y) in [
        (None, None),
        (Some(0.04), Some(0.04)),
        (None, Some(0.03)),
        (Some(0.01), Some(0.012)),
    ] {
        let mut p = table3();
        if let Some(v) = y0 {
            p.insert("y0_m".into(), v);
        }
        if let Some(v) = y {
            p.insert("y_m".into(), v);
        }
        let f = [120.0, 700.0, 2400.0];
        let auto = PlateModel::from_parameters(&p, &opts(None))
            .unwrap()
            .mobility(&f);
        let y1 = PlateModel::from_parameters(&p, &opts(Some(20_000)))
            .unwrap()
            .mobility(&f);
        let y2 = PlateModel::from_parameters(&p, &opts(Some(40_000)))
            .unwrap()
            .mobility(&f);
        for i in 0..f.len() {
            let limit = y2[i] + (y2[i] - y1[i]) / 3.0;
            let e = rel(auto[i], limit);
            assert!(e < 1e-8, "y0={y0:?} y={y:?} f={}: {e:e}", f[i]);
        }
    }
}

#[test]
fn modes_list_lateral_orders_in_frequency_order() {
    let model = PlateModel::from_parameters(&table3(), &ModelOptions::default()).unwrap();
    let modes = model.modes(5);
    assert_eq!(modes.len(), 6 * 3);
    assert!(modes
        .windows(2)
        .all(|w| w[0].frequency_hz <= w[1].frequency_hz));
    assert!(modes
        .iter()
        .all(|m| matches!(m.lateral_order, Some(1..=3)) && m.loss_factor.is_some()));
    // Lowest: n = 1, m = 0 (the reference's 269.687 Hz).
    assert_eq!((modes[0].order, modes[0].lateral_order), (0, Some(1)));
}
