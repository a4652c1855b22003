"""Type stub of ``tyrefit._native``, the compiled module behind ``tyrefit``.

Units are SI in every name (``frequency_hz``, ``kr_n_m2``, ``pressure_pa``);
loss factors are loss factors η (= 2ζ), angles are in rad, levels in dB re
1 m/(N s). Every function raises :class:`TyrefitError` (a ``ValueError``)
with the command line's message for bad data, options or fits; no Rust panic
reaches Python.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Dict, Iterator, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "FitCollection",
    "FitResult",
    "Frf",
    "Poles",
    "TyrefitError",
    "__version__",
    "batch",
    "fe",
    "fit",
    "load",
    "modes",
    "poles",
    "pressure_from_name",
    "resonances",
    "simulate",
    "study",
    "summarize",
    "write",
]

_PathLike = Union[str, "os.PathLike[str]"]
_ModelName = Literal["ring", "plate", "timoshenko", "sdof"]
_QuantityName = Literal["mobility", "accelerance", "receptance"]
#: a band ``(lo_hz, hi_hz)`` or its text ``"20:400"``
_Band = Union[str, Tuple[float, float], Sequence[float]]
#: a tyre file (TOML/JSON) or a dict with the same sections
_Tyre = Union[_PathLike, Mapping[str, Any]]
_FloatArray = npt.ArrayLike

class TyrefitError(ValueError):
    """An error of tyrefit: unreadable or invalid data, an invalid option or
    parameter, an identification that failed. The message is the command
    line's, naming the file, line, parameter or option (options by the
    keyword arguments of these functions: ``band``, ``free``, …)."""

@final
class Frf:
    """A frequency response function: strictly increasing finite frequencies
    (Hz) and finite complex values in the SI unit of its quantity, validated
    like a file (the same messages, with the point number).

    ``Frf(frequency_hz, values, quantity="mobility", unit=None, coherence=None)``:
    ``values`` in ``unit`` (e.g. ``"g/N"``, ``"mm/(N s)"``) are scaled to SI;
    lists and real arrays are accepted (converted to float64/complex128).
    Frf objects pickle exactly (for multiprocessing and Dask)."""

    def __new__(
        cls,
        frequency_hz: _FloatArray,
        values: npt.ArrayLike,
        quantity: _QuantityName | str = "mobility",
        unit: Optional[str] = None,
        coherence: Optional[_FloatArray] = None,
    ) -> Frf: ...
    @property
    def frequency_hz(self) -> npt.NDArray[np.float64]:
        """Frequencies, Hz (float64, shape (n,), strictly increasing)."""
    @property
    def values(self) -> npt.NDArray[np.complex128]:
        """Complex values (complex128, shape (n,)) in the SI unit ``unit``."""
    @property
    def quantity(self) -> str:
        """``mobility``, ``accelerance`` or ``receptance``."""
    @property
    def unit(self) -> str:
        """The SI unit of ``values``: ``m/(N s)``, ``(m/s^2)/N`` or ``m/N``."""
    @property
    def original_unit(self) -> Optional[str]:
        """The unit the source wrote (before the conversion to SI), if any."""
    @property
    def coherence(self) -> Optional[npt.NDArray[np.float64]]:
        """Ordinary coherence per line (float64), or None."""
    @property
    def warnings(self) -> List[str]:
        """What the loader had to assume or fix (dropouts, overridden units, …)."""
    @property
    def metadata(self) -> Dict[str, Any]:
        """Provenance: source_path, format, dataset_index, nodes and
        directions, labels (e.g. an FE run's method and pressure), warnings."""
    @property
    def source_path(self) -> Optional[str]:
        """The file read, if any."""
    def level_db(self) -> npt.NDArray[np.float64]:
        """Level ``20 log10 |value|``, dB re 1 SI unit (mobility: re 1 m/(N s))."""
    def to(self, quantity: _QuantityName | str) -> Frf:
        """The same FRF as another quantity, exactly (``Y = iωH``, ``A = iωY``);
        a 0 Hz line is dropped, with a warning, when dividing by ``iω``."""
    def band(self, lo_hz: float, hi_hz: float) -> Frf:
        """The lines with ``lo_hz ≤ f ≤ hi_hz``."""
    def __len__(self) -> int: ...
    def __eq__(self, other: object, /) -> bool: ...

def load(
    path: _PathLike,
    quantity: Optional[_QuantityName | str] = None,
    unit: Optional[str] = None,
    dataset: Optional[int] = None,
) -> Frf:
    """Read a CSV/delimited-text or UFF58 file (format from the content) as
    ``tyrefit inspect`` understands it; ``quantity``/``unit`` for a file
    that does not say (or to override it, with a warning); ``dataset`` the
    0-based UFF dataset (default: the only FRF)."""

def write(frf: Frf, path: _PathLike) -> None:
    """Write canonical CSV (``.csv``, ``.txt``) or UFF58 ASCII (``.uff``,
    ``.unv``) by the extension, atomically (as ``tyrefit convert``)."""

@final
class FitResult:
    """One model fitted to the data (``tyrefit.fit(model, …)`` with one
    model). Pickles exactly (its documents and data)."""

    @property
    def model(self) -> str:
        """``ring``, ``plate``, ``timoshenko`` or ``sdof``."""
    @property
    def parameters(self) -> Dict[str, float]:
        """Every parameter of the fitted model, SI, by key (``kr_n_m2``, …):
        exactly the ``parameters`` of the command line's ``fit.json``."""
    @property
    def std_error(self) -> Dict[str, float]:
        """Standard errors of the identified parameters (NaN where not computable)."""
    @property
    def status(self) -> Dict[str, str]:
        """How each parameter was obtained: ``fitted``, ``fitted, σ > 100 %``,
        ``from step``, ``undetermined``, ``ambiguous``, ``given``,
        ``derived`` or ``held`` (the command line's table)."""
    @property
    def search(self) -> Optional[Dict[str, Any]]:
        """The global stage's record (the ``search`` block of ``fit.json``):
        starts, seed, ambiguity_db, named_starts, scored, refined, polished,
        best_start, minima (best first: rms_db, cost, parameters, starts,
        from, converged), ambiguous (key, range, minima), at_bound (key,
        value, bound), noise_floor_db; None when no whole-curve stage ran."""
    @property
    def ambiguous(self) -> Dict[str, Tuple[float, float]]:
        """Parameters another minimum within ``ambiguity_db`` puts more than
        10 % away, with their ``(low, high)`` range among the equally good
        minima (SI); empty when the answer is unique."""
    @property
    def free(self) -> List[str]:
        """The identified parameters."""
    @property
    def undetermined(self) -> List[str]:
        """The free parameters the data do not determine."""
    @property
    def resonances(self) -> List[Dict[str, Any]]:
        """Measured resonances matched to model modes: measured_hz, model_hz,
        order, lateral_order, branch, loss_factor."""
    @property
    def residuals(self) -> Optional[Dict[str, Any]]:
        """Level residuals over the fit band: rms_db, max_abs_db, frac,
        points, band_hz, third_octave; None for a fit to natural frequencies."""
    @property
    def notes(self) -> List[str]:
        """Remarks (the loader's warnings first, as ``input: …``)."""
    @property
    def convergence(self) -> Dict[str, Any]:
        """The optimiser's status: converged, iterations, reason, cost."""
    @property
    def converged(self) -> bool:
        """Whether the optimiser converged (else the parameters are its last iterate)."""
    @property
    def source(self) -> Dict[str, Any]:
        """Provenance of the data: path, format, sha256, dataset, quantity, unit."""
    @property
    def data(self) -> Optional[Frf]:
        """The data fitted, or None for a list of natural frequencies."""
    def mobility(self, frequency_hz: _FloatArray) -> npt.NDArray[np.complex128]:
        """The fitted model's mobility, m/(N s), at ``frequency_hz`` (same shape)."""
    def to_json(self) -> str:
        """The ``tyrefit.fit/1`` document, byte for byte what ``tyrefit fit
        --json`` writes (without the final newline)."""
    def document(self) -> Dict[str, Any]:
        """The ``tyrefit.fit/1`` document as a dict."""
    def write_report(self, dir: _PathLike) -> None:
        """Write fit.json, curves.csv, report.html and level.svg into ``dir``
        (as ``tyrefit fit --out``)."""
    def require_converged(self) -> None:
        """Raise :class:`TyrefitError` if the optimiser did not converge."""

@final
class FitCollection(Mapping[str, FitResult]):
    """Several models fitted to the same data (``model="all"`` or a list):
    a mapping from model name to :class:`FitResult`, with the skipped models
    and the best model per one-third-octave band. Pickles exactly."""

    @property
    def fits(self) -> Dict[str, FitResult]:
        """The fitted models by name."""
    @property
    def skipped(self) -> Dict[str, str]:
        """The models that were not fitted, with the reason."""
    @property
    def best_by_band(self) -> List[Dict[str, Any]]:
        """The best model per one-third-octave band: centre_hz, nominal_hz,
        lo_hz, hi_hz, points, best, best_any, rms_db, within_validity."""
    @property
    def data(self) -> Optional[Frf]:
        """The data fitted, or None for a list of natural frequencies."""
    @property
    def converged(self) -> bool:
        """Whether every optimiser converged."""
    def require_converged(self) -> None:
        """Raise :class:`TyrefitError` naming the models that did not converge."""
    def to_json(self) -> str:
        """The ``fit.json`` text of ``tyrefit fit --model all`` (without the final newline)."""
    def write_report(self, dir: _PathLike) -> None:
        """Write fit.json, curves.csv, report.html and level.svg into ``dir``."""
    def __getitem__(self, name: str, /) -> FitResult: ...
    def __iter__(self) -> Iterator[str]: ...
    def __len__(self) -> int: ...

def fit(
    model: Union[_ModelName, Literal["all"], str, Sequence[str]],
    data: Union[_PathLike, Frf, None] = None,
    tyre: Optional[_Tyre] = None,
    *,
    band: Optional[_Band] = None,
    free: Union[str, Sequence[str], None] = None,
    orders: Union[str, Sequence[int], None] = None,
    refine: bool = True,
    resonances: Union[str, Sequence[Union[float, Tuple[float, int]]], None] = None,
    high_band: Optional[_Band] = None,
    bx_by_ratio: float = 2.0,
    prominence_db: float = 1.0,
    radial_share_threshold: float = 0.3,
    dataset: Optional[int] = None,
    quantity: Optional[_QuantityName | str] = None,
    unit: Optional[str] = None,
    pressure_bar: Optional[float] = None,
    starts: Optional[int] = None,
    seed: Optional[int] = None,
    ambiguity_db: Optional[float] = None,
    receiver_theta_rad: Optional[float] = None,
    resonances_from: Optional[Literal["auto", "poles", "peaks"]] = None,
) -> Any:
    """Identify a model's parameters, as ``tyrefit fit``; one model gives a
    :class:`FitResult`, ``"all"`` or a list a :class:`FitCollection`.

    ``data``: a CSV/UFF file (``dataset``, ``quantity``, ``unit`` as
    ``load``) or an :class:`Frf`; or ``resonances=[114, (137, 2), …]``
    (natural frequencies, optionally with their order) instead. ``tyre``: a
    tyre file or a dict of its sections (needed by all but the SDOF).
    Options as the command line's flags: ``band`` (``(20, 400)`` or
    ``"20:400"``), ``free``, ``orders``, ``refine`` (False: ``--no-refine``),
    ``high_band``, ``bx_by_ratio``, ``prominence_db``,
    ``radial_share_threshold``; the global stage's ``starts`` (default 32),
    ``seed`` (1) and ``ambiguity_db`` (0.1); ``resonances_from`` (``auto``,
    ``poles`` or ``peaks``: where the first stage takes the resonances from);
    ``receiver_theta_rad`` (the
    response's angle from the drive, 0 for the driving point; default what
    the data file says, else the tyre's ``[rig] receiver_theta_rad``);
    ``pressure_bar`` sets the tyre's inflation pressure as ``tyrefit batch``
    does. The GIL is released during the fit."""

def simulate(
    model: Optional[_ModelName | str],
    parameters: Union[Mapping[str, float], FitResult],
    frequency_hz: _FloatArray,
    *,
    quantity: _QuantityName | str = "mobility",
    max_harmonic: Optional[int] = None,
    tolerance: Optional[float] = None,
    method: str = "harmonic",
    nodes: int = 360,
    receiver_theta_rad: Optional[float] = None,
) -> npt.NDArray[np.complex128]:
    """A model's mobility (or accelerance, receptance) at ``frequency_hz``
    (complex128, same shape), as ``tyrefit simulate``: ``parameters`` a dict
    (SI, by key; give ``model``) or a :class:`FitResult` (``model`` may be
    None). ``method``/``nodes``: the Timoshenko beam's ``fd``/``fd-exact``
    finite-difference forms; ``receiver_theta_rad`` moves the receiver that
    many rad from the drive (ring, beam; the plate's ``x_m``)."""

def modes(
    model: Optional[_ModelName | str],
    parameters: Union[Mapping[str, float], FitResult],
    *,
    max_order: int = 10,
    max_lateral_order: Optional[int] = None,
    method: str = "harmonic",
    nodes: int = 360,
) -> List[Dict[str, Any]]:
    """Natural frequencies (dicts: order, lateral_order, branch,
    frequency_hz, radial_share, loss_factor) up to circumferential order
    ``max_order`` (the plate's lateral orders up to ``max_lateral_order``),
    as ``tyrefit modes --json``."""

def resonances(
    frf: Union[Frf, _PathLike],
    *,
    band: Optional[_Band] = None,
    prominence_db: float = 1.0,
) -> List[Dict[str, Any]]:
    """The peaks of |Y| (dicts: frequency_hz, level_db, loss_factor (the
    half-power one, or None), prominence_db, bandwidth_lines), as
    ``tyrefit resonances --json``."""

@final
class Poles:
    """The modes of one or more FRFs as poles (poly-reference LSCF over
    model orders 2, 4, …, N, stabilisation, automatic selection, LSFD
    modal constants; docs/poles.md §7), as ``tyrefit poles``."""

    @property
    def frequency_hz(self) -> npt.NDArray[np.float64]:
        """Natural frequencies ``|s|/2π`` of the selected modes, Hz (by frequency)."""
    @property
    def damping_ratio(self) -> npt.NDArray[np.float64]:
        """Damping ratios ``ζ = −Re s/|s|``."""
    @property
    def loss_factor(self) -> npt.NDArray[np.float64]:
        """Loss factors ``η = 2ζ``."""
    @property
    def pole_rad_s(self) -> npt.NDArray[np.complex128]:
        """The poles ``s``, rad/s."""
    @property
    def stability_count(self) -> npt.NDArray[np.int64]:
        """Number of model orders at which each mode is stable."""
    @property
    def modal_constants(self) -> npt.NDArray[np.complex128]:
        """LSFD residues ``r_om`` of ``H_o = Σ_m r_om/(iω − s_m) + r*_om/(iω − s*_m)
        + LR_o/ω² + UR_o`` (receptance form), shape (modes, FRFs)."""
    @property
    def modes(self) -> List[Dict[str, Any]]:
        """Every selected mode as a dict (as in the ``tyrefit.poles/1`` document)."""
    @property
    def frfs(self) -> List[Dict[str, Any]]:
        """Per FRF: quantity, lower_residual, upper_residual, relative_error, level_error_db."""
    @property
    def reconstructed(self) -> List[Frf]:
        """The LSFD reconstruction of each FRF on the band's lines."""
    @property
    def labels(self) -> List[str]:
        """A label per FRF (``dataset i (ref r, resp p)``)."""
    @property
    def band_hz(self) -> Tuple[float, float]:
        """First and last line used, Hz."""
    @property
    def lines(self) -> int:
        """Number of lines used."""
    @property
    def sampling_time_s(self) -> float:
        """``Δt = 1/(2 f_max)``, s."""
    @property
    def min_count(self) -> int:
        """The smallest stability count a selected mode needs."""
    @property
    def orders(self) -> List[Dict[str, Any]]:
        """Every model order's poles with their stability class (the diagram)."""
    def to_json(self, all_poles: bool = False) -> str:
        """The ``tyrefit.poles/1`` document as ``tyrefit poles --json``
        writes it (without the final newline); ``all_poles``: ``--all-poles``."""
    def document(self, all_poles: bool = False) -> Dict[str, Any]:
        """The document as a dict."""
    def __len__(self) -> int: ...

def poles(
    data: Union[_PathLike, Frf, Sequence[Frf]],
    *,
    band: Optional[_Band] = None,
    max_order: int = 80,
    datasets: Union[str, Sequence[int], None] = None,
    min_count: Optional[int] = None,
    denominator: Literal["tls", "ls"] = "tls",
    quantity: Optional[_QuantityName | str] = None,
    unit: Optional[str] = None,
) -> Poles:
    """Natural frequencies, damping ratios and modal constants of every FRF
    dataset of a file at once (or of the :class:`Frf` objects given, on one
    grid), as ``tyrefit poles``: ``band``, ``max_order`` (even, ≤ 400),
    ``datasets`` (``"all"`` or 0-based indices), ``min_count``,
    ``denominator`` (``tls`` or ``ls``), ``quantity``/``unit`` for a file."""

def batch(
    model: _ModelName | str,
    files_or_manifest: Union[_PathLike, Sequence[_PathLike]],
    tyre: _Tyre,
    *,
    out: Optional[_PathLike] = None,
    band: Optional[_Band] = None,
    free: Union[str, Sequence[str], None] = None,
    orders: Union[str, Sequence[int], None] = None,
    refine: bool = True,
    prominence_db: float = 1.0,
    radial_share_threshold: float = 0.3,
    quantity: Optional[_QuantityName | str] = None,
    unit: Optional[str] = None,
    progress: Optional[Callable[[int, int], None]] = None,
    starts: Optional[int] = None,
    seed: Optional[int] = None,
    ambiguity_db: Optional[float] = None,
) -> Dict[str, Any]:
    """Fit one model to a series of files in parallel, as ``tyrefit batch``:
    the ``tyrefit.summary/1`` document (schema, model, tyre, failed, rows,
    trends) as a dict; with ``out`` the reports, summary.csv/json,
    trend.svg and index.html are written there. ``progress(done, total)``
    is called as files finish. The GIL is released meanwhile."""

def summarize(
    results: Sequence[Union[FitResult, BaseException]],
    *,
    model: Optional[_ModelName | str] = None,
    labels: Optional[Sequence[str]] = None,
    files: Optional[Sequence[str]] = None,
    pressures_bar: Optional[Sequence[Optional[float]]] = None,
    tyre: Optional[str] = None,
    out: Optional[_PathLike] = None,
) -> Dict[str, Any]:
    """Gather fits (e.g. from Dask tasks) into the batch summary
    (``tyrefit.summary/1``, with trends against pressure); an exception in
    ``results`` is a failed row with its message. ``out``: write
    summary.csv/json, trend.svg and index.html there."""

def pressure_from_name(name: str) -> Optional[float]:
    """The pressure in bar a file name carries (``tyre_2.0bar.csv`` → 2.0),
    as ``tyrefit batch`` reads it, or None."""

def fe(
    tyre: _Tyre,
    *,
    method: Literal["periodic", "harmonic", "full"] = "periodic",
    frequency_hz: Union[str, _FloatArray, None] = None,
    sectors: Optional[int] = None,
    patch_radius_m: Optional[float] = None,
    grooved: bool = False,
    solver: Optional[Literal["modal", "direct"]] = None,
    receiver: bool = False,
    pressure_pa: Optional[float] = None,
    prestress: Optional[Literal["linear", "nonlinear"]] = None,
) -> Frf:
    """The finite-element radial mobility of a tyre, as ``tyrefit fe``:
    ``frequency_hz`` a grid ``"LO:HI:STEP"`` (default ``"20:2000:4"``) or an
    array; ``receiver=True`` gives the ``[fe] receiver``'s transfer mobility
    instead of the driving point's. About the inflated state at
    ``pressure_pa`` (default ``[fe] pressure_pa``, else ``[rig]
    pressure_pa``, else 0 = unstressed) computed ``linear`` or
    ``nonlinear`` (default ``[fe] prestress``, else nonlinear;
    docs/prestress.md §5.1). The GIL is released; Ctrl-C stops the run
    between frequency lines (KeyboardInterrupt)."""

def study(
    tyre: _Tyre,
    pressures_bar: Union[str, Sequence[float]],
    out: _PathLike,
    *,
    method: Literal["periodic", "harmonic"] = "periodic",
    grooved: bool = False,
    frequency_hz: Union[str, _FloatArray, None] = None,
    sectors: Optional[int] = None,
    prestress: Optional[Literal["linear", "nonlinear"]] = None,
    compare_prestress: bool = False,
    reference_bar: float = 2.0,
    models: Optional[Sequence[str]] = None,
    model_pressure: bool = True,
    fit_reports: bool = True,
    starts: Optional[int] = None,
    seed: Optional[int] = None,
    ambiguity_db: Optional[float] = None,
    progress: Optional[Callable[[int, int, float, str], None]] = None,
) -> Dict[str, Any]:
    """The paper's pressure study of a tyre, as ``tyrefit study``: at each of
    ``pressures_bar`` the FE mobility about the inflated state, the
    ``models`` (default ring and plate) fitted to it, the fitted parameters
    against pressure with their trends, the model comparison at
    ``reference_bar`` (and with ``compare_prestress`` the other pre-stress
    method's level difference there). Everything is written into ``out``;
    returns the ``tyrefit.study/1`` summary as a dict. ``progress(done,
    total, pressure_bar, stage)`` is called after each stage. The GIL is
    released; Ctrl-C stops the FE sweep between frequency lines."""
