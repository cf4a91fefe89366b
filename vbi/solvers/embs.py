"""Extended Modified Bridge System (thesis Section 3.3, Eqs. 3.68-3.74), dimensional form.

The bridge is solved alone:

    Mb q'' + (Cb + C_E) q' + (Kb + K_E) q = W P + F_E

with the contact mass ``Ga = G^-1``, ``G = Mww^-1 + W^T Mb^-1 W`` (Eq. 3.45) and

    C_E = W Ga Mww^-1 Cww W^T + 2 v W Ga W'^T - W Ga W^T Mb^-1 Cb
    K_E = v W Ga Mww^-1 Cww W'^T + v^2 W Ga W''^T - W Ga W^T Mb^-1 Kb
    F_E = -W Ga W^T Mb^-1 W P - W Ga (v Mww^-1 Cww r' + v^2 r'')

(P = static wheel loads).  These are the exact contact-force terms of Eq. (3.47) up to first
order in the frequency ratio: the primary-suspension *stiffness* terms (stiffness ratio K) and
the upper-vehicle response are dropped.  A wheel off the bridge is a zero column of ``W``: when
the wheels' mass and damping matrices are diagonal it drops out of ``Ga`` and of every term, so
each step forms them for the wheels on the bridge only (a train's cars off it add nothing to
the bridge's step).  The vehicle is then driven by the bridge motion under its wheels.  EMBS is
an approximation: its error against ``coupled`` is reported in the README.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..contact import fill_rows, wheels_on_bridge
from ..newmark import (
    LOOP_MATH,
    lu_solve_into,
    matmul_into,
    matvec_into,
    start_histories,
    varying_row_into,
    varying_work,
)
from ..validate import ConfigError
from . import Histories, is_diagonal, moving_load
from .moving_load import driven_vehicle


@njit(cache=True, fastmath=LOOP_MATH)
def _loop(a, v, Mb, Cb, Kb, Mbinv, Mwwinv, Cww, P, B, elem, N, start, r, q0, decoupled):
    """``decoupled``: the wheels' mass and damping matrices are diagonal, so a wheel off the bridge
    (a zero column of W) drops out of the contact mass and only the wheels on it are formed."""
    n_t, n_w = elem.shape
    n_q = Mb.shape[0]
    Q, Qd, Qdd = start_histories(n_t, q0, q0, q0)    # from rest; row 0's acceleration is solved at k = 0
    W = np.empty((n_q, n_w))
    W1 = np.empty((n_q, n_w))
    W2 = np.empty((n_q, n_w))
    Dw = np.empty((n_w, n_w))
    MbinvC = np.empty((n_q, n_q))
    MbinvK = np.empty((n_q, n_q))
    matmul_into(Mwwinv, Cww, Dw)
    matmul_into(Mbinv, Cb, MbinvC)
    matmul_into(Mbinv, Kb, MbinvK)
    WT, W1T, W2T = np.empty((n_w, n_q)), np.empty((n_w, n_q)), np.empty((n_w, n_q))
    X1, X2 = np.empty((n_w, n_q)), np.empty((n_w, n_q))
    Y1, Y2 = np.empty((n_w, n_q)), np.empty((n_w, n_q))
    G = np.empty((n_w, n_w))
    Ga = np.empty((n_w, n_w))
    WGa = np.empty((n_q, n_w))
    C = np.empty((n_q, n_q))
    K = np.empty((n_q, n_q))
    Fs, f1, F = np.empty(n_q), np.empty(n_q), np.empty(n_q)
    f2 = np.empty(n_w)
    sel = np.arange(n_w)
    work = varying_work(n_q)
    vv = v * v
    for k in range(n_t):
        fill_rows(B, elem[k], N, start[k], W, W1, W2)
        # the wheels that enter the contact mass: those on the bridge (all of them when coupled)
        n = wheels_on_bridge(elem, k, sel) if decoupled else n_w
        for c in range(n):
            m = sel[c]
            for j in range(n_q):
                WT[c, j] = W[j, m]
                W1T[c, j] = W1[j, m]
                W2T[c, j] = W2[j, m]
        # contact mass Ga = (Mww^-1 + W^T Mb^-1 W)^-1 of the selected wheels (the products with
        # W^T on the left skip its zeros: a full FE bridge has four non-zero entries per wheel)
        matmul_into(WT[:n], Mbinv, X1[:n])
        for c in range(n):
            for d in range(n):
                s = Mwwinv[sel[c], sel[d]]
                for j in range(n_q):
                    s += X1[c, j] * WT[d, j]
                G[c, d] = s
                Ga[c, d] = 1.0 if c == d else 0.0
        lu_solve_into(G[:n, :n], Ga[:n, :n])
        for i in range(n_q):
            for d in range(n):
                s = 0.0
                for c in range(n):
                    s += WT[c, i] * Ga[c, d]
                WGa[i, d] = s
        # C = Cb + W Ga (Mww^-1 Cww W^T + 2 v W'^T - W^T Mb^-1 Cb)
        # K = Kb + W Ga (v Mww^-1 Cww W'^T + v^2 W''^T - W^T Mb^-1 Kb)
        matmul_into(WT[:n], MbinvC, Y1[:n])
        matmul_into(WT[:n], MbinvK, Y2[:n])
        for c in range(n):
            for j in range(n_q):
                x1 = 0.0
                x2 = 0.0
                for d in range(n):
                    g = Dw[sel[c], sel[d]]
                    x1 += g * WT[d, j]
                    x2 += g * W1T[d, j]
                X1[c, j] = x1 + 2 * v * W1T[c, j] - Y1[c, j]
                X2[c, j] = v * x2 + vv * W2T[c, j] - Y2[c, j]
        for i in range(n_q):
            for j in range(n_q):
                C[i, j] = Cb[i, j]
                K[i, j] = Kb[i, j]
            for c in range(n):
                g = WGa[i, c]
                if g != 0.0:          # the rows of the DOFs under no wheel (a full FE bridge)
                    for j in range(n_q):
                        C[i, j] += g * X1[c, j]
                        K[i, j] += g * X2[c, j]
        # F = W P - W Ga (W^T Mb^-1 W P + v Mww^-1 Cww r' + v^2 r'')
        matvec_into(W, P, Fs)
        matvec_into(Mbinv, Fs, f1)
        for c in range(n):
            m = sel[c]
            s = vv * r[k, m, 2]
            for j in range(n_q):
                s += WT[c, j] * f1[j]
            for d in range(n):
                s += v * Dw[m, sel[d]] * r[k, sel[d], 1]
            f2[c] = s
        for i in range(n_q):
            s = 0.0
            for c in range(n):
                s += WGa[i, c] * f2[c]
            F[i] = Fs[i] - s
        varying_row_into(a, Mb, C, K, F, Q, Qd, Qdd, k, work)
    return Q, Qd, Qdd


# the compiled functions ``solve`` runs (inlined helpers are compiled into them), for callers that
# check whether they are compiled or cached
KERNELS = tuple(dict.fromkeys((_loop, fill_rows, start_histories, varying_work) + moving_load.KERNELS))
CONTACT_LAWS = ("rigid",)
ORDER = 2.0
TOLERANCE = 0.15          # first order in the frequency ratio: 10.4 % on the body acceleration of the test case


def solve(system) -> Histories:
    """Solve the bridge with the EMBS terms, then drive the vehicle with the bridge motion."""
    veh, br, geo = system.vehicle, system.bridge, system.geo
    w = veh.contact_dofs
    Mww = veh.M[np.ix_(w, w)]
    if np.any(np.diag(Mww) <= 0):
        raise ValueError("solver.name = 'embs' needs a positive wheel mass on every contact DOF "
                         "(vehicle.wheel_mass > 0)")
    Cww = np.ascontiguousarray(veh.C[np.ix_(w, w)])
    decoupled = is_diagonal(Mww) and is_diagonal(Cww)
    Q, Qd, Qdd = _loop(system.newmark, float(system.speed), br.M, br.C, br.K, np.linalg.inv(br.M),
                       np.linalg.inv(Mww), Cww, system.static_loads, br.B, geo.elem, geo.N, geo.start, geo.r,
                       np.zeros(br.n_q), decoupled)
    U, Udd, LAM, GAP = driven_vehicle(system, Q, Qd, Qdd)
    return Histories(Q, Qdd, U, Udd, LAM, GAP)


def check(parts) -> None:
    """EMBS needs a wheel mass on every contact DOF (its contact mass is ``Mww^-1 + ...``) and
    rigid contact (its terms come from eliminating the wheels through the constraint)."""
    veh = parts.vehicle
    if parts.acceleration:
        raise ConfigError(f"solver.name = 'embs' assumes a constant speed (acceleration = {parts.acceleration:g} "
                          "m/s²); use solver=coupled, lagrange or moving_load")
    if veh.n_dofs and np.any(veh.wheel_mass <= 0):
        raise ConfigError("solver.name = 'embs': needs vehicle wheel masses > 0")
