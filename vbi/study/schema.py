"""The typed schema of a study file's ``study:`` node, and the checks of its settings.

Hydra enforces the types when a study is composed (:class:`StudyAppSchema`); the functions here
check what types cannot say (ranges, choices, combinations), each with a message that names the
key and what is allowed.  The factors are checked in :mod:`vbi.study.factors`.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, fields
from typing import Any

from ..config import RunSchema
from ..validate import ConfigError, check_keys, check_number
from .design import DESIGNS
from .realizations import DEFAULT_QUANTILE, DEFAULT_STATISTIC

DEFAULT_OUTPUTS = ["peak_midspan_displacement", "daf", "peak_midspan_acceleration", "peak_body_acceleration",
                   "peak_contact_force", "min_contact_force"]
PYTHON_MODEL_ENV = "VBI_ALLOW_PYTHON_MODEL"
MAX_SEED = 2**32 - 1


@dataclass
class FactorSchema:
    """One factor of a study file (exactly one of ``range``, ``scale``, ``levels``)."""

    key: str | None = None                # dotted config key (vehicle.body_mass) or a group (solver)
    range: list[float] | None = None      # [low, high] in the key's units
    scale: list[float] | None = None      # [low, high] multipliers of the base run's value
    levels: list[Any] | None = None       # discrete values (numbers or preset names)
    n_levels: int | None = None           # grid design: points on a range / scale
    step: float | None = None             # grid design: points every `step` on a range (both ends kept)
    refine_resonances: bool = False       # grid speed factor: add points near v = f1 D / i (D: load spacings)
    units: str | None = None              # default: from the key
    long_name: str | None = None
    group: str | None = None              # a dimensionless group of Table 3-1 (range / levels in its values)


@dataclass
class StudySchema:
    """The ``study:`` node; types are enforced by Hydra when the study is composed."""

    name: str = ""                        # default: the study file's name
    description: str = ""
    design: str = "sobol"                 # grid | sobol | morris | lhs
    n: int = 64                           # sobol: base samples (power of 2); morris: trajectories; lhs: points
    seed: int = 0
    second_order: bool = False            # sobol: also S2 (n (2D + 2) runs instead of n (D + 2))
    morris_levels: int = 4
    factors: dict[str, FactorSchema] = field(default_factory=dict)
    outputs: list[str] = field(default_factory=lambda: list(DEFAULT_OUTPUTS))
    histories: list[str] = field(default_factory=list)   # time histories kept per sample
    history_dt: float = 0.002             # [s] common time grid of the kept histories
    model: str = "vbi"                    # vbi, or python:package.module:function
    workers: int = 2                      # LocalCluster size when no scheduler is named
    scheduler: str | None = None          # tcp://host:port; default: $DASK_SCHEDULER_ADDRESS
    connect_timeout: float = 10.0         # [s]
    batch_size: int | None = None         # samples per Dask task (= zarr chunk); None: auto
    write_from: str = "workers"           # workers (shared file system) | client
    progress: bool = True
    sensitivity: bool = True              # sensitivity.nc at the end (sobol, morris)
    report: bool = True                   # vbi-study builds the report at its end (vbi-report)
    notes: str = ""                       # text for the report (e.g. comparison with the thesis)
    verify: bool = False                  # only check the store of the run dir, compute nothing
    max_store_gb: float = 20.0            # refuse a study whose store would be larger [GiB]
    allow_python_model: bool = False      # model: python:... runs that code: say so explicitly
    file: str | None = None               # a study file given by path (instead of study=<name>)
    realizations: int = 1                 # track realizations per sample (seed + r); 1: the track as given
    statistic: str = DEFAULT_STATISTIC    # over the realizations, for the indices: mean | std | min | quantile | max
    quantile: float = DEFAULT_QUANTILE    # statistic: quantile (0 < q < 1)
    restart: bool = False                 # discard the run dir's store (of any study) and start afresh


@dataclass
class StudyAppSchema(RunSchema):
    """Top level of the ``vbi-study`` config: the base run plus ``study``."""

    study: StudySchema = field(default_factory=StudySchema)


STUDY_KEYS = tuple(f.name for f in fields(StudySchema))
FACTOR_KEYS = tuple(f.name for f in fields(FactorSchema))


def key_error(key: str, msg: str) -> ConfigError:
    """The error of one key: ``<key>: <what is wrong>``."""
    return ConfigError(f"{key}: {msg}")


def check_design(st: dict) -> tuple[str, int]:
    """``(design, n)`` of a ``study:`` node: a known design and a size it can take."""
    design = st.get("design")
    if design not in DESIGNS:
        raise key_error("study.design", f"{design!r}: must be one of {', '.join(DESIGNS)}")
    n = st.get("n")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise key_error("study.n", f"{n!r}: must be an integer >= 1")
    if design == "sobol" and n & (n - 1):
        lo = 2 ** int(math.log2(n))
        raise key_error("study.n", f"{n}: a Sobol design needs a power of 2 (e.g. {lo} or {2 * lo})")
    if design in ("morris", "lhs") and n < 2:
        raise key_error("study.n", f"{n}: a {design} design needs n >= 2")
    return design, n


def check_settings(st: dict, design: str) -> None:
    """The keys of the ``study:`` node and of its factors, the seed, the Morris levels and the
    connect timeout."""
    check_keys(st, STUDY_KEYS, "study", "a study")
    for name, fs in (st.get("factors") or {}).items():
        if isinstance(fs, dict):
            check_keys(fs, FACTOR_KEYS, f"study.factors.{name}", "a factor")
    seed = st.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
        raise key_error("study.seed", f"{seed!r}: must be an integer in [0, {MAX_SEED}] (2**32 - 1: the seeds numpy "
                        "and the track generators take)")
    levels = st.get("morris_levels", 4)
    if design == "morris" and not (isinstance(levels, int) and not isinstance(levels, bool)
                                   and 2 <= levels <= 100 and levels % 2 == 0):
        raise key_error("study.morris_levels", f"{levels!r}: must be an even integer in [2, 100] (the levels of the "
                        "Morris grid; 4 is usual)")
    check_number("study.connect_timeout", st.get("connect_timeout", 10.0), gt=0, le=3600)


def check_model_permission(st: dict) -> str:
    """``study.model``; a Python model only with the command line's (or the environment's) permission."""
    model = st.get("model", "vbi")
    if model != "vbi" and not (st.get("allow_python_model") or os.environ.get(PYTHON_MODEL_ENV) == "1"):
        raise key_error("study.model", f"{model!r} imports and runs Python code from this study file; "
                        f"give study.allow_python_model=true on the command line (or set {PYTHON_MODEL_ENV}=1) "
                        "if you trust it")
    return model


def check_history_dt(st: dict, histories: tuple[str, ...]) -> float:
    """``study.history_dt``: a time step > 0 when histories are kept."""
    hdt = st.get("history_dt", 0.002)
    if histories and not (isinstance(hdt, (int, float)) and hdt > 0):
        raise key_error("study.history_dt", f"{hdt!r}: must be a time step > 0 [s]")
    return float(hdt)


def auto_batch_size(n: int, realizations: int = 1) -> int:
    """Samples per task: ~64 tasks, each 8..64 runs (a rail-car run is ~10 ms, a task >= 0.1 s);
    a sample is ``realizations`` runs."""
    runs = int(min(64, max(8, math.ceil(n * realizations / 64))))
    return max(1, math.ceil(runs / realizations))


def check_run_settings(st: dict, n_samples: int, realizations: int) -> dict:
    """The execution settings of a ``study:`` node (batch size, where batches are written from,
    workers, scheduler), as :class:`~vbi.study.spec.StudySpec` fields."""
    batch = st.get("batch_size")
    if batch is None:
        batch = auto_batch_size(n_samples, realizations)
    elif not isinstance(batch, int) or batch < 1:
        raise key_error("study.batch_size", f"{batch!r}: must be an integer >= 1 or null (auto)")
    write_from = st.get("write_from", "workers")
    if write_from not in ("workers", "client"):
        raise key_error("study.write_from", f"{write_from!r}: must be workers or client")
    workers = st.get("workers", 2)
    if not isinstance(workers, int) or workers < 1:
        raise key_error("study.workers", f"{workers!r}: must be an integer >= 1")
    return {"batch_size": int(batch), "write_from": write_from, "workers": workers,
            "scheduler": st.get("scheduler") or os.environ.get("DASK_SCHEDULER_ADDRESS") or None}
