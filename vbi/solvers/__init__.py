"""Interaction solvers. Each takes a :class:`vbi.system.System` and returns :class:`Histories`.

- ``coupled``: wheels eliminated through the rigid-contact constraint; the time-varying coupled
  system of upper-vehicle and bridge DOFs is solved monolithically at every step (the reference).
- ``lagrange``: localized Lagrange multipliers; constant vehicle and bridge effective matrices,
  factorised once, and a small interface system for the contact forces per step.
- ``embs``: Extended Modified Bridge System; the bridge alone with added damping, stiffness and
  load terms, then the vehicle driven by the bridge motion under its wheels.
- ``moving_load``: the static wheel loads move over the bridge, no interaction.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Histories:
    """Raw solver output on the time grid (all SI, positive downward)."""

    q: np.ndarray      # (n_t, n_q) bridge generalised displacements
    qdd: np.ndarray    # (n_t, n_q) bridge generalised accelerations
    u: np.ndarray      # (n_t, n_v) vehicle DOFs
    udd: np.ndarray    # (n_t, n_v) vehicle accelerations
    lam: np.ndarray    # (n_t, n_w) contact forces, positive in compression [N]
    gap: np.ndarray    # (n_t, n_w) wheel - (bridge + profile) displacement [m]


SOLVERS = ("coupled", "lagrange", "embs", "moving_load")


def solve(system, method: str) -> Histories:
    """Run the named solver on ``system``."""
    from . import coupled, embs, lagrange, moving_load

    if system.vehicle.n_dofs == 0:
        # a moving force has no vehicle DOFs: every method reduces to the moving-load problem
        return moving_load.solve(system)
    table = {"coupled": coupled.solve, "lagrange": lagrange.solve, "embs": embs.solve,
             "moving_load": moving_load.solve}
    if method not in table:
        raise ValueError(f"solver.name = {method!r}: must be one of {', '.join(SOLVERS)}")
    hint = "check the time step solver.dt and the model parameters"
    try:
        out = table[method](system)
    except np.linalg.LinAlgError as exc:   # the compiled loops' solves refuse inf/nan
        raise FloatingPointError(f"solver {method!r}: the state became non-finite during the run "
                                 f"(a linear solve met inf/nan: {exc}); {hint}") from None
    out.u += system.u_ref        # solvers work about the static state
    if not (np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.u))):
        k = int(np.argmax(~np.all(np.isfinite(np.hstack([out.q, out.u])), axis=1)))
        raise FloatingPointError(
            f"solver {method!r}: the state became non-finite at t = {system.t[k]:.6g} s "
            f"({hint})"
        )
    return out
