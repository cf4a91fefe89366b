"""Reading a study store: :func:`open_study` opens ``study.zarr`` as an ``xarray.Dataset``.

The store's layout is :mod:`vbi.study.layout`'s, its integrity records
:mod:`vbi.study.integrity`'s, and their verification :mod:`vbi.study.verify`'s; the names other
code imports from this module (``verify_store``, ``VerifyReport``, the status values) are
those modules'.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import xarray as xr

from ..rundir import writer
from ..validate import ConfigError

# the names of the store's layout, integrity records and verification, importable from here as
# they were before those jobs had modules of their own
from .integrity import (  # noqa: F401
    FAULT_ENV,
    RECORD_FORMAT,
    TEMPLATE_RECORD,
    batch_record,
    create,
    file_digest,
    remove_path,
    remove_temporaries,
    render_template,
    repair_template,
    replace_atomically,
    reset_batch,
    unique_tmp,
    write_region,
)
from .layout import (  # noqa: F401
    DONE,
    FAILED,
    INTEGRITY,
    MANIFEST,
    PENDING,
    STORE,
    ZARR_FORMAT,
    batch_variables,
    encoding,
    factor_columns,
    git_commit,
    history_coords,
    mapped_name,
    read_region,
    template,
)
from .verify import RESTART, CheckedStore, ReadState, VerifyReport, checked_store, store_path, verify_store  # noqa: F401

__all__ = ["DONE", "FAILED", "PENDING", "STORE", "VerifyReport", "open_study", "open_verified", "read_verified",
           "store_path", "verify_store"]


def open_study(path: str | Path, verify: bool = True) -> xr.Dataset:
    """Open a study store from its run dir or the ``study.zarr`` path.

    The factors are coordinates on ``sample``, and every per-sample variable (factors,
    scalar outputs, status, design matrix) is loaded: they are small, and selection
    (``st.where(st.speed_kmh > 250, drop=True)``) and grouping (``st.daf.groupby("irregularity_class")``)
    then work as on any in-memory dataset.  Time histories stay lazy (dask) until used.  A study
    with ``study.realizations`` > 1 has its outputs on ``(sample, realization)``
    (``st.daf.mean("realization")``) and their statistics as ``<output>_stats`` on
    ``(sample, statistic)`` (``st.daf_stats.sel(statistic="max")``), loaded as well.

    Parameters
    ----------
    verify : check the store against its integrity records first (reads every file once).
        Samples of a damaged or unrecorded batch then read as pending, with NaN outputs and a
        warning; ``attrs["verification"]`` is the check's first line.  Only verified bytes are
        read: a batch written after the check, or rewritten while it is read (a run of the study
        going on), reads as pending too, and ``attrs["verification"]`` and a warning say that
        the store is being written (by the holder of the run dir's lock).  A store written
        without records opens with a warning that it cannot be verified.

    Raises
    ------
    FileNotFoundError : no store there.
    vbi.ConfigError : not a study store, an incomplete one, or damaged template files (the
        factor values cannot be trusted; rerunning the study rebuilds them).
    """
    p = store_path(path)
    if not p.exists():
        raise FileNotFoundError(f"{path}: no {STORE} there")
    return read_verified(p, verify_store(p) if verify else None)


def open_verified(path: str | Path, report: VerifyReport | None) -> xr.Dataset:
    """Open the store at ``path`` (``study.zarr``) as :func:`open_study` does, given its
    verification ``report`` (None: unverified, read as it is)."""
    return read_verified(store_path(path), report)


def read_verified(p: Path, report: VerifyReport | None) -> xr.Dataset:
    """The store ``p`` (``study.zarr``) as its verification ``report`` accepted it (None: as it is).

    Warnings name the caller of this function's caller (``open_study`` or ``run_study``)."""
    if report is not None:
        if report.state == "legacy":
            warnings.warn(f"{p} was written without integrity records (an older vbi): its data cannot be "
                          "verified", UserWarning, stacklevel=3)
        elif report.state != "checked" or report.template_bad:
            raise ConfigError(report.summary())
    if report is None or report.state != "checked":
        return _read(p)
    if report.untrusted():
        warnings.warn(f"{report.summary()}\nthe samples of these batches read as pending", UserWarning,
                      stacklevel=3)
    # only what was verified is read: a batch that was not committed then, or that changed since (a run
    # writing the store), reads as pending; the read is repeated until one saw no batch change
    store = checked_store(p, report)
    state = store.state
    while True:
        before = set(state.changed)
        ds = _read(store)
        if state.changed == before:
            break
        state.hide(state.changed_batches())
    state.strict = True      # a history chunk read later that changed since raises, never reads as NaN
    notes = []
    if state.changed:
        changed = sorted(state.changed_batches())
        notes.append(f"{len(changed)} batches changed while read, read as pending")
        warnings.warn(f"{p}: {len(changed)} batches changed while the store was read (a run of the study is "
                      f"writing it): they read as pending: {', '.join(map(report.batches, changed[:10]))}",
                      UserWarning, stacklevel=3)
    who = writer(p.parent)
    if who is not None:
        notes.append(f"being written by {who}")
        warnings.warn(f"{p} is being written by {who}: it is read as verified now, and samples of batches that "
                      "are being written read as pending", UserWarning, stacklevel=3)
    ds.attrs["verification"] = "; ".join([report.summary().splitlines()[0], *notes])
    return ds


def _read(source) -> xr.Dataset:
    """The store at ``source`` (a path or a zarr store): factors as coordinates, the per-sample
    variables loaded, the rest lazy."""
    # opened without dask: the small per-sample variables are read whole, one zarr read each (through
    # dask, one task per chunk, it takes three times as long); the rest become dask arrays on the store's chunks
    ds = xr.open_zarr(source, consolidated=True, chunks=None)
    factors = [f["name"] for f in json.loads(ds.attrs.get("study_config", "{}")).get("factors", [])]
    ds = ds.set_coords([f for f in factors if f in ds.data_vars])
    small = {"sample", "parameter", "realization", "statistic"}
    for name in [k for k, v in ds.variables.items() if not set(v.dims) <= small and k not in ds.xindexes]:
        ds[name] = ds[name].chunk(ds[name].encoding.get("preferred_chunks", {}))
    for var in ds.variables.values():      # after the assignments above, which replace variables
        if set(var.dims) <= small:
            var.load()
    return ds
