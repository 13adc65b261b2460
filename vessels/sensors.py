"""The boards' GPS shield, as measurements of the true state (the IMU stick is vessels.imu).

A board's GPS fixes come at its update rate, `lag` late (the receiver reports where the boat
was: the position dead-reckoned back along its velocity), with a horizontal error that
wanders (first-order Gauss-Markov per axis, correlation time `correlation_s`: a receiver's
error is not white, and at 5 Hz white noise would make a fake 7 m/s of jitter), white speed
noise, the course over ground, and the HDOP and satellites its GGA reports. On request
(`GpsEvent`) it loses its fix for a while (the sentences say so: RMC status V, GGA quality
0), jumps (a glitch: an offset for a while, as ArduPilot's SITL does it) or sends corrupt
sentences (a bad checksum, a sentence cut in half), which a board counts and drops. Values
are quantised as the sentences carry them and the firmware's parser reads them. Every
board's GPS is a column of one `Sensors` table, read by compiled code (`sense`), with each
board's normals drawn from its own generator a block ahead into a ring (three a fix: north,
east, speed), so a board's noise depends on its own fixes only. The Python model of the
boards (vessels.onboard) takes each fix as its firmware parses one; the firmware in the loop
(fleet.networked.firmware) is sent the same fix as NMEA sentences (`fix_sentences`).
`BoardSensors` is one board's GPS and IMU stick together (what a firmware process is fed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from links.arduino import BoatData
from links.compiled import leaf
from links.nmea0183 import KNOTS_PER_MPS, nmea
from links.table import Fields
from vessels.episodes import KIND, A, B, episode_at, episodes
from vessels.imu import Imu, ImuSettings, ImuState, imu_read

M_PER_DEG_LAT = 111_320.0
NOISE_BLOCK = 64  # fixes' worth of noise drawn at a time from a board's generator
NOISE_RING = 2 * NOISE_BLOCK


# What a due fix is (SensorFix.STATUS); GpsEvent kinds by index.
FIX_OK, FIX_NONE, FIX_CORRUPT = 0, 1, 2
GPS_EVENT_KINDS = ("dropout", "glitch", "corrupt")
GPS_DROPOUT, GPS_GLITCH, GPS_CORRUPT = range(3)


@dataclass(frozen=True)
class GpsEvent:
    """Something the receiver does for a while: `kind` one of GPS_EVENT_KINDS; a glitch
    moves its fixes by offset_m (north, east)."""

    kind: str
    from_s: float
    to_s: float
    offset_m: tuple[float, float] = (0.0, 0.0)


@dataclass
class SensorSettings:
    gps_rate_hz: float = 5.0
    gps_sigma_m: float = 1.5  # horizontal position error, 1 sigma per axis
    gps_speed_sigma_mps: float = 0.05
    gps_correlation_s: float = 60.0  # the error's correlation time; 0: white
    gps_lag_s: float = 0.1
    gps_hdop: float = 0.9
    gps_satellites: int = 10
    imu: ImuSettings = field(default_factory=ImuSettings)
    # the Earth's field (nT, north, east, down): WMM 2015 at Langedrag on 2015-06-01, the
    # scenarios' default origin and date (fleet.networked.exchange.sensor_settings sets a run's)
    field_ned_nt: tuple[float, float, float] = (16148.4, 883.4, 47997.6)


class SensorFloat(Fields):
    """A board's GPS settings, timer and error, one column per board."""

    NEXT_FIX_T = "s", "when the next GPS fix is due"
    GPS_PERIOD = "s", "time between GPS fixes"
    GPS_SIGMA = "m", "GPS horizontal error, 1 sigma per axis"
    GPS_DECAY = "-", "the error's Gauss-Markov factor per fix, exp(-period / correlation)"
    SPEED_SIGMA = "m/s", "GPS speed noise"
    LAG = "s", "how late a fix reports the position"
    ERR_N = "m", "the wandering error now, north"
    ERR_E = "m", "east"


class SensorFix(Fields):
    """A board's last measurements and its noise ring, one column per board."""

    LON_E7 = "1e-7 deg", "GPS longitude"
    LAT_E7 = "1e-7 deg", "GPS latitude"
    SPEED_CMS = "cm/s", "GPS speed over ground"
    COURSE_DEG = "deg", "GPS course over ground"
    HDOP_E1 = "0.1", "horizontal dilution of precision (GGA)"
    SATELLITES = "-", "satellites in use (GGA)"
    STATUS = "-", "the last due fix: FIX_OK, FIX_NONE (no fix) or FIX_CORRUPT"
    NOISE_HEAD = "-", "where the noise ring is read"
    NOISE_LEFT = "-", "noise draws left in the ring"


class SensorTables(NamedTuple):
    """What `sense` takes (Sensors.tables)."""

    f: np.ndarray  # SensorFloat
    fix: np.ndarray  # SensorFix
    noise: np.ndarray  # (boards, NOISE_RING, 3): each board's normals
    events: np.ndarray  # vessels.episodes: GpsEvents (kind: a GPS_EVENT_KINDS index; a, b:
    # a glitch's offset north and east)


@leaf
def nmea_angle_e7(value_deg):
    """A latitude or longitude as its sentence carries it (ddmm.mmmmmm) and the firmware's
    parser reads it back: 1e-7 degrees (firmware/core/nmea.cpp parseAngle)."""
    v = abs(value_deg)
    whole = math.floor(v)
    minutes_e6 = math.floor((v - whole) * 60.0e6 + 0.5)
    if minutes_e6 >= 60_000_000:
        whole, minutes_e6 = whole + 1, 0
    e7 = whole * 10_000_000 + (minutes_e6 + 3) // 6
    return -e7 if value_deg < 0 else e7


@leaf
def nmea_speed_cms(speed_mps):
    """A speed as RMC carries it (knots, two decimals) and the parser reads it: cm/s."""
    knots_e2 = math.floor(speed_mps * KNOTS_PER_MPS * 100.0 + 0.5)
    return (knots_e2 * 5144 + 5000) // 10000


@leaf
def sense(st, k, t, lat_deg, lon_deg, sog_mps, cog_rad):
    """Board k's GPS fix at t, when one is due, from the true position and velocity (NED
    velocity as speed and course); True when a fix was due, its SensorFix.STATUS saying
    whether it came (FIX_OK: the fields are new), was lost or came corrupt."""
    f, fix = st.f, st.fix
    if t + 1e-9 < f[SensorFloat.NEXT_FIX_T, k]:
        return False
    f[SensorFloat.NEXT_FIX_T, k] = t + f[SensorFloat.GPS_PERIOD, k]
    row = fix[SensorFix.NOISE_HEAD, k]
    fix[SensorFix.NOISE_HEAD, k] = (row + 1) % st.noise.shape[1]
    fix[SensorFix.NOISE_LEFT, k] -= 1
    n = st.noise[k, row]
    a = f[SensorFloat.GPS_DECAY, k]
    drive = f[SensorFloat.GPS_SIGMA, k] * math.sqrt(1.0 - a * a)
    f[SensorFloat.ERR_N, k] = a * f[SensorFloat.ERR_N, k] + drive * n[0]
    f[SensorFloat.ERR_E, k] = a * f[SensorFloat.ERR_E, k] + drive * n[1]
    slot = episode_at(st.events, k, t)
    kind = int(st.events[k, slot, KIND]) if slot >= 0 else -1
    if kind == GPS_DROPOUT or kind == GPS_CORRUPT:
        fix[SensorFix.STATUS, k] = FIX_NONE if kind == GPS_DROPOUT else FIX_CORRUPT
        return True
    fix[SensorFix.STATUS, k] = FIX_OK
    back = f[SensorFloat.LAG, k] * sog_mps
    north = f[SensorFloat.ERR_N, k] - back * math.cos(cog_rad)
    east = f[SensorFloat.ERR_E, k] - back * math.sin(cog_rad)
    if kind == GPS_GLITCH:
        north += st.events[k, slot, A]
        east += st.events[k, slot, B]
    lat = lat_deg + north / M_PER_DEG_LAT
    lon = lon_deg + east / (M_PER_DEG_LAT * math.cos(math.radians(lat)))
    speed = max(0.0, sog_mps + n[2] * f[SensorFloat.SPEED_SIGMA, k])
    fix[SensorFix.COURSE_DEG, k] = math.floor(math.degrees(cog_rad) + 0.5) % 360
    fix[SensorFix.LON_E7, k] = nmea_angle_e7(lon)
    fix[SensorFix.LAT_E7, k] = nmea_angle_e7(lat)
    fix[SensorFix.SPEED_CMS, k] = nmea_speed_cms(speed)
    return True


def _angle(e7: int, degree_digits: int, hemispheres: str) -> str:
    """ddmm.mmmmmm / dddmm.mmmmmm and its hemisphere letter, written so that the parser reads
    back exactly e7 (1e-7 degrees): six millionths of a minute are one e7."""
    v = abs(e7)
    minutes_e6 = 6 * (v % 10_000_000)
    return (f"{v // 10_000_000:0{degree_digits}d}{minutes_e6 // 1_000_000:02d}."
            f"{minutes_e6 % 1_000_000:06d},{hemispheres[e7 < 0]}")


def _knots_e2(speed_cms: int) -> int:
    """The least RMC speed (0.01 kn) the parser reads as speed_cms."""
    return max(0, -(-(speed_cms * 10000 - 5000) // 5144))


def fix_sentences(lon_e7: int, lat_e7: int, speed_cms: int, course_deg: int, hdop_e1: int,
                  satellites: int, status: int, t: float) -> list[str]:
    """What the receiver sends for a fix at t: RMC, GGA and VTG (190 characters: they fit
    the 200 ms of a 5 Hz fix at the shield's 9600 baud), carrying exactly these values; with
    FIX_NONE the same saying there is no fix; with FIX_CORRUPT a bad checksum, a sentence cut
    in half and a bad checksum."""
    clock = f"{int(t // 3600) % 24:02d}{int(t // 60) % 60:02d}{t % 60:05.2f}"
    if status == FIX_NONE:
        return [nmea(f"GPRMC,{clock},V,,,,,,,010115,,,N"),
                nmea(f"GPGGA,{clock},,,,,0,00,99.9,,M,,M,,"), nmea("GPVTG,,T,,M,,N,,K,N")]
    lat, lon = _angle(lat_e7, 2, "NS"), _angle(lon_e7, 3, "EW")
    k = _knots_e2(speed_cms)
    knots = f"{k // 100}.{k % 100:02d}"
    out = [nmea(f"GPRMC,{clock},A,{lat},{lon},{knots},{course_deg}.0,010115,,,A"),
           nmea(f"GPGGA,{clock},{lat},{lon},1,{satellites:02d},{hdop_e1 // 10}.{hdop_e1 % 10},"
                "0.0,M,0.0,M,,"),
           nmea(f"GPVTG,{course_deg}.0,T,,M,{knots},N,{k * 1.852 / 100:.2f},K,A")]
    if status == FIX_CORRUPT:
        out = [out[0][:-2] + f"{(int(out[0][-2:], 16) ^ 0x55):02X}", out[1][:len(out[1]) // 2],
               out[2][:-1] + ("0" if out[2][-1] != "0" else "1")]
    return out


class Sensors:
    """The sensors of N boards, each with its noise generator."""

    def __init__(self, rngs: list[np.random.Generator], settings: SensorSettings,
                 events: dict[int, list[GpsEvent]] | None = None):
        """events: board -> what its receiver does for a while."""
        n = len(rngs)
        self.rngs = rngs
        f = SensorFloat.zeros(n)
        period = 1.0 / settings.gps_rate_hz
        f[SensorFloat.GPS_PERIOD] = period
        f[SensorFloat.GPS_SIGMA] = settings.gps_sigma_m
        tau = settings.gps_correlation_s
        f[SensorFloat.GPS_DECAY] = math.exp(-period / tau) if tau > 0 else 0.0
        f[SensorFloat.LAG] = settings.gps_lag_s
        for k, rng in enumerate(rngs):  # the wandering error starts from its spread
            f[SensorFloat.ERR_N:SensorFloat.ERR_E + 1, k] = rng.normal(0.0, 1.0, 2) \
                * settings.gps_sigma_m
        table = episodes(n, {k: [(GPS_EVENT_KINDS.index(e.kind), e.from_s, e.to_s, *e.offset_m)
                                 for e in es] for k, es in (events or {}).items()})
        f[SensorFloat.SPEED_SIGMA] = settings.gps_speed_sigma_mps
        fix = SensorFix.zeros(n, dtype=np.int64)
        fix[SensorFix.HDOP_E1] = round(10 * settings.gps_hdop)
        fix[SensorFix.SATELLITES] = settings.gps_satellites
        self.tables = SensorTables(f, fix, np.zeros((n, NOISE_RING, 3)), table)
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
    fed): a GPS of its own, its row k of a table of sticks, read only if it carries one (an
    ego boat's board does not). Build the GPS before the sticks from the same generators:
    each board's draws then come in the order of the Python boards' (vessels.onboard.Boards),
    whose ego boats never draw their sticks' noise either."""

    def __init__(self, gps: Sensors, imu: Imu, k: int, stick: bool = True):
        self.gps, self.imu, self.k, self.stick = gps, imu, k, stick

    def step(self, t, lat_deg, lon_deg, sog_mps, cog_rad, truth) -> tuple[bool, bool]:
        """(a new GPS fix, a new IMU sample) at t."""
        self.gps.refill()
        fix = sense(self.gps.tables, 0, t, lat_deg, lon_deg, sog_mps, cog_rad)
        if not self.stick:
            return fix, False
        self.imu.refill()
        return fix, imu_read(self.imu.tables, self.k, t, truth)

    @property
    def next_due_t(self) -> float:
        due = float(self.gps.tables.f[SensorFloat.NEXT_FIX_T, 0])
        if self.stick:
            due = min(due, max(float(self.imu.tables.s[self.k, ImuState.NEXT_MS]), 0.0) / 1000.0)
        return due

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

    @property
    def status(self) -> int:
        """The last due fix's: FIX_OK, FIX_NONE or FIX_CORRUPT."""
        return int(self.gps.tables.fix[SensorFix.STATUS, 0])

    def sentences(self, t: float) -> list[str]:
        """The sentences of the last due fix (fix_sentences)."""
        x = self.gps.tables.fix[:, 0].tolist()
        return fix_sentences(x[SensorFix.LON_E7], x[SensorFix.LAT_E7], x[SensorFix.SPEED_CMS],
                             x[SensorFix.COURSE_DEG], x[SensorFix.HDOP_E1],
                             x[SensorFix.SATELLITES], x[SensorFix.STATUS], t)
