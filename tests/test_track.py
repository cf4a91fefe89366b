"""Tests for vbi.track: irregularity PSD and spectral-representation profiles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from vbi.track import Profile
from vbi.track import psd as thesis_psd
from vbi.track.psd import CLASSES, band_variance, generate_profile, profile_direct, psd
from vbi.track.smooth import smooth_profile

OMEGA_L, OMEGA_U, N = 0.0209, 12.5664, 3540
OMEGA_R, OMEGA_C = 2.06e-2, 0.825
SEED = 12345


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(a))))


@pytest.fixture(scope="module")
def profiles() -> dict[int, Profile]:
    return {c: generate_profile(c, SEED) for c in (4, 5, 6)}


# ---------------------------------------------------------------------------
# PSD and band variance
# ---------------------------------------------------------------------------
def test_class_table():
    assert sorted(CLASSES) == [4, 5, 6]
    assert CLASSES[4]["A_v"] == 2.39e-5
    assert CLASSES[5]["A_v"] == 9.35e-6
    assert CLASSES[6]["A_v"] == 1.50e-6
    for c in CLASSES.values():
        assert c["Omega_r"] == OMEGA_R and c["Omega_c"] == OMEGA_C


def test_psd_hand_values():
    # class 6 at Omega = 0.1 rad/m:
    #   1.5e-6 * 0.825^2 / ((0.01 + 0.00042436) * (0.01 + 0.680625))
    #   = 1.0209375e-6 / (0.01042436 * 0.690625) = 1.0209375e-6 / 7.199324e-3
    #   = 1.418102e-4 m^2/(rad/m)
    assert psd(np.array([0.1]), 6)[0] == pytest.approx(1.418102e-4, rel=1e-6)
    # class 4 at Omega = 1.0 rad/m:
    #   2.39e-5 * 0.680625 / (1.00042436 * 1.680625) = 1.6266938e-5 / 1.6813382 = 9.674994e-6
    assert float(psd(1.0, 4)) == pytest.approx(9.674994e-6, rel=1e-6)
    # shape preserved, ratios between classes equal the A_v ratios
    om = np.linspace(0.05, 10.0, 7).reshape(7, 1)
    s5 = psd(om, 5)
    assert s5.shape == (7, 1)
    np.testing.assert_allclose(psd(om, 4) / s5, 2.39e-5 / 9.35e-6, rtol=1e-14)


def test_band_variance_magnitudes():
    var6 = band_variance(6)
    var4 = band_variance(4)
    rms6, rms4 = math.sqrt(var6), math.sqrt(var4)
    print(f"\nband RMS: class 6 = {rms6 * 1e3:.3f} mm, class 4 = {rms4 * 1e3:.3f} mm")
    assert 5e-3 < rms6 < 10e-3
    assert 10e-3 < rms4 < 50e-3  # mm^2 .. cm^2 variance order
    assert var4 / var6 == pytest.approx(2.39e-5 / 1.50e-6, rel=1e-9)

    for cls, var in ((6, var6), (4, var4)):
        a_v = CLASSES[cls]["A_v"]
        # crude hand estimate: keep only the 1/(Omega^2 + Omega_r^2) factor (Omega_c -> inf)
        # and integrate to infinity.  It omits the partial-fraction term
        # -1/(Omega^2 + Omega_c^2), worth ~ A_v/Omega_c * pi/2 = 5.2 % of the band variance,
        # so a 2 % tolerance is not attainable for it; 6 % is asserted.
        crude = a_v / OMEGA_R * (math.pi / 2 - math.atan(OMEGA_L / OMEGA_R))
        # two-term hand estimate (both partial fractions, upper limit -> inf): within 2 %
        two_term = crude - a_v / OMEGA_C * (math.pi / 2 - math.atan(OMEGA_L / OMEGA_C))
        print(f"class {cls}: quad/crude = {var / crude:.4f}, quad/two-term = {var / two_term:.5f}")
        assert var == pytest.approx(crude, rel=0.06)
        assert var == pytest.approx(two_term, rel=0.02)
        # exact closed form over the finite band
        k = a_v * OMEGA_C**2 / (OMEGA_C**2 - OMEGA_R**2)
        exact = k * (
            (math.atan(OMEGA_U / OMEGA_R) - math.atan(OMEGA_L / OMEGA_R)) / OMEGA_R
            - (math.atan(OMEGA_U / OMEGA_C) - math.atan(OMEGA_L / OMEGA_C)) / OMEGA_C
        )
        assert var == pytest.approx(exact, rel=1e-9)


# ---------------------------------------------------------------------------
# Generated profile
# ---------------------------------------------------------------------------
def test_harmonic_grid(profiles):
    p = profiles[6]
    d_omega = (OMEGA_U - OMEGA_L) / N
    assert p.omegas.size == N
    assert p.period == pytest.approx(2 * math.pi / d_omega, rel=1e-14)
    assert p.period == pytest.approx(1772.94, abs=0.01)
    np.testing.assert_allclose(p.omegas / d_omega, np.round(p.omegas / d_omega), atol=1e-9)
    assert p.omegas[0] >= OMEGA_L and p.omegas[-1] <= OMEGA_U
    assert p.omegas[0] - d_omega < OMEGA_L and p.omegas[-1] + d_omega > OMEGA_U
    # interior harmonics: cell integral ~ S(Omega_n) dOmega (midpoint rule, smooth part of S)
    mid = p.omegas > 1.0
    np.testing.assert_allclose(p.amplitudes[mid], np.sqrt(2 * psd(p.omegas[mid], 6) * d_omega), rtol=1e-5)
    assert np.all((p.phases >= 0) & (p.phases < 2 * math.pi))
    assert p.x_grid.size == 2**18 and p.x_grid[0] == 0.0
    assert p.x_grid[-1] < p.period
    np.testing.assert_allclose(np.diff(p.x_grid), p.period / 2**18, rtol=1e-9)
    assert p.track_class == 6 and p.seed == SEED


@pytest.mark.parametrize("cls", [4, 5, 6])
def test_variance(profiles, cls):
    p = profiles[cls]
    # discrete orthogonality on the grid: mean(r^2) == sum(A_n^2)/2 (round-off only)
    assert p.variance == pytest.approx(0.5 * np.sum(p.amplitudes**2), rel=1e-9)
    # each harmonic carries the exact cell integral clipped to the band, so the generated
    # variance equals the band integral of the PSD (quad, independent of the closed form)
    ratio = p.variance / band_variance(cls)
    print(f"\nclass {cls}: RMS generated {math.sqrt(p.variance) * 1e3:.3f} mm, "
          f"band {math.sqrt(band_variance(cls)) * 1e3:.3f} mm, variance ratio {ratio:.8f}")
    assert ratio == pytest.approx(1.0, abs=1e-8)
    # and a plain Riemann sum of S at the harmonics is within 5 % (the low-frequency peak
    # near Omega_r makes the midpoint rule coarse in the first cells)
    d_omega = (OMEGA_U - OMEGA_L) / N
    assert float(np.sum(psd(p.omegas, cls)) * d_omega) == pytest.approx(p.variance, rel=0.05)


def test_evaluate_matches_direct_sum(profiles):
    p = profiles[6]
    x = np.random.default_rng(7).uniform(-50.0, 200.0, 200)
    got = p.evaluate(x)
    ref = profile_direct(x, p.omegas, p.amplitudes, p.phases)
    # linear interpolation on the 6.8 mm grid: error ~ h^2/8 * |f''| -> tiny for r,
    # largest for r'' (its spectrum is flat up to 12.57 rad/m)
    tols = {"r": 0.005, "dr": 0.01, "ddr": 0.01}
    for name, g, e, grid in zip(tols, got, ref, (p.r, p.dr, p.ddr)):
        assert g.shape == x.shape
        err = float(np.max(np.abs(g - e))) / _rms(grid)
        print(f"\n{name}: max |interp - direct| / RMS = {err:.2e} (RMS {_rms(grid):.3e})")
        assert err < tols[name]
    # the direct sum reproduces the FFT grid values exactly (no interpolation at nodes)
    k = np.array([0, 1, 12345, 2**18 - 1])
    r_d, dr_d, ddr_d = profile_direct(p.x_grid[k], p.omegas, p.amplitudes, p.phases)
    np.testing.assert_allclose(r_d, p.r[k], atol=1e-10 * _rms(p.r))
    np.testing.assert_allclose(dr_d, p.dr[k], atol=1e-9 * _rms(p.dr))
    np.testing.assert_allclose(ddr_d, p.ddr[k], atol=1e-9 * _rms(p.ddr))


def test_evaluate_shapes_and_scalars(profiles):
    p = profiles[5]
    x = np.linspace(-3.0, 3.0, 12).reshape(3, 4)
    for a in p.evaluate(x):
        assert a.shape == (3, 4)
    r0 = p.evaluate(0.0)
    assert np.shape(r0[0]) == ()
    assert float(r0[0]) == pytest.approx(p.r[0], abs=1e-15)
    # exactly at the period boundary, and just below zero (mod rounds to period)
    assert float(p.evaluate(p.period)[0]) == pytest.approx(p.r[0], abs=1e-12)
    assert float(p.evaluate(-1e-20)[0]) == pytest.approx(p.r[0], abs=1e-12)


def _quintic_hermite_r(p, x: np.ndarray) -> np.ndarray:
    """r(x) of the grid's quintic Hermite interpolant, from its basis functions (independent of
    the compiled evaluation)."""
    m = p.r.size
    h = p.period / m
    u = np.mod(x, p.period) / h
    i = np.minimum(np.floor(u).astype(int), m - 1)
    t = u - i
    j = (i + 1) % m
    basis = (1 - 10 * t**3 + 15 * t**4 - 6 * t**5, t - 6 * t**3 + 8 * t**4 - 3 * t**5,
             (t**2 - 3 * t**3 + 3 * t**4 - t**5) / 2, 10 * t**3 - 15 * t**4 + 6 * t**5,
             -4 * t**3 + 7 * t**4 - 3 * t**5, (t**3 - 2 * t**4 + t**5) / 2)
    values = (p.r[i], h * p.dr[i], h * h * p.ddr[i], p.r[j], h * p.dr[j], h * h * p.ddr[j])
    return sum(b * v for b, v in zip(basis, values))


def test_evaluation_does_not_depend_on_earlier_runs(profiles):
    # the profile keeps the polynomials of the cells earlier runs crossed: whatever came before
    # (a window inside, below, across the period's end, several periods, non-finite positions),
    # each run's values are those of a profile that has evaluated nothing yet
    import dataclasses

    p = dataclasses.replace(profiles[5], _cells={})
    rng = np.random.default_rng(11)
    runs = [rng.uniform(0.0, 60.0, 400), rng.uniform(10.0, 20.0, 50), np.r_[-0.1, 60.2, rng.uniform(0, 60, 9)],
            rng.uniform(-30.0, 5.0, 300),
            p.period + rng.uniform(-4.0, 4.0, 200), rng.uniform(-2.5 * p.period, 2.5 * p.period, 2000),
            np.array([np.nan, 7.5, np.inf, -np.inf]), rng.uniform(-40.0, 70.0, 300)]
    for x in runs:
        got = p.table(x)
        fresh = dataclasses.replace(p, _cells={}).table(x)
        np.testing.assert_allclose(got, fresh, rtol=0, atol=1e-12 * _rms(p.ddr), equal_nan=True)
        finite = np.isfinite(x)
        assert np.isnan(got[~finite]).all()
        np.testing.assert_allclose(got[finite, 0], _quintic_hermite_r(p, x[finite]), rtol=0,
                                   atol=1e-12 * _rms(p.r))
    assert p._cells["cells"][1].shape[0] == p.r.size      # grown to a whole period, no more


def test_periodicity(profiles):
    p = profiles[4]
    x = np.random.default_rng(3).uniform(-100.0, 300.0, 500)
    a = p.evaluate(x)
    for shift in (p.period, -p.period, 3 * p.period):
        b = p.evaluate(x + shift)
        for u, v, grid in zip(a, b, (p.r, p.dr, p.ddr)):
            # x + shift is rounded (|x + L| ~ 2e3 m -> ~2e-13 m); allow that position noise
            np.testing.assert_allclose(v, u, rtol=0, atol=1e-9 * _rms(grid))


def test_welch_psd(profiles):
    p = profiles[6]
    dx = 0.02  # m; Nyquist 25 cyc/m = 157 rad/m >> 12.57 rad/m
    x = np.arange(0.0, p.period, dx)
    r, _, _ = p.evaluate(x)
    f, s_cyc = signal.welch(r, fs=1.0 / dx, nperseg=2**13)  # f in cyc/m, S in m^2/(cyc/m)
    omega = 2 * math.pi * f
    s_rad = s_cyc / (2 * math.pi)  # m^2/(rad/m)
    band = (omega >= 0.2) & (omega <= 5.0)
    s_true = psd(omega[band], 6)
    integrated = float(np.sum(s_rad[band]) / np.sum(s_true))
    per_bin = s_rad[band] / s_true
    print(f"\nWelch/psd over 0.2-5 rad/m ({band.sum()} bins): integrated ratio = {integrated:.4f}, "
          f"mean per-bin ratio = {per_bin.mean():.4f}, per-bin range {per_bin.min():.2f}..{per_bin.max():.2f}")
    # Estimator scatter (30 seeds, same settings): the integrated ratio is dominated by the
    # few steep low-frequency bins, std ~3 %; the mean of the per-bin ratios has std ~1 %.
    assert integrated == pytest.approx(1.0, rel=0.15)
    assert per_bin.mean() == pytest.approx(1.0, rel=0.05)


def test_seed_reproducibility_and_class_order(profiles):
    a = generate_profile(6, 1, n_grid=2**15)
    thesis_psd._generate_cached.cache_clear()
    b = generate_profile(6, 1, n_grid=2**15)
    assert a is not b
    for name in ("r", "dr", "ddr", "phases", "amplitudes", "omegas", "x_grid"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    c = generate_profile(6, 2, n_grid=2**15)
    assert not np.array_equal(a.phases, c.phases)
    assert np.max(np.abs(a.r - c.r)) > 1e-3
    # same seed -> same phases for every class, so r scales with sqrt(A_v)
    v4, v5, v6 = (profiles[k].variance for k in (4, 5, 6))
    assert v4 > v5 > v6
    assert v4 / v6 == pytest.approx(2.39e-5 / 1.50e-6, rel=1e-9)


def test_cache_and_read_only():
    p = generate_profile(5, 9, n_grid=2**14)
    assert generate_profile(5, 9, n_grid=2**14) is p
    assert generate_profile(5.0, np.int64(9), 0.0209, 12.5664, 3540, 2**14) is p
    for name in ("x_grid", "r", "dr", "ddr", "omegas", "amplitudes", "phases"):
        arr = getattr(p, name)
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 1.0
    with pytest.raises(AttributeError):
        p.period = 1.0  # frozen dataclass


def test_smooth_profile():
    s = smooth_profile()
    assert s.track_class is None and s.seed is None
    assert s.variance == 0.0 and s.omega_max == 0.0 and s.smoothness == float("inf")
    x = np.array([[-5.0, 0.0, 0.3], [1.0, 1e6, 2.5]])
    for a in s.evaluate(x):
        assert a.shape == x.shape
        assert np.all(a == 0.0)


# ---------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------
def test_unknown_class_message():
    msg = "track.irregularity_class = 7: must be one of 4, 5, 6"
    with pytest.raises(ValueError, match=msg):
        generate_profile(7, 0)
    with pytest.raises(ValueError, match=msg):
        psd(np.array([1.0]), 7)
    with pytest.raises(ValueError, match=msg):
        band_variance(7)
    for bad in (3, 4.5, "4", None, True):
        with pytest.raises(ValueError, match="track.irregularity_class"):
            generate_profile(bad, 0)


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"n_harmonics": 0}, "track.n_harmonics"),
        ({"n_harmonics": -3}, "track.n_harmonics"),
        ({"n_harmonics": 10.5}, "track.n_harmonics"),
        ({"omega_l": 0.0}, "track.omega_l"),
        ({"omega_l": -0.1}, "track.omega_l"),
        ({"omega_l": float("nan")}, "track.omega_l"),
        ({"omega_u": 0.0209}, "track.omega_u"),
        ({"omega_u": 0.01}, "track.omega_u"),
        ({"omega_u": float("inf")}, "track.omega_u"),
        ({"n_grid": 7090}, "track.n_grid"),  # must exceed 2 * n_max = 7090
        ({"seed": -1}, "track.seed"),
        ({"seed": 1.5}, "track.seed"),
    ],
)
def test_bad_inputs(kwargs, key):
    args = {"track_class": 6, "seed": 0, **kwargs}
    with pytest.raises(ValueError, match=key):
        generate_profile(**args)


def test_bad_band_variance_inputs():
    with pytest.raises(ValueError, match="track.omega_l"):
        band_variance(6, omega_l=0.0)
    with pytest.raises(ValueError, match="track.omega_u"):
        band_variance(6, omega_l=1.0, omega_u=0.5)
    assert generate_profile(6, 0, n_grid=7091).x_grid.size == 7091  # smallest allowed grid
