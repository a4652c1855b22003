"""Shared fixtures: the repository root (tests run there, so that relative
paths in documents are the command line's) and the tyrefit command-line
binary built by `cargo test --release` (or `TYREFIT_BIN`)."""

import importlib
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
TYRE = "measurements/165-70R13.toml"
RING = "measurements/ring_2.0bar_synthetic.csv"


@pytest.fixture(autouse=True)
def _at_root(monkeypatch):
    monkeypatch.chdir(ROOT)


@pytest.fixture(scope="session")
def cli():
    """Run the tyrefit binary: cli(args...) -> CompletedProcess (text)."""
    exe = pathlib.Path(os.environ.get("TYREFIT_BIN", ROOT / "target" / "release" / "tyrefit"))
    if not exe.is_file():
        pytest.fail(f"{exe}: the tyrefit binary is missing: run `cargo build --release` (or set TYREFIT_BIN)")

    def run(*args, check=True):
        p = subprocess.run([str(exe), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"tyrefit {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p

    return run


def need(module):
    """Import an optional test dependency (pyuff, distributed, matplotlib):
    skip the test module when it is missing, except under CI
    (TYREFIT_CI=1, set by .ci/run), where a missing install step fails."""
    if os.environ.get("TYREFIT_CI"):
        return importlib.import_module(module)
    return pytest.importorskip(module)
