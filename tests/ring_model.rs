//! Ring model (docs/ring.md §2): limits and identities that cannot be tuned, and the
//! independent reference values of `tests/reference/ring.json` (copied from the
//! project's shared reference set) to 1e-6 relative.

use std::f64::consts::PI;

use num_complex::Complex64;
use serde_json::Value;
use tyrefit::identify::ring::closed_form_two_resonances;
use tyrefit::model::ring::RingModel;
use tyrefit::model::{MobilityModel, ModelOptions, Parameters};

fn reference() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/ring.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn params(v: &Value) -> Parameters {
    v.as_object()
        .unwrap()
        .iter()
        .map(|(k, x)| (k.clone(), x.as_f64().unwrap()))
        .collect()
}

fn spec() -> Parameters {
    params(&reference()["natural_frequencies_static"]["parameters"])
}

fn fixed(n: usize) -> ModelOptions {
    ModelOptions {
        max_harmonic: Some(n),
        ..ModelOptions::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// The reference's truncation N (|n| ≤ N) of a case: its note's `harmonics n = -N..N`
/// (the transfer cases, N = 8000), else the file description's `n=-400..400`.
fn case_harmonics(case: &Value) -> usize {
    let r = reference();
    let text = case["note"]
        .as_str()
        .or(r["description"].as_str())
        .unwrap()
        .replace(' ', "");
    let at = text.find("n=-").expect("a truncation n=-N..N") + 3;
    let digits: String = text[at..]
        .chars()
        .take_while(char::is_ascii_digit)
        .collect();
    digits.parse().unwrap()
}

/// One forced-response case of the reference: parameters, receiver angle, frequencies
/// and mobility.
fn case_data(case: &Value) -> (Parameters, f64, Vec<f64>, Vec<Complex64>) {
    let f = case["frequency_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let y = case["mobility"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| Complex64::new(w[0].as_f64().unwrap(), w[1].as_f64().unwrap()))
        .collect();
    let theta = case["receiver_theta_rad"].as_f64().unwrap_or(0.0);
    (params(&case["parameters"]), theta, f, y)
}

/// The reference's two rotating transfer cases (receiver at θ = π/6 and 1.1 rad).
fn transfer_cases() -> Vec<Value> {
    let cases: Vec<Value> = reference()["cases"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["receiver_theta_rad"].as_f64().is_some_and(|t| t != 0.0))
        .cloned()
        .collect();
    assert_eq!(cases.len(), 2);
    cases
}

/// Every forced-response case of the reference (driving point at rest, with loss
/// factors and proportional damping, rotating; and the two rotating transfer cases,
/// receiver at θ = π/6 and 1.1 rad, where +Ω and −Ω differ by 2–3×) to 1e-6
/// relative, with the reference's truncation |n| ≤ N (plain sum; N = 400 at the
/// driving point, 8000 for the transfer cases). The default evaluation (closed form
/// at rest, Kummer-accelerated sum rotating) sums every harmonic: it must equal the
/// reference plus the reference's missing tail, which at large n is
/// `T_n ≈ R⁴ρA/(EI_c n⁴)` (EI_c = EI(1+iη_belt)(1+iωβ)), so
/// `ΔY = iω R³/(2π EI_c) Σ_{|n|>N} e^{inθ}/n⁴` (8e-6 of |Y| at 20 Hz at the driving
/// point), to 1e-6 too.
#[test]
fn reference_forced_response_all_cases() {
    let r = reference();
    let cases = r["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 5);
    for case in cases {
        let (p, theta, f, want) = case_data(case);
        let nmax = case_harmonics(case);
        assert_eq!(nmax, if theta == 0.0 { 400 } else { 8000 });
        let truncated = RingModel::from_parameters(&p, &fixed(nmax))
            .unwrap()
            .with_receiver_angle(theta)
            .mobility(&f);
        let full = RingModel::from_parameters(&p, &ModelOptions::default())
            .unwrap()
            .with_receiver_angle(theta)
            .mobility(&f);
        let lattice_tail: f64 = (nmax + 1..400_000)
            .map(|n| 2.0 * (n as f64 * theta).cos() / (n as f64).powi(4))
            .sum();
        for i in 0..f.len() {
            let err = (truncated[i] - want[i]).norm() / want[i].norm();
            assert!(
                err < 1e-6,
                "case {} at {} Hz: got {}, want {}, rel err {err:e}",
                case["name"],
                f[i],
                truncated[i],
                want[i]
            );
            let om = 2.0 * PI * f[i];
            let ei = Complex64::new(p["ei_n_m2"], 0.0)
                * Complex64::new(1.0, p["eta_belt"])
                * Complex64::new(1.0, om * p["beta_s"]);
            let tail =
                Complex64::new(0.0, om) * p["radius_m"].powi(3) * lattice_tail / (2.0 * PI * ei);
            let err = (full[i] - want[i] - tail).norm() / want[i].norm();
            assert!(
                err < 1e-6,
                "case {} at {} Hz, all harmonics: got {}, want {} + tail {tail}, rel err {err:e}",
                case["name"],
                f[i],
                full[i],
                want[i]
            );
        }
    }
}

/// Reversing the rotation (Ω → −Ω) leaves the driving-point mobility unchanged (the ±n
/// harmonics swap), so only a transfer mobility can pin the sign of the Coriolis
/// coupling: at the reference's receivers the reversed ring is 2–3× off the reference.
#[test]
fn reversing_rotation_changes_the_transfer_not_the_driving_point() {
    for case in transfer_cases() {
        let (p, theta, f, want) = case_data(&case);
        let omega = p["rotation_rad_s"];
        assert!(omega > 0.0);
        let mut q = p.clone();
        q.insert("rotation_rad_s".into(), -omega);
        let fwd = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
        let rev = RingModel::from_parameters(&q, &ModelOptions::default()).unwrap();
        // driving point: the same to rounding
        let (a, b) = (fwd.mobility(&f), rev.mobility(&f));
        for i in 0..f.len() {
            assert!((a[i] - b[i]).norm() <= 1e-12 * a[i].norm(), "{} Hz", f[i]);
        }
        // transfer: the reversed ring misses the reference by a factor
        let y = rev.with_receiver_angle(theta).mobility(&f);
        let ratios: Vec<f64> = (0..f.len())
            .map(|i| (y[i] - want[i]).norm() / want[i].norm())
            .collect();
        let worst = ratios.iter().copied().fold(0.0, f64::max);
        let off = ratios.iter().filter(|r| **r > 0.2).count();
        assert!(
            worst > 1.0 && off >= 5,
            "θ = {theta}: reversed rotation too close to the reference: {ratios:?}"
        );
    }
}

/// Bryan's effect (Bryan 1890), a classical result independent of the algebra of docs/ring.md §2: on
/// a free, inextensible ring rotating slowly at Ω, the two waves of order n split in
/// the rotating frame by `ω(n) − ω(−n) = 4nΩ/(n² + 1)` (the pattern precesses against
/// the rotation at 2Ω/(n² + 1)); n > 0 (travelling towards −θ for Ω > 0, the backward
/// wave) is the higher one. A flipped Coriolis sign flips the splitting.
#[test]
fn bryan_precession_of_a_slowly_rotating_free_ring() {
    let mut p = spec();
    for k in ["kr_n_m2", "ktheta_n_m2", "pressure_pa"] {
        p.insert(k.into(), 0.0);
    }
    p.insert("ea_n".into(), 1e12); // inextensible
    let omega = 0.05;
    p.insert("rotation_rad_s".into(), omega);
    let m = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    for n in 2..6i64 {
        let lowest_positive = |k: i64| {
            m.params
                .natural_frequencies_rad_s(k)
                .into_iter()
                .filter(|w| *w > 0.0)
                .fold(f64::INFINITY, f64::min)
        };
        let split = lowest_positive(n) - lowest_positive(-n);
        let nf = n as f64;
        let bryan = 4.0 * nf * omega / (nf * nf + 1.0);
        assert!(
            (split - bryan).abs() < 1e-3 * bryan,
            "n = {n}: splitting {split} rad/s, Bryan {bryan}"
        );
    }
}

#[test]
fn reference_static_natural_frequencies_and_shares() {
    let r = reference();
    let m = RingModel::from_parameters(&spec(), &ModelOptions::default()).unwrap();
    let modes = m.modes(10);
    for want in r["natural_frequencies_static"]["modes"].as_array().unwrap() {
        let n = want["order"].as_i64().unwrap();
        let f = want["frequency_hz"].as_f64().unwrap();
        let s = want["radial_share"].as_f64().unwrap();
        let got = modes
            .iter()
            .filter(|x| x.order == n)
            .min_by(|a, b| {
                (a.frequency_hz - f)
                    .abs()
                    .total_cmp(&(b.frequency_hz - f).abs())
            })
            .unwrap();
        assert!(rel(got.frequency_hz, f) < 1e-6, "n={n}: {got:?} vs {f}");
        let share = got.radial_share.unwrap();
        assert!(
            (share - s).abs() < 1e-6 * s.max(1.0),
            "n={n}: share {share} vs {s}"
        );
    }
    // 11 orders × 2 branches, nothing else.
    assert_eq!(modes.len(), 22);
}

#[test]
fn reference_rotating_natural_frequencies_all_real_roots() {
    let r = reference();
    let c = &r["natural_frequencies_rotating"];
    let m =
        RingModel::from_parameters(&params(&c["parameters"]), &ModelOptions::default()).unwrap();
    for want in c["modes"].as_array().unwrap() {
        let n = want["order"].as_i64().unwrap();
        let got = m.params.natural_frequencies_rad_s(n);
        let want: Vec<f64> = want["frequencies_hz"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(got.len(), want.len(), "n={n}: {got:?}");
        for (g, w) in got.iter().zip(&want) {
            assert!(
                rel(g / (2.0 * PI), *w) < 1e-6,
                "n={n}: {} Hz vs {w}",
                g / (2.0 * PI)
            );
        }
    }
}

#[test]
fn reference_two_resonance_closed_form_roots() {
    let r = reference();
    let c = &r["two_resonance_inversion"];
    let given = params(&c["given"]);
    let res: Vec<(i64, f64)> = c["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| {
            (
                x["order"].as_i64().unwrap(),
                x["frequency_hz"].as_f64().unwrap(),
            )
        })
        .collect();
    let roots = closed_form_two_resonances(&given, res[0], res[1]).unwrap();
    let want = c["roots"].as_array().unwrap();
    assert_eq!(roots.len(), want.len(), "{roots:?}");
    for w in want {
        let (kr, kt) = (
            w["kr_n_m2"].as_f64().unwrap(),
            w["ktheta_n_m2"].as_f64().unwrap(),
        );
        assert!(
            roots
                .iter()
                .any(|(a, b)| rel(*a, kr) < 1e-6 && rel(*b, kt) < 1e-6),
            "root ({kr}, {kt}) not in {roots:?}"
        );
    }
}

/// kr = kθ = p = Ω = 0: d2 d3 − d1² = 0 at n = 1 (rigid translation) and d2 = 0 at n = 0
/// (rigid rotation), so both are zero-frequency modes; and at low frequency the point
/// receptance is that of the free rigid mass, −ω² H M → 1.
#[test]
fn free_ring_rigid_body_modes() {
    let mut p = spec();
    for k in ["kr_n_m2", "ktheta_n_m2", "pressure_pa", "rotation_rad_s"] {
        p.insert(k.into(), 0.0);
    }
    let m = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    let (d1, d2, d3) = m.params.coefficients(1);
    assert!((d2 * d3 - d1 * d1).abs() <= 1e-12 * d1 * d1);
    let (_, d2_0, _) = m.params.coefficients(0);
    assert_eq!(d2_0, 0.0);
    let w1 = m.params.natural_frequencies_rad_s(1);
    assert!(w1.iter().any(|w| w.abs() < 1e-6), "{w1:?}");
    let w0 = m.params.natural_frequencies_rad_s(0);
    assert!(w0.iter().any(|w| w.abs() < 1e-6), "{w0:?}");
    let dev = |f: f64| {
        let h = m.receptance(&[f])[0];
        let om = 2.0 * PI * f;
        (-om * om * h * m.ring_mass_kg() - 1.0).norm()
    };
    // the flexible modes add O(ω²) to the rigid-mass receptance
    assert!(dev(0.01) < 1e-4, "{}", dev(0.01));
    let order = (dev(0.1) / dev(0.01)).log10();
    assert!((order - 2.0).abs() < 0.02, "deviation grows like f^{order}");
    // and the mode listing (what `tyrefit modes` prints) shows each rigid-body mode once,
    // at 0 Hz, with its branch: the rotation at n = 0 and the translation as n = 1's lower
    let listed = m.modes(3);
    let at = |n: i64, branch: &str| -> Vec<f64> {
        listed
            .iter()
            .filter(|x| x.order == n && x.branch.as_deref() == Some(branch))
            .map(|x| x.frequency_hz)
            .collect()
    };
    assert_eq!(at(0, "rotation"), vec![0.0], "{listed:?}");
    assert_eq!(at(1, "lower"), vec![0.0], "{listed:?}");
    assert_eq!(at(1, "upper").len(), 1, "{listed:?}");
    assert_eq!(at(0, "breathing").len(), 1, "{listed:?}");
    assert_eq!(listed.iter().filter(|x| x.frequency_hz == 0.0).count(), 2);
    // a flexible order has no zero root
    assert!(at(2, "lower")[0] > 0.0);
    // With the paper's printed d2 (EA/R² instead of n² EA/R²) the rotation would not be
    // a zero-frequency mode: check our d2 at n = 0 has no membrane term while d3 has.
    assert!(m.params.coefficients(0).2 > 0.0);
}

/// Rotation splits the ±n waves symmetrically: the roots for −n are minus those for n.
#[test]
fn coriolis_splitting_symmetric_in_n() {
    let mut p = spec();
    p.insert("rotation_rad_s".into(), 45.0);
    let m = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    for n in 1..8 {
        let a = m.params.natural_frequencies_rad_s(n);
        let mut b: Vec<f64> = m
            .params
            .natural_frequencies_rad_s(-n)
            .iter()
            .map(|x| -x)
            .collect();
        b.sort_by(f64::total_cmp);
        assert_eq!(a.len(), 4);
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-9 * x.abs(), "n={n}: {a:?} vs {b:?}");
        }
        // and it really splits: forward and backward positive roots differ
        let pos_a: Vec<f64> = a.iter().copied().filter(|x| *x > 0.0).collect();
        let pos_b: Vec<f64> = m
            .params
            .natural_frequencies_rad_s(-n)
            .into_iter()
            .filter(|x| *x > 0.0)
            .collect();
        assert!((pos_a[0] - pos_b[0]).abs() > 1.0, "n={n}: no splitting");
    }
}

/// Reciprocity: the transfer receptance from 0 to θ equals that from θ to 0, which for
/// the ring is H_Ω(θ) = H_−Ω(−θ) (reversing the motion with the path); at rest H(θ) = H(−θ).
/// Checked for the plain truncated sum and for the default evaluation (closed form at
/// rest, Kummer-accelerated sum rotating), at the reference's receivers too.
#[test]
fn reciprocity() {
    let mut p = params(&reference()["cases"][2]["parameters"]);
    let f = [60.0, 130.0, 210.0, 350.0];
    for options in [fixed(300), ModelOptions::default()] {
        for omega in [0.0, 60.0] {
            p.insert("rotation_rad_s".into(), omega);
            let fwd = RingModel::from_parameters(&p, &options).unwrap();
            let mut q = p.clone();
            q.insert("rotation_rad_s".into(), -omega);
            let back = RingModel::from_parameters(&q, &options).unwrap();
            for theta in [0.3, PI / 6.0, 1.1, 1.7, 2.9] {
                let a = fwd.clone().with_receiver_angle(theta).receptance(&f);
                let b = back.clone().with_receiver_angle(-theta).receptance(&f);
                for (x, y) in a.iter().zip(&b) {
                    assert!(
                        (x - y).norm() <= 1e-12 * x.norm(),
                        "{options:?} Ω={omega} θ={theta}: {x} vs {y}"
                    );
                }
            }
        }
    }
    // Rotation makes H(θ) ≠ H(−θ): the test above is not empty.
    let m = RingModel::from_parameters(&p, &fixed(300)).unwrap();
    let a = m.clone().with_receiver_angle(1.0).receptance(&[130.0])[0];
    let b = m.with_receiver_angle(-1.0).receptance(&[130.0])[0];
    assert!((a - b).norm() > 1e-3 * a.norm());
}

/// Modal superposition with mass-normalised modes equals the direct sum for proportional
/// damping (Rayleigh α, β, and uniform structural damping).
#[test]
fn modal_form_equals_direct_sum() {
    let f: Vec<f64> = (1..=120).map(|i| i as f64 * 5.0).collect();
    for (alpha, beta, eta) in [(14.4, 8e-5, 0.0), (0.0, 0.0, 0.04), (5.0, 2e-5, 0.02)] {
        let mut p = spec();
        p.insert("alpha_per_s".into(), alpha);
        p.insert("beta_s".into(), beta);
        for k in ["eta_r", "eta_theta", "eta_belt"] {
            p.insert(k.into(), eta);
        }
        let m = RingModel::from_parameters(&p, &fixed(250)).unwrap();
        let direct = m.receptance(&f);
        let modal = m.receptance_modal(&f, 250).unwrap();
        for (i, (a, b)) in direct.iter().zip(&modal).enumerate() {
            assert!((a - b).norm() <= 1e-9 * a.norm(), "{} Hz: {a} vs {b}", f[i]);
        }
    }
    // unequal loss factors are not proportional: refused
    let mut p = spec();
    p.insert("eta_r".into(), 0.1);
    let m = RingModel::from_parameters(&p, &fixed(10)).unwrap();
    assert!(m.receptance_modal(&[100.0], 10).is_err());
}

/// Truncation: the tail of the fixed-N sum decays like N⁻³ (terms ~ n⁻⁴), and the
/// automatic truncation reaches its tolerance against a very long sum.
#[test]
fn truncation_convergence() {
    let mut p = spec();
    p.insert("eta_r".into(), 0.05);
    p.insert("eta_theta".into(), 0.05);
    p.insert("eta_belt".into(), 0.05);
    let f = [50.0, 150.0, 300.0];
    let exact = RingModel::from_parameters(&p, &fixed(60_000))
        .unwrap()
        .receptance(&f);
    let err = |n: usize| -> Vec<f64> {
        let h = RingModel::from_parameters(&p, &fixed(n))
            .unwrap()
            .receptance(&f);
        h.iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).norm() / b.norm())
            .collect()
    };
    let (e1, e2) = (err(200), err(400));
    for i in 0..f.len() {
        let rate = (e1[i] / e2[i]).log2();
        assert!(
            (rate - 3.0).abs() < 0.1,
            "{} Hz: rate {rate} ({e1:?} {e2:?})",
            f[i]
        );
    }
    for tol in [1e-6, 1e-8, 1e-10] {
        let m = RingModel::from_parameters(
            &p,
            &ModelOptions {
                tolerance: tol,
                ..ModelOptions::default()
            },
        )
        .unwrap();
        let (h, used) = m.receptance_with_harmonics(&f);
        for i in 0..f.len() {
            let e = (h[i] - exact[i]).norm() / exact[i].norm();
            assert!(
                e < 10.0 * tol.max(1e-12),
                "tol {tol} at {} Hz: err {e:e} with N = {}",
                f[i],
                used[i]
            );
            assert!(used[i] < 3000, "N = {}", used[i]);
        }
    }
}

/// Off the driving point the terms oscillate and the remainder is far below the terms'
/// scale: the automatic plain sum (remainder of the fitted asymptotic terms through the
/// lattice sums Σ_{k>N} e^{ikθ}/k^s) must still reach its tolerance against a
/// brute-force 100 000-harmonic sum, from θ near 0 to near 2π, at rest and rotating,
/// with fewer harmonics than the driving point needs. (A stop rule on |T_N| alone
/// stopped where cos(Nθ) ≈ 0: 1.6e-2 off at θ = π/6 for a 1e-6 tolerance.)
#[test]
fn automatic_truncation_off_the_driving_point() {
    let mut p = spec();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        p.insert(k.into(), 0.05);
    }
    let f = [50.0, 150.0, 300.0, 1000.0];
    for omega in [0.0, 60.0] {
        p.insert("rotation_rad_s".into(), omega);
        for theta in [1e-6, 0.01, 0.1, PI / 6.0, 1.1, 3.0, -0.7, 6.27] {
            let long = RingModel::from_parameters(&p, &fixed(100_000))
                .unwrap()
                .with_receiver_angle(theta)
                .receptance(&f);
            for tol in [1e-6, 1e-8] {
                let m = RingModel::from_parameters(
                    &p,
                    &ModelOptions {
                        tolerance: tol,
                        ..ModelOptions::default()
                    },
                )
                .unwrap()
                .with_receiver_angle(theta);
                let (h, used) = m.receptance_with_harmonics(&f);
                for i in 0..f.len() {
                    let e = (h[i] - long[i]).norm() / long[i].norm();
                    assert!(
                        e < 2.0 * tol,
                        "Ω={omega} θ={theta} tol {tol} at {} Hz: err {e:e} with N = {}",
                        f[i],
                        used[i]
                    );
                    assert!(used[i] < 1000, "θ={theta}: N = {}", used[i]);
                }
            }
        }
    }
}

#[test]
fn bad_parameters_are_named() {
    let mut p = spec();
    p.insert("kr".into(), 1.0);
    let e = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap_err();
    assert!(e.to_string().contains("`kr`"), "{e}");
    let mut p = spec();
    p.remove("ea_n");
    let e = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap_err();
    assert!(e.to_string().contains("ea_n"), "{e}");
    let mut p = spec();
    p.insert("radius_m".into(), -1.0);
    let e = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap_err();
    assert!(e.to_string().contains("radius_m"), "{e}");
}

/// The closed form over all harmonics (ring at rest) equals a 60 000-harmonic sum, for
/// loss factors and proportional damping together, at the driving point and off it.
#[test]
fn closed_form_equals_long_sum() {
    let mut p = spec();
    for (k, v) in [
        ("eta_r", 0.05),
        ("eta_theta", 0.03),
        ("eta_belt", 0.02),
        ("alpha_per_s", 5.0),
        ("beta_s", 2e-5),
    ] {
        p.insert(k.into(), v);
    }
    let f: Vec<f64> = (1..=100).map(|i| i as f64 * 10.0).collect();
    for theta in [0.0, 0.7, 3.0, -1.2] {
        let long = RingModel::from_parameters(&p, &fixed(60_000))
            .unwrap()
            .with_receiver_angle(theta)
            .receptance(&f);
        let m = RingModel::from_parameters(&p, &ModelOptions::default())
            .unwrap()
            .with_receiver_angle(theta);
        assert!(m.uses_closed_form());
        let cf = m.receptance_closed_form(&f).unwrap();
        for (i, (a, b)) in long.iter().zip(&cf).enumerate() {
            // the long sum's own remainder is ~1e-13 at θ = 0
            assert!(
                (a - b).norm() <= 1e-9 * a.norm(),
                "θ={theta} {} Hz: {a} vs {b}",
                f[i]
            );
        }
    }
    // rotating: no closed form, the harmonic sum is used
    p.insert("rotation_rad_s".into(), 30.0);
    let m = RingModel::from_parameters(&p, &ModelOptions::default()).unwrap();
    assert!(m.receptance_closed_form(&f).is_none());
    assert!(!m.uses_closed_form());
}

/// Ring properties derived from the shipped tyre file's geometry and material (docs/ring.md §2:
/// R = rim radius + sidewall height − h/2, A = b h, I = b h³/12) reproduce its ring section.
#[test]
fn ring_from_tyre_geometry_and_material() {
    use tyrefit::tyre::TyreDescription;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/measurements/165-70R13.toml");
    let tyre = TyreDescription::load(std::path::Path::new(path)).unwrap();
    let (direct, _) = RingModel::from_tyre(&tyre).unwrap();
    assert_eq!(direct["kr_n_m2"], 1.244e6);
    let mut derived_only = tyre.clone();
    derived_only.remove_section("ring");
    let (p, notes) = RingModel::from_tyre(&derived_only).unwrap();
    assert!(rel(p["radius_m"], 0.1651 + 0.1155 - 0.005) < 1e-12);
    assert!(rel(p["ea_n"], direct["ea_n"]) < 1e-12, "{p:?}");
    assert!(rel(p["ei_n_m2"], direct["ei_n_m2"]) < 1e-12);
    assert!(rel(p["mass_per_length_kg_m"], direct["mass_per_length_kg_m"]) < 1e-12);
    assert_eq!(p["width_m"], 0.165);
    assert_eq!(p["pressure_pa"], 2e5);
    assert!(!p.contains_key("kr_n_m2"));
    assert!(notes.iter().any(|n| n.contains("radius_m")));
    // a missing derivation input is named
    let mut broken = derived_only.clone();
    broken.remove_section("material");
    let e = RingModel::from_tyre(&broken).unwrap_err().to_string();
    assert!(e.contains("density_kg_m3") || e.contains("young_pa"), "{e}");
}

/// Rotating ring: the Kummer-accelerated sum (closed form without Coriolis + differences)
/// equals a 60 000-harmonic sum, at the driving point and off it, with few harmonics.
#[test]
fn rotating_accelerated_sum_equals_long_sum() {
    let mut p = params(&reference()["cases"][2]["parameters"]);
    p.insert("alpha_per_s".into(), 3.0);
    p.insert("beta_s".into(), 1e-5);
    let f: Vec<f64> = (1..=60).map(|i| i as f64 * 10.0).collect();
    for omega in [60.0, -25.0] {
        p.insert("rotation_rad_s".into(), omega);
        for theta in [0.0, PI / 6.0, 1.1, 3.0, -0.7] {
            let long = RingModel::from_parameters(&p, &fixed(60_000))
                .unwrap()
                .with_receiver_angle(theta)
                .receptance(&f);
            let m = RingModel::from_parameters(&p, &ModelOptions::default())
                .unwrap()
                .with_receiver_angle(theta);
            let (h, used) = m.receptance_rotating(&f);
            let plain = m.receptance(&f);
            for i in 0..f.len() {
                let e = (h[i] - long[i]).norm() / long[i].norm();
                assert!(
                    e < 1e-8,
                    "Ω={omega} θ={theta} {} Hz: err {e:e} N={}",
                    f[i],
                    used[i]
                );
                assert_eq!(plain[i], h[i]);
            }
            assert!(used.iter().all(|n| *n < 200), "{used:?}");
        }
    }
}

/// A receiver sees a standing mode of order n (ring at rest: ±n waves superposed)
/// with `|cos nθ|` of its driving-point amplitude — the n = 3 modes have a node at
/// θ = π/6 — and a travelling one (rotating ring) fully: the identification lists the
/// visible modes accordingly.
#[test]
fn receiver_visibility_of_the_modes() {
    use tyrefit::identify::assign::visible_modes;
    let at_rest = RingModel::from_parameters(&spec(), &ModelOptions::default())
        .unwrap()
        .with_receiver_angle(PI / 6.0);
    let modes = at_rest.modes(6);
    for m in &modes {
        let v = at_rest.receiver_visibility(m);
        let want = (m.order as f64 * PI / 6.0).cos().abs();
        assert!((v - want).abs() < 1e-12, "{m:?}: {v}");
    }
    let orders = |model: &RingModel| -> Vec<i64> {
        visible_modes(model, 400.0, 0.3)
            .iter()
            .map(|m| m.order.abs())
            .collect()
    };
    assert!(!orders(&at_rest).contains(&3), "{:?}", orders(&at_rest));
    let driving = at_rest.clone().with_receiver_angle(0.0);
    assert!(orders(&driving).contains(&3));
    let mut p = spec();
    p.insert("rotation_rad_s".into(), 20.0);
    let rotating = RingModel::from_parameters(&p, &ModelOptions::default())
        .unwrap()
        .with_receiver_angle(PI / 6.0);
    assert!(orders(&rotating).contains(&3));
    assert!(modes.iter().all(|m| rotating.receiver_visibility(m) == 1.0));
}
