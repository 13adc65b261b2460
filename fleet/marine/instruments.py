"""A vessel's marine instruments and what they say (a Reading table), for the NMEA 2000 bus
and the NMEA 0183 server.

Decided: each vessel on the network carries marine instruments of its own, as boats do (the
Arduino's GPS shield and IMU stick are not on the bus):
    a GNSS receiver   the boards' GPS model (vessels.sensors: the scenario's rate, noise,
                      correlation and lag; its course in whole degrees, as RMC gives it)
    an AHRS           heading with a Gauss-Markov error (HEADING_SIGMA_DEG, correlation
                      HEADING_TAU_S: a marine fluxgate's +-1 deg), rate of turn and (6-DOF
                      vessels) roll and pitch with white noise
    the engine        rpm: ENGINE_RPM_MAX times the jet speed over its maximum (the impeller
                      turns with the engine; 0 when it is off)
    the nozzle        its angle, from the handlebar's IR counter
Their draws come from a stream of the run's seed of their own, so a run with the network has
every other output of the run without it. What goes out is what they measure, never the
truth.
"""

from __future__ import annotations

import datetime
import math

import numpy as np
from numba import njit

from fleet.config.scenario import Scenario
from fleet.config.streams import run_streams
from fleet.sensors.settings import sensor_settings
from fleet.sim.geo import ned_to_geodetic
from links.compiled import hypot
from links.table import Fields
from vessels.sensors import FIX_OK, SensorFix, Sensors, sense
from vessels.waterjet import JetParam, JetState

ENGINE_RPM_MAX = 7800.0  # decided: a jet ski engine's top speed (Sea-Doo/Yamaha 1.5-1.8 l)
HEADING_SIGMA_DEG = 1.0
HEADING_TAU_S = 60.0
RATE_SIGMA_DEG_S = 0.2
ATTITUDE_SIGMA_DEG = 0.5
EPOCH = datetime.date(1970, 1, 1)


class Reading(Fields):
    """What a vessel's marine instruments say now, one column per networked vessel (NaN:
    the instrument says nothing)."""

    LAT = "deg", "the last GNSS fix (NaN: none yet, or a dropout)"
    LON = "deg", "its longitude"
    SOG = "m/s", "its speed over ground"
    COG = "rad", "its course over ground (whole degrees)"
    SATELLITES = "-", "its satellites in use"
    HDOP = "-", "its horizontal dilution of precision"
    HEADING = "rad", "the AHRS's true heading"
    RATE = "rad/s", "its rate of turn"
    ROLL = "rad", "its roll (NaN: a 3-DOF vessel)"
    PITCH = "rad", "its pitch"
    RPM = "1/min", "engine speed"
    RUDDER = "rad", "the nozzle's angle, + = starboard"
    HEADING_ERR = "rad", "the AHRS's heading error now (its Gauss-Markov state)"
    LAST_T = "s", "when they were last sampled"


@njit(cache=True)
def _measure(t, rows, eta, nu, world_vel, vert, six_dof, plane, gps, jet, par, noise, r):
    """Every networked vessel's instruments at t into r (noise: 4 normals per vessel)."""
    for k in range(rows.size):
        i = rows[k]
        lat, lon = ned_to_geodetic(plane, eta[i, 0], eta[i, 1])
        sense(gps, k, t, lat, lon, hypot(world_vel[i, 0], world_vel[i, 1]),
              math.atan2(world_vel[i, 1], world_vel[i, 0]))
        fix = gps.fix
        if fix[SensorFix.STATUS, k] == FIX_OK and fix[SensorFix.LAT_E7, k] != 0.0:
            r[Reading.LAT, k] = fix[SensorFix.LAT_E7, k] / 1e7
            r[Reading.LON, k] = fix[SensorFix.LON_E7, k] / 1e7
            r[Reading.SOG, k] = fix[SensorFix.SPEED_CMS, k] / 100.0
            r[Reading.COG, k] = math.radians(fix[SensorFix.COURSE_DEG, k])
            r[Reading.SATELLITES, k] = fix[SensorFix.SATELLITES, k]
            r[Reading.HDOP, k] = fix[SensorFix.HDOP_E1, k] / 10.0
        else:
            r[Reading.LAT, k], r[Reading.LON, k] = math.nan, math.nan
            r[Reading.SOG, k], r[Reading.COG, k] = math.nan, math.nan
            r[Reading.HDOP, k], r[Reading.SATELLITES, k] = math.nan, 0.0
        dt = t - r[Reading.LAST_T, k]
        a = math.exp(-dt / HEADING_TAU_S)
        sigma = math.radians(HEADING_SIGMA_DEG)
        e = a * r[Reading.HEADING_ERR, k] + sigma * math.sqrt(1.0 - a * a) * noise[0, k]
        r[Reading.HEADING_ERR, k] = e
        r[Reading.HEADING, k] = (eta[i, 2] + e) % (2.0 * math.pi)
        r[Reading.RATE, k] = nu[i, 2] + math.radians(RATE_SIGMA_DEG_S) * noise[1, k]
        if six_dof[i]:
            s = math.radians(ATTITUDE_SIGMA_DEG)
            r[Reading.ROLL, k] = vert[i, 1] + s * noise[2, k]
            r[Reading.PITCH, k] = vert[i, 2] + s * noise[3, k]
        else:
            r[Reading.ROLL, k] = math.nan
            r[Reading.PITCH, k] = math.nan
        on = jet[JetState.ENGINE_ON, i] != 0.0
        top = par[JetParam.JET_IDLE, i] + par[JetParam.JET_SPAN, i]
        r[Reading.RPM, k] = ENGINE_RPM_MAX * jet[JetState.JET_SPEED, i] / top if on else 0.0
        r[Reading.RUDDER, k] = (jet[JetState.PULSE_COUNT, i] / par[JetParam.COUNTS_PER_RAD, i]
                                * par[JetParam.NOZZLE_RATIO, i])
        r[Reading.LAST_T, k] = t


class Instruments:
    """The marine instruments of the vessels in rows; `r` their last readings."""

    def __init__(self, sc: Scenario, world, rows: list[int]):
        self.world, self.rows = world, np.array(rows, dtype=np.int64)
        gps_stream, self.stream = run_streams(sc.seed).marine.spawn(2)
        self.gps = Sensors([np.random.default_rng(s) for s in gps_stream.spawn(len(rows))],
                           sensor_settings(sc))
        self.rng = np.random.default_rng(self.stream)
        self.plane = sc.origin_frame().plane
        self.r = Reading.zeros(len(rows))
        self.r[Reading.LAST_T] = -math.inf
        self.r[[Reading.LAT, Reading.LON, Reading.SOG, Reading.COG, Reading.HDOP]] = np.nan
        self.noise = np.zeros((4, len(rows)))

    def update(self, t: float) -> None:
        w = self.world
        self.gps.refill()
        self.rng.standard_normal(out=self.noise)
        _measure(t, self.rows, w.eta, w.nu, w.motion.world_vel, w.vert, w.six_dof, self.plane,
                 self.gps.tables, w.prop.state, w.prop.params, self.noise, self.r)


def utc_of(sc: Scenario, t: float) -> tuple[int, float]:
    """The run's time t as (days since 1970-01-01, seconds since that day's midnight): the
    run starts at midnight UTC of the scenario's date."""
    whole = math.floor(t / 86400.0)
    return (sc.date - EPOCH).days + whole, t - 86400.0 * whole
