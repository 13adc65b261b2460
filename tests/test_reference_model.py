"""Third-order reference model: a step settles to the input, smoothly."""

import numpy as np
import pytest

from fleet.autopilot.reference_model import ReferenceModel3


@pytest.mark.parametrize("omega", [0.5, 1.0, 2.0])
def test_step_response_settles_to_the_input(omega):
    ref = ReferenceModel3(np.zeros(1), np.array([omega]), np.array([1.0]))
    out = [ref.step(np.array([1.0]), 0.02)[0] for _ in range(int(20 / omega / 0.02))]
    assert out[-1] == pytest.approx(1.0, abs=1e-3)
    assert max(out) < 1.0 + 1e-3  # critically damped: no overshoot
    assert np.all(np.diff(out) >= -1e-5)  # monotonic up to the integration error
    # third order: starts with zero slope and zero curvature
    assert out[0] < 1e-4


def test_rates_are_smooth_and_return_to_zero():
    ref = ReferenceModel3(np.zeros(1), np.array([1.0]), np.array([1.0]))
    rates = []
    for _ in range(2000):
        ref.step(np.array([np.pi / 2]), 0.02)
        rates.append(ref.rate[0])
    assert max(rates) < np.pi / 2  # no kick: the rate builds up
    assert abs(rates[-1]) < 1e-4
