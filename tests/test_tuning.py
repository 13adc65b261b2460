"""Controller gains from the Nomoto model (thesis Eqs. 3.26-3.32), checked by hand."""

import math

import pytest

from fleet.autopilot.tuning import heading_gains, natural_frequency, nomoto_first_order
from vessels.catalog import RESCUERUNNER, steady_thrust


def test_nomoto_of_the_decoupled_yaw_equation():
    """With the Munk moment off, r obeys (I_zz + A66) r_dot + N_r r = l T0 n delta exactly."""
    rr = RESCUERUNNER
    u0 = 5.0
    k, t = nomoto_first_order(rr, u0)
    t0 = steady_thrust(*rr.surge_damping, u0)
    n_r = rr.model3.damping.d_lin[2]
    assert k == pytest.approx(rr.jet_arm * t0 * rr.nozzle_ratio / n_r)
    assert t == pytest.approx(rr.model3.mass_diag[2] / n_r)


def test_steering_gain_grows_with_speed():
    assert nomoto_first_order(RESCUERUNNER, 9.0)[0] > 3 * nomoto_first_order(RESCUERUNNER, 3.0)[0]


def test_pole_placement_gains():
    k, t = nomoto_first_order(RESCUERUNNER, 3.0)
    m = t / k
    w = natural_frequency(0.8, 0.8)
    # Eq. 3.29 for zeta = 0.8: w_n = w_b / sqrt(1 - 1.28 + sqrt(1.6384 - 2.56 + 2))
    assert w == pytest.approx(0.8 / math.sqrt(-0.28 + math.sqrt(1.0784)))
    g = heading_gains(RESCUERUNNER, 3.0, 0.8, 0.8)
    assert g.kp == pytest.approx(m * w**2)
    assert g.ki == pytest.approx(w * g.kp / 10)
    assert g.kd == pytest.approx(2 * m * 0.8 * w - 1 / k)
