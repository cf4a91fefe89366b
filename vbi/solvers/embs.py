"""Extended Modified Bridge System (thesis Section 3.3, Eqs. 3.68-3.74), dimensional form.

The bridge is solved alone:

    Mb q'' + (Cb + C_E) q' + (Kb + K_E) q = W P + F_E

with the contact mass ``Ga = G^-1``, ``G = Mww^-1 + W^T Mb^-1 W`` (Eq. 3.45) and

    C_E = W Ga Mww^-1 Cww W^T + 2 v W Ga W'^T - W Ga W^T Mb^-1 Cb
    K_E = v W Ga Mww^-1 Cww W'^T + v^2 W Ga W''^T - W Ga W^T Mb^-1 Kb
    F_E = -W Ga W^T Mb^-1 W P - W Ga (v Mww^-1 Cww r' + v^2 r'')

(P = static wheel loads).  These are the exact contact-force terms of Eq. (3.47) up to first
order in the frequency ratio: the primary-suspension *stiffness* terms (stiffness ratio K) and
the upper-vehicle response are dropped.  The vehicle is then driven by the bridge motion under
its wheels.  EMBS is an approximation: its error against ``coupled`` is reported in the README.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..contact import fill_rows
from ..newmark import (
    LOOP_MATH,
    lu_solve_into,
    matmul_into,
    matvec_into,
    plus_product_into,
    start_histories,
    varying_row_into,
    varying_work,
)
from ..validate import ConfigError
from . import Histories, moving_load, rigid_only
from .moving_load import driven_vehicle


@njit(cache=True, fastmath=LOOP_MATH)
def _loop(a, v, Mb, Cb, Kb, Mbinv, Mwwinv, Cww, P, B, elem, N, r, q0):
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
    G = np.empty((n_w, n_w))
    Ga = np.empty((n_w, n_w))
    WGa = np.empty((n_q, n_w))
    C = np.empty((n_q, n_q))
    K = np.empty((n_q, n_q))
    Fs, f1, f3, F = np.empty(n_q), np.empty(n_q), np.empty(n_q), np.empty(n_q)
    f2, g1, g2 = np.empty(n_w), np.empty(n_w), np.empty(n_w)
    work = varying_work(n_q)
    vv = v * v
    for k in range(n_t):
        fill_rows(B, elem[k], N[k], W, W1, W2)
        for j in range(n_q):
            for m in range(n_w):
                WT[m, j] = W[j, m]
                W1T[m, j] = W1[j, m]
                W2T[m, j] = W2[j, m]
        # contact mass Ga = (Mww^-1 + W^T Mb^-1 W)^-1
        matmul_into(WT, Mbinv, X1)
        matmul_into(X1, W, G)
        for m in range(n_w):
            for l in range(n_w):
                G[m, l] = Mwwinv[m, l] + G[m, l]
                Ga[m, l] = 1.0 if m == l else 0.0
        lu_solve_into(G, Ga)
        matmul_into(W, Ga, WGa)
        # C = Cb + W Ga (Mww^-1 Cww W^T + 2 v W'^T - W^T Mb^-1 Cb)
        matmul_into(Dw, WT, X1)
        matmul_into(WT, MbinvC, X2)
        for m in range(n_w):
            for j in range(n_q):
                X1[m, j] += 2 * v * W1T[m, j] - X2[m, j]
        plus_product_into(Cb, WGa, X1, C)
        # K = Kb + W Ga (v Mww^-1 Cww W'^T + v^2 W''^T - W^T Mb^-1 Kb)
        matmul_into(Dw, W1T, X1)
        matmul_into(WT, MbinvK, X2)
        for m in range(n_w):
            for j in range(n_q):
                X1[m, j] = v * X1[m, j] + vv * W2T[m, j] - X2[m, j]
        plus_product_into(Kb, WGa, X1, K)
        # F = W P - W Ga (W^T Mb^-1 W P + v Mww^-1 Cww r' + v^2 r'')
        matvec_into(W, P, Fs)
        matvec_into(Mbinv, Fs, f1)
        matvec_into(WT, f1, f2)
        for m in range(n_w):
            g1[m] = r[k, m, 1]
        matvec_into(Dw, g1, g2)
        for m in range(n_w):
            f2[m] += v * g2[m] + vv * r[k, m, 2]
        matvec_into(WGa, f2, f3)
        for i in range(n_q):
            F[i] = Fs[i] - f3[i]
        varying_row_into(a, Mb, C, K, F, Q, Qd, Qdd, k, work)
    return Q, Qd, Qdd


# the compiled functions ``solve`` runs (inlined helpers are compiled into them), for callers that
# check whether they are compiled or cached
KERNELS = tuple(dict.fromkeys((_loop, fill_rows, start_histories, varying_work) + moving_load.KERNELS))


def solve(system) -> Histories:
    """Solve the bridge with the EMBS terms, then drive the vehicle with the bridge motion."""
    veh, br, geo = system.vehicle, system.bridge, system.geo
    w = veh.contact_dofs
    Mww = veh.M[np.ix_(w, w)]
    if np.any(np.diag(Mww) <= 0):
        raise ValueError("solver.name = 'embs' needs a positive wheel mass on every contact DOF "
                         "(vehicle.wheel_mass > 0)")
    Q, Qd, Qdd = _loop(system.newmark, float(system.speed), br.M, br.C, br.K, np.linalg.inv(br.M),
                       np.linalg.inv(Mww), np.ascontiguousarray(veh.C[np.ix_(w, w)]),
                       system.static_loads, br.B, geo.elem, geo.N, geo.r, np.zeros(br.n_q))
    U, Udd, LAM, GAP = driven_vehicle(system, Q, Qd, Qdd)
    return Histories(Q, Qdd, U, Udd, LAM, GAP)


def check(parts) -> None:
    """EMBS needs a wheel mass on every contact DOF (its contact mass is ``Mww^-1 + ...``) and
    rigid contact (its terms come from eliminating the wheels through the constraint)."""
    veh = parts.vehicle
    rigid_only(parts, "embs")
    if parts.acceleration:
        raise ConfigError(f"solver.name = 'embs' assumes a constant speed (acceleration = {parts.acceleration:g} "
                          "m/s²); use solver=coupled, lagrange or moving_load")
    if veh.n_dofs and np.any(veh.wheel_mass <= 0):
        raise ConfigError("solver.name = 'embs': needs vehicle wheel masses > 0")
