"""The dimensionless groups of thesis Table 3-1 of a run: mass, stiffness, impedance and frequency
ratios of the vehicle to the bridge's first mode that moves the track, and the speed parameters.
Their definitions are the long names of the outputs of the same names (:data:`vbi.results.VARIABLES`)."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .system import System


def dimensionless_groups(system: System) -> dict[str, float]:
    """Thesis Table 3-1 groups of a run (see :func:`groups`)."""
    return groups(system.bridge, system.vehicle, system.speed)


def groups(br, veh, speed: float) -> dict[str, float]:
    """Thesis Table 3-1 groups of a bridge model, a vehicle and a speed [m/s], referred to the
    bridge's first mode that moves the track (generalised mass with the mode scaled to a unit
    maximum), its circular frequency and the total bridge length; their definitions are the long
    names in :data:`VARIABLES`."""
    k, peak1 = br.first_track_mode
    gm = 1.0 / peak1 ** 2 if peak1 > 0 else np.inf     # phi is mass-normalised
    f1 = br.freqs[k]
    w1 = 2 * np.pi * f1
    m_v = veh.total_mass
    kp, cp = veh.primary_stiffness, veh.primary_damping
    wp = np.sqrt(kp / m_v) if kp > 0 else 0.0
    return {
        "mass_ratio": m_v / gm,
        "stiffness_ratio": kp / (gm * w1**2),
        "impedance_ratio": cp / (gm * w1),
        "frequency_ratio": wp / w1,
        "primary_damping_ratio": cp / (2 * m_v * wp) if wp > 0 else 0.0,
        "wheel_mass_ratio": float(np.sum(veh.wheel_mass)) / gm,
        "speed_parameter": speed / (w1 * br.length),
        "alpha": speed / (2 * f1 * br.length),
    }
