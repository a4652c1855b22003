//! `fit --resonances-from`: the first stage of a fit takes its resonances
//! from the LSCF poles or from the peaks of |Y|. On the shipped synthetic ring
//! (η = 0.05, 1 % noise) two modes merge into one peak in 20–300 Hz: the n = 1
//! upper mode (266 Hz) under the n = 6 peak (275 Hz, half-power bandwidth
//! 14 Hz), and the n = 0 breathing mode (208 Hz) sits on the flank of n = 4;
//! the poles separate them, so the default (poles where they find what the
//! peaks miss) identifies both, with the natural frequencies and loss factors
//! the resonance estimate needs; `peaks` keeps the peak picking.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use tyrefit::identify::resonances::ResonanceSource;
use tyrefit::identify::steps::ResonancesStep;
use tyrefit::identify::{FitOptions, FitOutcome, Step};
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};
use tyrefit::session::FitRequest;
use tyrefit::ModelKind;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn truth() -> Parameters {
    let text = std::fs::read_to_string(root().join("tests/reference/ring_2.0bar_truth.json"))
        .expect("truth file");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    serde_json::from_value(v["parameters"].clone()).unwrap()
}

fn fit(source: ResonanceSource, refine: bool) -> FitOutcome {
    let options = FitOptions {
        band_hz: Some((20.0, 300.0)),
        refine,
        resonance_source: source,
        ..FitOptions::default()
    };
    let r = FitRequest::file(root().join("measurements/ring_2.0bar_synthetic.csv"))
        .tyre_file(root().join("measurements/165-70R13.toml"))
        .unwrap()
        .model(ModelKind::Ring)
        .options(options)
        .run()
        .unwrap();
    r.fits[0].outcome.clone()
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

/// The truth's natural frequency of (order, branch).
fn truth_mode_hz(order: i64, branch: &str) -> f64 {
    let m = RingModel::from_parameters(&truth(), &ModelOptions::default()).unwrap();
    m.modes(12)
        .into_iter()
        .find(|x| x.order == order && x.branch.as_deref() == Some(branch))
        .unwrap()
        .frequency_hz
}

#[test]
fn merged_modes_are_separated_by_the_poles_and_the_fit_says_so() {
    let t = truth();
    let poles = fit(ResonanceSource::Auto, false);
    let peaks = fit(ResonanceSource::Peaks, false);
    assert_eq!(poles.resonance_source(), Some(ResonanceSource::Poles));
    assert_eq!(peaks.resonance_source(), Some(ResonanceSource::Peaks));
    let step = poles
        .steps
        .iter()
        .find_map(|s| match s {
            Step::Resonances(ResonancesStep::Poles {
                asked,
                poles,
                peaks,
                missed_by_peaks_hz,
                ..
            }) => Some((
                asked.clone(),
                poles.len(),
                peaks.len(),
                missed_by_peaks_hz.clone(),
            )),
            _ => None,
        })
        .expect("a poles step");
    assert_eq!(step.0, "auto");
    assert_eq!((step.1, step.2), (8, 6), "8 modes, 6 peaks");
    assert_eq!(step.3.len(), 2, "{:?}", step.3);
    assert!(
        poles
            .notes
            .iter()
            .any(|n| n.starts_with("resonances from the poles")),
        "{:?}",
        poles.notes
    );
    assert!(!peaks.notes.iter().any(|n| n.contains("poles")));

    // the merged n = 1 upper mode and the breathing mode: found and matched by poles only
    let has = |o: &FitOutcome, order: i64, branch: &str| {
        o.resonances
            .iter()
            .find(|r| r.order == order && r.branch == branch)
            .map(|r| r.measured_hz)
    };
    for (order, branch) in [(1, "upper"), (0, "breathing")] {
        let f = has(&poles, order, branch).expect("matched with poles");
        let want = truth_mode_hz(order, branch);
        assert!(rel(f, want) < 3e-3, "n = {order} {branch}: {f} vs {want}");
        assert!(has(&peaks, order, branch).is_none());
    }
    // every measured resonance is a natural frequency (within 0.3 %) with the
    // truth's loss factor (within 5 %), where the peaks are off by up to 1 %
    // and their half-power loss factors by up to 34 %
    for r in &poles.resonances {
        let want = truth_mode_hz(r.order, &r.branch);
        assert!(rel(r.measured_hz, want) < 3e-3, "{r:?} vs {want}");
        assert!(rel(r.loss_factor.unwrap(), 0.05) < 0.05, "{r:?}");
    }
    let worst_peak_eta = peaks
        .resonances
        .iter()
        .map(|r| rel(r.loss_factor.unwrap(), 0.05))
        .fold(0.0, f64::max);
    assert!(worst_peak_eta > 0.2, "{worst_peak_eta}");

    // the first stage alone (no refinement): kr, kθ, η from the poles within
    // 0.5 %; from the peaks kθ is 3.6 % off
    let est = |o: &FitOutcome, k: &str| rel(o.parameters[k], t[k]);
    for k in ["kr_n_m2", "ktheta_n_m2", "eta_r", "eta_theta", "eta_belt"] {
        assert!(est(&poles, k) < 5e-3, "{k}: {}", est(&poles, k));
    }
    assert!(est(&peaks, "ktheta_n_m2") > 0.02);

    // with the refinement both end at the truth
    for source in [ResonanceSource::Auto, ResonanceSource::Peaks] {
        let o = fit(source, true);
        for k in ["kr_n_m2", "ktheta_n_m2"] {
            assert!(rel(o.parameters[k], t[k]) < 5e-3, "{source} {k}");
        }
    }
}

#[test]
fn cli_resonances_from_is_recorded_in_fit_json() {
    let dir = tempfile::tempdir().unwrap();
    let file = root().join("measurements/ring_2.0bar_synthetic.csv");
    let tyre = root().join("measurements/165-70R13.toml");
    let run = |source: Option<&str>, json: &Path| {
        let mut c = Command::cargo_bin("tyrefit").unwrap();
        c.arg("fit")
            .arg(&file)
            .args(["--model", "ring", "--tyre"])
            .arg(&tyre)
            .args(["--band", "20:300", "--no-refine", "--json"])
            .arg(json);
        if let Some(s) = source {
            c.args(["--resonances-from", s]);
        }
        c.output().unwrap()
    };
    for (source, want) in [
        (None, "poles"),
        (Some("poles"), "poles"),
        (Some("peaks"), "peaks"),
    ] {
        let json = dir
            .path()
            .join(format!("{want}-{}.json", source.unwrap_or("default")));
        let out = run(source, &json);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(doc["resonance_source"], want, "{source:?}");
        assert_eq!(doc["schema"], "tyrefit.fit/1");
        let step = doc["steps"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["step"] == "resonances")
            .unwrap();
        assert_eq!(step["source"], want);
    }
    let out = run(Some("maxima"), &dir.path().join("x.json"));
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--resonances-from maxima") && stderr.contains("poles, peaks or auto"),
        "{stderr}"
    );
}
