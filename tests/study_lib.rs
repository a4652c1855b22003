//! The study through the library: the StudyResult against what its parts
//! give on their own (the FE at each pressure, the fit session on the
//! written file), its progress reports and its cancellation.

use std::sync::Mutex;

use tyrefit::fe::{self, FeConfig, Method};
use tyrefit::study::{PointStatus, Stage, StudyRequest};
use tyrefit::{ModelKind, TyreDescription};

const COARSE: &str = r#"
[geometry]
rim_radius_m = 0.1651
section_width_m = 0.165
sidewall_height_m = 0.1155
tread_thickness_m = 0.010
[material]
young_pa = 80e6
poisson = 0.49
density_kg_m3 = 1100.0
[fe]
tread_element_m = 0.03
sidewall_elements = 3
max_order = 12
harmonic_tolerance = 0.0
patch_radius_m = 0.012
"#;

fn tyre(dir: &std::path::Path) -> TyreDescription {
    let p = dir.join("t.toml");
    std::fs::write(&p, COARSE).unwrap();
    TyreDescription::load(&p).unwrap()
}

fn grid() -> Vec<f64> {
    (0..77).map(|i| 20.0 + 5.0 * i as f64).collect()
}

#[test]
fn study_result_is_what_its_parts_give() {
    let dir = tempfile::tempdir().unwrap();
    let t = tyre(dir.path());
    let out = dir.path().join("out");
    let reports = Mutex::new(Vec::new());
    let req = StudyRequest::new(t.clone(), vec![2.0, 0.0], &out)
        .method(Method::Harmonic)
        .frequency_hz(grid())
        .models(vec![ModelKind::Ring]);
    let r = req
        .run(&|p| reports.lock().unwrap().push(*p))
        .expect("study runs");
    assert_eq!(r.failed, 0);
    assert_eq!(r.reference_bar, Some(2.0));
    assert_eq!(r.frequency_hz, (20.0, 400.0, 77));
    let bars: Vec<f64> = r.points.iter().map(|p| p.pressure_bar).collect();
    assert_eq!(bars, [0.0, 2.0], "ascending");

    // each point's mobility is the FE's own at that pressure (nonlinear
    // pre-stress, the default), computed here independently of the study
    let mut config = FeConfig::from_tyre(&t).unwrap();
    config.receiver = None;
    let mesh = config.mesh(false).unwrap();
    for p in &r.points {
        assert_eq!(p.status, PointStatus::Ok, "{:?}", p.error);
        config.pressure_pa = p.pressure_pa;
        let want = fe::config::compute(&config, &mesh, Method::Harmonic, &grid())
            .unwrap()
            .mobility(0);
        let got = p.mobility.as_ref().unwrap();
        for (a, b) in got.iter().zip(&want) {
            assert!((a - b).norm() <= 1e-12 * b.norm(), "{a} vs {b}");
        }
        // the file holds exactly that mobility (shortest round-trip numbers)
        let frf = tyrefit::io::load(
            &out.join(p.fe_file.as_ref().unwrap()),
            None,
            &Default::default(),
        )
        .unwrap();
        assert_eq!(frf.values(), got.as_slice());
        // and the fit is the session's on that file at that pressure
        let fit = p.fit.as_ref().unwrap();
        let ring = &fit.fit_of(ModelKind::Ring).unwrap().outcome;
        assert_eq!(ring.parameters["pressure_pa"], p.pressure_pa);
        let row = &r.model("ring").unwrap().fitted.rows[if p.pressure_bar == 0.0 { 0 } else { 1 }];
        assert_eq!(row.parameters["kr_n_m2"], ring.parameters["kr_n_m2"]);
        let est = &p.estimates["ring"];
        assert_eq!(
            est["kr_n_m2"],
            ring.estimate.as_ref().unwrap().parameters["kr_n_m2"]
        );
    }
    // inflated: the static state was solved and moved the tread out
    let d = r.points[1].max_static_displacement_m.unwrap();
    assert!(d > 1e-4 && d < 0.05, "{d} m");
    assert_eq!(r.points[0].max_static_displacement_m, Some(0.0));
    // the trend of two points is the line through them
    let s = &r.model("ring").unwrap().fitted;
    let t = s.trends.iter().find(|t| t.parameter == "kr_n_m2").unwrap();
    let (k0, k2) = (
        s.rows[0].parameters["kr_n_m2"],
        s.rows[1].parameters["kr_n_m2"],
    );
    assert!((t.slope_per_bar - (k2 - k0) / 2.0).abs() <= 1e-9 * k0.abs().max(k2.abs()));
    assert!((t.intercept - k0).abs() <= 1e-9 * k0.abs().max(k2.abs()));
    // progress: FE then fitted for each pressure, done counting up to the total
    let reps = reports.into_inner().unwrap();
    let stages: Vec<(f64, Stage, usize)> = reps
        .iter()
        .map(|p| (p.pressure_bar, p.stage, p.done))
        .collect();
    assert_eq!(
        stages,
        [
            (0.0, Stage::Fe, 0),
            (0.0, Stage::Fitted, 1),
            (2.0, Stage::Fe, 1),
            (2.0, Stage::Fitted, 2)
        ]
    );
    assert!(reps.iter().all(|p| p.total == 2));
    // summary.json reads back into the same result
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let back: tyrefit::study::StudyResult = serde_json::from_str(&text).unwrap();
    assert_eq!(back.points.len(), 2);
    assert_eq!(
        back.model("ring").unwrap().fitted.rows[1].parameters["kr_n_m2"],
        k2
    );
}

#[test]
fn a_cancelled_study_stops_with_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let req = StudyRequest::new(tyre(dir.path()), vec![0.0, 1.0], dir.path().join("out"))
        .method(Method::Harmonic)
        .frequency_hz(grid());
    req.cancel.cancel();
    let e = req.run(&|_| {}).unwrap_err();
    assert!(e.to_string().contains("cancel"), "{e}");
    assert!(!dir.path().join("out/summary.json").exists());
}
