"""Configuration: Hydra composition, validation with clear messages, and model building.

The data path is ``compose(overrides) -> validate -> build_system(cfg)``: every key is checked
here, with a message naming the key and its allowed range, before any numerics run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg as sla
from omegaconf import DictConfig, OmegaConf

from . import track as track_mod
from . import vehicles
from .bridge import BridgeModel, build_beam, make_bridge_model
from .solvers import SOLVERS
from .system import System, assemble_system

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
VEHICLE_TYPES = ("moving_force", "sprung_mass", "rail_car_10dof", "generic")
TRACK_TYPES = ("smooth", "psd")
STEPS_PER_PERIOD = 40        # default dt = 1 / (STEPS_PER_PERIOD * f_max)
MIN_STEPS_PER_PERIOD = 5     # a user dt coarser than this cannot resolve the model
MODAL_FACTOR = 3.0           # auto modal reduction keeps modes up to MODAL_FACTOR * f_max
ELEMENTS_PER_HALF_WAVE = 4   # of the highest retained mode: f within ~0.03 % (see tests)


class ConfigError(ValueError):
    """An invalid configuration value; the message names the key and the allowed values."""


@dataclass
class RunSchema:
    """Typed top level of a run config (``speed_kmh=10`` composes to 10.0, ``speed_kmh=fast`` is
    rejected by Hydra); the group contents are checked by the builders below."""

    speed_kmh: float = 100.0
    bridge: Any = None
    vehicle: Any = None
    track: Any = None
    solver: Any = None


def _register_schema() -> None:
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="vbi_run_schema", node=RunSchema)


_register_schema()


def compose(overrides: list[str] | None = None) -> DictConfig:
    """Compose the run configuration from ``conf/`` with Hydra overrides.

    Example: ``vbi.compose(["vehicle=rail_car_10dof", "speed_kmh=200"])``.
    """
    try:
        cfg = hydra_compose("config", overrides)
    except ConfigError as exc:
        raise ConfigError(f"{exc}\nAvailable presets: {available_presets()}") from None
    cfg = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
    cfg.pop("hydra", None)
    return cfg


def hydra_compose(config_name: str, overrides: list[str] | None = None,
                  return_hydra_config: bool = False) -> DictConfig:
    """Compose ``conf/<config_name>.yaml`` with Hydra outside an app; a Hydra error (unknown
    preset, malformed override, wrong type) becomes a :class:`ConfigError`."""
    from hydra import compose as _compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException

    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
            return _compose(config_name=config_name, overrides=list(overrides or []),
                            return_hydra_config=return_hydra_config)
    except HydraException as exc:
        raise ConfigError(hydra_message(exc)) from None


def hydra_message(exc: Exception) -> str:
    """A Hydra error with its cause (OmegaConf's type errors name the key and the value)."""
    cause = exc.__cause__
    return f"{exc}: {str(cause).splitlines()[0]}" if cause is not None and str(cause) else str(exc)


def available_presets() -> dict[str, list[str]]:
    """Preset names per config group."""
    return {g: sorted(p.stem for p in (CONF_DIR / g).glob("*.yaml"))
            for g in ("bridge", "vehicle", "track", "solver")}


# ----------------------------------------------------------------------------------- checks
def _get(cfg: DictConfig | dict, key: str, default: Any = None) -> Any:
    """Value at a dotted key of a config (plain dicts are walked directly: much faster)."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    node: Any = cfg
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return default
        node = node[part]
    return default if node is None and default is not None else node


def check_number(name: str, val: Any, *, gt: float | None = None, ge: float | None = None,
                 le: float | None = None, lt: float | None = None, integer: bool = False) -> float:
    """Check a numeric value's type and range; raise ConfigError naming ``name`` otherwise."""
    bounds = ((">", gt), (">=", ge), ("<=", le), ("<", lt))
    rng = " and ".join(f"{op} {b}" for op, b in bounds if b is not None)
    ok = isinstance(val, (int, float)) and not isinstance(val, bool) and math.isfinite(val)
    ok = ok and (not integer or float(val).is_integer())
    ok = ok and all(b is None or {">": val > b, ">=": val >= b, "<=": val <= b, "<": val < b}[op]
                    for op, b in bounds) if ok else False
    if not ok:
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"{name} = {val!r}: must be {kind}{' ' + rng if rng else ''}")
    return int(val) if integer else float(val)


def number(cfg: DictConfig, key: str, default: Any = None, **rng) -> float:
    """Read a numeric key and check it with :func:`check_number`."""
    return check_number(key, _get(cfg, key, default), **rng)


def choice(cfg: DictConfig, key: str, allowed: tuple[str, ...], default: Any = None) -> str:
    val = _get(cfg, key, default)
    if val not in allowed:
        raise ConfigError(f"{key} = {val!r}: must be one of {', '.join(allowed)}")
    return val


def per_span(cfg: DictConfig, key: str, n_spans: int, **rng) -> list[float]:
    """A scalar or one value per span, each checked with :func:`check_number`."""
    val = _get(cfg, key)
    vals = val if isinstance(val, list) else [val]
    if len(vals) not in (1, n_spans):
        raise ConfigError(f"{key} = {val!r}: must be a scalar or a list of {n_spans} values (one per span)")
    out = [check_number(f"{key}[{i}]" if isinstance(val, list) else key, x, **rng) for i, x in enumerate(vals)]
    return out * (n_spans if len(out) == 1 else 1)


def auto_or_number(cfg: DictConfig, key: str, **rng) -> float | None:
    val = _get(cfg, key, "auto")
    return None if val in ("auto", None) else number(cfg, key, **rng)


# ------------------------------------------------------------------------------- builders
@dataclass(frozen=True)
class BridgeSpec:
    """Validated, hashable bridge parameters (the cache key for built bridge models)."""

    spans: tuple[float, ...]
    EI: tuple[float, ...]
    m: tuple[float, ...]
    supports: tuple[str, ...]
    damping_ratio: float
    n_elements: int | None
    modes: int | str   # int, "auto" or "full"
    output_x: float | None


def bridge_spec(cfg: DictConfig) -> BridgeSpec:
    spans = _get(cfg, "bridge.spans")
    if not isinstance(spans, list) or not spans:
        raise ConfigError(f"bridge.spans = {spans!r}: must be a non-empty list of span lengths > 0 [m]")
    spans_v = per_span(cfg, "bridge.spans", len(spans), gt=0)
    n = len(spans_v)
    E = per_span(cfg, "bridge.E", n, gt=0)
    I = per_span(cfg, "bridge.I", n, gt=0)
    m = per_span(cfg, "bridge.mass_per_length", n, gt=0)
    sup = _get(cfg, "bridge.supports", "pinned")
    sups = [sup] * (n + 1) if isinstance(sup, str) else sup
    if not isinstance(sups, list) or len(sups) != n + 1 or any(s not in ("pinned", "fixed", "free") for s in sups):
        raise ConfigError(f"bridge.supports = {sup!r}: must be pinned, fixed or free, or a list of {n + 1} of them")
    n_el = _get(cfg, "bridge.n_elements", "auto")
    n_el = None if n_el == "auto" else number(cfg, "bridge.n_elements", ge=2, integer=True)
    modes = _get(cfg, "bridge.modes", "auto")
    if modes not in ("auto", "full"):
        if not (isinstance(modes, int) and not isinstance(modes, bool) and modes >= 1):
            raise ConfigError(f"bridge.modes = {modes!r}: must be auto, full or an integer >= 1")
    xo = _get(cfg, "bridge.output_x", "auto")
    xo = None if xo == "auto" else number(cfg, "bridge.output_x", gt=0, lt=sum(spans_v))
    return BridgeSpec(tuple(spans_v), tuple(e * i for e, i in zip(E, I)), tuple(m), tuple(sups),
                      number(cfg, "bridge.damping_ratio", ge=0, lt=1, default=0.0), n_el, modes, xo)


def build_bridge(spec: BridgeSpec, f_max: float) -> BridgeModel:
    """Bridge model for a spec and the highest frequency that matters, ``f_max`` [Hz].

    Auto rules: keep the modes up to ``MODAL_FACTOR * f_max`` (at least 3); choose elements so
    that the highest retained mode has ``ELEMENTS_PER_HALF_WAVE`` elements per half-wave (at
    least 10 per span, an even number so that midspan is a node).  The mesh, its modes and the
    reduced model are cached per process by (spec, elements, modes), which f_max only selects:
    a sweep over speed, vehicle or bridge damping reuses them and only forms a new ``C``.
    """
    f_keep = MODAL_FACTOR * f_max
    if spec.n_elements is None:
        # bending wave number of the highest kept mode on the softest/heaviest span
        k = max((2 * np.pi * f_keep) ** 0.5 * (m / ei) ** 0.25 for ei, m in zip(spec.EI, spec.m))
        h = np.pi / k / ELEMENTS_PER_HALF_WAVE
        n_el = tuple(max(10, 2 * math.ceil(L / h / 2)) for L in spec.spans)
    else:
        n_el = (spec.n_elements,) * len(spec.spans)
    undamped = replace(spec, damping_ratio=0.0)
    freqs = _beam(undamped, n_el)[1]
    if spec.modes == "full":
        n_modes = None
    else:
        n_modes = spec.modes if spec.modes != "auto" else max(3, int(np.sum(freqs <= f_keep)))
        if n_modes > freqs.size:
            raise ConfigError(f"bridge.modes = {n_modes}: must be <= {freqs.size} (free DOFs of the mesh)")
    model = _reduced_bridge(undamped, n_el, n_modes)
    return model.with_damping(spec.damping_ratio) if spec.damping_ratio > 0 else model


@lru_cache(maxsize=64)
def _beam(spec: BridgeSpec, n_el: tuple[int, ...]):
    """The FE beam of a spec and mesh, and its natural frequencies."""
    beam = build_beam(list(spec.spans), list(spec.EI), list(spec.m), list(n_el), list(spec.supports))
    if beam.free.size == 0 or np.linalg.matrix_rank(beam.K[np.ix_(beam.free, beam.free)]) < beam.free.size:
        raise ConfigError(f"bridge.supports = {list(spec.supports)}: the beam is a mechanism "
                          "(not enough supports); use pinned or fixed supports")
    return beam, beam.modes()[0]


@lru_cache(maxsize=64)
def _reduced_bridge(spec: BridgeSpec, n_el: tuple[int, ...], n_modes: int | None) -> BridgeModel:
    x_out = spec.output_x if spec.output_x is not None else spec.spans[0] / 2
    return make_bridge_model(_beam(spec, n_el)[0], 0.0, n_modes, x_out)


def build_vehicle(cfg: DictConfig) -> vehicles.Vehicle:
    """Validated vehicle from ``cfg.vehicle``."""
    kind = choice(cfg, "vehicle.type", VEHICLE_TYPES)
    if kind == "moving_force":
        offs = _get(cfg, "vehicle.axle_offsets", [0.0])
        offs_v = _offsets(offs)
        force = _get(cfg, "vehicle.force")
        forces = force if isinstance(force, list) else [force] * len(offs_v)
        if len(forces) != len(offs_v):
            raise ConfigError(f"vehicle.force = {force!r}: must be a scalar or one value per axle ({len(offs_v)})")
        forces = [check_number(f"vehicle.force[{i}]", f, gt=0) for i, f in enumerate(forces)]
        return vehicles.moving_force(forces, offs_v)
    if kind == "sprung_mass":
        return vehicles.sprung_mass(
            body_mass=number(cfg, "vehicle.body_mass", gt=0), wheel_mass=number(cfg, "vehicle.wheel_mass", gt=0),
            stiffness=number(cfg, "vehicle.stiffness", gt=0), damping=number(cfg, "vehicle.damping", ge=0))
    if kind == "rail_car_10dof":
        pos = ("body_mass", "body_inertia", "bogie_mass", "bogie_inertia", "wheel_mass", "primary_stiffness",
               "secondary_stiffness", "half_bogie_distance", "half_wheelbase")
        kw = {k: number(cfg, f"vehicle.{k}", gt=0) for k in pos}
        kw |= {k: number(cfg, f"vehicle.{k}", ge=0) for k in ("primary_damping", "secondary_damping")}
        if kw["half_wheelbase"] >= kw["half_bogie_distance"]:
            raise ConfigError(f"vehicle.half_wheelbase = {kw['half_wheelbase']}: must be < "
                              f"vehicle.half_bogie_distance = {kw['half_bogie_distance']}")
        return vehicles.rail_car_10dof(**kw)
    return _generic(cfg)


def _offsets(offs: Any) -> list[float]:
    if not isinstance(offs, list) or not offs:
        raise ConfigError(f"vehicle.axle_offsets = {offs!r}: must be a non-empty list of distances >= 0 [m]")
    vals = [check_number(f"vehicle.axle_offsets[{i}]", x, ge=0) for i, x in enumerate(offs)]
    if vals[0] != 0 or any(b < a for a, b in zip(vals, vals[1:])):
        raise ConfigError(f"vehicle.axle_offsets = {offs!r}: must start at 0 and not decrease "
                          "(distances behind the leading axle)")
    return vals


def _generic(cfg: DictConfig) -> vehicles.Vehicle:
    mats = {}
    for key in ("mass", "damping", "stiffness"):
        try:
            a = np.asarray(_get(cfg, f"vehicle.{key}"), dtype=float)
        except (TypeError, ValueError):
            a = np.zeros((0, 1))
        if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0 or not np.all(np.isfinite(a)):
            raise ConfigError(f"vehicle.{key}: must be a square, finite n x n matrix (list of lists)")
        if not np.allclose(a, a.T, rtol=1e-10, atol=0):
            raise ConfigError(f"vehicle.{key}: must be symmetric")
        mats[key] = a
    n = mats["mass"].shape[0]
    if any(m.shape[0] != n for m in mats.values()):
        raise ConfigError("vehicle.mass, vehicle.damping, vehicle.stiffness: must all be n x n with the same n")
    if np.any(np.linalg.eigvalsh(mats["mass"]) <= 0):
        raise ConfigError("vehicle.mass: must be positive definite")
    if np.any(np.linalg.eigvalsh(mats["stiffness"]) < -1e-9 * np.abs(mats["stiffness"]).max()):
        raise ConfigError("vehicle.stiffness: must be positive semi-definite")
    contact = _get(cfg, "vehicle.contact_dofs")
    if not isinstance(contact, list) or not contact or any(
            not isinstance(i, int) or isinstance(i, bool) or not 0 <= i < n for i in contact) \
            or len(set(contact)) != len(contact):
        raise ConfigError(f"vehicle.contact_dofs = {contact!r}: must list at least one distinct DOF index "
                          f"in 0..{n - 1} (a vehicle needs a contact DOF)")
    offs = _offsets(_get(cfg, "vehicle.axle_offsets"))
    if len(offs) != len(contact):
        raise ConfigError(f"vehicle.axle_offsets = {offs}: must have one entry per contact DOF ({len(contact)})")
    body = _get(cfg, "vehicle.body_dof", 0)
    if body is not None and not (isinstance(body, int) and 0 <= body < n):
        raise ConfigError(f"vehicle.body_dof = {body!r}: must be a DOF index in 0..{n - 1} or null")
    names = _get(cfg, "vehicle.dof_names")
    if names is not None and (not isinstance(names, list) or len(names) != n):
        raise ConfigError(f"vehicle.dof_names = {names!r}: must be a list of {n} names")
    veh = vehicles.generic(mats["mass"], mats["damping"], mats["stiffness"], contact, offs,
                           _get(cfg, "vehicle.rotational_dofs", []) or [], body, names)
    up = veh.upper_dofs
    if up.size and np.linalg.matrix_rank(veh.K[np.ix_(up, up)]) < up.size:
        raise ConfigError("vehicle.stiffness: the upper (non-contact) DOFs must be restrained by springs "
                          "when the wheels are held")
    return veh


def build_profile(cfg: DictConfig):
    """Irregularity profile from ``cfg.track`` (cached per class and seed)."""
    kind = choice(cfg, "track.type", TRACK_TYPES, default="smooth")
    if kind == "smooth":
        return track_mod.smooth_profile()
    cls = _get(cfg, "track.irregularity_class")
    if cls not in track_mod.CLASSES or isinstance(cls, bool) or (isinstance(cls, float) and not cls.is_integer()):
        raise ConfigError(f"track.irregularity_class = {cls!r}: must be one of "
                          f"{', '.join(str(c) for c in track_mod.CLASSES)}")
    try:
        return track_mod.generate_profile(
            int(cls), number(cfg, "track.seed", ge=0, integer=True, default=0),
            number(cfg, "track.omega_l", gt=0, default=track_mod.OMEGA_L),
            number(cfg, "track.omega_u", gt=0, default=track_mod.OMEGA_U),
            number(cfg, "track.n_harmonics", ge=1, integer=True, default=track_mod.N_HARMONICS))
    except ValueError as exc:
        raise ConfigError(str(exc)) from None


def vehicle_max_frequency(veh: vehicles.Vehicle) -> float:
    """Highest natural frequency of the vehicle with its wheels held [Hz] (0 for moving forces)."""
    up = veh.upper_dofs
    if veh.n_dofs == 0 or up.size == 0:
        return 0.0
    w2 = sla.eigh(veh.K[np.ix_(up, up)], veh.M[np.ix_(up, up)], eigvals_only=True)
    return float(np.sqrt(max(w2.max(), 0.0)) / (2 * np.pi))


def build_system(cfg: DictConfig | dict) -> System:
    """Validate a composed configuration and build the interaction system.

    The highest frequency that matters is ``f_max = max(EN 1990 cut-off, highest vehicle
    frequency, speed * omega_u / 2 pi of the irregularity band)``; it sets the default time step
    ``1 / (40 f_max)``, the retained modes and the mesh.
    """
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)   # plain dict: fast lookups below
    speed = number(cfg, "speed_kmh", gt=0, le=1500) / 3.6
    method = choice(cfg, "solver.name", SOLVERS)
    beta = number(cfg, "solver.beta", gt=0, default=0.25)
    gamma = number(cfg, "solver.gamma", ge=0.5, default=0.5)
    if beta < 0.25 * (0.5 + gamma) ** 2 - 1e-12:
        raise ConfigError(f"solver.beta = {beta}: must be >= (gamma + 1/2)^2 / 4 = "
                          f"{0.25 * (0.5 + gamma) ** 2:.6g} for unconditional stability")
    spec = bridge_spec(cfg)
    veh = build_vehicle(cfg)
    profile = build_profile(cfg)
    if method == "embs" and veh.n_dofs and np.any(veh.wheel_mass <= 0):
        raise ConfigError("solver.name = 'embs': needs vehicle wheel masses > 0")
    coarse = _coarse_bridge(spec)
    f_max = max(coarse.f_cut_en, vehicle_max_frequency(veh))
    if getattr(profile, "track_class", None) is not None:
        f_max = max(f_max, speed * float(np.max(profile.omegas)) / (2 * np.pi))
    bridge = build_bridge(spec, round(f_max, 6))
    dt = auto_or_number(cfg, "solver.dt", gt=0)
    if dt is None:
        dt = 1.0 / (STEPS_PER_PERIOD * f_max)
    elif dt > 1.0 / (MIN_STEPS_PER_PERIOD * f_max):
        raise ConfigError(f"solver.dt = {dt}: cannot resolve the model; must be <= "
                          f"{1.0 / (MIN_STEPS_PER_PERIOD * f_max):.4g} s = 1/({MIN_STEPS_PER_PERIOD} f_max), "
                          f"f_max = {f_max:.4g} Hz (default: auto = {1.0 / (STEPS_PER_PERIOD * f_max):.4g} s)")
    return assemble_system(bridge, veh, profile, speed, dt, _free_vibration(cfg, coarse), beta, gamma)


def _coarse_bridge(spec: BridgeSpec) -> BridgeModel:
    """A coarse model of the same bridge for f1 and the EN cut-off (f1..f3 converge fast)."""
    return build_bridge(BridgeSpec(spec.spans, spec.EI, spec.m, spec.supports, 0.0, None, 3, spec.output_x), 1.0)


def _free_vibration(cfg: dict, coarse: BridgeModel) -> float:
    tail = auto_or_number(cfg, "solver.free_vibration_s", ge=0)
    return 2.0 / coarse.freqs[0] if tail is None else tail


def run_duration(cfg: DictConfig | dict) -> float:
    """Simulated time of a configuration [s] (train on and off the bridge plus the free-vibration
    tail), without building the system: studies size their common history grid with it."""
    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    spec = bridge_spec(cfg)
    speed = number(cfg, "speed_kmh", gt=0, le=1500) / 3.6
    offsets = build_vehicle(cfg).axle_offsets
    return (sum(spec.spans) + float(np.max(offsets))) / speed + _free_vibration(cfg, _coarse_bridge(spec))
