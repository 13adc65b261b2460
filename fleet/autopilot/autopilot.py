"""The thesis's guidance and control chain (Fig. 3.1) for every vessel at once.

waypoints -> switch (r_a, slip, Eq. 3.4 timeout) -> LOS angle -> continuous unwrap
-> Gaussian speed -> 3rd-order reference models -> scheduled PID heading and speed
-> handlebar target and throttle per cent.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from fleet.autopilot.follow import FollowMe
from fleet.autopilot.guidance import ContinuousAngle, gaussian_speed, los_angle, wrap_pi
from fleet.autopilot.pid import ScheduledPID
from fleet.autopilot.reference_model import ReferenceModel3
from fleet.autopilot.settings import AutopilotSettings, FollowSettings
from fleet.autopilot.tuning import heading_gains, speed_gains
from fleet.autopilot.waypoints import WaypointTable
from vessels.catalog import VesselType, steady_thrust

BREADCRUMB_CAPACITY = 256
TURN_RAMP_START = np.radians(15.0)  # heading error where the turn throttle starts to apply
TURN_RAMP_WIDTH = np.radians(30.0)  # and over which it ramps to turn_throttle_pct


class Mode(IntEnum):
    HOLD = 0  # idle throttle, centred steering
    ROUTE = 1  # a predefined route (thesis 3.1.1)
    FOLLOW = 2  # follow-me behind a leader


@dataclass
class VesselPlan:
    """What one vessel's autopilot is given at the start."""

    vtype: VesselType
    settings: AutopilotSettings
    route: np.ndarray | None = None  # (K, 2) NED waypoints
    follow: FollowSettings | None = None
    leader_index: int = -1


@dataclass
class StepEvents:
    """What happened in one autopilot step; vessel indices and waypoint numbers."""

    reached: np.ndarray
    reached_wp: np.ndarray
    reached_rule: np.ndarray  # 0 radius, 1 slip radius, 2 capture line
    missed: np.ndarray
    missed_wp: np.ndarray
    mode_changed: np.ndarray  # vessel indices whose mode changed


class Autopilot:
    def __init__(self, plans: list[VesselPlan], pos: np.ndarray, psi: np.ndarray,
                 u: np.ndarray):
        n = len(plans)
        s = [p.settings for p in plans]
        types = [p.vtype for p in plans]
        f64 = lambda xs: np.array(xs, dtype=np.float64)  # noqa: E731
        self.v_min = f64([x.v_min_mps for x in s])
        self.v_max = f64([x.v_max_mps for x in s])
        self.slow_off_course = np.array([x.slow_off_course for x in s])
        self.turn_throttle = f64([x.turn_throttle_pct for x in s])
        capacity = max([BREADCRUMB_CAPACITY if p.follow else 1 for p in plans]
                       + [len(p.route) for p in plans if p.route is not None])
        self.table = WaypointTable(
            n, capacity,
            r_a=f64([x.r_a_m for x in s]),
            slip_radius=f64([(x.slip_radius_m or 2 * x.r_a_m) if x.switching == "slip" else 0.0
                             for x in s]),
            capture_line=np.array([(x.switching or ("capture_line" if p.follow else "radius"))
                                   == "capture_line" for x, p in zip(s, plans, strict=True)]),
            missed_k=f64([x.missed_factor_k if x.missed_factor_k else np.inf for x in s]),
            v_min=self.v_min, v_max=self.v_max, sigma=f64([x.sigma_rad for x in s]),
        )
        self.mode = np.full(n, Mode.HOLD, dtype=np.int64)
        for i, p in enumerate(plans):
            self.table.leg_start[i] = pos[i]
            if p.route is not None and len(p.route):
                self.table.set_route(i, pos[i], p.route)
                self.mode[i] = Mode.ROUTE
            elif p.follow is not None:
                self.mode[i] = Mode.FOLLOW

        fol = [i for i, p in enumerate(plans) if p.follow is not None]
        fs = [plans[i].follow for i in fol]
        self.follow = FollowMe(
            followers=np.array(fol, dtype=np.int64),
            leaders=np.array([plans[i].leader_index for i in fol], dtype=np.int64),
            distance=f64([x.distance_m for x in fs]),
            angle_rad=np.radians(f64([x.angle_deg for x in fs])),
            spacing=f64([x.breadcrumb_spacing_m or np.inf for x in fs]),
            interval=f64([x.breadcrumb_interval_s or np.inf for x in fs]),
            gap_gain=f64([x.gap_gain for x in fs]),
            lookahead=f64([x.lookahead_m for x in fs]),
        )

        # Gain scheduling: gains designed at the displacement and at the planing speed,
        # interpolated linearly in surge speed between the two and held beyond them.
        self.planing_speed = f64([x.planing_speed_mps or t.planing_speed
                                  for x, t in zip(s, types, strict=True)])
        self.displacement_speed = f64([x.displacement_speed_mps for x in s])
        hg = [[heading_gains(t, u0, x.heading.omega_b, x.heading.zeta)
               for u0 in (x.displacement_speed_mps, ps)]
              for x, t, ps in zip(s, types, self.planing_speed, strict=True)]
        sg = [[speed_gains(t, u0, x.speed.omega_b, x.speed.zeta)
               for u0 in (x.displacement_speed_mps, ps)]
              for x, t, ps in zip(s, types, self.planing_speed, strict=True)]
        max_bar = np.radians(f64([x.max_handlebar_deg or t.handlebar_max_deg
                                  for x, t in zip(s, types, strict=True)]))
        self.heading_pid = ScheduledPID(
            kp=[[g.kp for g in row] for row in hg], ki=[[g.ki for g in row] for row in hg],
            kd=[[g.kd for g in row] for row in hg], out_min=-max_bar, out_max=max_bar)
        self.speed_pid = ScheduledPID(
            kp=[[g.kp for g in row] for row in sg], ki=[[g.ki for g in row] for row in sg],
            kd=np.zeros((n, 2)), out_min=np.zeros(n), out_max=np.full(n, 100.0))
        # Speed feed-forward: the throttle whose steady thrust holds the reference speed.
        self.x_u = f64([t.surge_damping[0] for t in types])
        self.x_uu = f64([t.surge_damping[1] for t in types])
        self.thrust_idle = f64([t.thrust_idle for t in types])
        self.thrust_span = f64([t.thrust_max - t.thrust_idle for t in types])

        self.los = ContinuousAngle(psi)
        self.heading_ref = ReferenceModel3(psi, f64([x.heading.reference_omega for x in s]),
                                           f64([x.heading.reference_zeta for x in s]))
        self.speed_ref = ReferenceModel3(u, f64([x.speed.reference_omega for x in s]),
                                         f64([x.speed.reference_zeta for x in s]))
        self.desired_speed = np.zeros(n)

    # -------------------------------------------------------------------------------------------
    def add_breadcrumbs(self, t: float, pos: np.ndarray, psi: np.ndarray):
        """Leaders drop breadcrumbs into their followers' queues; returns skipped (overflow)."""
        k, points = self.follow.drops(t, pos, psi)
        if not k.size:
            return np.empty(0, dtype=np.int64), np.empty(0, dtype=np.int64)
        vessels = self.follow.followers[k]
        overflow = self.table.append(vessels, points)
        return overflow, self.table.skip_oldest(overflow)

    def step(self, dt: float, pos: np.ndarray, psi: np.ndarray, u: np.ndarray, r: np.ndarray,
             sog: np.ndarray) -> tuple[np.ndarray, np.ndarray, StepEvents]:
        """One control step on the (true or estimated) state.

        Returns the handlebar target [rad], the throttle [%] and what happened.
        """
        sw = self.table.switch(pos, sog, dt)
        previous_mode = self.mode.copy()
        route_done = (self.mode == Mode.ROUTE) & ~self.table.has_target
        self.mode[route_done] = Mode.HOLD

        target = self.table.target()
        desired = self.table.target_speed()
        fol = self.follow.followers
        if fol.size:
            queued = self.table.has_target[fol]
            target[fol] = np.where(queued[:, None], target[fol], self.follow.carrot(pos, psi))
            v_follow = self.follow.speed(pos, psi, sog, self.v_min[fol], self.v_max[fol])
            desired[fol] = np.where(queued, np.minimum(v_follow, desired[fol]), v_follow)

        steering = self.mode != Mode.HOLD
        psi_los = los_angle(pos, target)
        psi_d = self.los.update(psi_los, active=steering)
        off_course = np.abs(wrap_pi(psi_los - psi))
        desired = np.where(self.slow_off_course, np.minimum(desired, gaussian_speed(
            off_course, self.v_min, self.v_max, self.table.sigma)), desired)
        desired = np.where(steering, desired, 0.0)
        self.desired_speed = desired

        psi_ref = self.heading_ref.step(np.where(steering, psi_d, psi), dt)
        u_ref = self.speed_ref.step(desired, dt)
        planing = np.clip((u - self.displacement_speed)
                          / (self.planing_speed - self.displacement_speed), 0.0, 1.0)

        e_psi = wrap_pi(psi_ref - psi)
        handlebar = self.heading_pid.step(e_psi, self.heading_ref.rate - r, planing, dt)
        ff_thrust = steady_thrust(self.x_u, self.x_uu, u_ref)
        ff = 100.0 * (ff_thrust - self.thrust_idle) / self.thrust_span
        throttle = self.speed_pid.step(u_ref - u, np.zeros_like(u), planing, dt, feedforward=ff)
        turning = np.clip((np.abs(e_psi) - TURN_RAMP_START) / TURN_RAMP_WIDTH, 0.0, 1.0)
        throttle = np.maximum(throttle, self.turn_throttle * turning)

        handlebar = np.where(steering, handlebar, 0.0)
        throttle = np.where(steering, throttle, 0.0)
        events = StepEvents(sw.reached, sw.reached_wp, sw.reached_rule, sw.missed,
                            sw.missed_wp, np.flatnonzero(self.mode != previous_mode))
        return handlebar, throttle, events
