"""The contact checks the solvers share: the tolerance of the contact-force iterations, their
convergence, and the refusal of a contact law a solver cannot model."""
from __future__ import annotations

import numpy as np


def contact_tolerance(system) -> float:
    """Tolerance [N] of the contact-force iterations: 1e-9 of the largest static wheel load."""
    return 1e-9 * float(np.max(np.abs(system.static_loads)))


def check_converged(system, fail: int) -> None:
    """Raise if a time loop reports a step whose contact forces did not converge."""
    if fail >= 0:
        raise FloatingPointError(f"the contact forces did not converge at t = {system.t[fail]:.6g} s; lower "
                                 "solver.dt or add contact damping (vehicle.contact_damping)")


def rigid_only(parts, name: str) -> None:
    """Refuse a contact law other than rigid for a solver that assumes the wheels follow the deck."""
    law = parts.vehicle.contact.law
    if law != "rigid":
        from ..validate import ConfigError

        raise ConfigError(f"solver.name = {name!r} supports only vehicle.contact = rigid (got {law!r}): its wheels "
                          "follow the deck by construction; use solver=coupled or solver=lagrange for a wheel that "
                          "can leave the rail")
