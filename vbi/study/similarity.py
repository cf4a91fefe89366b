"""Study factors given as dimensionless groups (thesis Table 3-1).

A factor ``{group: mass_ratio, key: vehicle.body_mass, range: [0.05, 0.2]}`` varies the group;
each sample's value is realised by solving for the one dimensional ``key`` that gives it, with
every other key at its value in that sample (the base run's, or another factor's).  The groups
are those a run reports (:func:`vbi.groups.groups`, the bridge resolved as the run resolves it),
so the run's stored group equals the factor's value to the solver's tolerance.  The store keeps
the mapping: the solved key values (``<factor>_key_value``) and, on the factor, its group and key.
"""
from __future__ import annotations

import math

from ..groups import groups
from ..system import resolved_bridge
from ..validate import ConfigError, get, has, put

# group -> the keys that may realise it, first existing one the default (vehicle models differ)
GROUP_KEYS = {
    "mass_ratio": ("vehicle.body_mass", "bridge.mass_per_length"),
    "stiffness_ratio": ("vehicle.primary_stiffness", "vehicle.stiffness", "bridge.E"),
    "impedance_ratio": ("vehicle.primary_damping", "vehicle.damping"),
    "frequency_ratio": ("vehicle.primary_stiffness", "vehicle.stiffness", "bridge.E"),
    "speed_parameter": ("speed_kmh",),
    "wheel_mass_ratio": ("vehicle.wheel_mass",),
}
GROUP_NAMES = {
    "mass_ratio": "mass ratio M = m_v / gm_b", "stiffness_ratio": "stiffness ratio K = k_p / (gm_b w_b^2)",
    "impedance_ratio": "impedance ratio C = c_p / (gm_b w_b)", "frequency_ratio": "frequency ratio Omega = w_p / w_b",
    "speed_parameter": "speed parameter S_v = v / (w_b L)", "wheel_mass_ratio": "wheel mass ratio M_w = m_w / gm_b",
}
RTOL = 1e-12          # the solved key gives the group to this relative tolerance
MAX_ITERATIONS = 40


def group_value(cfg: dict, group: str) -> float:
    """The Table 3-1 group of a plain run configuration, as the run would report it."""
    parts, bridge, _ = resolved_bridge(cfg)
    return groups(bridge, parts.vehicle, parts.speed)[group]


def default_key(group: str, base: dict) -> str:
    """The first key of :data:`GROUP_KEYS` that the base run has."""
    for key in GROUP_KEYS[group]:
        if has(base, key):
            return key
    raise ConfigError(f"no key of the base run realises {group} (tried {', '.join(GROUP_KEYS[group])}); "
                      "give the factor's key")


def solve_key(cfg: dict, group: str, key: str, target: float) -> float:
    """The value of ``key`` that makes ``group`` of ``cfg`` equal ``target`` (``cfg`` is changed:
    ``key`` holds the solution on return).

    The groups are power laws or affine in one key (a mass, a stiffness, the speed), so a secant
    iteration on log(group) against log(key) lands in one to three steps.
    """
    x0 = float(get(cfg, key))
    if not (target > 0 and x0 > 0 and math.isfinite(target)):
        raise ConfigError(f"{group} = {target!r} through {key} = {x0!r}: both must be finite and > 0")
    base = x0

    def g(x: float) -> float:
        put(cfg, key, x)
        try:
            return group_value(cfg, group)
        except (ConfigError, ValueError, FloatingPointError) as exc:
            raise ConfigError(f"{group} = {target:g} through {key}: the run is invalid at {key} = {x:.6g} "
                              f"({exc})") from None

    g0 = g(x0)
    x1 = x0 * 1.5
    g1 = g(x1)
    for _ in range(MAX_ITERATIONS):
        if abs(g1 - target) <= RTOL * target:
            return x1
        slope = (math.log(g1) - math.log(g0)) / (math.log(x1) - math.log(x0))
        if slope == 0 or not math.isfinite(slope):
            raise ConfigError(f"{key} does not change {group} (it stays {g1:g}); give a key that does")
        # at most a factor 10 a step, within 1e-6 .. 1e6 of the base value: a group that the key
        # cannot reach (a mass ratio below what the rest of the vehicle gives) stops here
        step = max(min((math.log(target) - math.log(g1)) / slope, math.log(10.0)), -math.log(10.0))
        x0, g0, x1 = x1, g1, x1 * math.exp(step)
        if not 1e-6 < x1 / base < 1e6:
            break
        g1 = g(x1)
    raise ConfigError(f"{group} = {target:g} cannot be reached through {key} (from {key} = {base:g}, which gives "
                      f"{group} = {group_value_at(cfg, key, base, group):g}; the last try, {key} = {x1:.4g}, gave "
                      f"{g1:.4g}): change the range or levels, or realise it through another key")


def group_value_at(cfg: dict, key: str, x: float, group: str) -> float:
    """The group of ``cfg`` with ``key`` at ``x`` (``cfg`` is changed)."""
    put(cfg, key, x)
    return group_value(cfg, group)
