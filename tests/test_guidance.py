"""LOS angle, the continuous unwrap across +/- pi, turn angle and Gaussian speed."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from fleet.autopilot.guidance import gaussian_speed, los_angle, turn_angle, unwrap, wrap_pi


def test_los_angle_is_heading_from_north_clockwise():
    assert [los_angle(10, 0), los_angle(0, 10), los_angle(-10, 0), los_angle(0, -10)] == \
        pytest.approx([0, math.pi / 2, math.pi, -math.pi / 2])


def unwrapped(samples, start):
    acc, prev, out = start, wrap_pi(start), []
    for a in samples:
        acc = unwrap(acc, prev, a)
        prev = a
        out.append(acc)
    return np.array(out)


def test_unwrap_has_no_jump_crossing_pi():
    # A target swept round the vessel through south (+/- pi), both ways.
    sweep = np.radians(np.concatenate([np.arange(150, 211, 5), np.arange(210, 149, -5)]))
    wrapped = np.array([wrap_pi(a) for a in sweep])
    assert np.max(np.abs(np.diff(wrapped))) > 6.0  # the raw atan2 does jump
    out = unwrapped(wrapped, wrapped[0])
    assert np.max(np.abs(np.diff(out))) == pytest.approx(np.radians(5), abs=1e-9)
    assert np.allclose(out, sweep)


def test_unwrap_starts_on_the_branch_nearest_the_vessel_heading():
    assert unwrapped([0.2], 4 * math.pi + 0.1)[0] == pytest.approx(4 * math.pi + 0.2)


@given(st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=200), st.floats(-10, 10))
def test_unwrap_equals_the_sum_of_small_steps(steps, start):
    """For steps smaller than pi, the continuous angle is exactly the running sum."""
    truth = start + np.cumsum(steps)
    out = unwrapped([wrap_pi(a) for a in truth], start)
    assert out[-1] == pytest.approx(truth[-1], abs=1e-6)


def test_turn_angle_between_legs():
    assert [turn_angle(10, 0, 5, 0), turn_angle(10, 0, 0, 3), turn_angle(10, 0, -1, 0),
            turn_angle(10, 0, 1, -1)] == pytest.approx([0, math.pi / 2, math.pi, math.pi / 4])


def test_turn_angle_does_not_depend_on_where_the_legs_are():
    """Eq. 3.7 as printed would change with the waypoint's absolute position; ours does not."""
    assert turn_angle(3.0, 4.0, -4.0, 3.0) == pytest.approx(math.pi / 2)


def test_gaussian_speed_profile():
    assert gaussian_speed(0.0, 2.1, 10.0, 1.0) == pytest.approx(10.0)
    assert gaussian_speed(1.0, 2.1, 10.0, 1.0) == pytest.approx(2.1 + 7.9 * math.exp(-1.0))
    assert gaussian_speed(math.pi, 2.1, 10.0, 1.0) == pytest.approx(2.1, abs=0.01)
