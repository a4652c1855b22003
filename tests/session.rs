//! The fit session is the one entry point: a library caller gets exactly
//! what the command line writes (the same `fit.json`, byte for byte), the
//! loader's notes, the `given` list and the poor-fit note whichever function
//! it calls, and non-convergence as typed data.

use std::path::{Path, PathBuf};
use std::process::Command;

use tyrefit::error::Error;
use tyrefit::io::LoadOptions;
use tyrefit::session::{FitRequest, Models, SessionStatus};
use tyrefit::{FitOptions, ModelKind, Quantity, TyreDescription};

fn root(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

const MEAS: &str = "measurements/ring_2.0bar_synthetic.csv";
const TYRE: &str = "measurements/165-70R13.toml";

/// `tyrefit fit ARGS --json OUT` from the repository root; the JSON text.
fn cli_json(args: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fit.json");
    let status = Command::new(env!("CARGO_BIN_EXE_tyrefit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("fit")
        .args(args)
        .arg("--json")
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    std::fs::read_to_string(out).unwrap()
}

#[test]
fn library_session_writes_what_the_command_line_writes() {
    let tyre = TyreDescription::load(Path::new(TYRE)).unwrap();
    // every model, relative paths as the command line has them
    let all = FitRequest::file(MEAS)
        .tyre(tyre.clone())
        .models(Models::All)
        .run()
        .unwrap();
    assert_eq!(
        format!("{}\n", all.to_json()),
        cli_json(&["--model", "all", "--tyre", TYRE, MEAS])
    );
    assert_eq!(all.fits.len(), 4);
    assert!(all.skipped.is_empty());
    assert!(!all.best_by_band.is_empty());
    assert_eq!(all.status(), SessionStatus::Converged);
    // one model
    let ring = FitRequest::file(MEAS)
        .tyre(tyre)
        .model(ModelKind::Ring)
        .run()
        .unwrap();
    assert_eq!(
        format!("{}\n", ring.to_json()),
        cli_json(&["--model", "ring", "--tyre", TYRE, MEAS])
    );
    let kr = ring.fits[0].outcome.parameters["kr_n_m2"];
    assert!((kr / 1.244e6 - 1.0).abs() < 1e-2, "{kr}");
}

#[test]
fn every_fit_function_gives_the_given_list_and_the_loader_notes() {
    let tyre = TyreDescription::load(&root(TYRE)).unwrap();
    let frf = tyrefit::io::load(&root(MEAS), None, &LoadOptions::default()).unwrap();
    let direct = tyrefit::identify::ring::fit(Some(&frf), &tyre, &FitOptions::default()).unwrap();
    let generic =
        tyrefit::identify::fit(ModelKind::Ring, Some(&frf), &tyre, &FitOptions::default()).unwrap();
    // the [ring] section's values not fitted are `given`, for either caller
    assert!(
        direct.given.iter().any(|k| k == "radius_m"),
        "{:?}",
        direct.given
    );
    assert_eq!(direct.given, generic.given);
    assert_eq!(direct.notes, generic.notes);
    // a loader warning (here: a quantity that overrides the file's unit)
    // is the first note of the session's fit
    let read_as = LoadOptions {
        quantity: Some(Quantity::Mobility),
        unit: Some("mm/(N s)".into()),
    };
    let r = FitRequest::file(root(MEAS))
        .load_options(read_as)
        .tyre(tyre)
        .run()
        .unwrap();
    let notes = &r.fits[0].outcome.notes;
    assert!(
        notes[0].starts_with("input: ") && notes[0].contains("mm/(N s)"),
        "{notes:?}"
    );
    assert_eq!(&r.fits[0].document.notes, notes);
}

#[test]
fn non_convergence_is_a_status_and_an_error_on_request() {
    // wrong orders leave the ring's refinement at its iteration limit
    let r = FitRequest::file(root(MEAS))
        .tyre_file(root(TYRE))
        .unwrap()
        .options(FitOptions {
            orders: Some(vec![2, 1]),
            ..FitOptions::default()
        })
        .run()
        .unwrap();
    let SessionStatus::NotConverged(bad) = r.status() else {
        panic!("converged with wrong orders");
    };
    assert_eq!(bad[0].model, ModelKind::Ring);
    assert!(bad[0].iterations > 0);
    match r.require_converged() {
        Err(Error::NotConverged { input, fits }) => {
            assert_eq!(fits, bad);
            assert!(input.unwrap().ends_with("ring_2.0bar_synthetic.csv"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn errors_carry_their_data() {
    // too few resonances for the free set: found, needed, band
    let e = FitRequest::file(root(MEAS))
        .tyre_file(root(TYRE))
        .unwrap()
        .options(FitOptions {
            free: Some(
                [
                    "kr_n_m2",
                    "ktheta_n_m2",
                    "ei_n_m2",
                    "ea_n",
                    "mass_per_length_kg_m",
                    "eta_r",
                ]
                .map(String::from)
                .to_vec(),
            ),
            band_hz: Some((20.0, 150.0)),
            ..FitOptions::default()
        })
        .run()
        .unwrap_err();
    match &e {
        Error::TooFewResonances {
            model,
            found,
            needed,
            band_hz,
            input,
        } => {
            assert_eq!(*model, ModelKind::Ring);
            assert!(found < needed, "{e}");
            assert_eq!(*needed, 6);
            assert_eq!(*band_hz, (20.0, 150.0));
            assert!(input
                .as_deref()
                .unwrap()
                .ends_with("ring_2.0bar_synthetic.csv"));
        }
        other => panic!("{other:?}"),
    }
    // no flag in the library's text
    assert!(!e.to_string().contains("--"), "{e}");
    // a parameter the plate needs and an empty tyre description lacks
    let e = FitRequest::file(root(MEAS))
        .model(ModelKind::Plate)
        .run()
        .unwrap_err();
    assert!(
        matches!(&e, Error::NotInTyre { model: ModelKind::Plate, key, .. } if key == "lx_m"),
        "{e:?}"
    );
    // an invalid option, in the library's terms
    let e = FitRequest::file(root(MEAS))
        .options(FitOptions {
            prominence_db: f64::NAN,
            ..FitOptions::default()
        })
        .run()
        .unwrap_err();
    assert!(
        matches!(
            e,
            Error::InvalidOption {
                option: "prominence_db",
                ..
            }
        ),
        "{e:?}"
    );
}
