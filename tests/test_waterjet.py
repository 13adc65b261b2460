"""Water jet forces, throttle potentiometer mapping, handlebar motor with IR counter."""

import numpy as np
import pytest

from fleet.world import actuation
from vessels.waterjet import (
    Actuation,
    JetParam,
    Propulsion,
    jet_forces,
    pot_byte_to_throttle_pct,
    quantise_throttle_pct,
    throttle_pct_to_pot_byte,
)


def test_potentiometer_mapping_of_appendix_b():
    # 0 %: (0.9 - 0.0957) / 0.0308 = 26.1 -> 26; 100 %: (4.5 - 0.0957) / 0.0308 = 142.997 -> 142
    assert throttle_pct_to_pot_byte(0.0) == 26
    assert throttle_pct_to_pot_byte(50.0) == int((0.036 * 50 + 0.9 - 0.0957) / 0.0308)
    assert throttle_pct_to_pot_byte(100.0) == 142
    assert throttle_pct_to_pot_byte(150.0) == throttle_pct_to_pot_byte(100.0)  # clipped


def test_throttle_is_quantised_to_pot_steps():
    pct = np.linspace(0, 100, 1001)
    q = np.array([quantise_throttle_pct(p) for p in pct])
    step = 0.0308 / 0.036 * 100 / 100  # one byte in per cent
    assert np.all(q <= pct + 1e-9)
    assert np.all(pct - q < step + 1e-9)
    assert len(np.unique(q)) < 130
    assert pot_byte_to_throttle_pct(0) == 0.0


def test_jet_straight_ahead_pushes_only_in_surge():
    assert np.allclose(jet_forces(1000.0, 0.0, 1.5), (1000.0, 0.0, 0.0))


def test_positive_nozzle_turns_to_starboard():
    x, y, n = jet_forces(1000.0, np.radians(10.0), 1.5)
    assert x == pytest.approx(1000 * np.cos(np.radians(10)))
    assert y < 0 and n > 0  # stern pushed to port, bow swings to starboard
    assert n == pytest.approx(-1.5 * y)


def make_prop(rate_deg_s=45.0):
    p = JetParam.zeros(1)
    for field, value in {JetParam.T_IDLE: 100.0, JetParam.T_SPAN: 2400.0,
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
    prop.step(0.1, command(helm_deg=20.0))
    assert np.degrees(prop.handlebar[0]) == pytest.approx(4.5, abs=1e-9)  # 45 deg/s for 0.1 s
    for _ in range(100):
        prop.step(0.02, command(helm_deg=20.0))
    assert prop.motor_dir[0] == 0
    assert abs(np.degrees(prop.handlebar[0]) - 20.0) <= 2 * 0.66
    assert prop.pulse_count[0] == round(np.degrees(prop.handlebar[0]) / 0.66)
    assert np.degrees(prop.nozzle[0]) == pytest.approx(0.8 * np.degrees(prop.handlebar[0]))


def test_a_board_drives_the_motor_itself():
    prop = make_prop()
    drive = command(helm_deg=20.0)
    drive[Actuation.MOTOR] = -1.0  # the board's drive, whatever the helm target says
    prop.step(0.1, drive)
    assert np.degrees(prop.handlebar[0]) == pytest.approx(-4.5, abs=1e-9)
    assert prop.motor_dir[0] == -1


def test_handlebar_stops_at_its_mechanical_limit():
    prop = make_prop()
    for _ in range(200):
        prop.step(0.02, command(helm_deg=90.0))
    bar = np.degrees(prop.handlebar[0])
    assert 30.0 - 0.66 <= bar <= 30.0  # within one count of the stop, never past it


def test_engine_lag_and_stopped_engine():
    prop = make_prop()
    prop.step(0.5, command(100.0))
    assert 0 < prop.thrust[0] < 2500.0  # first-order lag, not instant
    for _ in range(200):
        prop.step(0.02, command(100.0))
    assert prop.thrust[0] == pytest.approx(100 + 2400 * quantise_throttle_pct(100.0) / 100,
                                           rel=1e-3)
    for _ in range(200):
        prop.step(0.02, command(100.0, engine=0.0))
    assert prop.thrust[0] == pytest.approx(0.0, abs=1.0)
    assert prop.engine_on[0] == 0.0
