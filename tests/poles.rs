//! Pole estimation (`docs/poles.md §7`): LSCF + stabilisation + selection +
//! LSFD against FRFs with known poles (viscous and hysteretic, two modes
//! 0.5 % apart, 2 % noise), the ring model's modes, the measured beam against
//! sdypy-EMA, and identities (LSFD of an exactly rational FRF, independence of
//! the quantity, the two root solvers agreeing).

use std::f64::consts::PI;
use std::path::Path;

use assert_cmd::Command;
use num_complex::Complex64;
use tyrefit::identify::poles::{estimate, lsfd, PoleEstimate, PoleSettings, RootSolver};
use tyrefit::io::{load_all, LoadOptions};
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};
use tyrefit::{Frf, Quantity};

const BEAM: &str = "measurements/pyuff_hist_measurement_uff58_frf.uff";

/// splitmix64 + Box–Muller: seeded standard normal numbers.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        z ^= z >> 31;
        ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * PI * v).cos()
    }
}

/// Multiply every value by `1 + ε`, ε complex normal with an rms of `level`.
fn with_noise(values: &mut [Complex64], level: f64, seed: u64) {
    let mut g = Normal(seed);
    let s = level / 2f64.sqrt();
    for v in values {
        *v *= Complex64::new(1.0 + s * g.sample(), s * g.sample());
    }
}

/// Natural frequencies (Hz), damping ratios and modal participations
/// `A[o][m]` of the synthetic structure: six modes, two of them 0.5 % apart,
/// seen by three FRFs with different mode shapes.
const F_HZ: [f64; 6] = [40.0, 95.0, 180.0, 180.9, 260.0, 350.0];
const ZETA: [f64; 6] = [0.010, 0.020, 0.004, 0.004, 0.015, 0.010];
const SHAPES: [[f64; 6]; 3] = [
    [1.0, 0.8, 1.0, 0.7, 0.6, 0.9],
    [0.7, -0.9, 0.5, -1.0, 0.8, -0.6],
    [-0.5, 0.6, -0.9, 0.4, -1.0, 0.7],
];

fn grid() -> Vec<f64> {
    (0..=3900).map(|i| 10.0 + 0.1 * i as f64).collect()
}

/// Mobility `Y = iω Σ_m A_m / D_m(ω)` with viscous `D = ω_m² − ω² + 2iζω_mω`
/// or hysteretic `D = ω_m²(1 + 2iζ) − ω²` damping.
fn synthetic(hysteretic: bool, noise: Option<u64>) -> Vec<Frf> {
    let f = grid();
    SHAPES
        .iter()
        .enumerate()
        .map(|(o, shape)| {
            let mut v: Vec<Complex64> = f
                .iter()
                .map(|&fk| {
                    let w = 2.0 * PI * fk;
                    let h: Complex64 = (0..6)
                        .map(|m| {
                            let wm = 2.0 * PI * F_HZ[m];
                            let d = if hysteretic {
                                Complex64::new(wm * wm - w * w, wm * wm * 2.0 * ZETA[m])
                            } else {
                                Complex64::new(wm * wm - w * w, 2.0 * ZETA[m] * wm * w)
                            };
                            shape[m] * 1e-3 / d
                        })
                        .sum();
                    Complex64::new(0.0, w) * h
                })
                .collect();
            if let Some(seed) = noise {
                with_noise(&mut v, 0.02, seed + o as u64);
            }
            Frf::new(f.clone(), v, Quantity::Mobility).unwrap()
        })
        .collect()
}

/// The exact poles `(f_n = |s|/2π, ζ = −Re s/|s|)` of the synthetic modes.
fn exact_poles(hysteretic: bool) -> Vec<(f64, f64)> {
    (0..6)
        .map(|m| {
            let wm = 2.0 * PI * F_HZ[m];
            let s = if hysteretic {
                // ω² = ω_m²(1 + iη), s = iω
                Complex64::new(0.0, 1.0) * wm * Complex64::new(1.0, 2.0 * ZETA[m]).sqrt()
            } else {
                Complex64::new(-ZETA[m] * wm, wm * (1.0 - ZETA[m] * ZETA[m]).sqrt())
            };
            (s.norm() / (2.0 * PI), -s.re / s.norm())
        })
        .collect()
}

/// For every expected `(f, ζ)`: the nearest estimated mode's relative errors.
fn errors(est: &PoleEstimate, expected: &[(f64, f64)]) -> Vec<(f64, f64)> {
    expected
        .iter()
        .map(|&(f, z)| {
            let m = est
                .modes
                .iter()
                .min_by(|a, b| {
                    (a.frequency_hz - f)
                        .abs()
                        .total_cmp(&(b.frequency_hz - f).abs())
                })
                .expect("at least one mode");
            ((m.frequency_hz - f) / f, (m.damping_ratio - z) / z)
        })
        .collect()
}

fn settings(max_order: usize) -> PoleSettings {
    PoleSettings {
        max_order,
        ..PoleSettings::default()
    }
}

fn check_synthetic(hysteretic: bool, seed: u64) {
    let est = estimate(&synthetic(hysteretic, Some(seed)), &settings(60)).unwrap();
    let exact = exact_poles(hysteretic);
    let err = errors(&est, &exact);
    for ((f, z), (ef, ez)) in exact.iter().zip(&err) {
        eprintln!(
            "hysteretic {hysteretic}, seed {seed}: {f:.3} Hz ζ {z:.4}: df/f {ef:.2e} dζ/ζ {ez:.3}"
        );
    }
    for ((f, z), (ef, ez)) in exact.iter().zip(&err) {
        assert!(
            ef.abs() < 1e-3 && ez.abs() < 0.05,
            "hysteretic {hysteretic}, seed {seed}: mode {f:.2} Hz ζ {z:.4}: frequency error {ef:.2e}, damping error {ez:.3} ({:#?})",
            est.modes
        );
    }
    // the two close modes are two modes, and nothing else is found
    assert_eq!(est.modes.len(), 6, "{:#?}", est.modes);
    let worst_f = err.iter().map(|e| e.0.abs()).fold(0.0, f64::max);
    let worst_z = err.iter().map(|e| e.1.abs()).fold(0.0, f64::max);
    eprintln!("hysteretic {hysteretic}, seed {seed}: worst |df/f| {worst_f:.2e}, worst |dζ/ζ| {worst_z:.3}");
}

#[test]
fn viscous_modes_with_noise_and_a_close_pair() {
    for seed in [1, 2] {
        check_synthetic(false, seed);
    }
}

#[test]
fn hysteretic_modes_with_noise_and_a_close_pair() {
    for seed in [3, 4] {
        check_synthetic(true, seed);
    }
}

fn ring_parameters() -> Parameters {
    [
        ("radius_m", 0.275),
        ("width_m", 0.165),
        ("mass_per_length_kg_m", 1.815),
        ("ea_n", 1.32e5),
        ("ei_n_m2", 1.1),
        ("pressure_pa", 2e5),
        ("kr_n_m2", 1.244e6),
        ("ktheta_n_m2", 9.455e5),
        ("eta_r", 0.04),
        ("eta_theta", 0.02),
        ("eta_belt", 0.03),
    ]
    .iter()
    .map(|(k, v)| (k.to_string(), *v))
    .collect()
}

#[test]
fn ring_model_radial_modes_and_modal_loss_factors() {
    let model = RingModel::from_parameters(&ring_parameters(), &ModelOptions::default()).unwrap();
    let f: Vec<f64> = (0..=1400).map(|i| 50.0 + 0.25 * i as f64).collect();
    let y = model.mobility(&f);
    let frf = Frf::new(f, y, Quantity::Mobility).unwrap();
    let mut radial: Vec<_> = model
        .modes(12)
        .into_iter()
        .filter(|m| m.radial_share.unwrap_or(0.0) > 0.5)
        .collect();
    radial.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));
    let radial = &radial[..6];
    let est = estimate(&[frf], &settings(60)).unwrap();
    for m in radial {
        let eta = m.loss_factor.expect("the ring's modes carry loss factors");
        let got = est
            .modes
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - m.frequency_hz)
                    .abs()
                    .total_cmp(&(b.frequency_hz - m.frequency_hz).abs())
            })
            .unwrap();
        let ef = (got.frequency_hz - m.frequency_hz) / m.frequency_hz;
        let ee = (got.loss_factor - eta) / eta;
        eprintln!(
            "ring n = {} {}: {:.3} Hz η {:.4} → {:.3} Hz η {:.4} (df/f {ef:.2e}, dη/η {ee:.3}); hysteretic {:.4} Hz η {:.5}",
            m.order,
            m.branch.as_deref().unwrap_or(""),
            m.frequency_hz,
            eta,
            got.frequency_hz,
            got.loss_factor,
            got.hysteretic_frequency_hz,
            got.hysteretic_loss_factor
        );
        assert!(
            ef.abs() < 5e-3 && ee.abs() < 0.10,
            "ring mode n = {} at {:.3} Hz (η {eta:.4}): got {:.3} Hz, η {:.4}",
            m.order,
            m.frequency_hz,
            got.frequency_hz,
            got.loss_factor
        );
        // The ring's damping is hysteretic: its root is ω² = ω_n²(1 + iη) to
        // first order in η, so |s| = ω_n (1 + η²)^¼ sits above ω_n by η²/4
        // (3e-4 here) while the pole's hysteretic reading gives ω_n and η.
        let eh = (got.hysteretic_frequency_hz - m.frequency_hz) / m.frequency_hz;
        let ehη = (got.hysteretic_loss_factor - eta) / eta;
        assert!(
            eh.abs() < 5e-5 && ehη.abs() < 0.01,
            "ring mode n = {}: hysteretic reading {:.4} Hz η {:.5} against {:.4} Hz η {eta:.5}",
            m.order,
            got.hysteretic_frequency_hz,
            got.hysteretic_loss_factor,
            m.frequency_hz
        );
    }
}

fn beam() -> Vec<Frf> {
    load_all(Path::new(BEAM), &LoadOptions::default()).unwrap()
}

fn beam_settings(roots: RootSolver) -> PoleSettings {
    PoleSettings {
        band_hz: Some((10.0, 999.0)),
        max_order: 120,
        roots,
        ..PoleSettings::default()
    }
}

#[test]
fn measured_beam_matches_sdypy_ema() {
    let text = std::fs::read_to_string("tests/data/sdypy_beam_poles.json").unwrap();
    let reference: serde_json::Value = serde_json::from_str(&text).unwrap();
    let expected: Vec<(f64, f64)> = reference["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["frequency_hz"].as_f64().unwrap(),
                m["damping_ratio"].as_f64().unwrap(),
            )
        })
        .collect();
    assert!(expected.len() >= 6);
    let est = estimate(&beam(), &beam_settings(RootSolver::Aberth)).unwrap();
    for ((f, z), (ef, ez)) in expected.iter().zip(errors(&est, &expected)) {
        eprintln!("beam {f:.4} Hz ζ {z:.3e}: df/f {ef:.2e}, dζ/ζ {ez:.3}");
        assert!(
            ef.abs() < 5e-4 && ez.abs() < 0.20,
            "sdypy mode {f:.4} Hz ζ {z:.3e}: frequency error {ef:.2e}, damping error {ez:.3}"
        );
    }
    // Modal constants in the same (receptance) convention as sdypy's LSFD
    // with frf_form="accelerance": the strong ones agree within 10 % (the
    // fits weight the lines differently: mobility here, accelerance there).
    for m in reference["modes"].as_array().unwrap() {
        let f = m["frequency_hz"].as_f64().unwrap();
        let got = est
            .modes
            .iter()
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .unwrap();
        let want: Vec<f64> = m["modal_constants_abs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let largest = want.iter().copied().fold(0.0, f64::max);
        for (o, (r, w)) in got.modal_constants.iter().zip(&want).enumerate() {
            if *w > 0.2 * largest {
                let e = (r.norm() - w) / w;
                eprintln!(
                    "beam {f:.1} Hz FRF {o}: |r| {:.4e} against {w:.4e} ({e:+.3})",
                    r.norm()
                );
                assert!(
                    e.abs() < 0.10,
                    "mode {f:.1} Hz FRF {o}: |r| {} against {w}",
                    r.norm()
                );
            }
        }
    }
}

#[test]
fn aberth_and_companion_roots_agree() {
    let a = estimate(&beam(), &beam_settings(RootSolver::Aberth)).unwrap();
    let c = estimate(&beam(), &beam_settings(RootSolver::Companion)).unwrap();
    assert_eq!(a.orders.len(), c.orders.len());
    let mut compared = 0;
    for (oa, oc) in a.orders.iter().zip(&c.orders) {
        assert_eq!(oa.order, oc.order);
        for p in oa.poles.iter().filter(|p| p.is_stable()) {
            let d = oc
                .poles
                .iter()
                .map(|q| (q.pole_rad_s - p.pole_rad_s).norm() / p.pole_rad_s.norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                d < 1e-9,
                "order {}: pole {} Hz differs by {d:e}",
                oa.order,
                p.frequency_hz
            );
            compared += 1;
        }
    }
    assert!(compared > 300, "{compared} stable poles compared");
    assert_eq!(a.modes.len(), c.modes.len());
    for (x, y) in a.modes.iter().zip(&c.modes) {
        assert!((x.frequency_hz - y.frequency_hz).abs() < 1e-9 * x.frequency_hz);
        assert_eq!(x.stability_count, y.stability_count);
    }
}

#[test]
fn lsfd_reconstructs_a_rational_frf_to_rounding() {
    let f = grid();
    let poles: Vec<Complex64> = exact_poles(false)
        .iter()
        .map(|&(fz, z)| {
            let w = 2.0 * PI * fz;
            Complex64::new(-z * w, w * (1.0 - z * z).sqrt())
        })
        .collect();
    let residues: Vec<Complex64> = (0..6)
        .map(|m| Complex64::new(0.3 * m as f64 - 0.5, 1.0 + 0.1 * m as f64) * 1e-4)
        .collect();
    let (lr, ur) = (Complex64::new(-2.0, 0.3), Complex64::new(1e-7, -2e-8));
    for q in [0, 1, 2] {
        let data: Vec<Complex64> = f
            .iter()
            .map(|fk| {
                let w = 2.0 * PI * fk;
                let iw = Complex64::new(0.0, w);
                let h: Complex64 = poles
                    .iter()
                    .zip(&residues)
                    .map(|(s, r)| r / (iw - s) + r.conj() / (iw - s.conj()))
                    .sum::<Complex64>()
                    + lr / (w * w)
                    + ur;
                iw.powi(q) * h
            })
            .collect();
        let fit = lsfd::fit(&f, std::slice::from_ref(&data), q, &poles, true, true).unwrap();
        let err = lsfd::relative_error(&data, &fit.reconstructed[0]);
        assert!(
            err < 1e-12,
            "quantity power {q}: reconstruction error {err:e}"
        );
        for (got, want) in fit.modal_constants[0].iter().zip(&residues) {
            assert!((got - want).norm() < 1e-9 * want.norm(), "{got} vs {want}");
        }
        assert!((fit.lower_residual[0] - lr).norm() < 1e-8 * lr.norm());
        assert!((fit.upper_residual[0] - ur).norm() < 1e-8 * ur.norm());
    }
}

#[test]
fn poles_modal_constants_and_residuals_do_not_depend_on_the_quantity() {
    let mobility = synthetic(false, Some(7));
    let accelerance: Vec<Frf> = mobility
        .iter()
        .map(|f| f.to_quantity(Quantity::Accelerance).unwrap())
        .collect();
    let receptance: Vec<Frf> = mobility
        .iter()
        .map(|f| f.to_quantity(Quantity::Receptance).unwrap())
        .collect();
    let s = settings(40);
    let y = estimate(&mobility, &s).unwrap();
    for other in [&accelerance, &receptance] {
        let x = estimate(other, &s).unwrap();
        assert_eq!(x.modes.len(), y.modes.len());
        for (a, b) in x.modes.iter().zip(&y.modes) {
            assert!((a.frequency_hz - b.frequency_hz).abs() < 1e-10 * b.frequency_hz);
            assert!((a.damping_ratio - b.damping_ratio).abs() < 1e-8 * b.damping_ratio);
            for (ra, rb) in a.modal_constants.iter().zip(&b.modal_constants) {
                assert!((ra - rb).norm() < 1e-8 * rb.norm(), "{ra} vs {rb}");
            }
        }
        for (a, b) in x.frfs.iter().zip(&y.frfs) {
            assert!((a.lower_residual - b.lower_residual).norm() < 1e-7 * b.lower_residual.norm());
            assert!((a.upper_residual - b.upper_residual).norm() < 1e-7 * b.upper_residual.norm());
        }
        // the reconstruction is given in the file's own quantity
        for (rx, ry) in x.reconstructed.iter().zip(&y.reconstructed) {
            assert_eq!(rx.quantity(), other[0].quantity());
            let back = rx.to_quantity(Quantity::Mobility).unwrap();
            for (a, b) in back.values().iter().zip(ry.values()) {
                assert!((a - b).norm() < 1e-9 * b.norm());
            }
        }
    }
}

#[test]
fn noise_free_synthetic_is_reconstructed_closely() {
    let est = estimate(&synthetic(false, None), &settings(40)).unwrap();
    let err = errors(&est, &exact_poles(false));
    for (ef, ez) in &err {
        assert!(ef.abs() < 1e-6 && ez.abs() < 1e-4, "{err:?}");
    }
    for f in &est.frfs {
        assert!(f.relative_error < 1e-5, "{:?}", est.frfs);
    }
}

#[test]
fn bad_input_is_refused_with_a_message() {
    let mut frfs = synthetic(false, None);
    let short: Vec<f64> = grid().into_iter().take(100).collect();
    frfs[1] = Frf::new(
        short.clone(),
        vec![Complex64::new(1.0, 0.0); 100],
        Quantity::Mobility,
    )
    .unwrap();
    let e = estimate(&frfs, &settings(20)).unwrap_err().to_string();
    assert!(
        e.contains("datasets") && e.contains("different frequency grid"),
        "{e}"
    );
    let one = &synthetic(false, None)[..1];
    let e = estimate(one, &settings(21)).unwrap_err().to_string();
    assert!(e.contains("max_order") && e.contains("even"), "{e}");
    let e = estimate(
        one,
        &PoleSettings {
            band_hz: Some((100.0, 100.2)),
            ..settings(20)
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("too few"), "{e}");
    let e = estimate(
        one,
        &PoleSettings {
            band_hz: Some((100.0, 103.0)),
            ..settings(80)
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("max_order") && e.contains("too few"), "{e}");
    let e = estimate(&[], &settings(20)).unwrap_err().to_string();
    assert!(e.contains("no FRF"), "{e}");
}

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

#[test]
fn cli_json_and_report_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let json = dir.path().join("poles.json");
    tyrefit()
        .args([
            "poles",
            BEAM,
            "--band",
            "10:999",
            "--max-order",
            "60",
            "--json",
        ])
        .arg(&json)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("frequency_hz"));
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["schema"], "tyrefit.poles/1");
    let modes = doc["modes"].as_array().unwrap();
    assert!(modes.len() >= 6, "{modes:?}");
    for m in modes {
        let (z, eta) = (
            m["damping_ratio"].as_f64().unwrap(),
            m["loss_factor"].as_f64().unwrap(),
        );
        assert!((eta - 2.0 * z).abs() < 1e-15);
        assert_eq!(m["modal_constants"].as_array().unwrap().len(), 3);
    }
    assert!(
        doc.get("orders").is_none(),
        "every pole only with --all-poles"
    );
    let schema = tyrefit::report::poles::poles_schema();
    let errors = tyrefit::report::schema::validate(&schema, &doc);
    assert!(errors.is_empty(), "{errors:?}");
    for name in [
        "stabilisation.svg",
        "reconstruction.svg",
        "modes.csv",
        "poles.csv",
        "reconstruction.csv",
        "summary.txt",
        "poles.json",
    ] {
        assert!(out.join(name).is_file(), "{name} missing");
    }
    let svg = std::fs::read_to_string(out.join("stabilisation.svg")).unwrap();
    assert!(svg.starts_with("<?xml") && svg.contains("data-name=\"s: stable (all)\""));
    let csv = std::fs::read_to_string(out.join("modes.csv")).unwrap();
    assert_eq!(csv.lines().count(), modes.len() + 1);
    let full: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("poles.json")).unwrap()).unwrap();
    assert_eq!(full["orders"].as_array().unwrap().len(), 30);
    let errors = tyrefit::report::schema::validate(&schema, &full);
    assert!(errors.is_empty(), "{errors:?}");
    // the schema is not vacuous
    let mut bad = full.clone();
    bad["modes"][0]["stability_count"] = serde_json::json!(-1);
    bad["roots"] = serde_json::json!("newton");
    assert_eq!(tyrefit::report::schema::validate(&schema, &bad).len(), 2);
}

#[test]
fn cli_all_poles_to_stdout_and_dataset_choice() {
    let assert = tyrefit()
        .args([
            "poles",
            BEAM,
            "--band",
            "10:999",
            "--max-order",
            "40",
            "--datasets",
            "0,2",
            "--all-poles",
            "--json",
            "-",
        ])
        .assert()
        .success();
    let doc: serde_json::Value = serde_json::from_slice(&assert.get_output().stdout).unwrap();
    assert_eq!(doc["datasets"].as_array().unwrap().len(), 2);
    assert_eq!(doc["datasets"][1]["index"], 2);
    assert_eq!(doc["orders"].as_array().unwrap().len(), 20);
}

#[test]
fn cli_errors_name_the_problem() {
    tyrefit()
        .args(["poles", BEAM, "--datasets", "0,7"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("dataset 7 out of range"));
    tyrefit()
        .args(["poles", BEAM, "--max-order", "61"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("--max-order 61"));
    tyrefit()
        .args(["poles", BEAM, "--datasets", "x"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("not a dataset index"));
    // two FRF datasets on different grids: the error names --datasets
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two_grids.uff");
    let mut frfs = synthetic(false, None);
    frfs.truncate(2);
    frfs[1] = frfs[1].select(&(0..2000).collect::<Vec<_>>());
    tyrefit::io::uff::write_uff58(&path, &frfs).unwrap();
    tyrefit()
        .arg("poles")
        .arg(&path)
        .assert()
        .failure()
        .stderr(predicates::str::contains(
            "--datasets: FRF 1 (dataset 1) has a different frequency grid",
        ));
    tyrefit()
        .arg("poles")
        .arg(&path)
        .args(["--datasets", "1", "--max-order", "20"])
        .assert()
        .success();
    tyrefit()
        .args(["poles", "no/such/file.uff"])
        .assert()
        .failure()
        .stderr(predicates::str::contains("no/such/file.uff"));
}
