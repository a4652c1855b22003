"""tyrefit for Python: identify tyre vibration model parameters from a
measured or finite-element driving-point mobility.

numpy arrays in and out; every function raises :class:`TyrefitError` (a
``ValueError``) with the command line's message when the data, an option or
a fit is wrong. The long calls (fits, batches, FE solves) release the GIL;
Ctrl-C stops an FE run between frequency lines.

>>> import tyrefit
>>> y = tyrefit.load("measurements/ring_2.0bar_synthetic.csv")
>>> r = tyrefit.fit("ring", y, tyre="measurements/165-70R13.toml")
>>> r.parameters["kr_n_m2"]                                  # doctest: +SKIP

Modes as poles of one or more FRFs (LSCF, stabilisation, LSFD):
:func:`tyrefit.poles`.

Many fits or FE runs over Dask: :func:`tyrefit.distributed.fit_many` and
:func:`tyrefit.distributed.fe_many` (one task per fit or FE run, gathered
into the batch summary with :func:`summarize`).
"""

from ._native import (
    FitCollection,
    FitResult,
    Frf,
    Poles,
    TyrefitError,
    __version__,
    batch,
    fe,
    fit,
    load,
    modes,
    poles,
    pressure_from_name,
    resonances,
    simulate,
    summarize,
    write,
)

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
    "summarize",
    "write",
]
