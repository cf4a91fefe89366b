"""Newmark-beta time integration (thesis Appendix B): coefficients and a compiled loop for
linear systems with constant matrices.

With ``gamma = 1/2, beta = 1/4`` (average acceleration, the default) the scheme is unconditionally
stable, second-order accurate and free of numerical damping; it lengthens periods by about
``(omega dt)^2 / 12``.
"""
from __future__ import annotations

import numpy as np
from numba import njit


def coefficients(dt: float, beta: float = 0.25, gamma: float = 0.5) -> np.ndarray:
    """Newmark coefficients ``a0 .. a7`` of thesis Eq. (B.6) as an array of 8 floats."""
    if not dt > 0:
        raise ValueError(f"solver.dt = {dt}: must be > 0")
    if not (beta > 0 and gamma >= 0.5 and beta >= 0.25 * (0.5 + gamma) ** 2):
        raise ValueError(
            f"solver.beta = {beta}, solver.gamma = {gamma}: need gamma >= 0.5 and "
            "beta >= (gamma + 0.5)^2 / 4 for unconditional stability (default 0.25, 0.5)"
        )
    return np.array([
        1.0 / (beta * dt * dt), gamma / (beta * dt), 1.0 / (beta * dt), 1.0 / (2.0 * beta) - 1.0,
        gamma / beta - 1.0, dt / 2.0 * (gamma / beta - 2.0), dt * (1.0 - gamma), gamma * dt,
    ])


@njit(cache=True)
def effective_matrix(a, M, C, K):
    """``K_eff = a0 M + a1 C + K`` (Eq. B.8)."""
    return a[0] * M + a[1] * C + K


@njit(cache=True)
def effective_rhs(a, M, C, u, v, acc):
    """``M (a0 u + a2 v + a3 acc) + C (a1 u + a4 v + a5 acc)``, the history part of P_eff (B.8)."""
    return M @ (a[0] * u + a[2] * v + a[3] * acc) + C @ (a[1] * u + a[4] * v + a[5] * acc)


@njit(cache=True)
def advance(a, u_new, u, v, acc):
    """Velocity and acceleration at t + dt from the new displacement (Eqs. B.4, B.5)."""
    acc_new = a[0] * (u_new - u) - a[2] * v - a[3] * acc
    v_new = v + a[6] * acc + a[7] * acc_new
    return v_new, acc_new


@njit(cache=True, inline="always")
def effective_rhs_into(a, M, C, u, v, acc, h, c, out):
    """:func:`effective_rhs` written into ``out`` without allocation (``h``, ``c``: work arrays);
    for hot loops on small systems."""
    n = u.size
    for j in range(n):
        h[j] = a[0] * u[j] + a[2] * v[j] + a[3] * acc[j]
        c[j] = a[1] * u[j] + a[4] * v[j] + a[5] * acc[j]
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += M[i, j] * h[j] + C[i, j] * c[j]
        out[i] = s


@njit(cache=True, inline="always")
def advance_into(a, u_new, u, v, acc, v_out, acc_out):
    """:func:`advance` written into ``v_out``, ``acc_out`` without allocation."""
    for i in range(u.size):
        acc_out[i] = a[0] * (u_new[i] - u[i]) - a[2] * v[i] - a[3] * acc[i]
        v_out[i] = v[i] + a[6] * acc[i] + a[7] * acc_out[i]


@njit(cache=True)
def _linear_loop(a, M, C, Kinv, F, u0, v0, acc0):
    n_t, n = F.shape
    U = np.empty((n_t, n))
    V = np.empty((n_t, n))
    A = np.empty((n_t, n))
    U[0], V[0], A[0] = u0, v0, acc0
    for k in range(n_t - 1):
        u_new = Kinv @ (F[k + 1] + effective_rhs(a, M, C, U[k], V[k], A[k]))
        V[k + 1], A[k + 1] = advance(a, u_new, U[k], V[k], A[k])
        U[k + 1] = u_new
    return U, V, A


def integrate_linear(M: np.ndarray, C: np.ndarray, K: np.ndarray, F: np.ndarray, u0: np.ndarray,
                     v0: np.ndarray, dt: float, beta: float = 0.25, gamma: float = 0.5
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Integrate ``M u'' + C u' + K u = F(t)`` with constant matrices.

    Parameters
    ----------
    F : (n_t, n) load history on the uniform grid ``t_k = k dt``
    u0, v0 : initial displacement and velocity; the initial acceleration is computed from the EOM.

    Returns
    -------
    U, V, A : (n_t, n) displacement, velocity and acceleration histories.
    """
    a = coefficients(dt, beta, gamma)
    M, C, K = (np.ascontiguousarray(x, dtype=float) for x in (M, C, K))
    F = np.ascontiguousarray(F, dtype=float)
    u0 = np.asarray(u0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    acc0 = np.linalg.solve(M, F[0] - C @ v0 - K @ u0)
    Kinv = np.linalg.inv(effective_matrix(a, M, C, K))  # constant: factorised once for the whole run
    return _linear_loop(a, M, C, Kinv, F, u0, v0, acc0)
