"""The thesis's guidance and control chain (Fig. 3.1) for every vessel, in one compiled pass.

waypoints -> switch (r_a, slip, capture line, Eq. 3.4 timeout) -> LOS angle -> continuous
unwrap -> Gaussian speed -> 3rd-order reference models -> scheduled PID heading and speed
-> handlebar target and throttle per cent.

`Autopilot` builds the parameter and state tables (fleet.autopilot.tables) from each vessel's
plan; `control_step` runs the chain for all vessels on the state it is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from fleet.autopilot import tables as T
from fleet.autopilot.follow import carrot, follow_speed
from fleet.autopilot.guidance import gaussian_speed, los_angle, unwrap, wrap_pi
from fleet.autopilot.pid import pid_step
from fleet.autopilot.reference_model import coefficients, ref3_step
from fleet.autopilot.settings import AutopilotSettings, FollowSettings
from fleet.autopilot.tuning import heading_gains, speed_gains
from fleet.autopilot.waypoints import NO_SWITCH, append, switch
from vessels.catalog import VesselType, steady_thrust

BREADCRUMB_CAPACITY = 256
TURN_RAMP_START = math.radians(15.0)  # heading error where the turn throttle starts to apply
TURN_RAMP_WIDTH = math.radians(30.0)  # and over which it ramps to turn_throttle_pct
COURSE_CARROT_M = 10_000.0  # the COURSE mode steers to a point this far along its heading


@dataclass
class VesselPlan:
    """What one vessel's autopilot is given at the start."""

    vtype: VesselType
    settings: AutopilotSettings
    route: np.ndarray | None = None  # (K, 2) NED waypoints
    follow: FollowSettings | None = None
    leader_index: int = -1
    course: tuple[float, float] | None = None  # (heading rad, speed m/s): hold it


# The follow-me parameters of a vessel that follows no one at the start: a GCS may make it
# follow later (fleet.autopilot.retask).
_NO_LEADER = FollowSettings(leader="")


def _param_column(plan: VesselPlan) -> dict[int, float]:
    x, t, f = plan.settings, plan.vtype, plan.follow or _NO_LEADER
    planing = x.planing_speed_mps or t.planing_speed
    hg = [heading_gains(t, u0, x.heading.omega_b, x.heading.zeta)
          for u0 in (x.displacement_speed_mps, planing)]
    sg = [speed_gains(t, u0, x.speed.omega_b, x.speed.zeta)
          for u0 in (x.displacement_speed_mps, planing)]
    ha = coefficients(x.heading.reference_omega, x.heading.reference_zeta)
    sa = coefficients(x.speed.reference_omega, x.speed.reference_zeta)
    slip = (x.slip_radius_m or 2 * x.r_a_m) if x.switching == "slip" else 0.0
    col = {
        T.R_A: x.r_a_m, T.SLIP_RADIUS: slip, T.MISSED_K: x.missed_factor_k or math.inf,
        T.V_MIN: x.v_min_mps, T.V_MAX: x.v_max_mps, T.SIGMA: x.sigma_rad,
        T.TURN_THROTTLE: x.turn_throttle_pct,
        T.MAX_HANDLEBAR: math.radians(x.max_handlebar_deg or t.handlebar_max_deg),
        T.HEAD_A1: ha[0], T.HEAD_A2: ha[1], T.HEAD_A3: ha[2],
        T.SPEED_A1: sa[0], T.SPEED_A2: sa[1], T.SPEED_A3: sa[2],
        T.KP_H0: hg[0].kp, T.KP_H1: hg[1].kp, T.KI_H0: hg[0].ki, T.KI_H1: hg[1].ki,
        T.KD_H0: hg[0].kd, T.KD_H1: hg[1].kd,
        T.KP_S0: sg[0].kp, T.KP_S1: sg[1].kp, T.KI_S0: sg[0].ki, T.KI_S1: sg[1].ki,
        T.U_DISPLACEMENT: x.displacement_speed_mps, T.U_PLANING: planing,
        T.X_U: t.surge_damping[0], T.X_UU: t.surge_damping[1],
        T.THRUST_IDLE: t.thrust_idle, T.THRUST_SPAN: t.thrust_max - t.thrust_idle,
    }
    if plan.course is not None:
        col |= {T.COURSE_HEADING: plan.course[0], T.COURSE_SPEED: plan.course[1]}
    col |= {T.FOLLOW_DISTANCE: f.distance_m, T.FOLLOW_ANGLE: math.radians(f.angle_deg),
            T.CRUMB_SPACING: f.breadcrumb_spacing_m or math.inf,
            T.CRUMB_INTERVAL: f.breadcrumb_interval_s or math.inf,
            T.GAP_GAIN: f.gap_gain, T.LOOKAHEAD: f.lookahead_m}
    return col


class Autopilot:
    """Parameter and state tables of N vessels' autopilots (see fleet.autopilot.tables)."""

    def __init__(self, plans: list[VesselPlan], eta: np.ndarray, nu: np.ndarray,
                 min_capacity: int = 1):
        """min_capacity: waypoints each queue holds at least (a GCS may upload missions)."""
        n = len(plans)
        capacity = max([BREADCRUMB_CAPACITY if p.follow else min_capacity for p in plans]
                       + [len(p.route) for p in plans if p.route is not None])
        self.params = np.zeros((T.PARAM_FIELDS, n))
        self.state = np.zeros((T.STATE_FIELDS, n))
        self.ints = np.zeros((T.INT_FIELDS, n), dtype=np.int64)
        self.points = np.zeros((n, capacity, 2))
        self.leg_speed = np.zeros((n, capacity))
        for i, plan in enumerate(plans):
            for field, value in _param_column(plan).items():
                self.params[field, i] = value
        s, si = self.state, self.ints
        s[T.LEG_X], s[T.LEG_Y] = eta[:, 0], eta[:, 1]
        s[T.CLOSEST] = math.inf
        s[T.DIST_AT_START] = math.nan
        s[T.LOS_ACC] = eta[:, 2]  # psi_d starts on the branch nearest the vessel's heading
        s[T.LOS_PREV] = [wrap_pi(a) for a in eta[:, 2]]
        s[T.HEAD_REF] = eta[:, 2]
        s[T.SPEED_REF] = nu[:, 0]
        s[T.DROP_X] = s[T.DROP_Y] = math.nan
        s[T.DROP_T] = -math.inf
        si[T.LEADER] = [p.leader_index for p in plans]
        si[T.SLOW_OFF_COURSE] = [p.settings.slow_off_course for p in plans]
        si[T.CAPTURE_LINE] = [(p.settings.switching or ("capture_line" if p.follow else "radius"))
                              == "capture_line" for p in plans]
        for i, plan in enumerate(plans):
            if plan.route is not None and len(plan.route):
                for x, y in plan.route:
                    append(i, x, y, self.params, s, si, self.points, self.leg_speed)
                si[T.MODE, i] = T.ROUTE
            elif plan.follow is not None:
                si[T.MODE, i] = T.FOLLOW
            elif plan.course is not None:
                si[T.MODE, i] = T.COURSE
        self.events = np.zeros((3, 4 * n + 4), dtype=np.int64)  # room for every kind at once
        self.none_external = np.zeros(n, dtype=np.bool_)

    @property
    def mode(self) -> np.ndarray:
        return self.ints[T.MODE]

    @property
    def count(self) -> np.ndarray:
        return self.ints[T.COUNT]

    @property
    def active(self) -> np.ndarray:
        return self.ints[T.ACTIVE]

    @property
    def followers(self) -> np.ndarray:
        return np.flatnonzero(self.ints[T.LEADER] >= 0)

    def control(self, eta: np.ndarray, nu: np.ndarray, dt: float,
                external: np.ndarray | None = None) -> int:
        """One control step on (true or estimated) eta, nu; returns the number of events.
        external: a mask of the vessels steered from outside (see control_step)."""
        return control_step(self.params, self.state, self.ints, self.points, self.leg_speed,
                            eta, nu, dt, self.events,
                            self.none_external if external is None else external)


@njit(cache=True, inline="always")
def _event(events, n, kind, vessel, waypoint):
    events[T.EVENT_KIND, n] = kind
    events[T.EVENT_VESSEL, n] = vessel
    events[T.EVENT_WAYPOINT, n] = waypoint
    return n + 1


@njit(cache=True, inline="always")
def _follow_the_vessel(i, psi, u, r, s):
    """A vessel steered from outside: its references and LOS angle follow the vessel and its
    integrators rest, so handing the steering back to the autopilot is bumpless."""
    s[T.HEAD_REF, i], s[T.HEAD_REF_RATE, i], s[T.HEAD_REF_ACC, i] = psi, r, 0.0
    s[T.SPEED_REF, i], s[T.SPEED_REF_RATE, i], s[T.SPEED_REF_ACC, i] = u, 0.0, 0.0
    s[T.LOS_ACC, i], s[T.LOS_PREV, i] = psi, wrap_pi(psi)
    s[T.INT_HEADING, i] = s[T.INT_SPEED, i] = 0.0
    s[T.DESIRED_SPEED, i] = np.nan  # decided elsewhere


@njit(cache=True, parallel=True)
def control_step(p, s, si, points, leg_speed, eta, nu, dt, events, external):
    """Handlebar targets into s[HANDLEBAR_CMD], throttles into s[THROTTLE_CMD]. Vessels with
    external[i] set (a networked board's, a GCS's sticks) have their waypoints judged on the
    given state, and nothing else; returns the number of events, in vessel order.

    Every vessel's step reads only the others' state (a leader's pose), so the vessels are
    shared among the threads; each writes its events (at most two) into its own slots.
    """
    n = eta.shape[0]
    cap = points.shape[1]
    own = np.empty((3, 2 * n), dtype=np.int64)
    own_count = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        x, y, psi = eta[i, 0], eta[i, 1], eta[i, 2]
        u, r = nu[i, 0], nu[i, 2]
        sog = math.hypot(nu[i, 0], nu[i, 1])
        kind = switch(i, x, y, sog, dt, p, s, si, points)
        k = 2 * i
        if kind != NO_SWITCH:
            k = _event(own, k, kind, i, si[T.ACTIVE, i] - 1)
        has_target = si[T.ACTIVE, i] < si[T.COUNT, i]
        if si[T.MODE, i] == T.ROUTE and not has_target:
            si[T.MODE, i] = T.HOLD
            k = _event(own, k, T.MODE_CHANGED, i, -1)
        own_count[i] = k - 2 * i
        if external[i]:
            _follow_the_vessel(i, psi, u, r, s)
            continue

        if si[T.MODE, i] == T.HOLD:  # idle, centred; the references track the vessel
            ref3_step(s, T.HEAD_REF, i, psi, p[T.HEAD_A1, i], p[T.HEAD_A2, i],
                      p[T.HEAD_A3, i], dt)
            ref3_step(s, T.SPEED_REF, i, 0.0, p[T.SPEED_A1, i], p[T.SPEED_A2, i],
                      p[T.SPEED_A3, i], dt)
            s[T.DESIRED_SPEED, i] = 0.0
            s[T.HANDLEBAR_CMD, i] = 0.0
            s[T.THROTTLE_CMD, i] = 0.0
            continue

        lead = si[T.LEADER, i]
        if si[T.MODE, i] == T.COURSE:  # a point far ahead on the course
            tx = x + COURSE_CARROT_M * math.cos(p[T.COURSE_HEADING, i])
            ty = y + COURSE_CARROT_M * math.sin(p[T.COURSE_HEADING, i])
            desired = p[T.COURSE_SPEED, i]
        elif has_target:
            k = si[T.ACTIVE, i] % cap
            tx, ty = points[i, k, 0], points[i, k, 1]
            desired = leg_speed[i, k]
            if lead >= 0:
                desired = min(desired, follow_speed(i, lead, eta, nu, p))
        else:  # a follower that has caught up
            tx, ty = carrot(i, lead, eta, nu, p)
            desired = follow_speed(i, lead, eta, nu, p)

        psi_los = los_angle(tx - x, ty - y)
        s[T.LOS_ACC, i] = unwrap(s[T.LOS_ACC, i], s[T.LOS_PREV, i], psi_los)
        s[T.LOS_PREV, i] = psi_los
        if si[T.SLOW_OFF_COURSE, i]:  # off course, slow down (thesis 3.4)
            desired = min(desired, gaussian_speed(abs(wrap_pi(psi_los - psi)), p[T.V_MIN, i],
                                                  p[T.V_MAX, i], p[T.SIGMA, i]))
        s[T.DESIRED_SPEED, i] = desired

        psi_ref = ref3_step(s, T.HEAD_REF, i, s[T.LOS_ACC, i], p[T.HEAD_A1, i],
                            p[T.HEAD_A2, i], p[T.HEAD_A3, i], dt)
        u_ref = ref3_step(s, T.SPEED_REF, i, desired, p[T.SPEED_A1, i], p[T.SPEED_A2, i],
                          p[T.SPEED_A3, i], dt)
        # Gain scheduling: interpolate linearly in surge speed between the operating points.
        blend = (u - p[T.U_DISPLACEMENT, i]) / (p[T.U_PLANING, i] - p[T.U_DISPLACEMENT, i])
        blend = min(max(blend, 0.0), 1.0)

        e_psi = wrap_pi(psi_ref - psi)
        bar_max = p[T.MAX_HANDLEBAR, i]
        handlebar, s[T.INT_HEADING, i] = pid_step(
            e_psi, s[T.HEAD_REF_RATE, i] - r, s[T.INT_HEADING, i], blend, p[T.KP_H0, i],
            p[T.KP_H1, i], p[T.KI_H0, i], p[T.KI_H1, i], p[T.KD_H0, i], p[T.KD_H1, i],
            -bar_max, bar_max, dt, 0.0)
        # Speed feed-forward: the throttle whose steady thrust holds the reference speed.
        ff = 100.0 * (steady_thrust(p[T.X_U, i], p[T.X_UU, i], u_ref) - p[T.THRUST_IDLE, i]) \
            / p[T.THRUST_SPAN, i]
        throttle, s[T.INT_SPEED, i] = pid_step(
            u_ref - u, 0.0, s[T.INT_SPEED, i], blend, p[T.KP_S0, i], p[T.KP_S1, i],
            p[T.KI_S0, i], p[T.KI_S1, i], 0.0, 0.0, 0.0, 100.0, dt, ff)
        # A water jet steers with thrust: well off course, keep the turn throttle.
        turning = min(max((abs(e_psi) - TURN_RAMP_START) / TURN_RAMP_WIDTH, 0.0), 1.0)
        s[T.HANDLEBAR_CMD, i] = handlebar
        s[T.THROTTLE_CMD, i] = max(throttle, p[T.TURN_THROTTLE, i] * turning)
    n_events = 0
    for i in range(n):
        for e in range(2 * i, 2 * i + own_count[i]):
            n_events = _event(events, n_events, own[T.EVENT_KIND, e], own[T.EVENT_VESSEL, e],
                              own[T.EVENT_WAYPOINT, e])
    return n_events
