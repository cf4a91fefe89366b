"""Asymptotic expansion of the bridge response in the frequency ratio (thesis Section 3.3.3,
Eqs. 3.58-3.67), dimensional form: ``solver.name: asymptotic``, ``solver.order`` 0, 1 or 2.

With rigid contact the wheels follow the deck, ``w = W^T q + r``, and eliminating the contact
force leaves the bridge carrying its moving wheel masses (the operator ``L0``, free of the
suspension) and the suspension forces on the wheels:

    L0[q] = (Mb + W Mww W^T) q'' + (Cb + 2 v W Mww W'^T) q' + (Kb + v^2 W Mww W''^T) q
          = W P - v^2 W Mww r'' - W (Cww w' + Cwu u' + Kww w + Kwu u)

about the static state (P the static wheel loads).  The suspension that connects the wheels to
the vehicle scales with the frequency ratio ``eps = Omega = w_p / w_b`` (Table 3-1): its damping
is ``C = 2 M Omega zeta_p`` (order eps) and its stiffness ``K = M Omega^2`` (order eps^2).  Collecting
powers of eps, ``q = z0 + z1 + z2 + O(eps^3)`` with ``z_k`` of order eps^k:

    L0[z0] = W P - v^2 W Mww r''                                   (moving wheel masses, Eq. 3.61)
    L0[z1] = -W Cww (W^T z0' + v W'^T z0 + v r')                   (impedance, Eq. 3.65)
    L0[z2] = -W Cww (W^T z1' + v W'^T z1) - W Cwu y1' - W (Kww w0 + Kwu u_s)        (Eq. 3.67)

with ``w0 = W^T z0 + r`` and ``u_s`` the upper part's initial static offset (its weight is in P).
The upper part's first-order response ``y1`` is that of the vehicle with its wheels held,
``Muu y1'' + Cuu y1' + Kuu y1 = -Cuw (W^T z0' + v W'^T z0 + v r')`` (Eq. 3.66; keeping the whole
``Kuu`` and ``Cuu`` on the left changes z2 at order eps^3 only).  The upper response is zero at
order 0.  ``z0`` reduces to the moving load for wheels light against the bridge (Eq. 3.64).

The bridge response is ``z0 + ... + z_order``; the vehicle is then driven by it, as in ``embs``.
Each order is also kept (``Histories.q_orders``) for the per-order outputs.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..contact import fill_rows, wheel_kinematics
from ..newmark import (
    LOOP_MATH,
    integrate_linear,
    matmul_into,
    matvec_into,
    plus_product_into,
    start_histories,
    varying_row_into,
    varying_work,
)
from ..validate import ConfigError, Node
from . import Histories, moving_load
from .moving_load import driven_vehicle

KEYS = ("order",)
ORDERS = (0, 1, 2)


@njit(cache=True, inline="always")
def _plus_wheel_mass(base, c, W, Mww, R, X, out):
    """``out = base + c W Mww R^T`` (``X``: a work array): the moving wheel masses' share of
    the operator, with ``R`` the rows ``W``, ``W'`` or ``W''``."""
    matmul_into(Mww, R.T, X)
    for i in range(X.shape[0]):
        for j in range(X.shape[1]):
            X[i, j] *= c
    plus_product_into(base, W, X, out)


@njit(cache=True, fastmath=LOOP_MATH)
def _loop(a, v, Mb, Cb, Kb, Mww, B, elem, N, start, q0, Fw):
    """Newmark on ``L0[q] = W Fw`` from rest, ``Fw`` (n_t, n_w) the forces on the wheels."""
    n_t, n_w = elem.shape
    n_q = Mb.shape[0]
    Q, Qd, Qdd = start_histories(n_t, q0, q0, q0)    # from rest; row 0's acceleration is solved at k = 0
    W = np.empty((n_q, n_w))
    W1 = np.empty((n_q, n_w))
    W2 = np.empty((n_q, n_w))
    X = np.empty((n_w, n_q))
    M = np.empty((n_q, n_q))
    C = np.empty((n_q, n_q))
    K = np.empty((n_q, n_q))
    F = np.empty(n_q)
    work = varying_work(n_q)
    vv = v * v
    for k in range(n_t):
        fill_rows(B, elem[k], N, start[k], W, W1, W2)
        _plus_wheel_mass(Mb, 1.0, W, Mww, W, X, M)
        _plus_wheel_mass(Cb, 2 * v, W, Mww, W1, X, C)
        _plus_wheel_mass(Kb, vv, W, Mww, W2, X, K)
        matvec_into(W, Fw[k], F)
        varying_row_into(a, M, C, K, F, Q, Qd, Qdd, k, work)
    return Q, Qd, Qdd


KERNELS = tuple(dict.fromkeys((_loop, fill_rows, wheel_kinematics, start_histories, varying_work)
                              + moving_load.KERNELS))
CONTACT_LAWS = ("rigid",)
ORDER = 2.0
TOLERANCE = 0.1           # the truncated expansion: 6.3 % on the deck displacement of the test case


def options(node: Node) -> dict:
    """The checked ``solver.order`` (default 2)."""
    order = node.get("order", 2)
    if isinstance(order, bool) or order not in ORDERS:
        raise ConfigError(f"{node.key('order')} = {order!r}: must be one of {', '.join(map(str, ORDERS))} (the "
                          "highest power of the frequency ratio kept in the bridge response)")
    return {"order": int(order)}


def orders(system, order: int = 2) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The bridge response terms ``(z_k, z_k', z_k'')`` for k = 0 .. ``order``."""
    veh, br, geo = system.vehicle, system.bridge, system.geo
    w, up = veh.contact_dofs, veh.upper_dofs
    sub = lambda A, i, j: np.ascontiguousarray(A[np.ix_(i, j)])  # noqa: E731
    Mww, Cww, Kww = sub(veh.M, w, w), sub(veh.C, w, w), sub(veh.K, w, w)
    v = float(system.speed)
    args = (system.newmark, v, br.M, br.C, br.K, Mww, br.B, geo.elem, geo.N, geo.start, np.zeros(br.n_q))
    kin = lambda z, r: wheel_kinematics(br.B, geo.elem, geo.N, geo.start, r, system.speeds, system.accelerations, *z)  # noqa: E731
    out = [_loop(*args, system.static_loads[None, :] - v * v * geo.r[:, :, 2] @ Mww.T)]
    if order == 0:
        return out
    uw0, vw0, _ = kin(out[0], geo.r)
    out.append(_loop(*args, -vw0 @ Cww.T))
    if order == 1:
        return out
    fw = -kin(out[1], np.zeros_like(geo.r))[1] @ Cww.T - uw0 @ Kww.T
    if up.size:
        y = integrate_linear(sub(veh.M, up, up), sub(veh.C, up, up), sub(veh.K, up, up), -vw0 @ sub(veh.C, up, w).T,
                             np.zeros(up.size), np.zeros(up.size), system.dt, system.beta, system.gamma)
        fw -= y[1] @ sub(veh.C, w, up).T + (sub(veh.K, w, up) @ system.u0[up])[None, :]
    out.append(_loop(*args, np.ascontiguousarray(fw)))
    return out


def solve(system) -> Histories:
    """The bridge response truncated at ``solver.order``, then the vehicle driven by it."""
    terms = orders(system, system.solver_options.get("order", 2))
    Q, Qd, Qdd = (sum(t[i] for t in terms) for i in range(3))
    U, Udd, LAM, GAP = driven_vehicle(system, Q, Qd, Qdd)
    return Histories(Q, Qdd, U, Udd, LAM, GAP, q_orders=np.stack([t[0] for t in terms]),
                     qdd_orders=np.stack([t[2] for t in terms]))


def check(parts) -> None:
    """Rigid contact (the wheels follow the deck) and a constant speed (the operator's v)."""
    if parts.acceleration:
        raise ConfigError(f"solver.name = 'asymptotic' assumes a constant speed (acceleration = "
                          f"{parts.acceleration:g} m/s²); use solver=coupled, lagrange or moving_load")
