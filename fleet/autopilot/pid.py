"""PID with gain scheduling and integrator anti-windup (Eq. 3.23), one vessel per call."""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def pid_step(e, e_dot, integral, blend, kp0, kp1, ki0, ki1, kd0, kd1, lo, hi, dt, feedforward):
    """u = ff + K_p e + K_i int(e) + K_d e_dot; returns (u, the new integral).

    Gains designed at the displacement (0) and planing (1) operating points are interpolated
    by `blend` in [0, 1]. Anti-windup by conditional integration: the integrator holds while
    the output is saturated in the direction the error would push it further.
    """
    kp = kp0 + blend * (kp1 - kp0)
    ki = ki0 + blend * (ki1 - ki0)
    kd = kd0 + blend * (kd1 - kd0)
    raw = feedforward + kp * e + kd * e_dot + ki * integral
    out = min(max(raw, lo), hi)
    winding = (raw > hi and e > 0.0) or (raw < lo and e < 0.0)
    if not winding:
        integral += e * dt
    return out, integral
