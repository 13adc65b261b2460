"""LOS angle, the continuous unwrap across +/- pi, turn angle and Gaussian speed."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fleet.autopilot.guidance import (
    ContinuousAngle,
    gaussian_speed,
    los_angle,
    turn_angle,
    wrap_pi,
)


def test_los_angle_is_heading_from_north_clockwise():
    pos = np.zeros((4, 2))
    targets = np.array([[10, 0], [0, 10], [-10, 0], [0, -10]], dtype=float)
    assert np.allclose(los_angle(pos, targets), [0, np.pi / 2, np.pi, -np.pi / 2])


def test_unwrap_has_no_jump_crossing_pi():
    # A target swept round the vessel through south (+/- pi), both ways.
    sweep = np.radians(np.concatenate([np.arange(150, 211, 5), np.arange(210, 149, -5)]))
    wrapped = wrap_pi(sweep)
    assert np.max(np.abs(np.diff(wrapped))) > 6.0  # the raw atan2 does jump
    unwrap = ContinuousAngle(np.array([wrapped[0]]))
    out = np.array([unwrap.update(np.array([a]))[0].copy() for a in wrapped])
    assert np.max(np.abs(np.diff(out))) == pytest.approx(np.radians(5), abs=1e-9)
    assert np.allclose(out, sweep - 2 * np.pi * (sweep[0] > np.pi))


def test_unwrap_starts_on_the_branch_nearest_the_vessel_heading():
    unwrap = ContinuousAngle(np.array([4 * np.pi + 0.1]))  # heading after two full turns
    assert unwrap.update(np.array([0.2]))[0] == pytest.approx(4 * np.pi + 0.2)


@given(st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=200), st.floats(-10, 10))
def test_unwrap_equals_the_sum_of_small_steps(steps, start):
    """For steps smaller than pi, the continuous angle is exactly the running sum."""
    unwrap = ContinuousAngle(np.array([start]))
    truth = start
    for s in steps:
        truth += s
        out = unwrap.update(np.array([wrap_pi(truth)]))[0]
    assert out == pytest.approx(truth, abs=1e-6)


def test_inactive_rows_keep_their_angle():
    unwrap = ContinuousAngle(np.array([0.0, 0.0]))
    out = unwrap.update(np.array([1.0, 1.0]), active=np.array([True, False]))
    assert out.tolist() == [1.0, 0.0]


def test_turn_angle_between_legs():
    leg = np.array([[10.0, 0.0]] * 4)
    out = np.array([[5.0, 0.0], [0.0, 3.0], [-1.0, 0.0], [1.0, -1.0]])
    assert np.allclose(turn_angle(leg, out), [0, np.pi / 2, np.pi, np.pi / 4])


def test_turn_angle_does_not_depend_on_where_the_legs_are():
    """Eq. 3.7 as printed would change with the waypoint's absolute position; ours does not."""
    a = turn_angle(np.array([3.0, 4.0]), np.array([-4.0, 3.0]))
    assert a == pytest.approx(np.pi / 2)


def test_gaussian_speed_profile():
    v = gaussian_speed(np.array([0.0, 1.0, np.pi]), 2.1, 10.0, 1.0)
    assert v[0] == pytest.approx(10.0)
    assert v[1] == pytest.approx(2.1 + 7.9 * np.exp(-1.0))
    assert v[2] == pytest.approx(2.1, abs=0.01)
