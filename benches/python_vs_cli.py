#!/usr/bin/env python3
"""`tyrefit.fit` from Python against the command line on the ring fit, side by side.

Both do the same work on the same data: read the shipped measurement, fit the
ring (the global search included) and write the `tyrefit.fit/1` document —
the command line as `tyrefit fit --model ring --tyre T FILE --json OUT` (one
process per run, so its start-up is counted), Python as
`tyrefit.fit("ring", FILE, tyre=T)` and writing `to_json()` (in one running
interpreter, the import not counted). The runs alternate (CLI, Python, CLI,
…) so that a change in the machine's load hits both alike; the medians and
their ratio are printed with the load average. Not run by CI (it is a
benchmark, not a test); the README reports a run.

    python benches/python_vs_cli.py [--runs 21] [--tyrefit target/release/tyrefit]

needs the `tyrefit` package installed in the interpreter (`pip install .`)
and the release binary (`cargo build --release`).
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import tyrefit

ROOT = pathlib.Path(__file__).resolve().parents[1]
TYRE = "measurements/165-70R13.toml"
DATA = "measurements/ring_2.0bar_synthetic.csv"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=21, help="runs of each (odd: a true median)")
    ap.add_argument("--tyrefit", default=str(ROOT / "target" / "release" / "tyrefit"),
                    help="the command-line binary")
    ap.add_argument("--model", default="ring")
    args = ap.parse_args()
    os.chdir(ROOT)
    exe = pathlib.Path(args.tyrefit)
    if not exe.is_file():
        sys.exit(f"{exe}: missing; run `cargo build --release` first")
    with tempfile.TemporaryDirectory() as tmp:
        cli_out = pathlib.Path(tmp) / "cli.json"
        py_out = pathlib.Path(tmp) / "py.json"
        cmd = [str(exe), "fit", "--model", args.model, "--tyre", TYRE, DATA, "--json", str(cli_out)]

        def run_cli():
            t = time.perf_counter()
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            return time.perf_counter() - t

        def run_py():
            t = time.perf_counter()
            r = tyrefit.fit(args.model, DATA, tyre=TYRE)
            py_out.write_text(r.to_json() + "\n")
            return time.perf_counter() - t

        def run_start():
            # the process start-up alone (what the CLI pays and Python does not)
            t = time.perf_counter()
            subprocess.run([str(exe), "--version"], check=True, stdout=subprocess.DEVNULL)
            return time.perf_counter() - t

        run_cli(), run_py()  # warm the page cache and the allocator
        if cli_out.read_text() != py_out.read_text():
            sys.exit("the two documents differ: not the same work")
        load0 = os.getloadavg()
        cli_t, py_t, start_t = [], [], []
        for i in range(args.runs):
            start_t.append(run_start())
            # alternate which goes first, so neither always follows the other
            if i % 2 == 0:
                cli_t.append(run_cli())
                py_t.append(run_py())
            else:
                py_t.append(run_py())
                cli_t.append(run_cli())
        load1 = os.getloadavg()
    c, p, s0 = statistics.median(cli_t), statistics.median(py_t), statistics.median(start_t)
    print(f"{args.model} fit of {DATA}, {args.runs} runs each, alternating")
    print(f"  command line  median {c * 1e3:8.1f} ms  (min {min(cli_t) * 1e3:.1f}, max {max(cli_t) * 1e3:.1f})")
    print(f"  tyrefit.fit   median {p * 1e3:8.1f} ms  (min {min(py_t) * 1e3:.1f}, max {max(py_t) * 1e3:.1f})")
    print(f"  CLI start-up  median {s0 * 1e3:8.1f} ms  (tyrefit --version)")
    print(f"  Python / CLI = {p / c:.3f} (medians); {min(py_t) / min(cli_t):.3f} (minima); "
          f"{p / (c - s0):.3f} against the CLI less its start-up")
    print(f"  load average {load0[0]:.2f} before, {load1[0]:.2f} after; {os.cpu_count()} CPUs")


if __name__ == "__main__":
    main()
