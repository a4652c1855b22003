//! Running a study: the FE set-up once, then per pressure the FE mobility
//! (written as canonical CSV with its provenance lines) and one fit session
//! of the requested models on it; the pre-stress comparison; the per-model
//! summaries; the outputs.

use std::fmt::Write as _;
use std::time::Instant;

use num_complex::Complex64;

use super::{
    pressure_label, ModelSeries, PointStatus, PressurePoint, PrestressComparison, Progress, Stage,
    StudyProgress, StudyRequest, StudyResult, STUDY_SCHEMA,
};
use crate::batch::{empty_row, fitted_row, summarize, BatchEntry, BatchRow, BatchStatus};
use crate::batch::{tyre_at_pressure, PA_PER_BAR};
use crate::error::{Error, FeError, Result};
use crate::fe::config::compute_with;
use crate::fe::{FeConfig, Mesh2d, PrestressMethod, PrestressState};
use crate::frf::{level_db, Frf, Quantity};
use crate::io::write_atomic;
use crate::model::{ModelKind, Parameters};
use crate::report::{check_out_dir, ToolInfo};
use crate::session::{FitRequest, FitResult, Models};
use crate::tyre::TyreDescription;

/// The FE model shared by every pressure: the configuration (its pressure
/// set per point) and the cross-section mesh.
struct Setup {
    config: FeConfig,
    mesh: Mesh2d,
    mesh_notes: Vec<String>,
    defaults: Vec<String>,
}

/// Configure the FE model from the tyre file and the request, mesh the
/// section, and check that every model can be set up from the tyre file.
fn setup(req: &StudyRequest) -> Result<Setup> {
    let mut config = FeConfig::from_tyre(&req.tyre)?;
    let defaults = FeConfig::builtin_defaults_used(&req.tyre)?;
    // the study fits the driving point: no receiver solves
    config.receiver = None;
    if let Some(n) = req.sectors {
        config.sectors = n;
    }
    if let Some(m) = req.prestress {
        config.prestress.method = m;
    }
    config.solve.parallelism = req.parallelism;
    config.cancel = req.cancel.clone();
    config.pressure_source = "study".into();
    let (mesh, mesh_notes) = config.mesh_with_notes(req.grooved)?;
    for &kind in &req.models {
        let probe = tyre_at_pressure(&req.tyre, kind, 2.0 * PA_PER_BAR);
        crate::identify::check_tyre(kind, &probe).map_err(|e| {
            Error::Data(format!(
                "{}: the {kind} model cannot be set up from this tyre description ({e}); nothing was computed",
                req.tyre.label()
            ))
        })?;
    }
    Ok(Setup {
        config,
        mesh,
        mesh_notes,
        defaults,
    })
}

/// The `# key: value` provenance lines of an FE mobility file, as `tyrefit
/// fe` writes them (without its timing lines, so that a study's files
/// depend on its inputs only).
fn provenance(
    req: &StudyRequest,
    setup: &Setup,
    config: &FeConfig,
    state: Option<&PrestressState>,
    harmonics: usize,
) -> Vec<(&'static str, String)> {
    let mesh = &setup.mesh;
    let mut labels = vec![
        (
            "source",
            "computed by tyrefit (finite-element model)".to_string(),
        ),
        (
            "command",
            req.command
                .clone()
                .unwrap_or_else(|| "tyrefit::study (library)".into()),
        ),
        ("tyre", req.tyre.label()),
        ("method", req.method.name().to_string()),
        (
            "tread",
            if req.grooved { "grooved" } else { "smooth" }.to_string(),
        ),
        ("elements", mesh.elements.len().to_string()),
        ("nodes_2d", mesh.node_count().to_string()),
        (
            "tyre_mass_kg",
            format!("{:.4}", mesh.area_and_ring_mass().1),
        ),
        ("patch_radius_m", config.patch_radius_m.to_string()),
        ("damping", config.damping_label()),
        ("pressure_pa", config.pressure_pa.to_string()),
        ("pressure_source", config.pressure_source.clone()),
        (
            "prestress",
            state
                .map(PrestressState::describe)
                .unwrap_or_else(|| "none (0 Pa)".into()),
        ),
        ("harmonics_summed", harmonics.to_string()),
    ];
    if !setup.defaults.is_empty() {
        labels.push(("builtin_defaults", setup.defaults.join("; ")));
    }
    if let Some(m) = config.materials_label() {
        labels.push(("region_materials", m));
    }
    if !setup.mesh_notes.is_empty() {
        labels.push((
            "mesh_notes",
            setup.mesh_notes.join("; ").replace(['\n', '\r'], " "),
        ));
    }
    if req.method != crate::fe::Method::Harmonic {
        labels.push(("sectors", config.sectors.to_string()));
    }
    labels.push(("solver", config.solver_label()));
    labels
}

/// The FE mobility of one pressure with one pre-stress method: the
/// mobility, the state's description and largest displacement, the static
/// solve's and the whole computation's wall time, and the CSV text.
struct FeRun {
    mobility: Vec<Complex64>,
    prestress: String,
    max_displacement_m: f64,
    prestress_seconds: f64,
    seconds: f64,
    csv: String,
}

fn fe_run(
    req: &StudyRequest,
    setup: &Setup,
    pressure_pa: f64,
    method: PrestressMethod,
) -> Result<FeRun> {
    let mut config = setup.config.clone();
    config.pressure_pa = pressure_pa;
    config.prestress.method = method;
    let started = Instant::now();
    let state = config.prestress_state(&setup.mesh)?;
    let prestress_seconds = started.elapsed().as_secs_f64();
    let resp = compute_with(
        &config,
        &setup.mesh,
        req.method,
        &req.frequency_hz,
        state.as_ref(),
    )?;
    let seconds = started.elapsed().as_secs_f64();
    let mobility = resp.mobility(0);
    let frf = Frf::new(
        req.frequency_hz.clone(),
        mobility.clone(),
        Quantity::Mobility,
    )?;
    let mut csv = String::from("# response: driving point (tread centre, θ = 0)\n");
    for (k, v) in provenance(req, setup, &config, state.as_ref(), resp.harmonics) {
        let _ = writeln!(csv, "# {k}: {v}");
    }
    csv.push_str(&crate::io::csv::to_canonical_string(&frf));
    Ok(FeRun {
        mobility,
        prestress: state
            .as_ref()
            .map(PrestressState::describe)
            .unwrap_or_else(|| "none (0 Pa)".into()),
        max_displacement_m: state.as_ref().map_or(0.0, |s| s.max_displacement_m()),
        prestress_seconds,
        seconds,
        csv,
    })
}

/// The study's pre-stress method (the request's, else the tyre file's `[fe]`).
fn study_prestress(setup: &Setup) -> PrestressMethod {
    setup.config.prestress.method
}

/// The tyre description at `pressure_pa` for every model of the study:
/// `[rig] pressure_pa` and the ring's and beam's `pressure_pa`
/// ([`tyre_at_pressure`]), the latter 0 without [`StudyRequest::model_pressure`].
fn tyre_for(req: &StudyRequest, pressure_pa: f64) -> TyreDescription {
    let mut t = req.models.iter().fold(req.tyre.clone(), |t, &k| {
        tyre_at_pressure(&t, k, pressure_pa)
    });
    if !req.model_pressure {
        for k in [ModelKind::Ring, ModelKind::Timoshenko] {
            if req.models.contains(&k) {
                t.set_number(k.name(), crate::params::keys::PRESSURE_PA, 0.0);
            }
        }
    }
    t
}

/// Whether an error is a cancellation (which stops the study).
fn is_cancel(e: &Error) -> bool {
    matches!(e, Error::Fe(FeError::Cancelled))
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        format!("internal error: {s}")
    } else if let Some(s) = p.downcast_ref::<String>() {
        format!("internal error: {s}")
    } else {
        "internal error: unknown panic".into()
    }
}

/// One pressure: the FE mobility and its file, then the fit session on
/// that file and its report (all of it when `full_report`, else
/// `fit.json`). FE and fit failures are the point's status and error; a
/// cancellation is the function's error.
fn pressure_point(
    req: &StudyRequest,
    setup: &Setup,
    bar: f64,
    full_report: bool,
    report: &dyn Fn(Stage),
) -> Result<PressurePoint> {
    let dir_name = pressure_label(bar);
    let dir = req.out.join(&dir_name);
    let mut point = PressurePoint {
        pressure_bar: bar,
        pressure_pa: bar * PA_PER_BAR,
        output_dir: dir_name.clone(),
        status: PointStatus::FeFailed,
        error: None,
        fe_file: None,
        report_file: None,
        prestress: None,
        max_static_displacement_m: None,
        prestress_seconds: 0.0,
        fe_seconds: 0.0,
        fit_seconds: 0.0,
        estimates: Default::default(),
        mobility: None,
        fit: None,
    };
    let fe = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        fe_run(req, setup, point.pressure_pa, study_prestress(setup))
    }));
    let fe = match fe {
        Ok(Ok(r)) => r,
        Ok(Err(e)) if is_cancel(&e) => return Err(e),
        Ok(Err(e)) => {
            point.error = Some(format!("FE: {e}"));
            report(Stage::Fe);
            return Ok(point);
        }
        Err(p) => {
            point.error = Some(format!("FE: {}", panic_text(p)));
            report(Stage::Fe);
            return Ok(point);
        }
    };
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let csv_path = dir.join("fe.csv");
    write_atomic(&csv_path, fe.csv.as_bytes())?;
    point.fe_file = Some(format!("{dir_name}/fe.csv"));
    point.prestress = Some(fe.prestress);
    point.max_static_displacement_m = Some(fe.max_displacement_m);
    point.prestress_seconds = fe.prestress_seconds;
    point.fe_seconds = fe.seconds;
    point.mobility = Some(fe.mobility);
    report(Stage::Fe);

    let started = Instant::now();
    let fit = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| -> Result<FitResult> {
        let fit = FitRequest::file(&csv_path)
            .tyre(tyre_for(req, point.pressure_pa))
            .models(Models::List(req.models.clone()))
            .options(req.fit.clone())
            .run()?;
        if full_report {
            fit.write_report(&dir)?;
        } else {
            write_atomic(&dir.join("fit.json"), fit.to_json().as_bytes())?;
        }
        Ok(fit)
    }));
    point.fit_seconds = started.elapsed().as_secs_f64();
    match fit {
        Ok(Ok(fit)) => {
            let mut errors: Vec<String> = fit
                .skipped
                .iter()
                .map(|s| format!("{}: {}", s.model, s.reason))
                .collect();
            for u in fit.unconverged() {
                errors.push(format!(
                    "{}: the optimiser did not converge ({}; {} iterations)",
                    u.model, u.reason, u.iterations
                ));
            }
            for f in &fit.fits {
                if let Some(e) = &f.outcome.estimate {
                    let p: Parameters = e
                        .parameters
                        .iter()
                        .filter(|(k, _)| f.outcome.free.contains(k))
                        .map(|(k, v)| (k.clone(), *v))
                        .collect();
                    point
                        .estimates
                        .insert(f.outcome.model.name().to_string(), p);
                }
            }
            point.status = if errors.is_empty() {
                PointStatus::Ok
            } else {
                PointStatus::FitFailed
            };
            point.error = (!errors.is_empty()).then(|| errors.join("; "));
            point.fit = Some(fit);
            if full_report {
                point.report_file = Some(format!("{dir_name}/report.html"));
            }
        }
        Ok(Err(e)) => {
            point.status = PointStatus::FitFailed;
            point.error = Some(format!("fit: {e}"));
        }
        Err(p) => {
            point.status = PointStatus::FitFailed;
            point.error = Some(format!("fit: {}", panic_text(p)));
        }
    }
    report(Stage::Fitted);
    Ok(point)
}

/// The batch entry of a point (for the batch's rows).
fn entry_of(point: &PressurePoint) -> BatchEntry {
    BatchEntry {
        label: point.output_dir.clone(),
        dir: point.output_dir.clone(),
        origin: point.output_dir.clone(),
        path: point.fe_file.clone().unwrap_or_default().into(),
        file: point.fe_file.clone().unwrap_or_default(),
        pressure_bar: point.pressure_bar,
        error: None,
    }
}

/// The batch row of `kind` at `point`: the fitted values (or the error).
fn fitted_row_of(point: &PressurePoint, kind: ModelKind) -> BatchRow {
    let entry = entry_of(point);
    let mut row = empty_row(&entry, kind);
    let Some(fit) = &point.fit else {
        row.error = point.error.clone();
        return row;
    };
    if let Some(s) = fit.skipped.iter().find(|s| s.model == kind) {
        row.error = Some(s.reason.clone());
        return row;
    }
    let mut one = fit.clone();
    one.fits.retain(|f| f.outcome.model == kind);
    fitted_row(row, &entry, &one)
}

/// The row of the procedure estimate of `kind` at `point` (status `ok` when
/// the fit produced one).
fn estimate_row_of(point: &PressurePoint, kind: ModelKind) -> BatchRow {
    let entry = entry_of(point);
    let mut row = empty_row(&entry, kind);
    match point.estimates.get(kind.name()) {
        Some(p) => {
            row.status = BatchStatus::Ok;
            row.parameters = p.clone();
            row.free = p.keys().cloned().collect();
            row.output_dir = Some(point.output_dir.clone());
        }
        None => {
            row.error = Some(
                point
                    .error
                    .clone()
                    .unwrap_or_else(|| "the fit gave no procedure estimate".into()),
            );
        }
    }
    row
}

/// The per-model series: the batch summaries of the fitted values and of
/// the procedure estimates over the points.
fn model_series(req: &StudyRequest, points: &[PressurePoint]) -> Vec<ModelSeries> {
    let tyre = Some(req.tyre.label());
    req.models
        .iter()
        .map(|&kind| ModelSeries {
            model: kind,
            fitted: summarize(
                kind,
                tyre.clone(),
                points.iter().map(|p| fitted_row_of(p, kind)).collect(),
            ),
            estimate: summarize(
                kind,
                tyre.clone(),
                points.iter().map(|p| estimate_row_of(p, kind)).collect(),
            ),
        })
        .collect()
}

/// The point nearest `reference_bar` among those with an FE mobility.
fn reference_index(points: &[PressurePoint], reference_bar: f64) -> Option<usize> {
    points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.mobility.is_some())
        .min_by(|a, b| {
            (a.1.pressure_bar - reference_bar)
                .abs()
                .total_cmp(&(b.1.pressure_bar - reference_bar).abs())
        })
        .map(|(i, _)| i)
}

/// rms and max of `b − a` in dB over the lines with `lo ≤ f ≤ hi`.
fn level_difference(f: &[f64], a: &[Complex64], b: &[Complex64], lo: f64, hi: f64) -> (f64, f64) {
    let d: Vec<f64> = f
        .iter()
        .zip(a.iter().zip(b))
        .filter(|(f, _)| **f >= lo && **f <= hi)
        .map(|(_, (a, b))| level_db(*b) - level_db(*a))
        .filter(|d| d.is_finite())
        .collect();
    if d.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    (rms, d.iter().fold(0.0, |m: f64, x| m.max(x.abs())))
}

/// The mobility with the other pre-stress method at the reference point,
/// written beside the study's, and the level difference.
fn compare_prestress(
    req: &StudyRequest,
    setup: &Setup,
    point: &PressurePoint,
) -> Result<Option<PrestressComparison>> {
    let Some(y) = &point.mobility else {
        return Ok(None);
    };
    if point.pressure_pa == 0.0 {
        return Ok(None);
    }
    let method = study_prestress(setup);
    let other = match method {
        PrestressMethod::Linear => PrestressMethod::Nonlinear,
        PrestressMethod::Nonlinear => PrestressMethod::Linear,
    };
    let run = fe_run(req, setup, point.pressure_pa, other)?;
    let name = format!("fe_{}.csv", other.name());
    write_atomic(
        &req.out.join(&point.output_dir).join(&name),
        run.csv.as_bytes(),
    )?;
    let f = &req.frequency_hz;
    let (rms, max) = level_difference(f, y, &run.mobility, 0.0, f64::INFINITY);
    let (low, _) = level_difference(f, y, &run.mobility, 0.0, 300.0);
    let (high, _) = level_difference(f, y, &run.mobility, 1000.0, f64::INFINITY);
    Ok(Some(PrestressComparison {
        pressure_bar: point.pressure_bar,
        method: method.name().into(),
        other: other.name().into(),
        other_file: format!("{}/{name}", point.output_dir),
        rms_db: rms,
        max_abs_db: max,
        rms_below_300_hz_db: low,
        rms_above_1_khz_db: high,
        other_prestress: run.prestress,
    }))
}

/// The tyre description's `name`, when it has one.
fn tyre_name(tyre: &TyreDescription) -> Option<String> {
    match tyre.raw_section("name") {
        Some(serde_json::Value::String(s)) => Some(s.clone()),
        _ => None,
    }
}

/// Run a study (see the module documentation). Errors: the request is
/// invalid ([`StudyRequest::check`]), the output directory is unusable,
/// the FE model or a model cannot be set up from the tyre file, the study
/// was cancelled, or an output cannot be written. A pressure whose FE or
/// fit fails is not an error: it is a point with its status and error
/// (count them in [`StudyResult::failed`]).
pub fn run(req: &StudyRequest, progress: &Progress<'_>) -> Result<StudyResult> {
    req.check()?;
    check_out_dir(&req.out)?;
    let setup = setup(req)?;
    std::fs::create_dir_all(&req.out).map_err(|e| Error::io(&req.out, e))?;
    let mut pressures = req.pressures_bar.clone();
    pressures.sort_by(f64::total_cmp);
    let total = pressures.len();
    // the reference pressure as asked: its report is always complete
    let wanted_reference = pressures.iter().copied().min_by(|a, b| {
        (a - req.reference_bar)
            .abs()
            .total_cmp(&(b - req.reference_bar).abs())
    });
    let mut points = Vec::with_capacity(total);
    let mut full_reports = Vec::with_capacity(total);
    for (i, &bar) in pressures.iter().enumerate() {
        req.cancel.check()?;
        let full = req.fit_reports || Some(bar) == wanted_reference;
        let report = |stage: Stage| {
            progress(&StudyProgress {
                done: i + usize::from(stage == Stage::Fitted),
                total,
                pressure_bar: bar,
                stage,
            })
        };
        let point = pressure_point(req, &setup, bar, full, &report)?;
        if point.status == PointStatus::FeFailed {
            // a pressure that never reaches its fits is finished all the same
            report(Stage::Fitted);
        }
        points.push(point);
        full_reports.push(full);
    }
    let mut notes: Vec<String> = setup.mesh_notes.clone();
    let reference = reference_index(&points, req.reference_bar);
    if let Some(r) = reference {
        let p = &mut points[r];
        if p.pressure_bar != req.reference_bar {
            notes.push(format!(
                "reference pressure {} bar: not computed (or its FE failed); the nearest computed one, {} bar, is used",
                req.reference_bar, p.pressure_bar
            ));
        }
        if !full_reports[r] {
            if let Some(fit) = &p.fit {
                fit.write_report(&req.out.join(&p.output_dir))?;
                p.report_file = Some(format!("{}/report.html", p.output_dir));
            }
        }
    } else {
        notes.push("no pressure's FE mobility was computed: nothing to compare".into());
    }
    let prestress_comparison = match (req.compare_prestress, reference) {
        (true, Some(r)) if points[r].pressure_pa > 0.0 => {
            let c = compare_prestress(req, &setup, &points[r]);
            progress(&StudyProgress {
                done: total,
                total,
                pressure_bar: points[r].pressure_bar,
                stage: Stage::Comparison,
            });
            match c {
                Ok(c) => c,
                Err(e) if is_cancel(&e) => return Err(e),
                Err(e) => {
                    notes.push(format!("pre-stress comparison failed: {e}"));
                    None
                }
            }
        }
        (true, _) => {
            notes.push("pre-stress comparison: no inflated reference pressure".into());
            None
        }
        _ => None,
    };
    let best_by_band = reference
        .and_then(|r| points[r].fit.as_ref())
        .map(|f| f.best_by_band.clone())
        .unwrap_or_default();
    let failed = points
        .iter()
        .filter(|p| p.status != PointStatus::Ok)
        .count();
    let f = &req.frequency_hz;
    let result = StudyResult {
        schema: STUDY_SCHEMA.into(),
        tool: ToolInfo::default(),
        tyre: req.tyre.label(),
        tyre_name: tyre_name(&req.tyre),
        method: req.method.name().into(),
        sectors: (req.method != crate::fe::Method::Harmonic).then_some(setup.config.sectors),
        tread: if req.grooved { "grooved" } else { "smooth" }.into(),
        prestress: study_prestress(&setup).name().into(),
        model_pressure: req.model_pressure,
        frequency_hz: (f[0], f[f.len() - 1], f.len()),
        elements: setup.mesh.elements.len(),
        reference_bar: reference.map(|r| points[r].pressure_bar),
        models: model_series(req, &points),
        points,
        best_by_band,
        prestress_comparison,
        paper: if req.grooved {
            super::PAPER_GROOVED
        } else {
            super::PAPER_SMOOTH
        },
        failed,
        notes,
    };
    super::write_outputs(&req.out, &result, f)?;
    Ok(result)
}
