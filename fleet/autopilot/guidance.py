"""Line-of-sight guidance for N vessels: LOS angle, its continuous unwrap, speed from turn angle.

Thesis 3.2.2-3.2.4 and appendix A.
"""

from __future__ import annotations

import numpy as np


def wrap_pi(angle: np.ndarray | float) -> np.ndarray:
    """Smallest signed angle, in [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2.0 * np.pi) - np.pi


def los_angle(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Eq. 3.6: psi_d = atan2(dy, dx) from pos to target, both (N, 2) in NED (x north, y east).

    In NED this is the heading clockwise from north, in (-pi, pi].
    """
    d = target - pos
    return np.arctan2(d[:, 1], d[:, 0])


class ContinuousAngle:
    """Maps a wrapped angle stream to a continuous one, (-pi, pi] -> (-inf, inf) (thesis 3.2.3).

    Appendix A tracks the quadrant of the previous and current atan2 value and adds or removes
    2 pi at the quadrant-2/3 crossing; its sixteen branches reduce to one rule: accumulate the
    smallest signed difference between consecutive samples. `accumulation` starts at the
    vessel's own (continuous) heading so that psi_d starts on the branch nearest to it.
    """

    def __init__(self, initial: np.ndarray):
        self.accumulation = np.array(initial, dtype=np.float64)
        self.previous = wrap_pi(self.accumulation)

    def update(self, current: np.ndarray, active: np.ndarray | None = None) -> np.ndarray:
        """Feed the latest wrapped angles; rows where active is False keep their value."""
        step = wrap_pi(current - self.previous)
        if active is not None:
            step = np.where(active, step, 0.0)
            self.previous = np.where(active, current, self.previous)
        else:
            self.previous = np.asarray(current, dtype=np.float64).copy()
        self.accumulation = self.accumulation + step
        return self.accumulation


def turn_angle(leg_in: np.ndarray, leg_out: np.ndarray) -> np.ndarray:
    """alpha_k of Eq. 3.7: the angle between two consecutive legs, in [0, pi].

    Eq. 3.7 as printed takes z_k = [x_k, y_k], the absolute position of the waypoint, as the first
    vector; the angle the boat has to turn is the one between the incoming leg
    z_k = p_k - p_{k-1} and the outgoing leg z_{k+1} = p_{k+1} - p_k, which is used here.
    """
    cross = leg_in[..., 0] * leg_out[..., 1] - leg_in[..., 1] * leg_out[..., 0]
    dot = np.sum(leg_in * leg_out, axis=-1)
    return np.arctan2(np.abs(cross), dot)


def gaussian_speed(alpha: np.ndarray, v_min: np.ndarray, v_max: np.ndarray,
                   sigma: np.ndarray) -> np.ndarray:
    """Eq. 3.12: v(alpha) = v_min + (v_max - v_min) exp(-alpha^2 / sigma^2)."""
    return v_min + (v_max - v_min) * np.exp(-(alpha**2) / sigma**2)
