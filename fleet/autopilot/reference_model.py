"""Third-order reference model (thesis 3.3, Eqs. 3.13-3.22), one vessel's signal per call.

A first-order low-pass filter in series with a mass-spring-damper,
    x_d / r = w^3 / (s^3 + (2 zeta + 1) w s^2 + (2 zeta + 1) w^2 s + w^3),
in controllable canonical form with states (x_d, x_d_dot, x_d_ddot). Its output settles to the
input (final value theorem, Eq. 3.16) and gives the controllers smooth desired rates.
"""

from __future__ import annotations

from numba import njit


def coefficients(omega: float, zeta: float) -> tuple[float, float, float]:
    """(a1, a2, a3) of Eq. 3.17."""
    return (2 * zeta + 1) * omega, (2 * zeta + 1) * omega**2, omega**3


@njit(cache=True, inline="always")
def ref3_step(s, base, i, r, a1, a2, a3, dt):
    """Advance the states s[base:base+3, i] toward input r (Eq. 3.20); returns x_d.

    Semi-implicit Euler: stable for w dt well below 1.
    """
    jerk = a3 * (r - s[base, i]) - a2 * s[base + 1, i] - a1 * s[base + 2, i]
    s[base + 2, i] += jerk * dt
    s[base + 1, i] += s[base + 2, i] * dt
    s[base, i] += s[base + 1, i] * dt
    return s[base, i]
