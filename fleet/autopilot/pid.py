"""PID controllers of N vessels with gain scheduling and integrator anti-windup (Eq. 3.23)."""

from __future__ import annotations

import numpy as np


class ScheduledPID:
    """u = K_p e + K_i int(e) + K_d e_dot, gains scheduled per vessel each step.

    Gains are (N, 2) arrays: column 0 designed at the displacement speed, column 1 at the
    planing speed; `blend` in [0, 1] interpolates between them. Anti-windup by conditional
    integration: the integrator holds while the output is saturated in the direction the error
    would push it further. Output limits are (N,) arrays.
    """

    def __init__(self, kp, ki, kd, out_min, out_max):
        self.kp = np.asarray(kp, dtype=np.float64)
        self.ki = np.asarray(ki, dtype=np.float64)
        self.kd = np.asarray(kd, dtype=np.float64)
        self.out_min = np.asarray(out_min, dtype=np.float64)
        self.out_max = np.asarray(out_max, dtype=np.float64)
        self.integral = np.zeros(self.kp.shape[0])

    def step(self, e, e_dot, blend, dt, feedforward=0.0) -> np.ndarray:
        kp = self.kp[:, 0] + blend * (self.kp[:, 1] - self.kp[:, 0])
        ki = self.ki[:, 0] + blend * (self.ki[:, 1] - self.ki[:, 0])
        kd = self.kd[:, 0] + blend * (self.kd[:, 1] - self.kd[:, 0])
        raw = feedforward + kp * e + kd * e_dot + ki * self.integral
        out = np.clip(raw, self.out_min, self.out_max)
        winding = ((raw > self.out_max) & (e > 0)) | ((raw < self.out_min) & (e < 0))
        self.integral += np.where(winding, 0.0, e * dt)
        return out
