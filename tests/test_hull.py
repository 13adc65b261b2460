"""Model matrices against hand-computed values; 3-DOF derived from 6-DOF; current."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vessels.catalog import RESCUERUNNER
from vessels.hull import (
    RHO_SEA,
    Hull,
    Model3DOF,
    clarke_lift_derivatives,
    coriolis_added_mass,
    coriolis_rigid_body,
    cross_flow_integrals,
    hoerner_cross_flow_cd,
    hull_table,
    nu_dot,
)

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


@pytest.mark.parametrize("share", [0.0, 0.5, 1.0])
def test_vectorised_coriolis_equals_six_dof_matrices(share):
    """The closed form the world steps equals C(nu) nu = (C_RB + f C_A)(nu) nu of Eq. 2.24 in
    surge, sway and yaw, with f the share of C_A kept (0 in the catalog: cut whole)."""
    m6 = RESCUERUNNER.model6
    base = RESCUERUNNER.model3
    m3 = Model3DOF(base.m_rb_diag, base.m_a_diag, base.damping, added_coriolis=share)
    no_damping = hull_table([m3])
    no_damping[[Hull.X_U, Hull.X_UU, Hull.Y_V, Hull.N_R, Hull.Y_UV, Hull.Y_UR, Hull.N_UV,
                Hull.N_UR, Hull.FIN_Y_UV, Hull.FIN_Y_UR, Hull.FIN_N_UV, Hull.FIN_N_UR,
                Hull.CROSS_FLOW]] = 0.0
    rng = np.random.default_rng(0)
    for _ in range(20):
        u, v, r = rng.normal(size=3) * (5.0, 1.0, 0.5)
        nu6 = np.array([u, v, 0, 0, 0, r])
        c_nu = (coriolis_rigid_body(m6.m, m6.inertia, nu6)
                + share * coriolis_added_mass(m6.m_a, nu6)) @ nu6
        acc = np.array(nu_dot(no_damping, 0, u, v, r, 0.0, 0.0, 0.0, 0.0, 0.0))
        assert np.allclose(acc * m3.mass_diag, -c_nu[[0, 1, 5]], rtol=1e-9, atol=1e-9)
        assert np.dot(acc * m3.mass_diag, [u, v, r]) == pytest.approx(0.0, abs=1e-9)  # no work


@settings(deadline=None)  # the first call compiles
@given(v=st.floats(-5, 5), r=st.floats(-2, 2))
def test_cross_flow_integrals_in_closed_form_equal_the_strip_sum(v, r):
    """Fossen's strip sum of |v + x r| (v + x r) over the length, with 4000 strips."""
    length = 3.6
    x = (np.arange(4000) + 0.5) / 4000 * length - length / 2
    g = v + x * r
    dx = length / 4000
    i0, i1 = cross_flow_integrals(v, r, length)
    scale = (abs(v) + abs(r) * length) ** 2 * length + 1e-12  # below it: underflow
    assert i0 == pytest.approx(np.sum(np.abs(g) * g) * dx, abs=1e-5 * scale)
    assert i1 == pytest.approx(np.sum(x * np.abs(g) * g) * dx, abs=1e-5 * scale * length)


def test_clarke_derivatives_by_hand():
    """Clarke et al. (1983) for the Rescuerunner: S = pi (T/L)^2, B/T = 5, B/L = 5/12."""
    cb = RESCUERUNNER.geometry.block_coefficient
    assert cb == pytest.approx(435 / RHO_SEA / (L * B * T))
    s = np.pi * (T / L) ** 2
    y_v, y_r, n_v, n_r = clarke_lift_derivatives(L, B, T, cb)
    assert y_v == pytest.approx(-s * (1 + 0.4 * cb * 5))
    assert y_r == pytest.approx(-s * (-0.5 + 2.2 * 5 / 12 - 0.08 * 5))
    assert n_v == pytest.approx(-s * (0.5 + 2.4 * T / L))
    assert n_r == pytest.approx(-s * (0.25 + 0.039 * 5 - 0.56 * 5 / 12))
    assert hoerner_cross_flow_cd(B, T) == pytest.approx(0.61, abs=0.01)  # B/2T = 2.5


def test_an_unpowered_hull_drifts_with_the_current():
    hull = hull_table([RESCUERUNNER.model3])
    nu = np.zeros(3)
    u_c, v_c = 0.8, -0.3  # body frame, heading fixed (r = 0)
    for _ in range(20000):
        nu += np.array(nu_dot(hull, 0, *nu, u_c, v_c, 0.0, 0.0, 0.0)) * 0.02
    assert np.allclose(nu[:2], [u_c, v_c], atol=0.02)
