"""Water jet forces, throttle potentiometer mapping, handlebar motor with IR counter."""

import numpy as np
import pytest

from vessels.waterjet import (
    Propulsion,
    jet_forces,
    pot_byte_to_throttle_pct,
    quantise_throttle_pct,
    throttle_pct_to_pot_byte,
)


def test_potentiometer_mapping_of_appendix_b():
    # 0 %: (0.9 - 0.0957) / 0.0308 = 26.1 -> 26; 100 %: (4.5 - 0.0957) / 0.0308 = 143.0 -> 142/143
    assert throttle_pct_to_pot_byte(0.0) == 26
    assert throttle_pct_to_pot_byte(50.0) == int((0.036 * 50 + 0.9 - 0.0957) / 0.0308)
    assert throttle_pct_to_pot_byte(100.0) in (142, 143)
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
    return Propulsion(
        thrust_idle=[100.0], thrust_max=[2500.0], engine_tau=[0.5], jet_arm=[1.5],
        handlebar_max=np.radians([30.0]), handlebar_rate=np.radians([rate_deg_s]),
        counts_per_rad=[np.degrees(1.0) / 0.66], deadband_counts=[1.0], nozzle_ratio=[0.8])


def test_handlebar_motor_slews_and_settles_within_the_deadband():
    prop = make_prop()
    target = np.radians([20.0])
    prop.step(0.1, np.array([0.0]), target)
    assert np.degrees(prop.handlebar[0]) == pytest.approx(4.5, abs=1e-9)  # 45 deg/s for 0.1 s
    for _ in range(100):
        prop.step(0.02, np.array([0.0]), target)
    assert prop.motor_dir[0] == 0
    assert abs(np.degrees(prop.handlebar[0]) - 20.0) <= 2 * 0.66
    assert prop.pulse_count[0] == round(np.degrees(prop.handlebar[0]) / 0.66)
    assert np.degrees(prop.nozzle[0]) == pytest.approx(0.8 * np.degrees(prop.handlebar[0]))


def test_handlebar_stops_at_its_mechanical_limit():
    prop = make_prop()
    for _ in range(200):
        prop.step(0.02, np.array([0.0]), np.radians([90.0]))
    bar = np.degrees(prop.handlebar[0])
    assert 30.0 - 0.66 <= bar <= 30.0  # within one count of the stop, never past it


def test_engine_lag_and_stopped_engine():
    prop = make_prop()
    prop.step(0.5, np.array([100.0]), np.zeros(1))
    assert 0 < prop.thrust[0] < 2500.0  # first-order lag, not instant
    for _ in range(200):
        prop.step(0.02, np.array([100.0]), np.zeros(1))
    assert prop.thrust[0] == pytest.approx(100 + 2400 * quantise_throttle_pct(100.0) / 100,
                                           rel=1e-3)
    prop.engine_on[:] = 0.0
    for _ in range(200):
        prop.step(0.02, np.array([100.0]), np.zeros(1))
    assert prop.thrust[0] == pytest.approx(0.0, abs=1.0)
