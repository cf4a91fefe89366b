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

from ..contact import fill_rows
from ..newmark import advance, effective_matrix, effective_rhs
from . import Histories


@njit(cache=True)
def _blocks(A, n_u):
    """Contiguous upper/wheel partitions of a vehicle matrix (split once, not per step)."""
    return (np.ascontiguousarray(A[:n_u, :n_u]), np.ascontiguousarray(A[:n_u, n_u:]),
            np.ascontiguousarray(A[n_u:, :n_u]), np.ascontiguousarray(A[n_u:, n_u:]))


@njit(cache=True)
def _matrices(v, Mblk, Cblk, Kblk, fv, n_u, Mb, Cb, Kb, W, W1, W2, rk):
    n_q = Mb.shape[0]
    n = n_u + n_q
    Muu, Muw, Mwu, Mww = Mblk
    Cuu, Cuw, Cwu, Cww = Cblk
    Kuu, Kuw, Kwu, Kww = Kblk
    WT, W1T, W2T = W.T.copy(), W1.T.copy(), W2.T.copy()
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    F = np.zeros(n)
    r0, r1, r2 = rk[:, 0].copy(), rk[:, 1].copy(), rk[:, 2].copy()
    fu, fw = fv[:n_u].copy(), fv[n_u:].copy()
    M[:n_u, :n_u] = Muu
    C[:n_u, :n_u] = Cuu
    K[:n_u, :n_u] = Kuu
    M[:n_u, n_u:] = Muw @ WT
    C[:n_u, n_u:] = Cuw @ WT + 2 * v * (Muw @ W1T)
    K[:n_u, n_u:] = Kuw @ WT + v * (Cuw @ W1T) + v * v * (Muw @ W2T)
    M[n_u:, :n_u] = W @ Mwu
    C[n_u:, :n_u] = W @ Cwu
    K[n_u:, :n_u] = W @ Kwu
    M[n_u:, n_u:] = Mb + W @ (Mww @ WT)
    C[n_u:, n_u:] = Cb + W @ (Cww @ WT) + 2 * v * (W @ (Mww @ W1T))
    K[n_u:, n_u:] = Kb + W @ (Kww @ WT) + v * (W @ (Cww @ W1T)) + v * v * (W @ (Mww @ W2T))
    F[:n_u] = fu - v * v * (Muw @ r2) - v * (Cuw @ r1) - Kuw @ r0
    F[n_u:] = W @ (fw - v * v * (Mww @ r2) - v * (Cww @ r1) - Kww @ r0)
    return M, C, K, F


@njit(cache=True)
def _loop(a, v, Mv, Cv, Kv, fv, n_u, Mb, Cb, Kb, B, elem, N, r, z0, zd0):
    n_t, n_w = elem.shape
    n_q = Mb.shape[0]
    n_v = Mv.shape[0]
    n = n_u + n_q
    Z = np.zeros((n_t, n))
    Zd = np.zeros((n_t, n))
    Zdd = np.zeros((n_t, n))
    U = np.empty((n_t, n_v))
    Udd = np.empty((n_t, n_v))
    LAM = np.empty((n_t, n_w))
    GAP = np.empty((n_t, n_w))
    W = np.zeros((n_q, n_w))
    W1 = np.zeros((n_q, n_w))
    W2 = np.zeros((n_q, n_w))
    Z[0], Zd[0] = z0, zd0
    Mblk, Cblk, Kblk = _blocks(Mv, n_u), _blocks(Cv, n_u), _blocks(Kv, n_u)
    Mw, Cw, Kw = np.ascontiguousarray(Mv[n_u:]), np.ascontiguousarray(Cv[n_u:]), np.ascontiguousarray(Kv[n_u:])
    for k in range(n_t):
        fill_rows(B, elem[k], N[k], W, W1, W2)
        M, C, K, F = _matrices(v, Mblk, Cblk, Kblk, fv, n_u, Mb, Cb, Kb, W, W1, W2, r[k])
        if k == 0:
            Zdd[0] = np.linalg.solve(M, F - C @ Zd[0] - K @ Z[0])
        else:
            Keff = effective_matrix(a, M, C, K)
            rhs = F + effective_rhs(a, M, C, Z[k - 1], Zd[k - 1], Zdd[k - 1])
            z_new = np.linalg.solve(Keff, rhs)
            Zd[k], Zdd[k] = advance(a, z_new, Z[k - 1], Zd[k - 1], Zdd[k - 1])
            Z[k] = z_new
        q, qd, qdd = Z[k, n_u:].copy(), Zd[k, n_u:].copy(), Zdd[k, n_u:].copy()
        uw = W.T @ q + r[k, :, 0]
        vw = W.T @ qd + v * (W1.T @ q) + v * r[k, :, 1]
        aw = W.T @ qdd + 2 * v * (W1.T @ qd) + v * v * (W2.T @ q) + v * v * r[k, :, 2]
        U[k, :n_u] = Z[k, :n_u]
        U[k, n_u:] = uw
        Udd[k, :n_u] = Zdd[k, :n_u]
        Udd[k, n_u:] = aw
        ud = np.empty(n_v)
        ud[:n_u] = Zd[k, :n_u]
        ud[n_u:] = vw
        LAM[k] = fv[n_u:] - (Mw @ Udd[k] + Cw @ ud + Kw @ U[k])
        GAP[k] = uw - W.T @ q - r[k, :, 0]
    return Z[:, n_u:].copy(), Zdd[:, n_u:].copy(), U, Udd, LAM, GAP


def solve(system) -> Histories:
    """Solve the coupled vehicle–bridge system monolithically."""
    veh, br, geo = system.vehicle, system.bridge, system.geo
    n_u = system.n_up
    z0 = np.concatenate([system.u0[:n_u], np.zeros(br.n_q)])
    zd0 = np.concatenate([system.v0[:n_u], np.zeros(br.n_q)])
    Q, Qdd, U, Udd, LAM, GAP = _loop(system.newmark, system.speed, veh.M, veh.C, veh.K, system.load, n_u,
                                     br.M, br.C, br.K, br.B, geo.elem, geo.N, geo.r, z0, zd0)
    return Histories(Q, Qdd, U, Udd, LAM, GAP)
