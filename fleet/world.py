"""The discrete-time world: N vessels stepped at a fixed dt, state in structure-of-arrays.

One step, for every vessel at once (design.md, "How data flows"):
    autopilot (ideal loop, true state) -> propulsion (throttle pot, engine lag, handlebar motor)
    -> jet forces -> hull nu_dot (Fossen 3-DOF, current) -> integrate nu
    -> pymunk: set world-frame velocities in one batch call, space.step integrates the pose and
       resolves hull contacts, read pose and velocity back in one batch call -> body frame.
Frames: local NED, x north, y east, psi clockwise from north. pymunk's (x, y, angle) are used as
(north, east, psi): a rotation from x toward y is clockwise seen from above, as psi is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb

from fleet.autopilot.autopilot import Autopilot, StepEvents, VesselPlan
from vessels.catalog import VesselType, steady_thrust
from vessels.hull import HullArrays
from vessels.waterjet import Propulsion

_POSE_FIELDS = (pb.BodyFields.POSITION | pb.BodyFields.ANGLE | pb.BodyFields.VELOCITY
                | pb.BodyFields.ANGULAR_VELOCITY)
_VEL_FIELDS = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
_ARB_FIELDS = (pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID
               | pb.ArbiterFields.IS_FIRST_CONTACT | pb.ArbiterFields.NORMAL)
SPEED_LIMIT_FACTOR = 3.0  # a speed beyond this many times the type's top speed is a blow-up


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


def body_to_world(psi: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = np.cos(psi), np.sin(psi)
    return u * c - v * s, u * s + v * c


def world_to_body(psi: np.ndarray, xd: np.ndarray, yd: np.ndarray):
    c, s = np.cos(psi), np.sin(psi)
    return xd * c + yd * s, -xd * s + yd * c


class World:
    def __init__(self, types: list[VesselType], start: np.ndarray, plans: list[VesselPlan],
                 dt: float, current_ned: tuple[float, float] = (0.0, 0.0)):
        """start is (N, 4): x, y, psi, u (surge speed) at t = 0."""
        n = len(types)
        self.n, self.dt, self.t, self.steps = n, dt, 0.0, 0
        self.types = types
        self.eta = np.array(start[:, :3], dtype=np.float64)  # x, y, psi
        self.nu = np.zeros((n, 3))  # u, v, r
        self.nu[:, 0] = start[:, 3]
        self.current = np.asarray(current_ned, dtype=np.float64)
        self.hull = HullArrays([t.model3 for t in types])
        self.prop = Propulsion(
            thrust_idle=[t.thrust_idle for t in types],
            thrust_max=[t.thrust_max for t in types],
            engine_tau=[t.engine_tau for t in types],
            jet_arm=[t.jet_arm for t in types],
            handlebar_max=np.radians([t.handlebar_max_deg for t in types]),
            handlebar_rate=np.radians([t.handlebar_rate_deg_s for t in types]),
            counts_per_rad=[np.degrees(1.0) / t.deg_per_count for t in types],
            deadband_counts=[t.deadband_counts for t in types],
            nozzle_ratio=[t.nozzle_ratio for t in types],
        )
        # Start with the engine already delivering the thrust that holds the start speed.
        self.prop.thrust[:] = [max(steady_thrust(*t.surge_damping, u), t.thrust_idle)
                               for t, u in zip(types, start[:, 3], strict=True)]
        self.speed_limit = SPEED_LIMIT_FACTOR * np.array([t.top_speed for t in types])
        self.autopilot = Autopilot(plans, self.eta[:, :2], self.eta[:, 2], self.nu[:, 0])
        self.handlebar_cmd = np.zeros(n)
        self.throttle_cmd = np.zeros(n)
        self._build_space()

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
        # Row j of every batch buffer is vessel order[j]; id -> vessel for the arbiters.
        self.order = np.array([index_of[int(b)] for b in native_ids], dtype=np.int64)
        self._id_to_vessel = index_of
        self._vel_layout = pb.get_body_layout(_VEL_FIELDS)
        self._pose_layout = pb.get_body_layout(_POSE_FIELDS)
        self._vel_rows = np.zeros((self.n, self._vel_layout.float_stride))
        self._vel_buf = pb.Buffer()
        self._vel_buf.set_float_buf(self._vel_rows.reshape(-1))
        self._pose_buf = pb.Buffer()
        self._arb_buf = pb.Buffer()
        self._arb_layout = pb.get_arbiter_layout(_ARB_FIELDS)

    def _col(self, layout, field) -> slice:
        off, width = layout[field]
        return slice(off, off + width)

    # -- stepping -----------------------------------------------------------------------------
    @property
    def sog(self) -> np.ndarray:
        return np.hypot(self.nu[:, 0], self.nu[:, 1])

    def current_body(self) -> np.ndarray:
        uc, vc = world_to_body(self.eta[:, 2], self.current[0], self.current[1])
        return np.stack((uc, vc, np.zeros(self.n)), axis=1)

    def step(self) -> tuple[StepEvents, list[Contact]]:
        dt = self.dt
        pos, psi = self.eta[:, :2], self.eta[:, 2]
        handlebar, throttle, events = self.autopilot.step(
            dt, pos, psi, self.nu[:, 0], self.nu[:, 2], self.sog)
        self.handlebar_cmd, self.throttle_cmd = handlebar, throttle
        self.prop.step(dt, throttle, handlebar)
        nu_dot = self.hull.nu_dot(self.nu, self.current_body(), self.prop.forces())
        self.nu += nu_dot * dt

        xd, yd = body_to_world(psi, self.nu[:, 0], self.nu[:, 1])
        vel = self._vel_rows
        vel[:, self._col(self._vel_layout, pb.BodyFields.VELOCITY)] = np.stack(
            (xd, yd), axis=1)[self.order]
        vel[:, self._col(self._vel_layout, pb.BodyFields.ANGULAR_VELOCITY)] = \
            self.nu[self.order, 2:3]
        pb.set_space_bodies(self.space, _VEL_FIELDS, self._vel_buf)
        self.space.step(dt)
        contacts = self._contacts(xd, yd)

        self._pose_buf.clear()
        pb.get_space_bodies(self.space, _POSE_FIELDS, self._pose_buf)
        rows = np.frombuffer(self._pose_buf.float_buf(), dtype=np.float64).reshape(self.n, -1)
        lay = self._pose_layout
        o = self.order
        self.eta[o, :2] = rows[:, self._col(lay, pb.BodyFields.POSITION)]
        self.eta[o, 2] = rows[:, self._col(lay, pb.BodyFields.ANGLE)][:, 0]
        wv = rows[:, self._col(lay, pb.BodyFields.VELOCITY)]
        u, v = world_to_body(self.eta[o, 2], wv[:, 0], wv[:, 1])
        self.nu[o, 0], self.nu[o, 1] = u, v
        self.nu[o, 2] = rows[:, self._col(lay, pb.BodyFields.ANGULAR_VELOCITY)][:, 0]

        self.steps += 1
        self.t = self.steps * dt
        self._check_blow_up()
        return events, contacts

    def _contacts(self, xd: np.ndarray, yd: np.ndarray) -> list[Contact]:
        """New hull contacts of this step, with the closing speed just before impact."""
        self._arb_buf.clear()
        pb.get_space_arbiters(self.space, _ARB_FIELDS, self._arb_buf)
        ints = np.frombuffer(self._arb_buf.int_buf(), dtype=np.uintp)
        if not ints.size:
            return []
        lay = self._arb_layout
        ints = ints.reshape(-1, lay.int_stride)
        floats = np.frombuffer(self._arb_buf.float_buf(), dtype=np.float64)
        floats = floats.reshape(-1, lay.float_stride)
        first = ints[:, lay[pb.ArbiterFields.IS_FIRST_CONTACT][0]].astype(bool)
        out = []
        for row in np.flatnonzero(first):
            a = self._id_to_vessel[int(ints[row, lay[pb.ArbiterFields.BODY_A_ID][0]])]
            b = self._id_to_vessel[int(ints[row, lay[pb.ArbiterFields.BODY_B_ID][0]])]
            normal = floats[row, self._col(lay, pb.ArbiterFields.NORMAL)]
            closing = abs((xd[a] - xd[b]) * normal[0] + (yd[a] - yd[b]) * normal[1])
            out.append(Contact(min(a, b), max(a, b), float(closing)))
        return out

    def _check_blow_up(self) -> None:
        speed = np.abs(self.nu[:, :2]).max(axis=1)
        bad = ~(speed <= self.speed_limit) | ~np.isfinite(self.eta).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise BlowUp(i, self.t, f"speed {speed[i]:.3g} m/s, limit {self.speed_limit[i]:.3g}"
                         if np.isfinite(speed[i]) else "state is not finite")
