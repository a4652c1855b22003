//! The periodic model against the full 3D model (same mesh: equal to solver
//! precision) and against the harmonic model (its N → ∞ limit).

use num_complex::Complex64;
use tyrefit::fe::full::FullModel;
use tyrefit::fe::harmonic::{HarmonicModel, HarmonicOptions};
use tyrefit::fe::periodic::PeriodicModel;
use tyrefit::fe::{Damping, Material, Mesh2d, Patch, SolveOptions, Solver};

const DIRECT: SolveOptions = SolveOptions {
    solver: Solver::Direct,
    cutoff_factor: 2.5,
    parallelism: faer::Par::Seq,
};

fn rubber() -> Material {
    Material {
        young_pa: 80e6,
        poisson: 0.49,
        density_kg_m3: 1100.0,
    }
}

/// A small clamped band: r ∈ [0.25, 0.262] m, |z| ≤ 0.03 m, inner face clamped.
fn band(nr: usize, nz: usize) -> Mesh2d {
    let mut m = Mesh2d::rectangle(2, 0.25, 0.262, -0.03, 0.03, nr, nz, rubber());
    for (i, x) in m.nodes.iter().enumerate() {
        if (x[0] - 0.25).abs() < 1e-12 {
            m.clamped[i] = true;
        }
    }
    m
}

fn rel(a: Complex64, b: Complex64) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn periodic_equals_full_on_the_same_mesh() {
    let mesh = band(1, 2);
    let n = 6;
    let drive = Patch {
        theta_rad: 0.0,
        z_m: 0.0,
        radius_m: 0.012,
    };
    let rec = Patch {
        theta_rad: 0.7,
        z_m: 0.008,
        radius_m: 0.012,
    };
    let d = Damping::default();
    let f = [40.0, 250.0, 900.0, 2000.0];
    let p = PeriodicModel::new(&mesh, n, 2).unwrap();
    let full = FullModel::new(&mesh, n, 2).unwrap();
    assert_eq!(full.dof_count(), n * p.dof_count());
    let rp = p
        .receptance(&f, &drive, &[drive, rec], &d, &DIRECT)
        .unwrap();
    let rf = full.receptance(&f, &drive, &[drive, rec], &d).unwrap();
    for r in 0..2 {
        for (i, fr) in f.iter().enumerate() {
            let e = rel(rp.receptance[r][i], rf.receptance[r][i]);
            assert!(
                e < 1e-8,
                "receiver {r} at {fr} Hz: relative difference {e:e}"
            );
        }
    }
    // odd N exercises the unpaired-harmonic bookkeeping too
    let p7 = PeriodicModel::new(&mesh, 7, 2).unwrap();
    let f7 = FullModel::new(&mesh, 7, 2).unwrap();
    let a = p7
        .receptance(&f, &drive, &[drive, rec], &d, &DIRECT)
        .unwrap();
    let b = f7.receptance(&f, &drive, &[drive, rec], &d).unwrap();
    for r in 0..2 {
        for i in 0..f.len() {
            assert!(rel(a.receptance[r][i], b.receptance[r][i]) < 1e-8);
        }
    }
    assert!(full.residual(250.0, &drive, &d).unwrap() < 1e-10);
}

#[test]
fn reciprocity_of_the_full_model() {
    let mesh = band(1, 2);
    let a = Patch {
        theta_rad: 0.0,
        z_m: 0.0,
        radius_m: 0.012,
    };
    let b = Patch {
        theta_rad: 1.1,
        z_m: 0.01,
        radius_m: 0.012,
    };
    let d = Damping::default();
    let p = PeriodicModel::new(&mesh, 8, 2).unwrap();
    let ab = p
        .receptance(&[300.0], &a, &[b], &d, &DIRECT)
        .unwrap()
        .receptance[0][0];
    let ba = p
        .receptance(&[300.0], &b, &[a], &d, &DIRECT)
        .unwrap()
        .receptance[0][0];
    assert!(rel(ab, ba) < 1e-9, "{ab} vs {ba}");
}

#[test]
fn periodic_modes_converge_to_harmonic_at_fourth_order() {
    let mesh = band(1, 2);
    let h = HarmonicModel::new(&mesh).unwrap();
    for k in [2usize, 4] {
        let fh = h.modes(k, 1).unwrap()[0].frequency_hz;
        let errs: Vec<f64> = [12usize, 24, 48]
            .iter()
            .map(|&n| {
                let p = PeriodicModel::new(&mesh, n, 2).unwrap();
                (p.modes(k, 1).unwrap()[0].frequency_hz - fh).abs() / fh
            })
            .collect();
        println!("k = {k}: harmonic {fh:.4} Hz, relative errors {errs:?}");
        for w in errs.windows(2) {
            let rate = (w[0] / w[1]).log2();
            assert!(rate > 3.5, "k = {k}: convergence rate {rate}");
        }
        assert!(errs[2] < 1e-5);
    }
}

#[test]
fn periodic_mobility_converges_to_harmonic() {
    let mesh = band(1, 2);
    let drive = Patch {
        theta_rad: 0.0,
        z_m: 0.0,
        radius_m: 0.015,
    };
    let d = Damping::default();
    let f = [150.0, 600.0];
    let h = HarmonicModel::new(&mesh)
        .unwrap()
        .receptance(
            &f,
            &drive,
            &[drive],
            &d,
            &HarmonicOptions::default(),
            &DIRECT,
        )
        .unwrap();
    let mut prev = f64::INFINITY;
    for n in [48usize, 96, 192, 384] {
        let p = PeriodicModel::new(&mesh, n, 2)
            .unwrap()
            .receptance(&f, &drive, &[drive], &d, &DIRECT)
            .unwrap();
        let e = (0..f.len())
            .map(|i| rel(p.receptance[0][i], h.receptance[0][i]))
            .fold(0.0, f64::max);
        println!("N = {n}: max relative difference to harmonic {e:e}");
        assert!(e < prev / 2.0, "N = {n}: {e} not below half of {prev}");
        prev = e;
    }
    assert!(prev < 5e-3, "N = 384: {prev}");
}

#[test]
fn modal_superposition_matches_direct_solves() {
    let mesh = band(1, 2);
    let drive = Patch {
        theta_rad: 0.0,
        z_m: 0.0,
        radius_m: 0.012,
    };
    let rec = Patch {
        theta_rad: 0.9,
        z_m: -0.01,
        radius_m: 0.012,
    };
    let d = Damping::default();
    let f: Vec<f64> = (0..12).map(|i| 50.0 + 330.0 * i as f64).collect();
    let modal = SolveOptions {
        solver: Solver::Modal,
        ..SolveOptions::default()
    };
    let p = PeriodicModel::new(&mesh, 10, 2).unwrap();
    let a = p.receptance(&f, &drive, &[drive, rec], &d, &modal).unwrap();
    let b = p
        .receptance(&f, &drive, &[drive, rec], &d, &DIRECT)
        .unwrap();
    let h = HarmonicModel::new(&mesh).unwrap();
    let opts = HarmonicOptions {
        max_order: 60,
        tolerance: 0.0,
    };
    let c = h
        .receptance(&f, &drive, &[drive, rec], &d, &opts, &modal)
        .unwrap();
    let e = h
        .receptance(&f, &drive, &[drive, rec], &d, &opts, &DIRECT)
        .unwrap();
    for r in 0..2 {
        for (i, fr) in f.iter().enumerate() {
            assert!(
                rel(a.receptance[r][i], b.receptance[r][i]) < 1e-6,
                "periodic r{r} {fr} Hz"
            );
            assert!(
                rel(c.receptance[r][i], e.receptance[r][i]) < 1e-6,
                "harmonic r{r} {fr} Hz"
            );
        }
    }
}
