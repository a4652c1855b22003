#!/usr/bin/env python3
"""sdypy-EMA against `tyrefit poles` on the measured beam (not run in CI).

Runs sdypy-EMA's LSCF (+ its pole selection and LSFD) and `tyrefit poles` on
the same data — the 3 accelerance FRFs of
`measurements/pyuff_hist_measurement_uff58_frf.uff`, lines 10…999 Hz (990
lines; sdypy's `lower=10, upper=1000` keeps lines 0…999 and zeroes those below
10 Hz) — to the same model orders: sdypy's `pol_order_high=60` fits the
denominator degrees 2, 4, …, 120, which is `tyrefit poles --max-order 120`.

Prints the modes of both and the timings side by side (best of --repeat runs,
wall clock and CPU): sdypy-EMA's LSCF alone and with its pole selection and
LSFD, the whole `tyrefit poles` process, and from the bench binary
`examples/poles_bench.rs` tyrefit's LSCF sweep alone and its whole estimate.
With --write-reference it writes the sdypy numbers to
tests/data/sdypy_beam_poles.json (read by tests/poles.rs).

Usage (through benches/poles_vs_sdypy.sh, which makes the venv):
    python benches/poles_vs_sdypy.py --tyrefit target/release/tyrefit \
        --bench target/release/examples/poles_bench [--repeat 7] [--write-reference]
"""

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from importlib import metadata

os.environ.setdefault("TQDM_DISABLE", "1")  # sdypy-EMA's progress bars
import numpy as np
import pyuff
import scipy.signal
from sdypy import EMA

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
UFF = os.path.join(ROOT, "measurements", "pyuff_hist_measurement_uff58_frf.uff")
LOWER, UPPER, POL_ORDER_HIGH = 10, 1000, 60


def load():
    sets = pyuff.UFF(UFF).read_sets()
    frf = np.array([s["data"] for s in sets])
    freq = np.real(sets[0]["x"])
    return freq, frf


def approx_frequencies(freq, frf):
    """Peaks of the summed |FRF| above LOWER (independent of tyrefit): scipy
    find_peaks with a 10 dB prominence on 20 log10(sum |H|)."""
    level = 20 * np.log10(np.sum(np.abs(frf), axis=0) + 1e-300)
    m = (freq >= LOWER) & (freq < UPPER)
    idx, _ = scipy.signal.find_peaks(level[m], prominence=10.0)
    return [float(f) for f in freq[m][idx]]


def best_of(fn, repeat, children=False):
    """Best wall-clock and best CPU time (of this process, or of its children)
    over `repeat` calls, and the last result."""
    best, best_cpu = float("inf"), float("inf")
    out = None
    who = resource.RUSAGE_CHILDREN if children else resource.RUSAGE_SELF
    for _ in range(repeat):
        r0 = resource.getrusage(who)
        t0 = time.perf_counter()
        out = fn()
        t = time.perf_counter() - t0
        r1 = resource.getrusage(who)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        best, best_cpu = min(best, t), min(best_cpu, cpu)
    return best, best_cpu, out


def run_sdypy(freq, frf, approx, repeat):
    def model():
        return EMA.Model(frf=frf, freq=freq, lower=LOWER, upper=UPPER,
                         pol_order_high=POL_ORDER_HIGH, frf_form="accelerance")

    def lscf():
        m = model()
        m.get_poles(method="lscf", show_progress=False)
        return m

    def full():
        m = lscf()
        m.select_closest_poles(approx)
        m.get_constants(method="lsfd", f_lower=LOWER, f_upper=UPPER - 1)
        return m

    t_lscf = best_of(lscf, repeat)[:2]
    t_full_wall, t_full_cpu, m = best_of(full, repeat)
    modes = [
        {"frequency_hz": float(f), "damping_ratio": float(z),
         "modal_constants_abs": [float(abs(a)) for a in m.A[:, i]]}
        for i, (f, z) in enumerate(zip(m.nat_freq, m.nat_xi))
    ]
    return t_lscf, (t_full_wall, t_full_cpu), modes


def run_tyrefit(exe, repeat):
    """`tyrefit poles` as a process (read the UFF file, LSCF, stabilisation,
    selection, LSFD, JSON on standard output), single-threaded."""
    cmd = [exe, "poles", UFF, "--band", f"{LOWER}:{UPPER - 1}",
           "--max-order", str(2 * POL_ORDER_HIGH), "--json", "-"]
    env = dict(os.environ, RAYON_NUM_THREADS="1")

    def call():
        return subprocess.run(cmd, check=True, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.DEVNULL).stdout
    wall, cpu, out = best_of(call, repeat, children=True)
    doc = json.loads(out)
    return (wall, cpu), doc["modes"], " ".join(cmd[1:-2]).replace(ROOT + os.sep, "")


def run_bench_binary(exe, repeat):
    """The bench binary `examples/poles_bench.rs`: best-of-`repeat` wall times
    of tyrefit's LSCF sweep alone (TLS and LS denominators), of the whole
    estimate (sweep, stabilisation, selection, LSFD) and of reading the file."""
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run([exe, str(repeat)], check=True, env=env, stdout=subprocess.PIPE,
                         text=True).stdout
    return {k: float(v) for k, v in (line.split() for line in out.splitlines())}


def load_average():
    try:
        return os.getloadavg()
    except OSError:
        return (float("nan"),) * 3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tyrefit", default=os.path.join(ROOT, "target", "release", "tyrefit"))
    ap.add_argument("--bench", default=os.path.join(ROOT, "target", "release", "examples", "poles_bench"))
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--write-reference", action="store_true")
    args = ap.parse_args()

    freq, frf = load()
    approx = approx_frequencies(freq, frf)
    load_before = load_average()
    t_lscf, t_full, sd_modes = run_sdypy(freq, frf, approx, args.repeat)
    t_ty, ty_modes, ty_call = run_tyrefit(args.tyrefit, args.repeat)
    bench = run_bench_binary(args.bench, 4 * args.repeat) if os.path.exists(args.bench) else {}
    load_after = load_average()

    versions = {p: metadata.version(p) for p in ("sdypy-EMA", "pyuff", "numpy", "scipy")}
    versions["python"] = platform.python_version()
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "default")
    print(f"versions: {versions}; OPENBLAS_NUM_THREADS={threads}")
    print(f"approximate frequencies given to select_closest_poles: {approx}")
    print(f"{'sdypy f_n (Hz)':>15} {'zeta':>11} | {'tyrefit f_n (Hz)':>17} {'zeta':>11} | {'df/f':>9} {'dzeta/zeta':>10}")
    for s in sd_modes:
        t = min(ty_modes, key=lambda m: abs(m["frequency_hz"] - s["frequency_hz"]))
        df = (t["frequency_hz"] - s["frequency_hz"]) / s["frequency_hz"]
        dz = (t["damping_ratio"] - s["damping_ratio"]) / s["damping_ratio"]
        print(f"{s['frequency_hz']:15.4f} {s['damping_ratio']:11.4e} | {t['frequency_hz']:17.4f} "
              f"{t['damping_ratio']:11.4e} | {df:9.2e} {dz:10.3f}")
    extra = [m for m in ty_modes
             if min(abs(m["frequency_hz"] - s["frequency_hz"]) for s in sd_modes) > 1.0]
    for m in extra:
        print(f"{'-':>15} {'-':>11} | {m['frequency_hz']:17.4f} {m['damping_ratio']:11.4e} | (tyrefit only)")
    print(f"\ntimes (best of {args.repeat}; wall clock and CPU; load average {load_before[0]:.2f} before, "
          f"{load_after[0]:.2f} after, {os.cpu_count()} CPUs):")
    print(f"  {'':58} {'wall (ms)':>10} {'CPU (ms)':>10}")
    rows = [("sdypy-EMA LSCF (get_poles)", t_lscf),
            ("sdypy-EMA LSCF + select_closest_poles + LSFD", t_full),
            ("tyrefit poles (process: read UFF, LSCF, selection, LSFD)", t_ty)]
    for name, (w, c) in rows:
        print(f"  {name:58} {w * 1e3:10.1f} {c * 1e3:10.1f}")
    print(f"  ratio sdypy LSCF / whole tyrefit command: {t_lscf[0] / t_ty[0]:.1f}x wall, "
          f"{t_lscf[1] / t_ty[1]:.1f}x CPU; sdypy LSCF+selection+LSFD / tyrefit: "
          f"{t_full[0] / t_ty[0]:.1f}x wall, {t_full[1] / t_ty[1]:.1f}x CPU")

    for key, name in (("lscf_tls", "tyrefit LSCF sweep (TLS, bench binary)"),
                      ("lscf_ls", "tyrefit LSCF sweep (LS, bench binary)"),
                      ("estimate", "tyrefit estimate (sweep + selection + LSFD)"),
                      ("load", "tyrefit reading the UFF file")):
        if key in bench:
            print(f"  {name:58} {bench[key] * 1e3:10.2f} {'':>10}")
    if "lscf_tls" in bench:
        print(f"  ratio sdypy LSCF / tyrefit LSCF: {t_lscf[0] / bench['lscf_tls']:.1f}x (TLS), "
              f"{t_lscf[0] / bench['lscf_ls']:.1f}x (LS) wall; sdypy LSCF+selection+LSFD / "
              f"tyrefit estimate: {t_full[0] / bench['estimate']:.1f}x wall")

    if args.write_reference:
        ref = {
            "source": "benches/poles_vs_sdypy.py (sdypy-EMA reference for tests/poles.rs)",
            "file": "measurements/pyuff_hist_measurement_uff58_frf.uff",
            "versions": versions,
            "call": (f"EMA.Model(frf=frf, freq=freq, lower={LOWER}, upper={UPPER}, "
                     f"pol_order_high={POL_ORDER_HIGH}, frf_form='accelerance'); "
                     "get_poles(method='lscf', show_progress=False); "
                     f"select_closest_poles({approx}); "
                     f"get_constants(method='lsfd', f_lower={LOWER}, f_upper={UPPER - 1})"),
            "equivalent_tyrefit_call": ty_call,
            "modes": sd_modes,
        }
        path = os.path.join(ROOT, "tests", "data", "sdypy_beam_poles.json")
        with open(path, "w") as f:
            json.dump(ref, f, indent=2)
            f.write("\n")
        print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())
