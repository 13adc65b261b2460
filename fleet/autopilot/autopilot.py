"""The thesis's guidance and control chain (Fig. 3.1) for every vessel, in one compiled pass.

waypoints -> switch (r_a, slip, capture line, Eq. 3.4 timeout) -> LOS angle -> continuous
unwrap -> Gaussian speed -> 3rd-order reference models -> scheduled PID heading and speed
-> handlebar target and throttle per cent.

`Autopilot` builds the parameter and state tables (fleet.autopilot.tables) from each vessel's
plan; `control_step` runs the chain for all vessels on the state it is given, into an
actuator command; `autopilot_step` is the world's step of it (breadcrumbs first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from fleet.autopilot.follow import carrot, drop_breadcrumbs, follow_speed, pursue_if_far
from fleet.autopilot.guidance import gaussian_speed, los_angle, orbit_course, unwrap, wrap_pi
from fleet.autopilot.pid import pid_step
from fleet.autopilot.reference_model import coefficients, ref3_step
from fleet.autopilot.settings import AutopilotSettings, FollowSettings
from fleet.autopilot.tables import ApEvent, ApInt, ApMode, ApParam, ApState, EventRow
from fleet.autopilot.tuning import heading_gains, speed_gains
from fleet.autopilot.waypoints import NO_SWITCH, append, switch
from links.compiled import hypot
from vessels.catalog import VesselType
from vessels.momentum import throttle_for_speed
from vessels.waterjet import Actuation

BREADCRUMB_CAPACITY = 256
TURN_RAMP_START = math.radians(15.0)  # heading error where the turn throttle starts to apply
TURN_RAMP_WIDTH = math.radians(30.0)  # and over which it ramps to turn_throttle_pct
COURSE_CARROT_M = 10_000.0  # the COURSE mode steers to a point this far along its heading
ORBIT_WIDTH_M = 10.0  # ORBIT: the course turns 45 deg toward the circle at this distance off it
ORBIT_GAIN = 0.1  # 1/s: ORBIT's desired speed per metre off the circle (0 on it: idle)
SIDESLIP_MIN_SPEED = 1.0  # m/s: below it a boat's sideslip is not steered out


class ApTables(NamedTuple):
    """An autopilot's tables, as its compiled steps take them."""

    params: np.ndarray  # ApParam
    state: np.ndarray  # ApState
    ints: np.ndarray  # ApInt
    points: np.ndarray  # (vessels, capacity, 2): each queue's waypoints, NED m
    leg_speed: np.ndarray  # (vessels, capacity): the Eq. 3.12 speed into each waypoint
    events: np.ndarray  # EventRow x (events): what the steps report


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
        ApParam.R_A: x.r_a_m, ApParam.R_A_SET: x.r_a_m, ApParam.SLIP_RADIUS: slip,
        ApParam.MISSED_K: x.missed_factor_k or math.inf,
        ApParam.V_MIN: x.v_min_mps, ApParam.V_MAX: x.v_max_mps, ApParam.SIGMA: x.sigma_rad,
        ApParam.TURN_THROTTLE: x.turn_throttle_pct,
        ApParam.MAX_HANDLEBAR: math.radians(x.max_handlebar_deg or t.handlebar_max_deg),
        ApParam.HEAD_A1: ha[0], ApParam.HEAD_A2: ha[1], ApParam.HEAD_A3: ha[2],
        ApParam.SPEED_A1: sa[0], ApParam.SPEED_A2: sa[1], ApParam.SPEED_A3: sa[2],
        ApParam.KP_H0: hg[0].kp, ApParam.KP_H1: hg[1].kp,
        ApParam.KI_H0: hg[0].ki, ApParam.KI_H1: hg[1].ki,
        ApParam.KD_H0: hg[0].kd, ApParam.KD_H1: hg[1].kd,
        ApParam.KP_S0: sg[0].kp, ApParam.KP_S1: sg[1].kp,
        ApParam.KI_S0: sg[0].ki, ApParam.KI_S1: sg[1].ki,
        ApParam.U_DISPLACEMENT: x.displacement_speed_mps, ApParam.U_PLANING: planing,
        ApParam.X_U: t.surge_damping[0], ApParam.X_UU: t.surge_damping[1],
        ApParam.JET_IDLE: t.jet_speed_idle, ApParam.JET_SPAN: t.jet_speed_max - t.jet_speed_idle,
        ApParam.JET_RHO_AREA: t.jet_rho_area,
    }
    if plan.course is not None:
        col |= {ApParam.COURSE_HEADING: plan.course[0], ApParam.COURSE_SPEED: plan.course[1]}
    col |= {ApParam.FOLLOW_DISTANCE: f.distance_m, ApParam.FOLLOW_ANGLE: math.radians(f.angle_deg),
            ApParam.CRUMB_SPACING: f.breadcrumb_spacing_m or math.inf,
            ApParam.CRUMB_INTERVAL: f.breadcrumb_interval_s or math.inf,
            ApParam.GAP_GAIN: f.gap_gain, ApParam.LOOKAHEAD: f.lookahead_m,
            ApParam.PURSUIT_DISTANCE: math.inf}
    return col


class Autopilot:
    """Parameter and state tables of N vessels' autopilots (see fleet.autopilot.tables)."""

    def __init__(self, plans: list[VesselPlan], eta: np.ndarray, nu: np.ndarray,
                 min_capacity: int = 1):
        """min_capacity: waypoints each queue holds at least (a GCS may upload missions)."""
        n = len(plans)
        capacity = max([BREADCRUMB_CAPACITY if p.follow else min_capacity for p in plans]
                       + [len(p.route) for p in plans if p.route is not None])
        self.params = ApParam.zeros(n)
        self.state = ApState.zeros(n)
        self.ints = ApInt.zeros(n, dtype=np.int64)
        self.points = np.zeros((n, capacity, 2))
        self.leg_speed = np.zeros((n, capacity))
        for i, plan in enumerate(plans):
            for field, value in _param_column(plan).items():
                self.params[field, i] = value
        s, si = self.state, self.ints
        s[ApState.LEG_X], s[ApState.LEG_Y] = eta[:, 0], eta[:, 1]
        s[ApState.CLOSEST] = math.inf
        s[ApState.DIST_AT_START] = math.nan
        s[ApState.LOS_ACC] = eta[:, 2]  # psi_d starts on the branch nearest the vessel's heading
        s[ApState.LOS_PREV] = [wrap_pi(a) for a in eta[:, 2]]
        s[ApState.HEAD_REF] = eta[:, 2]
        s[ApState.SPEED_REF] = nu[:, 0]
        s[ApState.DROP_X] = s[ApState.DROP_Y] = math.nan
        s[ApState.DROP_T] = -math.inf
        si[ApInt.LEADER] = [p.leader_index for p in plans]
        si[ApInt.SLOW_OFF_COURSE] = [p.settings.slow_off_course for p in plans]
        si[ApInt.STEER_COURSE] = [p.settings.sideslip_compensation for p in plans]
        si[ApInt.CAPTURE_LINE] = [
            (p.settings.switching or ("capture_line" if p.follow else "radius"))
            == "capture_line" for p in plans]
        for i, plan in enumerate(plans):
            if plan.route is not None and len(plan.route):
                for x, y in plan.route:
                    append(i, x, y, self.params, s, si, self.points, self.leg_speed)
                si[ApInt.MODE, i] = ApMode.ROUTE
            elif plan.follow is not None:
                si[ApInt.MODE, i] = ApMode.FOLLOW
            elif plan.course is not None:
                si[ApInt.MODE, i] = ApMode.COURSE
        self.events = np.zeros((3, 4 * n + 4), dtype=np.int64)  # room for every kind at once
        # What control_step takes first (the arrays are never replaced).
        self.tables = ApTables(self.params, self.state, self.ints, self.points, self.leg_speed,
                               self.events)

    def step(self, t: float, eta: np.ndarray, nu: np.ndarray, dt: float, command: np.ndarray,
             external: np.ndarray) -> tuple[int, int]:
        """autopilot_step on these tables: the breadcrumbs' events and all the step's."""
        return autopilot_step(self.params, self.state, self.ints, self.points, self.leg_speed,
                              self.events, t, eta, nu, dt, command, external)

    @property
    def mode(self) -> np.ndarray:
        return self.ints[ApInt.MODE]

    @property
    def count(self) -> np.ndarray:
        return self.ints[ApInt.COUNT]

    @property
    def active(self) -> np.ndarray:
        return self.ints[ApInt.ACTIVE]

    @property
    def followers(self) -> np.ndarray:
        return np.flatnonzero(self.ints[ApInt.LEADER] >= 0)


@njit(cache=True, inline="always")
def _event(events, n, kind, vessel, waypoint):
    events[EventRow.KIND, n] = kind
    events[EventRow.VESSEL, n] = vessel
    events[EventRow.WAYPOINT, n] = waypoint
    return n + 1


@njit(cache=True, inline="always")
def _follow_the_vessel(i, psi, u, r, s):
    """A vessel steered from outside: its references and LOS angle follow the vessel and its
    integrators rest, so handing the steering back to the autopilot is bumpless."""
    s[ApState.HEAD_REF, i], s[ApState.HEAD_REF_RATE, i], s[ApState.HEAD_REF_ACC, i] = psi, r, 0.0
    s[ApState.SPEED_REF, i], s[ApState.SPEED_REF_RATE, i], s[ApState.SPEED_REF_ACC, i] = u, 0.0, 0.0
    s[ApState.LOS_ACC, i], s[ApState.LOS_PREV, i] = psi, wrap_pi(psi)
    s[ApState.INT_HEADING, i] = s[ApState.INT_SPEED, i] = 0.0
    s[ApState.DESIRED_SPEED, i] = np.nan  # decided elsewhere


@njit(cache=True, parallel=True)
def control_step(ap, eta, nu, dt, command, external, n_events):
    """Handlebar targets and throttles into command (an Actuation table) for the vessels of
    autopilot tables ap (its parts inlined: called per vessel, they would pay a reference
    count on every array they take, links.compiled). Vessels with external[i] set (a
    networked board's, a GCS's sticks) have their waypoints judged on the given state, and
    nothing else. Events go into ap's buffer after the first n_events, in vessel order;
    returns the number of events.

    Every vessel's step reads only the others' state (a leader's pose), so the vessels are
    shared among the threads; each writes its events (at most two) into its own slots.
    """
    p, s, si, points, leg_speed = ap.params, ap.state, ap.ints, ap.points, ap.leg_speed
    n = eta.shape[0]
    own = np.empty((3, 2 * n), dtype=np.int64)
    own_count = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        x, y, psi = eta[i, 0], eta[i, 1], eta[i, 2]
        u, r = nu[i, 0], nu[i, 2]
        sog = hypot(nu[i, 0], nu[i, 1])
        has_target = _judge_waypoints(i, x, y, sog, dt, eta, p, s, si, points, own, own_count)
        if external[i]:
            _follow_the_vessel(i, psi, u, r, s)
        elif si[ApInt.MODE, i] == ApMode.HOLD:
            _hold(i, psi, dt, p, s, command)
        else:
            tx, ty, desired = _aim(i, x, y, has_target, eta, nu, p, si, points, leg_speed)
            _steer(i, x, y, psi, u, r, sog, tx, ty, desired, nu, dt, p, s, si, command)
    for i in range(n):
        for e in range(2 * i, 2 * i + own_count[i]):
            n_events = _event(ap.events, n_events, own[EventRow.KIND, e],
                              own[EventRow.VESSEL, e], own[EventRow.WAYPOINT, e])
    return n_events


@njit(cache=True, inline="always")
def _judge_waypoints(i, x, y, sog, dt, eta, p, s, si, points, own, own_count):
    """Vessel i's waypoint switch (a far follower's pursuit first) and its route's end, as
    events in its own slots of own; whether a waypoint is still ahead."""
    if si[ApInt.LEADER, i] >= 0:
        pursue_if_far(i, si[ApInt.LEADER, i], eta, p, s, si)
    kind = switch(i, x, y, sog, dt, p, s, si, points)
    k = 2 * i
    if kind != NO_SWITCH:
        k = _event(own, k, kind, i, si[ApInt.ACTIVE, i] - 1)
    has_target = si[ApInt.ACTIVE, i] < si[ApInt.COUNT, i]
    if si[ApInt.MODE, i] == ApMode.ROUTE and not has_target:
        si[ApInt.MODE, i] = ApMode.HOLD
        k = _event(own, k, ApEvent.MODE_CHANGED, i, -1)
    own_count[i] = k - 2 * i
    return has_target


@njit(cache=True, inline="always")
def _hold(i, psi, dt, p, s, command):
    """HOLD: idle and centred; the references track the vessel."""
    ref3_step(s, ApState.HEAD_REF, i, psi, p[ApParam.HEAD_A1, i], p[ApParam.HEAD_A2, i],
              p[ApParam.HEAD_A3, i], dt)
    ref3_step(s, ApState.SPEED_REF, i, 0.0, p[ApParam.SPEED_A1, i], p[ApParam.SPEED_A2, i],
              p[ApParam.SPEED_A3, i], dt)
    s[ApState.DESIRED_SPEED, i] = 0.0
    command[Actuation.HELM_RAD, i] = 0.0
    command[Actuation.THROTTLE_PCT, i] = 0.0


@njit(cache=True, inline="always")
def _aim(i, x, y, has_target, eta, nu, p, si, points, leg_speed):
    """The point vessel i steers for and the speed it asks, by its mode: a point far ahead on
    its course, on its orbit, its active waypoint, or a caught-up follower's carrot."""
    lead = si[ApInt.LEADER, i]
    if si[ApInt.MODE, i] == ApMode.COURSE:  # a point far ahead on the course
        tx = x + COURSE_CARROT_M * math.cos(p[ApParam.COURSE_HEADING, i])
        ty = y + COURSE_CARROT_M * math.sin(p[ApParam.COURSE_HEADING, i])
        desired = p[ApParam.COURSE_SPEED, i]
    elif si[ApInt.MODE, i] == ApMode.ORBIT:  # a point along the course that orbits
        cx, cy, radius = p[ApParam.ORBIT_N, i], p[ApParam.ORBIT_E, i], \
            p[ApParam.ORBIT_RADIUS, i]
        chi = orbit_course(x, y, cx, cy, radius, ORBIT_WIDTH_M)
        tx, ty = x + COURSE_CARROT_M * math.cos(chi), y + COURSE_CARROT_M * math.sin(chi)
        desired = min(ORBIT_GAIN * max(hypot(x - cx, y - cy) - radius, 0.0),
                      p[ApParam.V_MAX, i])
    elif has_target:
        k = si[ApInt.ACTIVE, i] % points.shape[1]
        tx, ty = points[i, k, 0], points[i, k, 1]
        desired = leg_speed[i, k]
        if lead >= 0:
            desired = min(desired, follow_speed(i, lead, eta, nu, p))
    else:  # a follower that has caught up
        tx, ty = carrot(i, lead, eta, nu, p)
        desired = follow_speed(i, lead, eta, nu, p)
    return tx, ty, desired


@njit(cache=True, inline="always")
def _steer(i, x, y, psi, u, r, sog, tx, ty, desired, nu, dt, p, s, si, command):
    """LOS toward (tx, ty) with the continuous angle, the Gaussian speed, the reference
    models and the scheduled PIDs: vessel i's handlebar and throttle into command."""
    psi_los = los_angle(tx - x, ty - y)
    s[ApState.LOS_ACC, i] = unwrap(s[ApState.LOS_ACC, i], s[ApState.LOS_PREV, i], psi_los)
    s[ApState.LOS_PREV, i] = psi_los
    avoid = s[ApState.AVOID_COURSE, i]  # the COLREGs helm's offset (fleet/traffic/helm.py)
    # Steering the course: a boat that slides sideways (beta = atan2(v, u)) points its
    # bow beta off the line it runs on (the thesis's future work, 7.3)
    steered = psi
    if si[ApInt.STEER_COURSE, i] and sog > SIDESLIP_MIN_SPEED:
        steered = psi + math.atan2(nu[i, 1], nu[i, 0])
    if si[ApInt.SLOW_OFF_COURSE, i]:  # off course, slow down (thesis 3.4)
        desired = min(desired, gaussian_speed(abs(wrap_pi(psi_los + avoid - steered)),
                                              p[ApParam.V_MIN, i], p[ApParam.V_MAX, i],
                                              p[ApParam.SIGMA, i]))
    s[ApState.DESIRED_SPEED, i] = desired
    desired *= 1.0 - s[ApState.AVOID_SPEED_CUT, i]

    psi_ref = ref3_step(s, ApState.HEAD_REF, i, s[ApState.LOS_ACC, i] + avoid,
                        p[ApParam.HEAD_A1, i], p[ApParam.HEAD_A2, i], p[ApParam.HEAD_A3, i], dt)
    u_ref = ref3_step(s, ApState.SPEED_REF, i, desired, p[ApParam.SPEED_A1, i],
                      p[ApParam.SPEED_A2, i], p[ApParam.SPEED_A3, i], dt)
    # Gain scheduling: interpolate linearly in surge speed between the operating points.
    blend = (u - p[ApParam.U_DISPLACEMENT, i]) / (p[ApParam.U_PLANING, i]
                                                  - p[ApParam.U_DISPLACEMENT, i])
    blend = min(max(blend, 0.0), 1.0)

    e_psi = wrap_pi(psi_ref - steered)
    bar_max = p[ApParam.MAX_HANDLEBAR, i]
    handlebar, s[ApState.INT_HEADING, i] = pid_step(
        e_psi, s[ApState.HEAD_REF_RATE, i] - r, s[ApState.INT_HEADING, i], blend,
        p[ApParam.KP_H0, i], p[ApParam.KP_H1, i], p[ApParam.KI_H0, i], p[ApParam.KI_H1, i],
        p[ApParam.KD_H0, i], p[ApParam.KD_H1, i], -bar_max, bar_max, dt, 0.0)
    # Speed feed-forward: the throttle whose steady thrust holds the reference speed (not
    # below zero: a reference model settling on a stop undershoots it by a hair, and a
    # jet holds no speed astern)
    ff = throttle_for_speed(p[ApParam.X_U, i], p[ApParam.X_UU, i], p[ApParam.JET_RHO_AREA, i],
                            p[ApParam.JET_IDLE, i], p[ApParam.JET_SPAN, i], max(u_ref, 0.0))
    throttle, s[ApState.INT_SPEED, i] = pid_step(
        u_ref - u, 0.0, s[ApState.INT_SPEED, i], blend, p[ApParam.KP_S0, i],
        p[ApParam.KP_S1, i], p[ApParam.KI_S0, i], p[ApParam.KI_S1, i], 0.0, 0.0, 0.0, 100.0,
        dt, ff)
    # A water jet steers with thrust: well off course, keep the turn throttle.
    turning = min(max((abs(e_psi) - TURN_RAMP_START) / TURN_RAMP_WIDTH, 0.0), 1.0)
    command[Actuation.HELM_RAD, i] = handlebar
    command[Actuation.THROTTLE_PCT, i] = max(throttle, p[ApParam.TURN_THROTTLE, i] * turning)


@njit(cache=True)
def autopilot_step(params, state, ints, points, leg_speed, events, t, eta, nu, dt, command,
                   external):
    """One step of the chain at t for the vessels of the autopilot tables given (ApTables'
    fields, one by one: the world calls this every step from Python, and numba hands over
    plain arrays in half the time of a named tuple): the leaders drop their breadcrumbs,
    then control_step. Returns the number of events the drops made and the number in all
    (the drops' come first)."""
    dropped = drop_breadcrumbs(t, params, state, ints, points, leg_speed, eta, events, 0)
    ap = ApTables(params, state, ints, points, leg_speed, events)
    return dropped, control_step(ap, eta, nu, dt, command, external, dropped)
