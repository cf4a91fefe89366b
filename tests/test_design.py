"""Designs and sensitivity indices against closed forms (no Dask here)."""
import numpy as np
import pytest
from scipy.stats import qmc
from study_models import ishigami

from vbi.study.design import Factor, factor_values, n_samples, sample
from vbi.study.sensitivity import analyze, nested_sizes

PI = np.pi
ISHIGAMI = [Factor(f"x{i}", f"x{i}", -PI, PI) for i in (1, 2, 3)]
S1_EXACT = np.array([0.3139, 0.4424, 0.0])      # references.md
ST_EXACT = np.array([0.5576, 0.4424, 0.2437])


def _values(X):
    return {f"x{i + 1}": X[:, i] for i in range(3)}


def test_grid_is_the_full_factorial_first_factor_slowest():
    speed = Factor("speed_kmh", "speed_kmh", 100, 300, n_levels=3)
    solver = Factor("solver", "solver", levels=("coupled", "lagrange"))
    X = sample("grid", [speed, solver], 0, 0)
    assert X.shape == (6, 2) == (n_samples("grid", [speed, solver], 0), 2)
    np.testing.assert_array_equal(factor_values(speed, X[:, 0]), [100, 100, 200, 200, 300, 300])
    assert list(factor_values(solver, X[:, 1])) == ["coupled", "lagrange"] * 3


@pytest.mark.parametrize("second_order,rows", [(False, 3 + 2), (True, 2 * 3 + 2)])
def test_sobol_size_and_nested_prefix(second_order, rows):
    X16 = sample("sobol", ISHIGAMI, 16, 5, second_order=second_order)
    assert X16.shape == (16 * rows, 3) == (n_samples("sobol", ISHIGAMI, 16, second_order), 3)
    # the first m (D + 2) rows of a design of base size N are the design of base size m
    np.testing.assert_array_equal(X16[: 8 * rows], sample("sobol", ISHIGAMI, 8, 5, second_order=second_order))
    assert np.all((X16 >= -PI) & (X16 <= PI))
    np.testing.assert_array_equal(X16, sample("sobol", ISHIGAMI, 16, 5, second_order=second_order))
    assert not np.array_equal(X16, sample("sobol", ISHIGAMI, 16, 6, second_order=second_order))


def test_discrete_factor_floors_on_index_interval_with_equal_shares():
    cls = Factor("irregularity_class", "track.irregularity_class", levels=(4, 5, 6))
    X = sample("sobol", [cls, ISHIGAMI[0]], 256, 1)
    vals = factor_values(cls, X[:, 0])
    assert vals.dtype.kind == "i" and set(vals) == {4, 5, 6}
    np.testing.assert_array_equal(vals, 4 + np.floor(X[:, 0]).astype(int))
    shares = np.array([np.mean(vals == c) for c in (4, 5, 6)])
    np.testing.assert_allclose(shares, 1 / 3, atol=0.02)   # a balanced low-discrepancy design


def test_relative_factor_multiplies_the_base_value():
    m = Factor("body_mass", "vehicle.body_mass", 0.8, 1.2, relative=True)
    X = sample("lhs", [m], 10, 3)
    vals = factor_values(m, X[:, 0], 34230.0)
    np.testing.assert_allclose(vals, 34230.0 * X[:, 0])
    assert vals.min() >= 0.8 * 34230 and vals.max() <= 1.2 * 34230


def test_lhs_has_one_point_per_stratum():
    X = sample("lhs", ISHIGAMI, 20, 2)
    assert X.shape == (20, 3)
    strata = np.floor((X + PI) / (2 * PI) * 20).astype(int)
    for j in range(3):
        assert sorted(strata[:, j]) == list(range(20))


def test_morris_size_and_levels():
    X = sample("morris", ISHIGAMI, 10, 4, morris_levels=4)
    assert X.shape == (10 * 4, 3) == (n_samples("morris", ISHIGAMI, 10), 3)
    grid = -PI + 2 * PI * np.arange(4) / 3
    assert np.all(np.min(np.abs(X[..., None] - grid), axis=-1) < 1e-12)


def test_sobol_indices_of_ishigami_match_the_analytic_values():
    X = sample("sobol", ISHIGAMI, 4096, 11)
    s = analyze("sobol", ISHIGAMI, X, ishigami(_values(X)), seed=11).sel(output="y")
    # N = 4096: the bootstrap 95 % half-widths are <= 0.045; the estimates are within 0.01 here
    np.testing.assert_allclose(s.S1.values, S1_EXACT, atol=0.01)
    np.testing.assert_allclose(s.ST.values, ST_EXACT, atol=0.01)
    assert np.all(s.S1_conf.values < 0.045) and np.all(s.ST_conf.values < 0.045)
    # the convergence table re-estimates on nested prefixes; its last row is the full design
    assert list(s.n_base.values) == nested_sizes(4096) == [2**k for k in range(3, 13)]
    np.testing.assert_allclose(s.S1_convergence.values[-1], s.S1.values)
    err = np.abs(s.ST_convergence.values - ST_EXACT).max(axis=-1)
    assert err[-1] < 0.5 * err[0]


def test_sobol_second_order_of_ishigami():
    X = sample("sobol", ISHIGAMI, 2048, 3, second_order=True)
    s = analyze("sobol", ISHIGAMI, X, ishigami(_values(X)), second_order=True, seed=3).sel(output="y")
    # the only interaction is x1-x3: S13 = ST1 - S1 = 0.2437; S12 = S23 = 0
    np.testing.assert_allclose(float(s.S2.sel(parameter="x1", parameter_2="x3")), 0.2437, atol=0.05)
    assert abs(float(s.S2.sel(parameter="x1", parameter_2="x2"))) < 0.05


def test_morris_screens_out_an_inert_factor():
    dummy = Factor("dummy", "dummy", 0.0, 1.0)
    X = sample("morris", [*ISHIGAMI, dummy], 50, 4)
    m = analyze("morris", [*ISHIGAMI, dummy], X, ishigami(_values(X)), seed=4).sel(output="y")
    assert float(m.mu_star.sel(parameter="dummy")) == 0.0 == float(m.sigma.sel(parameter="dummy"))
    assert np.all(m.mu_star.values[:3] > 1.0)
    # x2 enters as 7 sin^2(x2), even on the symmetric level grid: its signed effects cancel
    # exactly (mu = 0) while their magnitudes do not (mu_star = 7 * 9/8 = 7.875 here)
    assert abs(float(m.mu.sel(parameter="x2"))) < 1e-9
    np.testing.assert_allclose(float(m.mu_star.sel(parameter="x2")), 7.875, rtol=1e-9)


def test_constant_or_nonfinite_outputs_are_skipped_with_a_reason():
    X = sample("sobol", ISHIGAMI, 8, 0)
    Y = {"y": ishigami(_values(X))["y"], "flat": np.ones(len(X)), "bad": np.full(len(X), np.nan)}
    s = analyze("sobol", ISHIGAMI, X, Y)
    assert list(s.output.values) == ["y"]
    assert "flat: constant" in s.attrs["skipped_outputs"] and "bad: " in s.attrs["skipped_outputs"]


def test_scipy_sobol_is_the_base_sequence():
    # the nested-prefix property rests on this: a Sobol sequence's prefix is itself balanced
    a = qmc.Sobol(d=6, scramble=True, seed=1).random(16)
    assert np.array_equal(a[:8], qmc.Sobol(d=6, scramble=True, seed=1).random(8))
