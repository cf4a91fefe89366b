"""The compiled dense kernels of the time-varying loops against numpy and the constant-matrix loop."""
import numpy as np
import pytest
from numba import njit

from vbi.newmark import (
    coefficients,
    integrate_linear,
    lu_solve_into,
    matmul_into,
    plus_product_into,
    varying_row_into,
    varying_work,
)


@njit
def _solve(A, B):
    A, B = A.copy(), B.copy()
    lu_solve_into(A, B)
    return B


@njit
def _products(base, A, B):
    out, plus = np.empty((A.shape[0], B.shape[1])), np.empty((A.shape[0], B.shape[1]))
    matmul_into(A, B, out)
    plus_product_into(base, A, B, plus)
    return out, plus


@njit
def _varying(a, M, C, K, F, u0, v0):
    n_t, n = F.shape
    U, V, A = np.empty((n_t, n)), np.empty((n_t, n)), np.empty((n_t, n))
    U[0], V[0] = u0, v0
    work = varying_work(n)
    for k in range(n_t):
        varying_row_into(a, M, C, K, F[k], U, V, A, k, work)
    return U, V, A


def test_lu_solve_pivots_and_matches_numpy():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(12, 12))
    A[0, 0] = 0.0                       # needs a row exchange at the first column
    A[[2, 7]] = A[[7, 2]] * 1e-8        # and badly scaled rows
    B = rng.normal(size=(12, 3))
    X = _solve(A, B)
    np.testing.assert_allclose(X, np.linalg.solve(A, B), rtol=1e-9, atol=0)
    # backward stable, as partial pivoting is: a residual at round-off of |A| |X|
    assert np.abs(A @ X - B).max() < 1e-14 * np.abs(A).max() * np.abs(X).max() * A.shape[0]


def test_lu_solve_refuses_a_singular_matrix():
    A = np.array([[1.0, 2.0], [2.0, 4.0]])      # rank 1: the second pivot is exactly zero
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        _solve(A, np.ones((2, 1)))


def test_products_skip_zeros_and_match_numpy():
    rng = np.random.default_rng(4)
    A = rng.normal(size=(6, 5))
    A[:, 2] = 0.0                       # a wheel off the bridge: its row of W is zero
    A[1, :] = 0.0
    B, base = rng.normal(size=(5, 4)), rng.normal(size=(6, 4))
    out, plus = _products(base, A, B)
    np.testing.assert_allclose(out, A @ B, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(plus, base + A @ B, rtol=1e-13, atol=1e-15)
    assert np.all(out[1] == 0.0)


@pytest.mark.slow
def test_varying_step_with_constant_matrices_is_the_linear_loop():
    # a damped 4-DOF chain under a load history: with matrices that happen to be constant, the
    # time-varying step (factorised every step) must give the constant-matrix loop's histories
    n, dt = 4, 2e-3
    K = 1e4 * (2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1))
    M = np.diag([1.0, 2.0, 1.5, 1.0])
    C = 1e-3 * K + 0.5 * M
    t = dt * np.arange(1500)
    F = np.outer(np.sin(40 * t), [1.0, 0.0, -0.5, 0.2])
    u0, v0 = np.array([1e-3, 0.0, -1e-3, 0.0]), np.zeros(n)
    U, V, A = integrate_linear(M, C, K, F, u0, v0, dt)
    Uv, Vv, Av = _varying(coefficients(dt), M, C, K, F, u0, v0)
    for ref, got in ((U, Uv), (V, Vv), (A, Av)):
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
