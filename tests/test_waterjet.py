"""Water jet forces, throttle potentiometer mapping, handlebar motor with IR counter."""

import numpy as np
import pytest

from fleet.sim.world import actuation
from vessels.catalog import CATALOG
from vessels.momentum import jet_speed_for, jet_thrust
from vessels.waterjet import (
    Actuation,
    JetParam,
    Propulsion,
    engine_throttle_pct,
    jet_forces,
    pot_byte_to_throttle_pct,
    throttle_pct_to_pot_byte,
)


def test_potentiometer_mapping_of_appendix_b():
    # 0 %: (0.9 - 0.0957) / 0.0308 = 26.1 -> 26; 100 %: (4.5 - 0.0957) / 0.0308 = 142.997 -> 142
    assert throttle_pct_to_pot_byte(0.0) == 26
    assert throttle_pct_to_pot_byte(50.0) == int((0.036 * 50 + 0.9 - 0.0957) / 0.0308)
    assert throttle_pct_to_pot_byte(100.0) == 142
    assert throttle_pct_to_pot_byte(150.0) == throttle_pct_to_pot_byte(100.0)  # clipped


def test_the_engine_sees_the_throttle_in_pot_steps_from_idle_to_full():
    pct = np.linspace(0, 100, 1001)
    q = np.array([engine_throttle_pct(p) for p in pct])
    assert q[0] == 0.0 and q[-1] == 100.0  # the top byte is full throttle, not 99.15 %
    assert np.all(np.diff(q) >= 0)
    assert len(np.unique(q)) == 142 - 26 + 1
    assert np.all(np.abs(q - pct) < 100 / 116 + 0.2)  # within a byte of what was asked
    assert pot_byte_to_throttle_pct(0) == 0.0
    for byte in range(26, 143):
        assert throttle_pct_to_pot_byte(pot_byte_to_throttle_pct(byte)) == byte


@pytest.mark.parametrize("name", sorted(CATALOG))
def test_jet_thrust_falls_with_speed_from_its_bollard_pull(name):
    vt = CATALOG[name]
    a, v_j = vt.jet_rho_area, vt.jet_speed_max
    assert jet_thrust(a, v_j, vt.top_speed) == pytest.approx(vt.thrust_max)
    assert vt.bollard_pull == pytest.approx(jet_thrust(a, v_j, 0.0))
    assert vt.bollard_pull > 1.5 * vt.thrust_max
    assert jet_thrust(a, vt.jet_speed_idle, vt.idle_speed) == pytest.approx(vt.thrust_idle)
    assert jet_speed_for(a, vt.thrust_max, vt.top_speed) == pytest.approx(v_j)


def test_jet_straight_ahead_pushes_only_in_surge():
    assert np.allclose(jet_forces(1000.0, 0.0, 1.5), (1000.0, 0.0, 0.0))


def test_positive_nozzle_turns_to_starboard():
    x, y, n = jet_forces(1000.0, np.radians(10.0), 1.5)
    assert x == pytest.approx(1000 * np.cos(np.radians(10)))
    assert y < 0 and n > 0  # stern pushed to port, bow swings to starboard
    assert n == pytest.approx(-1.5 * y)


def make_prop(rate_deg_s=45.0):
    p = JetParam.zeros(1)
    for field, value in {JetParam.JET_IDLE: 7.0, JetParam.JET_SPAN: 30.0,
                         JetParam.RHO_AREA: 4.0,
                         JetParam.ENGINE_TAU: 0.5, JetParam.JET_ARM: 1.5,
                         JetParam.BAR_MAX: np.radians(30.0),
                         JetParam.BAR_RATE: np.radians(rate_deg_s),
                         JetParam.COUNTS_PER_RAD: np.degrees(1.0) / 0.66,
                         JetParam.DEADBAND: 1.0, JetParam.NOZZLE_RATIO: 0.8}.items():
        p[field] = value
    return Propulsion(p)



def command(throttle_pct=0.0, helm_deg=0.0, engine=1.0):
    """One vessel's actuator command: the plant's servo chases helm_deg."""
    c = actuation(1, np.array([engine]))
    c[Actuation.THROTTLE_PCT], c[Actuation.HELM_RAD] = throttle_pct, np.radians(helm_deg)
    return c


def test_handlebar_motor_slews_and_settles_within_the_deadband():
    prop = make_prop()
    prop.step(0.1, command(helm_deg=20.0), np.zeros(1))
    assert np.degrees(prop.handlebar[0]) == pytest.approx(4.5, abs=1e-9)  # 45 deg/s for 0.1 s
    for _ in range(100):
        prop.step(0.02, command(helm_deg=20.0), np.zeros(1))
    assert prop.motor_dir[0] == 0
    assert abs(np.degrees(prop.handlebar[0]) - 20.0) <= 2 * 0.66
    assert prop.pulse_count[0] == round(np.degrees(prop.handlebar[0]) / 0.66)
    assert np.degrees(prop.nozzle[0]) == pytest.approx(0.8 * np.degrees(prop.handlebar[0]))


def test_a_board_drives_the_motor_itself():
    prop = make_prop()
    drive = command(helm_deg=20.0)
    drive[Actuation.MOTOR] = -1.0  # the board's drive, whatever the helm target says
    prop.step(0.1, drive, np.zeros(1))
    assert np.degrees(prop.handlebar[0]) == pytest.approx(-4.5, abs=1e-9)
    assert prop.motor_dir[0] == -1


def test_handlebar_stops_at_its_mechanical_limit():
    prop = make_prop()
    for _ in range(200):
        prop.step(0.02, command(helm_deg=90.0), np.zeros(1))
    bar = np.degrees(prop.handlebar[0])
    assert 30.0 - 0.66 <= bar <= 30.0  # within one count of the stop, never past it


def test_engine_lag_and_stopped_engine():
    prop = make_prop()
    at_rest = np.zeros(1)
    prop.step(0.1, command(100.0), at_rest)
    assert 0 < prop.thrust[0] < 4.0 * 37.0**2  # first-order lag, not instant
    for _ in range(200):
        prop.step(0.02, command(100.0), at_rest)
    assert prop.thrust[0] == pytest.approx(4.0 * 37.0**2, rel=1e-3)  # bollard pull
    prop.step(0.02, command(100.0), np.array([10.0]))
    assert prop.thrust[0] == pytest.approx(4.0 * 37.0 * 27.0, rel=1e-3)  # less when moving
    for _ in range(200):
        prop.step(0.02, command(100.0, engine=0.0), at_rest)
    assert prop.thrust[0] == pytest.approx(0.0, abs=1.0)
    assert prop.engine_on[0] == 0.0
