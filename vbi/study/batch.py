"""The work of one Dask task: evaluate a batch of samples on a worker and write its region.

A batch is one zarr chunk along ``sample`` (:mod:`vbi.study.layout`).  Samples already done in
the store are read back, not recomputed; a failing sample is recorded with its error and does
not stop the batch.  The batch is written with its integrity record
(:func:`vbi.study.integrity.write_region`), or returned for the client to write.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..results import resample, result_arrays
from ..validate import get
from .integrity import write_region
from .layout import DONE, FAILED, batch_variables, factor_columns, mapped_name, read_region
from .realizations import realization_config, seed_keys, statistics, stats_name
from .spec import ERROR_CHARS, StudySpec, python_model


class RealizationFailed(Exception):
    """A realization of a sample failed; the message names it, its seeds and the cause."""


class _Evaluator:
    """Per-worker evaluation of samples; built once per study and worker (see :func:`_evaluator`)."""

    def __init__(self, spec: StudySpec, time_grid: np.ndarray | None):
        self.spec = spec
        self.time = time_grid
        self.fn = python_model(spec.model) if spec.model != "vbi" else None
        # per-sample shape of every stored variable (as in the store's template)
        self.shapes = {k: v[1] for k, v in batch_variables(spec, 0 if time_grid is None else time_grid.size).items()}

    def __call__(self, values: dict) -> dict[str, np.ndarray]:
        spec = self.spec
        if self.fn is not None:
            res = self.fn({f.name: v for f, v in values.items()})
            return {k: np.asarray(res[k], dtype=float) for k in spec.outputs}
        from ..simulate import run

        cfg = spec.sample_config(values)
        mapped = {mapped_name(f): np.asarray(float(get(cfg, f.key))) for f in spec.factors if f.group is not None}
        if spec.realizations == 1:
            system, hist = run(cfg)
            arrays = result_arrays(system, hist, (*spec.outputs, *spec.histories))
            out = {k: arrays[k] for k in spec.outputs} | mapped
            for k in spec.histories:
                out[k] = resample(system.t, arrays[k], self.time)
            return out
        runs = []
        for r in range(spec.realizations):
            rcfg = realization_config(cfg, r)
            try:
                system, hist = run(rcfg)
            except Exception as exc:
                seeds = ", ".join(f"{k} = {get(rcfg, k)}" for k in seed_keys(rcfg))
                raise RealizationFailed(f"realization {r} ({seeds}): {type(exc).__name__}: {exc}") from exc
            arrays = result_arrays(system, hist, (*spec.outputs, *(spec.histories if r == 0 else ())))
            runs.append({k: arrays[k] for k in spec.outputs})
            if r == 0:   # histories of realization 0 only: the store would grow R-fold for little
                out = {k: resample(system.t, arrays[k], self.time) for k in spec.histories}
        for k in spec.outputs:
            out[k] = np.array([run_[k] for run_ in runs], dtype=float)
            out[stats_name(k)] = statistics(out[k], spec.quantile)
        return out | mapped


_EVALUATORS: dict[str, _Evaluator] = {}


def _evaluator(spec: StudySpec, time_grid: np.ndarray | None) -> _Evaluator:
    # module state lives in the worker process: model parts (bridge modes, profiles) are cached
    # by vbi.bridge / vbi.track per process as well, so each worker builds them once
    ev = _EVALUATORS.get(spec.fingerprint)
    if ev is None:
        ev = _EVALUATORS[spec.fingerprint] = _Evaluator(spec, time_grid)
    return ev


def run_batch(spec: StudySpec, start: int, X: np.ndarray, time_grid: np.ndarray | None,
              path: str | None, resume: bool) -> dict:
    """Evaluate one batch (one chunk) and write it to the store (``path``) or return it.

    Samples already done in the store are read back, not recomputed.  A failing sample is
    recorded with its error and does not stop the batch.
    """
    ev = _evaluator(spec, time_grid)
    n = X.shape[0]
    names = list(ev.shapes)
    cols = factor_columns(spec, X)
    status = np.zeros(n, dtype=np.int8)
    errors = np.full(n, "", dtype=f"<U{ERROR_CHARS}")
    arrays: dict[str, np.ndarray] = {}
    if resume and path is not None:
        old = read_region(Path(path), [*names, "status", "error"], start, start + n)
        status[:] = np.where(old["status"] == DONE, DONE, 0)
        arrays = {k: old[k].astype(float) for k in names}
    else:
        arrays = {k: np.full((n, *shape), np.nan) for k, shape in ev.shapes.items()}
    todo = np.flatnonzero(status != DONE)
    for i in todo:
        values = {f: cols[f.name][i] for f in spec.factors}
        try:
            res = ev(values)
        except Exception as exc:  # noqa: BLE001 - a failed sample is data, not a crash
            status[i] = FAILED
            text = str(exc) if isinstance(exc, RealizationFailed) else f"{type(exc).__name__}: {exc}"
            errors[i] = text[:ERROR_CHARS]
            for k in names:
                arrays[k][i] = np.nan
            continue
        for k in names:
            arrays[k][i] = res[k]
        status[i] = DONE
    summary = {"start": start, "n": n, "computed": int(todo.size), "failed": int(np.sum(status == FAILED)),
               "errors": [(int(start + i), str(errors[i])) for i in np.flatnonzero(status == FAILED)][:3]}
    if path is not None:
        write_region(Path(path), start, arrays, status, errors)
    else:
        summary.update(arrays=arrays, status=status, error=errors)
    return summary
