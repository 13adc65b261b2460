"""What the Arduinos on the boats do (thesis appendix B), for in-process worlds.

Rescuerunner boards: relays (handlebar or digital throttle; rider or motor steering), engine
start (a 4 s crank) and stop, the steering initialisation (handlebar full left, count pulses
back to centre), setNav targets, a link-loss failsafe, GPS fixes and an IMU heading, and the
replies of docs/protocol.md. Ego-boat boards: EBconnect and EB_getData.

Every board of a run is a column of one `Boards` table, advanced by compiled functions
(`board_handle` takes a datagram, `board_step` advances time and has work only at
`board_next_due`), so the networked loop handles a step's datagrams in compiled code.
`RescuerunnerBoard` and `EgoBoatBoard` are single boards with a Python face on bytes.
Neither does I/O. Rejected datagrams are counted by reason (links.arduino.REASONS).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from links import arduino as A
from links.arduino import LAT_LON_SCALE, REASONS, BoatData, status_text
from links.compiled import leaf
from links.table import Fields

CRANK_S = 4.0  # RR_start(): the starter runs for four seconds
M_PER_DEG_LAT = 111_320.0
ROLE_RR, ROLE_EB = 0, 1
ENGINE_OFF, ENGINE_CRANKING, ENGINE_RUNNING = 0, 1, 2
ENGINE_NAMES = ("off", "cranking", "running")
NOISE_BLOCK = 64  # fixes' worth of sensor noise drawn at a time from a board's generator
NOISE_RING = 2 * NOISE_BLOCK

class BoardFloat(Fields):
    """A board's timers and settings, one column per board."""

    CRANK_UNTIL = "s", "the starter cranks until then"
    INIT_UNTIL = "s", "the steering initialisation ends then; -1: none running"
    LAST_SET_NAV_T = "s", "when the last setNav (or relay switch) came"
    NEXT_FIX_T = "s", "when the next GPS fix is due"
    FAILSAFE_TIMEOUT = "s", "silence in automatic after which the failsafe fires"
    BAR_MAX_DEG = "deg", "the handlebar's stop"
    INIT_HALF_S = "s", "the handlebar motor's time from the centre to a stop"
    GPS_PERIOD = "s", "time between GPS fixes"
    GPS_SIGMA = "m", "GPS horizontal noise, 1 sigma per axis"
    SPEED_SIGMA = "m/s", "GPS speed noise"
    COURSE_MIN_SPEED = "m/s", "GPS course is held below this speed"
    IMU_SIGMA = "deg", "IMU heading noise"


class BoardInt(Fields):
    """A board's role, engine, relays, targets, last fix and noise ring, one column per board."""

    ROLE = "-", "ROLE_RR or ROLE_EB"
    ENGINE = "-", "ENGINE_OFF, ENGINE_CRANKING or ENGINE_RUNNING"
    THROTTLE_AUTO = "0/1", "relays: the throttle from the potentiometer (0: the rider's)"
    STEERING_AUTO = "0/1", "pulley: the handlebar motor steers (0: the rider)"
    INITIALISED = "0/1", "the steering is initialised"
    STEERING_DEG = "deg", "the last setNav's steering target, + = starboard"
    THROTTLE_PCT = "%", "the last setNav's throttle"
    FAILSAFE = "0/1", "the link-loss failsafe holds"
    LON_E7 = "1e-7 deg", "the last fix's longitude"
    LAT_E7 = "1e-7 deg", "the last fix's latitude"
    SPEED_CMS = "cm/s", "the last fix's speed over ground"
    HEADING = "deg", "the last GPS course (held while slow)"
    IMU = "deg", "the last IMU heading"
    NOISE_HEAD = "-", "where the sensor-noise ring is read"
    NOISE_LEFT = "-", "sensor-noise draws left in the ring"


class BoardReject(Fields):
    """Datagrams a board rejected, by reason (links.arduino.REASONS), one column per board."""

    OVERSIZED = "datagrams", "longer than MAX_DATAGRAM"
    NOT_ASCII = "datagrams", "a byte above 127"
    UNKNOWN = "datagrams", "no command of this board's"
    MALFORMED = "datagrams", "setNav with a broken layout"
    OUT_OF_RANGE = "datagrams", "setNav values out of range"


class BoardTables(NamedTuple):
    """What the compiled board functions take: every board's tables (Boards.tables)."""

    f: np.ndarray  # BoardFloat
    i: np.ndarray  # BoardInt
    rejects: np.ndarray  # BoardReject
    noise: np.ndarray  # (boards, NOISE_RING, 4): each board's sensor-noise ring
    events: np.ndarray  # (rows, 4): t, kind, board, value
    event_count: np.ndarray  # (1,): events written since the last take_events
    reply: np.ndarray  # uint8: a board's answer


# Events: rows (t, kind, board, value) of a float buffer.
FAILSAFE_ACTIVE, FAILSAFE_CLEARED = 0, 1


@dataclass
class SensorSettings:
    gps_rate_hz: float = 5.0
    gps_sigma_m: float = 1.5  # horizontal position noise, 1 sigma per axis
    gps_speed_sigma_mps: float = 0.05
    course_min_speed_mps: float = 1.0  # below this GPS course is not updated (thesis ch. 4)
    imu_sigma_deg: float = 2.0


# -- compiled ---------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def board_event(b, t, kind, k, value):
    n = b.event_count[0]
    if n < b.events.shape[0]:
        b.events[n, 0], b.events[n, 1], b.events[n, 2], b.events[n, 3] = t, kind, k, value
    b.event_count[0] = n + 1  # past the buffer: the caller sees the overflow


@njit(cache=True, inline="always")
def board_status(bi, k):
    """The status flags of a Rescuerunner's data line (links.arduino.STATUS_*)."""
    s = 0
    if bi[BoardInt.ENGINE, k] == ENGINE_CRANKING:
        s |= A.STATUS_CRANKING
    if bi[BoardInt.ENGINE, k] == ENGINE_RUNNING:
        s |= A.STATUS_ENGINE
    if bi[BoardInt.THROTTLE_AUTO, k]:
        s |= A.STATUS_THROTTLE_AUTO
    if bi[BoardInt.STEERING_AUTO, k]:
        s |= A.STATUS_STEERING_AUTO
    if bi[BoardInt.INITIALISED, k]:
        s |= A.STATUS_INITIALISED
    if bi[BoardInt.FAILSAFE, k]:
        s |= A.STATUS_FAILSAFE
    return s


@leaf
def board_handle(b, k, t, buf, n):
    """Board k of tables b takes datagram buf[:n] at t; the length of its answer in
    b.reply, or -1."""
    bf, bi, reply = b.f, b.i, b.reply
    op, steering, throttle = A.parse_command(buf, n)
    if op >= 0:
        rr = bi[BoardInt.ROLE, k] == ROLE_RR
        if A.RR_OP_CODE[op] != rr:
            op = -1 - A.UNKNOWN
    if op < 0:
        b.rejects[-1 - op, k] += 1
        return -1
    if op == A.RR_CONNECT or op == A.EB_CONNECT:
        return A.write_reply(op, reply)
    if op == A.RR_GET_DATA or op == A.EB_GET_DATA:
        imu, status = -1, 0
        if op == A.RR_GET_DATA:
            imu, status = bi[BoardInt.IMU, k], board_status(bi, k)
        return A.write_data(bi[BoardInt.LON_E7, k], bi[BoardInt.LAT_E7, k],
                            bi[BoardInt.SPEED_CMS, k], bi[BoardInt.HEADING, k], imu, status,
                            reply)
    if op == A.SET_NAV:
        bi[BoardInt.STEERING_DEG, k], bi[BoardInt.THROTTLE_PCT, k] = steering, throttle
        bf[BoardFloat.LAST_SET_NAV_T, k] = t
        if bi[BoardInt.FAILSAFE, k]:
            bi[BoardInt.FAILSAFE, k] = 0
            board_event(b, t, FAILSAFE_CLEARED, k, 0.0)
        return -1
    if op == A.RR_START:
        if bi[BoardInt.ENGINE, k] == ENGINE_OFF:
            bi[BoardInt.ENGINE, k] = ENGINE_CRANKING
            bf[BoardFloat.CRANK_UNTIL, k] = t + CRANK_S
    elif op == A.RR_STOP:
        bi[BoardInt.ENGINE, k] = ENGINE_OFF
    elif op == A.RR_INIT:
        bi[BoardInt.INITIALISED, k] = 0
        # to the left stop, worst case, and back
        bf[BoardFloat.INIT_UNTIL, k] = t + 3 * bf[BoardFloat.INIT_HALF_S, k]
    elif op == A.RR_MAN2AUT:
        bi[BoardInt.STEERING_AUTO, k] = 1
    elif op == A.RR_AUT2MAN:
        bi[BoardInt.STEERING_AUTO, k] = 0
    elif op == A.RR_RELAY_AUT or op == A.RR_RELAY_MAN:
        bi[BoardInt.THROTTLE_PCT, k] = 0  # "set minimum throttle" before switching the relays
        bi[BoardInt.THROTTLE_AUTO, k] = op == A.RR_RELAY_AUT
        bf[BoardFloat.LAST_SET_NAV_T, k] = t
    return A.write_reply(op, reply)


@leaf
def board_step(b, k, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad):
    """Board k's timers, its failsafe and its GPS / IMU at t (the true pose given). Returns
    the silence (s) when the failsafe fires now, else NaN: the caller records the event (so
    boards can step in parallel)."""
    bf, bi, noise = b.f, b.i, b.noise
    fired = np.nan
    if bi[BoardInt.ENGINE, k] == ENGINE_CRANKING and t >= bf[BoardFloat.CRANK_UNTIL, k]:
        bi[BoardInt.ENGINE, k] = ENGINE_RUNNING
    if bf[BoardFloat.INIT_UNTIL, k] >= 0 and t >= bf[BoardFloat.INIT_UNTIL, k]:
        bf[BoardFloat.INIT_UNTIL, k] = -1.0
        bi[BoardInt.INITIALISED, k] = 1
    silence = t - bf[BoardFloat.LAST_SET_NAV_T, k]
    if bi[BoardInt.THROTTLE_AUTO, k] and not bi[BoardInt.FAILSAFE, k] \
            and silence > bf[BoardFloat.FAILSAFE_TIMEOUT, k]:
        bi[BoardInt.FAILSAFE, k] = 1
        fired = silence
    if t + 1e-9 < bf[BoardFloat.NEXT_FIX_T, k]:
        return fired
    # A fix: GPS with noise, course only when moving; the IMU compass heading.
    bf[BoardFloat.NEXT_FIX_T, k] = t + bf[BoardFloat.GPS_PERIOD, k]
    row = bi[BoardInt.NOISE_HEAD, k]
    bi[BoardInt.NOISE_HEAD, k] = (row + 1) % noise.shape[1]
    bi[BoardInt.NOISE_LEFT, k] -= 1
    n = noise[k, row]
    lat = lat_deg + n[0] * bf[BoardFloat.GPS_SIGMA, k] / M_PER_DEG_LAT
    lon = lon_deg + n[1] * bf[BoardFloat.GPS_SIGMA, k] \
        / (M_PER_DEG_LAT * math.cos(math.radians(lat)))
    speed = max(0.0, sog_mps + n[2] * bf[BoardFloat.SPEED_SIGMA, k])
    if sog_mps >= bf[BoardFloat.COURSE_MIN_SPEED, k]:
        bi[BoardInt.HEADING, k] = int(np.rint(math.degrees(cog_rad))) % 360
    bi[BoardInt.IMU, k] = int(np.rint(math.degrees(psi_rad)
                                      + n[3] * bf[BoardFloat.IMU_SIGMA, k])) % 360
    bi[BoardInt.LON_E7, k] = int(np.rint(lon * LAT_LON_SCALE))
    bi[BoardInt.LAT_E7, k] = int(np.rint(lat * LAT_LON_SCALE))
    bi[BoardInt.SPEED_CMS, k] = int(np.rint(speed * 100))
    return fired


@njit(cache=True, inline="always")
def board_next_due(bf, bi, k):
    """The earliest time at which board_step has something to do (a fix, a timer)."""
    due = bf[BoardFloat.NEXT_FIX_T, k]
    if bi[BoardInt.ENGINE, k] == ENGINE_CRANKING:
        due = min(due, bf[BoardFloat.CRANK_UNTIL, k])
    if bf[BoardFloat.INIT_UNTIL, k] >= 0:
        due = min(due, bf[BoardFloat.INIT_UNTIL, k])
    if bi[BoardInt.THROTTLE_AUTO, k] and not bi[BoardInt.FAILSAFE, k]:
        due = min(due, bf[BoardFloat.LAST_SET_NAV_T, k] + bf[BoardFloat.FAILSAFE_TIMEOUT, k])
    return due


@njit(cache=True, inline="always")
def board_throttle_pct(bi, k):
    """Digital throttle when the relays give it the engine; 0 (idle) otherwise: the rider's
    handlebar throttle is not modelled, and the failsafe sets idle."""
    if not bi[BoardInt.THROTTLE_AUTO, k] or bi[BoardInt.FAILSAFE, k] \
            or bi[BoardInt.ENGINE, k] != ENGINE_RUNNING:
        return 0.0
    return float(bi[BoardInt.THROTTLE_PCT, k])


@njit(cache=True, inline="always")
def board_handlebar_deg(bf, bi, k):
    """Where the motor drives the handlebar; NaN while the rider steers."""
    if not bi[BoardInt.STEERING_AUTO, k]:
        return np.nan
    if bf[BoardFloat.INIT_UNTIL, k] >= 0:  # the initialisation sweep: to the left stop, then centre
        return -bf[BoardFloat.BAR_MAX_DEG, k]
    if bi[BoardInt.FAILSAFE, k]:
        return 0.0
    return float(bi[BoardInt.STEERING_DEG, k])


# -- the table --------------------------------------------------------------------------------
class Boards:
    """Every board of a run, one column each, with its sensor-noise generator. Its events
    (a failsafe firing at a step, clearing at a setNav) are at most two per board between two
    take_events calls: the buffer holds that."""

    def __init__(self, roles: list[int], rngs: list[np.random.Generator],
                 sensors: SensorSettings, failsafe_timeout_s: float = 1.5,
                 handlebar_max_deg: list[float] | None = None,
                 handlebar_rate_deg_s: list[float] | None = None):
        n = len(roles)
        self.n, self.rngs = n, rngs
        self.f = BoardFloat.zeros(n)
        self.i = BoardInt.zeros(n, dtype=np.int64)
        self.rejects = BoardReject.zeros(n, dtype=np.int64)
        self.noise = np.zeros((n, NOISE_RING, 4))
        bar = np.array(handlebar_max_deg if handlebar_max_deg is not None else [30.0] * n)
        rate = np.array(handlebar_rate_deg_s if handlebar_rate_deg_s is not None
                        else [45.0] * n)
        f, i = self.f, self.i
        i[BoardInt.ROLE] = roles
        f[BoardFloat.INIT_UNTIL], f[BoardFloat.LAST_SET_NAV_T] = -1.0, -math.inf
        f[BoardFloat.FAILSAFE_TIMEOUT] = failsafe_timeout_s
        f[BoardFloat.BAR_MAX_DEG], f[BoardFloat.INIT_HALF_S] = bar, bar / rate
        f[BoardFloat.GPS_PERIOD] = 1.0 / sensors.gps_rate_hz
        f[BoardFloat.GPS_SIGMA] = sensors.gps_sigma_m
        f[BoardFloat.SPEED_SIGMA] = sensors.gps_speed_sigma_mps
        f[BoardFloat.COURSE_MIN_SPEED] = sensors.course_min_speed_mps
        f[BoardFloat.IMU_SIGMA] = sensors.imu_sigma_deg
        self.events = np.zeros((2 * n + 16, 4))
        self.event_count = np.zeros(1, dtype=np.int64)
        self.tables = BoardTables(self.f, self.i, self.rejects, self.noise, self.events,
                                  self.event_count, np.zeros(A.MAX_REPLY, dtype=np.uint8))
        self.refill()

    def refill(self) -> None:
        """Draw a block ahead for every board with a block or less left: each board takes
        its normals from its own generator in order, whenever they are drawn. The write
        position (head + left) moves a whole block at a time: a block never wraps."""
        for k in np.flatnonzero(self.i[BoardInt.NOISE_LEFT] <= NOISE_BLOCK).tolist():
            start = int(self.i[BoardInt.NOISE_HEAD, k]
                        + self.i[BoardInt.NOISE_LEFT, k]) % NOISE_RING
            self.rngs[k].standard_normal(out=self.noise[k, start:start + NOISE_BLOCK])
            self.i[BoardInt.NOISE_LEFT, k] += NOISE_BLOCK

    def take_events(self) -> list[tuple[float, str, int, dict]]:
        """(t, type, board, fields) of the events since the last call."""
        n = int(self.event_count[0])
        if n > self.events.shape[0]:
            raise RuntimeError(f"{n} board events in one exchange: more than two a board")
        out = []
        for t, kind, k, value in self.events[:n].tolist():
            fields = ({"state": "active", "silence_s": round(value, 3)}
                      if kind == FAILSAFE_ACTIVE else {"state": "cleared"})
            out.append((t, "failsafe", int(k), fields))
        self.event_count[0] = 0
        return out

    def rejected(self, k: int) -> Counter[str]:
        return Counter({r: int(self.rejects[j, k]) for j, r in enumerate(REASONS)
                        if self.rejects[j, k]})

    def data(self, k: int) -> BoatData:
        i = self.i[:, k]
        rr = i[BoardInt.ROLE] == ROLE_RR
        return BoatData(int(i[BoardInt.LON_E7]), int(i[BoardInt.LAT_E7]),
                        int(i[BoardInt.SPEED_CMS]), int(i[BoardInt.HEADING]),
                        int(i[BoardInt.IMU]) if rr else None, None)


# -- single boards with a Python face ---------------------------------------------------------
class _Board:
    """One board in a table of its own: datagrams and answers as bytes."""

    def __init__(self, boards: Boards):
        self.table = boards
        self.events: list[tuple[float, str, dict]] = []  # (t, type, fields) for the event log

    def handle(self, t: float, datagram: bytes) -> bytes | None:
        b = self.table.tables
        n = board_handle(b, 0, t, np.frombuffer(datagram, dtype=np.uint8), len(datagram))
        self._collect()
        return None if n < 0 else b.reply[:n].tobytes()

    def step(self, t: float, lat_deg: float, lon_deg: float, sog_mps: float, cog_rad: float,
             psi_rad: float) -> None:
        self.table.refill()
        b = self.table.tables
        fired = board_step(b, 0, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad)
        if not math.isnan(fired):
            board_event(b, t, FAILSAFE_ACTIVE, 0, fired)
        self._collect()

    def _collect(self) -> None:
        self.events += [(t, kind, fields) for t, kind, _, fields in self.table.take_events()]

    def next_due_t(self) -> float:
        return float(board_next_due(self.table.f, self.table.i, 0))

    @property
    def rejected(self) -> Counter[str]:
        return self.table.rejected(0)

    @property
    def sensors(self) -> _Board:  # the fix is `sensors.data`, as on the boards' sketches
        return self

    @property
    def data(self) -> BoatData:
        return self.table.data(0)


class RescuerunnerBoard(_Board):
    """One Rescuerunner's Arduino. Outputs: engine_on, throttle_pct (what reaches the engine
    through the relays and the potentiometer), handlebar_target_deg (where the motor is driven;
    None when the rider steers)."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings | None = None,
                 failsafe_timeout_s: float = 1.5, handlebar_max_deg: float = 30.0,
                 handlebar_rate_deg_s: float = 45.0):
        super().__init__(Boards([ROLE_RR], [rng], sensors or SensorSettings(),
                                failsafe_timeout_s, [handlebar_max_deg],
                                [handlebar_rate_deg_s]))

    def _flag(self, field: int) -> bool:
        return bool(self.table.i[field, 0])

    engine = property(lambda self: ENGINE_NAMES[self.table.i[BoardInt.ENGINE, 0]])
    # False: the rider's throttle; the rider steers.
    throttle_auto = property(lambda self: self._flag(BoardInt.THROTTLE_AUTO))
    steering_auto = property(lambda self: self._flag(BoardInt.STEERING_AUTO))
    steering_initialised = property(lambda self: self._flag(BoardInt.INITIALISED))
    failsafe = property(lambda self: self._flag(BoardInt.FAILSAFE))

    def status(self) -> str:
        return status_text(board_status(self.table.i, 0))

    @property
    def engine_on(self) -> bool:
        """The engine drives the jet: not yet while the starter cranks."""
        return self.engine == "running"

    @property
    def throttle_pct(self) -> float:
        return board_throttle_pct(self.table.i, 0)

    @property
    def motor_dir(self) -> None:
        """The model leaves the motor to the world, which chases handlebar_target_deg."""
        return None

    @property
    def handlebar_target_deg(self) -> float | None:
        target = board_handlebar_deg(self.table.f, self.table.i, 0)
        return None if math.isnan(target) else target


class EgoBoatBoard(_Board):
    """The ego boat's Arduino: GPS only."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings | None = None):
        super().__init__(Boards([ROLE_EB], [rng], sensors or SensorSettings()))


class GpsImu:
    """The sensors of one board alone (a firmware process's GPS and compass feed)."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings):
        self.table = Boards([ROLE_EB], [rng], sensors)

    def step(self, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad) -> None:
        self.table.refill()
        board_step(self.table.tables, 0, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad)

    @property
    def next_fix_t(self) -> float:
        return float(self.table.f[BoardFloat.NEXT_FIX_T, 0])

    @property
    def data(self) -> BoatData:
        i = self.table.i[:, 0]
        return BoatData(int(i[BoardInt.LON_E7]), int(i[BoardInt.LAT_E7]),
                        int(i[BoardInt.SPEED_CMS]), int(i[BoardInt.HEADING]), int(i[BoardInt.IMU]))
