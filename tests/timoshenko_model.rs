//! Timoshenko circular beam (docs/timoshenko.md §3): reference values, the shear-rigid
//! limit (the ring of docs/ring.md §2), FD convergence order, the Nyquist mode, and
//! agreement of the FD solution methods.

use std::f64::consts::PI;

use num_complex::Complex64;
use tyrefit::model::timoshenko::TimoshenkoModel;
use tyrefit::model::{build_model, MobilityModel, ModelKind, ModelOptions, Parameters};
use tyrefit::tyre::TyreDescription;

fn load(path: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn as_params(v: &serde_json::Value) -> Parameters {
    v.as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_f64().unwrap()))
        .collect()
}

fn as_complex(v: &serde_json::Value) -> Vec<Complex64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| Complex64::new(p[0].as_f64().unwrap(), p[1].as_f64().unwrap()))
        .collect()
}

fn as_f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn reference() -> (Parameters, Vec<f64>, Vec<Complex64>) {
    let d = load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/timoshenko.json"
    ));
    (
        as_params(&d["parameters"]),
        as_f64s(&d["frequency_hz"]),
        as_complex(&d["mobility"]),
    )
}

fn beam(p: &Parameters, o: &ModelOptions) -> TimoshenkoModel {
    TimoshenkoModel::from_parameters(p, o).unwrap()
}

fn rel(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

fn fixed(n: usize) -> ModelOptions {
    ModelOptions {
        max_harmonic: Some(n),
        ..ModelOptions::default()
    }
}

fn iw(f: f64) -> Complex64 {
    Complex64::new(0.0, 2.0 * PI * f)
}

#[test]
fn reproduces_the_reference_file() {
    let (p, f, y_ref) = reference();
    // The reference sums n = −400..400 exactly.
    let y = beam(&p, &fixed(400)).mobility(&f);
    for i in 0..f.len() {
        assert!(
            rel(y[i], y_ref[i]) < 1e-6,
            "{} Hz: {} vs {}",
            f[i],
            y[i],
            y_ref[i]
        );
    }
    // The default automatic truncation differs from it only by the n⁻² tail
    // beyond n = 400 (≈ 1e-4 here): well below 0.01 dB.
    let y_auto = beam(&p, &ModelOptions::default()).mobility(&f);
    for i in 0..f.len() {
        let d = rel(y_auto[i], y_ref[i]);
        assert!(d < 2e-3 && d > 1e-6, "{} Hz: {d}", f[i]);
    }
}

#[test]
fn automatic_truncation_matches_the_extrapolated_infinite_sum() {
    let (p, f, _) = reference();
    let auto = beam(&p, &ModelOptions::default());
    let y = auto.mobility(&f);
    // Plain sums decay like 1/N (terms ~ n⁻²): Richardson with N and 2N.
    let y1 = beam(&p, &fixed(50_000)).mobility(&f);
    let y2 = beam(&p, &fixed(100_000)).mobility(&f);
    for i in 0..f.len() {
        let extrapolated = y2[i] * 2.0 - y1[i];
        assert!(rel(y[i], extrapolated) < 1e-8, "{} Hz", f[i]);
    }
    // And with far fewer explicit terms than the reference's 400.
    assert!(auto.truncation_order(&f).iter().all(|&n| n < 400));
}

/// docs/ring.md §2 ring receptance, written out here independently:
/// H = 1/(2πRρA) Σ (d2 − ω²)/[(d3 − ω²)(d2 − ω²) − d1²], loss factors on kr, kθ and the belt terms.
fn ring_receptance(p: &Parameters, f: f64, nmax: i64) -> Complex64 {
    let g = |k: &str| p.get(k).copied().unwrap_or(0.0);
    let (r, b, rho_a) = (g("radius_m"), g("width_m"), g("mass_per_length_kg_m"));
    let lb = Complex64::new(1.0, g("eta_belt"));
    let ea = lb * g("ea_n");
    let ei = lb * g("ei_n_m2");
    let pb = lb * g("pressure_pa") * b;
    let kr = Complex64::new(1.0, g("eta_r")) * g("kr_n_m2");
    let kt = Complex64::new(1.0, g("eta_theta")) * g("ktheta_n_m2");
    let w2 = (2.0 * PI * f).powi(2);
    let mut s = Complex64::new(0.0, 0.0);
    for n in -nmax..=nmax {
        let n = n as f64;
        let r2 = r * r;
        let r4 = r2 * r2;
        let d1 = (ei * n.powi(3) / r4 + ea * n / r2 + pb * 2.0 * n / r) / rho_a;
        let d2 = (ei * n * n / r4 + ea * n * n / r2 + pb * (n * n + 1.0) / r + kt) / rho_a;
        let d3 = (ei * n.powi(4) / r4 + ea / r2 + pb * (n * n + 1.0) / r + kr) / rho_a;
        s += (d2 - w2) / ((d3 - w2) * (d2 - w2) - d1 * d1);
    }
    s / (2.0 * PI * r * rho_a)
}

#[test]
fn shear_rigid_limit_is_the_ring() {
    let d = load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/ring.json"
    ));
    let case = &d["cases"][0];
    assert_eq!(case["name"], "loss_factors");
    let ring = as_params(&case["parameters"]);
    let f = as_f64s(&case["frequency_hz"]);
    let y_ring = as_complex(&case["mobility"]);
    // Our own ring formula agrees with the ring reference.
    for i in 0..f.len() {
        let y = iw(f[i]) * ring_receptance(&ring, f[i], 400);
        assert!(rel(y, y_ring[i]) < 1e-9, "{} Hz", f[i]);
    }
    // Beam with K_s → ∞, ρI = 0, same truncation as the ring reference
    // (n = −400..400): the error falls like 1/K_s (first order), down to
    // 1e-9 at K_s = 1e13 N (the shear-split solve has no ε K_s rounding).
    let mut errors = Vec::new();
    for ks in [1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13] {
        let mut p = ring.clone();
        p.insert("shear_stiffness_n".into(), ks);
        p.insert("rotary_inertia_kg_m".into(), 0.0);
        let y = beam(&p, &fixed(400)).mobility(&f);
        let e = (0..f.len())
            .map(|i| rel(y[i], y_ring[i]))
            .fold(0.0, f64::max);
        errors.push(e);
    }
    assert!(errors[2] < 3e-5 && errors[6] < 3e-9, "{errors:?}");
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!((7.0..14.0).contains(&ratio), "{errors:?}");
    }
    // And ρI → 0 at K_s = 1e9: the rotary-inertia effect vanishes linearly in ρI.
    let mut p = ring.clone();
    p.insert("shear_stiffness_n".into(), 1e9);
    p.insert("rotary_inertia_kg_m".into(), 0.0);
    let y0 = beam(&p, &fixed(400)).mobility(&f);
    let mut diffs = Vec::new();
    for rho_i in [1e-7, 1e-8] {
        p.insert("rotary_inertia_kg_m".into(), rho_i);
        let y = beam(&p, &fixed(400)).mobility(&f);
        diffs.push((0..f.len()).map(|i| rel(y[i], y0[i])).fold(0.0, f64::max));
    }
    let ratio = diffs[0] / diffs[1];
    assert!((8.0..12.0).contains(&ratio), "{diffs:?}");
}

#[test]
fn shear_rigid_modes_are_the_ring_modes_of_spec_2() {
    let (mut p, _, _) = reference();
    p.insert("shear_stiffness_n".into(), 1e10);
    p.insert("rotary_inertia_kg_m".into(), 0.0);
    let modes = beam(&p, &ModelOptions::default()).modes(3);
    let find = |n: i64, branch: &str| {
        modes
            .iter()
            .find(|m| m.order == n && m.branch.as_deref() == Some(branch))
            .unwrap()
            .clone()
    };
    // docs/ring.md §2 lists these for the ring.
    for (n, branch, f, share) in [
        (0, "rotation", 121.9, Some(0.0)),
        (1, "lower", 123.3, Some(0.46)),
        (1, "upper", 266.0, Some(0.54)),
        (2, "lower", 139.0, Some(0.76)),
        (3, "lower", 165.7, None),
        (0, "breathing", 208.3, Some(1.0)),
    ] {
        let m = find(n, branch);
        assert!(
            (m.frequency_hz - f).abs() < 0.06,
            "{n} {branch}: {}",
            m.frequency_hz
        );
        if let Some(s) = share {
            assert!((m.radial_share.unwrap() - s).abs() < 0.006, "{n} {branch}");
        }
    }
}

#[test]
fn rigid_body_modes_without_foundation_and_pressure() {
    let (mut p, _, _) = reference();
    for k in ["kr_n_m2", "ktheta_n_m2", "pressure_pa"] {
        p.insert(k.into(), 0.0);
    }
    let modes = beam(&p, &ModelOptions::default()).modes(2);
    let lowest = |n: i64| {
        modes
            .iter()
            .filter(|m| m.order == n)
            .map(|m| m.frequency_hz)
            .fold(f64::INFINITY, f64::min)
    };
    // Rigid rotation (n = 0) and rigid translation (n = 1) have zero frequency.
    assert!(lowest(0) < 1e-3, "{}", lowest(0));
    assert!(lowest(1) < 1e-3, "{}", lowest(1));
    assert!(lowest(2) > 1.0);
}

#[test]
fn rotating_modes_are_roots_of_the_dispersion_relation() {
    let (mut p, _, _) = reference();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        p.insert(k.into(), 0.0);
    }
    p.insert("rotation_rad_s".into(), 30.0);
    let m = beam(&p, &ModelOptions::default());
    let modes = m.modes(3);
    assert!(modes.iter().any(|x| x.order < 0));
    for md in &modes {
        // S − ω²M (Hermitian here) is singular at a natural frequency.
        let a = m.harmonic_matrix(md.order as f64, md.frequency_hz);
        let sv = a.svd(false, false).singular_values;
        assert!(sv.min() < 1e-10 * sv.max(), "{md:?}: {sv:?}");
    }
    // Forward and backward waves split (Coriolis).
    let f = |n: i64| {
        modes
            .iter()
            .find(|x| x.order == n && x.branch.as_deref() == Some("lower"))
            .unwrap()
            .frequency_hz
    };
    assert!((f(2) - f(-2)).abs() > 0.5);
}

fn fd_options(method: &str, nodes: usize) -> ModelOptions {
    ModelOptions {
        method: method.parse().unwrap(),
        nodes,
        ..ModelOptions::default()
    }
}

#[test]
fn fd_converges_at_second_order_at_low_frequency() {
    let (p, _, _) = reference();
    let m = beam(&p, &ModelOptions::default());
    for f in [50.0, 100.0] {
        let exact = m.receptance_harmonic(&[f])[0];
        let y: Vec<Complex64> = [720, 1440, 2880]
            .iter()
            .map(|&n| m.receptance_fd_symbol(&[f], n)[0])
            .collect();
        let e: Vec<f64> = y.iter().map(|v| rel(*v, exact)).collect();
        let p_exact = (e[1] / e[2]).log2();
        // Observed order from N, 2N, 4N alone (no exact solution needed).
        let p_self = ((y[0] - y[1]).norm() / (y[1] - y[2]).norm()).log2();
        assert!((1.85..2.15).contains(&p_exact), "{f} Hz: {e:?}");
        assert!((1.8..2.2).contains(&p_self), "{f} Hz: {p_self}");
    }
    // The symbol evaluation is the FD matrix: check it against the assembled
    // matrices (direct LU and modal superposition) at N = 360.
    let f = [50.0, 100.0];
    let sym = m.receptance_fd_symbol(&f, 360);
    let basis = m.fd_modal_basis(360).unwrap();
    let modal = m.receptance_fd_modal(&basis, &f);
    for i in 0..f.len() {
        assert!(rel(modal[i], sym[i]) < 1e-8, "{}", rel(modal[i], sym[i]));
    }
}

#[test]
fn fd_level_errors_at_600_hz_are_those_quoted_in_spec() {
    // docs/timoshenko.md §3: 0.2, 5.0, 1.1 and 0.24 dB for N = 360, 720, 1440, 2880.
    let (p, _, _) = reference();
    let m = beam(&p, &ModelOptions::default());
    let exact = m.receptance_harmonic(&[600.0])[0];
    let quoted = [
        (360, 0.2, 10.0),
        (720, 5.0, 10.0),
        (1440, 1.1, 10.0),
        (2880, 0.24, 100.0),
    ];
    for (n, db, round) in quoted {
        let y = m.receptance_fd_symbol(&[600.0], n)[0];
        let err = (20.0 * (y.norm() / exact.norm()).log10()).abs();
        assert!(
            ((err * round).round() / round - db).abs() < 1e-9,
            "N = {n}: {err} dB"
        );
    }
}

#[test]
fn modal_superposition_equals_the_direct_fd_solve() {
    let (p, _, _) = reference();
    let nodes = 60;
    let f = [40.0, 123.3, 139.0, 208.3, 450.0];
    // Equal loss factors (the reference case): modal with complex stiffness is exact.
    let m = beam(&p, &fd_options("fd", nodes));
    let modal = m.mobility(&f);
    let direct = beam(&p, &fd_options("fd-direct", nodes)).mobility(&f);
    let sym = m.receptance_fd_symbol(&f, nodes);
    for i in 0..f.len() {
        assert!(rel(modal[i], direct[i]) < 1e-8, "{} Hz", f[i]);
        assert!(rel(direct[i], iw(f[i]) * sym[i]) < 1e-10, "{} Hz", f[i]);
    }
    // Proportional damping is diagonal in the modal basis too.
    let mut q = p.clone();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        q.insert(k.into(), 0.0);
    }
    q.insert("alpha_per_s".into(), 14.4);
    q.insert("beta_s".into(), 8e-5);
    let modal = beam(&q, &fd_options("fd", nodes)).mobility(&f);
    let direct = beam(&q, &fd_options("fd-direct", nodes)).mobility(&f);
    for i in 0..f.len() {
        assert!(rel(modal[i], direct[i]) < 1e-8, "{} Hz", f[i]);
    }
    // Rotation: the direct solve carries the Coriolis term exactly (= symbol sum);
    // modal superposition refuses it.
    let mut q = p.clone();
    q.insert("rotation_rad_s".into(), 40.0);
    let d = beam(&q, &fd_options("fd-direct", nodes));
    let direct = d.mobility(&f);
    let sym = d.receptance_fd_symbol(&f, nodes);
    for i in 0..f.len() {
        assert!(rel(direct[i], iw(f[i]) * sym[i]) < 1e-10, "{} Hz", f[i]);
    }
    let e = TimoshenkoModel::from_parameters(&q, &fd_options("fd", nodes))
        .unwrap_err()
        .to_string();
    assert!(e.contains("rotation_rad_s"), "{e}");
}

#[test]
fn nyquist_mode_is_detected_and_reported() {
    let (p, _, _) = reference();
    let nodes = 120;
    let m = beam(&p, &ModelOptions::default());
    let basis = m.fd_modal_basis(nodes).unwrap();
    let found = basis.nyquist_modes(0.99);
    let res = m.fd_resolution(nodes, 0.01);
    assert_eq!(res.nyquist_harmonic, nodes / 2);
    // Three odd–even modes (one per branch of harmonic N/2), nothing else.
    assert_eq!(found.len(), 3, "{found:?}");
    for (a, b) in found.iter().zip(&res.nyquist_frequencies_hz) {
        assert!((a.frequency_hz - b).abs() < 1e-6 * b, "{a:?} vs {b}");
    }
    // At n = N/2 the first difference vanishes: the radial one is decoupled,
    // ω² = [EA/R² + kr + P + (K_s/R² + P)·4/h²]/ρA exactly.
    let g = |k: &str| p[k];
    let (r, h) = (g("radius_m"), 2.0 * PI / nodes as f64);
    let pp = g("pressure_pa") * g("width_m") / r;
    let k11 = g("ea_n") / (r * r)
        + g("kr_n_m2")
        + pp
        + (g("shear_stiffness_n") / (r * r) + pp) * 4.0 / (h * h);
    let f_radial = (k11 / g("mass_per_length_kg_m")).sqrt() / (2.0 * PI);
    let radial: Vec<_> = found
        .iter()
        .filter(|x| x.radial_share > 0.999_999)
        .collect();
    assert_eq!(radial.len(), 1, "{found:?}");
    assert!((radial[0].frequency_hz - f_radial).abs() < 1e-6 * f_radial);
    // The resolved range is reported and grows with N.
    assert!(res.max_resolved_harmonic < res.nyquist_harmonic);
    assert!(res.resolved_below_hz > 0.0 && res.resolved_below_hz.is_finite());
    let finer = m.fd_resolution(2 * nodes, 0.01);
    assert!(finer.max_resolved_harmonic > res.max_resolved_harmonic);
    assert!(finer.resolved_below_hz > res.resolved_below_hz);
    // An FD model reports its own validity limit.
    let fd = beam(&p, &fd_options("fd", nodes));
    assert!(fd.validity_band_hz().1 <= res.resolved_below_hz.min(400.0) + 1e-9);
}

#[test]
fn from_tyre_derives_shear_and_rotary_inertia() {
    let section = |pairs: &[(&str, f64)]| -> Parameters {
        pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    };
    let geometry = section(&[
        ("rim_radius_m", 0.1651),
        ("section_width_m", 0.165),
        ("sidewall_height_m", 0.1155),
        ("tread_thickness_m", 0.01),
    ]);
    let material = section(&[
        ("young_pa", 8e7),
        ("poisson", 0.49),
        ("density_kg_m3", 1100.0),
    ]);
    let rig = section(&[("pressure_pa", 2e5)]);
    let ring = section(&[
        ("kr_n_m2", 1.244e6),
        ("ktheta_n_m2", 9.455e5),
        ("eta_r", 0.05),
    ]);
    let tyre = TyreDescription::from_sections(&[
        ("geometry", &geometry),
        ("material", &material),
        ("rig", &rig),
        ("ring", &ring),
    ]);
    let m = TimoshenkoModel::from_tyre(&tyre, &ModelOptions::default()).unwrap();
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(close(m.parameter("radius_m").unwrap(), 0.2756));
    assert!(close(m.parameter("mass_per_length_kg_m").unwrap(), 1.815));
    assert!(close(m.parameter("ea_n").unwrap(), 1.32e5));
    assert!(close(m.parameter("ei_n_m2").unwrap(), 1.1));
    assert!(close(
        m.parameter("rotary_inertia_kg_m").unwrap(),
        1.5125e-5
    ));
    assert!(close(
        m.parameter("shear_stiffness_n").unwrap(),
        5.0 / 6.0 * 8e7 / (2.0 * 1.49) * 0.165 * 0.01
    ));
    assert!(
        close(m.parameter("kr_n_m2").unwrap(), 1.244e6)
            && close(m.parameter("eta_r").unwrap(), 0.05)
    );
    // A timoshenko section overrides both.
    let own = section(&[("shear_stiffness_n", 2e5), ("kr_n_m2", 1e6)]);
    let tyre = TyreDescription::from_sections(&[
        ("geometry", &geometry),
        ("material", &material),
        ("rig", &rig),
        ("ring", &ring),
        ("timoshenko", &own),
    ]);
    let m = TimoshenkoModel::from_tyre(&tyre, &ModelOptions::default()).unwrap();
    assert_eq!(m.parameter("shear_stiffness_n").unwrap(), 2e5);
    assert_eq!(m.parameter("kr_n_m2").unwrap(), 1e6);
    // Missing values are named.
    let e = TimoshenkoModel::from_tyre(
        &TyreDescription::from_sections(&[("ring", &ring)]),
        &ModelOptions::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("parameter `"), "{e}");
}

#[test]
fn parameters_round_trip_and_bad_input_is_named() {
    let (p, f, _) = reference();
    let b = build_model(ModelKind::Timoshenko, &p, &ModelOptions::default()).unwrap();
    // every key comes back; the receiver angle defaults to 0 (the driving point)
    let mut want = p.clone();
    want.insert("receiver_theta_rad".into(), 0.0);
    assert_eq!(b.parameters(), want);
    want.insert("receiver_theta_rad".into(), 0.4);
    let b = build_model(ModelKind::Timoshenko, &want, &ModelOptions::default()).unwrap();
    assert_eq!(b.parameters(), want);
    let mut m = beam(&p, &ModelOptions::default());
    let y0 = m.mobility(&f);
    m.set_parameter("kr_n_m2", 2e6).unwrap();
    assert!(rel(m.mobility(&f)[0], y0[0]) > 1e-3);
    assert!(m.set_parameter("kr_n_m2", -1.0).is_err());
    assert!(m.set_parameter("shear_stiffness_n", 0.0).is_err());
    assert!(m.set_parameter("bogus", 1.0).is_err());
    let mut q = p.clone();
    q.insert("radius".into(), 1.0);
    let e = TimoshenkoModel::from_parameters(&q, &ModelOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("radius"), "{e}");
    // the method is typed: an unknown name is refused where it is parsed
    let e = "spectral"
        .parse::<tyrefit::model::Method>()
        .unwrap_err()
        .to_string();
    assert!(e.contains("spectral"), "{e}");
    let e = TimoshenkoModel::from_parameters(&p, &fd_options("fd", 4))
        .unwrap_err()
        .to_string();
    assert!(e.contains("nodes"), "{e}");
}

fn identification_case() -> (Parameters, TyreDescription) {
    let (mut truth, _, _) = reference();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        truth.insert(k.into(), 0.03);
    }
    let mut given = truth.clone();
    given.remove("kr_n_m2");
    given.remove("ktheta_n_m2");
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        given.remove(k);
    }
    (
        truth,
        TyreDescription::from_sections(&[("timoshenko", &given)]),
    )
}

#[test]
fn identification_round_trip_from_natural_frequencies() {
    use tyrefit::identify::{self, FitOptions};
    let (truth, tyre) = identification_case();
    let m = beam(&truth, &ModelOptions::default());
    // The visible (radial share ≥ 0.3) natural frequencies below 300 Hz.
    let list: Vec<(f64, Option<i64>)> = m
        .modes(8)
        .iter()
        .filter(|x| x.frequency_hz < 300.0 && x.radial_share.unwrap_or(1.0) >= 0.3)
        .map(|x| (x.frequency_hz, None))
        .collect();
    assert!(list.len() >= 4, "{list:?}");
    let opts = FitOptions {
        resonances_hz: Some(list),
        ..FitOptions::default()
    };
    let fit = identify::fit(ModelKind::Timoshenko, None, &tyre, &opts).unwrap();
    for k in ["kr_n_m2", "ktheta_n_m2"] {
        assert!(
            (fit.parameters[k] / truth[k] - 1.0).abs() < 1e-6,
            "{k}: {}",
            fit.parameters[k]
        );
    }
    assert!(fit
        .resonances
        .iter()
        .all(|r| (r.model_hz / r.measured_hz - 1.0).abs() < 1e-6));
    assert_eq!(fit.model, ModelKind::Timoshenko);
}

#[test]
fn identification_round_trip_from_a_mobility() {
    use tyrefit::frf::{Frf, Quantity};
    use tyrefit::identify::{self, FitOptions};
    let (truth, tyre) = identification_case();
    let f: Vec<f64> = (0..=760).map(|i| 20.0 + 0.5 * i as f64).collect();
    let y = beam(&truth, &ModelOptions::default()).mobility(&f);
    let frf = Frf::new(f, y, Quantity::Mobility).unwrap();
    let fit = identify::fit(
        ModelKind::Timoshenko,
        Some(&frf),
        &tyre,
        &FitOptions::default(),
    )
    .unwrap();
    // Resonance estimate (peaks of a damped curve): within a few per cent.
    let est = &fit.estimate.as_ref().unwrap().parameters;
    for k in ["kr_n_m2", "ktheta_n_m2"] {
        assert!((est[k] / truth[k] - 1.0).abs() < 0.05, "{k}: {}", est[k]);
    }
    // After whole-curve refinement: the true values, loss factors included.
    for k in ["kr_n_m2", "ktheta_n_m2", "eta_r", "eta_theta", "eta_belt"] {
        assert!(
            (fit.parameters[k] / truth[k] - 1.0).abs() < 1e-4,
            "{k}: {}",
            fit.parameters[k]
        );
    }
    let r = fit.residuals.as_ref().unwrap();
    assert!(r.rms_db < 1e-3, "{r:?}");
    assert!(fit.resonances.len() >= 3);
    assert!(fit.std_error.contains_key("kr_n_m2"));
}

#[test]
fn shear_rigid_limit_matches_every_ring_reference_case() {
    // Loss factors, proportional damping and rotation (Coriolis and centrifugal terms).
    let d = load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/reference/ring.json"
    ));
    // The two rotating transfer cases (receiver θ = π/6, 1.1 rad) fix the sign of the
    // Coriolis term: the truncated sum and the default (closed form + Kummer) alike.
    let mut transfer = 0;
    for case in d["cases"].as_array().unwrap() {
        let mut p = as_params(&case["parameters"]);
        p.insert("shear_stiffness_n".into(), 1e9);
        p.insert("rotary_inertia_kg_m".into(), 0.0);
        if let Some(theta) = case["receiver_theta_rad"].as_f64() {
            p.insert("receiver_theta_rad".into(), theta);
            transfer += 1;
        }
        let f = as_f64s(&case["frequency_hz"]);
        let y_ring = as_complex(&case["mobility"]);
        let y = beam(&p, &fixed(400)).mobility(&f);
        // The default evaluation sums every harmonic: against the ring's own (closed
        // form / Kummer, which ring_model checks against these references), nearer the
        // shear-rigid limit so that the beam's 1/K_s difference (3.9e-5 at 1e9 N) is small.
        let mut ring_p = as_params(&case["parameters"]);
        if let Some(theta) = case["receiver_theta_rad"].as_f64() {
            ring_p.insert("receiver_theta_rad".into(), theta);
        }
        let ring_all = build_model(ModelKind::Ring, &ring_p, &ModelOptions::default())
            .unwrap()
            .mobility(&f);
        p.insert("shear_stiffness_n".into(), 1e11);
        let y_auto = beam(&p, &ModelOptions::default()).mobility(&f);
        for i in 0..f.len() {
            assert!(rel(y[i], y_ring[i]) < 3e-5, "{}: {} Hz", case["name"], f[i]);
            assert!(
                rel(y_auto[i], ring_all[i]) < 1e-6,
                "{}: {} Hz, default: {:e}",
                case["name"],
                f[i],
                rel(y_auto[i], ring_all[i])
            );
        }
    }
    assert_eq!(transfer, 2);
    // Rotating natural frequencies (positive roots per order) of the ring reference.
    let r = &d["natural_frequencies_rotating"];
    let mut p = as_params(&r["parameters"]);
    p.insert("shear_stiffness_n".into(), 1e11);
    p.insert("rotary_inertia_kg_m".into(), 0.0);
    let modes = beam(&p, &ModelOptions::default()).modes(5);
    let mut checked = 0;
    for entry in r["modes"].as_array().unwrap() {
        let n = entry["order"].as_i64().unwrap();
        for f in as_f64s(&entry["frequencies_hz"])
            .into_iter()
            .filter(|f| *f > 0.0)
        {
            let best = modes
                .iter()
                .filter(|m| m.order == n)
                .map(|m| (m.frequency_hz / f - 1.0).abs())
                .fold(f64::INFINITY, f64::min);
            assert!(best < 1e-6, "order {n}, {f} Hz: {best}");
            checked += 1;
        }
    }
    assert!(checked >= 20);
}

#[test]
fn cli_method_and_nodes_reach_the_beam() {
    let dir = tempfile::tempdir().unwrap();
    let (p, _, _) = reference();
    let params = dir.path().join("beam.json");
    std::fs::write(
        &params,
        serde_json::to_string(&serde_json::json!({"model": "timoshenko", "parameters": p}))
            .unwrap(),
    )
    .unwrap();
    let out = assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args([
            "modes",
            "--max-order",
            "2",
            "--method",
            "fd",
            "--nodes",
            "120",
            "--json",
            "--params",
        ])
        .arg(&params)
        .assert()
        .success();
    let doc: serde_json::Value = serde_json::from_slice(&out.get_output().stdout).unwrap();
    assert_eq!(doc["fd_resolution"]["nyquist_harmonic"], 60);
    let csv = dir.path().join("fd.csv");
    assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args([
            "simulate",
            "--freq",
            "50:150:50",
            "--method",
            "fd-direct",
            "--nodes",
            "60",
            "--params",
        ])
        .arg(&params)
        .arg("--out")
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let m = beam(&p, &ModelOptions::default());
    let first: Vec<f64> = text
        .lines()
        .find(|l| l.starts_with("50"))
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let fd = iw(50.0) * m.receptance_fd_symbol(&[50.0], 60)[0];
    assert!(rel(Complex64::new(first[1], first[2]), fd) < 1e-9);
    // A finite-difference method for another model is a usage error.
    let sdof = dir.path().join("sdof.json");
    std::fs::write(
        &sdof,
        r#"{"model": "sdof", "parameters": {"mass_kg": 10, "stiffness_n_m": 1e6, "damping_n_s_m": 50}}"#,
    )
    .unwrap();
    let out = assert_cmd::Command::cargo_bin("tyrefit")
        .unwrap()
        .args(["modes", "--method", "fd", "--params"])
        .arg(&sdof)
        .assert()
        .failure();
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("--method fd"), "{err}");
}

/// Modal loss factors: η for equal loss factors at rest, α/ω + βω for
/// proportional damping, and the ring's (same formula) in the shear-rigid limit.
#[test]
fn modal_loss_factors() {
    let (base, _, _) = reference();
    let mut p = base.clone();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        p.insert(k.into(), 0.05);
    }
    for m in beam(&p, &ModelOptions::default()).modes(6) {
        if m.frequency_hz > 0.0 {
            let e = m.loss_factor.unwrap();
            assert!((e - 0.05).abs() < 1e-9, "{m:?}");
        }
    }
    let mut p = base.clone();
    for k in ["eta_r", "eta_theta", "eta_belt"] {
        p.insert(k.into(), 0.0);
    }
    p.insert("alpha_per_s".into(), 14.4);
    p.insert("beta_s".into(), 8e-5);
    for m in beam(&p, &ModelOptions::default()).modes(3) {
        let w = 2.0 * PI * m.frequency_hz;
        if w > 0.0 {
            let e = m.loss_factor.unwrap();
            assert!(
                (e - (14.4 / w + 8e-5 * w)).abs() < 1e-12 * e.max(1.0),
                "{m:?}"
            );
        }
    }
    // mixed loss factors (rotating, with proportional damping): the
    // shear-rigid beam's lower modes carry the ring's
    let mut p = base.clone();
    p.insert("rotation_rad_s".into(), 150.0);
    p.insert("alpha_per_s".into(), 5.0);
    p.insert("beta_s".into(), 2e-5);
    p.insert("eta_r".into(), 0.02);
    p.insert("eta_theta".into(), 0.07);
    p.insert("eta_belt".into(), 0.04);
    let ring_p: Parameters = p
        .iter()
        .filter(|(k, _)| !matches!(k.as_str(), "shear_stiffness_n" | "rotary_inertia_kg_m"))
        .map(|(k, v)| (k.clone(), *v))
        .collect();
    let ring = build_model(ModelKind::Ring, &ring_p, &ModelOptions::default()).unwrap();
    // (K_s = 1e9 N: the beam's frequencies within ≈4e-5 of the ring's)
    p.insert("shear_stiffness_n".into(), 1e9);
    p.insert("rotary_inertia_kg_m".into(), 1e-6);
    let bm = beam(&p, &ModelOptions::default()).modes(4);
    for r in ring.modes(4).iter().filter(|m| m.frequency_hz > 1.0) {
        let b = bm
            .iter()
            .find(|b| b.order == r.order && (b.frequency_hz / r.frequency_hz - 1.0).abs() < 1e-4)
            .unwrap_or_else(|| panic!("{r:?}"));
        let (eb, er) = (b.loss_factor.unwrap(), r.loss_factor.unwrap());
        assert!((eb - er).abs() < 1e-4 * er, "{r:?}: beam {eb}, ring {er}");
    }
}

/// Off the driving point (receiver θ ≠ 0) the beam's terms oscillate and decay like
/// n⁻²: the closed form at rest (partial fractions in n² and the ring's lattice sum)
/// and the Kummer sum rotating must equal a brute-force 200 000-harmonic sum (itself
/// accurate to ~1e-10 here: it differs from the 100 000-harmonic sum by that).
#[test]
fn transfer_receptance_equals_a_long_sum() {
    let (mut p, _, _) = reference();
    let f = [50.0, 150.0, 300.0, 600.0, 1000.0];
    for omega in [0.0, 60.0, -35.0] {
        p.insert("rotation_rad_s".into(), omega);
        for theta in [0.3, PI / 6.0, 1.1, 3.0, -0.7] {
            p.insert("receiver_theta_rad".into(), theta);
            let h = beam(&p, &ModelOptions::default()).receptance_harmonic(&f);
            let long = beam(&p, &fixed(200_000)).receptance_harmonic(&f);
            for i in 0..f.len() {
                assert!(
                    rel(h[i], long[i]) < 5e-9,
                    "Ω={omega} θ={theta} {} Hz: {} vs {}",
                    f[i],
                    h[i],
                    long[i]
                );
            }
        }
    }
}

/// Reciprocity of the rotating beam, H_Ω(θ) = H_−Ω(−θ), and the transfer (not the
/// driving point) changes when the rotation is reversed.
#[test]
fn rotating_beam_reciprocity_and_reversal() {
    let (mut p, _, _) = reference();
    let f = [80.0, 140.0, 260.0];
    let at = |p: &Parameters, omega: f64, theta: f64| {
        let mut q = p.clone();
        q.insert("rotation_rad_s".into(), omega);
        q.insert("receiver_theta_rad".into(), theta);
        beam(&q, &ModelOptions::default()).receptance_harmonic(&f)
    };
    p.insert("eta_r".into(), 0.05);
    for theta in [PI / 6.0, 1.1, 2.5] {
        let a = at(&p, 60.0, theta);
        let b = at(&p, -60.0, -theta);
        let c = at(&p, -60.0, theta);
        for i in 0..f.len() {
            assert!(rel(a[i], b[i]) < 1e-10, "θ={theta} {} Hz", f[i]);
        }
        assert!(
            (0..f.len()).any(|i| rel(c[i], a[i]) > 0.05),
            "θ={theta}: reversing Ω changed nothing"
        );
    }
    let (d, e) = (at(&p, 60.0, 0.0), at(&p, -60.0, 0.0));
    for i in 0..f.len() {
        assert!(rel(d[i], e[i]) < 1e-12);
    }
}

/// The FD beam at a receiver: on a node, the direct solve, the modal superposition (at
/// rest) and the circulant symbol agree to rounding; off a node the receiver is
/// linearly interpolated; and the FD transfer converges to the harmonic one at second
/// order at low frequency as N doubles.
#[test]
fn fd_transfer_receptance() {
    let (mut p, _, _) = reference();
    let f = [60.0, 110.0];
    p.insert("receiver_theta_rad".into(), PI / 6.0); // node 30 of 360
    let direct = beam(&p, &fd_options("fd-direct", 360))
        .receptance(&f)
        .unwrap();
    let modal = beam(&p, &fd_options("fd-modal", 360))
        .receptance(&f)
        .unwrap();
    let symbol = beam(&p, &ModelOptions::default()).receptance_fd_symbol(&f, 360);
    for i in 0..f.len() {
        assert!(rel(modal[i], direct[i]) < 1e-9, "{} Hz", f[i]);
        assert!(rel(symbol[i], direct[i]) < 1e-9, "{} Hz", f[i]);
    }
    assert_eq!(
        beam(&p, &ModelOptions::default()).fd_receiver(360),
        [(30, 1.0), (31, 0.0)]
    );
    // off a node: the same linear interpolation in every evaluator
    p.insert("receiver_theta_rad".into(), 0.61);
    let m = beam(&p, &fd_options("fd-direct", 120));
    let [(j, w0), (k, w1)] = m.fd_receiver(120);
    assert_eq!((j, k), (11, 12));
    assert!((w0 + w1 - 1.0).abs() < 1e-15 && w1 > 0.6 && w1 < 0.7);
    let a = m.receptance(&f).unwrap();
    let b = m.receptance_fd_symbol(&f, 120);
    for i in 0..f.len() {
        assert!(rel(a[i], b[i]) < 1e-9);
    }
    // second-order convergence to the harmonic transfer (θ on the nodes of every N)
    p.insert("receiver_theta_rad".into(), PI / 3.0);
    let exact = beam(&p, &ModelOptions::default()).receptance_harmonic(&f);
    let err = |nodes: usize| -> Vec<f64> {
        let h = beam(&p, &ModelOptions::default()).receptance_fd_symbol(&f, nodes);
        (0..f.len()).map(|i| rel(h[i], exact[i])).collect()
    };
    let (e1, e2) = (err(1200), err(2400));
    for i in 0..f.len() {
        let rate = (e1[i] / e2[i]).log2();
        assert!(
            (rate - 2.0).abs() < 0.2,
            "{} Hz: rate {rate} ({e1:?}, {e2:?})",
            f[i]
        );
    }
}

/// The beam's values are private: every change goes through a checked setter that
/// drops the cached FD modal basis, so a model changed after its basis was cached
/// computes what a freshly built one does (parameters, the receiver, the node count),
/// and a rejected change leaves it as it was.
#[test]
fn no_stale_fd_cache() {
    let (p, _, _) = reference();
    let f = [70.0, 130.0, 220.0];
    let opts = fd_options("fd-modal", 120);
    let mut m = beam(&p, &opts);
    let _ = m.receptance(&f).unwrap(); // fills the cache
    for (k, v) in [
        ("kr_n_m2", 1.6e6),
        ("receiver_theta_rad", 0.7),
        ("eta_belt", 0.08),
    ] {
        m.set_parameter(k, v).unwrap();
        let mut q = m.parameters();
        q.insert(k.into(), v);
        let fresh = beam(&q, &opts).receptance(&f).unwrap();
        let got = m.receptance(&f).unwrap();
        for i in 0..f.len() {
            assert!(
                rel(got[i], fresh[i]) < 1e-12,
                "{k}: {} vs {}",
                got[i],
                fresh[i]
            );
        }
    }
    // the node count is part of the cached basis
    let opts2 = fd_options("fd-modal", 90);
    m.set_options(&opts2).unwrap();
    let fresh = beam(&m.parameters(), &opts2).receptance(&f).unwrap();
    let got = m.receptance(&f).unwrap();
    for i in 0..f.len() {
        assert!(rel(got[i], fresh[i]) < 1e-12);
    }
    assert_eq!(m.options().nodes, 90);
    // rejected changes leave the model as it was
    let before = m.parameters();
    assert!(m.set_parameter("rotation_rad_s", 30.0).is_err()); // fd-modal refuses Ω ≠ 0
    assert!(m.set_options(&fd_options("fd-modal", 3)).is_err());
    assert_eq!(m.parameters(), before);
    assert_eq!(m.options().nodes, 90);
    let m = m.with_parameter("kr_n_m2", 2e6).unwrap();
    assert_eq!(m.parameter("kr_n_m2").unwrap(), 2e6);
    assert!(m.parameter("kr").is_err());
}
