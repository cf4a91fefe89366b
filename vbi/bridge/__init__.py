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

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numba import njit

from ..bounds import budget_of, memory_budget, out_of_memory
from ..registry import Registry
from ..validate import ConfigError, Node

BRIDGES = Registry("bridge type", "bridge", __name__, ("build",), default="beam")

DAMPING_MODELS = ("rayleigh", "modal")
# EN 1991-2:2003 Table 6.6, lower limits of the damping ratio for dynamic analysis [%]:
# base + slope (20 - L) for spans L < 20 m, base from 20 m on
EN_DAMPING = {
    "steel_composite": (0.5, 0.125),       # steel and composite
    "prestressed_concrete": (1.0, 0.07),
    "reinforced_concrete": (1.5, 0.07),    # filler beam and reinforced concrete
}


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

    beam: Any                  # the deck line the wheels run on (see :func:`element_rows`, beam.Beam)
    T: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    freqs: np.ndarray          # all computed FE frequencies [Hz] (for defaults and reporting)
    phi: np.ndarray            # corresponding mass-normalised nodal modes
    rayleigh: tuple[float, float]  # (a0, a1) of C = a0 M + a1 K; (0, 0) unless damping_model is rayleigh
    damping_ratio: float           # the resolved ratio (from bridge.damping_ratio or EN 1991-2)
    modal: bool
    x_out: float               # output (midspan) position [m]
    w_out: np.ndarray          # (n_q,) displacement at x_out = w_out . q
    w_out_en: np.ndarray       # (n_q,) acceleration at x_out restricted to modes <= f_cut_en
    f_cut_en: float            # EN 1990 A2 cut-off max(30 Hz, 1.5 f1, f3)
    influence: np.ndarray      # nodal field of the static influence line of x_out
    damping_model: str = "rayleigh"   # rayleigh (modes 1 and 2) or modal (every mode), see with_damping
    # lateral outputs at x_out (a 3D deck, vbi.bridge.beam3d); the defaults are a 2D beam's: one
    # track on its deck line (the rows w_out, w_out_en), no deck edges and no torsion (NaN)
    track_y: np.ndarray = field(default_factory=lambda: np.zeros(1))   # lateral position of each track [m]
    edge_y: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))  # lateral position of the deck edges [m]
    w_track: np.ndarray | None = None      # (n_track, n_q) displacement under each track at x_out
    w_track_en: np.ndarray | None = None   # (n_track, n_q) its acceleration, modes <= f_cut_en
    w_edge: np.ndarray | None = None       # (2, n_q) displacement of the deck edges at x_out
    w_edge_en: np.ndarray | None = None    # (2, n_q) their acceleration, modes <= f_cut_en
    twist_out: np.ndarray | None = None    # (n_q,) torsion rotation theta_x at x_out [rad]
    info: dict = field(default_factory=dict)   # extra run attributes of the bridge type (numbers, strings)

    @property
    def n_q(self) -> int:
        return self.M.shape[0]

    @property
    def length(self) -> float:
        return self.beam.length

    @property
    def first_track_mode(self) -> tuple[int, float]:
        """The first mode that moves the deck line (its index and largest displacement): the
        first mode itself, except on a 3D deck whose first mode is a torsion that a centred
        track does not see (the thesis's groups refer to a mode the vehicle excites)."""
        peak0 = float(np.max(np.abs(element_rows(self.beam, self.phi[:, :1])[:, [0, 2], 0])))
        if peak0 > 0:
            return 0, peak0
        peaks = np.max(np.abs(element_rows(self.beam, self.phi)[:, [0, 2], :]), axis=(0, 1))
        moving = np.flatnonzero(peaks > 1e-9 * np.max(peaks))
        return (int(moving[0]), float(peaks[moving[0]])) if moving.size else (0, 0.0)

    def lateral_rows(self) -> dict[str, np.ndarray]:
        """The rows (…, n_q) of the outputs across the deck: ``track``, ``track_en``, ``edge``,
        ``edge_en`` and ``twist``; a 2D beam's track is its deck line, its edges and twist NaN."""
        nan = lambda k: np.full((k, self.n_q), np.nan)  # noqa: E731
        return {
            "track": self.w_out[None] if self.w_track is None else self.w_track,
            "track_en": self.w_out_en[None] if self.w_track_en is None else self.w_track_en,
            "edge": nan(2) if self.w_edge is None else self.w_edge,
            "edge_en": nan(2) if self.w_edge_en is None else self.w_edge_en,
            "twist": nan(1)[0] if self.twist_out is None else self.twist_out,
        }

    def with_damping(self, damping_ratio: float, damping_model: str | None = None) -> "BridgeModel":
        """The same model with damping ratio ``damping_ratio`` (the modes and the other matrices
        are shared, only ``C`` is new).

        ``damping_model`` (default: the model's own) is ``rayleigh``, the ratio on modes 1 and 2
        (higher modes more), or ``modal``, the ratio on every mode: ``C = diag(2 zeta w_n)`` in
        modal coordinates, and on the full FE model ``C = M Phi diag(2 zeta w_n) Phi^T M`` over
        all its modes, so that ``Phi^T C Phi = diag(2 zeta w_n)`` exactly.
        """
        damping_model = damping_model or self.damping_model
        if damping_model == "rayleigh":
            a0, a1 = rayleigh_pair(damping_ratio, self.freqs)
            C = a0 * self.M + a1 * self.K
        elif damping_model == "modal":
            a0, a1 = 0.0, 0.0
            if self.modal:
                C = np.diag(2 * damping_ratio * np.sqrt(np.diag(self.K)))   # M = I, K = diag(w^2)
            else:
                phi = self.T.T @ self.phi                  # the modes on the free DOFs, q = free DOFs
                assert phi.shape[1] == self.n_q, "the full model needs all its modes for modal damping"
                MP = self.M @ phi                          # Phi^T M Phi = I, so Phi^-1 = (M Phi)^T
                C = (MP * (2 * damping_ratio * 2 * np.pi * self.freqs)) @ MP.T
        else:
            raise ValueError(f"damping model {damping_model!r}: must be one of {', '.join(DAMPING_MODELS)}")
        return replace(self, C=C, rayleigh=(a0, a1), damping_ratio=damping_ratio, damping_model=damping_model)

    def contact_tables(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index (-1 off the bridge) and Hermite values for wheel positions ``x``.

        A wheel acts on the bridge only for ``0 <= x <= L`` (thesis Eq. 2.4); elsewhere it runs on
        rigid ground and its shape values are zero.
        """
        x = np.asarray(x, dtype=float)
        elem, _, on_deck = self.deck_table(x.reshape(-1, 1))     # each position a "step" of one wheel
        N = np.zeros((elem.shape[0], 3, 4))
        N[elem[:, 0] >= 0] = on_deck
        return elem.reshape(x.shape), N.reshape(x.shape + (3, 4))

    def deck_table(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`contact_tables` for the wheel positions ``x`` (n_t, n_w) of a run, with the
        Hermite values of the positions on the bridge only: ``elem`` (n_t, n_w), and the values
        of step ``k``'s wheels on the bridge, in wheel order, are ``N[start[k]:start[k + 1]]``
        (n_on, 3, 4).  A run's wheels are off the bridge for most of its steps (a long train's
        most of its wheels), and the dense table (96 bytes per wheel and step) was its largest
        array."""
        return _deck_slots(np.ascontiguousarray(x, dtype=float), np.asarray(self.beam.node_x, dtype=float))

    def static_deflection(self, elem: np.ndarray, N: np.ndarray, loads: np.ndarray,
                          start: np.ndarray | None = None) -> np.ndarray:
        """Static deflection at ``x_out`` (full FE) for loads on elements ``elem`` (..., n_w) with
        Hermite values ``N``: as from :meth:`contact_tables` (``start`` None), or from
        :meth:`deck_table` for a run's (n_t, n_w) positions."""
        il = np.ascontiguousarray(element_rows(self.beam, self.influence))       # (n_el, 4)
        n_w = elem.shape[-1]
        elem2 = np.ascontiguousarray(elem).reshape(-1, n_w)
        if start is None:             # the dense values: keep those on the bridge
            on = elem2 >= 0
            start = np.r_[0, np.cumsum(np.count_nonzero(on, axis=1))].astype(np.int64)
            N = np.asarray(N).reshape(-1, n_w, 3, 4)[on]
        loads = np.asarray(loads, dtype=float)
        # constant loads (n_w,) stay one row: the kernel reads row 0 for every step
        loads = loads.reshape(1, n_w) if loads.shape == (n_w,) else np.broadcast_to(loads, elem.shape).reshape(-1, n_w)
        out = _static_deflection(elem2, start, np.ascontiguousarray(N, dtype=float), il, np.ascontiguousarray(loads))
        return out.reshape(elem.shape[:-1])


@njit(cache=True)
def hermite_into(out: np.ndarray, i: int, x: float, L: float) -> None:
    """Hermite shape functions of an element of length ``L`` at local coordinate ``x`` in [0, 1]
    and their first two x-derivatives, into ``out[i]`` (3, 4): DOFs ``w_A, theta_A, w_B, theta_B``."""
    x2 = x * x
    x3 = x2 * x
    out[i, 0, 0] = 1 - 3 * x2 + 2 * x3
    out[i, 0, 1] = L * (x - 2 * x2 + x3)
    out[i, 0, 2] = 3 * x2 - 2 * x3
    out[i, 0, 3] = L * (x3 - x2)
    out[i, 1, 0] = (-6 * x + 6 * x2) / L
    out[i, 1, 1] = 1 - 4 * x + 3 * x2
    out[i, 1, 2] = (6 * x - 6 * x2) / L
    out[i, 1, 3] = 3 * x2 - 2 * x
    out[i, 2, 0] = (-6 + 12 * x) / (L * L)
    out[i, 2, 1] = (-4 + 6 * x) / L
    out[i, 2, 2] = (6 - 12 * x) / (L * L)
    out[i, 2, 3] = (6 * x - 2) / L


@njit(cache=True)
def _deck_slots(x, node_x):
    """:meth:`BridgeModel.deck_table` of positions ``x`` (n_t, n_w) on the deck line ``node_x``
    (the last node belongs to the last element)."""
    n_t, n_w = x.shape
    n_el = node_x.size - 1
    elem = np.empty((n_t, n_w), np.int64)
    start = np.empty(n_t + 1, np.int64)
    last = np.zeros(n_w, np.int64)      # each wheel's last element: it moves on by one at most
    n = 0
    for k in range(n_t):
        start[k] = n
        for m in range(n_w):
            xi = x[k, m]
            if xi >= node_x[0] and xi <= node_x[n_el]:
                # the element e with node_x[e] <= xi < node_x[e + 1] (the last one up to its end
                # node), searched from the wheel's last: searchsorted(node_x, xi, "right") - 1
                e = last[m]
                while e < n_el - 1 and xi >= node_x[e + 1]:
                    e += 1
                while e > 0 and xi < node_x[e]:
                    e -= 1
                last[m] = e
                elem[k, m] = e
                n += 1
            else:
                elem[k, m] = -1
    start[n_t] = n
    N = np.empty((n, 3, 4))
    s = 0
    for k in range(n_t):
        for m in range(n_w):
            e = elem[k, m]
            if e >= 0:
                h = node_x[e + 1] - node_x[e]
                hermite_into(N, s, (x[k, m] - node_x[e]) / h, h)
                s += 1
    return elem, start, N


@njit(cache=True)
def _static_deflection(elem, start, N, il, loads):
    n, n_w = elem.shape
    out = np.zeros(n)
    for k in range(n):
        s = start[k]
        row = k if loads.shape[0] > 1 else 0
        for m in range(n_w):
            e = elem[k, m]
            if e >= 0:
                t = 0.0
                for l in range(4):
                    t += N[s, 0, l] * il[e, l]
                out[k] += t * loads[row, m]
                s += 1
    return out


def element_rows(deck: Any, nodal: np.ndarray) -> np.ndarray:
    """The four Hermite DOFs ``(w_A, theta_A, w_B, theta_B)`` of every deck-line element, from an
    array of nodal values ``nodal`` (n_nodal, ...): shape (n_elements, 4, ...).

    A deck line gives ``element_dofs`` (n_elements, k), the nodal DOFs each element depends on, and
    optionally ``element_weights`` (n_elements, 4, k), the linear map from those to the element's
    Hermite DOFs; without weights, ``k = 4`` and the DOFs are the Hermite DOFs themselves (the 2D
    beam).  The weights let a deck line be an eccentric track on a 3D beam (``w + e theta_x``) or
    a line of vertical DOFs without rotations (slopes ``(w_B - w_A) / h``): Hermite interpolation
    reproduces those linear combinations exactly.
    """
    rows = nodal[deck.element_dofs]
    weights = getattr(deck, "element_weights", None)
    return rows if weights is None else np.einsum("elk,ek...->el...", weights, rows)


def en1990_cutoff(freqs: np.ndarray) -> float:
    """EN 1990 A2.4.4.2.1 frequency limit for deck accelerations: max(30 Hz, 1.5 f1, f3)."""
    f3 = freqs[2] if freqs.size >= 3 else freqs[-1]
    return float(max(30.0, 1.5 * freqs[0], f3))


def rayleigh_pair(damping_ratio: float, freqs: np.ndarray) -> tuple[float, float]:
    """Rayleigh coefficients (a0, a1) giving ``damping_ratio`` on the first two modes."""
    if damping_ratio > 0 and freqs.size >= 2:
        return rayleigh_coefficients(damping_ratio, damping_ratio, 2 * np.pi * freqs[0], 2 * np.pi * freqs[1])
    return 0.0, 0.0


def en_damping_percent(bridge_type: str, span: float) -> float:
    """Lower limit of the damping ratio [%] for dynamic analysis, EN 1991-2:2003 Table 6.6.

    ``bridge_type`` is a key of :data:`EN_DAMPING`; ``span`` L [m].
    """
    base, slope = EN_DAMPING[bridge_type]
    return base + slope * max(20.0 - span, 0.0)


def en_additional_damping_percent(span: float) -> float:
    """Additional damping [%] for vehicle-bridge mass interaction on spans under 30 m,
    EN 1991-2:2003 Eq. 6.13 (Figure 6.15):
    ``(0.0187 L - 0.00064 L^2) / (1 - 0.0441 L - 0.0044 L^2 + 0.000255 L^3)``.

    The fraction's numerator changes sign at L = 0.0187 / 0.00064 = 29.2 m; the value is held at 0
    from there on (Figure 6.15 ends at 0, and added damping is never negative).
    """
    if span >= 30.0:
        return 0.0
    L = span
    return max((0.0187 * L - 0.00064 * L**2) / (1 - 0.0441 * L - 0.0044 * L**2 + 0.000255 * L**3), 0.0)


def damping_of(node: Node, span: float) -> tuple[float, str]:
    """The damping ratio and model of a bridge group (keys ``damping_model``, ``damping_ratio``,
    ``en_damping``, ``en_additional_damping``), with ``span`` the L [m] of EN 1991-2.

    With ``en_damping`` set, the ratio is the Table 6.6 value (plus Eq. 6.13 if
    ``en_additional_damping``); ``damping_ratio`` must then stay at its default 0, so that a value
    the user gave is never replaced silently.
    """
    model = node.choice("damping_model", DAMPING_MODELS, default="rayleigh")
    ratio = node.number("damping_ratio", ge=0, lt=1, default=0.0)
    kind = node.choice("en_damping", ("none", *EN_DAMPING), default="none")
    extra = node.get("en_additional_damping", False)
    if not isinstance(extra, bool):
        raise ConfigError(f"{node.key('en_additional_damping')} = {extra!r}: must be true or false")
    if kind == "none":
        if extra:
            raise ConfigError(f"{node.key('en_additional_damping')} = true adds EN 1991-2 Eq. 6.13 to the Table 6.6 "
                              f"value, but {node.key('en_damping')} = none; set {node.key('en_damping')} to the "
                              f"bridge type ({', '.join(EN_DAMPING)}) or {node.key('en_additional_damping')} = false")
        return ratio, model
    if ratio != 0:
        raise ConfigError(f"{node.key('damping_ratio')} = {ratio:g} and {node.key('en_damping')} = {kind}: give one "
                          f"of them ({node.key('damping_ratio')} = 0 to use the EN 1991-2 value, or "
                          f"{node.key('en_damping')} = none to use {node.key('damping_ratio')})")
    percent = en_damping_percent(kind, span) + (en_additional_damping_percent(span) if extra else 0.0)
    return percent / 100, model


def build_bridge(cfg: dict, f_max: float | None = None) -> BridgeModel:
    """The validated bridge of a plain run configuration (``cfg["bridge"]``), resolved up to
    ``f_max`` [Hz] (``None``: a coarse model for the first frequencies)."""
    node = Node(cfg.get("bridge"), "bridge")
    # the builders estimate their dense matrices against the run's budget (a solver key)
    with memory_budget(budget_of(cfg)):
        try:
            return BRIDGES.select(node).build(node, f_max)
        except MemoryError:
            raise out_of_memory("building the bridge model") from None
