"""The Rescuerunner's IMU stick (thesis 4.2, Fig. 4.1): an ADXL345 accelerometer, an ITG3200
gyroscope and an HMC5843 magnetometer, modelled as the registers the firmware reads over I2C.

Each sample is nine raw counts, in the chips' own scales (firmware/core/config.h): specific
force at 3.9 mg per LSB (ADXL345 at full resolution, thesis Eq. 4.1), rates at 14.375 LSB per
deg/s (ITG3200), the magnetic field at 1300 LSB per gauss (HMC5843 at +-1 Ga, its output
-2048..2047, -4096 on overflow). All three chips' axes are the body's: x forward, y
starboard, z down (the stick mounted level, facing forward).

What the chips see comes from the hull (`imu_truth`): specific force f = a - g in the body
frame (the hull's horizontal and heave accelerations and gravity, through roll and pitch of a
6-DOF vessel), body rates from the Euler rates, and the Earth's field at the scenario's
origin and date (the World Magnetic Model, `earth_field`) rotated into the body. What they
add, per board and seeded: offsets and scale errors (accelerometer), a zero-rate offset that
drifts as a random walk (gyroscope), hard-iron offsets and a soft-iron distortion
(magnetometer, the boat's own iron), white noise on every axis, and on request a fault
(FAULT_KINDS). The firmware's processing of
these counts is vessels.compass (and firmware/core/compass.cpp).
"""

from __future__ import annotations

import datetime as dt
import math
from dataclasses import dataclass
from functools import cache
from typing import NamedTuple

import numpy as np

from links.board_config import (
    ACC_E7_G_PER_LSB,
    ACC_MAX_COUNTS,
    GYRO_E3_LSB_PER_DPS,
    GYRO_MAX_COUNTS,
    IMU_PERIOD_MS,
    MAG_LSB_PER_GAUSS,
    MAG_MAX_COUNTS,
    MAG_OVERFLOW_COUNTS,
)
from links.compiled import leaf
from links.table import Fields
from vessels.episodes import KIND, episode_at, episodes

G = 9.80665  # standard gravity: the accelerometer's g
ACC_G_PER_LSB = ACC_E7_G_PER_LSB * 1e-7
GYRO_LSB_PER_DPS = GYRO_E3_LSB_PER_DPS * 1e-3
NANOTESLA_PER_GAUSS = 1e5
NOISE_BLOCK = 64  # samples' worth of noise drawn at a time from a board's generator
NOISE_RING = 2 * NOISE_BLOCK
NORMALS = 12  # a sample's normals: 9 white noises, 3 steps of the gyro's bias walk


# The faults a stick can be given (ImuTables.faults, vessels.episodes): the gyroscope's
# registers hold the value they had when it began; the stick does not answer on the bus (NaN
# counts in the Python model); the accelerometer reads its rail on every axis.
FAULT_KINDS = ("stuck_gyro", "unread", "saturated")
FAULT_STUCK_GYRO, FAULT_UNREAD, FAULT_SATURATED = range(3)


@dataclass(frozen=True)
class ImuSettings:
    """The chips' errors, 1 sigma per axis, drawn per board; noise per sample at 50 Hz.
    Defaults from the data sheets' typical figures (ADXL345 offset +-40 mg, ITG3200 noise
    0.38 deg/s rms) and a jet ski's iron (hard iron ~10 % of the Earth's field)."""

    acc_offset_g: float = 0.02
    acc_scale_error: float = 0.02
    acc_noise_g: float = 0.01
    gyro_offset_dps: float = 1.0
    gyro_noise_dps: float = 0.38
    gyro_bias_walk_dps: float = 0.01  # per sqrt(s)
    mag_hard_iron_counts: float = 40.0
    mag_soft_iron: float = 0.05  # the distortion matrix's departure from identity
    mag_noise_counts: float = 2.0


class ImuParam(Fields):
    """A board's stick: what its chips add to the truth, one row per board (record-major)."""

    ACC_OFF_X = "counts", "accelerometer offset, x"
    ACC_OFF_Y = "counts", "accelerometer offset, y"
    ACC_OFF_Z = "counts", "accelerometer offset, z"
    ACC_SCALE_X = "-", "accelerometer scale (1 + error), x"
    ACC_SCALE_Y = "-", "accelerometer scale, y"
    ACC_SCALE_Z = "-", "accelerometer scale, z"
    ACC_NOISE = "counts", "accelerometer white noise"
    GYRO_NOISE = "counts", "gyroscope white noise"
    GYRO_WALK = "counts", "gyroscope bias random-walk step per sample"
    MAG_HARD_X = "counts", "hard-iron offset, x"
    MAG_HARD_Y = "counts", "hard-iron offset, y"
    MAG_HARD_Z = "counts", "hard-iron offset, z"
    MAG_SOFT_XX = "-", "soft-iron matrix S (counts = S field + hard), row x, column x"
    MAG_SOFT_XY = "-", "S, row x, column y"
    MAG_SOFT_XZ = "-", "S, row x, column z"
    MAG_SOFT_YX = "-", "S, row y, column x"
    MAG_SOFT_YY = "-", "S, row y, column y"
    MAG_SOFT_YZ = "-", "S, row y, column z"
    MAG_SOFT_ZX = "-", "S, row z, column x"
    MAG_SOFT_ZY = "-", "S, row z, column y"
    MAG_SOFT_ZZ = "-", "S, row z, column z"
    MAG_NOISE = "counts", "magnetometer white noise"
    FIELD_N = "counts", "the Earth's field, north (true), at the chip's gain"
    FIELD_E = "counts", "east"
    FIELD_D = "counts", "down"


class ImuState(Fields):
    """A board's stick now, one row per board (record-major)."""

    NEXT_MS = "ms", "when the firmware reads the stick next (its clock); -1: at once"
    SAMPLE_MS = "ms", "the schedule's time of the last read (what the fusion's dt is of)"
    GYRO_BIAS_X = "counts", "the gyroscope's zero-rate offset now, x"
    GYRO_BIAS_Y = "counts", "y"
    GYRO_BIAS_Z = "counts", "z"
    AX = "counts", "the last sample: accelerometer x"
    AY = "counts", "accelerometer y"
    AZ = "counts", "accelerometer z"
    GX = "counts", "gyroscope x"
    GY = "counts", "gyroscope y"
    GZ = "counts", "gyroscope z"
    MX = "counts", "magnetometer x"
    MY = "counts", "magnetometer y"
    MZ = "counts", "magnetometer z"
    NOISE_HEAD = "-", "where the noise ring is read"
    NOISE_LEFT = "-", "noise samples left in the ring"


RAW = slice(ImuState.AX, ImuState.MZ + 1)  # the nine counts of a sample


class ImuTables(NamedTuple):
    p: np.ndarray  # ImuParam
    s: np.ndarray  # ImuState
    noise: np.ndarray  # (boards, NOISE_RING, NORMALS)
    faults: np.ndarray  # vessels.episodes (kind: a FAULT_KINDS index)


class Truth(Fields):
    """What a vessel's stick sees now (`imu_truth`), a row per vessel."""

    FX = "m/s^2", "specific force, body x"
    FY = "m/s^2", "specific force, body y"
    FZ = "m/s^2", "specific force, body z"
    P = "rad/s", "body roll rate"
    Q = "rad/s", "body pitch rate"
    R = "rad/s", "body yaw rate"
    PHI = "rad", "roll"
    THETA = "rad", "pitch"
    PSI = "rad", "heading"


@cache
def earth_field(lat_deg: float, lon_deg: float, date: dt.date) -> tuple[float, float, float]:
    """The World Magnetic Model's field (north, east, down) in nanotesla at sea level, from
    the model of the date's epoch (pygeomag: WMM 2010, 2015, 2020, 2025)."""
    from pygeomag import GeoMag

    year = date.year + (date.timetuple().tm_yday - 0.5) / 365.25
    epoch = max(2010, min(2025, 5 * (date.year // 5)))
    r = GeoMag(base_year=epoch).calculate(glat=lat_deg, glon=lon_deg, alt=0.0, time=year,
                                          allow_date_outside_lifespan=True)
    return float(r.x), float(r.y), float(r.z)


def declination_rad(field_ned: tuple[float, float, float]) -> float:
    """The field's declination: magnetic north east of true north, positive."""
    return math.atan2(field_ned[1], field_ned[0])


@leaf
def imu_truth(eta, nu, nu_dot, vert, heave_acc, i, out):
    """Vessel i's Truth into out. The hull's translation is horizontal (3-DOF: nu and its
    rate give the acceleration in the heading-aligned level frame, u_dot - v r forward and
    v_dot + u r across) plus the 6-DOF vessels' heave, vertical (its acceleration
    heave_acc); the specific force a - g of that level frame is turned into the body through
    pitch, then roll. Body rates come from the Euler rates (vert holds the 6-DOF vessels'
    roll and pitch and their rates)."""
    u, v, r_psi = nu[i, 0], nu[i, 1], nu[i, 2]
    phi, theta = vert[i, 1], vert[i, 2]
    phi_dot, theta_dot = vert[i, 4], vert[i, 5]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    fx = nu_dot[i, 0] - v * r_psi
    fy = nu_dot[i, 1] + u * r_psi
    fz = heave_acc[i] - G
    x = ct * fx - st * fz  # through pitch
    z = st * fx + ct * fz
    out[Truth.FX] = x
    out[Truth.FY] = cf * fy + sf * z  # through roll
    out[Truth.FZ] = -sf * fy + cf * z
    out[Truth.P] = phi_dot - r_psi * st
    out[Truth.Q] = theta_dot * cf + r_psi * ct * sf
    out[Truth.R] = -theta_dot * sf + r_psi * ct * cf
    out[Truth.PHI], out[Truth.THETA], out[Truth.PSI] = phi, theta, eta[i, 2]


@leaf
def still(phi, theta, psi, out):
    """The Truth of a stick held still at these angles into out: gravity alone."""
    for a in range(6):
        out[a] = 0.0
    out[Truth.FX] = G * math.sin(theta)
    out[Truth.FY] = -G * math.sin(phi) * math.cos(theta)
    out[Truth.FZ] = -G * math.cos(phi) * math.cos(theta)
    out[Truth.PHI], out[Truth.THETA], out[Truth.PSI] = phi, theta, psi


def at_rest(psi_rad: float = 0.0) -> np.ndarray:
    """A Truth row: a boat lying level and still on heading psi_rad."""
    out = np.zeros(len(Truth))
    still(0.0, 0.0, psi_rad, out)
    return out


@leaf
def _clip_round(x, low, high):
    return min(max(math.floor(x + 0.5), low), high)


@leaf
def imu_schedule(s, k, now_ms):
    """Whether the firmware reads board k's stick at its clock now_ms (whole ms): on a fixed
    schedule every IMU_PERIOD_MS from the first read, a period missed whole restarting it
    from now (Rescuerunner::readImu). Sets SAMPLE_MS, the read's time on the schedule."""
    next_ms = s[k, ImuState.NEXT_MS]
    if next_ms >= 0 and now_ms < next_ms:
        return False
    sample = now_ms if next_ms < 0 or now_ms - next_ms >= IMU_PERIOD_MS else next_ms
    s[k, ImuState.SAMPLE_MS] = sample
    s[k, ImuState.NEXT_MS] = sample + IMU_PERIOD_MS
    return True


@leaf
def imu_read(it, k, t, truth):
    """Board k's stick read at t, if a read is due (imu_schedule): its nine counts into
    ImuState's AX..MZ (NaN when it does not answer). True when it was read."""
    p, s = it.p, it.s
    if not imu_schedule(s, k, math.floor(1000.0 * t + 0.5)):
        return False
    row = int(s[k, ImuState.NOISE_HEAD])
    s[k, ImuState.NOISE_HEAD] = (row + 1) % it.noise.shape[1]
    s[k, ImuState.NOISE_LEFT] -= 1
    n = it.noise[k, row]
    walk = p[k, ImuParam.GYRO_WALK]
    for a in range(3):
        s[k, ImuState.GYRO_BIAS_X + a] += walk * n[9 + a]
    slot = episode_at(it.faults, k, t)
    fault = int(it.faults[k, slot, KIND]) if slot >= 0 else -1
    if fault == FAULT_UNREAD:
        for a in range(9):
            s[k, ImuState.AX + a] = np.nan
        return True
    # accelerometer
    for a in range(3):
        f = truth[Truth.FX + a] / G / ACC_G_PER_LSB
        x = (f * p[k, ImuParam.ACC_SCALE_X + a] + p[k, ImuParam.ACC_OFF_X + a]
             + p[k, ImuParam.ACC_NOISE] * n[a])
        if fault == FAULT_SATURATED:
            x = ACC_MAX_COUNTS
        s[k, ImuState.AX + a] = _clip_round(x, -ACC_MAX_COUNTS - 1, ACC_MAX_COUNTS)
    # gyroscope
    if fault != FAULT_STUCK_GYRO:
        for a in range(3):
            x = (math.degrees(truth[Truth.P + a]) * GYRO_LSB_PER_DPS
                 + s[k, ImuState.GYRO_BIAS_X + a] + p[k, ImuParam.GYRO_NOISE] * n[3 + a])
            s[k, ImuState.GX + a] = _clip_round(x, -GYRO_MAX_COUNTS - 1, GYRO_MAX_COUNTS)
    # magnetometer: the Earth's field in the body frame, through the boat's iron
    phi, theta, psi = truth[Truth.PHI], truth[Truth.THETA], truth[Truth.PSI]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    fn, fe, fd = p[k, ImuParam.FIELD_N], p[k, ImuParam.FIELD_E], p[k, ImuParam.FIELD_D]
    bx = cp * ct * fn + sp * ct * fe - st * fd
    by = (cp * st * sf - sp * cf) * fn + (sp * st * sf + cp * cf) * fe + ct * sf * fd
    bz = (cp * st * cf + sp * sf) * fn + (sp * st * cf - cp * sf) * fe + ct * cf * fd
    for a in range(3):
        row_a = ImuParam.MAG_SOFT_XX + 3 * a
        x = (p[k, row_a] * bx + p[k, row_a + 1] * by + p[k, row_a + 2] * bz
             + p[k, ImuParam.MAG_HARD_X + a] + p[k, ImuParam.MAG_NOISE] * n[6 + a])
        x = math.floor(x + 0.5)
        s[k, ImuState.MX + a] = x if -MAG_MAX_COUNTS - 1 <= x <= MAG_MAX_COUNTS \
            else MAG_OVERFLOW_COUNTS
    return True


def _symmetric_distortion(rng: np.random.Generator, sigma: float) -> np.ndarray:
    a = rng.normal(0.0, sigma, (3, 3))
    return np.eye(3) + 0.5 * (a + a.T)


class Imu:
    """The sticks of N boards, each with its generator: the per-board errors are drawn first,
    then each board's noise, a block ahead, in order."""

    def __init__(self, rngs: list[np.random.Generator], settings: ImuSettings,
                 field_ned_nt: tuple[float, float, float],
                 faults: dict[int, list[tuple[int, float, float]]] | None = None):
        """faults: board -> its (a FAULT_KINDS index, from, to in s). Each board's stick
        draws from a child of its generator (Generator.spawn): a stream of its own, whatever
        else (the GPS) draws from the board's generator and in whatever order."""
        n = len(rngs)
        rngs = [rng.spawn(1)[0] for rng in rngs]
        self.rngs = rngs
        p = ImuParam.records(n)
        per_g = 1.0 / ACC_G_PER_LSB
        dps = GYRO_LSB_PER_DPS
        s = ImuState.records(n)
        s[:, ImuState.NEXT_MS] = -1
        for k, rng in enumerate(rngs):
            p[k, ImuParam.ACC_OFF_X:ImuParam.ACC_OFF_Z + 1] = rng.normal(
                0.0, settings.acc_offset_g * per_g, 3)
            p[k, ImuParam.ACC_SCALE_X:ImuParam.ACC_SCALE_Z + 1] = 1.0 + rng.normal(
                0.0, settings.acc_scale_error, 3)
            s[k, ImuState.GYRO_BIAS_X:ImuState.GYRO_BIAS_Z + 1] = rng.normal(
                0.0, settings.gyro_offset_dps * dps, 3)
            p[k, ImuParam.MAG_HARD_X:ImuParam.MAG_HARD_Z + 1] = rng.normal(
                0.0, settings.mag_hard_iron_counts, 3)
            p[k, ImuParam.MAG_SOFT_XX:ImuParam.MAG_SOFT_ZZ + 1] = _symmetric_distortion(
                rng, settings.mag_soft_iron).ravel()
        p[:, ImuParam.ACC_NOISE] = settings.acc_noise_g * per_g
        p[:, ImuParam.GYRO_NOISE] = settings.gyro_noise_dps * dps
        p[:, ImuParam.GYRO_WALK] = settings.gyro_bias_walk_dps * dps * math.sqrt(
            IMU_PERIOD_MS / 1000.0)
        p[:, ImuParam.MAG_NOISE] = settings.mag_noise_counts
        gain = MAG_LSB_PER_GAUSS / NANOTESLA_PER_GAUSS
        p[:, ImuParam.FIELD_N:ImuParam.FIELD_D + 1] = np.multiply(field_ned_nt, gain)
        self.tables = ImuTables(p, s, np.zeros((n, NOISE_RING, NORMALS)),
                                episodes(n, faults or {}))
        self.refill()

    def refill(self) -> None:
        """Draw a block ahead for every board with a block or less left (each from its own
        generator, in order); a block never wraps."""
        s, noise = self.tables.s, self.tables.noise
        head, left = s[:, ImuState.NOISE_HEAD], s[:, ImuState.NOISE_LEFT]
        for k in np.flatnonzero(left <= NOISE_BLOCK).tolist():
            start = int(head[k] + left[k]) % NOISE_RING
            self.rngs[k].standard_normal(out=noise[k, start:start + NOISE_BLOCK])
            left[k] += NOISE_BLOCK

    @classmethod
    def bench_copy(cls, imu: Imu, k: int, rng: np.random.Generator) -> Imu:
        """Board k's stick alone, at t = 0, with noise from rng (what the calibration
        procedure turns on the bench, leaving the board's own stick as it was)."""
        copy = cls.__new__(cls)
        copy.rngs = [rng]
        s = ImuState.records(1)
        s[:, ImuState.NEXT_MS] = -1
        s[0, ImuState.GYRO_BIAS_X:ImuState.GYRO_BIAS_Z + 1] = \
            imu.tables.s[k, ImuState.GYRO_BIAS_X:ImuState.GYRO_BIAS_Z + 1]
        copy.tables = ImuTables(imu.tables.p[k:k + 1].copy(), s,
                                np.zeros((1, NOISE_RING, NORMALS)), episodes(1, {}))
        copy.refill()
        return copy

    def counts(self, k: int) -> np.ndarray:
        """Board k's last sample: the nine counts (NaN: not answered)."""
        return self.tables.s[k, RAW].copy()
