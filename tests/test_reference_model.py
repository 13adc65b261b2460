"""Third-order reference model: a step settles to the input, smoothly."""

import numpy as np
import pytest

from fleet.autopilot.reference_model import coefficients, ref3_step


def response(omega, target, seconds):
    s = np.zeros((3, 1))
    a1, a2, a3 = coefficients(omega, 1.0)
    values, rates = [], []
    for _ in range(int(seconds / 0.02)):
        values.append(ref3_step(s, 0, 0, target, a1, a2, a3, 0.02))
        rates.append(s[1, 0])
    return np.array(values), np.array(rates)


@pytest.mark.parametrize("omega", [0.5, 1.0, 2.0])
def test_step_response_settles_to_the_input(omega):
    out, _ = response(omega, 1.0, 20 / omega)
    assert out[-1] == pytest.approx(1.0, abs=1e-3)
    assert max(out) < 1.0 + 1e-3  # critically damped: no overshoot
    assert np.all(np.diff(out) >= -1e-5)  # monotonic up to the integration error
    assert out[0] < 1e-4  # third order: starts with zero slope and curvature


def test_rates_are_smooth_and_return_to_zero():
    _, rates = response(1.0, np.pi / 2, 40)
    assert max(rates) < np.pi / 2  # no kick: the rate builds up
    assert abs(rates[-1]) < 1e-4
