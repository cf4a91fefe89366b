"""The contact checks the solvers share: the tolerance of the contact-force iterations, their
convergence, and the refusal of a contact law a solver does not declare."""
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


def check_contact_law(solver, name: str, law: str) -> None:
    """Refuse a contact law the solver does not declare in its ``CONTACT_LAWS``
    (:class:`vbi.contracts.Solver`), naming the solvers that do."""
    from ..contracts import contact_laws
    from ..validate import ConfigError
    from ._registry import SOLVERS

    laws = contact_laws(solver)
    if law in laws:
        return
    others = [n for n in SOLVERS.names() if law in contact_laws(SOLVERS.get(n))]
    why = ": its wheels follow the deck by construction" if laws == ("rigid",) else ""
    raise ConfigError(f"solver.name = {name!r} supports only vehicle.contact = {' or '.join(laws)} (got {law!r})"
                      f"{why}; use {' or '.join(f'solver={n}' for n in others)} for a wheel that can leave the rail")
