"""The discrete-time world: N vessels stepped at a fixed dt, state in numpy arrays.

One step, for every vessel at once (design.md, "How data flows"):
    autopilot (ideal loop, true state) -> propulsion (throttle pot, engine lag, handlebar motor)
    -> jet forces -> hull nu_dot (Fossen 3-DOF, current) -> integrate nu
    -> pymunk: set world-frame velocities in one batch call, space.step integrates the pose and
       resolves hull contacts, read pose and velocity back in one batch call -> body frame
       (only when two hulls may touch within the step; otherwise the world takes the same
       pose step itself, World._may_touch).
The per-vessel arithmetic runs in compiled loops (numba) over the arrays: a Python-level
step costs a handful of calls whatever the fleet size.
Frames: local NED, x north, y east, psi clockwise from north. pymunk's (x, y, angle) are used as
(north, east, psi): a rotation from x toward y is clockwise seen from above, as psi is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb
from numba import njit, prange

from fleet.autopilot.autopilot import Autopilot, VesselPlan
from fleet.autopilot.tables import HANDLEBAR_CMD, THROTTLE_CMD
from links.compiled import use_threads_for
from vessels.catalog import VesselType, steady_thrust
from vessels.hull import hull_table, nu_dot
from vessels.waterjet import ENGINE_ON, THRUST, Propulsion, propulsion_step

_POSE_FIELDS = (pb.BodyFields.POSITION | pb.BodyFields.ANGLE | pb.BodyFields.VELOCITY
                | pb.BodyFields.ANGULAR_VELOCITY)
_VEL_FIELDS = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
_ARB_FIELDS = (pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID
               | pb.ArbiterFields.IS_FIRST_CONTACT | pb.ArbiterFields.NORMAL)
SPEED_LIMIT_FACTOR = 3.0  # a speed beyond this many times the type's top speed is a blow-up
CONTACT_MARGIN_M = 0.5  # hulls closer than this (bounding circles) may touch within a step
# The gap between hulls is measured up to this far; it shrinks by at most twice the fleet's
# top speed a step, so the contact test runs again only when that could have closed it.
CLEARANCE_HORIZON_M = 20.0


class BlowUp(RuntimeError):
    """The integration diverged; names the first vessel and the time."""

    def __init__(self, vessel: int, t: float, what: str):
        super().__init__(what)
        self.vessel, self.t, self.what = vessel, t, what


@dataclass(frozen=True)
class Contact:
    a: int
    b: int
    impact_speed: float  # m/s, closing speed along the contact normal


@njit(cache=True, parallel=True)
def _physics(eta, nu, hull, prop_p, prop_s, ap_s, motor_cmd, current_x, current_y, dt,
             vel_rows, row_of, vel_col, angvel_col, world_vel):
    """Actuators, jet forces and hull dynamics; integrates nu; fills pymunk's velocity rows.
    Each vessel on its own: shared among the threads."""
    for i in prange(eta.shape[0]):
        tau_x, tau_y, tau_n = propulsion_step(prop_p, prop_s, i, dt, ap_s[THROTTLE_CMD, i],
                                              ap_s[HANDLEBAR_CMD, i], motor_cmd[i])
        c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        u_c = current_x * c + current_y * s
        v_c = -current_x * s + current_y * c
        du, dv, dr = nu_dot(hull, i, nu[i, 0], nu[i, 1], nu[i, 2], u_c, v_c, tau_x, tau_y, tau_n)
        nu[i, 0] += du * dt
        nu[i, 1] += dv * dt
        nu[i, 2] += dr * dt
        xd = nu[i, 0] * c - nu[i, 1] * s
        yd = nu[i, 0] * s + nu[i, 1] * c
        world_vel[i, 0], world_vel[i, 1] = xd, yd
        row = row_of[i]
        vel_rows[row, vel_col] = xd
        vel_rows[row, vel_col + 1] = yd
        vel_rows[row, angvel_col] = nu[i, 2]


@njit(cache=True)
def _cell_key(cx, cy, mask):
    return ((cx * 73856093) ^ (cy * 19349663)) & mask


@njit(cache=True)
def _clearance(eta, world_vel, reach, dt, horizon):
    """The smallest gap (m) between two hulls' bounding circles grown by the step's travel and
    CONTACT_MARGIN_M, capped at horizon; <= 0: two hulls may touch within the step. A
    uniform grid of cells as wide as the widest pair of grown circles plus the horizon,
    bucketed by a hash of the cell (a counting sort): each vessel is tested against its own
    cell and the four that follow it, linear in the fleet whatever its formation."""
    n = eta.shape[0]
    grown = np.empty(n)
    widest = 0.0
    for i in range(n):
        grown[i] = reach[i] + math.hypot(world_vel[i, 0], world_vel[i, 1]) * dt
        widest = max(widest, grown[i])
    cell = 2.0 * widest + CONTACT_MARGIN_M + horizon
    size = 1
    while size < 2 * n:
        size *= 2
    mask = size - 1
    cx, cy = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    start = np.zeros(size + 1, dtype=np.int64)
    for i in range(n):
        cx[i], cy[i] = math.floor(eta[i, 0] / cell), math.floor(eta[i, 1] / cell)
        start[_cell_key(cx[i], cy[i], mask) + 1] += 1
    for k in range(size):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    bucket = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = _cell_key(cx[i], cy[i], mask)
        bucket[fill[k]] = i
        fill[k] += 1
    gap = horizon
    for i in range(n):
        for dx, dy in ((0, 0), (1, -1), (1, 0), (1, 1), (0, 1)):
            ox, oy = cx[i] + dx, cy[i] + dy
            k = _cell_key(ox, oy, mask)
            for b in range(start[k], start[k + 1]):
                j = bucket[b]
                if cx[j] != ox or cy[j] != oy or (dx == 0 and dy == 0 and j <= i):
                    continue
                gap = min(gap, math.hypot(eta[j, 0] - eta[i, 0], eta[j, 1] - eta[i, 1])
                          - grown[i] - grown[j] - CONTACT_MARGIN_M)
                if gap <= 0.0:
                    return gap
    return gap


@njit(cache=True)
def _fastest(world_vel):
    """The largest speed (m/s) in world_vel."""
    top = 0.0
    for i in range(world_vel.shape[0]):
        top = max(top, world_vel[i, 0] ** 2 + world_vel[i, 1] ** 2)
    return math.sqrt(top)


@njit(cache=True)
def _drift(eta, nu, world_vel, dt, speed_limit):
    """The pose step pymunk takes for a body no contact touches (no forces, no damping:
    p += v dt, angle += w dt), then nu in the body frame, as _read_back; returns the first
    vessel whose state is not finite or beyond its speed limit, or -1."""
    bad = -1
    for i in range(eta.shape[0]):
        xd, yd = world_vel[i, 0], world_vel[i, 1]
        eta[i, 0] += xd * dt
        eta[i, 1] += yd * dt
        eta[i, 2] += nu[i, 2] * dt
        c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        nu[i, 0] = xd * c + yd * s
        nu[i, 1] = -xd * s + yd * c
        ok = (abs(nu[i, 0]) <= speed_limit[i] and abs(nu[i, 1]) <= speed_limit[i]
              and math.isfinite(eta[i, 0] + eta[i, 1] + eta[i, 2] + nu[i, 2]))
        if not ok and (bad < 0 or i < bad):
            bad = i
    return bad


@njit(cache=True)
def _pose_rows(eta, nu, world_vel, order, pos_col, angle_col, vel_col, angvel_col, rows):
    """pymunk's pose rows (body order) from the world's state, to hand it back to pymunk."""
    for j in range(order.size):
        i = order[j]
        rows[j, pos_col], rows[j, pos_col + 1], rows[j, angle_col] = eta[i, 0], eta[i, 1], \
            eta[i, 2]
        rows[j, vel_col], rows[j, vel_col + 1] = world_vel[i, 0], world_vel[i, 1]
        rows[j, angvel_col] = nu[i, 2]


@njit(cache=True)
def _read_back(rows, order, pos_col, angle_col, vel_col, angvel_col, eta, nu, speed_limit):
    """Pose and velocity from pymunk's rows into eta, nu (body frame); returns the first
    vessel whose state is not finite or whose speed is beyond its limit, or -1."""
    bad = -1
    for j in range(rows.shape[0]):
        i = order[j]
        psi = rows[j, angle_col]
        eta[i, 0], eta[i, 1], eta[i, 2] = rows[j, pos_col], rows[j, pos_col + 1], psi
        c, s = math.cos(psi), math.sin(psi)
        xd, yd = rows[j, vel_col], rows[j, vel_col + 1]
        nu[i, 0] = xd * c + yd * s
        nu[i, 1] = -xd * s + yd * c
        nu[i, 2] = rows[j, angvel_col]
        ok = (abs(nu[i, 0]) <= speed_limit[i] and abs(nu[i, 1]) <= speed_limit[i]
              and math.isfinite(eta[i, 0] + eta[i, 1] + eta[i, 2] + nu[i, 2]))
        if not ok and (bad < 0 or i < bad):
            bad = i
    return bad


class World:
    def __init__(self, types: list[VesselType], start: np.ndarray, plans: list[VesselPlan],
                 dt: float, current_ned: tuple[float, float] = (0.0, 0.0),
                 engine_on: np.ndarray | None = None, mission_capacity: int = 1):
        """start is (N, 4): x, y, psi, u (surge speed) at t = 0; mission_capacity: the
        waypoints every autopilot queue holds at least (a GCS may upload missions)."""
        n = len(types)
        use_threads_for(n)
        self.n, self.dt, self.t, self.steps = n, dt, 0.0, 0
        self.types = types
        self.eta = np.array(start[:, :3], dtype=np.float64)  # x, y, psi
        self.nu = np.zeros((n, 3))  # u, v, r
        self.nu[:, 0] = start[:, 3]
        self.current = (float(current_ned[0]), float(current_ned[1]))
        self.hull = hull_table([t.model3 for t in types])
        self.prop = Propulsion.for_types(types)
        # Start with the engine already delivering the thrust that holds the start speed.
        self.prop.state[THRUST] = [max(steady_thrust(*t.surge_damping, u), t.thrust_idle)
                                   for t, u in zip(types, start[:, 3], strict=True)]
        if engine_on is not None:
            self.prop.state[ENGINE_ON] = engine_on
            self.prop.state[THRUST] *= engine_on
        self.speed_limit = SPEED_LIMIT_FACTOR * np.array([t.top_speed for t in types])
        self.autopilot = Autopilot(plans, self.eta, self.nu, mission_capacity)
        # Vessels whose actuators are commanded from outside (networked boards, a GCS's
        # sticks): the world's autopilot still judges their waypoints on the true state, but
        # does not steer them. Set through `external`.
        self.external_mask = np.zeros(n, dtype=np.bool_)
        self._external_rows = np.empty(0, dtype=np.int64)
        self.external_handlebar = np.zeros(n)  # rad
        self.external_throttle = np.zeros(n)  # %
        self.external_motor = np.full(n, np.nan)  # a firmware's motor direction; NaN: none
        self.world_vel = np.zeros((n, 2))  # NED velocity before the contact step
        self.n_events = 0
        # pymunk steps only when two hulls may touch; otherwise the world takes its pose
        # step itself (the same arithmetic) and pymunk's bodies are brought up to date
        # before its next step.
        self.reach = np.array([max(math.hypot(x, y) for x, y in t.hull_outline())
                               for t in types])  # m, bounding circle about the CG
        self._pymunk_current = True  # pymunk's bodies hold the world's state
        self._touching = False  # pymunk had arbiters after its last step
        self._clearance_m = 0.0  # no two hulls closer than this (grown circles); 0: test
        self._build_space()

    @property
    def external(self) -> np.ndarray:
        return self._external_rows

    @external.setter
    def external(self, vessels: np.ndarray) -> None:
        self.external_mask[:] = False
        self.external_mask[vessels] = True
        self._external_rows = np.flatnonzero(self.external_mask)

    # -- pymunk -------------------------------------------------------------------------------
    def _build_space(self) -> None:
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 1.0  # the hull model owns all damping
        bodies = []
        for i, t in enumerate(self.types):
            body = pymunk.Body(t.contact_mass, t.contact_moment)
            body.position = (float(self.eta[i, 0]), float(self.eta[i, 1]))
            body.angle = float(self.eta[i, 2])
            shape = pymunk.Poly(body, t.hull_outline())
            shape.elasticity, shape.friction = 0.2, 0.5
            self.space.add(body, shape)
            bodies.append(body)
        ids = pb.Buffer()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, ids)
        native_ids = np.frombuffer(ids.int_buf(), dtype=np.uintp)
        index_of = {b.id: i for i, b in enumerate(bodies)}
        # Row j of every batch buffer is vessel order[j]; row_of is the inverse.
        self.order = np.array([index_of[int(b)] for b in native_ids], dtype=np.int64)
        self.row_of = np.argsort(self.order)
        self._id_to_vessel = index_of
        vel_layout = pb.get_body_layout(_VEL_FIELDS)
        self._vel_col = vel_layout[pb.BodyFields.VELOCITY][0]
        self._angvel_col = vel_layout[pb.BodyFields.ANGULAR_VELOCITY][0]
        self._vel_rows = np.zeros((self.n, vel_layout.float_stride))
        self._vel_buf = pb.Buffer()
        self._vel_buf.set_float_buf(self._vel_rows.reshape(-1))
        pose = pb.get_body_layout(_POSE_FIELDS)
        self._pose_cols = (pose[pb.BodyFields.POSITION][0], pose[pb.BodyFields.ANGLE][0],
                           pose[pb.BodyFields.VELOCITY][0],
                           pose[pb.BodyFields.ANGULAR_VELOCITY][0])
        self._pose_buf = pb.Buffer()
        self._arb_buf = pb.Buffer()
        self._arb_layout = pb.get_arbiter_layout(_ARB_FIELDS)

    # -- stepping -----------------------------------------------------------------------------
    @property
    def sog(self) -> np.ndarray:
        return np.hypot(self.nu[:, 0], self.nu[:, 1])

    @property
    def throttle_cmd(self) -> np.ndarray:
        return self.autopilot.state[THROTTLE_CMD]

    def step(self) -> list[Contact]:
        """Advance dt. Autopilot events are in autopilot.events[:, :self.n_events]."""
        dt = self.dt
        self.n_events = self.autopilot.control(self.eta, self.nu, dt, self.external_mask)
        ext = self._external_rows
        if ext.size:
            self.autopilot.state[HANDLEBAR_CMD, ext] = self.external_handlebar[ext]
            self.autopilot.state[THROTTLE_CMD, ext] = self.external_throttle[ext]
        _physics(self.eta, self.nu, self.hull, self.prop.params, self.prop.state,
                 self.autopilot.state, self.external_motor, self.current[0], self.current[1],
                 dt, self._vel_rows, self.row_of, self._vel_col, self._angvel_col,
                 self.world_vel)
        if self._may_touch(dt):
            contacts, bad = self._pymunk_step(dt)
        else:
            contacts, bad = [], _drift(self.eta, self.nu, self.world_vel, dt, self.speed_limit)
            self._pymunk_current = False
        self.steps += 1
        self.t = self.steps * dt
        if bad >= 0:
            speed = float(np.abs(self.nu[bad, :2]).max())
            raise BlowUp(bad, self.t, f"speed {speed:.3g} m/s, limit "
                         f"{self.speed_limit[bad]:.3g}" if math.isfinite(speed)
                         else "state is not finite")
        return contacts

    def _may_touch(self, dt: float) -> bool:
        """Whether two hulls may touch within this step. The last measured gap less the
        most this and the earlier steps' travel can have closed it (two vessels at the
        fleet's top speed, head on); measured again when that is not positive."""
        if self._touching:
            self._clearance_m = 0.0  # measured again once pymunk lets go
            return True
        self._clearance_m -= 2.0 * _fastest(self.world_vel) * dt
        if self._clearance_m <= 0.0:
            self._clearance_m = _clearance(self.eta, self.world_vel, self.reach, dt,
                                           CLEARANCE_HORIZON_M)
        return self._clearance_m <= 0.0

    def _pymunk_step(self, dt: float) -> tuple[list[Contact], int]:
        """pymunk integrates the poses and resolves the contacts; (new contacts, the first
        vessel out of bounds or -1)."""
        if self._pymunk_current:
            pb.set_space_bodies(self.space, _VEL_FIELDS, self._vel_buf)
        else:
            rows = np.zeros((self.n, pb.get_body_layout(_POSE_FIELDS).float_stride))
            _pose_rows(self.eta, self.nu, self.world_vel, self.order, *self._pose_cols, rows)
            buf = pb.Buffer()
            buf.set_float_buf(rows.reshape(-1))
            pb.set_space_bodies(self.space, _POSE_FIELDS, buf)
        self.space.step(dt)
        contacts = self._contacts()
        self._pose_buf.clear()
        pb.get_space_bodies(self.space, _POSE_FIELDS, self._pose_buf)
        rows = np.frombuffer(self._pose_buf.float_buf(), dtype=np.float64).reshape(self.n, -1)
        self._pymunk_current = True
        return contacts, _read_back(rows, self.order, *self._pose_cols, self.eta, self.nu,
                                    self.speed_limit)

    def _contacts(self) -> list[Contact]:
        """New hull contacts of this step, with the closing speed just before impact."""
        self._arb_buf.clear()
        pb.get_space_arbiters(self.space, _ARB_FIELDS, self._arb_buf)
        ints = np.frombuffer(self._arb_buf.int_buf(), dtype=np.uintp)
        self._touching = bool(ints.size)
        if not ints.size:
            return []
        lay = self._arb_layout
        ints = ints.reshape(-1, lay.int_stride)
        floats = np.frombuffer(self._arb_buf.float_buf(), dtype=np.float64)
        floats = floats.reshape(-1, lay.float_stride)
        first = ints[:, lay[pb.ArbiterFields.IS_FIRST_CONTACT][0]].astype(bool)
        out = []
        vel = self.world_vel
        for row in np.flatnonzero(first):
            a = self._id_to_vessel[int(ints[row, lay[pb.ArbiterFields.BODY_A_ID][0]])]
            b = self._id_to_vessel[int(ints[row, lay[pb.ArbiterFields.BODY_B_ID][0]])]
            nx, ny = floats[row, lay[pb.ArbiterFields.NORMAL][0]:][:2]
            closing = abs((vel[a, 0] - vel[b, 0]) * nx + (vel[a, 1] - vel[b, 1]) * ny)
            out.append(Contact(min(a, b), max(a, b), float(closing)))
        return out
