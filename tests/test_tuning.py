"""Controller gains from the Nomoto model (thesis Eqs. 3.26-3.32), identified on the world."""

import math

import numpy as np
import pytest

from fleet.autopilot.tuning import (
    first_order_fit,
    heading_gains,
    natural_frequency,
    nomoto,
    nomoto_first_order,
    nomoto_params,
    nomoto_speeds,
)
from fleet.sim.world import World, actuation
from vessels.catalog import CATALOG, RESCUERUNNER
from vessels.waterjet import Actuation


def test_the_fit_recovers_a_first_order_system():
    dt, k, t = 0.02, 0.7, 1.3
    delta = np.where(np.arange(1000) > 50, 0.1, 0.0)
    r = np.zeros(1000)
    for i in range(999):
        r[i + 1] = r[i] + dt * (k * delta[i] - r[i]) / t  # Euler: a = 1 - dt / T
    k_fit, t_fit = first_order_fit(r, delta, dt)
    assert k_fit == pytest.approx(k, rel=1e-9)
    assert t_fit == pytest.approx(-dt / math.log(1 - dt / t), rel=1e-9)


@pytest.mark.parametrize("name", sorted(CATALOG))
def test_the_identified_model_predicts_the_worlds_turn(name):
    """A handlebar step the identification did not see (port, larger): the world's yaw rate
    settles at K delta and reaches 63 % of it about T after the handlebar got there."""
    vt = CATALOG[name]
    u0 = 0.5 * (vt.idle_speed + vt.top_speed)
    k, t = nomoto_first_order(vt, u0)
    w = World([vt], np.array([[0.0, 0.0, 0.0, u0]]), 0.02)
    command = actuation(1, np.ones(1))
    command[Actuation.THROTTLE_PCT] = vt.throttle_holding(u0)
    for _ in range(500):
        w.step(command)
    command[Actuation.HELM_RAD] = math.radians(-10.0)
    rates, bars = [], []
    for _ in range(1000):
        w.step(command)
        rates.append(w.nu[0, 2])
        bars.append(w.prop.handlebar[0])
    rates, bars = np.array(rates), np.array(bars)
    assert rates[-1] == pytest.approx(k * bars[-1], rel=0.1)
    settled = np.argmax(np.abs(bars - bars[-1]) < 1e-9)
    reached = np.argmax(np.abs(rates) >= 0.63 * abs(rates[-1]))
    assert (reached - settled) * 0.02 < 2.0 * t


def test_the_estimators_table_interpolates_the_identified_points():
    q = nomoto_params(RESCUERUNNER)
    speeds = nomoto_speeds(RESCUERUNNER)
    for u in speeds:
        assert nomoto(q, u) == pytest.approx(nomoto_first_order(RESCUERUNNER, u))
    mid = nomoto(q, 0.5 * (speeds[1] + speeds[2]))
    assert mid[0] == pytest.approx(0.5 * (nomoto(q, speeds[1])[0] + nomoto(q, speeds[2])[0]))
    assert nomoto(q, 0.0) == nomoto(q, speeds[0])  # held beyond the ends


def test_steering_gain_grows_with_speed():
    assert nomoto_first_order(RESCUERUNNER, 9.0)[0] > 2 * nomoto_first_order(RESCUERUNNER, 3.0)[0]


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
