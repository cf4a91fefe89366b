"""Interaction solvers: one module per solver (``solver.name``), found by name (:data:`SOLVERS`).
A solver module defines ``solve(system) -> Histories`` and may define ``KEYS`` (extra
``solver.*`` keys) and ``check(system)`` (raise :class:`vbi.ConfigError` for a model it cannot
solve, before any time step).

- ``coupled``: wheels eliminated through the rigid-contact constraint; the time-varying coupled
  system of upper-vehicle and bridge DOFs is solved monolithically at every step (the reference).
- ``lagrange``: localized Lagrange multipliers; constant vehicle and bridge effective matrices,
  factorised once, and a small interface system for the contact forces per step.
- ``embs``: Extended Modified Bridge System; the bridge alone with added damping, stiffness and
  load terms, then the vehicle driven by the bridge motion under its wheels.
- ``moving_load``: the static wheel loads move over the bridge, no interaction.
- ``asymptotic``: the bridge response as its expansion in the frequency ratio, truncated at
  ``solver.order``; the vehicle driven by it.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..bounds import MEMORY_BUDGET_GB, memory_budget, out_of_memory
from ..registry import Registry

log = logging.getLogger("vbi")
_COMPILED: set[str] = set()   # solvers that ran in this process: their kernels are compiled

# every solver integrates with Newmark-beta: these keys are the base preset conf/solver/newmark
SOLVERS = Registry("solver", "solver", __name__, ("solve",), type_key="name",
                   common=("name", "beta", "gamma", "dt", "free_vibration_s", "memory_budget_gb"))


@dataclass
class Histories:
    """Raw solver output on the time grid (all SI, positive downward)."""

    q: np.ndarray      # (n_t, n_q) bridge generalised displacements
    qdd: np.ndarray    # (n_t, n_q) bridge generalised accelerations
    u: np.ndarray      # (n_t, n_v) vehicle DOFs
    udd: np.ndarray    # (n_t, n_v) vehicle accelerations
    lam: np.ndarray    # (n_t, n_w) contact forces, positive in compression [N]
    gap: np.ndarray    # (n_t, n_w) wheel - (bridge + profile) displacement [m]
    q_orders: np.ndarray | None = None     # (n_orders, n_t, n_q) asymptotic terms z_k (solver asymptotic)
    qdd_orders: np.ndarray | None = None   # (n_orders, n_t, n_q) their accelerations


def solve(system, method: str) -> Histories:
    """Run the named solver on ``system``."""
    # a moving force has no vehicle DOFs: every method reduces to the moving-load problem
    name = "moving_load" if system.vehicle.n_dofs == 0 else method
    solver = SOLVERS.get(name)
    if name not in _COMPILED:
        _first_run_notice(name, getattr(solver, "KERNELS", ()))
    hint = "check the time step solver.dt and the model parameters"
    try:
        with memory_budget(getattr(system, "memory_budget", MEMORY_BUDGET_GB)):
            try:
                out = solver.solve(system)
            except MemoryError:
                # the run's estimate fit the budget, but the machine could not give it at this moment
                raise out_of_memory(f"running the {name} solver") from None
    except np.linalg.LinAlgError as exc:   # the compiled loops' solves refuse inf/nan
        raise FloatingPointError(f"solver {method!r}: the state became non-finite during the run "
                                 f"(a linear solve met inf/nan: {exc}); {hint}") from None
    _COMPILED.add(name)
    out.u += system.u_ref        # solvers work about the static state
    if not (np.all(np.isfinite(out.q)) and np.all(np.isfinite(out.u))):
        k = int(np.argmax(~np.all(np.isfinite(np.hstack([out.q, out.u])), axis=1)))
        raise FloatingPointError(
            f"solver {method!r}: the state became non-finite at t = {system.t[k]:.6g} s "
            f"({hint})"
        )
    return out


def _first_run_notice(name: str, kernels) -> None:
    from ..warmup import is_cached

    if not all(map(is_cached, kernels)):
        log.warning("compiling the %s solver's kernels for this machine (first run only, 5-20 s; "
                    "`python -m vbi.warmup` compiles every solver at once)", name)


def contact_tolerance(system) -> float:
    """Tolerance [N] of the contact-force iterations: 1e-9 of the largest static wheel load."""
    return 1e-9 * float(np.max(np.abs(system.static_loads)))


def is_diagonal(A: np.ndarray) -> bool:
    """Whether a square matrix has no off-diagonal entries."""
    return not np.any(A - np.diag(np.diag(A)))


def nonzero_pattern(*A: np.ndarray) -> np.ndarray:
    """Where any of the matrices ``A`` (of one shape) has a non-zero entry (boolean)."""
    return np.any([a != 0 for a in A], axis=0)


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
