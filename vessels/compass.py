"""The thesis's sensor fusion (chapter 4): the IMU stick's counts into a tilt-compensated
heading, as the Rescuerunner's firmware does it (firmware/core/compass.cpp; the conformance
suite holds the two to the same headings for the same register streams).

Per sample (every IMU_PERIOD_MS, dt from the board's clock in whole milliseconds):
- calibration (Eqs. 4.1-4.14): accelerometer counts to g less its offsets, gyroscope counts
  less their offsets to rad/s, magnetometer counts less the hard-iron offset through the
  soft-iron matrix, M = W (m - b) (the thesis's per-axis scale is W's diagonal);
- the low-pass filter of Eq. 4.15 on accelerometer and magnetometer (alpha);
- roll and pitch from the accelerometer (Eq. 4.4, in the NED body frame: x forward, y
  starboard, z down, so at rest it reads -1 g on z), with the turn's centripetal
  acceleration u r taken out first (u: the GPS speed, r: the gyro; the thesis's future work,
  on by default);
- the complementary filter of Eqs. 4.16-4.17: the last roll and pitch moved on by the gyro's
  Euler rates, weighted beta, against the accelerometer's, weighted 1 - beta;
- the tilt-compensated heading of Eqs. 4.18-4.20 from the normalised field, plus the
  declination: HeadingAngleIMU.
The thesis's printed equations have slips this follows the physics on: Eq. 4.7's hard-iron
offset is (max + min) / 2, Eq. 4.19's field term is My cos(phi) - Mz sin(phi) in this frame,
Eq. 4.20 is atan2(-TCy, TCx), and Eq. 4.16 filters the integrated angle of the last estimate.

A sample is dropped, counted by reason (DROP_REASONS) and the heading held when the stick did
not answer (NaN counts) or has not converted yet (an all-zero accelerometer or magnetometer,
their registers' reset value) or a register sits at its rail. A gyro whose registers have not
changed for IMU_STUCK_SAMPLES samples (a live ITG3200 always shows noise) is stuck: its rates
are dropped and counted, roll and pitch come from the accelerometer alone, and the heading
goes on.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

import numpy as np

from links.board_config import (
    ACC_E7_G_PER_LSB,
    ACC_MAX_COUNTS,
    GYRO_E3_LSB_PER_DPS,
    GYRO_MAX_COUNTS,
    IMU_COMPLEMENTARY_PERMILLE,
    IMU_LP_ALPHA_PERMILLE,
    IMU_STUCK_SAMPLES,
    MAG_OVERFLOW_COUNTS,
)
from links.compiled import leaf
from links.table import Fields

G_PER_COUNT = ACC_E7_G_PER_LSB * 1e-7
RAD_S_PER_COUNT = math.pi / 180.0 / (GYRO_E3_LSB_PER_DPS * 1e-3)
ALPHA = IMU_LP_ALPHA_PERMILLE / 1000.0
BETA = IMU_COMPLEMENTARY_PERMILLE / 1000.0
G = 9.80665
DROP_REASONS = ("unread", "saturated", "stuck_gyro")
DROP_UNREAD, DROP_SATURATED, DROP_STUCK_GYRO = 0, 1, 2
EEPROM_MAGIC = b"FLC1"
# What a stick's constants can be, in CalField order (firmware/core/compass.cpp holds a
# block beyond them corrupt): offsets in g, counts; the soft-iron matrix; rad; 0/1.
CALIBRATION_LIMITS = (2.0,) * 3 + (32768.0,) * 3 + (4096.0,) * 3 + (10.0,) * 9 + (3.15, 1.0)


class CalField(Fields):
    """A board's calibration constants (what `fleet calibrate` fits and the firmware reads
    from its EEPROM), one row per board (record-major)."""

    ACC_OFF_X = "g", "accelerometer offset, x (Eq. 4.2)"
    ACC_OFF_Y = "g", "y"
    ACC_OFF_Z = "g", "z"
    GYRO_OFF_X = "counts", "gyroscope offset at rest, x"
    GYRO_OFF_Y = "counts", "y"
    GYRO_OFF_Z = "counts", "z"
    MAG_B_X = "counts", "hard-iron offset, x (Eq. 4.7)"
    MAG_B_Y = "counts", "y"
    MAG_B_Z = "counts", "z"
    MAG_W_XX = "-", "soft-iron matrix W, row x, column x (Eq. 4.12's scales on its diagonal)"
    MAG_W_XY = "-", "W, row x, column y"
    MAG_W_XZ = "-", "W, row x, column z"
    MAG_W_YX = "-", "W, row y, column x"
    MAG_W_YY = "-", "W, row y, column y"
    MAG_W_YZ = "-", "W, row y, column z"
    MAG_W_ZX = "-", "W, row z, column x"
    MAG_W_ZY = "-", "W, row z, column y"
    MAG_W_ZZ = "-", "W, row z, column z"
    DECLINATION = "rad", "magnetic north east of true north"
    CENTRIPETAL = "0/1", "take the turn's u r out of the accelerometer"


class CompassState(Fields):
    """A board's fusion state, one row per board (record-major)."""

    STARTED = "0/1", "a sample has been taken"
    LAST_MS = "ms", "the board's clock at the last sample"
    A_X = "g", "low-passed accelerometer, x (Eq. 4.15)"
    A_Y = "g", "y"
    A_Z = "g", "z"
    M_X = "counts", "low-passed calibrated field, x"
    M_Y = "counts", "y"
    M_Z = "counts", "z"
    PHI = "rad", "roll, complementary filtered (Eq. 4.16)"
    THETA = "rad", "pitch (Eq. 4.17)"
    PSI = "rad", "the tilt-compensated heading, declination applied (Eq. 4.20)"
    HEADING_DEG = "deg", "PSI rounded to 0..359; -1 before the first sample"
    YAW_RATE = "rad/s", "the calibrated gyro's z: the body's yaw rate"
    PREV_GX = "counts", "the last gyro counts, x (stuck detection)"
    PREV_GY = "counts", "y"
    PREV_GZ = "counts", "z"
    SAME_RUN = "samples", "samples in a row the gyro's counts did not change"
    DROPPED_UNREAD = "samples", "dropped: the stick did not answer"
    DROPPED_SATURATED = "samples", "dropped: a register at its rail"
    DROPPED_STUCK_GYRO = "samples", "dropped: the gyro's registers stuck"
    LAST_DROP = "-", "the last sample's drop reason + 1, 0 when it was taken"


@dataclass(frozen=True)
class Calibration:
    """One board's constants; the default is an uncalibrated board (nothing subtracted)."""

    acc_offset_g: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gyro_offset_counts: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mag_hard_iron_counts: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mag_soft_iron: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    declination_rad: float = 0.0
    centripetal: bool = True
    extra: dict = field(default_factory=dict, compare=False)  # how it was fitted

    def column(self) -> np.ndarray:
        return np.array([*self.acc_offset_g, *self.gyro_offset_counts,
                         *self.mag_hard_iron_counts, *self.mag_soft_iron,
                         self.declination_rad, float(self.centripetal)])

    def __post_init__(self) -> None:
        c = self.column()
        if c.size != len(CalField) or not np.all(np.abs(c) <= CALIBRATION_LIMITS):
            raise ValueError("calibration constants out of range (CALIBRATION_LIMITS)")

    def eeprom(self) -> bytes:
        """The EEPROM block the firmware reads at start-up: magic, the CalField values as
        little-endian IEEE floats (the AVR's float), an XOR checksum."""
        body = EEPROM_MAGIC + struct.pack(f"<{len(CalField)}f", *self.column())
        check = 0
        for b in body:
            check ^= b
        return body + bytes([check])

    def to_json(self) -> dict:
        return {"acc_offset_g": list(self.acc_offset_g),
                "gyro_offset_counts": list(self.gyro_offset_counts),
                "mag_hard_iron_counts": list(self.mag_hard_iron_counts),
                "mag_soft_iron": list(self.mag_soft_iron),
                "declination_rad": self.declination_rad,  # exact: from_json reads this
                "declination_deg": math.degrees(self.declination_rad),  # for people
                "centripetal": self.centripetal, **self.extra}

    @classmethod
    def from_json(cls, d: dict) -> Calibration:
        return cls(tuple(d["acc_offset_g"]), tuple(d["gyro_offset_counts"]),
                   tuple(d["mag_hard_iron_counts"]), tuple(d["mag_soft_iron"]),
                   d["declination_rad"], bool(d.get("centripetal", True)))


def intel_hex(data: bytes, address: int = 0) -> str:
    """data as Intel HEX records (an .eep file for avrdude -U eeprom:w:FILE:i)."""
    lines = []
    for at in range(0, len(data), 16):
        chunk = data[at:at + 16]
        rec = bytes([len(chunk), (address + at) >> 8 & 0xFF, (address + at) & 0xFF, 0]) + chunk
        lines.append(":" + rec.hex().upper() + f"{-sum(rec) & 0xFF:02X}")
    return "\n".join([*lines, ":00000001FF"]) + "\n"


def compass_tables(calibrations: list[Calibration]) -> tuple[np.ndarray, np.ndarray]:
    """(CalField, CompassState) tables for boards with these calibrations, record-major (a
    row per board: the fusion reads most of a board's fields at once)."""
    cal = np.array([c.column() for c in calibrations]) if calibrations else CalField.records(0)
    st = CompassState.records(len(calibrations))
    st[:, CompassState.HEADING_DEG] = -1
    return cal, st


@leaf
def _drop(st, k, reason):
    st[k, CompassState.DROPPED_UNREAD + reason] += 1
    st[k, CompassState.LAST_DROP] = reason + 1
    return reason


@leaf
def compass_update(cal, st, k, now_ms, counts, row, speed_mps):
    """Board k's sample at its clock now_ms (whole ms) with the GPS speed: the nine counts
    (accelerometer, gyroscope, magnetometer; x, y, z each) in counts[k, row:row + 9]. The
    fusion's new heading goes into CompassState. Returns -1 when the sample was taken, else
    the reason it was dropped (DROP_*; DROP_STUCK_GYRO: its gyro's part only)."""
    for a in range(9):
        if not math.isfinite(counts[k, row + a]):
            return _drop(st, k, DROP_UNREAD)
    for a in range(3):
        if abs(counts[k, row + a]) >= ACC_MAX_COUNTS \
                or abs(counts[k, row + 3 + a]) >= GYRO_MAX_COUNTS \
                or counts[k, row + 6 + a] == MAG_OVERFLOW_COUNTS:
            return _drop(st, k, DROP_SATURATED)
    acc_x, acc_y, acc_z = counts[k, row], counts[k, row + 1], counts[k, row + 2]
    gyro_x, gyro_y, gyro_z = counts[k, row + 3], counts[k, row + 4], counts[k, row + 5]
    mag_x, mag_y, mag_z = counts[k, row + 6], counts[k, row + 7], counts[k, row + 8]
    if (acc_x == 0.0 and acc_y == 0.0 and acc_z == 0.0) \
            or (mag_x == 0.0 and mag_y == 0.0 and mag_z == 0.0):
        return _drop(st, k, DROP_UNREAD)  # no conversion yet: the registers' reset value
    same = (gyro_x == st[k, CompassState.PREV_GX] and gyro_y == st[k, CompassState.PREV_GY]
            and gyro_z == st[k, CompassState.PREV_GZ])
    st[k, CompassState.SAME_RUN] = st[k, CompassState.SAME_RUN] + 1 if same else 0
    st[k, CompassState.PREV_GX], st[k, CompassState.PREV_GY] = gyro_x, gyro_y
    st[k, CompassState.PREV_GZ] = gyro_z
    gyro_ok = st[k, CompassState.SAME_RUN] < IMU_STUCK_SAMPLES
    if gyro_ok:
        st[k, CompassState.LAST_DROP] = 0
    else:
        _drop(st, k, DROP_STUCK_GYRO)
    # calibration: Eqs. 4.1-4.2, 4.5, 4.13 (W (m - b))
    ax = acc_x * G_PER_COUNT - cal[k, CalField.ACC_OFF_X]
    ay = acc_y * G_PER_COUNT - cal[k, CalField.ACC_OFF_Y]
    az = acc_z * G_PER_COUNT - cal[k, CalField.ACC_OFF_Z]
    p = (gyro_x - cal[k, CalField.GYRO_OFF_X]) * RAD_S_PER_COUNT
    q = (gyro_y - cal[k, CalField.GYRO_OFF_Y]) * RAD_S_PER_COUNT
    r = (gyro_z - cal[k, CalField.GYRO_OFF_Z]) * RAD_S_PER_COUNT
    mx0 = mag_x - cal[k, CalField.MAG_B_X]
    my0 = mag_y - cal[k, CalField.MAG_B_Y]
    mz0 = mag_z - cal[k, CalField.MAG_B_Z]
    w = CalField.MAG_W_XX
    mx = cal[k, w] * mx0 + cal[k, w + 1] * my0 + cal[k, w + 2] * mz0
    my = cal[k, w + 3] * mx0 + cal[k, w + 4] * my0 + cal[k, w + 5] * mz0
    mz = cal[k, w + 6] * mx0 + cal[k, w + 7] * my0 + cal[k, w + 8] * mz0
    started = st[k, CompassState.STARTED] != 0.0
    if started:  # Eq. 4.15
        ax = ALPHA * ax + (1.0 - ALPHA) * st[k, CompassState.A_X]
        ay = ALPHA * ay + (1.0 - ALPHA) * st[k, CompassState.A_Y]
        az = ALPHA * az + (1.0 - ALPHA) * st[k, CompassState.A_Z]
        mx = ALPHA * mx + (1.0 - ALPHA) * st[k, CompassState.M_X]
        my = ALPHA * my + (1.0 - ALPHA) * st[k, CompassState.M_Y]
        mz = ALPHA * mz + (1.0 - ALPHA) * st[k, CompassState.M_Z]
    st[k, CompassState.A_X], st[k, CompassState.A_Y], st[k, CompassState.A_Z] = ax, ay, az
    st[k, CompassState.M_X], st[k, CompassState.M_Y], st[k, CompassState.M_Z] = mx, my, mz
    # Eq. 4.4 on the specific force less the turn's centripetal part (in g)
    compensate = cal[k, CalField.CENTRIPETAL] != 0.0 and gyro_ok  # a stuck r is no rate
    fy = ay - speed_mps * r / G if compensate else ay
    roll_acc = math.atan2(-fy, -az)
    pitch_acc = math.atan2(ax, math.sqrt(fy * fy + az * az))
    if started and gyro_ok:  # Eqs. 4.16-4.17 on the Euler rates
        dt = (now_ms - st[k, CompassState.LAST_MS]) / 1000.0
        phi, theta = st[k, CompassState.PHI], st[k, CompassState.THETA]
        sf, cf = math.sin(phi), math.cos(phi)
        phi_dot = p + (q * sf + r * cf) * math.tan(theta)
        theta_dot = q * cf - r * sf
        phi = BETA * (phi + phi_dot * dt) + (1.0 - BETA) * roll_acc
        theta = BETA * (theta + theta_dot * dt) + (1.0 - BETA) * pitch_acc
    else:
        phi, theta = roll_acc, pitch_acc
    st[k, CompassState.PHI], st[k, CompassState.THETA] = phi, theta
    # Eqs. 4.14, 4.18-4.20
    norm = math.sqrt(mx * mx + my * my + mz * mz)
    if norm > 0.0:
        mx, my, mz = mx / norm, my / norm, mz / norm
    sf, cf, st_, ct = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    tcx = mx * ct + my * sf * st_ + mz * cf * st_
    tcy = my * cf - mz * sf
    psi = math.atan2(-tcy, tcx) + cal[k, CalField.DECLINATION]
    if not (math.isfinite(psi) and math.isfinite(phi) and math.isfinite(theta)):
        st[k, CompassState.STARTED] = 0.0  # overflowed: as at a rail, the filter restarts
        return _drop(st, k, DROP_SATURATED)
    st[k, CompassState.PSI] = psi
    st[k, CompassState.YAW_RATE] = r if gyro_ok else 0.0
    deg = math.floor(math.degrees(psi) + 0.5)
    st[k, CompassState.HEADING_DEG] = deg - 360.0 * math.floor(deg / 360.0)
    st[k, CompassState.STARTED] = 1.0
    st[k, CompassState.LAST_MS] = now_ms
    return -1 if gyro_ok else DROP_STUCK_GYRO
