"""Many fits or FE runs over Dask (``dask.distributed``).

Each task is one fit (:func:`fit_many`) or one FE run (:func:`fe_many`;
:func:`fe_fit_many` chains an FE run and a fit of its mobility per design
variant); the fits are gathered into the batch summary form (``tyrefit.summary/1``, the
rows ``tyrefit.batch`` returns) with :func:`tyrefit.summarize`. The same code
runs on a ``LocalCluster`` or on any cluster scheduler: only the ``Client``
changes. Results travel between processes by pickling (``Frf`` and
``FitResult`` pickle exactly).

    from dask.distributed import Client, LocalCluster
    import tyrefit.distributed as td

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        summary = td.fit_many(client, "ring", files, tyre="tyre.toml")
    summary["rows"][0]["parameters"]["kr_n_m2"]

Dask itself is not a dependency of tyrefit: install ``dask[distributed]``.
"""

from __future__ import annotations

from typing import Any, Mapping, Optional, Sequence

from ._native import FitResult, Frf, TyrefitError, fe, fit, pressure_from_name, summarize


def fit_task(model: str, data: Any, tyre: Any = None, options: Optional[Mapping[str, Any]] = None):
    """One fit, for a task: the :class:`FitResult`, or the :class:`TyrefitError`
    (returned, not raised, so that one bad file becomes a failed row of the
    summary and the others finish, as in ``tyrefit batch``). ``data`` that
    is itself an error (a failed FE run's) is passed on."""
    if isinstance(data, BaseException):
        return data
    try:
        return fit(model, data, tyre, **dict(options or {}))
    except TyrefitError as e:
        return e


def fe_task(tyre: Any, options: Optional[Mapping[str, Any]] = None) -> Frf:
    """One FE run, for a task: ``tyrefit.fe(tyre, **options)``."""
    return fe(tyre, **dict(options or {}))


def fit_many(
    client: Any,
    model: str,
    data: Sequence[Any],
    tyre: Any = None,
    *,
    tyres: Optional[Sequence[Any]] = None,
    labels: Optional[Sequence[str]] = None,
    pressures_bar: Optional[Sequence[Optional[float]]] = None,
    out: Optional[str] = None,
    **options: Any,
) -> dict:
    """Fit ``model`` to every item of ``data`` (paths or :class:`Frf`), one
    Dask task per fit on ``client``, and gather the results into the batch
    summary (:func:`tyrefit.summarize`; written into ``out`` when given).

    ``tyre`` is shared by every fit; ``tyres`` gives one per item instead.
    Each item's inflation pressure (``pressures_bar``, else read from names
    like ``tyre_2.0bar.csv``) is set in its tyre description as ``tyrefit
    batch`` sets it (``fit(..., pressure_bar=p)``), so the summary equals the
    batch's. ``options`` are those of :func:`tyrefit.fit`. A fit that fails
    is a row with status ``failed`` and its error.
    """
    n = len(data)
    if tyres is not None and len(tyres) != n:
        raise TyrefitError(f"tyres: {len(tyres)} descriptions for {n} data")
    per_tyre = list(tyres) if tyres is not None else [tyre] * n
    files = [_name(d) for d in data]
    if pressures_bar is None:
        # as tyrefit batch reads them: from names like tyre_2.0bar.csv
        pressures = [pressure_from_name(f) for f in files]
    else:
        if len(pressures_bar) != n:
            raise TyrefitError(f"pressures_bar: {len(pressures_bar)} values for {n} data")
        pressures = list(pressures_bar)
    per_options = [dict(options, pressure_bar=p) if p is not None else dict(options) for p in pressures]
    futures = client.map(fit_task, [model] * n, list(data), per_tyre, per_options, pure=False)
    results = client.gather(futures)
    return summarize(
        results,
        model=model,
        labels=list(labels) if labels is not None else None,
        files=files,
        pressures_bar=pressures,
        tyre=tyre if isinstance(tyre, str) else None,
        out=out,
    )


def _name(d: Any) -> str:
    """The file name of a data item (a path, or an Frf read from a file)."""
    if isinstance(d, Frf):
        return d.source_path or ""
    return str(d)


def fe_fit_many(
    client: Any,
    model: str,
    tyres: Sequence[Any],
    tyre: Any = None,
    *,
    labels: Optional[Sequence[str]] = None,
    pressures_bar: Optional[Sequence[Optional[float]]] = None,
    fe: Optional[Mapping[str, Any]] = None,
    out: Optional[str] = None,
    **options: Any,
) -> dict:
    """A design study: one FE run per tyre description (``tyres``, e.g. one
    per inflation pressure or material), then ``model`` fitted to each FE
    mobility, gathered into the batch summary (``tyrefit.summary/1``, with
    the trends against ``pressures_bar``). Every FE run and every fit is
    its own Dask task; a fit task takes its FE run's future, so the FE
    results stay on the workers and only the fits come back. ``fe`` are the
    options of :func:`tyrefit.fe` (shared), ``options`` those of
    :func:`tyrefit.fit`; ``tyre`` is the fit's tyre description (None for
    the SDOF). With ``pressures_bar``, each fit's tyre is set to its
    pressure (as ``tyrefit batch`` does) and each FE run gets
    ``pressure_pa`` (its inflated state) unless ``fe`` gives one.
    """
    n = len(tyres)
    for name, given in [("labels", labels), ("pressures_bar", pressures_bar)]:
        if given is not None and len(given) != n:
            raise TyrefitError(f"{name}: {len(given)} values for {n} tyres")
    pressures = list(pressures_bar) if pressures_bar is not None else [None] * n
    fe_options = []
    fit_options = []
    for p in pressures:
        o = dict(fe or {})
        if p is not None and "pressure_pa" not in o:
            o["pressure_pa"] = p * 1e5
        fe_options.append(o)
        fit_options.append(dict(options, pressure_bar=p) if p is not None else dict(options))
    frfs = client.map(fe_task_or_error, list(tyres), fe_options, pure=False)
    fits = client.map(fit_task, [model] * n, frfs, [tyre] * n, fit_options, pure=False)
    results = client.gather(fits)
    return summarize(
        results,
        model=model,
        labels=list(labels) if labels is not None else [f"variant {i + 1}" for i in range(n)],
        files=[""] * n,
        pressures_bar=pressures,
        tyre=tyre if isinstance(tyre, str) else None,
        out=out,
    )


def fe_task_or_error(tyre: Any, options: Optional[Mapping[str, Any]] = None):
    """One FE run for a task, its :class:`TyrefitError` returned rather than raised."""
    try:
        return fe_task(tyre, options)
    except TyrefitError as e:
        return e


def fe_many(client: Any, tyres: Sequence[Any], **options: Any) -> list:
    """One FE run per tyre description (a design study), one Dask task each:
    the :class:`Frf` of each, in order. ``options`` are those of
    :func:`tyrefit.fe`."""
    futures = client.map(fe_task, list(tyres), [dict(options)] * len(tyres), pure=False)
    return client.gather(futures)


__all__ = ["fit_task", "fe_task", "fit_many", "fe_many", "fe_fit_many", "FitResult"]
