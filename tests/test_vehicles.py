"""Vehicle matrices derived from springs: symmetry, rigid-body modes, static loads, frequencies."""
import numpy as np
import pytest

from vbi.discretisation import vehicle_max_frequency
from vbi.vehicles import GRAVITY
from vbi.vehicles.generic import generic
from vbi.vehicles.rail_car_10dof import rail_car_10dof
from vbi.vehicles.sprung_mass import sprung_mass


def rigid_modes_10dof(lc=8.875, lt=1.5):
    """Rigid bounce and pitch of the whole car: a point s ahead of the centre moves u + s theta."""
    s_bogie = [lc, -lc]
    s_wheel = [lc + lt, lc - lt, -lc + lt, -lc - lt]
    bounce = np.array([1, 0, 1, 0, 1, 0, 1, 1, 1, 1], dtype=float)
    pitch = np.array([0, 1, s_bogie[0], 1, s_bogie[1], 1, *s_wheel])
    return bounce, pitch


def test_rail_car_matrices():
    v = rail_car_10dof()
    for A in (v.K, v.C):
        np.testing.assert_allclose(A, A.T)
        assert np.all(np.linalg.eigvalsh(A) > -1e-6 * np.abs(A).max())
    bounce, pitch = rigid_modes_10dof()
    # pitch couples through the *difference* of front and rear displacements (the thesis's
    # Eqs. 4.5, 4.7, 4.9 print sums: errata). Zero-energy modes of the free car: whole-car
    # bounce and pitch, and each bogie pitching rigidly with its two wheelsets (the secondary
    # spring sits at the bogie centre): exactly four.
    bogie1 = np.array([0, 0, 0, 1, 0, 0, 1.5, -1.5, 0, 0])
    bogie2 = np.array([0, 0, 0, 0, 0, 1, 0, 0, 1.5, -1.5])
    for mode in (bounce, pitch, bogie1, bogie2):
        np.testing.assert_allclose(v.K @ mode, 0, atol=1e-4)
        np.testing.assert_allclose(v.C @ mode, 0, atol=1e-6)
    assert np.sum(np.abs(np.linalg.eigvalsh(v.K)) < 1e-3) == 4
    # spot entries of the printed matrices whose signs are right in the thesis
    k1, k2, lc, lt = 807.5e3, 182.7e3, 8.875, 1.5
    assert v.K[0, 0] == pytest.approx(2 * k2)
    assert v.K[1, 1] == pytest.approx(2 * k2 * lc**2)
    assert v.K[1, 2] == pytest.approx(-k2 * lc) and v.K[1, 4] == pytest.approx(k2 * lc)
    assert v.K[2, 2] == pytest.approx(k2 + 2 * k1)
    assert v.K[3, 6] == pytest.approx(-k1 * lt) and v.K[3, 7] == pytest.approx(k1 * lt)
    # bogie 2 pitch vs wheelsets 3, 4: opposite signs (the thesis prints -, -)
    assert v.K[5, 8] == pytest.approx(-k1 * lt) and v.K[5, 9] == pytest.approx(k1 * lt)


def test_rail_car_static_wheel_loads():
    v = rail_car_10dof()
    u, lam = v.static_state(np.zeros(4))
    # (m_c/4 + m_t/2 + m_w) g = 113.016 kN per wheelset (the thesis's F_self is a typo)
    np.testing.assert_allclose(lam, (34230 / 4 + 2760 / 2 + 1583) * GRAVITY, rtol=1e-12)
    assert lam[0] == pytest.approx(113016.0, abs=1.0)
    assert np.sum(lam) == pytest.approx(v.total_mass * GRAVITY)
    np.testing.assert_allclose(u[1::2][:3], 0, atol=1e-12)   # symmetric car: no static pitch


def test_sprung_mass_frequency_and_loads():
    v = sprung_mass()
    assert vehicle_max_frequency(v) == pytest.approx(2.6507, abs=1e-4)
    _, lam = v.static_state(np.zeros(1))
    assert lam[0] == pytest.approx((5750 + 0.01) * GRAVITY)


def test_generic_vehicle_reorders_and_matches_sprung_mass():
    k = 1.595e6
    g = generic([[0.01, 0], [0, 5750]], [[0, 0], [0, 0]], [[k, -k], [-k, k]], contact_dofs=[0],
                axle_offsets=[0.0], body_dof=1, dof_names=["wheel", "body"])
    s = sprung_mass()
    np.testing.assert_allclose(g.M, s.M)
    np.testing.assert_allclose(g.K, s.K)
    assert g.dof_names == ("body", "wheel") and g.body_dof == 0
    assert g.primary_stiffness == pytest.approx(k)
    np.testing.assert_allclose(g.gravity, s.gravity)
