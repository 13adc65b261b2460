"""The discrete-time world: the plant of N vessels stepped at a fixed dt, state in numpy arrays.

`World.step(command)` takes one actuator command per vessel (an `Actuation` table, from the
ideal autopilot or from the boards; fleet.autopilot.stage says who) and, for every vessel at once:
    propulsion (throttle pot, engine lag, handlebar motor) -> jet forces
    (+ wind and the waves' mean drift, fleet.sim.environment)
    -> hull nu_dot (Fossen 3-DOF, current) -> integrate nu
    -> pose: pymunk integrates it and resolves hull contacts when two hulls may touch within
       the step (fleet.sim.contact), otherwise the world takes the same pose step itself
    -> heave, roll and pitch of the 6-DOF vessels, toward the wave surface at their CG.
Nothing outside the world writes its arrays: the traffic's ships move through
set_kinematic and set_outline. The per-vessel arithmetic runs in compiled loops
(numba) over the arrays: a Python-level step costs a handful of calls whatever the fleet size.
Frames: local NED, x north, y east, psi clockwise from north.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from fleet.sim.contact import Contact, HullContacts
from fleet.sim.environment import (
    Sea,
    SeaNow,
    SeaParam,
    calm_sea,
    elevations,
    sea_params,
    wave_following,
)
from links.compiled import hypot, use_threads_for
from vessels.catalog import VesselType
from vessels.hull import Vertical, hull_table, nu_dot, vertical_step
from vessels.waterjet import Actuation, JetState, Propulsion, propulsion_step

SPEED_LIMIT_FACTOR = 3.0  # a speed beyond this many times the type's top speed is a blow-up
CAPSIZE_ROLL_RAD = math.radians(90.0)
CAPSIZE_PITCH_RAD = math.radians(60.0)
HEAVE_LIMIT_M = 100.0  # a heave beyond this has left the water numerically
SURFACE_EVERY_STEPS = 2  # the wave surface under a 6-DOF vessel, sampled at 25 Hz at dt 0.02:
# its natural periods are 1.9 s and more, and the waves' own 1 s and more


class BlowUp(RuntimeError):
    """The integration diverged, or a vessel capsized; names the first vessel and the time."""

    def __init__(self, vessel: int, t: float, what: str, kind: str = "numerical blow-up"):
        super().__init__(what)
        self.vessel, self.t, self.what, self.kind = vessel, t, what, kind


@njit(cache=True, parallel=True)
def _physics(eta, nu, nu_rate, hull, prop_p, prop_s, command, current_x, current_y, dt,
             world_vel, sea_p, sea_now):
    """Actuators, jet forces, wind and wave drift (sea_now, a SeaNow column), hull dynamics;
    integrates nu over the step (Heun's method, the step's forces held: second order, so a
    hull spinning and sliding without damping keeps its kinetic energy) and keeps the step's
    mean d nu / dt in nu_rate (what an accelerometer feels); the world-frame velocity
    R(psi) nu for the pose step. Each vessel on its own: shared among the threads."""
    sea_on = sea_now[SeaNow.ON] != 0.0
    wind_x, wind_y = sea_now[SeaNow.WIND_X], sea_now[SeaNow.WIND_Y]
    drift_x, drift_y = sea_now[SeaNow.DRIFT_X], sea_now[SeaNow.DRIFT_Y]
    for i in prange(eta.shape[0]):
        c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        u_c = current_x * c + current_y * s
        v_c = -current_x * s + current_y * c
        u, v, r = nu[i, 0], nu[i, 1], nu[i, 2]
        tau_x, tau_y, tau_n = propulsion_step(prop_p, prop_s, i, dt, command, u - u_c)
        if sea_on:
            # wind on the relative air velocity (Fossen 2011, 8.1), in the body frame
            u_rw = u - (wind_x * c + wind_y * s)
            v_rw = v - (-wind_x * s + wind_y * c)
            speed_rw = hypot(u_rw, v_rw)
            tau_x -= sea_p[SeaParam.WIND_X, i] * speed_rw * u_rw
            tau_y -= sea_p[SeaParam.WIND_Y, i] * speed_rw * v_rw
            tau_n -= sea_p[SeaParam.WIND_N, i] * u_rw * v_rw
            # the waves' mean drift, along their run, on the hull's width across them
            fx, fy = drift_x * c + drift_y * s, -drift_x * s + drift_y * c
            push = sea_p[SeaParam.DRIFT, i] * (sea_p[SeaParam.LENGTH, i] * abs(fy)
                                               + sea_p[SeaParam.BEAM, i] * abs(fx))
            tau_x += push * fx
            tau_y += push * fy
        du, dv, dr = nu_dot(hull, i, u, v, r, u_c, v_c, tau_x, tau_y, tau_n)
        du2, dv2, dr2 = nu_dot(hull, i, u + du * dt, v + dv * dt, r + dr * dt, u_c, v_c, tau_x,
                               tau_y, tau_n)
        nu_rate[i, 0] = 0.5 * (du + du2)
        nu_rate[i, 1] = 0.5 * (dv + dv2)
        nu_rate[i, 2] = 0.5 * (dr + dr2)
        nu[i, 0] = u + nu_rate[i, 0] * dt
        nu[i, 1] = v + nu_rate[i, 1] * dt
        nu[i, 2] = r + nu_rate[i, 2] * dt
        world_vel[i, 0] = nu[i, 0] * c - nu[i, 1] * s
        world_vel[i, 1] = nu[i, 0] * s + nu[i, 1] * c


@njit(cache=True)
def _drift(eta, nu, world_vel, dt, speed_limit):
    """The pose step pymunk takes for a body no contact touches (no forces, no damping:
    p += v dt, angle += w dt): eta_dot = R(psi) nu, with nu as the hull integrated it (it
    already holds the rotation of the body frame: projecting it onto the new heading would
    count that rotation twice). Returns the first vessel whose state went bad (not finite, or
    beyond its speed limit), or -1."""
    bad = -1
    for i in range(eta.shape[0]):
        eta[i, 0] += world_vel[i, 0] * dt
        eta[i, 1] += world_vel[i, 1] * dt
        eta[i, 2] += nu[i, 2] * dt
        ok = (abs(nu[i, 0]) <= speed_limit[i] and abs(nu[i, 1]) <= speed_limit[i]
              and math.isfinite(eta[i, 0] + eta[i, 1] + eta[i, 2] + nu[i, 2]))
        if not ok and bad < 0:
            bad = i
    return bad


@njit(cache=True, parallel=True)
def _vertical(eta, nu, vert_p, vert, heave_acc, waves, phasor, last, surface, sample, t, dt):
    """Heave, roll and pitch of the 6-DOF vessels toward the wave surface at their CG,
    surface[i] = (zeta, d zeta/dx, d zeta/dy), sampled afresh at time t when `sample`
    (fleet.sim.environment.wave_following) and held between, and the step's heave acceleration;
    returns the first vessel that capsized, or -1."""
    n = eta.shape[0]
    capsized = np.full(n, False)
    for i in prange(n):
        if vert_p[Vertical.SIX_DOF, i] == 0.0:
            continue
        if sample:
            surface[i, 0], surface[i, 1], surface[i, 2] = wave_following(
                waves, phasor, last, i, eta[i, 0], eta[i, 1], t)
        zeta, sx, sy = surface[i, 0], surface[i, 1], surface[i, 2]
        c, s = math.cos(eta[i, 2]), math.sin(eta[i, 2])
        w = vert[i, 3]
        vertical_step(vert_p, i, vert, dt, zeta, sx * c + sy * s, -sx * s + sy * c,
                      nu[i, 0], nu[i, 2])
        heave_acc[i] = (vert[i, 3] - w) / dt
        capsized[i] = not (abs(vert[i, 1]) < CAPSIZE_ROLL_RAD
                           and abs(vert[i, 2]) < CAPSIZE_PITCH_RAD
                           and abs(vert[i, 0]) < HEAVE_LIMIT_M)  # NaN included
    for i in range(n):
        if capsized[i]:
            return i
    return -1


@njit(cache=True)
def _first_bad(eta, nu, speed_limit):
    """The first vessel whose state is not finite or beyond its speed limit, or -1."""
    for i in range(eta.shape[0]):
        if not (abs(nu[i, 0]) <= speed_limit[i] and abs(nu[i, 1]) <= speed_limit[i]
                and math.isfinite(eta[i, 0] + eta[i, 1] + eta[i, 2] + nu[i, 2])):
            return i
    return -1


class Motion(NamedTuple):
    """The vessels' motion as the boards' sensors read it, handed to compiled code as one
    (fleet.networked.boards): pose, body velocity and its rate, 6-DOF motions."""

    eta: np.ndarray  # (n, 3): x, y, psi
    nu: np.ndarray  # (n, 3): u, v, r
    nu_dot: np.ndarray  # (n, 3): the last step's mean d nu / dt
    vert: np.ndarray  # (n, 6): z, phi, theta, w, p, q (zero for 3-DOF vessels)
    heave_acc: np.ndarray  # (n,): d w / dt over the last step
    world_vel: np.ndarray  # (n, 2): NED velocity


def actuation(n: int, engine_on: np.ndarray) -> np.ndarray:
    """A command table at rest: idle, helm centred, the plant's servo, engines as given."""
    command = Actuation.zeros(n)
    command[Actuation.MOTOR] = np.nan
    command[Actuation.MOTOR_STOP] = -1.0
    command[Actuation.ENGINE] = engine_on
    return command


class World:
    def __init__(self, types: list[VesselType], start: np.ndarray, dt: float, *,
                 current_ned: tuple[float, float] = (0.0, 0.0),
                 engine_on: np.ndarray | None = None, sea: Sea | None = None,
                 six_dof: np.ndarray | None = None, contact_groups: np.ndarray | None = None,
                 kinematic: int = 0):
        """start is (N, 4): x, y, psi, u (surge speed) at t = 0; engine_on: which engines run
        at t = 0 (all by default); sea: wind and waves (calm by default); six_dof: which
        vessels move in heave, roll and pitch (by default those whose type says 6dof);
        contact_groups: hulls of one group (non-zero) pass through each other; kinematic:
        rows after the N vessels that move as they are told (set_kinematic: the traffic's
        ships) and touch the vessels as hulls of infinite mass."""
        n = len(types)
        use_threads_for(n)
        self.n, self.dt, self.t, self.steps = n, dt, 0.0, 0
        self.types = types
        self.eta_all = np.zeros((n + kinematic, 3))  # x, y, psi
        self.nu_all = np.zeros((n + kinematic, 3))  # u, v, r
        self.world_vel_all = np.zeros((n + kinematic, 2))  # NED velocity R(psi) nu
        # the vessels' rows, which the world integrates
        self.eta, self.nu, self.world_vel = (self.eta_all[:n], self.nu_all[:n],
                                             self.world_vel_all[:n])
        self.eta[:] = start[:, :3]
        self.nu[:, 0] = start[:, 3]
        self.current = (float(current_ned[0]), float(current_ned[1]))
        self.hull = hull_table([t.model3 for t in types])
        self.prop = Propulsion.for_types(types)
        if engine_on is not None:
            self.prop.state[JetState.ENGINE_ON] = engine_on
        self.prop.hold(types, start[:, 3])  # the start speed held by the engines that run
        self.speed_limit = SPEED_LIMIT_FACTOR * np.array([t.top_speed for t in types])
        self.contacts = HullContacts(types, self.eta_all, contact_groups, kinematic)
        self.sea = sea or calm_sea()
        self.sea_p = sea_params(types, self.sea)
        self.sea_now = SeaNow.zeros(1)[:, 0]
        self.sea_now[SeaNow.ON] = not self.sea.calm
        self.sea_now[[SeaNow.DRIFT_X, SeaNow.DRIFT_Y]] = self.sea.wave_heading
        if six_dof is None:
            six_dof = np.array([t.dynamics == "6dof" for t in types], dtype=bool)
        self.vert_p = np.column_stack([t.vertical(bool(d)) for t, d in
                                       zip(types, six_dof, strict=True)]) if n \
            else Vertical.zeros(0)
        self.six_dof = np.asarray(six_dof, dtype=bool)
        self.any_six_dof = bool(np.any(six_dof))
        self.vert = np.zeros((n, 6))  # z, phi, theta, w, p, q of the 6-DOF vessels
        self.nu_dot = np.zeros((n, 3))
        self.heave_acc = np.zeros(n)
        self._phasor = np.zeros((2, n, self.sea.waves.shape[1]))  # their waves' phases
        self._last = np.full((n, 4), -1.0)
        self._surface = np.zeros((n, 3))  # the surface under each, as last sampled
        self._elevation = np.zeros(n)
        self.motion = Motion(self.eta, self.nu, self.nu_dot, self.vert, self.heave_acc,
                           self.world_vel)

    def set_kinematic(self, eta: np.ndarray, nu: np.ndarray, world_vel: np.ndarray) -> None:
        """The kinematic rows (after the N vessels) at the pose and velocities given, one row
        each: the only way anything outside the world moves a row of it."""
        n = self.n
        self.eta_all[n:], self.nu_all[n:], self.world_vel_all[n:] = eta, nu, world_vel

    def set_outline(self, row: int, outline: np.ndarray) -> None:
        """A kinematic row's hull takes the outline given (a ship come into its slot)."""
        self.contacts.reshape(row, outline)

    def wave_elevation(self) -> np.ndarray:
        """The surface elevation at each vessel now (m, up)."""
        if self.sea.waves.shape[1]:
            elevations(self.sea.waves, self.eta, self.t, self._elevation)
        return self._elevation

    @property
    def sog(self) -> np.ndarray:
        return np.hypot(self.nu[:, 0], self.nu[:, 1])

    def step(self, command: np.ndarray) -> list[Contact]:
        """Advance dt under command (an Actuation table); returns the new hull contacts."""
        dt, sea = self.dt, self.sea
        if self.sea_now[SeaNow.ON]:
            self.sea_now[SeaNow.WIND_X], self.sea_now[SeaNow.WIND_Y] = sea.wind_ned(self.t)
        _physics(self.eta, self.nu, self.nu_dot, self.hull, self.prop.params, self.prop.state,
                 command, self.current[0], self.current[1], dt, self.world_vel, self.sea_p,
                 self.sea_now)
        if self.contacts.may_touch(self.eta_all, self.world_vel_all, dt):
            contacts = self.contacts.step(self.eta_all, self.nu_all, self.world_vel_all, dt)
            bad = _first_bad(self.eta, self.nu, self.speed_limit)
        else:
            contacts = []
            bad = _drift(self.eta, self.nu, self.world_vel, dt, self.speed_limit)
            self.contacts.current = False
        self.steps += 1
        self.t = self.steps * dt
        capsized = -1
        if self.any_six_dof:
            capsized = _vertical(self.eta, self.nu, self.vert_p, self.vert, self.heave_acc,
                                 sea.waves, self._phasor, self._last, self._surface,
                                 self.steps % SURFACE_EVERY_STEPS == 1, self.t, dt)
        if capsized >= 0 and bad < 0:
            roll, pitch = np.degrees(self.vert[capsized, 1:3])
            raise BlowUp(capsized, self.t, f"roll {roll:.0f} deg, pitch {pitch:.0f} deg, "
                         f"heave {self.vert[capsized, 0]:.3g} m", kind="capsized")
        if bad >= 0:
            speed = float(np.abs(self.nu[bad, :2]).max())
            raise BlowUp(bad, self.t, f"speed {speed:.3g} m/s, limit "
                         f"{self.speed_limit[bad]:.3g}" if math.isfinite(speed)
                         else "state is not finite")
        return contacts
