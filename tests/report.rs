//! Report contents, parsed: fit.json against its schema, curves.csv columns
//! and values, report.html escaping, SVG structure and point counts, and the
//! best-model-per-band table on data built so that the answer is known.

use std::collections::BTreeMap;
use std::path::Path;

use num_complex::Complex64;
use serde_json::Value;
use tyrefit::frf::{Frf, Quantity};
use tyrefit::identify::{Convergence, FitOutcome, MatchedResonance, NamedEstimate};
use tyrefit::model::{MobilityModel, Mode, ModelKind, Parameters};
use tyrefit::report::schema::{fit_schema, params_schema, validate};
use tyrefit::report::{write_fit_report, FitCollection, FitDocument, SourceInfo};
use tyrefit::Result;

/// SDOF mobility `Y = iω / (K − ω² M + iωC)` times a factor that depends on
/// whether f is below or above `cut_hz`: a model that is exact on one side
/// and 2× (6.02 dB) off on the other.
#[derive(Clone)]
struct Piecewise {
    kind: ModelKind,
    k: f64,
    m: f64,
    c: f64,
    cut_hz: f64,
    below: f64,
    above: f64,
    valid: (f64, f64),
}

fn sdof(f: f64, k: f64, m: f64, c: f64) -> Complex64 {
    let w = 2.0 * std::f64::consts::PI * f;
    Complex64::new(0.0, w) / Complex64::new(k - w * w * m, w * c)
}

impl MobilityModel for Piecewise {
    fn kind(&self) -> ModelKind {
        self.kind
    }
    fn mobility(&self, frequency_hz: &[f64]) -> Vec<Complex64> {
        frequency_hz
            .iter()
            .map(|&f| {
                sdof(f, self.k, self.m, self.c)
                    * if f < self.cut_hz {
                        self.below
                    } else {
                        self.above
                    }
            })
            .collect()
    }
    fn parameters(&self) -> Parameters {
        [
            ("stiffness_n_m".to_string(), self.k),
            ("mass_kg".to_string(), self.m),
            ("damping_n_s_m".to_string(), self.c),
        ]
        .into_iter()
        .collect()
    }
    fn set_parameter(&mut self, key: &str, value: f64) -> Result<()> {
        match key {
            "stiffness_n_m" => self.k = value,
            "mass_kg" => self.m = value,
            "damping_n_s_m" => self.c = value,
            _ => return Err(tyrefit::Error::parameter(key, "unknown")),
        }
        Ok(())
    }
    fn validity_band_hz(&self) -> (f64, f64) {
        self.valid
    }
    fn modes(&self, _max_order: usize) -> Vec<Mode> {
        vec![Mode {
            order: 0,
            lateral_order: None,
            branch: None,
            frequency_hz: (self.k / self.m).sqrt() / (2.0 * std::f64::consts::PI),
            radial_share: Some(1.0),
            loss_factor: None,
        }]
    }
    fn clone_box(&self) -> Box<dyn MobilityModel> {
        Box::new(self.clone())
    }
}

const K: f64 = 4.0e5;
const M: f64 = 2.5;
const C: f64 = 60.0;
/// Where the piecewise models switch between exact and 2× off.
const CUT: f64 = 420.5;
const EVIL: &str = "<script>alert('x')</script>";

fn f0() -> f64 {
    (K / M).sqrt() / (2.0 * std::f64::consts::PI)
}

fn measured() -> Frf {
    let f: Vec<f64> = (0..=1980).map(|i| 20.0 + i as f64).collect();
    let y: Vec<Complex64> = f.iter().map(|&f| sdof(f, K, M, C)).collect();
    let mut frf = Frf::new(f, y, Quantity::Mobility).unwrap();
    frf.metadata_mut().format = "csv".into();
    frf.metadata_mut()
        .labels
        .insert("operator".into(), EVIL.to_string());
    frf.metadata_mut()
        .labels
        .insert(EVIL.into(), "key too".into());
    frf
}

fn outcome(model: &Piecewise, residuals: bool, f: &Frf) -> FitOutcome {
    let params = model.parameters();
    let fres = f0();
    FitOutcome {
        given: Vec::new(),
        model: model.kind,
        parameters: params.clone(),
        free: vec!["stiffness_n_m".into(), "damping_n_s_m".into()],
        std_error: [
            ("stiffness_n_m".to_string(), 1.0e3),
            ("damping_n_s_m".to_string(), 0.5),
        ]
        .into_iter()
        .collect(),
        condition_number: Some(12.5),
        undetermined: vec![],
        resonances: vec![MatchedResonance {
            measured_hz: fres,
            model_hz: fres * 1.01,
            order: 0,
            lateral_order: None,
            branch: format!("lower {EVIL}"),
            loss_factor: Some(0.05),
        }],
        estimate: Some(NamedEstimate {
            name: "resonance_estimate".into(),
            parameters: params,
        }),
        residuals: residuals.then(|| {
            let y = model.mobility(f.frequency_hz());
            tyrefit::identify::residuals::compute(f.frequency_hz(), f.values(), &y, (20.0, 400.0))
        }),
        convergence: Convergence {
            converged: true,
            iterations: 7,
            reason: "gradient below tolerance".into(),
            cost: 1e-3,
        },
        steps: vec![tyrefit::identify::Step::Other(
            serde_json::json!({"step": "test", "note": EVIL}),
        )],
        notes: vec![format!("note with {EVIL}")],
    }
}

fn ring_like() -> Piecewise {
    Piecewise {
        kind: ModelKind::Ring,
        k: K,
        m: M,
        c: C,
        cut_hz: CUT,
        below: 1.0,
        above: 2.0,
        valid: (0.0, 400.0),
    }
}

fn plate_like() -> Piecewise {
    Piecewise {
        kind: ModelKind::Plate,
        k: K,
        m: M,
        c: C,
        cut_hz: CUT,
        below: 2.0,
        above: 1.0,
        valid: (300.0, f64::INFINITY),
    }
}

fn source() -> SourceInfo {
    SourceInfo {
        path: Some(format!("rig/{EVIL}_2.0bar.csv")),
        format: Some("csv".into()),
        sha256: Some("00ff".into()),
        dataset: Some(0),
        ..Default::default()
    }
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Balanced start/end tags (self-closing and `<?…?>`/`<!…>` skipped); returns
/// the element names in order of opening.
fn check_balanced(xml: &str) -> Vec<String> {
    let mut stack: Vec<String> = Vec::new();
    let mut opened = Vec::new();
    let mut rest = xml;
    while let Some(i) = rest.find('<') {
        let after = &rest[i + 1..];
        let j = after.find('>').expect("unterminated tag");
        let tag = &after[..j];
        rest = &after[j + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let top = stack.pop().expect("close without open");
            assert_eq!(top, name.trim(), "mismatched tags");
        } else {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            assert!(!name.is_empty(), "empty tag name in <{tag}>");
            opened.push(name.clone());
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
    }
    assert!(stack.is_empty(), "unclosed tags: {stack:?}");
    opened
}

/// (data-name, data-points, number of M/L commands in d) for each series path.
fn series_paths(svg: &str) -> Vec<(String, usize, usize)> {
    let mut out = Vec::new();
    for part in svg.split("<path class=\"series\"").skip(1) {
        let attr = |name: &str| -> String {
            let k = format!("{name}=\"");
            let s = &part[part.find(&k).unwrap() + k.len()..];
            s[..s.find('"').unwrap()].to_string()
        };
        let d = attr("d");
        let cmds = d.matches(['M', 'L']).count();
        out.push((
            attr("data-name"),
            attr("data-points").parse().unwrap(),
            cmds,
        ));
    }
    out
}

fn inline_svgs(html: &str) -> Vec<&str> {
    html.split("<svg")
        .skip(1)
        .map(|s| &s[..s.find("</svg>").unwrap() + 6])
        .collect()
}

#[test]
fn single_fit_report_contents() {
    let dir = tempfile::tempdir().unwrap();
    let meas = measured();
    let model = ring_like();
    let fits: Vec<(FitOutcome, Box<dyn MobilityModel>)> =
        vec![(outcome(&model, false, &meas), Box::new(model.clone()))];
    write_fit_report(dir.path(), Some(&meas), &fits, &source(), &[]).unwrap();

    // fit.json: valid against the schema, one document, residuals computed
    // over the validity band clipped to the data (exact model: 0 dB, FRAC 1).
    let text = read(&dir.path().join("fit.json"));
    let v: Value = serde_json::from_str(&text).unwrap();
    let errs = validate(&fit_schema(), &v);
    assert!(errs.is_empty(), "{errs:?}");
    // The stand-in model calls itself a ring but has none of the ring's keys:
    // not something `simulate` can read, and the params schema says so.
    let perrs = validate(&params_schema(), &v);
    assert!(perrs.iter().any(|e| e.contains("radius_m")), "{perrs:?}");
    let doc: FitDocument = serde_json::from_value(v.clone()).unwrap();
    assert_eq!(doc.schema, "tyrefit.fit/1");
    assert_eq!(doc.model, ModelKind::Ring);
    assert_eq!(doc.parameters["stiffness_n_m"], K);
    assert_eq!(doc.std_error["damping_n_s_m"], 0.5);
    assert_eq!(doc.resonance_estimate.as_ref().unwrap()["mass_kg"], M);
    let r = doc.residuals.unwrap();
    assert_eq!(r.band_hz, (20.0, 400.0));
    assert_eq!(r.points, 381);
    assert!(r.rms_db.abs() < 1e-12 && (r.frac - 1.0).abs() < 1e-12);
    assert!(doc
        .notes
        .iter()
        .any(|n| n.contains("residuals computed by the report")));
    assert_eq!(doc.source.path, source().path);

    // curves.csv: header, one row per measured line, values as computed.
    let mut rd = csv::Reader::from_path(dir.path().join("curves.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "frequency_hz",
            "measured_re",
            "measured_im",
            "measured_level_db",
            "ring_re",
            "ring_im",
            "ring_level_db"
        ]
    );
    let rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| r.unwrap().iter().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), meas.len());
    let ymod = model.mobility(meas.frequency_hz());
    for (i, row) in rows.iter().enumerate() {
        assert_eq!(row[0], meas.frequency_hz()[i]);
        assert_eq!(row[1], meas.values()[i].re, "round-trip exact");
        assert_eq!(row[2], meas.values()[i].im);
        assert!((row[3] - 20.0 * meas.values()[i].norm().log10()).abs() < 1e-12);
        assert_eq!(row[4], ymod[i].re);
        assert!((row[6] - 20.0 * ymod[i].norm().log10()).abs() < 1e-12);
        let above = meas.frequency_hz()[i] >= CUT;
        let dl = row[6] - row[3];
        assert!((dl - if above { 20.0 * 2f64.log10() } else { 0.0 }).abs() < 1e-9);
    }

    // report.html: the label, file name and notes are escaped, no raw script.
    let html = read(&dir.path().join("report.html"));
    assert!(!html.contains("<script"), "raw script tag in the report");
    assert!(html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;"));
    assert!(html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;_2.0bar.csv"));
    assert!(
        !html.contains("src=") && !html.contains("href="),
        "no external resource"
    );
    assert!(html.contains("stiffness_n_m") && html.contains("400000"));
    assert!(html.contains("Residuals over 20.000–400.00 Hz (381 lines)"));
    // The end bands are cut by the fit band: their rows show what was counted.
    let rows: Vec<&str> = html.lines().filter(|l| l.contains("*</td>")).collect();
    assert_eq!(rows.len(), 2, "{rows:?}");
    assert!(
        rows[0].contains("<td>20.0</td><td>22.4</td>"),
        "{}",
        rows[0]
    );
    assert!(
        rows[1].contains("<td>354.8</td><td>400.0</td>"),
        "{}",
        rows[1]
    );
    assert!(html.contains("band cut by the fit band"));
    // Three inline plots, each balanced; the level plot has both curves with every point.
    let svgs = inline_svgs(&html);
    assert_eq!(svgs.len(), 3);
    for s in &svgs {
        check_balanced(&format!("<svg{}", &s[..]));
    }
    let level = read(&dir.path().join("level.svg"));
    let opened = check_balanced(&level);
    assert_eq!(opened[0], "svg");
    let paths = series_paths(&level);
    assert_eq!(
        paths,
        vec![
            ("ring".to_string(), meas.len(), meas.len()),
            ("measured".to_string(), meas.len(), meas.len())
        ]
    );
    // Validity band shaded, resonance markers for measured and model frequencies.
    assert_eq!(level.matches("class=\"shade\"").count(), 1);
    assert_eq!(level.matches("class=\"marker\"").count(), 2);
    assert!(level.contains(&format!("measured n=0 {:.1} Hz", f0())));
    assert!(level.contains("lower &lt;script&gt;"));
}

#[test]
fn several_models_best_by_band_and_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let meas = measured();
    let (a, b) = (ring_like(), plate_like());
    let fits: Vec<(FitOutcome, Box<dyn MobilityModel>)> = vec![
        (outcome(&a, true, &meas), Box::new(a.clone())),
        (outcome(&b, true, &meas), Box::new(b.clone())),
    ];
    let skipped = vec![(
        ModelKind::Timoshenko,
        format!("tyre file has no [timoshenko] section {EVIL}"),
    )];
    write_fit_report(dir.path(), Some(&meas), &fits, &source(), &skipped).unwrap();
    let v: Value = serde_json::from_str(&read(&dir.path().join("fit.json"))).unwrap();
    let errs = validate(&fit_schema(), &v);
    assert!(errs.is_empty(), "{errs:?}");
    let coll: FitCollection = serde_json::from_value(v).unwrap();
    assert_eq!(coll.schema, "tyrefit.fit/1");
    assert_eq!(coll.fits.len(), 2);
    assert_eq!(coll.skipped[0].model, ModelKind::Timoshenko);
    // Bands entirely below 400 Hz: the ring-like model is exact (0 dB) and the
    // plate-like one 6.02 dB off; above, the reverse.
    let six = 20.0 * 2f64.log10();
    let mut seen_low = 0;
    let mut seen_high = 0;
    for w in &coll.best_by_band {
        if w.hi_hz <= CUT {
            assert_eq!(w.best, Some(ModelKind::Ring), "{w:?}");
            assert!(w.rms_db["ring"] < 1e-12 && (w.rms_db["plate"] - six).abs() < 1e-9);
            seen_low += 1;
        } else if w.lo_hz >= CUT {
            assert_eq!(w.best, Some(ModelKind::Plate), "{w:?}");
            seen_high += 1;
        } else {
            // 355–447 Hz: the ring-like model is exact on most of its lines.
            assert_eq!(w.best, Some(ModelKind::Ring), "{w:?}");
        }
        assert_eq!(
            w.within_validity.contains(&ModelKind::Ring),
            w.centre_hz <= 400.0
        );
    }
    // 20–2000 Hz holds 21 bands (k = 13..=33); the switch falls inside band 26.
    assert_eq!(coll.best_by_band.len(), 21);
    assert_eq!((seen_low, seen_high), (13, 7));
    let total: usize = coll.best_by_band.iter().map(|w| w.points).sum();
    assert_eq!(total, meas.len());

    let mut rd = csv::Reader::from_path(dir.path().join("curves.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header.len(), 10);
    assert_eq!(&header[7..], ["plate_re", "plate_im", "plate_level_db"]);

    let html = read(&dir.path().join("report.html"));
    assert!(!html.contains("<script"));
    assert!(html.contains("Models not fitted"));
    assert!(html.contains("no [timoshenko] section &lt;script&gt;"));
    assert!(
        html.contains("ring 17.783–446.68 Hz, plate 446.68–2238.7 Hz"),
        "conclusion line: {}",
        &html[html.find("Smallest").unwrap()..][..200]
    );
    let level = read(&dir.path().join("level.svg"));
    check_balanced(&level);
    let names: Vec<String> = series_paths(&level).into_iter().map(|p| p.0).collect();
    // Drawn last-first so that the measured curve is on top.
    assert_eq!(names, ["plate", "ring", "measured"]);
    assert_eq!(level.matches("class=\"shade\"").count(), 2);
}

#[test]
fn fit_without_measurement_and_schema_rejects_broken_documents() {
    let dir = tempfile::tempdir().unwrap();
    let meas = measured();
    let a = ring_like();
    let fits: Vec<(FitOutcome, Box<dyn MobilityModel>)> =
        vec![(outcome(&a, true, &meas), Box::new(a.clone()))];
    let src = SourceInfo {
        path: None,
        format: Some("resonances".into()),
        sha256: None,
        dataset: None,
        ..Default::default()
    };
    write_fit_report(dir.path(), None, &fits, &src, &[]).unwrap();
    let mut rd = csv::Reader::from_path(dir.path().join("curves.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        ["frequency_hz", "ring_re", "ring_im", "ring_level_db"]
    );
    let f: Vec<f64> = rd
        .records()
        .map(|r| r.unwrap()[0].parse().unwrap())
        .collect();
    assert_eq!(f.len(), 400);
    assert!((f[0] - 20.0).abs() < 1e-9 && (f[399] - 400.0).abs() < 1e-9);
    let v: Value = serde_json::from_str(&read(&dir.path().join("fit.json"))).unwrap();
    assert!(validate(&fit_schema(), &v).is_empty());
    // Broken variants are caught.
    let mut bad = v.clone();
    bad.as_object_mut().unwrap().remove("parameters");
    assert!(!validate(&fit_schema(), &bad).is_empty());
    let mut bad = v.clone();
    bad["model"] = Value::from("wheel");
    assert!(!validate(&fit_schema(), &bad).is_empty());
    let mut bad = v;
    bad["residuals"]["frac"] = Value::from(1.5);
    assert!(!validate(&fit_schema(), &bad).is_empty());
    // Nothing fitted: a clear error naming the skipped reasons.
    let e = write_fit_report(
        dir.path(),
        None,
        &[],
        &src,
        &[(ModelKind::Plate, "no plate section".into())],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("plate: no plate section"), "{e}");
    let _ = BTreeMap::<u8, u8>::new();
}

#[test]
fn schema_command_prints_each_schema() {
    for (name, title) in [
        ("fit", "tyrefit.fit/1"),
        ("summary", "tyrefit.summary/1"),
        ("params", "tyrefit parameters"),
    ] {
        let out = assert_cmd::Command::cargo_bin("tyrefit")
            .unwrap()
            .args(["schema", name])
            .output()
            .unwrap();
        assert!(out.status.success());
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["title"], title);
        assert_eq!(v["$schema"], "https://json-schema.org/draft/2020-12/schema");
    }
    let out = assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["schema"])
        .output()
        .unwrap();
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v.as_object().unwrap().len(), 3);
    let out = assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["schema", "nope"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

/// `fit --model all` on the shipped 2-bar synthetic ring data with the shipped
/// tyre file: every model the file can parametrise is fitted or skipped with a
/// reason, the report validates, and the ring (the model that made the data)
/// wins the bands below 400 Hz.
#[test]
fn fit_all_on_shipped_data() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let frf = tyrefit::io::load(
        &root.join("measurements/ring_2.0bar_synthetic.csv"),
        None,
        &Default::default(),
    )
    .unwrap()
    .band(10.0, 600.0)
    .unwrap();
    let tyre =
        tyrefit::tyre::TyreDescription::load(&root.join("measurements/165-70R13.toml")).unwrap();
    let result = tyrefit::session::FitRequest::frf(frf)
        .tyre(tyre)
        .models(tyrefit::session::Models::All)
        .run()
        .unwrap();
    assert_eq!(result.fits.len() + result.skipped.len(), 4);
    assert!(
        result.fit_of(ModelKind::Ring).is_some(),
        "{:?}",
        result.skipped
    );
    for s in &result.skipped {
        assert!(!s.reason.is_empty() && !s.reason.contains('\n'));
    }
    let dir = tempfile::tempdir().unwrap();
    result.write_report(dir.path()).unwrap();
    let v: Value = serde_json::from_str(&read(&dir.path().join("fit.json"))).unwrap();
    let errs = validate(&fit_schema(), &v);
    assert!(errs.is_empty(), "{errs:?}");
    // every real fit is a `params` document (what simulate reads back)
    for fit in v["fits"].as_array().unwrap() {
        let perrs = validate(&params_schema(), fit);
        assert!(perrs.is_empty(), "{}: {perrs:?}", fit["model"]);
    }
    // and a params document missing a required key is not
    let mut broken = v["fits"][0].clone();
    let key = if broken["model"] == "sdof" {
        "mass_kg"
    } else {
        "radius_m"
    };
    broken["parameters"].as_object_mut().unwrap().remove(key);
    assert!(!validate(&params_schema(), &broken).is_empty());
    if result.fits.len() > 1 {
        let coll: FitCollection = serde_json::from_value(v).unwrap();
        for w in coll
            .best_by_band
            .iter()
            .filter(|w| w.hi_hz < 400.0 && w.lo_hz > 100.0)
        {
            assert_eq!(w.best, Some(ModelKind::Ring), "{w:?}");
        }
    }
}

#[test]
fn undetermined_parameter_shows_no_nan_and_says_undetermined() {
    let dir = tempfile::tempdir().unwrap();
    let meas = measured();
    let model = ring_like();
    let mut o = outcome(&model, false, &meas);
    o.undetermined = vec!["damping_n_s_m".into()];
    o.std_error.insert("damping_n_s_m".into(), f64::NAN);
    o.given = vec!["mass_kg".into()];
    let fits: Vec<(FitOutcome, Box<dyn MobilityModel>)> = vec![(o, Box::new(model.clone()))];
    write_fit_report(dir.path(), Some(&meas), &fits, &source(), &[]).unwrap();
    let html = read(&dir.path().join("report.html"));
    assert!(!html.contains("NaN"), "literal NaN in the report");
    let row = |k: &str| {
        let at = html.find(&format!("<td class=\"l\">{k}</td>")).unwrap();
        html[at..at + html[at..].find("</tr>").unwrap()].to_string()
    };
    assert!(
        row("damping_n_s_m").contains("undetermined"),
        "{}",
        row("damping_n_s_m")
    );
    assert!(row("mass_kg").contains("given"), "{}", row("mass_kg"));
    assert!(row("stiffness_n_m").contains("fitted"));
    let v: Value = serde_json::from_str(&read(&dir.path().join("fit.json"))).unwrap();
    assert!(v["std_error"]["damping_n_s_m"].is_null());
    assert_eq!(v["given"], serde_json::json!(["mass_kg"]));
    assert!(validate(&fit_schema(), &v).is_empty());
}

#[test]
fn best_by_band_chooses_among_valid_models_only() {
    // The ring-like model matches exactly up to 420 Hz but is declared valid
    // only to 200 Hz; the plate-like one (6 dB off there) is valid from 300 Hz.
    let meas = measured();
    let mut a = ring_like();
    a.valid = (0.0, 200.0);
    let b = plate_like();
    let models: Vec<&dyn MobilityModel> = vec![&a, &b];
    let table = tyrefit::report::compare::best_by_band(&meas, &models);
    let (mut gap, mut plate_only) = (0, 0);
    for w in &table {
        if w.hi_hz > CUT {
            continue;
        }
        // Below the cut the ring-like model is always the smaller difference.
        assert_eq!(w.best_any, Some(ModelKind::Ring), "{w:?}");
        if w.centre_hz <= 200.0 {
            assert_eq!(w.best, Some(ModelKind::Ring), "{w:?}");
        } else if w.centre_hz < 300.0 {
            assert_eq!(w.best, None, "no valid model: {w:?}");
            gap += 1;
        } else {
            assert_eq!(w.best, Some(ModelKind::Plate), "{w:?}");
            plate_only += 1;
        }
    }
    assert!(gap >= 1 && plate_only >= 1, "{gap} {plate_only}");
    let runs = tyrefit::report::compare::winner_runs(&table);
    assert_eq!(runs[0].0, ModelKind::Ring);
    assert!(
        runs[0].2 < 250.0,
        "the ring's run stops at its validity: {runs:?}"
    );
    assert!(
        runs.iter().skip(1).all(|r| r.0 == ModelKind::Plate),
        "{runs:?}"
    );
    let text = tyrefit::report::text::best_by_band_table(&table);
    assert!(text.contains("plate (ring)"), "{text}");
}
