"""What a vessel's own sensors tell its autopilot: the ideal loop on estimated state
(`autopilot.state: estimated`).

Each such vessel carries the boards' sensors (vessels.sensors' GPS, vessels.imu's stick with
its calibration, vessels.compass's fusion) without the boards and the link: every world step
its estimate is
- heading: the tilt-compensated compass (a Rescuerunner's IMU), else the GPS course while
  moving (an ego boat has no stick);
- yaw rate: the calibrated gyro (what the heading controller's derivative term then uses:
  the thesis's future work), else the true rate's absence: 0;
- position and speed: the last GPS fix moved on by the receiver's lag along its course, then
  dead-reckoned every step at its speed along the compass heading plus the fix's sideslip
  (so the estimate bends with the boat in a turn);
- sway: the sideslip, the GPS course against the heading at the fix, while moving (what
  `sideslip_compensation` steers out).
Its draws come from their own stream of the run's seed (fleet.config.streams).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from fleet.config.scenario import Scenario, VesselConfig
from fleet.loop import Part
from fleet.outputs.record import SensorErrors
from fleet.sensors.settings import calibrations, sensor_settings  # as the boards have them
from fleet.sim.geo import geodetic_to_ned, ned_to_geodetic
from links.compiled import hypot
from links.table import Fields
from vessels.compass import Calibration, CompassState, compass_tables, compass_update
from vessels.imu import Imu, ImuState, imu_read, imu_truth
from vessels.sensors import FIX_OK, SensorFix, Sensors, sense

MOVING_MPS = 1.0  # below this the GPS course says nothing of the heading


class Sensed(Fields):
    """A sensed vessel's last fix and estimate, one column per sensed vessel."""

    HAS_FIX = "0/1", "a GPS fix has come"
    SPEED = "m/s", "the last fix's speed over ground"
    COURSE = "rad", "the last fix's course over ground"
    SLIP = "rad", "the course against the heading at the last fix (0 below MOVING_MPS)"
    LAST_T = "s", "the time of the estimate (-inf: none yet)"
    HAS_STICK = "0/1", "the vessel carries an IMU stick (a Rescuerunner)"


@njit(cache=True)
def _sense(t, rows, motion, plane, lag, gps, imu, cal, compass, f, eta_seen, nu_seen):
    """Every sensed vessel's sensors at t and its estimate into eta_seen and nu_seen."""
    truth = np.zeros(9)
    eta, world_vel = motion.eta, motion.world_vel
    for k in range(rows.size):
        i = rows[k]
        lat, lon = ned_to_geodetic(plane, eta[i, 0], eta[i, 1])
        sog = hypot(world_vel[i, 0], world_vel[i, 1])
        cog = math.atan2(world_vel[i, 1], world_vel[i, 0])
        heading, rate = eta_seen[i, 2], 0.0
        if f[Sensed.HAS_STICK, k] != 0.0:
            imu_truth(eta, motion.nu, motion.nu_dot, motion.vert, motion.heave_acc, i, truth)
            if imu_read(imu, k, t, truth):
                compass_update(cal, compass, k, imu.s[k, ImuState.SAMPLE_MS], imu.s,
                               ImuState.AX, f[Sensed.SPEED, k])
            if compass[k, CompassState.STARTED] != 0.0:
                heading = compass[k, CompassState.PSI]
                rate = compass[k, CompassState.YAW_RATE]
        elif f[Sensed.SPEED, k] >= MOVING_MPS:
            heading = f[Sensed.COURSE, k]
        dt = t - f[Sensed.LAST_T, k]
        if f[Sensed.HAS_FIX, k] != 0.0 and dt > 0.0:  # dead reckoning since the last step
            along = heading + f[Sensed.SLIP, k]
            eta_seen[i, 0] += f[Sensed.SPEED, k] * math.cos(along) * dt
            eta_seen[i, 1] += f[Sensed.SPEED, k] * math.sin(along) * dt
        if sense(gps, k, t, lat, lon, sog, cog) and gps.fix[SensorFix.STATUS, k] == FIX_OK:
            x, y = geodetic_to_ned(plane, gps.fix[SensorFix.LAT_E7, k] / 1e7,
                                   gps.fix[SensorFix.LON_E7, k] / 1e7)
            speed = gps.fix[SensorFix.SPEED_CMS, k] / 100.0
            course = math.radians(gps.fix[SensorFix.COURSE_DEG, k])
            eta_seen[i, 0] = x + speed * math.cos(course) * lag  # where it is now
            eta_seen[i, 1] = y + speed * math.sin(course) * lag
            f[Sensed.HAS_FIX, k], f[Sensed.SPEED, k], f[Sensed.COURSE, k] = 1.0, speed, course
            slip = 0.0
            if speed >= MOVING_MPS and (f[Sensed.HAS_STICK, k] != 0.0):
                slip = (course - heading + math.pi) % (2.0 * math.pi) - math.pi
            f[Sensed.SLIP, k] = slip
        f[Sensed.LAST_T, k] = t
        eta_seen[i, 2] = heading
        nu_seen[i, 0] = f[Sensed.SPEED, k] * math.cos(f[Sensed.SLIP, k])
        nu_seen[i, 1] = f[Sensed.SPEED, k] * math.sin(f[Sensed.SLIP, k])
        nu_seen[i, 2] = rate


class SensedState(Part):
    """The sensed vessels of a run, and the state the autopilot sees: theirs estimated, every
    other vessel's true (a stage of the step, before the autopilot)."""

    name = "sensing"

    def __init__(self, sc: Scenario, vessels: list[VesselConfig], world, rows: list[int],
                 stream: np.random.SeedSequence):
        self.world, self.origin = world, sc.origin_frame()
        self.plane = self.origin.plane
        self.rows = np.array(rows, dtype=np.int64)
        rngs = [np.random.default_rng(s) for s in stream.spawn(len(rows))]
        settings = sensor_settings(sc)
        self.gps = Sensors(rngs, settings)
        self.imu = Imu(rngs, settings.imu, settings.field_ned_nt)
        stick = [k for k, i in enumerate(rows) if vessels[i].type == "rescuerunner"]
        cals = calibrations(sc, vessels, rows, self.imu, settings.field_ned_nt)
        self.cal, self.compass = compass_tables([cals.get(k, Calibration())
                                                 for k in range(len(rows))])
        self.f = Sensed.zeros(len(rows))
        self.f[Sensed.LAST_T] = -np.inf
        self.f[Sensed.HAS_STICK, stick] = 1.0
        self.lag = settings.gps_lag_s
        self.eta = world.eta.copy()
        self.nu = world.nu.copy()
        self.errors = SensorErrors(len(rows))
        self.ids = [vessels[i].id for i in rows]

    def step(self, t: float) -> None:
        """The state seen at t: the true one, the sensed vessels' replaced by estimates."""
        w = self.world
        keep = self.eta[self.rows], self.nu[self.rows]
        np.copyto(self.eta, w.eta)
        np.copyto(self.nu, w.nu)
        self.eta[self.rows], self.nu[self.rows] = keep
        self.gps.refill()
        self.imu.refill()
        _sense(t, self.rows, w.motion, self.plane, self.lag, self.gps.tables, self.imu.tables,
               self.cal, self.compass, self.f, self.eta, self.nu)

    def sample_sensors(self) -> np.ndarray:
        """Per sensed vessel: its IMU heading and GPS course while moving (deg), its last
        fix north and east (m), NaN where it has none; counted against its truth into the
        sensor metrics (the run calls this at every track sample)."""
        course = np.where(self.f[Sensed.SPEED] >= MOVING_MPS, np.degrees(self.f[Sensed.COURSE]),
                          np.nan)
        imu = np.where(self.compass[:, CompassState.STARTED] != 0.0,
                       np.degrees(self.compass[:, CompassState.PSI]) % 360.0, np.nan)
        fix = self.gps.tables.fix
        north, east = self.origin.to_ned_many(fix[SensorFix.LAT_E7] / 1e7,
                                              fix[SensorFix.LON_E7] / 1e7)
        got = self.f[Sensed.HAS_FIX] != 0.0
        r = np.array([imu, course, np.where(got, north, np.nan), np.where(got, east, np.nan)])
        w, k = self.world, self.rows
        self.errors.add(r, np.degrees(w.eta[k, 2]), w.eta[k, 0], w.eta[k, 1])
        return r

    def metrics(self) -> dict:
        return {"vessels": {vid: self.errors.metrics(k) for k, vid in enumerate(self.ids)}}
