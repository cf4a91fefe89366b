"""The interaction system: everything a solver needs, built once per configuration.

Bridge (generalised coordinates), vehicle matrices, the time grid, the contact geometry of every
wheel at every step, the irregularity under every wheel and the vehicle's initial static state.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bridge import BridgeModel
from .contact import ContactGeometry, geometry
from .newmark import coefficients
from .vehicles import Vehicle


@dataclass
class System:
    """A vehicle on a bridge at constant speed, on a uniform time grid ``t_k = k dt``."""

    bridge: BridgeModel
    vehicle: Vehicle
    profile: object
    speed: float
    t: np.ndarray
    dt: float
    beta: float
    gamma: float
    geo: ContactGeometry
    static_loads: np.ndarray   # (n_w,) static wheel loads on smooth rigid ground [N]
    u_ref: np.ndarray          # (n_v,) static equilibrium on smooth rigid ground
    load: np.ndarray           # (n_v,) gravity - K u_ref: the load of the equations about u_ref
    u0: np.ndarray             # (n_v,) initial displacement, measured from u_ref
    v0: np.ndarray
    a0: np.ndarray
    t_exit: float              # time at which the last wheel leaves the bridge [s]

    @property
    def newmark(self) -> np.ndarray:
        return coefficients(self.dt, self.beta, self.gamma)

    @property
    def n_up(self) -> int:
        return self.vehicle.n_dofs - self.vehicle.n_wheels


def assemble_system(bridge: BridgeModel, vehicle: Vehicle, profile, speed: float, dt: float,
                    free_vibration: float, beta: float = 0.25, gamma: float = 0.5) -> System:
    """Build the time grid and contact tables and put the vehicle in static equilibrium with its
    first wheel at the bridge entrance.

    Parameters
    ----------
    speed : [m/s]; dt : time step [s]; free_vibration : time simulated after the last wheel
        leaves the bridge [s].
    """
    t_exit = (bridge.length + float(np.max(vehicle.axle_offsets))) / speed
    n_steps = int(np.ceil((t_exit + free_vibration) / dt - 1e-9))
    t = dt * np.arange(n_steps + 1)
    geo = geometry(bridge, profile, t, speed, vehicle.axle_offsets)
    u_ref, static_loads = vehicle.static_state(np.zeros(vehicle.n_wheels))
    u0, _ = vehicle.static_state(geo.r[0, :, 0])
    v0 = np.zeros_like(u0)
    a0 = np.zeros_like(u0)
    if vehicle.n_dofs:
        # wheels follow the profile from the start (zero gap); the upper part starts at rest
        up, w = vehicle.upper_dofs, vehicle.contact_dofs
        v0[w] = speed * geo.r[0, :, 1]
        a0[w] = speed**2 * geo.r[0, :, 2]
        if up.size:
            rhs = vehicle.gravity[up] - vehicle.C[up] @ v0 - vehicle.K[up] @ u0 - vehicle.M[np.ix_(up, w)] @ a0[w]
            a0[up] = np.linalg.solve(vehicle.M[np.ix_(up, up)], rhs)
    # Solvers integrate the motion about the static state u_ref (the wheels of u_ref sit at 0, so
    # the contact constraint is unchanged): the soft suspension's ~1 m static sag would otherwise
    # cost digits in the Newmark history terms a0 M u at small time steps.
    load = vehicle.gravity - vehicle.K @ u_ref if vehicle.n_dofs else np.zeros(0)
    return System(bridge, vehicle, profile, speed, t, dt, beta, gamma, geo, static_loads, u_ref, load,
                  u0 - u_ref, v0, a0, t_exit)
