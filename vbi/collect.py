"""Collect the ``result.nc`` files of a ``vbi-run`` Hydra multirun into one dataset.

>>> from vbi.collect import collect_runs
>>> ds = collect_runs("multirun/2024-01-01/12-00-00")      # doctest: +SKIP
>>> ds.peak_midspan_displacement.swap_dims(run="speed_kmh").plot()   # doctest: +SKIP

Console script: ``vbi-collect <multirun dir> [--histories] [--history-dt DT] [--out FILE]``.

A job whose ``result.nc`` cannot be read, or is not a vbi result, is skipped and named (with
the reason) in a warning; the others are still collected.  The labels (one coordinate per
override key) come from each result's recorded configuration (its ``config`` attribute), not
from ``.hydra/overrides.yaml``: a later run in the same job directory, even one that fails,
rewrites ``.hydra/`` but leaves the result of the earlier run in place.
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import os
import re
import secrets
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn, Sequence

import numpy as np
import xarray as xr
import yaml

from .results import VARIABLES, resample

RESULT_NAME = "result.nc"
DEFAULT_OUT = "collected.nc"
COLLECTED_TITLE = "vbi collected multirun"    # the title of what vbi-collect writes: it replaces only that
ENGINE = "h5netcdf"
# writes (vbi-run) a run's 68 variables in 40 ms and reads them in 20 ms, h5netcdf in 160 and
# 170 ms (it looks up every dimension scale again for each variable); a file it cannot open is
# opened again with h5netcdf, whose HDF5 errors say what is wrong with it (truncated, damaged, foreign)
FAST_ENGINE = "netcdf4"

# a guard against a history_dt typo filling the memory (10 M samples = 80 MB per run and variable)
_MAX_HISTORY_SAMPLES = 10_000_000

# units of override keys that are not SI variables of the result (the config's only such input)
_OVERRIDE_UNITS = {"speed_kmh": "km h-1"}
# skipped jobs and label notes printed in full up to this many (all are in the output's attrs)
_MAX_LISTED = 20
_HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_MISSING = object()   # a label that neither the overrides nor the recorded config give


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


def _load(ds: xr.Dataset, path: Path) -> None:
    try:
        ds.load()
    except Exception as exc:  # noqa: BLE001 - a damaged data block fails only when it is read
        raise ResultError(path, f"damaged netCDF file: its data cannot be read ({_brief(exc)})") from None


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
    return f"damaged netCDF file ({_brief(exc)})"


def _brief(exc: Exception) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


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


@dataclass
class _Run:
    """What is read from one job directory."""

    job_dir: Path
    num: int | None
    overrides: list[str] | None     # None: no readable .hydra/overrides.yaml
    config: dict
    scalars: dict[str, Any] = field(default_factory=dict)
    histories: dict[str, np.ndarray] = field(default_factory=dict)
    time: np.ndarray | None = None
    attrs: dict[str, dict[str, Any]] = field(default_factory=dict)


def collect_runs(path: str | Path, histories: bool = False,
                 history_dt: float | None = None) -> xr.Dataset:
    """Stack the results of every job of a multirun along a new dimension ``run``.

    Parameters
    ----------
    path
        A Hydra multirun (sweep) directory; every ``result.nc`` in a subdirectory below it is
        one run.  Runs are ordered by sweep directory, then Hydra job number.
    histories
        Also collect the 1-D time histories (variables on ``time`` only), linearly interpolated
        onto a common grid ``time = 0, dt, ..., longest duration`` and NaN after each run's end.
        Interpolation can cut peaks between samples: use the ``peak_*`` scalars for peaks.
    history_dt
        Step of that grid [s]; default the smallest time step of the runs.

    Returns
    -------
    xarray.Dataset
        Every 0-d result variable as a ``(run,)`` variable (units and long names kept); one
        ``run`` coordinate per override key (``.`` and other non-name characters -> ``_``;
        numeric values as float, others as strings) with each run's value from its recorded
        configuration, ``run_dir`` (job directory relative to ``path``) and ``overrides``;
        attrs ``title``, ``source``, ``configs`` (a JSON list of the runs' resolved configs),
        ``skipped`` and ``label_notes`` (JSON lists of ``"<path>: <reason>"``: results left out,
        and jobs whose ``.hydra/`` is missing or disagrees with their result).

    Warns
    -----
    UserWarning
        Results that cannot be collected (skipped, with the reason), jobs labelled from their
        recorded configuration where ``.hydra/overrides.yaml`` disagrees or is missing, and job
        directories without a result.

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist or holds no ``result.nc`` below it.
    ResultError
        None of the results below ``path`` can be collected (the message gives the reasons).
    ValueError
        ``path`` is not a directory, not a multirun (see :func:`_check_multirun`), or
        ``history_dt`` is not a positive number.
    """
    root = Path(path)
    if not root.exists():
        raise FileNotFoundError(f"{root}: no such directory")
    if not root.is_dir():
        raise ValueError(f"{root}: not a directory (expected a Hydra multirun directory)")
    if history_dt is not None and not (math.isfinite(history_dt) and history_dt > 0):
        raise ValueError(f"history_dt = {history_dt}: must be a number > 0")
    files = sorted(f for f in root.rglob(RESULT_NAME) if f.parent != root)
    if not files:
        own = " (it is a vbi-run run dir: its own result.nc is one run)" if (root / RESULT_NAME).is_file() else ""
        raise FileNotFoundError(f"{root}: no */{RESULT_NAME} below it "
                                f"(not a vbi-run multirun directory?){own}")
    _check_multirun(root, files)

    missing = sorted(d.parent.relative_to(root).as_posix() for d in root.rglob(".hydra")
                     if d.parent != root and not (d.parent / RESULT_NAME).exists())
    if missing:
        # typically failed jobs (vbi-run writes nothing on an error): say so rather than hide it
        warnings.warn(f"{root}: {len(missing)} job directories without {RESULT_NAME} are left out: "
                      f"{', '.join(missing[:10])}{' ...' if len(missing) > 10 else ''}", stacklevel=2)

    runs, skipped = [], []
    for f in files:
        try:
            runs.append(_read_run(f, histories))
        except ResultError as exc:
            skipped.append(str(exc))
    if not runs:
        raise ResultError(root, f"none of its {len(files)} job results can be collected: "
                                + "; ".join(skipped[:3]) + (" ..." if len(skipped) > 3 else ""))
    if skipped:
        warnings.warn(_listing(f"skipped {len(skipped)} of {len(files)} jobs", skipped), stacklevel=2)
    runs.sort(key=lambda r: _order(r, root))
    # variable attrs (units, long_name, comment) are the same in every run: first one wins
    first_attrs: dict[str, dict[str, Any]] = {}
    for r in reversed(runs):
        first_attrs.update(r.attrs)

    n = len(runs)
    out = xr.Dataset(coords={"run": ("run", np.arange(n), {"long_name": "run index", "units": "1"})})
    for name in _ordered_union(r.scalars for r in runs):
        values = [r.scalars.get(name, np.nan) for r in runs]
        out[name] = xr.Variable(("run",), _array(values), first_attrs.get(name, {}))

    if histories:
        _add_histories(out, runs, history_dt, first_attrs)

    labels = _labels(runs)
    notes = [f"{r.job_dir.relative_to(root).as_posix()}: {note}" for r, note in zip(runs, labels.notes) if note]
    if notes:
        # a later run in a job directory, even a failed one, rewrites .hydra/ and keeps the result
        warnings.warn(_listing(f"{len(notes)} of {n} jobs labelled from their result's recorded config, "
                               ".hydra/overrides.yaml disagreeing or missing", notes), stacklevel=2)
    out = out.assign_coords(
        run_dir=("run", np.array([r.job_dir.relative_to(root).as_posix() for r in runs]),
                 {"long_name": "job directory relative to the collected directory"}),
        overrides=("run", np.array(labels.overrides),
                   {"long_name": "Hydra task overrides of the run, as its recorded config has them"}))
    taken = set(out.variables)
    for key, values in labels.values.items():
        name = re.sub(r"\W", "_", key)
        if name in taken:
            name = f"override_{name}"   # never shadow a result variable
        taken.add(name)
        attrs = {"long_name": f"Hydra override {key}"}
        if key in _OVERRIDE_UNITS:
            attrs["units"] = _OVERRIDE_UNITS[key]
        out = out.assign_coords({name: ("run", values, attrs)})

    out.attrs.update(
        title=COLLECTED_TITLE,
        source=str(root.absolute()),
        configs=json.dumps([r.config for r in runs]),
        skipped=json.dumps(skipped),
        label_notes=json.dumps(notes),
    )
    return out


def _check_multirun(root: Path, files: list[Path]) -> None:
    """ValueError unless ``root`` is a multirun: Hydra's ``multirun.yaml`` is in it, or some
    ``result.nc`` below it is in a job directory with the ``.hydra/`` record vbi-run writes.
    Result files elsewhere (a copy, a download) are not jobs of a sweep."""
    if (root / "multirun.yaml").is_file() or any((f.parent / ".hydra").is_dir() for f in files):
        return
    found = [f.relative_to(root).as_posix() for f in files]
    raise ValueError(f"{root}: not a Hydra multirun directory: no multirun.yaml in it, and none of the "
                     f"{len(files)} {RESULT_NAME} found below it ({', '.join(found[:5])}"
                     f"{' ...' if len(found) > 5 else ''}) is in a job directory with a .hydra/ record; give "
                     "the sweep directory of a vbi-run multirun (multirun/<date>/<time>)")


def collected_by_vbi(path: Path) -> bool:
    """Whether ``path`` is a netCDF file that vbi-collect wrote (and may therefore replace)."""
    try:
        ds = open_netcdf(path)
    except ResultError:
        return False
    with ds:
        return ds.attrs.get("title") == COLLECTED_TITLE


def _listing(head: str, items: list[str]) -> str:
    shown = [f"  {item}" for item in items[:_MAX_LISTED]]
    if len(items) > _MAX_LISTED:
        shown.append(f"  ... and {len(items) - _MAX_LISTED} more")
    return f"{head}:\n" + "\n".join(shown)


def _read_run(result: Path, histories: bool) -> _Run:
    job_dir = result.parent
    hydra_dir = job_dir / ".hydra"
    overrides = _load_yaml(hydra_dir / "overrides.yaml")
    if overrides is not None and not isinstance(overrides, list):
        overrides = None   # unreadable or not Hydra's list: the recorded config labels the run
    num = _job_num(_load_yaml(hydra_dir / "hydra.yaml"))
    if num is None and job_dir.name.isdigit():
        num = int(job_dir.name)
    ds, cfg = open_result(result)
    with ds:
        run = _Run(job_dir=job_dir, num=num, overrides=None if overrides is None else [str(o) for o in overrides],
                   config=cfg)
        try:
            run.scalars = {k: v.values.item() for k, v in ds.data_vars.items() if v.ndim == 0}
            if histories and "time" in ds.variables:
                run.time = np.asarray(ds["time"].values, dtype=float)
                run.histories = {k: np.asarray(v.values) for k, v in ds.data_vars.items()
                                 if v.dims == ("time",)}
        except Exception as exc:  # noqa: BLE001 - a damaged data block fails only when it is read
            raise ResultError(result, f"damaged netCDF file: its data cannot be read ({_brief(exc)})") from None
        run.attrs = {k: dict(ds[k].attrs) for k in ("time", *run.scalars, *run.histories)
                     if k in ds.variables}
    if run.time is not None and (run.time.ndim != 1 or not np.all(np.isfinite(run.time))
                                 or np.any(np.diff(run.time) <= 0)):
        raise ResultError(result, "its time coordinate is not an increasing series of finite times")
    return run


def _load_yaml(path: Path) -> Any:
    """A YAML file's content; None if it is absent, unreadable or not YAML (a job's ``.hydra/``
    is only a label source, never a reason to leave its result out)."""
    if not path.is_file():
        return None
    try:
        with open(path) as fh:
            return yaml.safe_load(fh)
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return None


def _job_num(hydra_yaml: Any) -> int | None:
    """``hydra.job.num`` from a job's saved ``.hydra/hydra.yaml`` (None if absent)."""
    node = hydra_yaml
    for key in ("hydra", "job", "num"):
        node = node.get(key) if isinstance(node, dict) else None
    return node if isinstance(node, int) and not isinstance(node, bool) else None


def _order(run: _Run, root: Path) -> tuple:
    # several sweeps below one directory each start at job 0: keep each sweep together
    sweep = run.job_dir.parent.relative_to(root).as_posix()
    return (sweep, run.num if run.num is not None else math.inf, run.job_dir.name)


def _ordered_union(keys_per_run) -> list[str]:
    seen: dict[str, None] = {}
    for keys in keys_per_run:
        seen.update(dict.fromkeys(keys))
    return list(seen)


def _array(values: Sequence[Any]) -> np.ndarray:
    """One value per run as an array; NaN fill (a float) makes a numeric variable float."""
    try:
        if any(isinstance(v, float) for v in values):
            return np.asarray(values, dtype=float)
        return np.asarray(values)
    except (TypeError, ValueError):
        return np.asarray([str(v) for v in values])


def _add_histories(out: xr.Dataset, runs: list[_Run], history_dt: float | None,
                   attrs: dict[str, dict[str, Any]]) -> None:
    steps = [float(np.min(np.diff(r.time))) for r in runs if r.time is not None and r.time.size > 1]
    if not steps:
        raise ValueError("no run has a time history with more than one sample")
    dt = float(history_dt) if history_dt is not None else min(steps)
    t_end = max(float(r.time[-1]) for r in runs if r.time is not None and r.time.size)
    # the relative tolerance keeps t_end on the grid when it is a multiple of dt up to rounding
    n_t = int(math.floor(t_end / dt * (1 + 1e-12))) + 1
    if n_t > _MAX_HISTORY_SAMPLES:
        raise ValueError(f"history_dt = {dt:g} s: {n_t} samples per history for {t_end:g} s "
                         f"(more than {_MAX_HISTORY_SAMPLES}); use a larger history_dt")
    grid = np.arange(n_t) * dt
    out.coords["time"] = ("time", grid, {**attrs.get("time", {"units": "s", "long_name": "time"}),
                                         "comment": "common grid of the collected runs"})
    for name in _ordered_union(r.histories for r in runs):
        data = np.full((len(runs), n_t), np.nan)
        for i, r in enumerate(runs):
            if name in r.histories:
                # NaN outside each run's own time span: shorter runs are padded, not extrapolated
                data[i] = resample(r.time, r.histories[name].astype(float), grid)
        out[name] = xr.Variable(("run", "time"), data, attrs.get(name, {}))
    out.attrs["history_dt"] = dt


@dataclass(frozen=True)
class _Claim:
    """One task override of ``.hydra/overrides.yaml``, parsed."""

    override: str      # as written
    key: str
    value: Any         # Python value (numbers as float); _DELETED for ``~key``
    text: str          # the value as written
    package: bool      # ``group@package=...``: its place in the config is not the key


_DELETED = "<deleted>"


@dataclass
class _Labels:
    values: dict[str, np.ndarray]   # override key -> one label per run
    overrides: list[str]            # per run
    notes: list[str]                # per run; "" where .hydra/ agrees with the result


def _labels(runs: list[_Run]) -> _Labels:
    """One label per run and override key, from each run's recorded config where it holds the
    key (the overrides where it does not, e.g. a result written by another program)."""
    claims = [{c.key: c for c in map(_parse_override, r.overrides or [])} for r in runs]
    keys = _ordered_union(claims)
    # keys set on their own inside a group (solver.dt next to solver=embs) are not the preset's
    inside: dict[str, set[str]] = {}
    for key in keys:
        head, _, rest = key.partition(".")
        if rest:
            inside.setdefault(head, set()).add(re.split(r"[.\[]", rest)[0])
    values: dict[str, list] = {k: [] for k in keys}
    overrides, notes = [], []
    for run, claimed in zip(runs, claims):
        wrong, rebuilt = [], []
        for key in keys:
            claim = claimed.get(key)
            truth = _recorded(run.config, key, claim, inside.get(key, set()))
            if truth is _MISSING:
                values[key].append(_MISSING if claim is None else _claim_label(claim))
                continue
            if claim is not None and _same(claim.value, truth):
                values[key].append(_claim_label(claim))
                continue
            values[key].append(truth if _is_number(truth) else _format(truth))
            setting = f"~{key}" if truth is _DELETED else f"{key}={_format(truth)}"
            rebuilt.append((key, setting))
            if claim is not None:
                wrong.append(f"{claim.override} in .hydra/overrides.yaml, {setting} in {RESULT_NAME}")
        if run.overrides is None:
            text = " ".join(setting for _, setting in rebuilt)
            why = "unreadable" if (run.job_dir / ".hydra" / "overrides.yaml").is_file() else "no"
            note = f"{why} .hydra/overrides.yaml, labelled {text}" if rebuilt else ""
        else:
            fixed = dict(rebuilt) if wrong else {}
            text = " ".join(fixed.get(c.key, c.override) for c in map(_parse_override, run.overrides))
            note = "; ".join(wrong)
        overrides.append(text)
        notes.append(note)
    return _Labels({k: _label_array(v) for k, v in values.items()}, overrides, notes)


def _claim_label(claim: _Claim) -> float | str:
    return claim.value if _is_number(claim.value) else claim.text


def _label_array(values: list) -> np.ndarray:
    if all(_is_number(v) or v is _MISSING for v in values):
        return np.array([np.nan if v is _MISSING else v for v in values], dtype=float)
    # one non-numeric value (e.g. modes=auto next to modes=5) makes the whole key text
    return np.array(["" if v is _MISSING else _text(v) for v in values])


def _recorded(cfg: dict, key: str, claim: _Claim | None, inside: set[str]) -> Any:
    """The value of an override key in a run's recorded config: a number, text, list ... or,
    for a preset group (``solver=embs``), the preset the recorded group is; _MISSING where the
    config cannot tell (key absent, a package override, a preset vbi does not ship)."""
    if claim is not None and claim.package:
        return _MISSING
    node: Any = cfg
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", key):
        if part.startswith("["):
            i = int(part[1:-1])
            found = isinstance(node, list) and i < len(node)
            node = node[i] if found else None
        else:
            found = isinstance(node, dict) and part in node
            node = node[part] if found else None
        if not found:
            return _DELETED if claim is not None and claim.value is _DELETED else _MISSING
    if isinstance(node, dict):
        chosen = claim.value if claim is not None and isinstance(claim.value, str) else None
        return _preset_of(key, node, chosen, inside) if "." not in key else _MISSING
    return node


def _preset_of(group: str, recorded: dict, chosen: str | None, inside: set[str]) -> Any:
    """The shipped preset of ``group`` that ``recorded`` is (keys in ``inside``, set on their
    own, aside); the chosen one first.  "?" when the chosen preset is not it and no other is."""
    from .config import preset
    from .validate import ConfigError

    names = _shipped_presets().get(group)
    if not names or (chosen is not None and chosen not in names):
        return _MISSING
    for name in ([chosen] if chosen else []) + [n for n in names if n != chosen]:
        try:
            content = preset(group, name)
        except ConfigError:
            continue
        if all(k in content and k in recorded and _same(content[k], recorded[k])
               for k in (set(content) | set(recorded)) - inside):
            return name
    return "?" if chosen else _MISSING


@functools.lru_cache(maxsize=1)
def _shipped_presets() -> dict[str, list[str]]:
    from .config import available_presets

    return available_presets()


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _same(a: Any, b: Any) -> bool:
    if _is_number(a) and _is_number(b):
        return math.isclose(a, b, rel_tol=1e-12) or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(map(_same, a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def _format(value: Any) -> str:
    """A config value as an override writes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if _is_number(value):
        return f"{value:g}" if float(f"{value:g}") == value else repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(map(_format, value)) + "]"
    if isinstance(value, dict):
        return json.dumps(value)
    return str(value)


@functools.lru_cache(maxsize=1)
def _override_parser() -> Any:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


@functools.lru_cache(maxsize=4096)   # a sweep repeats its fixed overrides in every job
def _parse_override(override: str) -> _Claim:
    """``"speed_kmh=100"`` -> key ``speed_kmh``, value 100.0; non-numeric values stay as written."""
    text = override.split("=", 1)[1] if "=" in override else ""
    try:
        ov = _override_parser().parse_override(override)
    except Exception:   # not Hydra syntax (hand-edited file): fall back to the plain split
        key = override.split("=", 1)[0].lstrip("+~")
        try:
            return _Claim(override, key, float(text), text, False)
        except ValueError:
            return _Claim(override, key, text, text, False)
    value = ov.value()
    if ov.is_delete():
        return _Claim(override, ov.key_or_group, _DELETED, _DELETED, False)
    if _is_number(value):
        value = float(value)
    return _Claim(override, ov.key_or_group, value, value if isinstance(value, str) else text,
                  ov.package is not None)


def _text(value: float | str) -> str:
    return f"{value:g}" if isinstance(value, float) else value


def _table(ds: xr.Dataset) -> str:
    """Run, overrides and the two headline results, one line per run."""
    cols = [("peak_midspan_displacement", "mm", 1e3), ("daf", "-", 1.0)]
    heads = [f"{name} [{unit}]" for name, unit, _ in cols]
    overrides = [str(o) or "-" for o in ds["overrides"].values]
    width = max(len("overrides"), *(len(o) for o in overrides))
    lines = [f"{'run':>4}  {'overrides':<{width}}" + "".join(f"  {h:>{len(h)}}" for h in heads)]
    for i, ov in enumerate(overrides):
        vals = [float(ds[name].values[i]) * scale if name in ds else math.nan for name, _, scale in cols]
        lines.append(f"{i:>4}  {ov:<{width}}" + "".join(f"  {v:>{len(h)}.5g}" for v, h in zip(vals, heads)))
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """``vbi-collect``: collect a multirun directory into one netCDF file."""
    parser = argparse.ArgumentParser(
        prog="vbi-collect",
        description="Collect the result.nc files of a vbi-run multirun into one netCDF file.")
    parser.add_argument("path", type=Path, help="Hydra multirun (sweep) directory")
    parser.add_argument("--histories", action="store_true",
                        help="also collect the time histories on a common time grid")
    parser.add_argument("--history-dt", type=float, default=None, metavar="DT",
                        help="step of the common time grid [s] (default: smallest run time step; "
                             "implies --histories)")
    parser.add_argument("--out", type=Path, default=None, metavar="FILE",
                        help=f"output file (default: <path>/{DEFAULT_OUT})")
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else args.path / DEFAULT_OUT
    if out.is_dir():
        _fail(f"{out}: is a directory; --out names the netCDF file to write")
    if args.out is not None and out.exists() and not collected_by_vbi(out):
        # an --out file of the user's; the default collected.nc in the multirun dir is vbi-collect's own
        _fail(f"{out}: exists and is not a netCDF file that vbi-collect wrote, so it is not replaced; name "
              "another --out file (or move this one away)")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = collect_runs(args.path, histories=args.histories or args.history_dt is not None,
                              history_dt=args.history_dt)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    for w in caught:
        if w.filename == __file__:
            print(f"vbi-collect: warning: {w.message}", file=sys.stderr)
        else:   # somebody else's warning: shown as usual
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    try:
        write_atomic(ds, out)
    except OSError as exc:
        _fail(f"{out}: cannot be written ({exc.strerror or exc})")
    n = ds.sizes["run"]
    print(f"vbi-collect: {n} run{'s' if n != 1 else ''} -> {out}")
    print(_table(ds))


def write_atomic(ds: xr.Dataset, out: Path) -> None:
    """Write ``ds`` to ``out`` through a temporary file next to it: a reader, or a failed or
    interrupted write, never leaves a half-written ``out`` (an existing one stays as it was)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        ds.to_netcdf(tmp, engine=ENGINE)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)


def _fail(message: str) -> NoReturn:
    print(f"vbi-collect: error: {message}", file=sys.stderr)
    sys.exit(2)


if __name__ == "__main__":
    main()
