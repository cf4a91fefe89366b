"""Wheel–bridge contact: kinematics and contact laws.

Wheel i is at ``x_i(t) = s(t) - d_i`` (thesis Eq. 2.3 with ``s = v t`` at constant speed; ``s(t)``
the distance travelled, :mod:`vbi.motion`).  On the bridge (``0 <= x_i <= L``) its
contact row is ``W^b(x_i) = N(x_i) B[e]`` with the Hermite functions N of the element e under
the wheel; ``W'`` and ``W''`` are the x-derivatives, so that ``d/dt W = v W'`` and
``d^2/dt^2 W = v^2 W'' + a W'`` (Eq. 3.9, with the acceleration ``a`` of a vehicle that speeds up
or brakes).  Off the bridge the row is zero and the wheel follows the
rigid ground plus the irregularity.  The rigid-contact constraint is

    u_wheel = W^b(x)^T q + r(x)        (all positive downward)

and the contact gap reported in the results is ``u_wheel - (W^b(x)^T q + r(x))``.

:func:`fill_rows` forms the rows at one step and :func:`wheel_state` the wheel displacement,
velocity and acceleration the constraint implies; every solver uses these two compiled helpers.

Contact laws (``vehicle.contact``, :class:`ContactLaw`)
-------------------------------------------------------
``rigid`` is the constraint above (bilateral: the contact force may become tensile, which the
results flag).  ``hertz`` and ``linear`` replace it by a unilateral spring on the compression
``delta = u_wheel - (W^T q + r)`` (the contact gap, positive when the wheel presses into the rail):

    f = k delta^p + c delta'   if delta > 0 and that is > 0,  else f = 0 (the wheel flies)

with ``p = 3/2, k = C_H`` for Hertz and ``p = 1, k = k_c`` for the linear spring.  ``C_H`` is
given (``vehicle.hertz_constant``) or follows from the wheel radius R by the railway formula
``delta = G P^(2/3)``, ``G = 3.86 R^-0.115 x 1e-8 m/N^(2/3)`` (Jenkins et al., Railway Engineering
Journal 3 (1974), as used by Esveld, *Modern Railway Track*, and Zhai, *Vehicle-Track Coupled
Dynamics*), i.e. ``C_H = G^-3/2``.  The linear spring defaults to the Hertz spring linearised
about each wheel's static load, ``k = (3/2) C_H^(2/3) Q0^(1/3)``.  :func:`interface_forces`
solves the implicit contact forces of one time step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .newmark import LOOP_MATH

LAWS = ("rigid", "hertz", "linear")
DEFAULT_WHEEL_RADIUS = 0.46     # [m]: a 920 mm wheel, usual for passenger rolling stock


def hertz_constant(radius: float) -> float:
    """``C_H`` [N/m^1.5] of a wheel of radius [m] on a rail: ``G^-3/2``, ``G = 3.86 R^-0.115 1e-8``."""
    return (3.86e-8 * radius ** -0.115) ** -1.5


@dataclass(frozen=True)
class ContactLaw:
    """A wheel–rail contact law (see the module docstring).

    Attributes
    ----------
    law : "rigid", "hertz" or "linear"
    hertz_constant : C_H [N/m^1.5] (resolved from the wheel radius when not given)
    stiffness : k_c [N/m] of the linear law; None = the Hertz spring linearised at each wheel's
        static load
    damping : c_c [N s/m] of the contact damper (spring laws only)
    """

    law: str = "rigid"
    hertz_constant: float = hertz_constant(DEFAULT_WHEEL_RADIUS)
    stiffness: float | None = None
    damping: float = 0.0

    @property
    def rigid(self) -> bool:
        return self.law == "rigid"

    def parameters(self, static_loads: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """Per-wheel ``k`` [N/m^p], the exponent ``p`` and per-wheel ``c`` [N s/m] of the spring law
        for wheels with static loads [N]."""
        q = np.asarray(static_loads, dtype=float)
        c = np.full(q.shape, float(self.damping))
        if self.law == "hertz":
            return np.full(q.shape, float(self.hertz_constant)), 1.5, c
        if self.stiffness is not None:
            return np.full(q.shape, float(self.stiffness)), 1.0, c
        return 1.5 * self.hertz_constant ** (2 / 3) * np.maximum(q, 0.0) ** (1 / 3), 1.0, c

    def compression(self, static_loads: np.ndarray) -> np.ndarray:
        """Static compression ``delta_0 = (Q / k)^(1/p)`` [m] under the static wheel loads (0 if rigid)."""
        q = np.maximum(np.asarray(static_loads, dtype=float), 0.0)
        if self.rigid:
            return np.zeros_like(q)
        k, p, _ = self.parameters(q)
        return (q / k) ** (1.0 / p)

    def tangent_stiffness(self, static_loads: np.ndarray) -> np.ndarray:
        """``df/d delta`` [N/m] at the static compression (0 if rigid)."""
        if self.rigid:
            return np.zeros(np.shape(static_loads))
        k, p, _ = self.parameters(static_loads)
        return p * k * self.compression(static_loads) ** (p - 1.0)


def contact_frequency(law: ContactLaw, static_loads: np.ndarray, wheel_mass: np.ndarray) -> float:
    """Highest frequency [Hz] of a wheel on its contact spring (the rail held), 0 for rigid contact."""
    if law.rigid or not np.size(wheel_mass):
        return 0.0
    kt = law.tangent_stiffness(static_loads)
    return float(np.max(np.sqrt(kt / np.asarray(wheel_mass)))) / (2 * math.pi)


@dataclass(frozen=True)
class ContactGeometry:
    """Per-time-step, per-wheel contact data tabulated before the time loop."""

    x: np.ndarray      # (n_t, n_w) wheel positions [m]
    elem: np.ndarray   # (n_t, n_w) element under each wheel, -1 off the bridge
    N: np.ndarray      # (n_on, 3, 4) Hermite values and x-derivatives of the wheels on the bridge,
    #                    step by step: step k's are N[start[k]:start[k + 1]], in wheel order
    r: np.ndarray      # (n_t, n_w, 3) irregularity r, r', r'' under each wheel
    start: np.ndarray  # (n_t + 1,) see N

    def rows(self, B: np.ndarray, k: int) -> np.ndarray:
        """``W^b`` (n_q, n_w) at step ``k`` for the bridge's element rows ``B``."""
        W, W1, W2 = (np.empty((B.shape[2], self.elem.shape[1])) for _ in range(3))
        fill_rows(B, self.elem[k], self.N, self.start[k], W, W1, W2)
        return W


def geometry(bridge, profile, travel: np.ndarray, start: np.ndarray) -> ContactGeometry:
    """Tabulate wheel positions, shape functions and irregularities on the time grid, for the
    distance travelled at each step [m] and each wheel's start behind the bridge entrance [m]."""
    x = travel[:, None] - start[None, :]
    elem, first, N = bridge.deck_table(x)
    return ContactGeometry(x, elem, N, np.ascontiguousarray(profile.table(x)), first)


@njit(cache=True, fastmath=LOOP_MATH)
def fill_rows(B, elem_k, N, s, W, W1, W2):
    """Fill the (n_q, n_w) matrices ``W^b, W^b', W^b''`` for one time step: its elements
    ``elem_k`` and the Hermite values of its wheels on the bridge from ``N[s]`` on (see
    :class:`ContactGeometry`)."""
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
                    s0 += N[s, 0, l] * b
                    s1 += N[s, 1, l] * b
                    s2 += N[s, 2, l] * b
            W[j, i] = s0
            W1[j, i] = s1
            W2[j, i] = s2
        if e >= 0:
            s += 1


@njit(cache=True, inline="always")
def fill_spring_rows(B, elem, N, start, k, W, W1):
    """:func:`fill_rows` without ``W^b''`` for time step ``k`` of the tables ``elem``, ``N``,
    ``start``: the contact-spring loops need only ``W`` and ``W'`` (a third fewer products,
    inlined)."""
    n_q, n_w = W.shape
    s = start[k]
    for i in range(n_w):
        e = elem[k, i]
        for j in range(n_q):
            s0 = 0.0
            s1 = 0.0
            if e >= 0:
                for l in range(4):
                    b = B[e, l, j]
                    s0 += N[s, 0, l] * b
                    s1 += N[s, 1, l] * b
            W[j, i] = s0
            W1[j, i] = s1
        if e >= 0:
            s += 1


@njit(cache=True, inline="always")
def wheels_on_bridge(elem, k, out):
    """The wheels on the bridge at time step ``k`` of the table ``elem`` into ``out``; returns how
    many (the others' rows ``W`` are zero: they do not couple vehicle and bridge)."""
    n = 0
    for m in range(elem.shape[1]):
        if elem[k, m] >= 0:
            out[n] = m
            n += 1
    return n


@njit(cache=True, fastmath=LOOP_MATH)
def wheel_state(W, W1, W2, q, qd, qdd, r, elem, k, v, a, u_out, v_out, a_out):
    """Displacement, velocity and acceleration of wheels rigidly following the bridge + profile at
    time step ``k``, written into ``u_out, v_out, a_out`` (n_w,):

        u_w = W^T q + r,   u_w' = W^T q' + v W'^T q + v r',
        u_w'' = W^T q'' + 2 v W'^T q' + v^2 W''^T q + v^2 r'' + a (W'^T q + r')

    ``W, W1, W2`` (n_q, n_w) as from :func:`fill_rows` for step ``k``; ``r`` the (n_t, n_w, 3)
    irregularity table of :class:`ContactGeometry` and ``elem`` its element table (indexed here:
    a row view per call would cost reference counting in the time loops); ``v``, ``a`` the speed
    and acceleration at step ``k``.  A wheel off the bridge (``elem < 0``, a zero column of ``W``)
    follows the profile alone: its sums are skipped (a long train has most wheels off the bridge).
    """
    n_q, n_w = W.shape
    for m in range(n_w):
        on = elem[k, m] >= 0
        w0 = 0.0
        wv = 0.0
        wa = 0.0
        if on:
            for j in range(n_q):
                w0 += W[j, m] * q[j]
                wv += W[j, m] * qd[j] + v * W1[j, m] * q[j]
                wa += W[j, m] * qdd[j] + 2 * v * W1[j, m] * qd[j] + v * v * W2[j, m] * q[j]
        u_out[m] = w0 + r[k, m, 0]
        v_out[m] = wv + v * r[k, m, 1]
        a_out[m] = wa + v * v * r[k, m, 2]
        if a != 0.0:          # a branch, not a zero term: constant-speed results keep their bits
            s = r[k, m, 1]
            if on:
                for j in range(n_q):
                    s += W1[j, m] * q[j]
            a_out[m] += a * s


@njit(cache=True)
def wheel_kinematics(B, elem, N, start, r, speeds, accelerations, Q, Qd, Qdd):
    """Displacement, velocity and acceleration of wheels rigidly following the bridge + profile
    (``speeds``, ``accelerations``: the vehicle's at every step)."""
    n_t, n_w = elem.shape
    n_q = Q.shape[1]
    W = np.empty((n_q, n_w))      # every entry is written by fill_rows
    W1 = np.empty((n_q, n_w))
    W2 = np.empty((n_q, n_w))
    uw = np.empty((n_t, n_w))
    vw = np.empty((n_t, n_w))
    aw = np.empty((n_t, n_w))
    for k in range(n_t):
        fill_rows(B, elem[k], N, start[k], W, W1, W2)
        wheel_state(W, W1, W2, Q[k], Qd[k], Qdd[k], r, elem, k, speeds[k], accelerations[k], uw[k], vw[k], aw[k])
    return uw, vw, aw


@njit(cache=True, inline="always")
def spring_force(k, p, c, d, dd):
    """Force of a spring law and its derivatives with respect to ``delta`` and ``delta'``."""
    if d <= 0.0:
        return 0.0, 0.0, 0.0
    if p == 1.0:
        s = k * d
        ds = k
    elif p == 1.5:                 # Hertz: a square root is much cheaper than a power
        sq = np.sqrt(d)
        s = k * d * sq
        ds = 1.5 * k * sq
    else:
        s = k * d ** p
        ds = p * k * d ** (p - 1.0)
    s += c * dd
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    return s, ds, c


@njit(cache=True, inline="always")
def compression(W, W1, m, uw, pw, q, pq, r, k, a1, v):
    """Compression ``delta = u_w - W^T q - r`` of wheel ``m`` and its rate ``delta'`` at step ``k``,
    from the wheel's displacement ``uw`` and Newmark history term ``pw`` (``u_w' = a1 u_w - pw``),
    the bridge coordinates ``q`` and their history terms ``pq`` (``q' = a1 q - pq``), and the speed
    ``v``: ``delta' = u_w' - W^T q' - v W'^T q - v r'``."""
    s0 = uw - r[k, m, 0]
    s1 = a1 * uw - pw - v * r[k, m, 1]
    for j in range(W.shape[0]):
        s0 -= W[j, m] * q[j]
        s1 -= W[j, m] * (a1 * q[j] - pq[j]) + v * W1[j, m] * q[j]
    return s0, s1


@njit(cache=True, fastmath=LOOP_MATH)
def interface_forces(A, Ad, d0, dd0, k, p, c, f, tol):
    """Contact forces of one implicit step: solve, for every wheel m,

        f_m = g_m(delta_m, delta'_m),  delta = d0 - A f,  delta' = dd0 - Ad f

    (``g`` the unilateral spring law, ``A``/``Ad`` how the forces move the compressions and their
    rates at the end of the step).  Gauss-Seidel sweeps over the wheels, each wheel's scalar
    equation by Newton safeguarded by bisection: ``phi(x) = x - g(..)`` increases with the wheel's
    own force (even across the jump of a damper at first contact), so its root lies in
    ``[0, g at x = 0]`` and the bracketed iteration cannot cycle; the sweeps converge fast because
    the contact compliance dominates the coupling between wheels through the vehicle and bridge.

    ``f`` holds the initial guess (the previous step's forces) and receives the solution.  Returns
    the number of sweeps, or -1 if ``tol`` [N] was not met in 200 sweeps.
    """
    n = f.size
    for sweep in range(200):
        change = 0.0
        for m in range(n):
            sm = d0[m]
            sd = dd0[m]
            for j in range(n):
                if j != m:
                    sm -= A[m, j] * f[j]
                    sd -= Ad[m, j] * f[j]
            a = A[m, m]
            ad = Ad[m, m]
            hi, _, _ = spring_force(k[m], p, c[m], sm, sd)
            x = 0.0
            if hi > 0.0:
                lo = 0.0
                x = min(max(f[m], lo), hi)
                for _ in range(100):
                    g, gd, gdd = spring_force(k[m], p, c[m], sm - a * x, sd - ad * x)
                    phi = x - g
                    if phi < 0.0:
                        lo = x
                    else:
                        hi = x
                    if abs(phi) <= tol or hi - lo <= tol:
                        break
                    dphi = 1.0 + gd * a + gdd * ad
                    xn = x - phi / dphi
                    if not (lo < xn < hi):
                        xn = 0.5 * (lo + hi)
                    x = xn
            change = max(change, abs(x - f[m]))
            f[m] = x
        if change <= tol or n == 1:   # one wheel: its bracketed solve is the solution
            return sweep + 1
    return -1
