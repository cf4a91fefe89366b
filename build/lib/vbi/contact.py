"""Wheel–bridge contact kinematics.

Wheel i is at ``x_i(t) = v t - d_i`` (thesis Eq. 2.3).  On the bridge (``0 <= x_i <= L``) its
contact row is ``W^b(x_i) = N(x_i) B[e]`` with the Hermite functions N of the element e under
the wheel; ``W'`` and ``W''`` are the x-derivatives, so that ``d/dt W = v W'`` and
``d^2/dt^2 W = v^2 W''`` (Eq. 3.9).  Off the bridge the row is zero and the wheel follows the
rigid ground plus the irregularity.  The rigid-contact constraint is

    u_wheel = W^b(x)^T q + r(x)        (all positive downward)

and the contact gap reported in the results is ``u_wheel - W^b(x)^T q - r(x)``.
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
def wheel_kinematics(B, elem, N, r, speed, Q, Qd, Qdd):
    """Displacement, velocity and acceleration of wheels rigidly following the bridge + profile."""
    n_t, n_w = elem.shape
    n_q = Q.shape[1]
    W = np.zeros((n_q, n_w))
    W1 = np.zeros((n_q, n_w))
    W2 = np.zeros((n_q, n_w))
    uw = np.empty((n_t, n_w))
    vw = np.empty((n_t, n_w))
    aw = np.empty((n_t, n_w))
    v = speed
    for k in range(n_t):
        fill_rows(B, elem[k], N[k], W, W1, W2)
        uw[k] = W.T @ Q[k] + r[k, :, 0]
        vw[k] = W.T @ Qd[k] + v * (W1.T @ Q[k]) + v * r[k, :, 1]
        aw[k] = W.T @ Qdd[k] + 2 * v * (W1.T @ Qd[k]) + v * v * (W2.T @ Q[k]) + v * v * r[k, :, 2]
    return uw, vw, aw
