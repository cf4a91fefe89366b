"""Fully coupled solution: the wheels are eliminated through the rigid-contact constraint
``u_w = W^T q + r`` and the time-varying system of upper-vehicle DOFs ``u_u`` and bridge
coordinates ``q`` is solved monolithically (the reference solver).

With ``u_w' = W^T q' + v W'^T q + v r'`` and ``u_w'' = W^T q'' + 2 v W'^T q' + v^2 W''^T q + v^2 r''``
substituted into the vehicle equations, and the contact force of the wheel rows applied to the
bridge, the coupled matrices at each step are (z = [u_u, q]):

    M = [[Muu,    Muw W^T         ], [W Mwu, Mb + W Mww W^T                       ]]
    C = [[Cuu,    Cuw W^T + 2v Muw W'^T], [W Cwu, Cb + W Cww W^T + 2v W Mww W'^T    ]]
    K = [[Kuu,    Kuw W^T + v Cuw W'^T + v^2 Muw W''^T],
         [W Kwu,  Kb + W Kww W^T + v W Cww W'^T + v^2 W Mww W''^T]]
    F = [fu - v^2 Muw r'' - v Cuw r' - Kuw r,  W (fw - v^2 Mww r'' - v Cww r' - Kww r)]

Newmark enforces the equations at t + dt with the matrices at t + dt.  The contact force is
recovered from the wheel equations; the gap is zero by construction.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..contact import fill_rows, wheel_state
from ..newmark import STEP_KERNELS, initial_acceleration, step_varying
from . import Histories


@njit(cache=True)
def _put(D, X):
    """``D[:] = X`` for a block view ``D`` of a coupled matrix."""
    m, n = X.shape
    for i in range(m):
        for j in range(n):
            D[i, j] = X[i, j]


@njit(cache=True)
def _add(D, c, X):
    """``D += c X`` for a block view ``D`` of a coupled matrix."""
    m, n = X.shape
    for i in range(m):
        for j in range(n):
            D[i, j] += c * X[i, j]


@njit(cache=True)
def _loop(a, v, Mv, Cv, Kv, fv, n_u, Mb, Cb, Kb, B, elem, N, r, z0, zd0):
    """``Mv, Cv, Kv``: the vehicle matrices' blocks ``(uu, uw, wu, ww, wheel rows)``, contiguous."""
    n_t, n_w = elem.shape
    n_q = Mb.shape[0]
    Muu, Muw, Mwu, Mww, Mw = Mv
    Cuu, Cuw, Cwu, Cww, Cw = Cv
    Kuu, Kuw, Kwu, Kww, Kw = Kv
    n_v = Mw.shape[1]
    n = n_u + n_q
    # every array is written before it is read: np.empty only (np.zeros would compile on its own)
    Z = np.empty((n_t, n))
    Zd = np.empty((n_t, n))
    Zdd = np.empty((n_t, n))
    U = np.empty((n_t, n_v))
    Udd = np.empty((n_t, n_v))
    LAM = np.empty((n_t, n_w))
    for i in range(n):
        Z[0, i] = z0[i]
        Zd[0, i] = zd0[i]
    W = np.empty((n_q, n_w))
    W1 = np.empty((n_q, n_w))
    W2 = np.empty((n_q, n_w))
    WT, W1T, W2T = np.empty((n_w, n_q)), np.empty((n_w, n_q)), np.empty((n_w, n_q))
    r0, r1, r2 = np.empty(n_w), np.empty(n_w), np.empty(n_w)
    M = np.empty((n, n))
    C = np.empty((n, n))
    K = np.empty((n, n))
    F = np.empty(n)
    Mur, Cur, Kur = M[:n_u, n_u:], C[:n_u, n_u:], K[:n_u, n_u:]     # upper rows, bridge columns
    Mll, Cll, Kll = M[n_u:, :n_u], C[n_u:, :n_u], K[n_u:, :n_u]     # bridge rows, upper columns
    Mlr, Clr, Klr = M[n_u:, n_u:], C[n_u:, n_u:], K[n_u:, n_u:]     # bridge rows, bridge columns
    _put(M[:n_u, :n_u], Muu)   # the upper-vehicle blocks are constant
    _put(C[:n_u, :n_u], Cuu)
    _put(K[:n_u, :n_u], Kuu)
    # products formed by BLAS and summed in the order of the module docstring's expressions
    P = np.empty((n_u, n_q))
    S = np.empty((n_q, n_u))
    X = np.empty((n_w, n_q))
    R = np.empty((n_q, n_q))
    e1, e2, e3 = np.empty(n_u), np.empty(n_u), np.empty(n_u)
    g1, g2, g3 = np.empty(n_w), np.empty(n_w), np.empty(n_w)
    h = np.empty(n_q)
    q, qd, qdd = np.empty(n_q), np.empty(n_q), np.empty(n_q)
    uw, vw, aw = np.empty(n_w), np.empty(n_w), np.empty(n_w)
    ud = np.empty(n_v)
    l1, l2, l3 = np.empty(n_w), np.empty(n_w), np.empty(n_w)
    vv = v * v
    for k in range(n_t):
        fill_rows(B, elem[k], N[k], W, W1, W2)
        for j in range(n_q):
            for m in range(n_w):
                WT[m, j] = W[j, m]
                W1T[m, j] = W1[j, m]
                W2T[m, j] = W2[j, m]
        for m in range(n_w):
            r0[m] = r[k, m, 0]
            r1[m] = r[k, m, 1]
            r2[m] = r[k, m, 2]
        # upper rows, bridge columns
        np.dot(Muw, WT, P)
        _put(Mur, P)
        np.dot(Cuw, WT, P)
        _put(Cur, P)
        np.dot(Muw, W1T, P)
        _add(Cur, 2 * v, P)
        np.dot(Kuw, WT, P)
        _put(Kur, P)
        np.dot(Cuw, W1T, P)
        _add(Kur, v, P)
        np.dot(Muw, W2T, P)
        _add(Kur, vv, P)
        # bridge rows, upper columns
        np.dot(W, Mwu, S)
        _put(Mll, S)
        np.dot(W, Cwu, S)
        _put(Cll, S)
        np.dot(W, Kwu, S)
        _put(Kll, S)
        # bridge rows, bridge columns
        _put(Mlr, Mb)
        np.dot(Mww, WT, X)
        np.dot(W, X, R)
        _add(Mlr, 1.0, R)
        _put(Clr, Cb)
        np.dot(Cww, WT, X)
        np.dot(W, X, R)
        _add(Clr, 1.0, R)
        np.dot(Mww, W1T, X)
        np.dot(W, X, R)
        _add(Clr, 2 * v, R)
        _put(Klr, Kb)
        np.dot(Kww, WT, X)
        np.dot(W, X, R)
        _add(Klr, 1.0, R)
        np.dot(Cww, W1T, X)
        np.dot(W, X, R)
        _add(Klr, v, R)
        np.dot(Mww, W2T, X)
        np.dot(W, X, R)
        _add(Klr, vv, R)
        # load
        np.dot(Muw, r2, e1)
        np.dot(Cuw, r1, e2)
        np.dot(Kuw, r0, e3)
        for i in range(n_u):
            F[i] = fv[i] - vv * e1[i] - v * e2[i] - e3[i]
        np.dot(Mww, r2, g1)
        np.dot(Cww, r1, g2)
        np.dot(Kww, r0, g3)
        for m in range(n_w):
            g1[m] = fv[n_u + m] - vv * g1[m] - v * g2[m] - g3[m]
        np.dot(W, g1, h)
        for i in range(n_q):
            F[n_u + i] = h[i]
        if k == 0:
            acc0 = initial_acceleration(M, C, K, F, Z[0], Zd[0])
            for i in range(n):
                Zdd[0, i] = acc0[i]
        else:
            z_new, zd_new, zdd_new = step_varying(a, M, C, K, F, Z[k - 1], Zd[k - 1], Zdd[k - 1])
            for i in range(n):
                Z[k, i] = z_new[i]
                Zd[k, i] = zd_new[i]
                Zdd[k, i] = zdd_new[i]
        # the wheels follow the bridge and the profile; their equations give the contact force
        for j in range(n_q):
            q[j] = Z[k, n_u + j]
            qd[j] = Zd[k, n_u + j]
            qdd[j] = Zdd[k, n_u + j]
        wheel_state(W, W1, W2, q, qd, qdd, r, k, v, uw, vw, aw)
        for i in range(n_u):
            U[k, i] = Z[k, i]
            Udd[k, i] = Zdd[k, i]
            ud[i] = Zd[k, i]
        for m in range(n_w):
            U[k, n_u + m] = uw[m]
            Udd[k, n_u + m] = aw[m]
            ud[n_u + m] = vw[m]
        np.dot(Mw, Udd[k], l1)
        np.dot(Cw, ud, l2)
        np.dot(Kw, U[k], l3)
        for m in range(n_w):
            LAM[k, m] = fv[n_u + m] - (l1[m] + l2[m] + l3[m])
    return Z, Zdd, U, Udd, LAM


# the compiled functions ``solve`` runs (inlined helpers are compiled into them), for callers that
# check whether they are compiled or cached
KERNELS = (_loop, _put, _add, fill_rows, wheel_state) + STEP_KERNELS


def _blocks(A: np.ndarray, n_u: int) -> tuple[np.ndarray, ...]:
    """Contiguous ``(uu, uw, wu, ww, wheel rows)`` partitions of a vehicle matrix (BLAS operands)."""
    parts = (np.s_[:n_u, :n_u], np.s_[:n_u, n_u:], np.s_[n_u:, :n_u], np.s_[n_u:, n_u:], np.s_[n_u:])
    return tuple(np.ascontiguousarray(A[p], dtype=float) for p in parts)


def solve(system) -> Histories:
    """Solve the coupled vehicle–bridge system monolithically."""
    veh, br, geo = system.vehicle, system.bridge, system.geo
    n_u = system.n_up
    z0 = np.concatenate([system.u0[:n_u], np.zeros(br.n_q)])
    zd0 = np.concatenate([system.v0[:n_u], np.zeros(br.n_q)])
    Z, Zdd, U, Udd, LAM = _loop(system.newmark, float(system.speed), _blocks(veh.M, n_u),
                                _blocks(veh.C, n_u), _blocks(veh.K, n_u), system.load, int(n_u),
                                br.M, br.C, br.K, br.B, geo.elem, geo.N, geo.r, z0, zd0)
    gap = np.zeros_like(LAM)     # the wheels are placed on the constraint
    return Histories(Z[:, n_u:].copy(), Zdd[:, n_u:].copy(), U, Udd, LAM, gap)
