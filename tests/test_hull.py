"""Model matrices against hand-computed values; 3-DOF derived from 6-DOF; current."""

import numpy as np
import pytest

from vessels.catalog import RESCUERUNNER
from vessels.hull import RHO_SEA, Model3DOF, coriolis_added_mass, hull_table, nu_dot

M, L, B, T = 435.0, 3.6, 1.5, 0.3  # the Rescuerunner: mass with rider, length, beam, draft


def test_added_mass_matches_strip_theory_by_hand():
    m_a = np.diag(RESCUERUNNER.model6.m_a)
    a, b = T, B / 2
    assert m_a[0] == pytest.approx(0.05 * M)  # Eq. 2.28
    assert m_a[1] == pytest.approx(np.pi * RHO_SEA * a**2 * L / 2)  # 521.66 kg
    assert m_a[1] == pytest.approx(521.66, abs=0.01)
    assert m_a[2] == pytest.approx(np.pi * RHO_SEA * b**2 * L / 2)
    assert m_a[3] == pytest.approx(np.pi * RHO_SEA * (b**2 - a**2) ** 2 * L / 16)
    assert m_a[5] == pytest.approx(b**3 * M / 30 + np.pi * RHO_SEA * a**2 * L**3 / 24)
    assert m_a[5] == pytest.approx(569.51, abs=0.01)


def test_rigid_body_inertia_by_hand():
    m_rb = RESCUERUNNER.model6.m_rb
    assert np.allclose(np.diag(m_rb)[:3], M)
    i_zz = M * (B / 2) ** 2 / 4 + M * L**2 / 12  # Eq. 2.15
    assert m_rb[5, 5] == pytest.approx(i_zz)
    assert m_rb[5, 5] == pytest.approx(530.97, abs=0.01)
    assert np.all(np.diag(m_rb) > 0)
    assert np.count_nonzero(m_rb - np.diag(np.diag(m_rb))) == 0


def test_three_dof_model_is_selected_from_the_six_dof_matrices():
    m6 = RESCUERUNNER.model6
    m3 = RESCUERUNNER.model3
    assert np.allclose(m3.mass_diag, np.diag(m6.mass_matrix)[[0, 1, 5]])


def test_added_mass_coriolis_is_skew_symmetric():
    nu = np.array([3.0, -0.4, 0.1, 0.05, -0.02, 0.3])
    c_a = coriolis_added_mass(RESCUERUNNER.model6.m_a, nu)
    assert np.allclose(c_a, -c_a.T)


@pytest.mark.parametrize("munk", [0.0, 1.0])
def test_vectorised_coriolis_equals_six_dof_matrices(munk):
    """The closed form the world steps equals C(nu) nu of Eq. 2.24 in surge, sway and yaw."""
    m6 = RESCUERUNNER.model6
    base = RESCUERUNNER.model3
    m3 = Model3DOF(base.m_rb_diag, base.m_a_diag, base.damping, munk_factor=munk)
    zero_damping = hull_table([m3])
    zero_damping[5:11] = 0.0  # X_u ... N_rr
    rng = np.random.default_rng(0)
    for _ in range(20):
        u, v, r = rng.normal(size=3) * (5.0, 1.0, 0.5)
        nu6 = np.array([u, v, 0, 0, 0, r])
        c_nu = m6.coriolis(nu6) @ nu6
        expected = -c_nu[[0, 1, 5]]
        expected[2] = -(m6.m_a[1, 1] - m6.m_a[0, 0]) * u * v * munk  # Munk moment scaled
        acc = np.array(nu_dot(zero_damping, 0, u, v, r, 0.0, 0.0, 0.0, 0.0, 0.0))
        assert np.allclose(acc * m3.mass_diag, expected, rtol=1e-9, atol=1e-9)


def test_an_unpowered_hull_drifts_with_the_current():
    hull = hull_table([RESCUERUNNER.model3])
    nu = np.zeros(3)
    u_c, v_c = 0.8, -0.3  # body frame, heading fixed (r = 0)
    for _ in range(20000):
        nu += np.array(nu_dot(hull, 0, *nu, u_c, v_c, 0.0, 0.0, 0.0)) * 0.02
    assert np.allclose(nu[:2], [u_c, v_c], atol=0.02)
