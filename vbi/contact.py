"""Wheel–bridge contact kinematics.

Wheel i is at ``x_i(t) = v t - d_i`` (thesis Eq. 2.3).  On the bridge (``0 <= x_i <= L``) its
contact row is ``W^b(x_i) = N(x_i) B[e]`` with the Hermite functions N of the element e under
the wheel; ``W'`` and ``W''`` are the x-derivatives, so that ``d/dt W = v W'`` and
``d^2/dt^2 W = v^2 W''`` (Eq. 3.9).  Off the bridge the row is zero and the wheel follows the
rigid ground plus the irregularity.  The rigid-contact constraint is

    u_wheel = W^b(x)^T q + r(x)        (all positive downward)

and the contact gap reported in the results is ``u_wheel - (W^b(x)^T q + r(x))``.

:func:`fill_rows` forms the rows at one step and :func:`wheel_state` the wheel displacement,
velocity and acceleration the constraint implies; every solver uses these two compiled helpers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class ContactGeometry:
    """Per-time-step, per-wheel contact data tabulated before the time loop."""

    x: np.ndarray      # (n_t, n_w) wheel positions [m]
    elem: np.ndarray   # (n_t, n_w) element under each wheel, -1 off the bridge
    N: np.ndarray      # (n_t, n_w, 3, 4) Hermite values and x-derivatives (zero off the bridge)
    r: np.ndarray      # (n_t, n_w, 3) irregularity r, r', r'' under each wheel


def geometry(bridge, profile, t: np.ndarray, speed: float, offsets: np.ndarray) -> ContactGeometry:
    """Tabulate wheel positions, shape functions and irregularities on the time grid."""
    x = speed * t[:, None] - offsets[None, :]
    elem, N = bridge.contact_tables(x)
    r = np.stack(profile.evaluate(x), axis=-1)
    return ContactGeometry(x, elem, np.ascontiguousarray(N), np.ascontiguousarray(r))


@njit(cache=True)
def fill_rows(B, elem_k, N_k, W, W1, W2):
    """Fill the (n_q, n_w) matrices ``W^b, W^b', W^b''`` for one time step."""
    n_q, n_w = W.shape
    for i in range(n_w):
        e = elem_k[i]
        for j in range(n_q):
            s0 = 0.0
            s1 = 0.0
            s2 = 0.0
            if e >= 0:
                for l in range(4):
                    b = B[e, l, j]
                    s0 += N_k[i, 0, l] * b
                    s1 += N_k[i, 1, l] * b
                    s2 += N_k[i, 2, l] * b
            W[j, i] = s0
            W1[j, i] = s1
            W2[j, i] = s2


@njit(cache=True)
def wheel_state(W, W1, W2, q, qd, qdd, r, k, v, u_out, v_out, a_out):
    """Displacement, velocity and acceleration of wheels rigidly following the bridge + profile at
    time step ``k``, written into ``u_out, v_out, a_out`` (n_w,):

        u_w = W^T q + r,   u_w' = W^T q' + v W'^T q + v r',
        u_w'' = W^T q'' + 2 v W'^T q' + v^2 W''^T q + v^2 r''

    ``W, W1, W2`` (n_q, n_w) as from :func:`fill_rows` for step ``k``; ``r`` the (n_t, n_w, 3)
    irregularity table of :class:`ContactGeometry` (indexed here: a row view per call would cost
    reference counting in the time loops); ``v`` the speed.
    """
    n_q, n_w = W.shape
    for m in range(n_w):
        w0 = 0.0
        wv = 0.0
        wa = 0.0
        for j in range(n_q):
            w0 += W[j, m] * q[j]
            wv += W[j, m] * qd[j] + v * W1[j, m] * q[j]
            wa += W[j, m] * qdd[j] + 2 * v * W1[j, m] * qd[j] + v * v * W2[j, m] * q[j]
        u_out[m] = w0 + r[k, m, 0]
        v_out[m] = wv + v * r[k, m, 1]
        a_out[m] = wa + v * v * r[k, m, 2]


@njit(cache=True)
def wheel_kinematics(B, elem, N, r, speed, Q, Qd, Qdd):
    """Displacement, velocity and acceleration of wheels rigidly following the bridge + profile."""
    n_t, n_w = elem.shape
    n_q = Q.shape[1]
    W = np.empty((n_q, n_w))      # every entry is written by fill_rows
    W1 = np.empty((n_q, n_w))
    W2 = np.empty((n_q, n_w))
    uw = np.empty((n_t, n_w))
    vw = np.empty((n_t, n_w))
    aw = np.empty((n_t, n_w))
    for k in range(n_t):
        fill_rows(B, elem[k], N[k], W, W1, W2)
        wheel_state(W, W1, W2, Q[k], Qd[k], Qdd[k], r, k, speed, uw[k], vw[k], aw[k])
    return uw, vw, aw
