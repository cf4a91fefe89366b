"""The 2D Euler–Bernoulli beam bridge (``bridge.type: beam``, the default).

A multi-span beam discretised with Hermite-cubic elements (two DOFs per node: vertical
displacement ``w`` and rotation ``theta = dw/dx``), consistent mass, per-span or per-element
properties, pinned, fixed or free supports, Rayleigh damping on modes 1 and 2 (thesis Eq. 2.9)
or modal damping on every mode (ratio given or from EN 1991-2, see :func:`vbi.bridge.damping_of`),
and a modal reduction (or all free nodal DOFs) chosen by :mod:`vbi.discretisation`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np
import scipy.linalg as sla
from numba import njit

from .. import discretisation
from ..bounds import SECTION_BOUNDS
from ..validate import ConfigError, Node, check_number
from . import BridgeModel, damping_of, element_rows, en1990_cutoff, hermite_into
from ._mesh_checks import MAX_ELEMENTS, check_mesh, check_spans, is_mechanism

SUPPORT_TYPES = ("pinned", "fixed", "free")
KEYS = ("spans", "E", "I", "mass_per_length", "regions", "supports", "support_stiffness",
        "support_rotational_stiffness", "damping_ratio", "damping_model", "en_damping", "en_additional_damping",
        "n_elements", "modes", "output_x")


def element_matrices(h: float, EI: float, m: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and consistent mass of one Hermite beam element.

    Parameters
    ----------
    h : element length [m]
    EI : bending stiffness [N m^2]
    m : mass per unit length [kg/m]

    Returns
    -------
    k, mass : (4, 4) arrays for DOFs ``(w_A, theta_A, w_B, theta_B)``.
    """
    k = EI / h**3 * np.array(
        [[12, 6 * h, -12, 6 * h],
         [6 * h, 4 * h * h, -6 * h, 2 * h * h],
         [-12, -6 * h, 12, -6 * h],
         [6 * h, 2 * h * h, -6 * h, 4 * h * h]]
    )
    # m L_e / 420: the thesis's Eq. 4.11 omits L_e (docs/thesis-departures.md)
    mass = m * h / 420.0 * np.array(
        [[156, 22 * h, 54, -13 * h],
         [22 * h, 4 * h * h, 13 * h, -3 * h * h],
         [54, 13 * h, 156, -22 * h],
         [-13 * h, -3 * h * h, -22 * h, 4 * h * h]]
    )
    return k, mass


def hermite(xi: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Hermite shape functions and their first two x-derivatives.

    Parameters
    ----------
    xi : local coordinate in [0, 1] (any shape)
    h : element length (broadcastable to ``xi``)

    Returns
    -------
    N : array of shape ``xi.shape + (3, 4)``; ``N[..., d, j]`` is the d-th x-derivative of the
        shape function of local DOF j (``w_A, theta_A, w_B, theta_B``).
    """
    xi = np.asarray(xi, dtype=float)
    h = np.broadcast_to(np.asarray(h, dtype=float), xi.shape)
    out = _hermite_flat(np.ascontiguousarray(xi).ravel(), np.ascontiguousarray(h).ravel())
    return out.reshape(xi.shape + (3, 4))


@njit(cache=True)
def _hermite_flat(xi: np.ndarray, h: np.ndarray) -> np.ndarray:
    out = np.empty((xi.size, 3, 4))
    for i in range(xi.size):
        hermite_into(out, i, xi[i], h[i])
    return out


def shape_at(node_x: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element index and Hermite values (:func:`hermite`) at positions ``x`` on a line of nodes
    ``node_x`` (positions clipped to the line)."""
    x = np.clip(np.asarray(x, dtype=float), node_x[0], node_x[-1])
    e = np.clip(np.searchsorted(node_x, x, side="right") - 1, 0, node_x.size - 2)
    h = np.diff(node_x)[e]
    xi = (x - node_x[e]) / h
    return e, hermite(xi, h)


class NodeLine:
    """What every deck line shares: nodes ``node_x`` along the track, Hermite elements between
    them (a deck line also gives ``element_dofs`` and optionally ``element_weights``, see
    :func:`vbi.bridge.element_rows`)."""

    node_x: np.ndarray

    @property
    def length(self) -> float:
        return float(self.node_x[-1] - self.node_x[0])

    @property
    def n_elements(self) -> int:
        return self.node_x.size - 1

    def shape_at(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index and Hermite values at positions ``x`` (clipped to the line)."""
        return shape_at(self.node_x, x)


@dataclass
class Beam(NodeLine):
    """A multi-span Euler–Bernoulli beam assembled from Hermite elements.

    Parameters
    ----------
    node_x : node coordinates [m], strictly increasing, starting at 0
    EI : bending stiffness per element [N m^2]
    mass_per_length : mass per unit length per element [kg/m]
    supports : mapping node index -> support type (``pinned``: w = 0; ``fixed``: w = theta = 0)
    springs : mapping node index -> (vertical [N/m], rotational [N m/rad]) stiffness of a support:
        a finite value replaces the restraint its type imposes on that DOF by a spring (``inf``
        keeps it rigid, the default); a free support has nothing to replace
    """

    node_x: np.ndarray
    EI: np.ndarray
    mass_per_length: np.ndarray
    supports: dict[int, str]
    springs: dict[int, tuple[float, float]] = field(default_factory=dict)
    K: np.ndarray = field(init=False, repr=False)
    M: np.ndarray = field(init=False, repr=False)
    free: np.ndarray = field(init=False, repr=False)
    # every mode, solved once: the mesh's frequencies and its reduction both need them, and the
    # dense eigen-solution is the costly part of a fine mesh (O(n^3): 100 s at 4000 DOFs)
    _all_modes: tuple[np.ndarray, np.ndarray] | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        self.node_x = np.asarray(self.node_x, dtype=float)
        n_el = self.node_x.size - 1
        self.EI = np.broadcast_to(np.asarray(self.EI, dtype=float), (n_el,)).copy()
        self.mass_per_length = np.broadcast_to(np.asarray(self.mass_per_length, dtype=float), (n_el,)).copy()
        n = 2 * self.node_x.size
        self.K = np.zeros((n, n))
        self.M = np.zeros((n, n))
        for e, h in enumerate(np.diff(self.node_x)):
            k, m = element_matrices(h, self.EI[e], self.mass_per_length[e])
            d = slice(2 * e, 2 * e + 4)
            self.K[d, d] += k
            self.M[d, d] += m
        fixed = []
        for node, kind in self.supports.items():
            k_w, k_theta = self.springs.get(node, (np.inf, np.inf))
            for dof, restrained, k in ((2 * node, kind in ("pinned", "fixed"), k_w),
                                       (2 * node + 1, kind == "fixed", k_theta)):
                if restrained and np.isinf(k):
                    fixed.append(dof)
                elif restrained:
                    self.K[dof, dof] += k          # an elastic support instead of a rigid one
        self.free = np.setdiff1d(np.arange(n), fixed)

    @property
    def element_dofs(self) -> np.ndarray:
        """(n_elements, 4) global DOF indices of each element."""
        e = np.arange(self.n_elements)
        return np.stack([2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3], axis=1)

    def modes(self, n_modes: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Natural frequencies [Hz] and mass-normalised mode shapes on all nodal DOFs.

        Returns
        -------
        freqs : (n_modes,) ascending
        phi : (n_dofs, n_modes), zero on restrained DOFs, ``phi.T @ M @ phi = I``
        """
        if n_modes is None and self._all_modes is not None:
            return self._all_modes
        f = self.free
        nf = f.size if n_modes is None else min(n_modes, f.size)
        w2, v = sla.eigh(self.K[np.ix_(f, f)], self.M[np.ix_(f, f)], subset_by_index=[0, nf - 1])
        phi = np.zeros((self.M.shape[0], nf))
        phi[f] = v
        out = np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi), phi
        if n_modes is None:
            for a in out:              # shared by every caller: nobody may change them
                a.setflags(write=False)
            self._all_modes = out
        return out

    def interpolation_vector(self, x: float, derivative: int = 0) -> np.ndarray:
        """Row vector ``w(x)`` on all nodal DOFs: ``w(x) . u`` is the displacement (or slope...)."""
        e, N = self.shape_at(np.array([x]))
        out = np.zeros(self.M.shape[0])
        out[self.element_dofs[e[0]]] = N[0, derivative]
        return out

    def static_influence_line(self, x_out: float) -> tuple[np.ndarray, np.ndarray]:
        """Nodal displacement field whose value at x is the static deflection at ``x_out`` under a
        unit downward point load at x (Maxwell reciprocity: one solve instead of one per x)."""
        f = self.free
        rhs = self.interpolation_vector(x_out)[f]
        u = np.zeros(self.M.shape[0])
        u[f] = sla.solve(self.K[np.ix_(f, f)], rhs, assume_a="pos")
        return u


def build_beam(
    spans: list[float],
    EI: float | list[float],
    mass_per_length: float | list[float],
    elements_per_span: int | list[int],
    supports: str | list[str] = "pinned",
    support_stiffness: float | list[float] = np.inf,
    support_rotational_stiffness: float | list[float] = np.inf,
    regions: tuple[tuple[float, float, float, float], ...] = (),
) -> Beam:
    """Build a multi-span beam with supports at every span end.

    ``EI`` and ``mass_per_length`` are scalars or one value per span; ``supports`` is one type for
    every support or a list of ``len(spans) + 1`` types (``pinned``, ``fixed``, ``free``); the
    support stiffnesses [N/m, N m/rad] are one value or one per support (``inf`` = rigid);
    ``regions`` are ``(start_x, end_x, EI_scale, mass_scale)``: the elements between ``start_x``
    and ``end_x`` [m] (nodes are added at both) have their EI and mass scaled.
    """
    n_sp = len(spans)
    per_span = lambda v: list(np.broadcast_to(np.asarray(v), (n_sp,)))  # noqa: E731
    n_el = [int(n) for n in per_span(elements_per_span)]
    sup = [supports] * (n_sp + 1) if isinstance(supports, str) else list(supports)
    edges = sorted({x for r in regions for x in r[:2]})
    xs, EIe, me, sup_nodes = [0.0], [], [], {0: sup[0]}
    for s, (L, ne, ei, m) in enumerate(zip(spans, n_el, per_span(EI), per_span(mass_per_length))):
        x0 = xs[-1]
        nodes = x0 + L * np.arange(1, ne + 1) / ne
        inside = [x for x in edges if x0 < x < x0 + L and np.min(np.abs(nodes - x)) > 1e-9 * L]
        if inside:
            nodes = np.sort(np.concatenate([nodes, inside]))
        mid = (np.concatenate([[x0], nodes[:-1]]) + nodes) / 2
        scale_ei, scale_m = np.ones(nodes.size), np.ones(nodes.size)
        for a, b, f_ei, f_m in regions:
            on = (mid > a) & (mid < b)
            scale_ei[on] *= f_ei
            scale_m[on] *= f_m
        xs.extend(nodes)
        EIe += list(ei * scale_ei) if regions else [ei] * ne
        me += list(m * scale_m) if regions else [m] * ne
        sup_nodes[len(xs) - 1] = sup[s + 1]
    per_support = lambda v: [float(x) for x in np.broadcast_to(np.asarray(v, dtype=float), (n_sp + 1,))]  # noqa: E731
    springs = dict(zip(sup_nodes, zip(per_support(support_stiffness), per_support(support_rotational_stiffness))))
    return Beam(np.array(xs), np.array(EIe), np.array(me), sup_nodes, springs)


def reduction(M: np.ndarray, K: np.ndarray, free: np.ndarray, freqs: np.ndarray, phi: np.ndarray,
              n_modes: int | None) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Generalised coordinates of an FE model: ``(T, M_q, K_q, modal)`` with ``u_nodal = T q``.

    ``n_modes`` retained mass-normalised modes of ``phi`` (frequencies ``freqs`` [Hz]), or
    ``None`` for the nodal DOFs ``free`` themselves.
    """
    if n_modes is None:
        T = np.zeros((M.shape[0], free.size))
        T[free, np.arange(free.size)] = 1.0
        return T, M[np.ix_(free, free)], K[np.ix_(free, free)], False
    om = 2 * np.pi * freqs
    return phi[:, :n_modes], np.eye(n_modes), np.diag(om[:n_modes] ** 2), True


def en_filtered_rows(rows: np.ndarray, M: np.ndarray, T: np.ndarray, freqs: np.ndarray, phi: np.ndarray,
                     f_cut: float) -> np.ndarray:
    """Rows mapping ``q_ddot`` to the accelerations of the nodal rows ``rows`` (..., n_nodal)
    restricted to the modes up to ``f_cut`` [Hz] (the EN 1990 A2 cut-off)."""
    # a = sum_sel phi_n(x) * (phi_n^T M_nodal u_ddot)
    sel = freqs <= f_cut * (1 + 1e-9)
    Mn = M @ T                               # nodal mass times T: maps q_ddot to nodal inertia
    return (rows @ phi[:, sel]) @ (phi[:, sel].T @ Mn)


def make_bridge_model(beam: Beam, damping_ratio: float, n_modes: int | None, x_out: float,
                      damping_model: str = "rayleigh") -> BridgeModel:
    """Reduce a beam to generalised coordinates and add damping (see :meth:`BridgeModel.with_damping`).

    Parameters
    ----------
    n_modes : number of retained modes, or ``None`` for the full set of free nodal DOFs.
    damping_model : ``rayleigh`` (ratio on modes 1 and 2) or ``modal`` (ratio on every mode).
    """
    freqs, phi = beam.modes()
    f_cut = en1990_cutoff(freqs)
    T, M, K, modal = reduction(beam.M, beam.K, beam.free, freqs, phi, n_modes)
    B = np.ascontiguousarray(element_rows(beam, T))  # (n_el, 4, n_q)
    w_full = beam.interpolation_vector(x_out)
    w_out = w_full @ T
    w_out_en = en_filtered_rows(w_full, beam.M, T, freqs, phi, f_cut)
    undamped = BridgeModel(
        beam=beam, T=T, M=M, C=np.zeros_like(M), K=K, B=B, freqs=freqs, phi=phi, rayleigh=(0.0, 0.0),
        damping_ratio=0.0, modal=modal, x_out=x_out, w_out=w_out, w_out_en=w_out_en,
        f_cut_en=f_cut, influence=beam.static_influence_line(x_out),
    )
    return undamped.with_damping(damping_ratio, damping_model)


def mode_count(modes: int | str, freqs: np.ndarray, f_max: float) -> int | None:
    """The number of retained modes for ``bridge.modes`` (an integer, ``auto``: up to
    ``MODAL_FACTOR f_max`` [Hz], ``full``: ``None``, every free nodal DOF), checked against the
    ``freqs`` the mesh has."""
    if modes == "full":
        return None
    n_modes = modes if modes != "auto" else discretisation.retained_modes(freqs, f_max)
    if n_modes > freqs.size:
        raise ConfigError(f"bridge.modes = {n_modes}: must be <= {freqs.size} (free DOFs of the mesh)")
    return n_modes


def damped(reduced: BridgeModel, damping_ratio: float, damping_model: str) -> BridgeModel:
    """``reduced`` (undamped, cached) with the damping of a spec; the model itself when that is none."""
    if damping_ratio == 0 and damping_model == reduced.damping_model:
        return reduced
    return reduced.with_damping(damping_ratio, damping_model)


# ------------------------------------------------------------------ the bridge type "beam"
@dataclass(frozen=True)
class BeamSpec:
    """Validated, hashable beam parameters (the cache key for built bridge models)."""

    spans: tuple[float, ...]
    EI: tuple[float, ...]
    m: tuple[float, ...]
    supports: tuple[str, ...]
    support_stiffness: tuple[float, ...]             # vertical, per support [N/m]; inf = rigid
    support_rotational_stiffness: tuple[float, ...]  # per support [N m/rad]; inf = rigid
    regions: tuple[tuple[float, float, float, float], ...]  # (start_x, end_x, EI_scale, mass_scale)
    damping_ratio: float   # resolved: bridge.damping_ratio or the EN 1991-2 value
    damping_model: str     # rayleigh or modal
    n_elements: int | None
    modes: int | str   # int, "auto" or "full"
    output_x: float | None


def spec(node: Node) -> BeamSpec:
    """Check the ``bridge`` keys of a beam."""
    spans = node.get("spans")
    if not isinstance(spans, list) or not spans:
        raise ConfigError(f"{node.key('spans')} = {spans!r}: must be a non-empty list of span lengths > 0 [m]")
    spans_v = node.per_span("spans", len(spans), gt=0)
    n = len(spans_v)
    E = node.per_span("E", n, gt=0, le=SECTION_BOUNDS["E"])
    I = node.per_span("I", n, gt=0, le=SECTION_BOUNDS["I"])
    m = node.per_span("mass_per_length", n, gt=0, le=SECTION_BOUNDS["mass_per_length"])
    sups = supports_of(node, n)
    stiffness = [_per_support(node, k, n + 1) for k in ("support_stiffness", "support_rotational_stiffness")]
    for i, (kind, k_w, k_theta) in enumerate(zip(sups, *stiffness)):
        # a spring replaces a restraint: one on a DOF the support leaves free would do nothing
        if kind == "free" and math.isfinite(k_w):
            raise ConfigError(f"{node.key('support_stiffness')}: support {i} is free, so it has no vertical restraint "
                              f"to make elastic; make it pinned (bridge.supports) to give it a spring")
        if kind != "fixed" and math.isfinite(k_theta):
            raise ConfigError(f"{node.key('support_rotational_stiffness')}: support {i} is {kind}, so its rotation is "
                              "free; make it fixed (bridge.supports) to give it a rotational spring")
    n_el, modes, xo = mesh_keys(node, sum(spans_v))
    check_spans(node, spans_v, n_el, modes)
    # EN 1991-2 Table 6.6 is written for one span L; a continuous beam uses its mean span (the L_m
    # of Table 6.2), which is the span itself when all spans are equal
    zeta, damping_model = damping_of(node, sum(spans_v) / n)
    return BeamSpec(tuple(spans_v), tuple(e * i for e, i in zip(E, I)), tuple(m), tuple(sups),
                    tuple(stiffness[0]), tuple(stiffness[1]), _regions(node, sum(spans_v)), zeta, damping_model,
                    n_el, modes, xo)


def supports_of(node: Node, n_spans: int) -> list[str]:
    """``bridge.supports``: one of :data:`SUPPORT_TYPES` or a list of one per support."""
    sup = node.get("supports", "pinned")
    sups = [sup] * (n_spans + 1) if isinstance(sup, str) else sup
    if not isinstance(sups, list) or len(sups) != n_spans + 1 or any(s not in SUPPORT_TYPES for s in sups):
        raise ConfigError(f"{node.key('supports')} = {sup!r}: must be pinned, fixed or free, or a list of "
                          f"{n_spans + 1} of them")
    return sups


def mesh_keys(node: Node, length: float,
              max_elements: int = MAX_ELEMENTS) -> tuple[int | None, int | str, float | None]:
    """``bridge.n_elements`` (None = auto), ``bridge.modes`` (an integer, auto or full) and
    ``bridge.output_x`` [m] (None = auto) of a bridge of total ``length`` [m]."""
    # the beam is assembled and solved densely: 2000 elements a span (16 000 DOFs on 4 spans) is
    # far past any mode a vehicle excites and keeps the eigen-analysis within seconds
    n_el = None if node.get("n_elements", "auto") == "auto" else node.integer("n_elements", ge=2, le=max_elements)
    modes = node.get("modes", "auto")
    if modes not in ("auto", "full"):
        if not (isinstance(modes, int) and not isinstance(modes, bool) and modes >= 1):
            raise ConfigError(f"{node.key('modes')} = {modes!r}: must be auto, full or an integer >= 1")
    xo = None if node.get("output_x", "auto") == "auto" else node.number("output_x", gt=0, lt=length)
    return n_el, modes, xo


REGION_KEYS = ("start_x", "end_x", "EI_scale", "mass_scale")


def _regions(node: Node, length: float) -> tuple[tuple[float, float, float, float], ...]:
    """Checked ``bridge.regions``: stretches [m from the entrance] with scaled EI and mass."""
    regions = node.get("regions", []) or []
    if not isinstance(regions, list):
        raise ConfigError(f"{node.key('regions')} = {regions!r}: must be a list of "
                          "{start_x, end_x, EI_scale, mass_scale} (e.g. [{start_x: 10, end_x: 12, EI_scale: 0.7}])")
    out = []
    for i, item in enumerate(regions):
        r = Node(item if isinstance(item, dict) else {}, f"{node.key('regions')}[{i}]")
        if not isinstance(item, dict):
            raise ConfigError(f"{r.prefix} = {item!r}: must be a mapping with start_x, end_x and EI_scale or "
                              "mass_scale")
        r.check_keys(REGION_KEYS, "a bridge region")
        a = r.number("start_x", ge=0, lt=length)
        b = r.number("end_x", gt=a, le=length)
        out.append((a, b, r.number("EI_scale", gt=0, default=1.0), r.number("mass_scale", gt=0, default=1.0)))
    return tuple(out)


def _per_support(node: Node, key: str, n: int) -> list[float]:
    """A support stiffness: one value > 0 or one per support (``inf`` = rigid, the default)."""
    val = node.get(key, math.inf)
    vals = val if isinstance(val, list) else [val]
    if len(vals) not in (1, n):
        raise ConfigError(f"{node.key(key)} = {val!r}: must be one value or one per support ({n})")
    rigid = lambda v: v == math.inf or (isinstance(v, str) and v.lower() in ("inf", ".inf"))  # noqa: E731
    out = [math.inf if rigid(v) else check_number(node.key(key), v, gt=0) for v in vals]
    return out * n if len(out) == 1 else out


def build(node: Node, f_max: float | None) -> BridgeModel:
    """The beam of ``node`` resolved up to ``f_max`` [Hz], or its coarse model (``None``)."""
    s = spec(node)
    if f_max is None:
        # f1..f3 converge fast: a coarse mesh with 3 modes gives f1 and the EN cut-off
        return model(replace(s, damping_ratio=0.0, damping_model="rayleigh", n_elements=None, modes=3), 1.0)
    return model(s, round(f_max, 6))


def model(spec: BeamSpec, f_max: float) -> BridgeModel:
    """Bridge model of a spec for the highest frequency that matters, ``f_max`` [Hz].

    The mesh, its modes and the reduced model are cached per process by (spec, elements,
    modes), which f_max only selects: a sweep over speed, vehicle or bridge damping (ratio or
    model) reuses them and only forms a new ``C``.
    """
    n_el = (discretisation.elements_per_span(spec.spans, spec.EI, spec.m, f_max) if spec.n_elements is None
            else (spec.n_elements,) * len(spec.spans))
    if spec.n_elements is None:          # a given mesh was checked with the keys (spec)
        f_keep = discretisation.MODAL_FACTOR * f_max
        check_mesh(n_el, spec.modes, lambda: f"bridge.n_elements = auto (the mesh of the modes up to {f_keep:.4g} Hz)",
                   "give bridge.n_elements (and bridge.modes) yourself, or lower what sets f_max (a contact spring: "
                   "vehicle.contact = rigid; the profile's shortest wavelength: a lower track.omega_u)")
    undamped = replace(spec, damping_ratio=0.0, damping_model="rayleigh")
    freqs = _beam(undamped, n_el)[1]
    reduced = _reduced(undamped, n_el, mode_count(spec.modes, freqs, f_max))
    return damped(reduced, spec.damping_ratio, spec.damping_model)


@lru_cache(maxsize=64)
def _beam(spec: BeamSpec, n_el: tuple[int, ...]):
    """The FE beam of a spec and mesh, and its natural frequencies."""
    beam = build_beam(list(spec.spans), list(spec.EI), list(spec.m), list(n_el), list(spec.supports),
                      list(spec.support_stiffness), list(spec.support_rotational_stiffness), spec.regions)
    if beam.free.size == 0 or is_mechanism(spec.supports):
        raise ConfigError(f"bridge.supports = {list(spec.supports)}: the beam is a mechanism "
                          "(not enough supports); use pinned or fixed supports")
    return beam, beam.modes()[0]


@lru_cache(maxsize=64)
def _reduced(spec: BeamSpec, n_el: tuple[int, ...], n_modes: int | None) -> BridgeModel:
    x_out = spec.output_x if spec.output_x is not None else spec.spans[0] / 2
    return make_bridge_model(_beam(spec, n_el)[0], 0.0, n_modes, x_out)
