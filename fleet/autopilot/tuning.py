"""Controller gains from the vessel as the world steps it (thesis 3.4, Eqs. 3.26-3.32).

Heading: the first-order Nomoto model r / delta = K / (1 + T s) (Eq. 3.26), identified from a
handlebar step the world itself runs at a surge speed u0 (the thesis's MSS model gave it by
linearisation; here the world's own hull, jet and handlebar servo answer), then pole
placement with m = T / K (Eq. 3.28):
    w_n = w_b / sqrt(1 - 2 zeta^2 + sqrt(4 zeta^4 - 4 zeta^2 + 2))     (Eq. 3.29)
    K_p = m w_n^2,  K_i = w_n K_p / 10,  K_d = 2 m zeta w_n - 1 / K     (Eqs. 3.30-3.32)
Speed: the same pole placement one order lower, on the surge model linearised at u0,
m_u u_dot + d_u u = throttle (per cent): K_p = 2 zeta w_n m_u - d_u, K_i = w_n^2 m_u, and the
throttle that holds the desired speed at steady state as feed-forward.
Gains are computed at a displacement speed and a planing speed; the autopilot schedules
between the two sets (gain scheduling, end of thesis 3.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numba import njit

from fleet.sim.world import World, actuation
from links.compiled import threads_kept
from vessels.catalog import VesselType
from vessels.hull import steady_thrust
from vessels.momentum import jet_speed_for
from vessels.waterjet import Actuation

IDENTIFY_DT = 0.02  # s, the world's step in the identification runs
SETTLE_S = 20.0  # straight run before the step
STEP_S = 20.0  # response recorded after the step
STEP_HANDLEBAR_DEG = 6.0  # small enough to stay linear, ten IR counts
NOMOTO_SPEEDS = 6  # points of a type's identified table, idle to top speed


def natural_frequency(omega_b: float, zeta: float) -> float:
    """Eq. 3.29: natural frequency for a closed-loop bandwidth omega_b and damping zeta."""
    return omega_b / np.sqrt(1 - 2 * zeta**2 + np.sqrt(4 * zeta**4 - 4 * zeta**2 + 2))


def first_order_fit(r: np.ndarray, delta: np.ndarray, dt: float) -> tuple[float, float]:
    """(K, T) of r_dot = (K delta - r) / T by least squares on its exact discretisation
    r[k+1] = a r[k] + b delta[k], a = exp(-dt / T), b = K (1 - a)."""
    design = np.column_stack([r[:-1], delta[:-1]])
    (a, b), *_ = np.linalg.lstsq(design, r[1:], rcond=None)
    return float(b / (1.0 - a)), float(-dt / math.log(a))


@cache
def identify_nomoto(vt: VesselType, u0: float) -> tuple[float, float]:
    """(K [1/s per rad of handlebar], T [s]) of vessel type vt at surge speed u0, from the world:
    a straight run at the throttle that holds u0, then a handlebar step to starboard; the
    first-order model fitted to the yaw rate that answers the handlebar the servo gave."""
    with threads_kept():  # the caller's world keeps its threads
        world = World([vt], np.array([[0.0, 0.0, 0.0, u0]]), IDENTIFY_DT)
        command = actuation(1, np.ones(1))
        command[Actuation.THROTTLE_PCT] = vt.throttle_holding(u0)
        for _ in range(round(SETTLE_S / IDENTIFY_DT)):
            world.step(command)
        command[Actuation.HELM_RAD] = math.radians(STEP_HANDLEBAR_DEG)
        steps = round(STEP_S / IDENTIFY_DT)
        r, delta = np.empty(steps + 1), np.empty(steps + 1)
        r[0], delta[0] = world.nu[0, 2], world.prop.handlebar[0]
        for k in range(steps):
            world.step(command)
            r[k + 1], delta[k + 1] = world.nu[0, 2], world.prop.handlebar[0]
    return first_order_fit(r, delta, IDENTIFY_DT)


def nomoto_speeds(vt: VesselType) -> np.ndarray:
    """The surge speeds of a type's identified table: idle to top speed."""
    return np.linspace(vt.idle_speed, vt.top_speed, NOMOTO_SPEEDS)


def nomoto_params(vt: VesselType) -> np.ndarray:
    """What `nomoto` needs of a vessel type: its identified table, speeds then K then T."""
    speeds = nomoto_speeds(vt)
    kt = np.array([identify_nomoto(vt, float(u)) for u in speeds])
    return np.concatenate([speeds, kt[:, 0], kt[:, 1]])


@njit(cache=True, inline="always")
def _segment(q, first, n, x):
    """(j, w): x lies w of the way along q[first + j] .. q[first + j + 1] of the increasing
    column q[first:first + n] (w held to 0 or 1 beyond its ends)."""
    j = 0
    while j < n - 2 and x > q[first + j + 1]:
        j += 1
    a, b = q[first + j], q[first + j + 1]
    return j, min(max((x - a) / (b - a), 0.0), 1.0)


@njit(cache=True, inline="always")
def _between(q, at, w):
    return q[at] + w * (q[at + 1] - q[at])


@njit(cache=True, inline="always")
def nomoto(q, u0):
    """(K, T) at surge speed u0, interpolated in q from nomoto_params (held beyond its ends)."""
    n = q.shape[0] // 3
    j, w = _segment(q, 0, n, u0)
    return _between(q, n + j, w), _between(q, 2 * n + j, w)


def nomoto_first_order(vt: VesselType, u0: float) -> tuple[float, float]:
    """(K, T) of a vessel type at surge speed u0, identified on the world."""
    return identify_nomoto(vt, float(u0))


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


def surge_linearised(vt: VesselType, u0: float) -> tuple[float, float]:
    """(m_u, d_u) of the surge model m_u u_dot + d_u u = throttle (per cent) linearised at u0:
    the hull's resistance and the jet's thrust, which falls with speed (dT/du = -rho A_n V_j)
    and grows with throttle through the jet speed."""
    x_u, x_uu = vt.surge_damping
    rho_area = vt.jet_rho_area
    v_j = jet_speed_for(rho_area, steady_thrust(x_u, x_uu, u0), u0)
    thrust_per_pct = rho_area * (2 * v_j - u0) * (vt.jet_speed_max - vt.jet_speed_idle) / 100.0
    m_u = vt.model3.mass_diag[0] / thrust_per_pct
    d_u = (x_u + 2 * x_uu * u0 + rho_area * v_j) / thrust_per_pct
    return m_u, d_u


def surge_params(vt: VesselType) -> np.ndarray:
    """What `surge` needs of a vessel type: at the speeds of its Nomoto table, the throttle
    that holds each, then the surge time constant m_u / d_u there."""
    speeds = nomoto_speeds(vt)
    throttles = [vt.throttle_holding(float(u)) for u in speeds]
    taus = [m_u / d_u for m_u, d_u in (surge_linearised(vt, float(u)) for u in speeds)]
    return np.concatenate([speeds, throttles, taus])


@njit(cache=True, inline="always")
def surge(q, throttle_pct, u0):
    """(steady speed under throttle_pct, time constant at u0) from surge_params q."""
    n = q.shape[0] // 3
    j, w = _segment(q, n, n, throttle_pct)
    k, v = _segment(q, 0, n, u0)
    return _between(q, j, w), _between(q, 2 * n + k, v)


def speed_gains(vt: VesselType, u0: float, omega_b: float, zeta: float) -> Gains:
    """Pole placement on the surge model linearised at u0 (surge_linearised)."""
    m_u, d_u = surge_linearised(vt, u0)
    w = natural_frequency(omega_b, zeta)
    return Gains(kp=max(2 * zeta * w * m_u - d_u, 0.0), ki=w**2 * m_u, kd=0.0)
