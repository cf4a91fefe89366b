"""Interaction solvers: one module per solver (``solver.name``), found by name (:data:`SOLVERS`).
A solver module meets :class:`vbi.contracts.Solver`: ``solve(system) -> Histories``, the contact
laws it declares (any other is refused before any time step), and optionally ``KEYS`` (extra
``solver.*`` keys) and ``check(parts)`` (raise :class:`vbi.ConfigError` for a model it cannot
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

from ._contact_checks import check_contact_law, check_converged, contact_tolerance
from ._histories import Histories
from ._matrix_pattern import is_diagonal, nonzero_pattern
from ._registry import SOLVERS, solve

__all__ = ["SOLVERS", "Histories", "check_contact_law", "check_converged", "contact_tolerance", "is_diagonal",
           "nonzero_pattern", "solve"]
