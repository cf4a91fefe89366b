"""Collect the ``result.nc`` files of a ``vbi-run`` Hydra multirun into one dataset.

>>> from vbi.collect import collect_runs
>>> ds = collect_runs("multirun/2024-01-01/12-00-00")      # doctest: +SKIP
>>> ds.peak_midspan_displacement.swap_dims(run="speed_kmh").plot()   # doctest: +SKIP

Console script: ``vbi-collect <multirun dir> [--histories] [--history-dt DT] [--out FILE]``.
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import re
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import xarray as xr
import yaml

from .results import resample

RESULT_NAME = "result.nc"
DEFAULT_OUT = "collected.nc"
ENGINE = "h5netcdf"

# a guard against a history_dt typo filling the memory (10 M samples = 80 MB per run and variable)
_MAX_HISTORY_SAMPLES = 10_000_000

# units of override keys that are not SI variables of the result (the config's only such input)
_OVERRIDE_UNITS = {"speed_kmh": "km h-1"}


@dataclass
class _Run:
    """What is read from one job directory."""

    job_dir: Path
    num: int | None
    overrides: list[str]
    config: str | None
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
        numeric values as float, others as strings), ``run_dir`` (job directory relative to
        ``path``) and ``overrides``; attrs ``title``, ``source`` and ``configs`` (a JSON list
        of the runs' resolved configs).

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist or holds no ``result.nc`` below it.
    ValueError
        ``path`` is not a directory, or ``history_dt`` is not a positive number.
    """
    root = Path(path)
    if not root.exists():
        raise FileNotFoundError(f"{root}: no such directory")
    if not root.is_dir():
        raise ValueError(f"{root}: not a directory (expected a Hydra multirun directory)")
    if history_dt is not None and not (math.isfinite(history_dt) and history_dt > 0):
        raise ValueError(f"history_dt = {history_dt}: must be a number > 0")
    files = [f for f in root.rglob(RESULT_NAME) if f.parent != root]
    if not files:
        raise FileNotFoundError(f"{root}: no */{RESULT_NAME} below it "
                                f"(not a vbi-run multirun directory?)")

    missing = sorted(d.parent.relative_to(root).as_posix() for d in root.rglob(".hydra")
                     if d.parent != root and not (d.parent / RESULT_NAME).is_file())
    if missing:
        # typically failed jobs (vbi-run writes nothing on an error): say so rather than hide it
        warnings.warn(f"{root}: {len(missing)} job directories without {RESULT_NAME} are left out: "
                      f"{', '.join(missing[:10])}{' ...' if len(missing) > 10 else ''}", stacklevel=2)

    runs = sorted((_read_run(f, histories) for f in files), key=lambda r: _order(r, root))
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

    out = out.assign_coords(
        run_dir=("run", np.array([r.job_dir.relative_to(root).as_posix() for r in runs]),
                 {"long_name": "job directory relative to the collected directory"}),
        overrides=("run", np.array([" ".join(r.overrides) for r in runs]),
                   {"long_name": "Hydra task overrides of the run"}))
    for name, (key, values) in _override_coords(runs, set(out.variables)).items():
        attrs = {"long_name": f"Hydra override {key}"}
        if key in _OVERRIDE_UNITS:
            attrs["units"] = _OVERRIDE_UNITS[key]
        out = out.assign_coords({name: ("run", values, attrs)})

    out.attrs.update(
        title="vbi collected multirun",
        source=str(root.absolute()),
        configs=json.dumps([_config(r.config) for r in runs]),
    )
    return out


def _read_run(result: Path, histories: bool) -> _Run:
    job_dir = result.parent
    hydra_dir = job_dir / ".hydra"
    overrides = _load_yaml(hydra_dir / "overrides.yaml") or []
    num = _job_num(_load_yaml(hydra_dir / "hydra.yaml"))
    if num is None and job_dir.name.isdigit():
        num = int(job_dir.name)
    with xr.open_dataset(result, engine=ENGINE) as ds:
        run = _Run(job_dir=job_dir, num=num, overrides=[str(o) for o in overrides],
                   config=ds.attrs.get("config"))
        run.scalars = {k: v.values.item() for k, v in ds.data_vars.items() if v.ndim == 0}
        if histories and "time" in ds.variables:
            run.time = np.asarray(ds["time"].values, dtype=float)
            run.histories = {k: np.asarray(v.values) for k, v in ds.data_vars.items()
                             if v.dims == ("time",)}
        run.attrs = {k: dict(ds[k].attrs) for k in ("time", *run.scalars, *run.histories)
                     if k in ds.variables}
    return run


def _load_yaml(path: Path) -> Any:
    if not path.is_file():
        return None
    with open(path) as fh:
        return yaml.safe_load(fh)


def _job_num(hydra_yaml: Any) -> int | None:
    """``hydra.job.num`` from a job's saved ``.hydra/hydra.yaml`` (None if absent)."""
    node = hydra_yaml
    for key in ("hydra", "job", "num"):
        node = node.get(key) if isinstance(node, dict) else None
    return node if isinstance(node, int) else None


def _config(text: str | None) -> Any:
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError:   # not written by vbi-run: keep it, as text
        return text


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


def _override_coords(runs: list[_Run], taken: set[str]) -> dict[str, tuple[str, np.ndarray]]:
    """``{coordinate name: (override key, values)}`` from the runs' task overrides."""
    parsed = [dict(_parse_override(o) for o in r.overrides) for r in runs]
    coords: dict[str, tuple[str, np.ndarray]] = {}
    for key in _ordered_union(parsed):
        name = re.sub(r"\W", "_", key)
        if name in taken or name in coords:
            name = f"override_{name}"   # never shadow a result variable
        values = [p.get(key) for p in parsed]
        if all(isinstance(v, float) or v is None for v in values):
            arr = np.array([np.nan if v is None else v for v in values], dtype=float)
        else:
            # one non-numeric value (e.g. modes=auto next to modes=5) makes the whole key text
            arr = np.array(["" if v is None else _text(v) for v in values])
        coords[name] = (key, arr)
    return coords


@functools.lru_cache(maxsize=1)
def _override_parser() -> Any:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create()


def _parse_override(override: str) -> tuple[str, float | str]:
    """``"speed_kmh=100"`` -> ``("speed_kmh", 100.0)``; non-numeric values stay text."""
    text = override.split("=", 1)[1] if "=" in override else ""
    try:
        ov = _override_parser().parse_override(override)
    except Exception:   # not Hydra syntax (hand-edited file): fall back to the plain split
        key = override.split("=", 1)[0].lstrip("+~")
        try:
            return key, float(text)
        except ValueError:
            return key, text
    value = ov.value()
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return ov.key_or_group, float(value)
    if ov.is_delete():
        return ov.key_or_group, "<deleted>"
    return ov.key_or_group, value if isinstance(value, str) else text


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
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = collect_runs(args.path, histories=args.histories or args.history_dt is not None,
                              history_dt=args.history_dt)
    except (FileNotFoundError, ValueError) as exc:
        print(f"vbi-collect: error: {exc}", file=sys.stderr)
        sys.exit(2)
    for w in caught:
        if w.filename == __file__:
            print(f"vbi-collect: warning: {w.message}", file=sys.stderr)
        else:   # somebody else's warning: shown as usual
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    out = args.out if args.out is not None else args.path / DEFAULT_OUT
    out.parent.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(out, engine=ENGINE)
    n = ds.sizes["run"]
    print(f"vbi-collect: {n} run{'s' if n != 1 else ''} -> {out}")
    print(_table(ds))


if __name__ == "__main__":
    main()
