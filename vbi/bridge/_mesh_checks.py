"""The size of a beam bridge's mesh, and whether its supports hold it, checked before it is built.

A beam (:mod:`vbi.bridge.beam`, :mod:`vbi.bridge.beam3d`) is assembled from dense matrices and
its modes are solved densely: the memory grows as the square of its DOFs and the time as their
cube, so the mesh (given, ``bridge.n_elements``, or automatic) is bounded in all, not only per
span, and its dense matrices are estimated against the run's memory budget before any is
formed.  With ``bridge.modes = full`` every free nodal DOF is a coordinate of the run.
"""
from __future__ import annotations

from collections.abc import Callable

from .. import discretisation
from ..bounds import MAX_BRIDGE_LENGTH, check_memory
from ..validate import ConfigError, Node

# bridge.n_elements per span, and the elements in all: the beam is assembled and its modes are
# solved densely, in a time that grows as the cube of its DOFs (measured on 2 busy cores: 2000
# elements, 4002 DOFs, 2 min; 1500 elements 54 s; 1000 elements 20 s)
MAX_ELEMENTS = 2000
# bridge.modes = full: every free nodal DOF is a coordinate of the run, whose steps cost the square
# of their number (1000: about a minute a run on 2 cores)
MAX_FULL_DOFS = 1000
DENSE_MATRICES = 8          # n_dof^2 arrays at once: K, M, their free blocks, eigh's copies and work, the modes
DENSE_FULL_MATRICES = 18    # with modes = full also T, M, C, K in q, the element rows B, the EN filter's products


def is_mechanism(supports: tuple[str, ...]) -> bool:
    """Whether a continuous beam on ``supports`` (one type per support) can move as a rigid body.

    The beam has no hinges, so its only zero-energy motions are the rigid ones ``w = a + b x``;
    a pinned support (rigid or elastic) holds ``w``, a fixed one ``w`` and ``theta = b``.  They
    are held by two supports that hold ``w``, or by one fixed support.  Decided from the supports
    alone: a numerical rank of ``K`` takes a fine mesh for a mechanism, since its condition
    number grows as the fourth power of the elements per span (1e12 at 1500 elements).
    """
    vertical = sum(kind in ("pinned", "fixed") for kind in supports)
    return not (vertical >= 2 or "fixed" in supports)


def check_mesh(n_el: tuple[int, ...], modes: int | str, what: str | Callable[[], str], change: str,
               dofs_per_node: int = 2, max_elements: int = MAX_ELEMENTS, dense: int = DENSE_MATRICES,
               q_per_node: int = 2) -> None:
    """Refuse a mesh of ``n_el`` elements per span before it is assembled: more than
    ``max_elements`` in all, more than :data:`MAX_FULL_DOFS` coordinates with ``modes = full``,
    or dense matrices beyond the memory budget (``dense`` n_dof^2 arrays at once, more with
    ``modes = full``, whose coordinates are ``q_per_node`` a node).  ``what`` says where the mesh
    comes from (the keys; or a function that says it, called for a message only), ``change``
    what to change."""
    total = sum(n_el)
    n_dof = dofs_per_node * (total + 1)
    full = modes == "full" and q_per_node * (total + 1) > MAX_FULL_DOFS
    if total <= max_elements and not full:
        k = dense + DENSE_FULL_MATRICES - DENSE_MATRICES if modes == "full" else dense
        check_memory(8.0 * k * n_dof**2, lambda: f"{_text(what)}: the beam's {n_dof} x {n_dof} dense matrices", change)
        return
    what = _text(what)
    if total > max_elements:
        raise ConfigError(f"{what}: {total} elements in all ({n_dof} DOFs), more than {max_elements}: the beam is "
                          "assembled and its modes are solved densely, in a time that grows as the cube of its DOFs "
                          f"({max_elements} elements take 1-2 minutes); {change}")
    raise ConfigError(f"bridge.modes = full with {what}: {q_per_node * (total + 1)} nodal DOFs, more than "
                      f"{MAX_FULL_DOFS}: every one is a coordinate of the run, whose time steps cost the square of "
                      "their number (1000 take about a minute a run); use bridge.modes = auto or an integer, or fewer "
                      "bridge.n_elements")


def _text(what: str | Callable[[], str]) -> str:
    return what() if callable(what) else what


def check_spans(node: Node, spans: list[float], n_el: int | None, modes: int | str, dofs_per_node: int = 2,
                max_elements: int = MAX_ELEMENTS, dense: int = DENSE_MATRICES, q_per_node: int = 2) -> None:
    """Refuse a bridge longer than :data:`~vbi.bounds.MAX_BRIDGE_LENGTH`, or whose mesh (``n_el``
    elements per span given, or the least an automatic mesh has) :func:`check_mesh` refuses."""
    if not sum(spans) <= MAX_BRIDGE_LENGTH:
        raise ConfigError(f"{node.key('spans')}: {len(spans)} spans, {sum(spans):.6g} m in all, more than "
                          f"{MAX_BRIDGE_LENGTH:g} m (a bridge of this model is one continuous beam)")
    n = len(spans)
    if n_el is not None:
        check_mesh((n_el,) * n, modes, lambda: f"{node.key('n_elements')} = {n_el} on {n} span{'s' if n > 1 else ''}",
                   f"lower {node.key('n_elements')} (auto resolves the modes that matter) or model fewer spans",
                   dofs_per_node, max_elements, dense, q_per_node)
    else:
        least = discretisation.MIN_ELEMENTS_PER_SPAN
        check_mesh((least,) * n, "auto", lambda: f"{node.key('spans')}: {n} spans of at least {least} elements",
                   "model fewer spans", dofs_per_node, max_elements, dense, q_per_node)
