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
Bridge types: ``beam`` (the 2D beam, :mod:`vbi.bridge.beam`) and ``beam3d`` (a 3D deck line with
tracks at lateral eccentricities, :mod:`vbi.bridge.beam3d`, docs/beam3d.md).

Damping (shared by every bridge type, :func:`damping_of`): ``bridge.damping_model`` is
``rayleigh`` (``C = a0 M + a1 K`` with the ratio on modes 1 and 2) or ``modal`` (the ratio on every
mode); the ratio is ``bridge.damping_ratio`` or, with ``bridge.en_damping``, the lower limit of
EN 1991-2:2003 Table 6.6 (plus Eq. 6.13 with ``bridge.en_additional_damping``).
"""
from __future__ import annotations

from ._damping import (
    DAMPING_MODELS,
    EN_DAMPING,
    damping_of,
    en_additional_damping_percent,
    en_damping_percent,
    rayleigh_coefficients,
    rayleigh_pair,
)
from ._hermite import NodeLine, hermite, hermite_into, shape_at
from ._model import BridgeModel, element_rows, en1990_cutoff
from ._registry import BRIDGES, build_bridge

__all__ = [
    "BRIDGES", "DAMPING_MODELS", "EN_DAMPING", "BridgeModel", "NodeLine", "build_bridge", "damping_of", "element_rows",
    "en1990_cutoff", "en_additional_damping_percent", "en_damping_percent", "hermite", "hermite_into",
    "rayleigh_coefficients", "rayleigh_pair", "shape_at",
]
