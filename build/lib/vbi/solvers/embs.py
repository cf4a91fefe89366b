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
from ..newmark import advance, effective_matrix, effective_rhs
from . import Histories
from .moving_load import driven_vehicle


@njit(cache=True)
def _loop(a, v, Mb, Cb, Kb, Mbinv, Mwwinv, Cww, P, B, elem, N, r):
    n_t, n_w = elem.shape
    n_q = Mb.shape[0]
    Q = np.zeros((n_t, n_q))
    Qd = np.zeros((n_t, n_q))
    Qdd = np.zeros((n_t, n_q))
    W = np.zeros((n_q, n_w))
    W1 = np.zeros((n_q, n_w))
    W2 = np.zeros((n_q, n_w))
    Dw = Mwwinv @ Cww
    MbinvC = Mbinv @ Cb
    MbinvK = Mbinv @ Kb
    for k in range(n_t):
        fill_rows(B, elem[k], N[k], W, W1, W2)
        WT = W.T.copy()
        Ga = np.linalg.inv(Mwwinv + WT @ Mbinv @ W)
        WGa = W @ Ga
        CE = WGa @ (Dw @ WT) + 2 * v * (WGa @ W1.T) - WGa @ (WT @ MbinvC)
        KE = v * (WGa @ (Dw @ W1.T)) + v * v * (WGa @ W2.T) - WGa @ (WT @ MbinvK)
        Fs = W @ P
        rk1 = r[k, :, 1].copy()
        rk2 = r[k, :, 2].copy()
        F = Fs - WGa @ (WT @ (Mbinv @ Fs)) - WGa @ (v * (Dw @ rk1) + v * v * rk2)
        C = Cb + CE
        K = Kb + KE
        if k == 0:
            Qdd[0] = np.linalg.solve(Mb, F)
        else:
            Keff = effective_matrix(a, Mb, C, K)
            rhs = F + effective_rhs(a, Mb, C, Q[k - 1], Qd[k - 1], Qdd[k - 1])
            q_new = np.linalg.solve(Keff, rhs)
            Qd[k], Qdd[k] = advance(a, q_new, Q[k - 1], Qd[k - 1], Qdd[k - 1])
            Q[k] = q_new
    return Q, Qd, Qdd


def solve(system) -> Histories:
    """Solve the bridge with the EMBS terms, then drive the vehicle with the bridge motion."""
    veh, br, geo = system.vehicle, system.bridge, system.geo
    w = veh.contact_dofs
    Mww = veh.M[np.ix_(w, w)]
    if np.any(np.diag(Mww) <= 0):
        raise ValueError("solver.name = 'embs' needs a positive wheel mass on every contact DOF "
                         "(vehicle.wheel_mass > 0)")
    Q, Qd, Qdd = _loop(system.newmark, system.speed, br.M, br.C, br.K, np.linalg.inv(br.M),
                       np.linalg.inv(Mww), np.ascontiguousarray(veh.C[np.ix_(w, w)]),
                       system.static_loads, br.B, geo.elem, geo.N, geo.r)
    U, Udd, LAM, GAP = driven_vehicle(system, Q, Qd, Qdd)
    return Histories(Q, Qdd, U, Udd, LAM, GAP)


def check(parts) -> None:
    """EMBS needs a wheel mass on every contact DOF (its contact mass is ``Mww^-1 + ...``)."""
    veh = parts.vehicle
    if veh.n_dofs and np.any(veh.wheel_mass <= 0):
        from ..validate import ConfigError

        raise ConfigError("solver.name = 'embs': needs vehicle wheel masses > 0")
