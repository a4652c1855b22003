//! Command-line behaviour found wanting by a day-one user review (session 3):
//! each test reproduces a finding and checks the fix.

// Some helpers are used only by the tests of findings fixed on another branch
// (clippy -D warnings on this branch); drop this when both are merged.
#![allow(dead_code)]

use std::process::{Command as StdCommand, Stdio};

use assert_cmd::Command;

fn tyrefit() -> Command {
    Command::cargo_bin("tyrefit").unwrap()
}

fn bin() -> std::path::PathBuf {
    assert_cmd::cargo::cargo_bin("tyrefit")
}

const TYRE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/measurements/165-70R13.toml");
const MEAS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/measurements/ring_2.0bar_synthetic.csv"
);
const TRUTH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/reference/ring_2.0bar_truth.json"
);

fn stderr_of(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

/// `tyrefit … | head -1`: the reader closes the pipe early; no panic (101).
#[test]
fn closed_stdout_pipe_is_not_a_panic() {
    for args in [
        vec![
            "modes",
            "--params",
            TRUTH,
            "--model",
            "ring",
            "--max-order",
            "10000",
        ],
        vec!["schema"],
        vec!["resonances", MEAS],
    ] {
        let mut child = StdCommand::new(bin())
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take()); // the reader is gone before anything is written
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_ne!(out.status.code(), Some(101), "{args:?}: {err}");
    }
}

/// A full disk on stdout is an error naming stdout, not a panic.
#[test]
fn full_stdout_is_an_error() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        return; // not Linux
    };
    let out = StdCommand::new(bin())
        .args(["schema"])
        .stdout(full)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("stdout"), "{err}");
}
