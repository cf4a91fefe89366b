"""Reading and checking a report's inputs: a study's ``study.zarr`` and ``sensitivity.nc``, a
run's ``result.nc``.

Inputs are checked before anything is written: a damaged or foreign one stops the report with
one :class:`vbi.ConfigError` naming the file and what is wrong.
"""
from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import xarray as xr

from ..rundata import RESULT_NAME, ResultError, one_line, open_netcdf, open_result
from ..validate import ConfigError

STUDY_STORE = "study.zarr"
RUN_RESULT = RESULT_NAME
SENSITIVITY = "sensitivity.nc"
# what a run report draws on whatever the vehicle (the rest is shown where present)
RUN_VARIABLES = ("time", "speed", "en_cutoff_frequency", "midspan_displacement", "static_midspan_displacement",
                 "midspan_acceleration_en")


def read_study(run_dir: Path) -> tuple[xr.Dataset, dict, dict, object]:
    """The study store of a run dir, in memory, with its study identity, base config and
    verification (:class:`vbi.study.store.VerifyReport`); ConfigError naming the store if it is
    not a readable, complete vbi study store."""
    from ..study import open_study
    from ..study.runner import open_verified
    from ..study.store import verify_store

    store = run_dir / STUDY_STORE
    if not store.is_dir():
        raise ConfigError(f"{store}: not a zarr store (a file, not a directory)")
    if not any(store.iterdir()):
        raise ConfigError(f"{store}: an empty directory, not a zarr store")
    # zarr and xarray warn about foreign stores (no consolidated metadata, another zarr
    # format): the error below says what is wrong, so their warnings count only for a good store
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ds = open_study(run_dir, verify=False)   # structure first: a foreign store is named as such
        except json.JSONDecodeError:
            raise ConfigError(f"{store}: its attribute 'study_config' is not JSON (the identity of a vbi "
                              "study)") from None
        except Exception as exc:  # noqa: BLE001 - zarr raises many kinds of errors on foreign content
            # zarr names a metadata file it cannot find by its bare name (ValueError('.zmetadata'))
            bare = len(exc.args) == 1 and isinstance(exc.args[0], str) and len(exc.args[0].split()) == 1
            why = f"no {exc.args[0]} in it; vbi writes consolidated zarr stores" if bare else one_line(exc)
            raise ConfigError(f"{store}: not a readable zarr store ({why})") from None
        ident, base = _check_study(ds, store)
        verification = verify_store(store)
        ds = open_verified(store, verification)    # then integrity: batches that do not verify read as pending
        try:
            ds = ds.load()
        except Exception as exc:  # noqa: BLE001 - a damaged chunk fails only when it is read
            raise ConfigError(f"{store}: damaged study store: its data cannot be read ({one_line(exc)})") from None
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return ds, ident, base, verification


def unused_samples(ds: xr.Dataset, verification) -> str | None:
    """Which samples a study report leaves out and why (None: every sample is done): those of
    batches that failed verification, failed ones and those not computed yet."""
    status = ds.status.values
    n, done = status.size, int(np.sum(status == 1))
    if done == n:
        return None
    b = verification.batch_size
    untrusted = verification.untrusted()
    bad = sum(min(b, n - s) for s in untrusted)
    failed = int(np.sum(status == -1))
    parts = []
    if bad:
        why = [f"{verification.batches(s)}: " + ", ".join(f"{k} {v}" for k, v in verification.damaged[s].items())
               if s in verification.damaged else f"{verification.batches(s)}: written without its record"
               for s in untrusted[:5]]
        parts.append(f"{bad} in batches that failed verification ({'; '.join(why)}"
                     f"{'; ...' if len(untrusted) > 5 else ''}; rerunning the study recomputes them)")
    if failed:
        parts.append(f"{failed} failed (their errors are in the store's `error`)")
    if n - done - bad - failed > 0:
        parts.append(f"{n - done - bad - failed} not computed yet (pending)")
    return f"Not used: {n - done} of {n} samples: {', '.join(parts)}. The tables and figures use the {done} done ones."


def read_sensitivity(path: Path) -> xr.Dataset:
    """A study's ``sensitivity.nc``, in memory; ConfigError naming the file if it holds no
    complete set of Sobol or Morris indices on (output, parameter)."""
    try:
        sens = open_netcdf(path, load=True)
    except ResultError as exc:
        raise ConfigError(str(exc)) from None
    groups = {"S1": ("S1", "S1_conf", "ST", "ST_conf"), "mu_star": ("mu_star", "sigma"),
              "S1_convergence": ("S1_convergence", "ST_convergence", "n_runs")}
    present = [k for k in groups if k in sens]
    if not present:
        raise ConfigError(f"{path}: no sensitivity indices (S1 or mu_star) in it")
    for key in present:
        missing = [v for v in groups[key] if v not in sens.variables]
        if missing:
            raise ConfigError(f"{path}: {_are(missing)} missing next to {key!r}: an incomplete sensitivity "
                              "file")
        for v in groups[key]:
            if v != "n_runs" and not {"output", "parameter"} <= set(sens[v].dims):
                raise ConfigError(f"{path}: variable {v!r} has dimensions {sens[v].dims}, not (output, parameter)")
    return sens


def read_run(path: Path) -> tuple[xr.Dataset, dict]:
    """A ``vbi-run`` result, in memory, and its recorded configuration; ConfigError naming the
    file if it is not a vbi result or lacks what a run report draws."""
    try:
        ds, cfg = open_result(path, load=True)
    except ResultError as exc:
        raise ConfigError(str(exc)) from None
    missing = [v for v in RUN_VARIABLES if v not in ds.variables]
    if missing:
        raise ConfigError(f"{path}: {_are(missing)} missing: not a complete vbi-run result")
    if ds["time"].dims != ("time",) or ds["time"].dtype.kind not in "iuf":
        raise ConfigError(f"{path}: its time coordinate is not a series of times on dimension 'time'")
    return ds, cfg


def _check_study(ds: xr.Dataset, store: Path) -> tuple[dict, dict]:
    if "study_config" not in ds.attrs:
        names = ", ".join(map(str, list(ds.variables)[:8])) or "no variables"
        raise ConfigError(f"{store}: not a vbi study store: no attribute 'study_config' (it holds {names})")
    ident = _json_attr(ds, "study_config", store)
    base = _json_attr(ds, "config", store)
    factors, outputs = ident.get("factors"), ident.get("outputs")
    histories = ident.get("histories") or []
    if not (isinstance(factors, list) and all(_is_factor(f) for f in factors)):
        raise ConfigError(f"{store}: its study_config has no valid list of factors (name, key, levels or "
                          "low/high, relative, units)")
    if not (isinstance(outputs, list) and outputs and all(isinstance(o, str) for o in outputs)
            and isinstance(histories, list) and all(isinstance(h, str) for h in histories)):
        raise ConfigError(f"{store}: its study_config has no valid list of outputs and histories")
    absent = [a for a in ("study", "design", "seed", "fingerprint") if a not in ds.attrs]
    if absent:
        raise ConfigError(f"{store}: {_are(absent, 'attribute')} missing: not a complete vbi study store")
    needed = ["status", *(f["name"] for f in factors), *outputs, *histories, *(["time"] if histories else [])]
    missing = [v for v in needed if v not in ds.variables]
    if missing:
        raise ConfigError(f"{store}: {_are(missing)} missing (listed in its study_config): an incomplete or "
                          "damaged study store")
    realizations = ident.get("realizations", 1)
    if not isinstance(realizations, int) or realizations < 1:
        raise ConfigError(f"{store}: its study_config has realizations = {realizations!r}, not an integer >= 1")
    stats = [f"{o}_stats" for o in outputs] if realizations > 1 else []
    missing = [v for v in [*stats, *(["realization", "statistic"] if stats else [])] if v not in ds.variables]
    if missing:
        raise ConfigError(f"{store}: {_are(missing)} missing (a study with {realizations} realizations): an "
                          "incomplete or damaged study store")
    per_run = ("sample", "realization") if realizations > 1 else ("sample",)
    for name, dims in [*((n, ("sample",)) for n in ["status", *(f["name"] for f in factors)]),
                       *((o, per_run) for o in outputs), *((v, ("sample", "statistic")) for v in stats)]:
        if ds[name].dims != dims:
            raise ConfigError(f"{store}: variable {name!r} has dimensions {ds[name].dims}; in this study store it "
                              f"has {dims}")
    for name in ["status", *outputs, *stats]:
        if ds[name].dtype.kind not in "biuf":
            raise ConfigError(f"{store}: variable {name!r} is of type {ds[name].dtype}, not numeric")
    for name in histories:
        if ds[name].dims[:2] != ("sample", "time"):
            raise ConfigError(f"{store}: history {name!r} has dimensions {ds[name].dims}; in a study store "
                              "they start with ('sample', 'time')")
    return ident, base


def _is_factor(f) -> bool:
    if not (isinstance(f, dict) and isinstance(f.get("name"), str) and isinstance(f.get("key"), str)
            and isinstance(f.get("units"), str)):
        return False
    if f.get("levels"):
        return isinstance(f["levels"], list)
    return all(isinstance(f.get(k), (int, float)) and not isinstance(f.get(k), bool) for k in ("low", "high"))


def _json_attr(ds: xr.Dataset, name: str, source: Path) -> dict:
    try:
        value = json.loads(ds.attrs[name])
    except KeyError:
        raise ConfigError(f"{source}: no attribute {name!r}") from None
    except (TypeError, ValueError):
        value = None
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: its attribute {name!r} is not a JSON object")
    return value


def _are(names: list[str], what: str = "variable") -> str:
    """``variable 'daf' is`` / ``variables 'a', 'b' are``."""
    listed = ", ".join(repr(n) for n in names)
    return f"{what} {listed} is" if len(names) == 1 else f"{what}s {listed} are"
