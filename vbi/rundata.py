"""Reading and checking the netCDF datasets vbi writes: a run's ``result.nc`` (against the result
contract of :mod:`vbi.results`), the file ``vbi-collect`` writes, and any other netCDF-4 file of vbi's
(a study's ``sensitivity.nc``).

Every reader names the file and what is wrong with it in one :class:`ResultError`: missing,
empty, truncated, damaged, foreign, or not a vbi result.  ``vbi-collect`` skips such a job;
``vbi-report`` stops with the message.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import xarray as xr

from .results import VARIABLES

RESULT_NAME = "result.nc"
COLLECTED_TITLE = "vbi collected multirun"    # the title of what vbi-collect writes: it replaces only that
ENGINE = "h5netcdf"
# writes (vbi-run) a run's 68 variables in 40 ms and reads them in 20 ms, h5netcdf in 160 and
# 170 ms (it looks up every dimension scale again for each variable); a file it cannot open is
# opened again with h5netcdf, whose HDF5 errors say what is wrong with it (truncated, damaged, foreign)
FAST_ENGINE = "netcdf4"
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


class ResultError(ValueError):
    """A result file that cannot be read or is not a vbi result; ``str()`` names the file and
    what is wrong with it."""

    def __init__(self, path: Path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = path, reason


def open_netcdf(path: str | Path, load: bool = False) -> xr.Dataset:
    """Open a netCDF-4 file vbi wrote (read into memory if ``load``, else lazily: close it).

    Raises
    ------
    ResultError
        The file is missing, a directory, empty, truncated or damaged, or not netCDF-4; the
        message names the file and which of these it is.
    """
    path = Path(path)
    if path.is_dir():
        raise ResultError(path, "is a directory, not a netCDF file")
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise ResultError(path, f"cannot be read ({exc.strerror or exc})") from None
    if size == 0:
        raise ResultError(path, "empty file (0 bytes), not a netCDF file")
    ds = None
    if head.startswith(_HDF5_SIGNATURE):      # the netCDF library would also read netCDF-3 files
        try:
            ds = xr.open_dataset(path, engine=FAST_ENGINE)
        except Exception:  # noqa: BLE001, S110 - it says little more than "HDF error": h5py below
            pass
    if ds is None:
        try:
            ds = xr.open_dataset(path, engine=ENGINE)
        except Exception as exc:  # noqa: BLE001 - h5py / h5netcdf raise OSError, ValueError, KeyError ...
            raise ResultError(path, _unreadable(head, exc)) from None
    if load:
        with ds:
            _load(ds, path)
    return ds


def open_result(path: str | Path, load: bool = False) -> tuple[xr.Dataset, dict]:
    """Open a ``result.nc`` (as :func:`open_netcdf`) and check it against the result contract
    of :mod:`vbi.results`; return the dataset and its recorded configuration.

    Raises
    ------
    ResultError
        As :func:`open_netcdf`, or the file is not a vbi result: no recorded ``config`` JSON
        object, none of vbi's variables, or one of them with other dimensions than the
        contract's or not numeric.
    """
    path = Path(path)
    ds = open_netcdf(path)
    try:
        cfg = _check_contract(ds, path)
        if load:
            _load(ds, path)
    except BaseException:
        ds.close()
        raise
    if load:
        ds.close()   # in memory now: the file handle is not needed
    return ds, cfg


def collected_by_vbi(path: Path) -> bool:
    """Whether ``path`` is a netCDF file that vbi-collect wrote (and may therefore replace)."""
    try:
        ds = open_netcdf(path)
    except ResultError:
        return False
    with ds:
        return ds.attrs.get("title") == COLLECTED_TITLE


def damaged(path: Path, exc: Exception) -> ResultError:
    """The error of a file that opened but whose data cannot be read (``exc``, what reading it raised)."""
    return ResultError(path, f"damaged netCDF file: its data cannot be read ({one_line(exc)})")


def one_line(exc: Exception) -> str:
    """An exception's message on one line (its type's name if it has none)."""
    return " ".join(str(exc).split()) or type(exc).__name__


def _load(ds: xr.Dataset, path: Path) -> None:
    try:
        ds.load()
    except Exception as exc:  # noqa: BLE001 - a damaged data block fails only when it is read
        raise damaged(path, exc) from None


def _unreadable(head: bytes, exc: Exception) -> str:
    text = str(exc)
    if head.startswith(b"CDF"):
        return "a netCDF-3 file; vbi results are netCDF-4 (HDF5) files"
    m = re.search(r"truncated file: eof = (\d+).*stored_eof = (\d+)", text)
    if m:
        return (f"truncated netCDF file ({m.group(1)} of its {m.group(2)} bytes; an interrupted copy "
                "or write?)")
    if not head.startswith(_HDF5_SIGNATURE):
        return "not a netCDF file (no netCDF-4/HDF5 signature)"
    return f"damaged netCDF file ({one_line(exc)})"


def _check_contract(ds: xr.Dataset, path: Path) -> dict:
    ours = [n for n in ds.variables if n in VARIABLES]
    text = ds.attrs.get("config")
    if text is None:
        if not ours:
            names = ", ".join(map(str, list(ds.variables)[:8])) or "no variables"
            raise ResultError(path, "not a vbi result: no recorded configuration (attribute 'config') and "
                                    f"none of vbi's result variables (it holds: {names})")
        raise ResultError(path, "no recorded configuration (attribute 'config'): not written by vbi-run "
                                "or vbi.simulate")
    try:
        cfg = json.loads(text)
    except (TypeError, ValueError):
        cfg = None
    if not isinstance(cfg, dict):
        raise ResultError(path, "its attribute 'config' is not a JSON object (the recorded configuration "
                                "of a vbi result)")
    if not ours:
        raise ResultError(path, "not a vbi result: none of vbi's result variables "
                                "(peak_midspan_displacement, daf, ...) is in it")
    for name in ours:
        dims = VARIABLES[name][0]
        var = ds[name]
        if var.dims != dims:
            raise ResultError(path, f"variable {name!r} has dimensions {var.dims}; in a vbi result it has {dims}")
        if var.dtype.kind not in "biuf":
            raise ResultError(path, f"variable {name!r} is of type {var.dtype}, not numeric")
    return cfg
