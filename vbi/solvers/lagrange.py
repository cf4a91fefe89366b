"""Localized Lagrange multipliers (thesis Section 3.2), with the constraint imposed on
*displacements* at every step.

Vehicle:  Kv_bar u_v = Fv_bar - S lam        (S selects the contact DOFs)
Bridge:   Kb_bar q   = Fb_bar + W(t) lam
Contact:  S^T u_v - W(t)^T q = r(t)

``Kv_bar = a0 Mv + a1 Cv + Kv`` and ``Kb_bar`` are constant and inverted once.  Per step the
uncoupled predictions are formed, the (n_w x n_w) interface system

    (S^T Kv_bar^-1 S + W^T Kb_bar^-1 W) lam = S^T u_v~ - W^T q~ - r

gives the contact forces, and both subsystems are corrected.  Imposing the constraint on
displacements (not accelerations, as the thesis's Eq. 3.12-3.13 do) is what keeps the gap at
round-off for the whole run instead of drifting.

After each step the wheels' velocity and acceleration are projected onto the differentiated
constraint (``u_w' = W^T q' + v W'^T q + v r'`` and likewise for ``u_w''``).  Without this the
trapezoidal rule leaves an undamped (-1)^n parasitic mode in the constrained DOFs, and with
several heavy wheelsets on a fine FE bridge the moving constraints pump it into an instability.
The projection touches only the wheel DOFs and does not affect the displacement constraint.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..contact import fill_rows
from ..newmark import advance, effective_rhs
from . import Histories


@njit(cache=True)
def _loop(a, v, Mv, Cv, Kv, Kvinv, KvinvS, Av, wdofs, fv, Mb, Cb, Kbinv, B, elem, N, r,
          u0, v0, acc0, qdd0, lam0):
    n_t, n_w = elem.shape
    n_v = Mv.shape[0]
    n_q = Mb.shape[0]
    U = np.empty((n_t, n_v))
    Ud = np.empty((n_t, n_v))
    Udd = np.empty((n_t, n_v))
    Q = np.zeros((n_t, n_q))
    Qd = np.zeros((n_t, n_q))
    Qdd = np.zeros((n_t, n_q))
    LAM = np.empty((n_t, n_w))
    GAP = np.zeros((n_t, n_w))
    U[0], Ud[0], Udd[0], Qdd[0], LAM[0] = u0, v0, acc0, qdd0, lam0
    W = np.zeros((n_q, n_w))
    W1 = np.zeros((n_q, n_w))
    W2 = np.zeros((n_q, n_w))
    for k in range(n_t - 1):
        uv_t = Kvinv @ (fv + effective_rhs(a, Mv, Cv, U[k], Ud[k], Udd[k]))
        q_t = Kbinv @ effective_rhs(a, Mb, Cb, Q[k], Qd[k], Qdd[k])
        fill_rows(B, elem[k + 1], N[k + 1], W, W1, W2)
        Y = Kbinv @ W
        A = Av + W.T @ Y
        rhs = uv_t[wdofs] - W.T @ q_t - r[k + 1, :, 0]
        lam = np.linalg.solve(A, rhs)
        u_new = uv_t - KvinvS @ lam
        q_new = q_t + Y @ lam
        Ud[k + 1], Udd[k + 1] = advance(a, u_new, U[k], Ud[k], Udd[k])
        Qd[k + 1], Qdd[k + 1] = advance(a, q_new, Q[k], Qd[k], Qdd[k])
        # project the wheel velocity and acceleration onto the constraint (see module docstring)
        Ud[k + 1, wdofs] = W.T @ Qd[k + 1] + v * (W1.T @ q_new) + v * r[k + 1, :, 1]
        Udd[k + 1, wdofs] = (W.T @ Qdd[k + 1] + 2 * v * (W1.T @ Qd[k + 1]) + v * v * (W2.T @ q_new)
                             + v * v * r[k + 1, :, 2])
        U[k + 1] = u_new
        Q[k + 1] = q_new
        # report the contact force from the wheel equations with the projected kinematics: the
        # multiplier itself carries the index-3 step-to-step noise of the trapezoidal rule
        LAM[k + 1] = fv[wdofs] - (Mv[wdofs] @ Udd[k + 1] + Cv[wdofs] @ Ud[k + 1] + Kv[wdofs] @ u_new)
        GAP[k + 1] = u_new[wdofs] - W.T @ q_new - r[k + 1, :, 0]
    return Q, Qdd, U, Udd, LAM, GAP


def solve(system) -> Histories:
    """Solve the interaction with localized Lagrange multipliers."""
    a = system.newmark
    veh, br, geo = system.vehicle, system.bridge, system.geo
    Mv, Cv, Kv = veh.M, veh.C, veh.K
    w = veh.contact_dofs
    Kvinv = np.linalg.inv(a[0] * Mv + a[1] * Cv + Kv)
    KvinvS = np.ascontiguousarray(Kvinv[:, w])
    Av = np.ascontiguousarray(Kvinv[np.ix_(w, w)])
    Kbinv = np.linalg.inv(a[0] * br.M + a[1] * br.C + br.K)
    lam0 = system.load[w] - (veh.M[w] @ system.a0 + veh.C[w] @ system.v0 + veh.K[w] @ system.u0)
    W0 = np.array([br.W(x) if e >= 0 else np.zeros(br.n_q) for x, e in zip(geo.x[0], geo.elem[0])]).T
    qdd0 = np.linalg.solve(br.M, W0 @ lam0)
    Q, Qdd, U, Udd, LAM, GAP = _loop(a, system.speed, Mv, Cv, Kv, Kvinv, KvinvS, Av, w, system.load, br.M, br.C, Kbinv,
                                     br.B, geo.elem, geo.N, geo.r, system.u0, system.v0, system.a0,
                                     qdd0, lam0)
    return Histories(Q, Qdd, U, Udd, LAM, GAP)
