"""Hull contacts: when two hulls may touch, and pymunk for the steps in which they may.

pymunk integrates the pose and resolves the contacts only when two hulls may touch within a
step (`HullContacts.may_touch`); otherwise the world takes the same pose step itself. The
test is a uniform grid of bounding circles (`_clearance`), run again only when the fleet's
top speed could have closed the gap it last measured. pymunk's (x, y, angle) are used as
(north, east, psi): a rotation from x toward y is clockwise seen from above, as psi is. Its
bodies have no gravity and no damping (the hull model owns damping); the contact mass is the
rigid-body mass plus a share of the added mass (vessels.catalog). pymunk 7's `pymunk.batch`
moves every body's pose and velocity through one buffer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb
from numba import njit

from fleet.sim.grid import fastest, near_pairs
from links.compiled import hypot
from vessels.catalog import VesselType

_POSE_FIELDS = (pb.BodyFields.POSITION | pb.BodyFields.ANGLE | pb.BodyFields.VELOCITY
                | pb.BodyFields.ANGULAR_VELOCITY)
_VEL_FIELDS = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
_ARB_FIELDS = (pb.ArbiterFields.BODY_A_ID | pb.ArbiterFields.BODY_B_ID
               | pb.ArbiterFields.IS_FIRST_CONTACT | pb.ArbiterFields.NORMAL)
CONTACT_MARGIN_M = 0.5  # hulls closer than this (bounding circles) may touch within a step
# The gap between hulls is measured up to this far; it shrinks by at most twice the fleet's
# top speed a step, so the contact test runs again only when that could have closed it.
CLEARANCE_HORIZON_M = 20.0
KINEMATIC_PLACEHOLDER = [(0.5, 0.0), (-0.5, 0.5), (-0.5, -0.5)]  # a slot's hull until it has one


@dataclass(frozen=True)
class Contact:
    a: int
    b: int
    impact_speed: float  # m/s, closing speed along the contact normal


@njit(cache=True)
def _clearance(eta, world_vel, reach, dt, horizon, dynamic):
    """The smallest gap (m) between two hulls' bounding circles grown by the step's travel and
    CONTACT_MARGIN_M, capped at horizon; <= 0: two hulls may touch within the step. The
    pairs tested are those within the widest pair of grown circles plus the horizon
    (fleet.sim.grid), but for pairs of kinematic hulls (rows from `dynamic` on), which pymunk
    does not collide."""
    n = eta.shape[0]
    grown = np.empty(n)
    widest = 0.0
    for i in range(n):
        grown[i] = reach[i] + hypot(world_vel[i, 0], world_vel[i, 1]) * dt
        widest = max(widest, grown[i])
    gap = horizon  # a pair farther apart than that has a gap wider than the horizon
    for key in near_pairs(eta, 2.0 * widest + CONTACT_MARGIN_M + horizon):
        i, j = key // n, key % n
        if i >= dynamic:
            continue
        gap = min(gap, hypot(eta[j, 0] - eta[i, 0], eta[j, 1] - eta[i, 1])
                  - grown[i] - grown[j] - CONTACT_MARGIN_M)
        if gap <= 0.0:
            return gap
    return gap


@njit(cache=True)
def _velocity_rows(nu, world_vel, row_of, vel_col, angvel_col, rows):
    """pymunk's velocity rows (body order): the world-frame velocity R(psi) nu."""
    for i in range(nu.shape[0]):
        r = row_of[i]
        rows[r, vel_col], rows[r, vel_col + 1] = world_vel[i, 0], world_vel[i, 1]
        rows[r, angvel_col] = nu[i, 2]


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
def _read_back(rows, order, pos_col, angle_col, vel_col, angvel_col, eta, nu):
    """Pose and velocity from pymunk's rows into eta, nu: each world velocity back to the
    body frame with the heading it was written with (eta's, before it takes pymunk's new
    angle), so that the frame's rotation, already in nu, is not counted again."""
    for j in range(rows.shape[0]):
        i = order[j]
        c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        eta[i, 0], eta[i, 1], eta[i, 2] = rows[j, pos_col], rows[j, pos_col + 1], \
            rows[j, angle_col]
        xd, yd = rows[j, vel_col], rows[j, vel_col + 1]
        nu[i, 0] = xd * c + yd * s
        nu[i, 1] = -xd * s + yd * c
        nu[i, 2] = rows[j, angvel_col]


class HullContacts:
    """The pymunk space of a fleet's hulls, and the test of when it must step."""

    def __init__(self, types: list[VesselType], eta: np.ndarray,
                 groups: np.ndarray | None = None, kinematic: int = 0):
        """eta: the poses of the vessels and then of `kinematic` bodies (moved from
        outside, of infinite mass: fleet.traffic.ships's ships, each given its hull by `reshape`);
        groups: per vessel a contact group, 0 none: hulls of one group pass through each
        other (pymunk's shape filter group)."""
        self.dynamic = len(types)
        self.n = self.dynamic + kinematic
        outlines = [t.hull_outline() for t in types] + [KINEMATIC_PLACEHOLDER] * kinematic
        self.reach = np.array([max(hypot(x, y) for x, y in o)
                               for o in outlines])  # m, bounding circle about the CG
        # pymunk's bodies hold the world's state (never so with kinematic bodies, which are
        # moved between its steps)
        self.current = not kinematic
        self._touching = False  # pymunk had arbiters after its last step
        self._clearance_m = 0.0  # no two hulls closer than this (grown circles); 0: test
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.damping = 1.0  # the hull model owns all damping
        bodies = []
        self.shapes = []
        for i, outline in enumerate(outlines):
            if i < self.dynamic:
                body = pymunk.Body(types[i].contact_mass, types[i].contact_moment)
            else:
                body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            body.position = (float(eta[i, 0]), float(eta[i, 1]))
            body.angle = float(eta[i, 2])
            shape = self._shape(body, outline)
            if groups is not None and i < self.dynamic and groups[i]:
                shape.filter = pymunk.ShapeFilter(group=int(groups[i]))
            self.space.add(body, shape)
            bodies.append(body)
            self.shapes.append(shape)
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
        self._pose_stride = pose.float_stride
        self._pose_cols = (pose[pb.BodyFields.POSITION][0], pose[pb.BodyFields.ANGLE][0],
                           pose[pb.BodyFields.VELOCITY][0],
                           pose[pb.BodyFields.ANGULAR_VELOCITY][0])
        self._pose_buf = pb.Buffer()
        self._arb_buf = pb.Buffer()
        self._arb_layout = pb.get_arbiter_layout(_ARB_FIELDS)

    @staticmethod
    def _shape(body: pymunk.Body, outline: list[tuple[float, float]]) -> pymunk.Poly:
        shape = pymunk.Poly(body, outline)
        shape.elasticity, shape.friction = 0.2, 0.5
        return shape

    def reshape(self, i: int, outline: list[tuple[float, float]]) -> None:
        """Kinematic body i takes a new hull (a traffic slot's new ship)."""
        old = self.shapes[i]
        self.shapes[i] = self._shape(old.body, outline)
        self.space.remove(old)
        self.space.add(self.shapes[i])
        self.reach[i] = max(hypot(x, y) for x, y in outline)
        self._clearance_m = 0.0  # measured again

    def may_touch(self, eta: np.ndarray, world_vel: np.ndarray, dt: float) -> bool:
        """Whether two hulls may touch within this step. The last measured gap less the
        most this and the earlier steps' travel can have closed it (two vessels at the
        fleet's top speed, head on); measured again when that is not positive."""
        if self._touching:
            self._clearance_m = 0.0  # measured again once pymunk lets go
            return True
        self._clearance_m -= 2.0 * fastest(world_vel) * dt
        if self._clearance_m <= 0.0:
            self._clearance_m = _clearance(eta, world_vel, self.reach, dt, CLEARANCE_HORIZON_M,
                                           self.dynamic)
        return self._clearance_m <= 0.0

    def step(self, eta: np.ndarray, nu: np.ndarray, world_vel: np.ndarray,
             dt: float) -> list[Contact]:
        """pymunk integrates the poses from the world velocities R(psi) nu and resolves the
        contacts; the poses and body-frame velocities come back into eta and nu, each
        velocity turned with the heading pymunk reports with it. Returns the new contacts."""
        if self.current:
            _velocity_rows(nu, world_vel, self.row_of, self._vel_col, self._angvel_col,
                           self._vel_rows)
            pb.set_space_bodies(self.space, _VEL_FIELDS, self._vel_buf)
        else:
            rows = np.zeros((self.n, self._pose_stride))
            _pose_rows(eta, nu, world_vel, self.order, *self._pose_cols, rows)
            buf = pb.Buffer()
            buf.set_float_buf(rows.reshape(-1))
            pb.set_space_bodies(self.space, _POSE_FIELDS, buf)
        self.space.step(dt)
        contacts = self._contacts(world_vel)
        self._pose_buf.clear()
        pb.get_space_bodies(self.space, _POSE_FIELDS, self._pose_buf)
        rows = np.frombuffer(self._pose_buf.float_buf(), dtype=np.float64).reshape(self.n, -1)
        _read_back(rows, self.order, *self._pose_cols, eta, nu)
        self.current = self.dynamic == self.n
        return contacts

    def _contacts(self, world_vel: np.ndarray) -> list[Contact]:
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
        vel = world_vel
        for row in np.flatnonzero(first):
            a = self._id_to_vessel[int(ints[row, lay[pb.ArbiterFields.BODY_A_ID][0]])]
            b = self._id_to_vessel[int(ints[row, lay[pb.ArbiterFields.BODY_B_ID][0]])]
            nx, ny = floats[row, lay[pb.ArbiterFields.NORMAL][0]:][:2]
            closing = abs((vel[a, 0] - vel[b, 0]) * nx + (vel[a, 1] - vel[b, 1]) * ny)
            out.append(Contact(min(a, b), max(a, b), float(closing)))
        # chipmunk's arbiters come in its hash set's order, which hangs on memory addresses:
        # sorted, one step's contacts come in the same order every run
        return sorted(out, key=lambda c: (c.a, c.b))
