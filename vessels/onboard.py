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

import numpy as np
from numba import njit

from links import arduino as A
from links.arduino import LAT_LON_SCALE, REASONS, BoatData, status_text
from links.compiled import leaf

CRANK_S = 4.0  # RR_start(): the starter runs for four seconds
M_PER_DEG_LAT = 111_320.0
ROLE_RR, ROLE_EB = 0, 1
ENGINE_OFF, ENGINE_CRANKING, ENGINE_RUNNING = 0, 1, 2
ENGINE_NAMES = ("off", "cranking", "running")
NOISE_BLOCK = 64  # fixes' worth of sensor noise drawn at a time from a board's generator
NOISE_RING = 2 * NOISE_BLOCK

# Float fields: timers and settings.
(CRANK_UNTIL, INIT_UNTIL, LAST_SET_NAV_T, NEXT_FIX_T, FAILSAFE_TIMEOUT, BAR_MAX_DEG,
 INIT_HALF_S, GPS_PERIOD, GPS_SIGMA, SPEED_SIGMA, COURSE_MIN_SPEED, IMU_SIGMA) = range(12)
FLOAT_FIELDS = 12
# Integer fields: role, engine, relays, targets, the last fix, the noise ring, rejects.
(ROLE, ENGINE, THROTTLE_AUTO, STEERING_AUTO, INITIALISED, STEERING_DEG, THROTTLE_CMD,
 FAILSAFE, LON_E7, LAT_E7, SPEED_CMS, HEADING, IMU, NOISE_HEAD, NOISE_LEFT) = range(15)
REJECTS = 15  # REJECTS + reason: datagrams rejected for that reason
INT_FIELDS = REJECTS + len(REASONS)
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
def board_event(events, count, t, kind, k, value):
    n = count[0]
    if n < events.shape[0]:
        events[n, 0], events[n, 1], events[n, 2], events[n, 3] = t, kind, k, value
    count[0] = n + 1  # past the buffer: the caller sees the overflow


@njit(cache=True, inline="always")
def board_status(bi, k):
    """The status flags of a Rescuerunner's data line (links.arduino.STATUS_*)."""
    s = 0
    if bi[ENGINE, k] == ENGINE_CRANKING:
        s |= A.STATUS_CRANKING
    if bi[ENGINE, k] == ENGINE_RUNNING:
        s |= A.STATUS_ENGINE
    if bi[THROTTLE_AUTO, k]:
        s |= A.STATUS_THROTTLE_AUTO
    if bi[STEERING_AUTO, k]:
        s |= A.STATUS_STEERING_AUTO
    if bi[INITIALISED, k]:
        s |= A.STATUS_INITIALISED
    if bi[FAILSAFE, k]:
        s |= A.STATUS_FAILSAFE
    return s


@leaf
def board_handle(bf, bi, k, t, buf, n, reply, events, count):
    """Board k takes datagram buf[:n] at t; the length of its answer in reply, or -1."""
    op, steering, throttle = A.parse_command(buf, n)
    if op >= 0:
        rr = bi[ROLE, k] == ROLE_RR
        if A.RR_OP_CODE[op] != rr:
            op = -1 - A.UNKNOWN
    if op < 0:
        bi[REJECTS - 1 - op, k] += 1
        return -1
    if op == A.RR_CONNECT or op == A.EB_CONNECT:
        return A.write_reply(op, reply)
    if op == A.RR_GET_DATA or op == A.EB_GET_DATA:
        imu, status = -1, 0
        if op == A.RR_GET_DATA:
            imu, status = bi[IMU, k], board_status(bi, k)
        return A.write_data(bi[LON_E7, k], bi[LAT_E7, k], bi[SPEED_CMS, k], bi[HEADING, k],
                            imu, status, reply)
    if op == A.SET_NAV:
        bi[STEERING_DEG, k], bi[THROTTLE_CMD, k] = steering, throttle
        bf[LAST_SET_NAV_T, k] = t
        if bi[FAILSAFE, k]:
            bi[FAILSAFE, k] = 0
            board_event(events, count, t, FAILSAFE_CLEARED, k, 0.0)
        return -1
    if op == A.RR_START:
        if bi[ENGINE, k] == ENGINE_OFF:
            bi[ENGINE, k] = ENGINE_CRANKING
            bf[CRANK_UNTIL, k] = t + CRANK_S
    elif op == A.RR_STOP:
        bi[ENGINE, k] = ENGINE_OFF
    elif op == A.RR_INIT:
        bi[INITIALISED, k] = 0
        bf[INIT_UNTIL, k] = t + 3 * bf[INIT_HALF_S, k]  # to the left stop, worst case, and back
    elif op == A.RR_MAN2AUT:
        bi[STEERING_AUTO, k] = 1
    elif op == A.RR_AUT2MAN:
        bi[STEERING_AUTO, k] = 0
    elif op == A.RR_RELAY_AUT or op == A.RR_RELAY_MAN:
        bi[THROTTLE_CMD, k] = 0  # "set minimum throttle" before switching the relays
        bi[THROTTLE_AUTO, k] = op == A.RR_RELAY_AUT
        bf[LAST_SET_NAV_T, k] = t
    return A.write_reply(op, reply)


@leaf
def board_step(bf, bi, noise, k, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad):
    """Board k's timers, its failsafe and its GPS / IMU at t (the true pose given). Returns
    the silence (s) when the failsafe fires now, else NaN: the caller records the event (so
    boards can step in parallel)."""
    fired = np.nan
    if bi[ENGINE, k] == ENGINE_CRANKING and t >= bf[CRANK_UNTIL, k]:
        bi[ENGINE, k] = ENGINE_RUNNING
    if bf[INIT_UNTIL, k] >= 0 and t >= bf[INIT_UNTIL, k]:
        bf[INIT_UNTIL, k] = -1.0
        bi[INITIALISED, k] = 1
    silence = t - bf[LAST_SET_NAV_T, k]
    if bi[THROTTLE_AUTO, k] and not bi[FAILSAFE, k] and silence > bf[FAILSAFE_TIMEOUT, k]:
        bi[FAILSAFE, k] = 1
        fired = silence
    if t + 1e-9 < bf[NEXT_FIX_T, k]:
        return fired
    # A fix: GPS with noise, course only when moving; the IMU compass heading.
    bf[NEXT_FIX_T, k] = t + bf[GPS_PERIOD, k]
    row = bi[NOISE_HEAD, k]
    bi[NOISE_HEAD, k] = (row + 1) % noise.shape[1]
    bi[NOISE_LEFT, k] -= 1
    n = noise[k, row]
    lat = lat_deg + n[0] * bf[GPS_SIGMA, k] / M_PER_DEG_LAT
    lon = lon_deg + n[1] * bf[GPS_SIGMA, k] / (M_PER_DEG_LAT * math.cos(math.radians(lat)))
    speed = max(0.0, sog_mps + n[2] * bf[SPEED_SIGMA, k])
    if sog_mps >= bf[COURSE_MIN_SPEED, k]:
        bi[HEADING, k] = int(np.rint(math.degrees(cog_rad))) % 360
    bi[IMU, k] = int(np.rint(math.degrees(psi_rad) + n[3] * bf[IMU_SIGMA, k])) % 360
    bi[LON_E7, k] = int(np.rint(lon * LAT_LON_SCALE))
    bi[LAT_E7, k] = int(np.rint(lat * LAT_LON_SCALE))
    bi[SPEED_CMS, k] = int(np.rint(speed * 100))
    return fired


@njit(cache=True, inline="always")
def board_next_due(bf, bi, k):
    """The earliest time at which board_step has something to do (a fix, a timer)."""
    due = bf[NEXT_FIX_T, k]
    if bi[ENGINE, k] == ENGINE_CRANKING:
        due = min(due, bf[CRANK_UNTIL, k])
    if bf[INIT_UNTIL, k] >= 0:
        due = min(due, bf[INIT_UNTIL, k])
    if bi[THROTTLE_AUTO, k] and not bi[FAILSAFE, k]:
        due = min(due, bf[LAST_SET_NAV_T, k] + bf[FAILSAFE_TIMEOUT, k])
    return due


@njit(cache=True, inline="always")
def board_throttle_pct(bi, k):
    """Digital throttle when the relays give it the engine; 0 (idle) otherwise: the rider's
    handlebar throttle is not modelled, and the failsafe sets idle."""
    if not bi[THROTTLE_AUTO, k] or bi[FAILSAFE, k] or bi[ENGINE, k] != ENGINE_RUNNING:
        return 0.0
    return float(bi[THROTTLE_CMD, k])


@njit(cache=True, inline="always")
def board_handlebar_deg(bf, bi, k):
    """Where the motor drives the handlebar; NaN while the rider steers."""
    if not bi[STEERING_AUTO, k]:
        return np.nan
    if bf[INIT_UNTIL, k] >= 0:  # the initialisation sweep: to the left stop, then centre
        return -bf[BAR_MAX_DEG, k]
    if bi[FAILSAFE, k]:
        return 0.0
    return float(bi[STEERING_DEG, k])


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
        self.f = np.zeros((FLOAT_FIELDS, n))
        self.i = np.zeros((INT_FIELDS, n), dtype=np.int64)
        self.noise = np.zeros((n, NOISE_RING, 4))
        bar = np.array(handlebar_max_deg if handlebar_max_deg is not None else [30.0] * n)
        rate = np.array(handlebar_rate_deg_s if handlebar_rate_deg_s is not None
                        else [45.0] * n)
        f, i = self.f, self.i
        i[ROLE] = roles
        f[INIT_UNTIL], f[LAST_SET_NAV_T] = -1.0, -math.inf
        f[FAILSAFE_TIMEOUT], f[BAR_MAX_DEG], f[INIT_HALF_S] = failsafe_timeout_s, bar, bar / rate
        f[GPS_PERIOD] = 1.0 / sensors.gps_rate_hz
        f[GPS_SIGMA], f[SPEED_SIGMA] = sensors.gps_sigma_m, sensors.gps_speed_sigma_mps
        f[COURSE_MIN_SPEED], f[IMU_SIGMA] = sensors.course_min_speed_mps, sensors.imu_sigma_deg
        self.events = np.zeros((2 * n + 16, 4))
        self.event_count = np.zeros(1, dtype=np.int64)
        self.refill()

    def refill(self) -> None:
        """Draw a block ahead for every board with a block or less left: each board takes
        its normals from its own generator in order, whenever they are drawn. The write
        position (head + left) moves a whole block at a time: a block never wraps."""
        for k in np.flatnonzero(self.i[NOISE_LEFT] <= NOISE_BLOCK).tolist():
            start = int(self.i[NOISE_HEAD, k] + self.i[NOISE_LEFT, k]) % NOISE_RING
            self.rngs[k].standard_normal(out=self.noise[k, start:start + NOISE_BLOCK])
            self.i[NOISE_LEFT, k] += NOISE_BLOCK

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
        return Counter({r: int(self.i[REJECTS + j, k]) for j, r in enumerate(REASONS)
                        if self.i[REJECTS + j, k]})

    def data(self, k: int) -> BoatData:
        i = self.i[:, k]
        rr = i[ROLE] == ROLE_RR
        return BoatData(int(i[LON_E7]), int(i[LAT_E7]), int(i[SPEED_CMS]), int(i[HEADING]),
                        int(i[IMU]) if rr else None, None)


# -- single boards with a Python face ---------------------------------------------------------
class _Board:
    """One board in a table of its own: datagrams and answers as bytes."""

    def __init__(self, boards: Boards):
        self.table = boards
        self._reply = np.zeros(A.MAX_REPLY, dtype=np.uint8)
        self.events: list[tuple[float, str, dict]] = []  # (t, type, fields) for the event log

    def handle(self, t: float, datagram: bytes) -> bytes | None:
        b = self.table
        n = board_handle(b.f, b.i, 0, t, np.frombuffer(datagram, dtype=np.uint8),
                         len(datagram), self._reply, b.events, b.event_count)
        self._collect()
        return None if n < 0 else self._reply[:n].tobytes()

    def step(self, t: float, lat_deg: float, lon_deg: float, sog_mps: float, cog_rad: float,
             psi_rad: float) -> None:
        b = self.table
        b.refill()
        fired = board_step(b.f, b.i, b.noise, 0, t, lat_deg, lon_deg, sog_mps, cog_rad,
                           psi_rad)
        if not math.isnan(fired):
            board_event(b.events, b.event_count, t, FAILSAFE_ACTIVE, 0, fired)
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

    engine = property(lambda self: ENGINE_NAMES[self.table.i[ENGINE, 0]])
    throttle_auto = property(lambda self: self._flag(THROTTLE_AUTO))  # False: the rider's
    steering_auto = property(lambda self: self._flag(STEERING_AUTO))  # False: the rider steers
    steering_initialised = property(lambda self: self._flag(INITIALISED))
    failsafe = property(lambda self: self._flag(FAILSAFE))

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
        b = self.table
        b.refill()
        board_step(b.f, b.i, b.noise, 0, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad)

    @property
    def next_fix_t(self) -> float:
        return float(self.table.f[NEXT_FIX_T, 0])

    @property
    def data(self) -> BoatData:
        i = self.table.i[:, 0]
        return BoatData(int(i[LON_E7]), int(i[LAT_E7]), int(i[SPEED_CMS]), int(i[HEADING]),
                        int(i[IMU]))
