"""The study store: one zarr dataset, created as a template and filled by region writes.

Layout (dims ``sample`` and, for kept histories, ``time`` and the vehicle's ``wheel``/``dof``):
every factor as a ``(sample,)`` variable in its units, the raw design matrix, every output,
``status`` (0 pending, 1 done, -1 failed) and ``error``.  The ``sample`` chunk is the batch of
one Dask task, so tasks never share a chunk; a task writes its outputs first and its
``status`` last, which makes a batch either fully recorded or pending again after a kill.
Missing chunks read as the fill value (NaN / pending), so the template costs only metadata.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

import dask.array as da
import numpy as np
import xarray as xr
import zarr

from .. import __version__
from ..results import SIGN_CONVENTION
from ..validate import ConfigError, get
from .design import factor_values
from .spec import ERROR_CHARS, StudySpec, output_meta

STORE = "study.zarr"
PENDING, DONE, FAILED = 0, 1, -1
ZARR_FORMAT = 2   # widest reader support (zarr-python 2 and 3, other languages)


def git_commit() -> str:
    """The package's git commit, or ``unknown`` outside a checkout."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent, capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def factor_columns(spec: StudySpec, X: np.ndarray) -> dict[str, np.ndarray]:
    """The values every sample uses, per factor (relative factors multiplied by the base value)."""
    return {f.name: factor_values(f, X[:, j], get(spec.base, f.key) if f.relative else None)
            for j, f in enumerate(spec.factors)}


def history_coords(spec: StudySpec) -> dict[str, tuple]:
    """Coordinates of the extra history dims (wheel, dof) from the base run's vehicle."""
    if not spec.histories or spec.model != "vbi":
        return {}
    from ..vehicles import build_vehicle

    veh = build_vehicle(spec.base)
    return {"wheel": ("wheel", np.arange(veh.n_wheels), {"units": "1", "long_name": "wheel (axle) index, 0 = leading"}),
            "dof": ("dof", np.array(veh.dof_names, dtype=str),
                    {"units": "1", "long_name": "vehicle degree of freedom"}),
            "dof_units": ("dof", np.array(veh.dof_units, dtype=str), {"units": "1", "long_name": "unit of each DOF"})}


def template(spec: StudySpec, X: np.ndarray, time: np.ndarray | None) -> xr.Dataset:
    """The full study dataset with lazy (never computed) output arrays."""
    n, b = X.shape[0], spec.batch_size
    cols = factor_columns(spec, X)
    data = {}
    for f in spec.factors:
        attrs = {"units": f.units, "long_name": spec.long_names.get(f.name, f.key), "config_key": f.key,
                 "kind": "discrete" if f.discrete else ("relative" if f.relative else "continuous")}
        if f.discrete:
            attrs["levels"] = json.dumps(list(f.levels))
        else:
            attrs["range"] = [f.low, f.high]
        data[f.name] = xr.Variable("sample", cols[f.name], attrs)
    data["design_matrix"] = xr.Variable(("sample", "parameter"), X, {
        "units": "1", "long_name": "design matrix in design space (level index on [0, n) for discrete factors; "
                                   "multiplier for relative factors)"})
    hcoords = history_coords(spec)
    sizes = {k: len(v[1]) for k, v in hcoords.items()}
    for name in (*spec.outputs, *spec.histories):
        dims, units, long_name = output_meta(spec, name)
        dims = ("sample", *dims)
        shape = [n, *(time.size if d == "time" else sizes[d] for d in dims[1:])]
        arr = da.full(shape, np.nan, chunks=(b, *shape[1:]), dtype=float)
        data[name] = xr.Variable(dims, arr, {"units": units, "long_name": long_name})
    data["status"] = xr.Variable("sample", da.zeros(n, chunks=b, dtype=np.int8), {
        "units": "1", "long_name": "sample status", "flag_values": [FAILED, PENDING, DONE],
        "flag_meanings": "failed pending done"})
    data["error"] = xr.Variable("sample", da.full(n, "", chunks=b, dtype=f"<U{ERROR_CHARS}"), {
        "units": "1", "long_name": "error message of a failed sample"})
    coords = {"sample": ("sample", np.arange(n), {"units": "1", "long_name": "sample index"}),
              "parameter": ("parameter", [f.name for f in spec.factors], {"units": "1", "long_name": "factor"})}
    needed = {d for name in spec.histories for d in output_meta(spec, name)[0]}
    coords.update({k: v for k, v in hcoords.items() if v[0] in needed})
    if time is not None:
        coords["time"] = ("time", time, {"units": "s", "long_name": "time (first axle at the bridge entrance at 0)"})
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({
        "title": f"vbi study {spec.name}",
        "description": spec.description,
        "study": spec.name,
        "design": spec.design,
        "n": spec.n,
        "seed": spec.seed,
        "second_order": int(spec.second_order),
        "n_samples": n,
        "batch_size": b,
        "model": spec.model,
        "fingerprint": spec.fingerprint,
        "study_config": json.dumps(spec.identity(), default=str),
        "config": json.dumps(spec.base),
        "sign_convention": SIGN_CONVENTION,
        "vbi_version": __version__,
        "git_commit": git_commit(),
        "notes": spec.notes,
        "history_note": "histories are linearly interpolated on a common time grid; NaN after a run ends",
    })
    return ds


def encoding(ds: xr.Dataset, batch: int) -> dict:
    enc = {}
    for name, var in ds.data_vars.items():
        chunks = tuple(batch if d == "sample" else s for d, s in zip(var.dims, var.shape))
        enc[name] = {"chunks": chunks}
    return enc


def create(path: Path, ds: xr.Dataset, batch: int) -> None:
    """Write the template's metadata and the known variables (factors, design, coordinates)."""
    ds.to_zarr(path, mode="w-", compute=False, consolidated=True, zarr_format=ZARR_FORMAT,
               encoding=encoding(ds, batch))


def check_existing(path: Path, spec: StudySpec) -> np.ndarray | None:
    """Status of an existing store of this study (None if there is none).

    A store of a different study, or anything else at the path, stops the run untouched.
    """
    if not path.exists():
        return None
    try:
        group = zarr.open_group(str(path), mode="r", zarr_format=ZARR_FORMAT)
        fingerprint = group.attrs.get("fingerprint")
        status = np.asarray(group["status"][:])
    except Exception as exc:  # noqa: BLE001 - any unreadable content is "not our store"
        raise ConfigError(f"{path} exists but is not a readable vbi study store ({exc}); "
                          "move it away or choose another run dir (hydra.run.dir=...)") from None
    if fingerprint != spec.fingerprint:
        other = group.attrs.get("study", "?")
        raise ConfigError(
            f"{path} holds a different study ({other!r}, fingerprint {fingerprint}) than this one "
            f"({spec.name!r}, {spec.fingerprint}): its design, factors, outputs or base run differ. "
            "Nothing was changed; run in another dir (hydra.run.dir=...) or delete the store to start over")
    if status.size != spec.n_samples:
        raise ConfigError(f"{path}: has {status.size} samples, this study has {spec.n_samples}")
    return status


def read_region(path: Path, names: list[str], start: int, stop: int) -> dict[str, np.ndarray]:
    group = zarr.open_group(str(path), mode="r", zarr_format=ZARR_FORMAT)
    return {k: np.asarray(group[k][start:stop]) for k in names}


def write_region(path: Path, start: int, arrays: dict[str, np.ndarray], status: np.ndarray,
                 errors: np.ndarray) -> None:
    """Write one batch: outputs and errors first, ``status`` last (the commit of the batch)."""
    group = zarr.open_group(str(path), mode="r+", zarr_format=ZARR_FORMAT)
    stop = start + status.size
    for name, arr in arrays.items():
        group[name][start:stop] = arr
    group["error"][start:stop] = errors
    group["status"][start:stop] = status
