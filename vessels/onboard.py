"""What the Arduinos on the boats do (thesis appendix B), in Python: the model of the firmware
(firmware/core/boards.cpp) that in-process worlds run, held to it by the conformance suite.

Rescuerunner boards: relays (handlebar or digital throttle; rider or motor steering), engine
start (the crank) and stop, the steering initialisation (the motor drives the handlebar to
its left stop for INIT_LEFT_MS, then counts IR pulses back to the centre), setNav targets
chased by the handlebar motor on the pulse count within half a pulse, a link-loss failsafe,
GPS fixes (vessels.sensors), the IMU stick read every IMU_PERIOD_MS (vessels.imu) and fused
into the tilt-compensated heading (vessels.compass), and the replies of docs/protocol.md.
Ego-boat boards: EBconnect and EB_getData. Their constants are links.board_config's
(firmware/core/config.h). Neither does I/O.

What a board drives is what firmware/core/hardware.h drives (`BoardPin`): the relays, the
potentiometer's byte and the handlebar motor's direction. Every board of a run is a column of
one `Boards` table, advanced by compiled functions: `board_handle` takes a datagram,
`board_step` counts the handlebar's pulses, runs the timers, takes a fix and drives the
outputs, with work only at `board_next_due`. `RescuerunnerBoard` and `EgoBoatBoard` are
single boards with a Python face on bytes. Rejected datagrams are counted by reason
(links.arduino.REASONS).
"""

from __future__ import annotations

import math
from collections import Counter
from typing import NamedTuple

import numpy as np
from numba import njit

from links import arduino as A
from links.arduino import REASONS, BoatData, status_text
from links.board_config import (
    COURSE_MIN_SPEED_CMS,
    CRANK_MS,
    FAILSAFE_MS,
    INIT_LEFT_MS,
    MDEG_PER_PULSE,
    STEERING_LIMIT_DEG,
)
from links.compiled import leaf
from links.table import Fields
from vessels.compass import (
    DROP_REASONS,
    Calibration,
    CompassState,
    compass_tables,
    compass_update,
)
from vessels.imu import Imu, ImuState, ImuTables, imu_read
from vessels.sensors import (
    FIX_CORRUPT,
    FIX_NONE,
    FIX_OK,
    GpsEvent,
    SensorFix,
    SensorFloat,
    Sensors,
    SensorSettings,
    SensorTables,
    sense,
)
from vessels.waterjet import throttle_pct_to_pot_byte

ROLE_RR, ROLE_EB = 0, 1
ENGINE_OFF, ENGINE_CRANKING, ENGINE_RUNNING = 0, 1, 2
ENGINE_NAMES = ("off", "cranking", "running")
INIT_NONE, INIT_TO_LEFT_STOP, INIT_TO_CENTRE = 0, 1, 2
DEADBAND_MDEG = MDEG_PER_PULSE // 2  # the motor stops within half a pulse of its target


class BoardFloat(Fields):
    """A board's timers and settings, one column per board."""

    CRANK_START = "s", "when the starter began to crank"
    INIT_START = "s", "when the steering initialisation began"
    LAST_SET_NAV_T = "s", "when the last setNav (or relay switch) came"
    FAILSAFE_TIMEOUT = "s", "silence in automatic after which the failsafe fires"


class BoardInt(Fields):
    """A board's role, engine, relays, targets, handlebar count and data, one column per board."""

    ROLE = "-", "ROLE_RR or ROLE_EB"
    ENGINE = "-", "ENGINE_OFF, ENGINE_CRANKING or ENGINE_RUNNING"
    THROTTLE_AUTO = "0/1", "relays: the throttle from the potentiometer (0: the rider's)"
    STEERING_AUTO = "0/1", "pulley: the handlebar motor steers (0: the rider)"
    INITIALISED = "0/1", "the steering is initialised"
    INIT_PHASE = "-", "INIT_NONE, INIT_TO_LEFT_STOP or INIT_TO_CENTRE"
    STEERING_DEG = "deg", "the last setNav's steering target, + = starboard"
    THROTTLE_PCT = "%", "the last setNav's throttle"
    FAILSAFE = "0/1", "the link-loss failsafe holds"
    MOTOR = "-", "the handlebar motor's drive: -1 port, 0 stop, +1 starboard"
    LAST_MOTOR = "-", "the last direction it ran (pulses while stopped are its coast)"
    PULSES_SEEN = "counts", "IR pulses counted so far"
    HANDLEBAR_MDEG = "mdeg", "the handlebar angle as counted from the pulses, 0 = centre"
    LON_E7 = "1e-7 deg", "the last fix's longitude"
    LAT_E7 = "1e-7 deg", "the last fix's latitude"
    SPEED_CMS = "cm/s", "the last fix's speed over ground"
    COURSE_DEG = "deg", "the last GPS course (held while too slow to have one)"
    IMU_DEG = "deg", "the tilt-compensated compass's heading (vessels.compass)"
    NMEA_DROPPED = "sentences", "GPS sentences dropped: a bad checksum, cut in half"


class BoardReject(Fields):
    """Datagrams a board rejected, by reason (links.arduino.REASONS), one column per board."""

    OVERSIZED = "datagrams", "longer than MAX_DATAGRAM"
    NOT_ASCII = "datagrams", "a byte above 127"
    UNKNOWN = "datagrams", "no command of this board's"
    MALFORMED = "datagrams", "setNav with a broken layout"
    OUT_OF_RANGE = "datagrams", "setNav values out of range"


class BoardPin(Fields):
    """What a board drives (firmware/core/hardware.h), one column per board."""

    IGNITION = "0/1", "relay: the engine is enabled"
    STARTER = "0/1", "relay: the starter cranks"
    THROTTLE_AUTO = "0/1", "relay: the engine's throttle from the potentiometer"
    STEERING_AUTO = "0/1", "relay: the pulley extended, the handlebar motor steers"
    POT = "byte", "the throttle potentiometer's wiper"
    MOTOR = "-", "the handlebar motor: -1 port, 0 stop, +1 starboard"
    MOTOR_STOP = "pulses", ("not a pin: the IR pulses after which the firmware will stop the "
                            "motor (its loop reacts at each pulse; the plant resolves that "
                            "within a step); -1: not by pulses")


class BoardTables(NamedTuple):
    """What the compiled board functions take: every board's tables (Boards.tables)."""

    f: np.ndarray  # BoardFloat
    i: np.ndarray  # BoardInt
    rejects: np.ndarray  # BoardReject
    pins: np.ndarray  # BoardPin
    sensors: SensorTables  # vessels.sensors: the GPS
    imu: ImuTables  # vessels.imu: the IMU stick
    cal: np.ndarray  # vessels.compass.CalField
    compass: np.ndarray  # vessels.compass.CompassState
    events: np.ndarray  # (rows, 4): t, kind, board, value
    event_count: np.ndarray  # (1,): events written since the last take_events
    reply: np.ndarray  # uint8: a board's answer


# Events: rows (t, kind, board, value) of a float buffer, each at the first of a run: a
# failsafe firing or clearing, IMU samples dropped (value: the reason, one of
# vessels.compass.DROP_REASONS), the GPS without a fix, corrupt GPS sentences dropped.
FAILSAFE_ACTIVE, FAILSAFE_CLEARED, IMU_DROPPED, GPS_NO_FIX, NMEA_DROPPED = range(5)
SENTENCES_PER_FIX = 3  # RMC, GGA and VTG (fleet.networked.firmware feeds the firmware the same)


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


@njit(cache=True, inline="always")
def board_handlebar_deg(bi, k):
    """Where the motor drives the handlebar (meaningful while the motor steers)."""
    phase = bi[BoardInt.INIT_PHASE, k]
    if phase == INIT_TO_LEFT_STOP:
        return -STEERING_LIMIT_DEG
    if phase == INIT_TO_CENTRE:
        return 0
    return 0 if bi[BoardInt.FAILSAFE, k] else bi[BoardInt.STEERING_DEG, k]


@njit(cache=True, inline="always")
def board_throttle_pct(bi, k):
    """Digital throttle when the relays give it the engine; 0 (idle) otherwise: the rider's
    handlebar throttle is not modelled, and the failsafe sets idle."""
    if not bi[BoardInt.THROTTLE_AUTO, k] or bi[BoardInt.FAILSAFE, k] \
            or bi[BoardInt.ENGINE, k] != ENGINE_RUNNING:
        return 0
    return bi[BoardInt.THROTTLE_PCT, k]


@njit(cache=True)
def motor_stop_pulses(motor, phase, target_deg, counted_mdeg):
    """The IR pulses after which Rescuerunner::driveOutputs stops a running motor: the first
    at which the counted angle is within half a pulse of the target; -1 while it drives to
    the left stop (stopped by time, not pulses) or stands."""
    if motor == 0 or phase == INIT_TO_LEFT_STOP:
        return -1
    error = abs(1000 * target_deg - counted_mdeg)
    return max((error - DEADBAND_MDEG + MDEG_PER_PULSE - 1) // MDEG_PER_PULSE, 0)


@njit(cache=True, inline="always")
def _drive_outputs(b, k):
    """The pins from the state (Rescuerunner::driveOutputs): the motor chases the target
    on the counted angle, within half a pulse."""
    bi, pins = b.i, b.pins
    phase = bi[BoardInt.INIT_PHASE, k]
    motor = 0
    if phase == INIT_TO_LEFT_STOP:
        motor = -1
    elif phase == INIT_TO_CENTRE:
        motor = 1
    elif bi[BoardInt.STEERING_AUTO, k]:
        error = 1000 * board_handlebar_deg(bi, k) - bi[BoardInt.HANDLEBAR_MDEG, k]
        motor = 1 if error > DEADBAND_MDEG else (-1 if error < -DEADBAND_MDEG else 0)
    if motor != bi[BoardInt.MOTOR, k]:
        if bi[BoardInt.MOTOR, k] != 0:
            bi[BoardInt.LAST_MOTOR, k] = bi[BoardInt.MOTOR, k]
        bi[BoardInt.MOTOR, k] = motor
    engine = bi[BoardInt.ENGINE, k]
    pins[BoardPin.IGNITION, k] = engine != ENGINE_OFF
    pins[BoardPin.STARTER, k] = engine == ENGINE_CRANKING
    pins[BoardPin.THROTTLE_AUTO, k] = bi[BoardInt.THROTTLE_AUTO, k]
    pins[BoardPin.STEERING_AUTO, k] = bi[BoardInt.STEERING_AUTO, k]
    pins[BoardPin.POT, k] = throttle_pct_to_pot_byte(board_throttle_pct(bi, k))
    pins[BoardPin.MOTOR, k] = bi[BoardInt.MOTOR, k]
    pins[BoardPin.MOTOR_STOP, k] = motor_stop_pulses(bi[BoardInt.MOTOR, k], phase,
                                                     board_handlebar_deg(bi, k),
                                                     bi[BoardInt.HANDLEBAR_MDEG, k])


@njit(cache=True, inline="always")
def board_count_pulses(b, k, ir_pulses):
    """The handlebar's IR pulses since power-up, counted on the motor's direction (those
    while it stands are the coast of its last one), as the firmware's loop counts them
    before it does anything else."""
    bi = b.i
    fresh = ir_pulses - bi[BoardInt.PULSES_SEEN, k]
    bi[BoardInt.PULSES_SEEN, k] = ir_pulses
    motor = bi[BoardInt.MOTOR, k]
    direction = motor if motor != 0 else bi[BoardInt.LAST_MOTOR, k]
    bi[BoardInt.HANDLEBAR_MDEG, k] += direction * fresh * MDEG_PER_PULSE


@leaf
def board_handle(b, k, t, buf, n, ir_pulses):
    """Board k of tables b takes datagram buf[:n] at t, its handlebar's pulses counted
    first; the length of its answer in b.reply, or -1."""
    board_count_pulses(b, k, ir_pulses)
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
            imu, status = bi[BoardInt.IMU_DEG, k], board_status(bi, k)
        return A.write_data(bi[BoardInt.LON_E7, k], bi[BoardInt.LAT_E7, k],
                            bi[BoardInt.SPEED_CMS, k], bi[BoardInt.COURSE_DEG, k], imu, status,
                            reply)
    if op == A.SET_NAV:  # unacknowledged, as in the thesis
        bi[BoardInt.STEERING_DEG, k], bi[BoardInt.THROTTLE_PCT, k] = steering, throttle
        bf[BoardFloat.LAST_SET_NAV_T, k] = t
        if bi[BoardInt.FAILSAFE, k]:
            bi[BoardInt.FAILSAFE, k] = 0
            board_event(b, t, FAILSAFE_CLEARED, k, 0.0)
        _drive_outputs(b, k)
        return -1
    if op == A.RR_START:
        if bi[BoardInt.ENGINE, k] == ENGINE_OFF:
            bi[BoardInt.ENGINE, k] = ENGINE_CRANKING
            bf[BoardFloat.CRANK_START, k] = t
    elif op == A.RR_STOP:
        bi[BoardInt.ENGINE, k] = ENGINE_OFF
    elif op == A.RR_INIT:
        bi[BoardInt.INITIALISED, k] = 0
        bi[BoardInt.INIT_PHASE, k] = INIT_TO_LEFT_STOP
        bf[BoardFloat.INIT_START, k] = t
    elif op == A.RR_MAN2AUT:
        bi[BoardInt.STEERING_AUTO, k] = 1
    elif op == A.RR_AUT2MAN:
        bi[BoardInt.STEERING_AUTO, k] = 0
    elif op == A.RR_RELAY_AUT or op == A.RR_RELAY_MAN:
        bi[BoardInt.THROTTLE_PCT, k] = 0  # "set minimum throttle" before switching the relays
        bi[BoardInt.THROTTLE_AUTO, k] = op == A.RR_RELAY_AUT
        bf[BoardFloat.LAST_SET_NAV_T, k] = t
    _drive_outputs(b, k)
    return A.write_reply(op, reply)


@leaf
def board_step(b, k, t, lat_deg, lon_deg, sog_mps, cog_rad, truth, ir_pulses):
    fired, gps = board_timers_and_gps(b, k, t, lat_deg, lon_deg, sog_mps, cog_rad, ir_pulses)
    return fired, board_imu(b.imu, b.cal, b.compass, b.i, k, t, truth), gps


@leaf
def board_timers_and_gps(b, k, t, lat_deg, lon_deg, sog_mps, cog_rad, ir_pulses):
    """board_step but the IMU, for the boards with a fix, a timer or a motor due (the pins
    do not depend on the IMU): (fired, gps) as board_step returns them.

    Board k at t (Rescuerunner::loop): the handlebar's IR pulses since power-up counted,
    the timers, a GPS fix on the true position, the IMU stick on what it sees (truth, a
    vessels.imu.Truth row) fused into the heading (board_imu), the outputs. Returns (the
    silence in s when the failsafe fires now, else NaN; the drop reason when a run of
    dropped IMU samples begins now, else -1; the event when the GPS loses its fix or sends
    corrupt sentences now, else -1): the caller records the events (so boards can step in
    parallel)."""
    board_count_pulses(b, k, ir_pulses)
    bf, bi = b.f, b.i
    fired = np.nan
    if bi[BoardInt.ENGINE, k] == ENGINE_CRANKING \
            and t - bf[BoardFloat.CRANK_START, k] >= CRANK_MS / 1000.0 - 1e-9:
        bi[BoardInt.ENGINE, k] = ENGINE_RUNNING
    phase = bi[BoardInt.INIT_PHASE, k]
    if phase == INIT_TO_LEFT_STOP \
            and t - bf[BoardFloat.INIT_START, k] >= INIT_LEFT_MS / 1000.0 - 1e-9:
        bi[BoardInt.INIT_PHASE, k] = INIT_TO_CENTRE  # at the stop: from here pulses count
        bi[BoardInt.HANDLEBAR_MDEG, k] = -1000 * STEERING_LIMIT_DEG
    if bi[BoardInt.INIT_PHASE, k] == INIT_TO_CENTRE \
            and bi[BoardInt.HANDLEBAR_MDEG, k] >= -DEADBAND_MDEG:
        bi[BoardInt.INIT_PHASE, k] = INIT_NONE
        bi[BoardInt.INITIALISED, k] = 1
    silence = t - bf[BoardFloat.LAST_SET_NAV_T, k]
    if bi[BoardInt.THROTTLE_AUTO, k] and not bi[BoardInt.FAILSAFE, k] \
            and silence > bf[BoardFloat.FAILSAFE_TIMEOUT, k]:
        bi[BoardInt.FAILSAFE, k] = 1
        fired = silence
    s = b.sensors
    fix = s.fix
    gps = -1
    was = fix[SensorFix.STATUS, k]
    if sense(s, k, t, lat_deg, lon_deg, sog_mps, cog_rad):
        status = fix[SensorFix.STATUS, k]
        if status == FIX_OK:  # as parsed
            bi[BoardInt.LON_E7, k], bi[BoardInt.LAT_E7, k] = fix[SensorFix.LON_E7, k], \
                fix[SensorFix.LAT_E7, k]
            bi[BoardInt.SPEED_CMS, k] = fix[SensorFix.SPEED_CMS, k]
            if fix[SensorFix.SPEED_CMS, k] >= COURSE_MIN_SPEED_CMS:
                bi[BoardInt.COURSE_DEG, k] = fix[SensorFix.COURSE_DEG, k]
        else:
            if status == FIX_CORRUPT:
                bi[BoardInt.NMEA_DROPPED, k] += SENTENCES_PER_FIX
            if status != was:
                gps = GPS_NO_FIX if status == FIX_NONE else NMEA_DROPPED
    _drive_outputs(b, k)
    return fired, gps


@leaf
def board_imu(imu, cal, compass, bi, k, t, truth):
    """A Rescuerunner board's IMU stick read and fused at t when its read is due (every
    IMU_PERIOD_MS, after the GPS as the firmware's loop reads them): the drop reason when a
    run of dropped samples begins now, else -1. Touches nothing the pins depend on, and of
    the boards' tables (BoardTables' imu, cal, compass and i) only board k's rows and
    column: boards may read their sticks in parallel."""
    if bi[BoardInt.ROLE, k] != ROLE_RR or not imu_read(imu, k, t, truth):
        return -1
    was = compass[k, CompassState.LAST_DROP]
    dropped = compass_update(cal, compass, k, imu.s[k, ImuState.SAMPLE_MS], imu.s,
                             ImuState.AX, bi[BoardInt.SPEED_CMS, k] / 100.0)
    if dropped >= 0 and was == dropped + 1:
        dropped = -1  # the run goes on: reported at its first sample
    heading = compass[k, CompassState.HEADING_DEG]
    if heading >= 0:
        bi[BoardInt.IMU_DEG, k] = heading
    return dropped


@njit(cache=True, inline="always")
def board_imu_due(imu, bi, k, t):
    """Whether board k's IMU stick is read at t (a Rescuerunner's, every IMU_PERIOD_MS)."""
    next_ms = imu.s[k, ImuState.NEXT_MS]
    return bi[BoardInt.ROLE, k] == ROLE_RR and (
        next_ms < 0 or math.floor(1000.0 * t + 0.5) >= next_ms)


@njit(cache=True, inline="always")
def board_report(b, t, k, fired, dropped, gps):
    """The events of board_step's answer (fired, dropped, gps) at t."""
    if not math.isnan(fired):
        board_event(b, t, FAILSAFE_ACTIVE, k, fired)
    if dropped >= 0:
        board_event(b, t, IMU_DROPPED, k, dropped)
    if gps >= 0:
        board_event(b, t, gps, k, 0.0)


@njit(cache=True, inline="always")
def board_next_due(b, k, t):
    """The earliest time after t at which board_timers_and_gps has something to do: a fix, a
    timer, or the next world step (t) while the handlebar motor runs or has a target to
    chase. The IMU's reads have their own schedule (board_imu_due)."""
    bf, bi = b.f, b.i
    due = b.sensors.f[SensorFloat.NEXT_FIX_T, k]
    if bi[BoardInt.MOTOR, k] != 0 or bi[BoardInt.INIT_PHASE, k] != INIT_NONE:
        return t
    if bi[BoardInt.STEERING_AUTO, k] and abs(1000 * board_handlebar_deg(bi, k)
                                             - bi[BoardInt.HANDLEBAR_MDEG, k]) > DEADBAND_MDEG:
        return t
    if bi[BoardInt.ENGINE, k] == ENGINE_CRANKING:
        due = min(due, bf[BoardFloat.CRANK_START, k] + CRANK_MS / 1000.0)
    if bi[BoardInt.THROTTLE_AUTO, k] and not bi[BoardInt.FAILSAFE, k]:
        due = min(due, bf[BoardFloat.LAST_SET_NAV_T, k] + bf[BoardFloat.FAILSAFE_TIMEOUT, k])
    return due


# -- the table --------------------------------------------------------------------------------
class Boards:
    """Every board of a run, one column each, with its sensors. Its events (a failsafe firing
    at a step, clearing at a setNav, a run of IMU samples dropped, of GPS fixes lost or
    corrupt) are at most four per board between two take_events calls: the buffer holds
    that."""

    def __init__(self, roles: list[int], rngs: list[np.random.Generator],
                 sensors: SensorSettings, failsafe_timeout_s: float = FAILSAFE_MS / 1000.0,
                 imu_faults: dict[int, list[tuple[int, float, float]]] | None = None,
                 gps_events: dict[int, list[GpsEvent]] | None = None):
        """The sticks start uncalibrated (`calibrate`); imu_faults: board -> its (a
        vessels.imu.FAULT_KINDS index, from, to in s); gps_events: board -> what its GPS
        does for a while."""
        n = len(roles)
        self.sensors = Sensors(rngs, sensors, gps_events)
        self.imu = Imu(rngs, sensors.imu, sensors.field_ned_nt, imu_faults)
        self.cal, self.compass = compass_tables([Calibration()] * n)
        f = BoardFloat.zeros(n)
        f[BoardFloat.LAST_SET_NAV_T] = -math.inf
        f[BoardFloat.FAILSAFE_TIMEOUT] = failsafe_timeout_s
        i = BoardInt.zeros(n, dtype=np.int64)
        i[BoardInt.ROLE] = roles
        self.f, self.i = f, i
        self.rejects = BoardReject.zeros(n, dtype=np.int64)
        self.pins = BoardPin.zeros(n, dtype=np.int64)
        self.events = np.zeros((4 * n + 16, 4))
        self.event_count = np.zeros(1, dtype=np.int64)
        self.tables = BoardTables(f, i, self.rejects, self.pins, self.sensors.tables,
                                  self.imu.tables, self.cal, self.compass,
                                  self.events, self.event_count,
                                  np.zeros(A.MAX_REPLY, dtype=np.uint8))
        for k in range(n):
            _drive_outputs(self.tables, k)

    def refill(self) -> None:
        self.sensors.refill()
        self.imu.refill()

    def calibrate(self, calibrations: dict[int, Calibration]) -> None:
        """Boards' constants, as their EEPROMs hold them (before the run)."""
        for k, c in calibrations.items():
            self.cal[k] = c.column()

    def take_events(self) -> list[tuple[float, str, int, dict]]:
        """(t, type, board, fields) of the events since the last call."""
        n = int(self.event_count[0])
        if n > self.events.shape[0]:
            raise RuntimeError(f"{n} board events in one exchange: more than four a board")
        out = []
        for t, kind, k, value in self.events[:n].tolist():
            if kind == IMU_DROPPED:
                out.append((t, "imu_dropped", int(k), {"reason": DROP_REASONS[int(value)]}))
                continue
            if kind == GPS_NO_FIX or kind == NMEA_DROPPED:
                out.append((t, "gps_no_fix" if kind == GPS_NO_FIX else "nmea_dropped", int(k),
                            {}))
                continue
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
                        int(i[BoardInt.SPEED_CMS]), int(i[BoardInt.COURSE_DEG]),
                        int(i[BoardInt.IMU_DEG]) if rr else None, None)


# -- single boards with a Python face ---------------------------------------------------------
class _Board:
    """One board in a table of its own: datagrams and answers as bytes."""

    def __init__(self, boards: Boards):
        self.table = boards
        self.events: list[tuple[float, str, dict]] = []  # (t, type, fields) for the event log

    def handle(self, t: float, datagram: bytes, ir_pulses: int | None = None) -> bytes | None:
        """The answer to a datagram at t (None: none); ir_pulses as for step (None: no new
        ones)."""
        b = self.table.tables
        if ir_pulses is None:
            ir_pulses = int(b.i[BoardInt.PULSES_SEEN, 0])
        n = board_handle(b, 0, t, np.frombuffer(datagram, dtype=np.uint8), len(datagram),
                         ir_pulses)
        self._collect()
        return None if n < 0 else b.reply[:n].tobytes()

    def step(self, t: float, lat_deg: float, lon_deg: float, sog_mps: float, cog_rad: float,
             truth: np.ndarray, ir_pulses: int = 0) -> None:
        """Advance to t on the true position and velocity and what the IMU stick sees (a
        vessels.imu.Truth row); ir_pulses: the handlebar's IR pulses since power-up (the
        sensor counts turns, not their direction)."""
        self.table.refill()
        b = self.table.tables
        fired, dropped, gps = board_step(b, 0, t, lat_deg, lon_deg, sog_mps, cog_rad, truth,
                                         ir_pulses)
        board_report(b, t, 0, fired, dropped, gps)
        self._collect()

    def _collect(self) -> None:
        self.events += [(t, kind, fields) for t, kind, _, fields in self.table.take_events()]

    def next_due_t(self, t: float) -> float:
        return float(board_next_due(self.table.tables, 0, t))

    @property
    def rejected(self) -> Counter[str]:
        return self.table.rejected(0)

    @property
    def data(self) -> BoatData:
        return self.table.data(0)

    @property
    def pins(self) -> dict[str, int]:
        """What the board drives: BoardPin's fields by their lower-case names."""
        return {p.name.lower(): int(self.table.pins[p, 0]) for p in BoardPin}


class RescuerunnerBoard(_Board):
    """One Rescuerunner's Arduino."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings | None = None,
                 failsafe_timeout_s: float = FAILSAFE_MS / 1000.0,
                 gps_events: list[GpsEvent] | None = None):
        super().__init__(Boards([ROLE_RR], [rng], sensors or SensorSettings(),
                                failsafe_timeout_s, gps_events={0: gps_events or []}))

    def _flag(self, field: BoardInt) -> bool:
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
    def motor(self) -> int:
        """The handlebar motor's drive: -1 port, 0 stop, +1 starboard."""
        return int(self.table.pins[BoardPin.MOTOR, 0])

    @property
    def throttle_pct(self) -> int:
        """What reaches the engine through the relays and the potentiometer."""
        return int(board_throttle_pct(self.table.i, 0))

    @property
    def handlebar_target_deg(self) -> float | None:
        """Where the motor drives the handlebar; None while the rider steers."""
        if not self.steering_auto and self.table.i[BoardInt.INIT_PHASE, 0] == INIT_NONE:
            return None
        return float(board_handlebar_deg(self.table.i, 0))


class EgoBoatBoard(_Board):
    """The ego boat's Arduino: GPS only."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings | None = None):
        super().__init__(Boards([ROLE_EB], [rng], sensors or SensorSettings()))
