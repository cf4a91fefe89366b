"""Bridge models: one module per bridge type (``bridge.type``), found by name (:data:`BRIDGES`).

A bridge type's module defines ``KEYS`` (its configuration keys) and
``build(node, f_max) -> BridgeModel``: the model whose retained modes and mesh resolve the
frequencies up to ``f_max`` [Hz], or with ``f_max=None`` a coarse model for the first
frequencies (the bridge's f1 and the EN 1990 cut-off, which set ``f_max``).

The solvers never see nodal DOFs directly: they work in *generalised coordinates* ``q`` (either
the free nodal DOFs, or a truncated set of mass-normalised modes) through :class:`BridgeModel`,
which also tabulates, per element of the deck line, the map from ``q`` to the element's four
Hermite DOFs so that ``W^b(x)`` and its x-derivatives can be formed in the time loop with a few
flops.  Vertical displacements are positive *downward*; rotations are the slope ``dw/dx``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..registry import Registry
from ..validate import Node

BRIDGES = Registry("bridge type", "bridge", __name__, ("build",), default="beam")


def rayleigh_coefficients(zeta_i: float, zeta_j: float, omega_i: float, omega_j: float) -> tuple[float, float]:
    """Rayleigh coefficients ``(a0, a1)`` of ``C = a0 M + a1 K`` (thesis Eq. 2.8).

    The modal damping ratio is ``zeta(omega) = a0 / (2 omega) + a1 omega / 2``.
    """
    A = 0.5 * np.array([[1.0 / omega_i, omega_i], [1.0 / omega_j, omega_j]])
    a0, a1 = np.linalg.solve(A, [zeta_i, zeta_j])
    return float(a0), float(a1)


@dataclass
class BridgeModel:
    """The bridge in generalised coordinates ``q``, as the solvers consume it.

    ``u_nodal = T @ q``.  ``B[e]`` (4, n_q) maps q to the Hermite DOFs of element e, so that
    ``W^b(x) = N(x) @ B[e]`` (and likewise for the x-derivatives).
    """

    beam: Any                  # the deck line: node_x, element_dofs, shape_at (see beam.Beam)
    T: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    freqs: np.ndarray          # all computed FE frequencies [Hz] (for defaults and reporting)
    phi: np.ndarray            # corresponding mass-normalised nodal modes
    rayleigh: tuple[float, float]
    damping_ratio: float
    modal: bool
    x_out: float               # output (midspan) position [m]
    w_out: np.ndarray          # (n_q,) displacement at x_out = w_out . q
    w_out_en: np.ndarray       # (n_q,) acceleration at x_out restricted to modes <= f_cut_en
    f_cut_en: float            # EN 1990 A2 cut-off max(30 Hz, 1.5 f1, f3)
    influence: np.ndarray      # nodal field of the static influence line of x_out

    @property
    def n_q(self) -> int:
        return self.M.shape[0]

    @property
    def length(self) -> float:
        return self.beam.length

    def with_damping(self, damping_ratio: float) -> "BridgeModel":
        """The same model with Rayleigh damping ``damping_ratio`` on modes 1 and 2 (cheap: the
        modes and matrices are shared, only ``C`` is new)."""
        a0, a1 = rayleigh_pair(damping_ratio, self.freqs)
        return replace(self, C=a0 * self.M + a1 * self.K, rayleigh=(a0, a1), damping_ratio=damping_ratio)

    def contact_tables(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index (-1 off the bridge) and Hermite values for wheel positions ``x``.

        A wheel acts on the bridge only for ``0 <= x <= L`` (thesis Eq. 2.4); elsewhere it runs on
        rigid ground and its shape values are zero.
        """
        x = np.asarray(x, dtype=float)
        on = (x >= self.beam.node_x[0]) & (x <= self.beam.node_x[-1])
        e, N = self.beam.shape_at(x)
        N[~on] = 0.0
        return np.where(on, e, -1).astype(np.int64), N

    def static_deflection(self, elem: np.ndarray, N: np.ndarray, loads: np.ndarray) -> np.ndarray:
        """Static deflection at ``x_out`` (full FE) for loads on elements ``elem`` with Hermite
        values ``N`` (as from :meth:`contact_tables`), shape (..., n_w)."""
        il = self.influence[self.beam.element_dofs[np.maximum(elem, 0)]]  # (..., n_w, 4)
        vals = np.einsum("...j,...j->...", N[..., 0, :], il)
        return np.sum(np.where(elem >= 0, vals, 0.0) * loads, axis=-1)


def en1990_cutoff(freqs: np.ndarray) -> float:
    """EN 1990 A2.4.4.2.1 frequency limit for deck accelerations: max(30 Hz, 1.5 f1, f3)."""
    f3 = freqs[2] if freqs.size >= 3 else freqs[-1]
    return float(max(30.0, 1.5 * freqs[0], f3))


def rayleigh_pair(damping_ratio: float, freqs: np.ndarray) -> tuple[float, float]:
    """Rayleigh coefficients (a0, a1) giving ``damping_ratio`` on the first two modes."""
    if damping_ratio > 0 and freqs.size >= 2:
        return rayleigh_coefficients(damping_ratio, damping_ratio, 2 * np.pi * freqs[0], 2 * np.pi * freqs[1])
    return 0.0, 0.0




def build_bridge(cfg: dict, f_max: float | None = None) -> BridgeModel:
    """The validated bridge of a plain run configuration (``cfg["bridge"]``), resolved up to
    ``f_max`` [Hz] (``None``: a coarse model for the first frequencies)."""
    node = Node(cfg.get("bridge"), "bridge")
    return BRIDGES.select(node).build(node, f_max)
