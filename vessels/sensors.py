"""The boards' GPS shield, as measurements of the true state (the IMU stick is vessels.imu).

A board's GPS fixes come at its update rate with white horizontal noise (per axis), speed
noise, and the course over ground. Every board's GPS is a column of one `Sensors` table, read
by compiled code (`sense`), with each board's normals drawn from its own generator a block
ahead into a ring (three a fix: north, east, speed), so a board's noise depends on its own
fixes only. The Python model of the boards (vessels.onboard) takes each fix as its firmware
parses one; the firmware in the loop (fleet.firmware) is sent the same fix as NMEA sentences.
`BoardSensors` is one board's GPS and IMU stick together (what a firmware process is fed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from links.arduino import LAT_LON_SCALE, BoatData
from links.compiled import leaf
from links.table import Fields
from vessels.imu import Imu, ImuSettings, ImuState, imu_read

M_PER_DEG_LAT = 111_320.0
NOISE_BLOCK = 64  # fixes' worth of noise drawn at a time from a board's generator
NOISE_RING = 2 * NOISE_BLOCK


@dataclass
class SensorSettings:
    gps_rate_hz: float = 5.0
    gps_sigma_m: float = 1.5  # horizontal position noise, 1 sigma per axis
    gps_speed_sigma_mps: float = 0.05
    imu: ImuSettings = field(default_factory=ImuSettings)
    # the Earth's field (nT, north, east, down): WMM 2015 at Langedrag on 2015-06-01, the
    # scenarios' default origin and date (fleet.networked.sensor_settings sets a run's)
    field_ned_nt: tuple[float, float, float] = (16148.4, 883.4, 47997.6)


class SensorFloat(Fields):
    """A board's sensor settings and timer, one column per board."""

    NEXT_FIX_T = "s", "when the next GPS fix is due"
    GPS_PERIOD = "s", "time between GPS fixes"
    GPS_SIGMA = "m", "GPS horizontal noise, 1 sigma per axis"
    SPEED_SIGMA = "m/s", "GPS speed noise"


class SensorFix(Fields):
    """A board's last measurements and its noise ring, one column per board."""

    LON_E7 = "1e-7 deg", "GPS longitude"
    LAT_E7 = "1e-7 deg", "GPS latitude"
    SPEED_CMS = "cm/s", "GPS speed over ground"
    COURSE_DEG = "deg", "GPS course over ground"
    NOISE_HEAD = "-", "where the noise ring is read"
    NOISE_LEFT = "-", "noise draws left in the ring"


class SensorTables(NamedTuple):
    """What `sense` takes (Sensors.tables)."""

    f: np.ndarray  # SensorFloat
    fix: np.ndarray  # SensorFix
    noise: np.ndarray  # (boards, NOISE_RING, 3): each board's normals


@leaf
def sense(st, k, t, lat_deg, lon_deg, sog_mps, cog_rad):
    """Board k's GPS fix at t, when one is due, from the true position and velocity; True
    when there is a new fix."""
    f, fix = st.f, st.fix
    if t + 1e-9 < f[SensorFloat.NEXT_FIX_T, k]:
        return False
    f[SensorFloat.NEXT_FIX_T, k] = t + f[SensorFloat.GPS_PERIOD, k]
    row = fix[SensorFix.NOISE_HEAD, k]
    fix[SensorFix.NOISE_HEAD, k] = (row + 1) % st.noise.shape[1]
    fix[SensorFix.NOISE_LEFT, k] -= 1
    n = st.noise[k, row]
    sigma = f[SensorFloat.GPS_SIGMA, k]
    lat = lat_deg + n[0] * sigma / M_PER_DEG_LAT
    lon = lon_deg + n[1] * sigma / (M_PER_DEG_LAT * math.cos(math.radians(lat)))
    speed = max(0.0, sog_mps + n[2] * f[SensorFloat.SPEED_SIGMA, k])
    fix[SensorFix.COURSE_DEG, k] = int(np.rint(math.degrees(cog_rad))) % 360
    fix[SensorFix.LON_E7, k] = int(np.rint(lon * LAT_LON_SCALE))
    fix[SensorFix.LAT_E7, k] = int(np.rint(lat * LAT_LON_SCALE))
    fix[SensorFix.SPEED_CMS, k] = int(np.rint(speed * 100))
    return True


class Sensors:
    """The sensors of N boards, each with its noise generator."""

    def __init__(self, rngs: list[np.random.Generator], settings: SensorSettings):
        n = len(rngs)
        self.rngs = rngs
        f = SensorFloat.zeros(n)
        f[SensorFloat.GPS_PERIOD] = 1.0 / settings.gps_rate_hz
        f[SensorFloat.GPS_SIGMA] = settings.gps_sigma_m
        f[SensorFloat.SPEED_SIGMA] = settings.gps_speed_sigma_mps
        self.tables = SensorTables(f, SensorFix.zeros(n, dtype=np.int64),
                                   np.zeros((n, NOISE_RING, 3)))
        self._head = self.tables.fix[SensorFix.NOISE_HEAD]  # views, for refill
        self._left = self.tables.fix[SensorFix.NOISE_LEFT]
        self.refill()

    def refill(self) -> None:
        """Draw a block ahead for every board with a block or less left: each board takes
        its normals from its own generator in order, whenever they are drawn. The write
        position (head + left) moves a whole block at a time: a block never wraps."""
        head, left, noise = self._head, self._left, self.tables.noise
        for k in np.flatnonzero(left <= NOISE_BLOCK).tolist():
            start = int(head[k] + left[k]) % NOISE_RING
            self.rngs[k].standard_normal(out=noise[k, start:start + NOISE_BLOCK])
            left[k] += NOISE_BLOCK


class BoardSensors:
    """One board's GPS and IMU stick (what a firmware process's serial GPS and I2C stick are
    fed): its own GPS, its column k of a table of sticks."""

    def __init__(self, rng: np.random.Generator, settings: SensorSettings, imu: Imu, k: int):
        self.gps = Sensors([rng], settings)
        self.imu, self.k = imu, k

    @classmethod
    def alone(cls, rng: np.random.Generator, settings: SensorSettings) -> BoardSensors:
        """A board with a stick of its own."""
        return cls(rng, settings, Imu([rng], settings.imu, settings.field_ned_nt), 0)

    def step(self, t, lat_deg, lon_deg, sog_mps, cog_rad, truth) -> tuple[bool, bool]:
        """(a new GPS fix, a new IMU sample) at t."""
        self.gps.refill()
        self.imu.refill()
        return (sense(self.gps.tables, 0, t, lat_deg, lon_deg, sog_mps, cog_rad),
                imu_read(self.imu.tables, self.k, t, truth))

    @property
    def next_due_t(self) -> float:
        return min(float(self.gps.tables.f[SensorFloat.NEXT_FIX_T, 0]),
                   max(float(self.imu.tables.s[ImuState.NEXT_MS, self.k]), 0.0) / 1000.0)

    @property
    def counts(self) -> np.ndarray:
        """The stick's last sample: nine counts (NaN: it did not answer)."""
        return self.imu.counts(self.k)

    @property
    def fix(self) -> BoatData:
        """The last fix: position, speed and GPS course."""
        x = self.gps.tables.fix[:, 0]
        return BoatData(int(x[SensorFix.LON_E7]), int(x[SensorFix.LAT_E7]),
                        int(x[SensorFix.SPEED_CMS]), int(x[SensorFix.COURSE_DEG]))
