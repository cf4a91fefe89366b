"""Finite-element Euler–Bernoulli bridge: assembly, supports, modes, Rayleigh damping.

A bridge is a 2D beam discretised with Hermite-cubic elements (two DOFs per node: vertical
displacement ``w`` and rotation ``theta = dw/dx``), consistent mass, any number of spans and
per-element properties.  Vertical displacements are positive *downward* (the package-wide sign
convention, see the README); rotations are the slope ``dw/dx`` of that downward displacement.

The solvers never see nodal DOFs directly: they work in *generalised coordinates* ``q`` (either
the free nodal DOFs, or a truncated set of mass-normalised modes) through :class:`BridgeModel`,
which also tabulates, per element, the map from ``q`` to the element's four Hermite DOFs so that
``W^b(x)`` and its x-derivatives can be formed in the time loop with a few flops.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla
from numba import njit

SUPPORT_TYPES = ("pinned", "fixed", "free")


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
    # m L_e / 420 (the thesis's Eq. 4.11 omits L_e; see shared/docs/seed-errata.md)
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
    # compiled: the contact tables evaluate this at every wheel and time step of every run
    out = np.empty((xi.size, 3, 4))
    for i in range(xi.size):
        x, L = xi[i], h[i]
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
    return out


def rayleigh_coefficients(zeta_i: float, zeta_j: float, omega_i: float, omega_j: float) -> tuple[float, float]:
    """Rayleigh coefficients ``(a0, a1)`` of ``C = a0 M + a1 K`` (thesis Eq. 2.8).

    The modal damping ratio is ``zeta(omega) = a0 / (2 omega) + a1 omega / 2``.
    """
    A = 0.5 * np.array([[1.0 / omega_i, omega_i], [1.0 / omega_j, omega_j]])
    a0, a1 = np.linalg.solve(A, [zeta_i, zeta_j])
    return float(a0), float(a1)


@dataclass
class Beam:
    """A multi-span Euler–Bernoulli beam assembled from Hermite elements.

    Parameters
    ----------
    node_x : node coordinates [m], strictly increasing, starting at 0
    EI : bending stiffness per element [N m^2]
    mass_per_length : mass per unit length per element [kg/m]
    supports : mapping node index -> support type (``pinned``: w = 0; ``fixed``: w = theta = 0)
    """

    node_x: np.ndarray
    EI: np.ndarray
    mass_per_length: np.ndarray
    supports: dict[int, str]
    K: np.ndarray = field(init=False, repr=False)
    M: np.ndarray = field(init=False, repr=False)
    free: np.ndarray = field(init=False, repr=False)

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
            if kind in ("pinned", "fixed"):
                fixed.append(2 * node)
            if kind == "fixed":
                fixed.append(2 * node + 1)
        self.free = np.setdiff1d(np.arange(n), fixed)

    @property
    def length(self) -> float:
        return float(self.node_x[-1] - self.node_x[0])

    @property
    def n_elements(self) -> int:
        return self.node_x.size - 1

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
        f = self.free
        nf = f.size if n_modes is None else min(n_modes, f.size)
        w2, v = sla.eigh(self.K[np.ix_(f, f)], self.M[np.ix_(f, f)], subset_by_index=[0, nf - 1])
        phi = np.zeros((self.M.shape[0], nf))
        phi[f] = v
        return np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi), phi

    def shape_at(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Element index and Hermite values at positions ``x`` (clipped to the beam)."""
        x = np.clip(np.asarray(x, dtype=float), self.node_x[0], self.node_x[-1])
        e = np.clip(np.searchsorted(self.node_x, x, side="right") - 1, 0, self.n_elements - 1)
        h = np.diff(self.node_x)[e]
        xi = (x - self.node_x[e]) / h
        return e, hermite(xi, h)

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
) -> Beam:
    """Build a multi-span beam with supports at every span end.

    ``EI`` and ``mass_per_length`` are scalars or one value per span; ``supports`` is one type for
    every support or a list of ``len(spans) + 1`` types (``pinned``, ``fixed``, ``free``).
    """
    n_sp = len(spans)
    per_span = lambda v: list(np.broadcast_to(np.asarray(v), (n_sp,)))  # noqa: E731
    n_el = [int(n) for n in per_span(elements_per_span)]
    sup = [supports] * (n_sp + 1) if isinstance(supports, str) else list(supports)
    xs, EIe, me, sup_nodes = [0.0], [], [], {0: sup[0]}
    for s, (L, ne, ei, m) in enumerate(zip(spans, n_el, per_span(EI), per_span(mass_per_length))):
        x0 = xs[-1]
        xs.extend(x0 + L * np.arange(1, ne + 1) / ne)
        EIe += [ei] * ne
        me += [m] * ne
        sup_nodes[len(xs) - 1] = sup[s + 1]
    return Beam(np.array(xs), np.array(EIe), np.array(me), sup_nodes)


@dataclass
class BridgeModel:
    """The bridge in generalised coordinates ``q``, as the solvers consume it.

    ``u_nodal = T @ q``.  ``B[e]`` (4, n_q) maps q to the Hermite DOFs of element e, so that
    ``W^b(x) = N(x) @ B[e]`` (and likewise for the x-derivatives).
    """

    beam: Beam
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


def make_bridge_model(beam: Beam, damping_ratio: float, n_modes: int | None, x_out: float) -> BridgeModel:
    """Reduce a beam to generalised coordinates and add Rayleigh damping on modes 1 and 2.

    Parameters
    ----------
    n_modes : number of retained modes, or ``None`` for the full set of free nodal DOFs.
    """
    freqs, phi = beam.modes()
    om = 2 * np.pi * freqs
    a0, a1 = rayleigh_pair(damping_ratio, freqs)
    f_cut = en1990_cutoff(freqs)
    if n_modes is None:
        T = np.zeros((beam.M.shape[0], beam.free.size))
        T[beam.free, np.arange(beam.free.size)] = 1.0
        M = beam.M[np.ix_(beam.free, beam.free)]
        K = beam.K[np.ix_(beam.free, beam.free)]
        modal = False
    else:
        T = phi[:, :n_modes]
        M = np.eye(n_modes)
        K = np.diag(om[:n_modes] ** 2)
        modal = True
    C = a0 * M + a1 * K
    B = np.stack([T[d] for d in beam.element_dofs])  # (n_el, 4, n_q)
    w_full = beam.interpolation_vector(x_out)
    w_out = w_full @ T
    # acceleration filtered to modes <= f_cut:  a = sum_sel phi_n(x_out) * (phi_n^T M_nodal u_ddot)
    sel = freqs <= f_cut * (1 + 1e-9)
    Mn = beam.M @ T                          # nodal mass times T: maps q_ddot to nodal inertia
    w_out_en = (w_full @ phi[:, sel]) @ (phi[:, sel].T @ Mn)
    return BridgeModel(
        beam=beam, T=T, M=M, C=C, K=K, B=B, freqs=freqs, phi=phi, rayleigh=(a0, a1),
        damping_ratio=damping_ratio, modal=modal, x_out=x_out, w_out=w_out, w_out_en=w_out_en,
        f_cut_en=f_cut, influence=beam.static_influence_line(x_out),
    )
