"""Controller gains from the vessel model (thesis 3.4, Eqs. 3.26-3.32).

Heading: the first-order Nomoto model r / delta = K / (1 + T s) (Eq. 3.26) of the linearised
sway-yaw dynamics at a surge speed u0, then pole placement with m = T / K (Eq. 3.28):
    w_n = w_b / sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 - 4 zeta^2 + 2))     (Eq. 3.29)
    K_p = m w_n^2,  K_i = w_n K_p / 10,  K_d = 2 m zeta w_n - 1 / K     (Eqs. 3.30-3.32)
Speed: the same pole placement one order lower, on the linearised surge model
m_u u_dot + d_u u = throttle (per cent): K_p = 2 zeta w_n m_u - d_u, K_i = w_n^2 m_u, and the
throttle that holds the desired speed at steady state as feed-forward.
Gains are computed at a displacement speed and a planing speed; the autopilot schedules
between the two sets (gain scheduling, end of thesis 3.4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from vessels.catalog import VesselType, steady_thrust


def natural_frequency(omega_b: float, zeta: float) -> float:
    """Eq. 3.29: natural frequency for a closed-loop bandwidth omega_b and damping zeta."""
    return omega_b / np.sqrt(1 - 2 * zeta**2 + np.sqrt(4 * zeta**4 - 4 * zeta**2 + 2))


def nomoto_params(vt: VesselType) -> np.ndarray:
    """What `nomoto` needs of a vessel type: m11, m22, m66, Y_v, N_r, the Munk factor times
    the added-mass difference, the surge damping X_u and X_uu, the nozzle ratio, the jet arm."""
    m = vt.model3
    munk = m.munk_factor * (m.m_a_diag[1] - m.m_a_diag[0])
    return np.array([*m.mass_diag, m.damping.d_lin[1], m.damping.d_lin[2], munk,
                     *vt.surge_damping, vt.nozzle_ratio, vt.jet_arm], dtype=np.float64)


@njit(cache=True, inline="always")
def nomoto(q, u0):
    """(K [1/s per rad of handlebar], T [s]) of the linearised sway-yaw model at surge speed u0,
    q from nomoto_params.

    x = (v, r), delta = handlebar angle; the jet gives Y = -T0 n delta, N = l T0 n delta
    (n = nozzle ratio). With r / delta = K (1 + T3 s) / ((1 + T1 s)(1 + T2 s)) the first-order
    equivalent is T = T1 + T2 - T3 (Fossen 2011, 7.1).
    """
    m11, m22, m66, y_v, n_r, munk, x_u, x_uu, nozzle, jet_arm = q[0], q[1], q[2], q[3], q[4], \
        q[5], q[6], q[7], q[8], q[9]
    t0 = steady_thrust(x_u, x_uu, u0) * nozzle
    a11, a12 = -y_v / m22, -m11 * u0 / m22
    a21, a22 = -munk * u0 / m66, -n_r / m66
    b1, b2 = -t0 / m22, jet_arm * t0 / m66
    det = a11 * a22 - a12 * a21
    trace = a11 + a22
    num0 = a21 * b1 - a11 * b2
    gain = num0 / det
    t3 = b2 / num0
    return gain, -trace / det - t3


def nomoto_first_order(vt: VesselType, u0: float) -> tuple[float, float]:
    """`nomoto` of a vessel type."""
    return nomoto(nomoto_params(vt), float(u0))


@dataclass(frozen=True)
class Gains:
    kp: float
    ki: float
    kd: float


def heading_gains(vt: VesselType, u0: float, omega_b: float, zeta: float) -> Gains:
    k, t = nomoto_first_order(vt, u0)
    m = t / k
    w = natural_frequency(omega_b, zeta)
    kp = m * w**2
    return Gains(kp=kp, ki=w * kp / 10.0, kd=max(2 * m * zeta * w - 1.0 / k, 0.0))


def speed_gains(vt: VesselType, u0: float, omega_b: float, zeta: float) -> Gains:
    x_u, x_uu = vt.surge_damping
    span_per_pct = (vt.thrust_max - vt.thrust_idle) / 100.0
    m_u = vt.model3.mass_diag[0] / span_per_pct
    d_u = (x_u + 2 * x_uu * u0) / span_per_pct
    w = natural_frequency(omega_b, zeta)
    return Gains(kp=max(2 * zeta * w * m_u - d_u, 0.0), ki=w**2 * m_u, kd=0.0)
