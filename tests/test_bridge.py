"""FE beam: static deflection, frequencies vs analytic, Rayleigh damping, shape functions."""
import numpy as np
import pytest
from conftest import EI, F1, MASS, P_SPRUNG, L

import vbi
from vbi.bridge import hermite, rayleigh_coefficients, shape_at
from vbi.bridge.beam import build_beam, make_bridge_model
from vbi.system import build_system


def static_midspan(beam, x_load, P=1.0, x_out=None):
    f = beam.free
    F = P * beam.interpolation_vector(x_load)
    u = np.zeros(F.size)
    u[f] = np.linalg.solve(beam.K[np.ix_(f, f)], F[f])
    return beam.interpolation_vector(x_load if x_out is None else x_out) @ u


def test_static_midspan_deflection_simply_supported():
    # Hermite elements are exact for point loads at nodes: PL^3/48EI = 2.20615 mm
    beam = build_beam([L], EI, MASS, 10)
    d = static_midspan(beam, L / 2, P_SPRUNG)
    assert d == pytest.approx(P_SPRUNG * L**3 / (48 * EI), rel=1e-10)
    assert d * 1e3 == pytest.approx(2.20615, abs=5e-6)


def test_static_deflection_off_node_and_continuous():
    # load between nodes, simply supported: Pab(L^2-a^2-b^2)/(6 L EI) at the load (a=7.3 m)
    a = 7.3
    b = L - a
    beam = build_beam([L], EI, MASS, 20)
    exact = a * b * (L**2 - a**2 - b**2) / (6 * L * EI)
    # the cubic interpolation of the FE field between nodes is within 0.1 % here
    assert static_midspan(beam, a) == pytest.approx(exact, rel=1e-3)
    # two equal continuous spans, load at the middle of span 1: 23 P L^3 / (1536 EI)
    two = build_beam([L, L], EI, MASS, 10)
    assert static_midspan(two, L / 2) == pytest.approx(23 * L**3 / (1536 * EI), rel=1e-10)


def test_frequencies_default_mesh_within_0p1_percent():
    system = build_system(vbi.compose([]))
    f = system.bridge.freqs[:3]
    exact = F1 * np.arange(1, 4) ** 2
    assert F1 == pytest.approx(4.77785, abs=1e-5)
    np.testing.assert_allclose(f, exact, rtol=1e-3)
    assert system.bridge.f_cut_en == pytest.approx(f[2])   # f3 = 43 Hz > 30 Hz > 1.5 f1


def test_frequency_convergence_rate():
    # Hermite-cubic consistent-mass eigenvalue error ~ h^4: halving h divides the error by ~16
    exact = 9 * F1
    err = [build_beam([L], EI, MASS, n).modes(3)[0][2] / exact - 1 for n in (8, 16)]
    assert all(e > 0 for e in err)                 # consistent mass: upper bound
    assert np.log2(err[0] / err[1]) == pytest.approx(4.0, abs=0.15)


def test_continuous_two_span_frequencies():
    # equal spans: mode 1 = simply supported span frequency; mode 2 = propped-cantilever
    # frequency (beta L = 3.9266), i.e. f2 / f1 = (3.9266 / pi)^2
    f, _ = build_beam([L, L], EI, MASS, 20).modes(2)
    assert f[0] == pytest.approx(F1, rel=1e-4)
    assert f[1] / f[0] == pytest.approx((3.926602 / np.pi) ** 2, rel=1e-4)


def test_rayleigh_coefficients_and_modal_damping():
    beam = build_beam([L], EI, MASS, 20)
    br = make_bridge_model(beam, 0.03, None, L / 2)
    w = 2 * np.pi * br.freqs[:2]
    a0, a1 = br.rayleigh
    assert a0 == pytest.approx(2 * 0.03 * w[0] * w[1] / (w[0] + w[1]), rel=1e-12)   # Eq. 2.9
    assert a1 == pytest.approx(2 * 0.03 / (w[0] + w[1]), rel=1e-12)
    phi = br.phi[beam.free][:, :3]
    zeta = np.diag(phi.T @ br.C @ phi) / (2 * 2 * np.pi * br.freqs[:3])
    np.testing.assert_allclose(zeta[:2], 0.03, rtol=1e-9)
    assert zeta[2] > 0.03      # Rayleigh over-damps higher modes
    # different ratios on two modes (Eq. 2.8): zeta(w) = a0 / (2 w) + a1 w / 2 hits both
    b0, b1 = rayleigh_coefficients(0.02, 0.05, 10.0, 40.0)
    assert b0 / 20 + b1 * 5 == pytest.approx(0.02, rel=1e-12)
    assert b0 / 80 + b1 * 20 == pytest.approx(0.05, rel=1e-12)


def test_hermite_shape_functions():
    xi = np.linspace(0, 1, 11)
    N = hermite(xi, 2.0)
    np.testing.assert_allclose(N[:, 0, 0] + N[:, 0, 2], 1.0)          # rigid translation
    # rigid rotation w = x: DOFs (0, 1, h, 1) interpolate exactly
    np.testing.assert_allclose(N[:, 0, 1] + 2.0 * N[:, 0, 2] + N[:, 0, 3], 2.0 * xi, atol=1e-12)
    eps = 1e-6
    d = (hermite(xi + eps, 2.0)[:, 0] - hermite(xi - eps, 2.0)[:, 0]) / (2 * eps) / 2.0
    np.testing.assert_allclose(d, N[:, 1], atol=1e-7)
    d2 = (hermite(xi + eps, 2.0)[:, 1] - hermite(xi - eps, 2.0)[:, 1]) / (2 * eps) / 2.0
    np.testing.assert_allclose(d2, N[:, 2], atol=1e-6)


def test_modal_model_is_mass_normalised():
    beam = build_beam([L], EI, MASS, 20)
    br = make_bridge_model(beam, 0.0, 5, L / 2)
    np.testing.assert_allclose(br.T.T @ beam.M @ br.T, np.eye(5), atol=1e-10)
    np.testing.assert_allclose(np.diag(br.K), (2 * np.pi * br.freqs[:5]) ** 2, rtol=1e-10)
    # mode 1 at midspan: sqrt(2 / (m L)) for the mass-normalised sine
    assert abs(br.w_out[0]) == pytest.approx(np.sqrt(2 / (MASS * L)), rel=1e-4)


def _continuous_exact_frequencies(spans, EI, m, n):
    """The first ``n`` bending frequencies [Hz] of a continuous beam pinned at every support, from
    the exact Euler-Bernoulli solution: per span w = a sin bx + b cos bx + c sinh bx + d cosh bx,
    with w = 0 at every support, zero end moments and continuous slope and moment over the inner
    supports; the frequencies are the roots in b of the 4n x 4n determinant."""
    ns = len(spans)

    def det(beta):
        A = np.zeros((4 * ns, 4 * ns))
        row = 0

        def basis(x, d):           # d-th x-derivative of (sin, cos, sinh, cosh)(beta x)
            s, c, sh, ch = np.sin(beta * x), np.cos(beta * x), np.sinh(beta * x), np.cosh(beta * x)
            return beta**d * np.array([[s, c, sh, ch], [c, -s, ch, sh], [-s, -c, sh, ch], [-c, s, ch, sh]][d])

        for s, Ls in enumerate(spans):
            for x in (0.0, Ls):                        # w = 0 at both ends of every span
                A[row, 4 * s:4 * s + 4] = basis(x, 0)
                row += 1
        A[row, 0:4] = basis(0.0, 2)                    # free rotation at the two ends
        A[row + 1, 4 * ns - 4:] = basis(spans[-1], 2)
        row += 2
        for s in range(ns - 1):                        # slope and moment continuous over a support
            for d in (1, 2):
                A[row, 4 * s:4 * s + 4] = basis(spans[s], d)
                A[row, 4 * s + 4:4 * s + 8] = -basis(0.0, d)
                row += 1
        # columns scaled so the hyperbolic terms do not swamp the determinant's sign changes
        return np.linalg.det(A / np.maximum(np.abs(A).max(axis=0), 1e-300))

    betas, roots = np.linspace(0.2, 12.0, 6000) * np.pi / max(spans), []
    vals = [det(b) for b in betas]
    for b0, b1, v0, v1 in zip(betas, betas[1:], vals, vals[1:]):
        if np.sign(v0) != np.sign(v1) and len(roots) < n:
            from scipy.optimize import brentq
            roots.append(brentq(det, b0, b1, xtol=1e-14))
    return np.array(roots) ** 2 * np.sqrt(EI / m) / (2 * np.pi)


@pytest.mark.parametrize("preset", ["hsr_40m", "continuous_3span"])
def test_bridge_presets_frequencies_against_the_exact_beam(preset):
    # the presets' automatic mesh gives their first three bending frequencies within 1e-4 of the
    # exact continuous-beam solution (measured: 2.3e-5 on f3 of hsr_40m; the mesh is chosen for
    # 0.1 % on the highest retained mode, and Hermite elements converge like h^4 below it)
    from vbi.bridge import build_bridge
    from vbi.system import plain

    cfg = plain(vbi.compose([f"bridge={preset}", "speed_kmh=200"]))
    b = cfg["bridge"]
    exact = _continuous_exact_frequencies(b["spans"], b["E"] * b["I"], b["mass_per_length"], 3)
    model = build_system(vbi.compose([f"bridge={preset}", "vehicle=rail_car_10dof", "speed_kmh=200"])).bridge
    np.testing.assert_allclose(model.freqs[:3], exact, rtol=1e-4)
    if preset == "hsr_40m":       # and the closed form pi / (2 L^2) sqrt(EI / m) of one span
        assert exact[0] == pytest.approx(np.pi / (2 * 40.0**2) * np.sqrt(3.6e10 * 8.8 / 25000.0), rel=1e-10)
    assert build_bridge(cfg).freqs[0] == pytest.approx(exact[0], rel=1e-4)


@pytest.mark.parametrize("bridge", ["thesis_25m", "continuous_3span"])
def test_run_deck_table_holds_the_dense_tables_values_on_the_bridge(bridge):
    # a run keeps the Hermite values of the wheels on the bridge only, found element by element
    # from each wheel's last: the elements and values of a searchsorted lookup (shape_at), for a
    # train's positions, random ones (any order) and the nodes themselves; the dense point-wise
    # tables hold the same values, zero off the bridge
    s = build_system(vbi.compose([f"bridge={bridge}", "vehicle=train", "vehicle.n_cars=2"]))
    br = s.bridge
    nodes = np.asarray(br.beam.node_x, dtype=float)
    rng = np.random.default_rng(7)
    back_and_forth = np.repeat(np.r_[nodes, nodes[::-1]][:, None], 3, 1)
    for x in (s.geo.x, rng.uniform(-5.0, br.length + 5.0, (400, 5)), back_and_forth):
        on = (x >= nodes[0]) & (x <= nodes[-1])
        e_ref, N_ref = shape_at(nodes, x[on])
        elem2, start, N2 = br.deck_table(x)
        assert np.array_equal(elem2[on], e_ref) and np.all(elem2[~on] == -1)
        assert np.array_equal(start, np.r_[0, np.cumsum(np.sum(on, axis=1))])
        assert np.array_equal(N2, N_ref)
        elem, N = br.contact_tables(x)
        assert np.array_equal(elem, elem2) and np.array_equal(N[on], N_ref) and not np.any(N[~on])
    assert 0.2 < np.mean(s.geo.elem >= 0) < 0.8 and s.geo.N.shape[0] == np.sum(s.geo.elem >= 0)
    # the static deflection is the same from either table
    u_dense = br.static_deflection(*br.contact_tables(s.geo.x), s.static_loads)
    u_run = br.static_deflection(s.geo.elem, s.geo.N, s.static_loads, s.geo.start)
    assert np.array_equal(u_run, u_dense) and np.max(np.abs(u_run)) > 1e-4
