"""The README's Python examples run as written: the notebook example (load,
fit, plot measured against fitted) and the Dask pattern."""

import contextlib
import io
import re

import numpy as np

from conftest import ROOT, need


def python_blocks():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Python\n"):text.index("## Commands\n")]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_notebook_example_plots_measured_and_fitted():
    matplotlib = need("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    code = python_blocks()[0]
    assert len(code.strip().splitlines()) <= 10
    plt.close("all")
    shown = []
    show, plt.show = plt.show, lambda *a, **k: shown.append(plt.gcf())
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, "README.md (notebook example)", "exec"), {})
    finally:
        plt.show = show
    assert len(shown) == 1
    lines = shown[0].axes[0].get_lines()
    assert [l.get_label() for l in lines] == ["measured", "ring fit"]
    measured, fitted = (l.get_ydata() for l in lines)
    band = (lines[0].get_xdata() >= 20) & (lines[0].get_xdata() <= 400)
    # the fit follows the measurement (synthetic: 1 % noise) to well under 1 dB rms
    assert np.sqrt(np.mean((measured[band] - fitted[band]) ** 2)) < 0.2
    kr, se, status = out.getvalue().split()
    assert abs(float(kr) / 1.244e6 - 1) < 0.01 and float(se) < 0.01 * float(kr) and status == "fitted"
    plt.close("all")


def test_dask_pattern_runs():
    need("distributed")
    code = python_blocks()[1]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md (Dask pattern)", "exec"), {})
    rows = out.getvalue().strip().splitlines()
    assert len(rows) == 6  # five pressures and the slope
    assert all(r.endswith(" ok") for r in rows[:5])
    assert float(rows[5]) > 0  # kr rises with pressure
