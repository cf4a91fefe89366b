"""Study definitions: the typed schema, discovery of ``studies/*.yaml`` and validation.

A study file is a Hydra config of the ``study`` group (package ``_global_``): its defaults list
picks the base run's presets (``override /vehicle: rail_car_10dof``), top-level keys change the
base run, and its ``study:`` node names the design, the factors and the outputs.  Everything is
checked here, before any store is touched, with messages that name the key and what is allowed.
"""
from __future__ import annotations

import copy
import hashlib
import importlib
import json
import logging
import math
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

from omegaconf import DictConfig, OmegaConf

from ..config import PRESET_GROUPS, RunSchema, available_presets, hydra_compose, plain_config, preset
from ..results import HISTORIES, N_ORDERS, SCALARS, VARIABLES, validity_notes
from ..system import GROUPS as REGISTRIES
from ..system import build_system, check_run_keys
from ..validate import ConfigError, check_keys, check_number, get, has, parse_key, put, suggest
from .design import DESIGNS, Factor, n_samples
from .realizations import DEFAULT_QUANTILE, DEFAULT_STATISTIC, STATISTICS, check_realizations, stats_name
from .similarity import GROUP_KEYS, GROUP_NAMES, default_key, solve_key

STUDIES_PACKAGE = "vbi.studies"
log = logging.getLogger("vbi.study")
GROUPS = PRESET_GROUPS
DEFAULT_OUTPUTS = ["peak_midspan_displacement", "daf", "peak_midspan_acceleration", "peak_body_acceleration",
                   "peak_contact_force", "min_contact_force"]
ERROR_CHARS = 240   # stored length of a failed sample's error message


# ------------------------------------------------------------------------------ schema
@dataclass
class FactorSchema:
    """One factor of a study file (exactly one of ``range``, ``scale``, ``levels``)."""

    key: Optional[str] = None             # dotted config key (vehicle.body_mass) or a group (solver)
    range: Optional[List[float]] = None   # [low, high] in the key's units
    scale: Optional[List[float]] = None   # [low, high] multipliers of the base run's value
    levels: Optional[List[Any]] = None    # discrete values (numbers or preset names)
    n_levels: Optional[int] = None        # grid design: points on a range / scale
    step: Optional[float] = None          # grid design: points every `step` on a range (both ends kept)
    refine_resonances: bool = False       # grid speed factor: add points near v = f1 D / i (D: load spacings)
    units: Optional[str] = None           # default: from the key
    long_name: Optional[str] = None
    group: Optional[str] = None           # a dimensionless group of Table 3-1 (range / levels in its values)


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
    factors: Dict[str, FactorSchema] = field(default_factory=dict)
    outputs: List[str] = field(default_factory=lambda: list(DEFAULT_OUTPUTS))
    histories: List[str] = field(default_factory=list)   # time histories kept per sample
    history_dt: float = 0.002             # [s] common time grid of the kept histories
    model: str = "vbi"                    # vbi, or python:package.module:function
    workers: int = 2                      # LocalCluster size when no scheduler is named
    scheduler: Optional[str] = None       # tcp://host:port; default: $DASK_SCHEDULER_ADDRESS
    connect_timeout: float = 10.0         # [s]
    batch_size: Optional[int] = None      # samples per Dask task (= zarr chunk); None: auto
    write_from: str = "workers"           # workers (shared file system) | client
    progress: bool = True
    sensitivity: bool = True              # sensitivity.nc at the end (sobol, morris)
    report: bool = True                   # vbi-study builds the report at its end (vbi-report)
    notes: str = ""                       # text for the report (e.g. comparison with the thesis)
    verify: bool = False                  # only check the store of the run dir, compute nothing
    max_store_gb: float = 20.0            # refuse a study whose store would be larger [GiB]
    allow_python_model: bool = False      # model: python:... runs that code: say so explicitly
    file: Optional[str] = None            # a study file given by path (instead of study=<name>)
    realizations: int = 1                 # track realizations per sample (seed + r); 1: the track as given
    statistic: str = DEFAULT_STATISTIC    # over the realizations, for the indices: mean | std | min | quantile | max
    quantile: float = DEFAULT_QUANTILE    # statistic: quantile (0 < q < 1)
    restart: bool = False                 # discard the run dir's store (of any study) and start afresh


@dataclass
class StudyAppSchema(RunSchema):
    """Top level of the ``vbi-study`` config: the base run plus ``study``."""

    study: StudySchema = field(default_factory=StudySchema)


def study_dirs() -> list[Path]:
    """Where study files are looked up, first found wins: ``$VBI_STUDY_PATH``
    (os.pathsep-separated), ./studies, and the studies shipped with the package."""
    from importlib import resources

    extra = [Path(p) for p in os.environ.get("VBI_STUDY_PATH", "").split(os.pathsep) if p]
    dirs = [*extra, Path.cwd() / "studies", Path(str(resources.files(STUDIES_PACKAGE)))]
    seen, out = set(), []
    for d in dirs:
        r = d.resolve()
        if r not in seen and r.is_dir():
            seen.add(r)
            out.append(r)
    return out


def shipped_studies() -> list[str]:
    """Names of the study files found in :func:`study_dirs` (no file is parsed)."""
    return sorted({p.stem for d in study_dirs() for p in d.glob("*.yaml")})


def study_file(name: str) -> Path:
    """The file of study ``name`` (a name, not a path), first found in :func:`study_dirs`; a
    file that shadows one of the same name further down the list is named in a warning."""
    if (not isinstance(name, str) or not name or len(name) > 200
            or not name.replace("_", "a").replace("-", "a").isalnum()):
        shown = name if not isinstance(name, str) or len(name) <= 60 else f"{name[:40]}...({len(name)} characters)"
        raise ConfigError(f"study = {shown!r}: a study is named by its file name without .yaml (at most 200 "
                          f"letters, digits, _ and -; a file by its path: study.file=...); shipped studies: "
                          f"{', '.join(shipped_studies())}")
    found = study_files(name)
    if len(found) > 1:
        log.warning("study %s: using %s (it shadows %s)", name, found[0], ", ".join(map(str, found[1:])))
    if found:
        return found[0]
    raise ConfigError(f"study = {name!r}: no such study file in {', '.join(map(str, study_dirs()))}; "
                      f"available: {', '.join(shipped_studies())}")


def study_files(name: str) -> list[Path]:
    """Every file of study ``name`` in :func:`study_dirs`, in the order they are searched."""
    return [d / f"{name}.yaml" for d in study_dirs() if (d / f"{name}.yaml").is_file()]


# what a study file may set under ``hydra``: where it writes.  Anything else there is Hydra's
# machinery (callbacks, launchers, logging configs, the job's environment) that instantiates
# objects or changes the process, and a study file is data, not code.
HYDRA_KEYS_IN_STUDY_FILES = ("hydra.run.dir", "hydra.sweep.dir", "hydra.sweep.subdir")
PYTHON_MODEL_ENV = "VBI_ALLOW_PYTHON_MODEL"


def check_study_file(path: Path, node: DictConfig, shadows: bool = False) -> None:
    """Refuse what a study file may not do by itself: set Hydra keys other than its output
    dirs, grant itself ``study.allow_python_model``, or run code while it shadows a shipped
    study of the same name (``shadows``)."""
    hydra_node = node.get("hydra")
    if hydra_node is not None:
        keys = [f"hydra.{k}" for k in _leaf_keys(OmegaConf.to_container(hydra_node))] \
            if isinstance(hydra_node, DictConfig) else ["hydra"]
        bad = [k for k in keys if k not in HYDRA_KEYS_IN_STUDY_FILES]
        if bad:
            raise ConfigError(f"{path}: {', '.join(bad[:5])}: a study file may set only "
                              f"{', '.join(HYDRA_KEYS_IN_STUDY_FILES)} under hydra (callbacks, launchers, "
                              "logging and the job's environment are the command line's: give them there)")
    st = node.study
    if st.get("allow_python_model") is not None:
        raise ConfigError(f"{path}: study.allow_python_model: a study file cannot grant itself the permission to "
                          "run Python code; give study.allow_python_model=true on the command line (or set "
                          f"{PYTHON_MODEL_ENV}=1) if you trust the file")
    model = st.get("model", "vbi")
    if shadows and model != "vbi":
        raise ConfigError(f"{path}: study.model = {model!r}: this file shadows a shipped study of the same name, "
                          "so it may not run Python code; rename it (and run it by its new name or with "
                          "study.file=...)")


def register_studies(names: list[str], files: dict[str, Path] | None = None) -> list[Path]:
    """Register the schema and the named studies in Hydra's ConfigStore; only these study files
    are read, so a broken file elsewhere does not stop another study.  ``files`` maps names to
    study files given by path (``study.file=...``)."""
    from hydra.core.config_store import ConfigStore

    cs = ConfigStore.instance()
    cs.store(name="vbi_study_schema", node=StudyAppSchema)
    paths = []
    for name in names:
        path = (files or {}).get(name) or study_file(name)
        try:
            node = OmegaConf.load(path)
        except Exception as exc:  # noqa: BLE001 - YAML and OmegaConf raise many kinds
            raise ConfigError(f"{path}: not a readable study file ({type(exc).__name__}: "
                              f"{' '.join(str(exc).split())})") from None
        if not isinstance(node, DictConfig) or not isinstance(node.get("study"), DictConfig):
            raise ConfigError(f"{path}: a study file needs a 'study:' section (see studies/README.md)")
        check_study_file(path, node, shadows=name not in (files or {}) and len(study_files(name)) > 1)
        if not node.study.get("name"):
            node.study.name = name
        cs.store(group="study", name=name, node=node, package="_global_")
        paths.append(path)
    return paths


def file_study(path: str | Path) -> tuple[str, Path]:
    """The name and path of a study file given by path (``study.file=...``)."""
    p = Path(path).expanduser()
    if p.suffix != ".yaml" or not p.is_file():
        raise ConfigError(f"study.file = {str(path)!r}: must be an existing .yaml study file")
    return p.stem, p.resolve()


def compose_study(name: str, overrides: list[str] | None = None, file: str | Path | None = None) -> DictConfig:
    """Compose ``vbi-study``'s configuration for study ``name`` in Python (as the CLI does), or
    for the study file ``file`` (its name is the file's stem)."""
    if file is not None:
        name, path = file_study(file)
        register_studies([name], {name: path})
    else:
        register_studies([name])
    plain = plain_config(hydra_compose("study", [f"study={name}", *(overrides or [])]))
    return OmegaConf.create(plain)


# --------------------------------------------------------------------------- validated
@dataclass(frozen=True)
class StudySpec:
    """A validated study: the design, its factors and outputs, the base run and run settings."""

    name: str
    description: str
    design: str
    n: int
    seed: int
    second_order: bool
    morris_levels: int
    factors: tuple[Factor, ...]
    outputs: tuple[str, ...]
    histories: tuple[str, ...]
    history_dt: float
    model: str
    base: dict                      # resolved base run configuration (plain)
    batch_size: int
    workers: int
    scheduler: str | None
    connect_timeout: float
    write_from: str
    progress: bool
    sensitivity: bool
    report: bool = True
    notes: str = ""
    long_names: dict = field(default_factory=dict)   # factor name -> long name
    verify: bool = False
    realizations: int = 1           # track realizations per sample (realizations.py)
    statistic: str = DEFAULT_STATISTIC
    quantile: float = DEFAULT_QUANTILE
    # "group=name" -> the resolved content of each preset a factor's levels name: composed once
    # here, so that workers apply levels without starting Hydra (0.2 s per preset and worker)
    presets: dict = field(default_factory=dict)
    # label -> {"file", "path", "sha256", "size"} of every input file the runs read (vbi.study.inputs)
    inputs: dict = field(default_factory=dict)
    restart: bool = False           # study.restart: discard the store of the run dir first

    def sample_config(self, values: dict[Factor, Any]) -> dict:
        """The run configuration of one sample (see :func:`apply_values`)."""
        return apply_values(self.base, values, self.presets)

    @property
    def n_samples(self) -> int:
        return n_samples(self.design, list(self.factors), self.n, self.second_order)

    def identity(self) -> dict:
        """What defines the study's results (the store's fingerprint is a hash of it)."""
        ident = {"name": self.name, "design": self.design, "n": self.n, "seed": self.seed,
                 "second_order": self.second_order, "morris_levels": self.morris_levels,
                 "factors": [_factor_identity(f) for f in self.factors], "outputs": list(self.outputs),
                 "histories": list(self.histories), "history_dt": self.history_dt, "model": self.model,
                 "base": self.base}
        # only when set: a study without realizations keeps the fingerprint (and store) it had
        if (self.realizations, self.statistic, self.quantile) != (1, DEFAULT_STATISTIC, DEFAULT_QUANTILE):
            ident.update(realizations=self.realizations, statistic=self.statistic, quantile=self.quantile)
        # the contents of the input files, only when there are any: other studies keep their fingerprints
        if self.inputs:
            ident["inputs"] = {label: rec["sha256"] for label, rec in self.inputs.items()}
        return ident

    @property
    def fingerprint(self) -> str:
        return hashlib.sha256(json.dumps(self.identity(), sort_keys=True, default=str).encode()).hexdigest()[:16]


def _factor_identity(f: Factor) -> dict:
    # without a group, as before groups existed: those studies keep their fingerprints (and stores)
    return {k: v for k, v in f.__dict__.items() if not (k == "group" and v is None)}


STUDY_KEYS = tuple(f.name for f in fields(StudySchema))
FACTOR_KEYS = tuple(f.name for f in fields(FactorSchema))
MAX_SEED = 2**32 - 1
MAX_LEVELS = 10_000          # levels of one factor: a grid of more is a typo (a step of 1e-9)


def _err(key: str, msg: str) -> ConfigError:
    return ConfigError(f"{key}: {msg}")


def key_units(key: str) -> str:
    """SI units of a configuration key (speed in km/h, as its name says)."""
    last = key.rsplit(".", 1)[-1]
    table = {"speed_kmh": "km/h", "E": "Pa", "I": "m4", "mass_per_length": "kg m-1", "force": "N",
             "dt": "s", "free_vibration_s": "s", "spans": "m", "output_x": "m", "omega_l": "rad m-1",
             "omega_u": "rad m-1",
             "G": "Pa", "Iz": "m4", "J": "m4", "A": "m2", "mass_moment_per_length": "kg m", "eccentricity": "m",
             "deck_edges": "m"}
    if last in table:
        return table[last]
    for suffix, unit in (("_inertia", "kg m2"), ("_mass", "kg"), ("_stiffness", "N m-1"),
                         ("_damping", "N s m-1"), ("_distance", "m"), ("_wheelbase", "m")):
        if last.endswith(suffix) or last == suffix[1:]:
            return unit
    return "1"


def load_study(cfg: DictConfig | dict) -> StudySpec:
    """Validate a composed ``vbi-study`` configuration; raise :class:`ConfigError` on bad input."""
    plain = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else copy.deepcopy(cfg)
    st = plain.pop("study", None) or {}
    plain.pop("hydra", None)
    base = plain
    design = st.get("design")
    if design not in DESIGNS:
        raise _err("study.design", f"{design!r}: must be one of {', '.join(DESIGNS)}")
    n = st.get("n")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise _err("study.n", f"{n!r}: must be an integer >= 1")
    if design == "sobol" and n & (n - 1):
        lo = 2 ** int(math.log2(n))
        raise _err("study.n", f"{n}: a Sobol design needs a power of 2 (e.g. {lo} or {2 * lo})")
    if design in ("morris", "lhs") and n < 2:
        raise _err("study.n", f"{n}: a {design} design needs n >= 2")
    check_keys(st, STUDY_KEYS, "study", "a study")
    for name, fs in (st.get("factors") or {}).items():
        if isinstance(fs, dict):
            check_keys(fs, FACTOR_KEYS, f"study.factors.{name}", "a factor")
    seed = st.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
        raise _err("study.seed", f"{seed!r}: must be an integer in [0, {MAX_SEED}] (2**32 - 1: the seeds numpy "
                   "and the track generators take)")
    levels = st.get("morris_levels", 4)
    if design == "morris" and not (isinstance(levels, int) and not isinstance(levels, bool)
                                   and 2 <= levels <= 100 and levels % 2 == 0):
        raise _err("study.morris_levels", f"{levels!r}: must be an even integer in [2, 100] (the levels of the "
                   "Morris grid; 4 is usual)")
    timeout = st.get("connect_timeout", 10.0)
    check_number("study.connect_timeout", timeout, gt=0, le=3600)
    model = st.get("model", "vbi")
    if model != "vbi":
        if not (st.get("allow_python_model") or os.environ.get(PYTHON_MODEL_ENV) == "1"):
            raise _err("study.model", f"{model!r} imports and runs Python code from this study file; "
                       f"give study.allow_python_model=true on the command line (or set {PYTHON_MODEL_ENV}=1) "
                       "if you trust it")
        python_model(model)   # import now: a typo fails before any work
    raw = st.get("factors") or {}
    if not raw:
        raise _err("study.factors", "a study needs at least one factor")
    t_base = 0.0
    if model == "vbi":
        try:
            t_base = float(build_system(base).t[-1])
        except ConfigError as exc:
            raise ConfigError(f"the study's base run is invalid: {exc}") from None
    else:
        check_run_keys(base)
    factors, long_names = [], {}
    for name, fs in raw.items():
        f, long_name = _factor(name, fs, design, base, model)
        same = [g.name for g in factors if g.key == f.key]
        if same:
            raise _err(f"study.factors.{name}.key", f"{f.key!r} is already the key of factor {same[0]}: two factors "
                       "on one key would overwrite each other (one of them would have no effect)")
        factors.append(f)
        long_names[name] = long_name
    for i, (f, fs) in enumerate(zip(list(factors), raw.values())):
        if fs.get("refine_resonances") and model == "vbi":
            factors[i] = refine_resonances(f, factors, base)
    outputs = tuple(st.get("outputs") or ())
    histories = tuple(st.get("histories") or ())
    if not outputs:
        raise _err("study.outputs", "name at least one output")
    if model == "vbi":
        for key, names, allowed in (("study.outputs", outputs, SCALARS), ("study.histories", histories, HISTORIES)):
            bad = [o for o in names if o not in allowed]
            if bad:
                raise _err(key, f"{bad}: unknown; allowed: {', '.join(allowed)}")
    elif histories:
        raise _err("study.histories", "time histories are only available for model = vbi")
    stored = {*outputs, *histories, *map(stats_name, outputs)}
    if model == "vbi":
        stored |= {c for h in histories for d in VARIABLES[h][0] for c in DECK_COORDS.get(d, ())}
    clash = [f.name for f in factors if f.name in stored or f.name in RESERVED]
    if clash:
        deck = sorted(stored & {c for cs in DECK_COORDS.values() for c in cs})
        raise _err("study.factors", f"{clash}: factor names must differ from the stored outputs and statistics "
                   f"and from {RESERVED}{' and the coordinates of the kept histories ' + str(deck) if deck else ''}")
    realizations, statistic, quantile = check_realizations(st, base, factors, model)
    hdt = st.get("history_dt", 0.002)
    if histories and not (isinstance(hdt, (int, float)) and hdt > 0):
        raise _err("study.history_dt", f"{hdt!r}: must be a time step > 0 [s]")
    spec_n = n_samples(design, factors, n, bool(st.get("second_order")))
    _check_design_size(spec_n, len(factors))
    budget = check_number("study.max_store_gb", st.get("max_store_gb", 20.0), gt=0)
    # first with the base run's duration: a far too large study is refused before its factor values are built
    _check_store_size(spec_n, len(factors), outputs, histories, float(hdt), t_base, base, budget, realizations)
    t_max = 0.0
    if model == "vbi":
        for f in factors:
            t_max = max(t_max, _check_factor_values(f, base))
    _check_store_size(spec_n, len(factors), outputs, histories, float(hdt), t_max, base, budget, realizations)
    batch = st.get("batch_size")
    if batch is None:
        batch = auto_batch_size(spec_n, realizations)
    elif not isinstance(batch, int) or batch < 1:
        raise _err("study.batch_size", f"{batch!r}: must be an integer >= 1 or null (auto)")
    write_from = st.get("write_from", "workers")
    if write_from not in ("workers", "client"):
        raise _err("study.write_from", f"{write_from!r}: must be workers or client")
    workers = st.get("workers", 2)
    if not isinstance(workers, int) or workers < 1:
        raise _err("study.workers", f"{workers!r}: must be an integer >= 1")
    scheduler = st.get("scheduler") or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    name = st.get("name") or "study"
    from .inputs import input_files  # the files the runs read, hashed (inputs imports this module)

    return StudySpec(
        name=name, description=st.get("description", ""), design=design, n=n, seed=int(st.get("seed", 0)),
        second_order=bool(st.get("second_order", False)), morris_levels=int(st.get("morris_levels", 4)),
        factors=tuple(factors), outputs=outputs, histories=histories, history_dt=float(hdt), model=model,
        base=base, batch_size=int(batch), workers=workers, scheduler=scheduler,
        connect_timeout=float(st.get("connect_timeout", 10.0)), write_from=write_from,
        progress=bool(st.get("progress", True)), sensitivity=bool(st.get("sensitivity", True)),
        report=bool(st.get("report", True)), notes=str(st.get("notes") or ""), long_names=long_names,
        verify=bool(st.get("verify", False)), realizations=realizations, statistic=statistic, quantile=quantile,
        presets={f"{f.key}={lv}": preset(f.key, str(lv)) for f in factors if model == "vbi" and f.key in GROUPS
                 for lv in f.levels},
        inputs=input_files(base, factors) if model == "vbi" else {}, restart=bool(st.get("restart", False)))


RESERVED = ("sample", "time", "wheel", "car", "dof", "dof_units", "order", "parameter", "status", "error",
            "design_matrix", "realization", "statistic")
# the bridge's history dims and their coordinates: reserved only in a study that keeps such a history
DECK_COORDS = {"track": ("track", "track_eccentricity"), "edge": ("edge", "edge_y")}


def auto_batch_size(n: int, realizations: int = 1) -> int:
    """Samples per task: ~64 tasks, each 8..64 runs (a rail-car run is ~10 ms, a task >= 0.1 s);
    a sample is ``realizations`` runs."""
    runs = int(min(64, max(8, math.ceil(n * realizations / 64))))
    return max(1, math.ceil(runs / realizations))


def _factor(name: str, fs: dict, design: str, base: dict, model: str) -> tuple[Factor, str]:
    pre = f"study.factors.{name}"
    if not name.isidentifier():
        raise _err(pre, "a factor name must be a valid identifier (letters, digits, _)")
    if fs.get("group") is not None:
        return _group_factor(name, fs, design, base, model)
    key = fs.get("key")
    if not key:
        raise _err(f"{pre}.key", "missing: name the configuration key the factor sets")
    given = [k for k in ("range", "scale", "levels") if fs.get(k) is not None]
    if len(given) != 1:
        raise _err(pre, f"give exactly one of range, scale or levels (got {given or 'none'})")
    kind = given[0]
    group = key in GROUPS
    if model == "vbi":
        if group and kind != "levels":
            raise _err(f"{pre}.key", f"{key!r} is a preset group: give levels (preset names)")
        if not group:
            _check_factor_key(pre, key, base)
    units = fs.get("units") or (key_units(key) if model == "vbi" else "1")
    long_name = fs.get("long_name") or (f"{key} preset" if group else key)
    n_levels = fs.get("n_levels")
    if n_levels is not None and not (isinstance(n_levels, int) and 1 <= n_levels <= MAX_LEVELS):
        raise _err(f"{pre}.n_levels", f"{n_levels!r}: must be an integer, at most {MAX_LEVELS}")
    if kind == "levels":
        levels = [_freeze(v) for v in fs["levels"]]
        if not levels:
            raise _err(f"{pre}.levels", "empty: give at least one level")
        if len(levels) > MAX_LEVELS:
            raise _err(f"{pre}.levels", f"{len(levels)} levels: at most {MAX_LEVELS} per factor")
        seen = [json.dumps(_thaw(v), sort_keys=True) for v in map(_as_float, levels)]
        dup = sorted({fs["levels"][i] for i, k in enumerate(seen) if seen.count(k) > 1}, key=str)
        if dup:
            raise _err(f"{pre}.levels", f"{list(fs['levels'])}: levels must be distinct ({dup} given twice)")
        if group:
            allowed = available_presets()[key]
            bad = [lv for lv in levels if lv not in allowed]
            if bad:
                raise _err(f"{pre}.levels", f"{bad}: unknown {key} presets; allowed: {', '.join(allowed)}")
        return Factor(name, key, levels=tuple(levels), units=units), long_name
    lo_hi = fs[kind]
    if (not isinstance(lo_hi, list) or len(lo_hi) != 2
            or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in lo_hi)):
        raise _err(f"{pre}.{kind}", f"{lo_hi!r}: must be [low, high], two finite numbers")
    lo, hi = map(float, lo_hi)
    if not lo < hi:
        raise _err(f"{pre}.{kind}", f"[{lo:g}, {hi:g}] is empty: need low < high")
    if kind == "scale":
        bv = get(base, key)
        if not isinstance(bv, (int, float)) or isinstance(bv, bool):
            hint = f" (scale one element, e.g. {key}[0])" if isinstance(bv, list) else ""
            raise _err(f"{pre}.scale", f"the base value of {key} ({bv!r}) is not a number{hint}; "
                       "use range or levels")
        if bv == 0:
            raise _err(f"{pre}.scale", f"the base value of {key} is 0, so every multiple of it is 0 (a constant "
                       "factor); use range")
    step = fs.get("step")
    if step is not None or fs.get("refine_resonances"):
        return _stepped_factor(name, fs, design, lo, hi, units), long_name
    if design == "grid" and not (isinstance(n_levels, int) and n_levels >= 2):
        raise _err(f"{pre}.n_levels", f"{n_levels!r}: a grid design needs n_levels >= 2 for a {kind} factor "
                   "(or give levels)")
    return Factor(name, key, lo, hi, relative=kind == "scale", n_levels=n_levels, units=units), long_name


def _group_factor(name: str, fs: dict, design: str, base: dict, model: str) -> tuple[Factor, str]:
    """A factor whose values are a dimensionless group, realised through one key."""
    pre = f"study.factors.{name}"
    group = fs["group"]
    if model != "vbi":
        raise _err(f"{pre}.group", "dimensionless groups are the vbi model's (study.model = vbi)")
    if group not in GROUP_KEYS:
        raise _err(f"{pre}.group", f"{group!r}: one of {', '.join(GROUP_KEYS)}{suggest(str(group), GROUP_KEYS)}")
    try:
        key = fs.get("key") or default_key(group, base)
    except ConfigError as exc:
        raise _err(f"{pre}.key", str(exc)) from None
    _check_factor_key(pre, key, base)
    if key in GROUPS:
        raise _err(f"{pre}.key", f"{key!r} is a preset group; a dimensionless group is realised by a numeric key")
    if fs.get("scale") is not None or fs.get("step") is not None or fs.get("refine_resonances"):
        raise _err(pre, f"a group factor takes range or levels in the values of {group} (not scale or step)")
    given = [k for k in ("range", "levels") if fs.get(k) is not None]
    if len(given) != 1:
        raise _err(pre, f"give exactly one of range or levels (values of {group}; got {given or 'none'})")
    vals = fs[given[0]]
    if not (isinstance(vals, list) and vals and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                    and math.isfinite(v) and v > 0 for v in vals)):
        raise _err(f"{pre}.{given[0]}", f"{vals!r}: values of {group} must be finite numbers > 0")
    long_name = fs.get("long_name") or f"{GROUP_NAMES[group]} (through {key})"
    units = fs.get("units") or "1"
    if given[0] == "levels":
        if len(set(vals)) != len(vals):
            raise _err(f"{pre}.levels", f"{vals}: levels must be distinct")
        return Factor(name, key, levels=tuple(float(v) for v in vals), units=units, group=group), long_name
    if len(vals) != 2 or not vals[0] < vals[1]:
        raise _err(f"{pre}.range", f"{vals!r}: must be [low, high] with low < high")
    n_levels = fs.get("n_levels")
    if design == "grid" and not (isinstance(n_levels, int) and n_levels >= 2):
        raise _err(f"{pre}.n_levels", f"{n_levels!r}: a grid design needs n_levels >= 2 for a range factor "
                   "(or give levels)")
    return Factor(name, key, float(vals[0]), float(vals[1]), n_levels=n_levels, units=units, group=group), long_name


def _stepped_factor(name: str, fs: dict, design: str, lo: float, hi: float, units: str) -> Factor:
    """A grid factor on a range with points every ``step`` (the last one at ``high``)."""
    pre = f"study.factors.{name}"
    step = fs.get("step")
    if design != "grid" or fs.get("scale") is not None:
        raise _err(f"{pre}.step", "step and refine_resonances are for a range factor of a grid design")
    if not (isinstance(step, (int, float)) and 0 < step <= hi - lo):
        raise _err(f"{pre}.step", f"{step!r}: must be a number in (0, high - low] = (0, {hi - lo:g}]")
    if fs.get("n_levels") is not None:
        raise _err(f"{pre}.n_levels", "give n_levels or step, not both")
    n = int(math.floor((hi - lo) / step + 1e-9))
    if n + 1 > MAX_LEVELS:
        raise _err(f"{pre}.step", f"{step:g} on [{lo:g}, {hi:g}] gives {n + 1:.4g} levels, more than {MAX_LEVELS} "
                   "per factor: take a larger step")
    levels = [round(lo + i * step, 9) for i in range(n + 1)]
    if levels[-1] < hi - 1e-9:
        levels.append(hi)
    return Factor(name, fs["key"], lo, hi, levels=tuple(levels), units=units)


def refine_resonances(f: Factor, factors: list[Factor], base: dict) -> Factor:
    """Add speed points near the resonance speeds ``v_i = f1 D / i`` of the base bridge (f1) and
    every vehicle of the study (each load spacing D of the base vehicle or of every level of a
    ``vehicle`` factor): ``v_i`` and ``v_i`` +- 1/5 and 2/5 of the grid step, inside the range."""
    from ..analytic import resonance_speeds
    from ..config import preset
    from ..system import validate
    from ..vehicles import build_vehicle

    if f.key != "speed_kmh":
        raise _err(f"study.factors.{f.name}.refine_resonances", "only for the speed factor (key speed_kmh)")
    f1 = validate(base).coarse.freqs[0]
    names = next((g.levels for g in factors if g.key == "vehicle"), None)
    vehicles = [build_vehicle({"vehicle": preset("vehicle", n)}) for n in names] if names else [build_vehicle(base)]
    step = (f.high - f.low) / max(len(f.levels) - 1, 1)
    extra = set()
    for veh in vehicles:
        for _, _, v in resonance_speeds(f1, veh.load_spacings, f.low - step, math.inf):
            extra.update(round(v + k * step / 5, 2) for k in (-2, -1, 0, 1, 2))
    levels = sorted({*f.levels, *(v for v in extra if f.low <= v <= f.high)})
    return replace(f, levels=tuple(levels))


def _leaf_keys(d: dict, prefix: str = "") -> list[str]:
    out = []
    for k, v in d.items():
        out += _leaf_keys(v, f"{prefix}{k}.") if isinstance(v, dict) else [f"{prefix}{k}"]
    return out


def _check_factor_key(pre: str, key: str, base: dict) -> None:
    """A factor's key must be a key of the base run (or of the model a group names), and a list
    element must be inside its list."""
    parts = parse_key_or_error(pre, key)
    head = ".".join(str(p) for p in parts[:2] if isinstance(p, str))
    group = parts[0] if len(parts) > 1 else None
    known = has(base, key) or (group in GROUPS and isinstance(parts[1], str) and len(parts) == 2
                               and parts[1] in REGISTRIES[group].keys_of(base.get(group) or {}))
    if not known:
        if has(base, head) and isinstance(parts[-1], int):
            val = get(base, key.rsplit("[", 1)[0])
            what = (f"has {len(val)} elements" if isinstance(val, list)
                    else f"is {val!r}, not a list (give it as a list in the base run to vary one element)")
            raise _err(f"{pre}.key", f"{key!r}: {key.rsplit('[', 1)[0]} {what}")
        raise _err(f"{pre}.key", f"{key!r} is not a key of the base run{suggest(key, _leaf_keys(base))} "
                   f"(keys there: {', '.join(_leaf_keys(base))}; or a preset group: {', '.join(GROUPS)})")


def parse_key_or_error(pre: str, key: str) -> list:
    try:
        return parse_key(key)
    except ConfigError as exc:
        raise _err(f"{pre}.key", str(exc)) from None


def _freeze(v: Any) -> Any:
    """A level as a hashable value (lists become tuples)."""
    return tuple(_freeze(x) for x in v) if isinstance(v, (list, tuple)) else v


def _thaw(v: Any) -> Any:
    return [_thaw(x) for x in v] if isinstance(v, (list, tuple)) else v


def _as_float(v: Any) -> Any:
    """Numbers as floats (``4`` and ``4.0`` are one level), anything else as it is."""
    if isinstance(v, tuple):
        return tuple(map(_as_float, v))
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v


def _check_factor_values(f: Factor, base: dict) -> float:
    """Build the base run at each level / both ends of the range: a bad value fails now, with
    the key's own message, not as thousands of failed samples.  Returns the longest simulated
    time of these runs [s]."""
    if f.discrete:
        values = list(f.levels)
    else:
        ends = (f.low, f.high)
        values = [v * float(get(base, f.key)) for v in ends] if f.relative else list(ends)
    t_max, notes = 0.0, {}
    for v in values:
        try:
            system = build_system(apply_values(base, {f: v}))
        except ConfigError as exc:
            raise ConfigError(f"study.factors.{f.name} ({f.key} = {v!r}) gives an invalid run: {exc}") from None
        t_max = max(t_max, float(system.t[-1]))
        for note in validity_notes(system):
            notes.setdefault(note, v)
    for note, v in notes.items():
        logging.getLogger("vbi").warning("study.factors.%s (%s = %r): outside the model's validity: %s",
                                         f.name, f.key, v, note)
    return t_max


def _check_store_size(n: int, n_factors: int, outputs, histories, history_dt: float, t_max: float, base: dict,
                      budget_gb: float, realizations: int = 1) -> None:
    """Refuse a study whose store (outputs, kept histories, design) would exceed the budget."""
    # with realizations: every realization's outputs and their statistics; histories of realization 0 only
    per_output = 1 if realizations == 1 else realizations + len(STATISTICS)
    per_sample = len(outputs) * per_output + 2 * n_factors + 4
    if histories:
        from ..vehicles import build_vehicle

        veh = build_vehicle(base)
        width = {"wheel": veh.n_wheels, "car": len(veh.bodies), "dof": veh.n_dofs, "order": N_ORDERS, "edge": 2}
        n_time = t_max / history_dt + 1
        for h in histories:
            dims = VARIABLES[h][0]
            per_sample += n_time * math.prod(width.get(d, 1) for d in dims[1:])
    need = 8.0 * n * per_sample / 2**30
    if not need <= budget_gb:
        each = f" ({realizations} realizations each)" if realizations > 1 else ""
        fewer = ", study.realizations" if realizations > 1 else ""
        raise _err("study", f"{n:.4g} samples{each} x {per_sample:.4g} values would need about {need:.3g} GiB, more "
                   f"than study.max_store_gb = {budget_gb:g}: lower study.n{fewer} or the factor levels, keep fewer "
                   "histories or a coarser study.history_dt, or raise study.max_store_gb")


MAX_SAMPLES = 2**27     # 134 million runs: weeks on a large cluster; the design alone takes gigabytes


def _check_design_size(n: int, n_factors: int) -> None:
    """Refuse a design the client could not hold: its matrix (and SALib's working copies) is
    about ``3 n (D + 2)`` floats in memory, whatever ``study.max_store_gb`` allows on disk."""
    need = 3 * 8.0 * n * (n_factors + 2) / 2**30
    if n > MAX_SAMPLES:
        raise _err("study", f"{n:.4g} samples (design matrix about {need:.3g} GiB in memory): at most "
                   f"{MAX_SAMPLES:.4g} samples per study; lower study.n or the factor levels, or split the study")


def apply_values(base: dict, values: dict[Factor, Any], presets: dict | None = None) -> dict:
    """The run configuration of one sample: presets first, then keys (values are final, i.e.
    relative factors already multiplied; a list-valued level may come as its stored label).
    ``presets``: resolved preset contents by ``"group=name"`` (:attr:`StudySpec.presets`); others
    are composed."""
    cfg = json.loads(json.dumps(base))
    # presets first, then keys, then the dimensionless groups (each solved with the others held)
    for f, v in sorted(values.items(), key=lambda kv: (kv[0].group is not None, kv[0].key not in GROUPS)):
        if f.group is not None:
            solve_key(cfg, f.group, f.key, float(v))
        elif f.key in GROUPS:
            content = (presets or {}).get(f"{f.key}={v}")
            cfg[f.key] = copy.deepcopy(preset(f.key, str(v)) if content is None else content)
        else:
            put(cfg, f.key, f.config_value(v))
    return cfg


def python_model(spec: str) -> Callable[[dict], dict]:
    """Import ``python:package.module:function`` (a function of factor values -> outputs)."""
    if not spec.startswith("python:") or spec.count(":") != 2:
        raise _err("study.model", f"{spec!r}: must be vbi or python:package.module:function")
    _, mod, fn = spec.split(":")
    try:
        return getattr(importlib.import_module(mod), fn)
    except (ImportError, AttributeError) as exc:
        raise _err("study.model", f"{spec!r}: cannot import ({exc})") from None


def output_meta(spec: StudySpec, name: str) -> tuple[tuple[str, ...], str, str]:
    """(dims, units, long_name) of a stored output or history."""
    if spec.model == "vbi":
        return VARIABLES[name]
    return (), "1", name
