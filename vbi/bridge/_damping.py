"""Bridge damping, shared by every bridge type (:func:`damping_of`): Rayleigh coefficients, and the
ratios of EN 1991-2:2003 (Table 6.6 and Eq. 6.13).

``bridge.damping_model`` is ``rayleigh`` (``C = a0 M + a1 K`` with the ratio on modes 1 and 2)
or ``modal`` (the ratio on every mode); the ratio is ``bridge.damping_ratio`` or, with
``bridge.en_damping``, the lower limit of Table 6.6 (plus Eq. 6.13 with
``bridge.en_additional_damping``).
"""
from __future__ import annotations

import numpy as np

from ..validate import ConfigError, Node

DAMPING_MODELS = ("rayleigh", "modal")
# EN 1991-2:2003 Table 6.6, lower limits of the damping ratio for dynamic analysis [%]:
# base + slope (20 - L) for spans L < 20 m, base from 20 m on
EN_DAMPING = {
    "steel_composite": (0.5, 0.125),       # steel and composite
    "prestressed_concrete": (1.0, 0.07),
    "reinforced_concrete": (1.5, 0.07),    # filler beam and reinforced concrete
}


def rayleigh_coefficients(zeta_i: float, zeta_j: float, omega_i: float, omega_j: float) -> tuple[float, float]:
    """Rayleigh coefficients ``(a0, a1)`` of ``C = a0 M + a1 K`` (thesis Eq. 2.8).

    The modal damping ratio is ``zeta(omega) = a0 / (2 omega) + a1 omega / 2``.
    """
    A = 0.5 * np.array([[1.0 / omega_i, omega_i], [1.0 / omega_j, omega_j]])
    a0, a1 = np.linalg.solve(A, [zeta_i, zeta_j])
    return float(a0), float(a1)


def rayleigh_pair(damping_ratio: float, freqs: np.ndarray) -> tuple[float, float]:
    """Rayleigh coefficients (a0, a1) giving ``damping_ratio`` on the first two modes."""
    if damping_ratio > 0 and freqs.size >= 2:
        return rayleigh_coefficients(damping_ratio, damping_ratio, 2 * np.pi * freqs[0], 2 * np.pi * freqs[1])
    return 0.0, 0.0


def en_damping_percent(bridge_type: str, span: float) -> float:
    """Lower limit of the damping ratio [%] for dynamic analysis, EN 1991-2:2003 Table 6.6.

    ``bridge_type`` is a key of :data:`EN_DAMPING`; ``span`` L [m].
    """
    base, slope = EN_DAMPING[bridge_type]
    return base + slope * max(20.0 - span, 0.0)


def en_additional_damping_percent(span: float) -> float:
    """Additional damping [%] for vehicle-bridge mass interaction on spans under 30 m,
    EN 1991-2:2003 Eq. 6.13 (Figure 6.15):
    ``(0.0187 L - 0.00064 L^2) / (1 - 0.0441 L - 0.0044 L^2 + 0.000255 L^3)``.

    The fraction's numerator changes sign at L = 0.0187 / 0.00064 = 29.2 m; the value is held at 0
    from there on (Figure 6.15 ends at 0, and added damping is never negative).
    """
    if span >= 30.0:
        return 0.0
    L = span
    return max((0.0187 * L - 0.00064 * L**2) / (1 - 0.0441 * L - 0.0044 * L**2 + 0.000255 * L**3), 0.0)


def damping_of(node: Node, span: float) -> tuple[float, str]:
    """The damping ratio and model of a bridge group (keys ``damping_model``, ``damping_ratio``,
    ``en_damping``, ``en_additional_damping``), with ``span`` the L [m] of EN 1991-2.

    With ``en_damping`` set, the ratio is the Table 6.6 value (plus Eq. 6.13 if
    ``en_additional_damping``); ``damping_ratio`` must then stay at its default 0, so that a value
    the user gave is never replaced silently.
    """
    model = node.choice("damping_model", DAMPING_MODELS, default="rayleigh")
    ratio = node.number("damping_ratio", ge=0, lt=1, default=0.0)
    kind = node.choice("en_damping", ("none", *EN_DAMPING), default="none")
    extra = node.get("en_additional_damping", False)
    if not isinstance(extra, bool):
        raise ConfigError(f"{node.key('en_additional_damping')} = {extra!r}: must be true or false")
    if kind == "none":
        if extra:
            raise ConfigError(f"{node.key('en_additional_damping')} = true adds EN 1991-2 Eq. 6.13 to the Table 6.6 "
                              f"value, but {node.key('en_damping')} = none; set {node.key('en_damping')} to the "
                              f"bridge type ({', '.join(EN_DAMPING)}) or {node.key('en_additional_damping')} = false")
        return ratio, model
    if ratio != 0:
        raise ConfigError(f"{node.key('damping_ratio')} = {ratio:g} and {node.key('en_damping')} = {kind}: give one "
                          f"of them ({node.key('damping_ratio')} = 0 to use the EN 1991-2 value, or "
                          f"{node.key('en_damping')} = none to use {node.key('damping_ratio')})")
    percent = en_damping_percent(kind, span) + (en_additional_damping_percent(span) if extra else 0.0)
    return percent / 100, model
