"""Errors: TyrefitError (a ValueError) with the command line's message."""

import numpy as np
import pytest

import tyrefit
from conftest import RING, TYRE


def cli_error(cli, *args):
    p = cli(*args, check=False)
    assert p.returncode == 2, p
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("tyrefit: error: "), p.stderr
    return line[len("tyrefit: error: "):]


def test_is_a_value_error():
    assert issubclass(tyrefit.TyrefitError, ValueError)


def test_missing_file_same_message_as_cli(cli):
    with pytest.raises(tyrefit.TyrefitError) as e:
        tyrefit.load("measurements/no_such_file.csv")
    assert str(e.value) == cli_error(cli, "inspect", "measurements/no_such_file.csv")
    assert "measurements/no_such_file.csv" in str(e.value)


def test_non_monotonic_file_same_message_as_cli(cli, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("frequency_hz,re,im\n10,1,0\n20,1,0\n15,1,0\n")
    with pytest.raises(tyrefit.TyrefitError) as e:
        tyrefit.fit("sdof", bad)
    msg = cli_error(cli, "fit", "--model", "sdof", bad)
    assert str(e.value) == msg
    assert "strictly increasing" in msg and "bad.csv" in msg


def test_nan_in_file_names_the_line(cli, tmp_path):
    bad = tmp_path / "nan.csv"
    bad.write_text("frequency_hz,re,im\n10,1,0\n20,nan,0\n30,1,0\n")
    with pytest.raises(tyrefit.TyrefitError) as e:
        tyrefit.load(bad)
    assert str(e.value) == cli_error(cli, "inspect", bad)


def test_arrays_validated_like_a_file():
    f = np.array([10.0, 20.0, 30.0])
    with pytest.raises(tyrefit.TyrefitError, match=r"point 2 \(20 Hz\): value is NaN or infinite"):
        tyrefit.Frf(f, np.array([1, np.nan, 1], dtype=complex))
    with pytest.raises(tyrefit.TyrefitError, match="point 3: frequency 15 Hz is not above the previous 20 Hz"):
        tyrefit.Frf([10.0, 20.0, 15.0], [1, 1, 1])
    with pytest.raises(tyrefit.TyrefitError, match="3 frequencies but 2 values"):
        tyrefit.Frf(f, [1, 1])
    with pytest.raises(tyrefit.TyrefitError, match="point 1: frequency -1 Hz"):
        tyrefit.Frf([-1.0, 1.0], [1, 1])
    with pytest.raises(tyrefit.TyrefitError, match="no data points"):
        tyrefit.Frf([], [])
    with pytest.raises(tyrefit.TyrefitError, match="unknown quantity `speed`"):
        tyrefit.Frf(f, [1, 1, 1], quantity="speed")


def test_bad_options_name_the_option():
    with pytest.raises(tyrefit.TyrefitError, match=r"^band `400:20`: need 0 ≤ LO < HI"):
        tyrefit.fit("ring", RING, tyre=TYRE, band=(400, 20))
    with pytest.raises(tyrefit.TyrefitError, match="prominence_db"):
        tyrefit.fit("ring", RING, tyre=TYRE, prominence_db=-1)
    with pytest.raises(tyrefit.TyrefitError, match="unknown model"):
        tyrefit.fit("donut", RING, tyre=TYRE)
    with pytest.raises(tyrefit.TyrefitError, match="not both"):
        tyrefit.fit("ring", RING, tyre=TYRE, resonances=[100.0])
    with pytest.raises(tyrefit.TyrefitError, match="needs a tyre description: give tyre="):
        tyrefit.fit("ring", RING)
    with pytest.raises(TypeError):
        tyrefit.fit("ring", RING, tyre=TYRE, bnd=(20, 400))


def test_bad_search_option_same_message_as_cli(cli):
    msg = cli_error(cli, "fit", "--model", "ring", "--tyre", TYRE, RING, "--ambiguity-db", "-1")
    with pytest.raises(tyrefit.TyrefitError) as e:
        tyrefit.fit("ring", RING, tyre=TYRE, ambiguity_db=-1.0)
    # the option by its keyword, as the command line by its flag
    assert "ambiguity_db" in str(e.value) and "--ambiguity-db" in msg


def test_no_panic_reaches_python():
    # odd, huge or empty inputs are errors, never a Rust panic (which would
    # raise pyo3's PanicException, not a TyrefitError)
    with pytest.raises(tyrefit.TyrefitError):
        tyrefit.simulate("ring", {"radius_m": 0.3}, [100.0])
    with pytest.raises(tyrefit.TyrefitError):
        tyrefit.modes("plate", {}, max_order=3)
    with pytest.raises(tyrefit.TyrefitError):
        tyrefit.fit("sdof", tyrefit.Frf([1.0, 2.0], [1.0, 1.0]))
    with pytest.raises(tyrefit.TyrefitError):
        tyrefit.resonances(tyrefit.Frf([1.0, 2.0, 3.0], [0.0, 0.0, 0.0]))


def test_too_few_resonances_message(cli):
    msg = cli_error(cli, "fit", "--model", "ring", "--tyre", TYRE, RING, "--band", "300:320")
    with pytest.raises(tyrefit.TyrefitError) as e:
        tyrefit.fit("ring", RING, tyre=TYRE, band=(300, 320))
    # the library's words where the command line names its flags
    assert str(e.value) == msg.replace("(lower --prominence-db or widen --band)",
                                       "(lower the prominence threshold or widen the band)")
