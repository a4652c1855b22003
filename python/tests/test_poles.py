"""tyrefit.poles: modes as the poles of FRFs (LSCF, stabilisation, LSFD),
against a closed-form modal model and against `tyrefit poles`."""

import numpy as np
import pytest

import tyrefit

# three modes: natural frequency (Hz), damping ratio ζ
MODES = [(80.0, 0.01), (150.0, 0.02), (260.0, 0.015)]


def modal_frfs(n_responses=2):
    """Receptances H_o(ω) = Σ_m r_om/(iω − s_m) + r*_om/(iω − s*_m) (docs/poles.md §7)
    of known poles s_m = −ζω_n + iω_n√(1−ζ²) and residues r_om, on one grid."""
    f = np.arange(1.0, 400.0, 0.5)
    iw = 2j * np.pi * f
    s = np.array([-z * 2 * np.pi * fn + 1j * 2 * np.pi * fn * np.sqrt(1 - z * z) for fn, z in MODES])
    rng = np.random.default_rng(3)
    r = (rng.uniform(0.5, 2.0, (n_responses, len(MODES)))
         * np.exp(1j * rng.uniform(-0.3, 0.3, (n_responses, len(MODES))))) * 1e-3
    h = [sum(r[o, m] / (iw - s[m]) + np.conj(r[o, m]) / (iw - np.conj(s[m])) for m in range(len(MODES)))
         for o in range(n_responses)]
    return f, s, r, [tyrefit.Frf(f, x, quantity="receptance") for x in h]


def test_closed_form_modes_are_recovered():
    f, s, r, frfs = modal_frfs()
    p = tyrefit.poles(frfs, max_order=20)
    assert isinstance(p, tyrefit.Poles) and len(p) == 3
    for a in [p.frequency_hz, p.damping_ratio, p.loss_factor]:
        assert a.dtype == np.float64 and a.shape == (3,)
    assert p.pole_rad_s.dtype == np.complex128 and p.stability_count.dtype == np.int64
    assert p.modal_constants.dtype == np.complex128 and p.modal_constants.shape == (3, 2)
    fn = np.array([m[0] for m in MODES])
    z = np.array([m[1] for m in MODES])
    np.testing.assert_allclose(p.frequency_hz, fn, rtol=1e-8)
    np.testing.assert_allclose(p.damping_ratio, z, rtol=1e-6)
    np.testing.assert_allclose(p.loss_factor, 2 * p.damping_ratio, rtol=1e-15)
    np.testing.assert_allclose(p.pole_rad_s, s, rtol=1e-8)
    # the residues, per FRF (columns), to the exact ones
    np.testing.assert_allclose(p.modal_constants, r.T, rtol=1e-6)
    # the reconstruction is the data
    assert all(x["relative_error"] < 1e-6 for x in p.frfs)
    rec = p.reconstructed
    assert len(rec) == 2 and rec[0].quantity == "receptance"
    m = p.modes[0]
    assert set(m) >= {"frequency_hz", "damping_ratio", "loss_factor", "modal_constants", "stability_count"}


def test_quantity_does_not_change_the_poles():
    # the same FRFs as mobility (Y = iωH): the same poles and residues
    _, _, r, frfs = modal_frfs()
    a = tyrefit.poles(frfs, max_order=20)
    b = tyrefit.poles([x.to("mobility") for x in frfs], max_order=20)
    np.testing.assert_allclose(b.frequency_hz, a.frequency_hz, rtol=1e-9)
    np.testing.assert_allclose(b.damping_ratio, a.damping_ratio, rtol=1e-6)
    np.testing.assert_allclose(b.modal_constants, a.modal_constants, rtol=1e-5)


@pytest.mark.parametrize("args", [[], ["--band", "5:200", "--max-order", "40"]])
def test_file_matches_cli_json(cli, tmp_path, args):
    path = "measurements/beam_accelerance_reim.csv"
    out = tmp_path / "poles.json"
    cli("poles", path, *args, "--json", out)
    kw = {}
    if args:
        kw = dict(band=(5, 200), max_order=40)
    p = tyrefit.poles(path, **kw)
    assert p.to_json() + "\n" == out.read_text()
    assert p.document()["schema"] == "tyrefit.poles/1"
    np.testing.assert_array_equal(p.frequency_hz, [m["frequency_hz"] for m in p.document()["modes"]])
    # an Frf read from the file gives the same modes
    q = tyrefit.poles(tyrefit.load(path), **kw)
    np.testing.assert_array_equal(q.frequency_hz, p.frequency_hz)


def test_all_poles_document(cli, tmp_path):
    path = "measurements/beam_accelerance_reim.csv"
    out = tmp_path / "poles.json"
    cli("poles", path, "--max-order", "20", "--all-poles", "--json", out)
    p = tyrefit.poles(path, max_order=20)
    assert p.to_json(all_poles=True) + "\n" == out.read_text()
    assert [o["order"] for o in p.orders] == list(range(2, 21, 2))


def test_pole_errors():
    _, _, _, frfs = modal_frfs()
    with pytest.raises(tyrefit.TyrefitError, match="max_order"):
        tyrefit.poles(frfs, max_order=7)
    with pytest.raises(tyrefit.TyrefitError, match="dataset 5 out of range"):
        tyrefit.poles(frfs, datasets=[5])
    with pytest.raises(tyrefit.TyrefitError, match="different frequency grid"):
        tyrefit.poles([frfs[0], frfs[1].band(10, 300)])
    with pytest.raises(tyrefit.TyrefitError, match="denominator"):
        tyrefit.poles(frfs, denominator="svd")
    with pytest.raises(tyrefit.TyrefitError, match="no_such.uff"):
        tyrefit.poles("measurements/no_such.uff")
    # one of the FRFs chosen by index
    one = tyrefit.poles(frfs, datasets=[1], max_order=20)
    assert one.modal_constants.shape == (3, 1)
