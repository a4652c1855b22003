//! `tyrefit.fe`: the finite-element mobility of a tyre, interruptible with
//! Ctrl-C between frequency lines.

use std::time::Duration;

use numpy::{AllowTypeChange, PyArrayLike1};
use pyo3::prelude::*;

use tyrefit::fe::{config::compute_with, Cancel, FeConfig, Method, PrestressMethod, Solver};
use tyrefit::frf::{parse_grid, FrfMetadata, Quantity};

use crate::frf::{floats, Frf};
use crate::{convert, error, error_msg, panic_message};

/// How often the waiting thread looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Run `work` (an FE sweep holding `cancel`) on its own thread without the
/// GIL, while this thread checks for signals: on Ctrl-C (KeyboardInterrupt)
/// or any other signal handler's exception, `cancel` is set, the sweep stops
/// before its next frequency line or harmonic, and the exception is raised.
/// (Python runs signal handlers on the main thread only, so the check must
/// happen here rather than in the sweep's worker threads.)
pub fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &Cancel,
    work: impl FnOnce() -> tyrefit::Result<T> + Send,
) -> PyResult<T> {
    std::thread::scope(|scope| {
        let waiting = std::thread::current();
        let handle = scope.spawn(move || {
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
            waiting.unpark();
            r
        });
        let mut interrupted: Option<PyErr> = None;
        while !handle.is_finished() {
            py.detach(|| std::thread::park_timeout(SIGNAL_POLL));
            if interrupted.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.cancel();
                    interrupted = Some(e);
                }
            }
        }
        let result = py.detach(|| handle.join());
        if let Some(e) = interrupted {
            return Err(e);
        }
        match result {
            Ok(Ok(r)) => r.map_err(error),
            Ok(Err(p)) | Err(p) => Err(error_msg(format!("internal error: {}", panic_message(p)))),
        }
    })
}

/// The finite-element radial mobility of a tyre, as `tyrefit fe`:
/// `frequency_hz` a grid `"LO:HI:STEP"` (default `"20:2000:4"`) or an
/// array; `receiver=True` gives the `[fe] receiver`'s transfer mobility
/// instead of the driving point's. About the inflated state at
/// `pressure_pa` (default `[fe] pressure_pa`, else `[rig]
/// pressure_pa`, else 0 = unstressed) computed `linear` or
/// `nonlinear` (default `[fe] prestress`, else nonlinear;
/// docs/prestress.md §5.1). The GIL is released; Ctrl-C stops the run
/// between frequency lines (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (
    tyre, *, method = "periodic", frequency_hz = None, sectors = None, patch_radius_m = None,
    grooved = false, solver = None, receiver = false, pressure_pa = None, prestress = None
))]
#[allow(clippy::too_many_arguments)]
pub fn fe(
    py: Python<'_>,
    tyre: &Bound<'_, PyAny>,
    method: &str,
    frequency_hz: Option<&Bound<'_, PyAny>>,
    sectors: Option<usize>,
    patch_radius_m: Option<f64>,
    grooved: bool,
    solver: Option<&str>,
    receiver: bool,
    pressure_pa: Option<f64>,
    prestress: Option<&str>,
) -> PyResult<Frf> {
    let method = match method.trim().to_ascii_lowercase().as_str() {
        "periodic" => Method::Periodic,
        "harmonic" => Method::Harmonic,
        "full" => Method::Full,
        other => {
            return Err(error_msg(format!(
                "method `{other}`: expected periodic, harmonic or full"
            )))
        }
    };
    let description = convert::tyre(Some(tyre))?;
    let mut config = FeConfig::from_tyre(&description).map_err(error)?;
    let defaults = FeConfig::builtin_defaults_used(&description).map_err(error)?;
    if let Some(n) = sectors {
        config.sectors = n;
    }
    if let Some(r) = patch_radius_m {
        if !(r.is_finite() && r > 0.0) {
            return Err(error_msg(format!("patch_radius_m {r}: must be > 0")));
        }
        config.patch_radius_m = r;
    }
    if let Some(s) = solver {
        config.solve.solver = match s.trim().to_ascii_lowercase().as_str() {
            "modal" => Solver::Modal,
            "direct" => Solver::Direct,
            other => {
                return Err(error_msg(format!(
                    "solver `{other}`: expected modal or direct"
                )))
            }
        };
    }
    if let Some(p) = pressure_pa {
        if !(p.is_finite() && p >= 0.0) {
            return Err(error_msg(format!(
                "pressure_pa {p}: must be ≥ 0 Pa (gauge pressure)"
            )));
        }
        config.pressure_pa = p;
        config.pressure_source = "pressure_pa".into();
    }
    if let Some(m) = prestress {
        let name = m.trim().to_ascii_lowercase();
        config.prestress.method = PrestressMethod::from_name(&name).ok_or_else(|| {
            error_msg(format!("prestress `{name}`: expected linear or nonlinear"))
        })?;
    }
    if receiver && config.receiver.is_none() {
        return Err(error_msg(
            "receiver: the tyre description has no receiver ([fe] receiver_theta_rad, receiver_z_m)",
        ));
    }
    let freqs: Vec<f64> = match frequency_hz.filter(|f| !f.is_none()) {
        None => parse_grid("20:2000:4").map_err(error)?,
        Some(f) => match f.extract::<String>() {
            Ok(text) => parse_grid(&text).map_err(error)?,
            Err(_) => {
                let a: PyArrayLike1<'_, f64, AllowTypeChange> = f.extract()?;
                floats(&a)
            }
        },
    };
    // the grid is checked before the sweep, not after it
    let zeros = vec![num_complex::Complex64::new(0.0, 0.0); freqs.len()];
    tyrefit::Frf::new(freqs.clone(), zeros, Quantity::Mobility)
        .map_err(|e| error_msg(format!("frequency_hz: {e}")))?;
    let cancel = Cancel::default();
    config.cancel = cancel.clone();
    let tyre_label = convert::tyre_label(Some(tyre));
    let (frf, mesh_notes) = interruptible(py, &cancel, || {
        let (mesh, notes) = config.mesh_with_notes(grooved)?;
        let started = std::time::Instant::now();
        let state = config.prestress_state(&mesh)?;
        let prestress_seconds = started.elapsed().as_secs_f64();
        let resp = compute_with(&config, &mesh, method, &freqs, state.as_ref())?;
        let seconds = started.elapsed().as_secs_f64();
        let (_, mass) = mesh.area_and_ring_mass();
        let which = usize::from(receiver);
        let mut metadata = FrfMetadata {
            format: "fe".into(),
            ..FrfMetadata::default()
        };
        let what = match (receiver, config.receiver) {
            (true, Some(r)) => format!("receiver (θ = {} rad, z = {} m)", r.theta_rad, r.z_m),
            _ => "driving point (tread centre, θ = 0)".into(),
        };
        let mut labels: Vec<(&str, String)> = vec![
            (
                "source",
                "computed by tyrefit (finite-element model)".into(),
            ),
            ("response", what),
            ("method", method.name().into()),
            ("tread", if grooved { "grooved" } else { "smooth" }.into()),
            ("elements", mesh.elements.len().to_string()),
            ("nodes_2d", mesh.node_count().to_string()),
            ("tyre_mass_kg", format!("{mass:.4}")),
            ("patch_radius_m", config.patch_radius_m.to_string()),
            ("pressure_pa", config.pressure_pa.to_string()),
            ("pressure_source", config.pressure_source.clone()),
            (
                "prestress",
                state
                    .as_ref()
                    .map_or_else(|| "none (0 Pa)".to_string(), |s| s.describe()),
            ),
            ("harmonics_summed", resp.harmonics.to_string()),
            ("compute_seconds", format!("{seconds:.2}")),
        ];
        if state.is_some() {
            labels.push(("prestress_seconds", format!("{prestress_seconds:.2}")));
        }
        if let Some(t) = &tyre_label {
            labels.push(("tyre", t.clone()));
        }
        if method != Method::Harmonic {
            labels.push(("sectors", config.sectors.to_string()));
        }
        for (k, v) in labels {
            metadata.labels.insert(k.into(), v);
        }
        let frf = tyrefit::Frf::new(freqs.clone(), resp.mobility(which), Quantity::Mobility)?
            .with_metadata(metadata);
        Ok((frf, notes))
    })?;
    let mut frf = frf;
    if prestress.is_some() && config.pressure_pa == 0.0 {
        frf.metadata_mut()
            .warnings
            .push("prestress has no effect at 0 Pa (no pre-stress)".into());
    }
    if !defaults.is_empty() {
        frf.metadata_mut().warnings.push(format!(
            "not given, the FE section uses the built-in values {}",
            defaults.join(", ")
        ));
    }
    frf.metadata_mut().warnings.extend(mesh_notes);
    Ok(Frf { inner: frf })
}
