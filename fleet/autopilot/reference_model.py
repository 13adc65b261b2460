"""Third-order reference model (thesis 3.3, Eqs. 3.13-3.22) for N signals at once.

A first-order low-pass filter in series with a mass-spring-damper,
    x_d / r = w^3 / (s^3 + (2 zeta + 1) w s^2 + (2 zeta + 1) w^2 s + w^3),
in controllable canonical form with states (x_d, x_d_dot, x_d_ddot). Its output settles to the
input (final value theorem, Eq. 3.16) and gives the controllers smooth desired rates.
"""

from __future__ import annotations

import numpy as np


class ReferenceModel3:
    def __init__(self, initial: np.ndarray, omega: np.ndarray, zeta: np.ndarray):
        n = np.asarray(initial).shape[0]
        self.x = np.zeros((n, 3))
        self.x[:, 0] = initial
        omega = np.asarray(omega, dtype=np.float64)
        zeta = np.asarray(zeta, dtype=np.float64)
        self.a1 = (2.0 * zeta + 1.0) * omega  # Eq. 3.17
        self.a2 = (2.0 * zeta + 1.0) * omega**2
        self.a3 = omega**3

    def step(self, r: np.ndarray, dt: float) -> np.ndarray:
        """Advance by dt toward input r (Eq. 3.20); semi-implicit Euler, stable for w dt < 1."""
        x = self.x
        jerk = self.a3 * (r - x[:, 0]) - self.a2 * x[:, 1] - self.a1 * x[:, 2]
        x[:, 2] += jerk * dt
        x[:, 1] += x[:, 2] * dt
        x[:, 0] += x[:, 1] * dt
        return x[:, 0]

    @property
    def value(self) -> np.ndarray:
        return self.x[:, 0]

    @property
    def rate(self) -> np.ndarray:
        return self.x[:, 1]
