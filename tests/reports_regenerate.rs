//! The committed reports under `reports/` are regenerated with the commands
//! that made them (the README's main command, the batch, and the fits of
//! `reports/fe-165-70R13/README.md`, `reports/fe-165-70R13-table4/README.md`
//! and `reports/fe-165-70R13-patterned/README.md` from the committed FE
//! CSVs) into a
//! temporary directory, and every file is compared byte for byte with the
//! committed one. A refactor that changes no result leaves this test green;
//! one that changes any number, note or layout of a report turns it red.
//!
//! `TYREFIT_UPDATE_REPORTS=1 cargo test --release --test reports_regenerate`
//! writes the regenerated files over the committed ones instead of comparing
//! (after a change that is meant to change a report; review the diff).
//!
//! The FE solves that produced `measurements/fe_165-70R13_*.csv` are not
//! rerun (minutes each: 5–15 CPU minutes for the patterned and Table 4
//! tyres, too long for `.ci/run`); the fits of their committed output are.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Repository root (integration tests run with it as the working directory).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Run `tyrefit ARGS` from the repository root; exit 0, or 2 when the
/// committed report says the fit did not converge (`allow_not_converged`).
fn tyrefit(args: &[&str], allow_not_converged: bool) {
    let out = Command::new(env!("CARGO_BIN_EXE_tyrefit"))
        .current_dir(root())
        .args(args)
        .output()
        .expect("run tyrefit");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let ok = out.status.success()
        || (allow_not_converged
            && out.status.code() == Some(2)
            && stderr.contains("did not converge"));
    assert!(ok, "tyrefit {args:?}: {:?}\n{stderr}", out.status);
}

/// Every file below `dir`, relative to it.
fn files_below(dir: &Path) -> BTreeSet<PathBuf> {
    fn walk(base: &Path, dir: &Path, out: &mut BTreeSet<PathBuf>) {
        for e in std::fs::read_dir(dir).expect("read_dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                walk(base, &p, out);
            } else {
                out.insert(p.strip_prefix(base).expect("below").to_path_buf());
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

/// Each regenerated file equals the committed one; `committed` has no file
/// that was not regenerated (except those in `not_generated`).
fn assert_same_tree(committed: &Path, regenerated: &Path, not_generated: &[&str]) {
    if std::env::var_os("TYREFIT_UPDATE_REPORTS").is_some() {
        for p in files_below(regenerated) {
            let to = committed.join(&p);
            std::fs::create_dir_all(to.parent().expect("a parent")).expect("create_dir_all");
            std::fs::copy(regenerated.join(&p), &to).expect("copy a regenerated file");
        }
    }
    let want: BTreeSet<PathBuf> = files_below(committed)
        .into_iter()
        .filter(|p| !not_generated.iter().any(|n| Path::new(n) == p))
        .collect();
    let got = files_below(regenerated);
    assert_eq!(
        want,
        got,
        "files of {} differ from the regenerated set",
        committed.display()
    );
    for p in &want {
        let a = std::fs::read(committed.join(p)).expect("committed file");
        let b = std::fs::read(regenerated.join(p)).expect("regenerated file");
        if a != b {
            let (a, b) = (String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
            let line = a
                .lines()
                .zip(b.lines())
                .position(|(x, y)| x != y)
                .unwrap_or(a.lines().count().min(b.lines().count()));
            panic!(
                "{}: regenerated file differs from the committed one at line {}:\ncommitted:   {}\nregenerated: {}",
                committed.join(p).display(),
                line + 1,
                a.lines().nth(line).unwrap_or("<end>"),
                b.lines().nth(line).unwrap_or("<end>")
            );
        }
    }
}

fn s(p: &Path) -> String {
    p.to_str().expect("utf-8 temp path").to_string()
}

#[test]
fn readme_main_command_regenerates_ring_report() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("ring_2.0bar_synthetic");
    tyrefit(
        &[
            "fit",
            "--model",
            "all",
            "--tyre",
            "measurements/165-70R13.toml",
            "measurements/ring_2.0bar_synthetic.csv",
            "--out",
            &s(&out),
        ],
        false,
    );
    assert_same_tree(&root().join("reports/ring_2.0bar_synthetic"), &out, &[]);
}

#[test]
fn batch_regenerates_pressure_series_report() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let out = tmp.path().join("pressure-series");
    tyrefit(
        &[
            "batch",
            "--model",
            "ring",
            "--tyre",
            "measurements/pressure-series/tyre.toml",
            "--manifest",
            "measurements/pressure-series/manifest.csv",
            "--out",
            &s(&out),
        ],
        false,
    );
    assert_same_tree(&root().join("reports/pressure-series"), &out, &[]);
}

/// The commands of `reports/fe-165-70R13/README.md`, section "Commands".
#[test]
fn fe_report_fits_regenerate() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    let t = "measurements/165-70R13-fe-consistent.toml";
    let t0 = "measurements/165-70R13.toml";
    let f4 = "kr_n_m2,ktheta_n_m2,mass_per_length_kg_m,ei_n_m2";
    let fp = "bx_n_m,by_n_m,t0x_n_m,t0y_n_m,eta_b,eta_t,s_n_m3";
    let f5 = format!("{f4},ea_n");
    let j = |name: &str| s(&d.join(format!("{name}.json")));
    let o = |name: &str| s(&d.join(name));
    let mut runs: Vec<Vec<String>> = Vec::new();
    for c in ["smooth", "grooved"] {
        let y = format!("measurements/fe_165-70R13_{c}.csv");
        let fit = |model: &str, tyre: &str, extra: &[&str]| -> Vec<String> {
            let mut v: Vec<String> = ["fit", &y, "--model", model, "--tyre", tyre]
                .iter()
                .map(|x| x.to_string())
                .collect();
            v.extend(extra.iter().map(|x| x.to_string()));
            v
        };
        let ring = format!("ring_{c}");
        let plate = format!("plate_{c}");
        runs.push(fit(
            "ring",
            t,
            &["--free", f4, "--json", &j(&ring), "--out", &o(&ring)],
        ));
        runs.push(fit(
            "ring",
            t,
            &[
                "--free",
                "kr_n_m2,ktheta_n_m2",
                "--json",
                &j(&format!("{ring}_kr_ktheta")),
            ],
        ));
        runs.push(fit(
            "ring",
            t,
            &[
                "--free",
                "kr_n_m2,ktheta_n_m2,ei_n_m2",
                "--json",
                &j(&format!("{ring}_kr_ktheta_ei")),
            ],
        ));
        runs.push(fit(
            "ring",
            t0,
            &["--json", &j(&format!("{ring}_2bar-toml"))],
        ));
        runs.push(fit(
            "plate",
            t,
            &["--json", &j(&plate), "--out", &o(&plate)],
        ));
        runs.push(fit(
            "plate",
            t,
            &["--free", fp, "--json", &j(&format!("{plate}_s"))],
        ));
        runs.push(fit(
            "plate",
            t0,
            &["--json", &j(&format!("{plate}_2bar-toml"))],
        ));
    }
    runs.push(
        [
            "fit",
            "measurements/fe_165-70R13_smooth.csv",
            "--model",
            "ring",
            "--tyre",
            t,
            "--free",
            &f5,
            "--prominence-db",
            "0.5",
            "--json",
            &j("ring_smooth_ea"),
        ]
        .iter()
        .map(|x| x.to_string())
        .collect(),
    );
    std::thread::scope(|scope| {
        for chunk in runs.chunks(runs.len().div_ceil(2)) {
            scope.spawn(move || {
                for args in chunk {
                    let a: Vec<&str> = args.iter().map(String::as_str).collect();
                    // three of these stop at the iteration limit (the README says which)
                    tyrefit(&a, true);
                }
            });
        }
    });
    assert_same_tree(&root().join("reports/fe-165-70R13"), d, &["README.md"]);
}

/// The commands of `reports/position-1-2-165-70R13/README.md` (the ring, beam and
/// plate fitted to the FE driving point and transfer, and the transfer predicted
/// from the driving-point fits).
#[test]
fn position_1_2_report_regenerates() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let d = tmp.path();
    let t = "measurements/165-70R13-fe-consistent.toml";
    let f4 = "kr_n_m2,ktheta_n_m2,mass_per_length_kg_m,ei_n_m2";
    for (pos, y) in [
        ("driving_point", "measurements/fe_165-70R13_smooth.csv"),
        ("transfer", "measurements/fe_165-70R13_smooth.receiver.csv"),
    ] {
        let ring = s(&d.join(format!("ring_{pos}.json")));
        let ring_out = s(&d.join(format!("ring_{pos}")));
        let beam = s(&d.join(format!("timoshenko_{pos}.json")));
        let plate = s(&d.join(format!("plate_{pos}.json")));
        tyrefit(
            &[
                "fit", y, "--model", "ring", "--tyre", t, "--free", f4, "--json", &ring, "--out",
                &ring_out,
            ],
            false,
        );
        tyrefit(
            &[
                "fit",
                y,
                "--model",
                "timoshenko",
                "--tyre",
                t,
                "--json",
                &beam,
            ],
            false,
        );
        // the plate's procedure needs the driving point: the transfer fit stops
        tyrefit(
            &["fit", y, "--model", "plate", "--tyre", t, "--json", &plate],
            true,
        );
    }
    for m in ["ring", "timoshenko", "plate"] {
        let params = s(&d.join(format!("{m}_driving_point.json")));
        let out = s(&d.join(format!("{m}_driving_point_at_receiver.csv")));
        tyrefit(
            &[
                "simulate",
                "--params",
                &params,
                "--receiver-theta-rad",
                "0.5236",
                "--freq",
                "20:2000:4",
                "--out",
                &out,
            ],
            false,
        );
    }
    assert_same_tree(
        &root().join("reports/position-1-2-165-70R13"),
        d,
        &["README.md", "compare.py"],
    );
}

/// The fits of `reports/fe-165-70R13-table4/README.md` and
/// `reports/fe-165-70R13-patterned/README.md` (section "Commands"), from the
/// committed FE CSVs. The FE solves themselves (5–15 CPU minutes each) are not
/// rerun here; `fig7_extended.svg` is written by `fig7.py` (Python), not by
/// tyrefit.
#[test]
fn fe_table4_and_patterned_report_fits_regenerate() {
    let tmp = tempfile::tempdir().expect("tempdir");
    let (d4, dp) = (tmp.path().join("table4"), tmp.path().join("patterned"));
    std::fs::create_dir_all(&d4).expect("mkdir");
    std::fs::create_dir_all(&dp).expect("mkdir");
    let f4 = "kr_n_m2,ktheta_n_m2,mass_per_length_kg_m,ei_n_m2";
    let fp = "bx_n_m,by_n_m,t0x_n_m,t0y_n_m,eta_b,eta_t,s_n_m3";
    let (t4, y4) = (
        "measurements/165-70R13-table4.toml",
        "measurements/fe_165-70R13_table4.csv",
    );
    let (t, yp) = (
        "measurements/165-70R13-fe-consistent.toml",
        "measurements/fe_165-70R13_patterned.csv",
    );
    let runs: Vec<Vec<String>> = [
        vec![
            "fit",
            y4,
            "--model",
            "all",
            "--tyre",
            t4,
            "--out",
            &s(&d4.join("all")),
        ],
        vec![
            "fit",
            y4,
            "--model",
            "ring",
            "--tyre",
            t4,
            "--free",
            f4,
            "--prominence-db",
            "0.3",
            "--json",
            &s(&d4.join("ring.json")),
            "--out",
            &s(&d4.join("ring")),
        ],
        vec![
            "fit",
            y4,
            "--model",
            "plate",
            "--tyre",
            t4,
            "--free",
            fp,
            "--json",
            &s(&d4.join("plate_s.json")),
        ],
        vec![
            "fit",
            yp,
            "--model",
            "ring",
            "--tyre",
            t,
            "--free",
            f4,
            "--json",
            &s(&dp.join("ring_patterned.json")),
            "--out",
            &s(&dp.join("ring_patterned")),
        ],
        vec![
            "fit",
            yp,
            "--model",
            "ring",
            "--tyre",
            t,
            "--free",
            "kr_n_m2,ktheta_n_m2",
            "--json",
            &s(&dp.join("ring_patterned_kr_ktheta.json")),
        ],
        vec![
            "fit",
            yp,
            "--model",
            "plate",
            "--tyre",
            t,
            "--json",
            &s(&dp.join("plate_patterned.json")),
            "--out",
            &s(&dp.join("plate_patterned")),
        ],
        vec![
            "fit",
            yp,
            "--model",
            "plate",
            "--tyre",
            t,
            "--free",
            fp,
            "--json",
            &s(&dp.join("plate_patterned_s.json")),
        ],
        vec![
            "fit",
            yp,
            "--model",
            "all",
            "--tyre",
            t,
            "--out",
            &s(&dp.join("all_patterned")),
        ],
    ]
    .iter()
    .map(|v| v.iter().map(|x| x.to_string()).collect())
    .collect();
    std::thread::scope(|scope| {
        for chunk in runs.chunks(runs.len().div_ceil(2)) {
            scope.spawn(move || {
                for args in chunk {
                    let a: Vec<&str> = args.iter().map(String::as_str).collect();
                    tyrefit(&a, false);
                }
            });
        }
    });
    assert_same_tree(
        &root().join("reports/fe-165-70R13-table4"),
        &d4,
        &["README.md"],
    );
    assert_same_tree(
        &root().join("reports/fe-165-70R13-patterned"),
        &dp,
        &["README.md", "fig7.py", "fig7_extended.svg"],
    );
}
