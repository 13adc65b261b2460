"""The thesis's plain-text UDP protocol (appendix B, C; docs/protocol.md): one codec for the
controller, the onboard behaviour and the firmware's tests.

A datagram is ASCII, at most MAX_DATAGRAM bytes, one command, matched exactly (the thesis's
sketches used startsWith; here "RRstartX" is rejected, not taken for RRstart). Commands that
change state are acknowledged with "ACK <command>" (the thesis's own remedy, 7.2.3); setNav
stays unacknowledged; the getData commands answer with the boat's data. Anything else is
rejected with a reason, counted by the receiver and never answered.

The grammar is implemented once, in compiled functions over uint8 buffers (the networked
loop handles every datagram of a step in compiled code); `parse`, `set_nav`, `format_data`
and `parse_data` are their Python faces, on bytes and dataclasses.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
from numba import njit

from links.board_config import MAX_DATAGRAM, MAX_REPLY, STEERING_LIMIT_DEG

LAT_LON_SCALE = 10_000_000  # positions travel as int32 in 1e-7 degrees


class Op(Enum):
    RR_CONNECT = "RRconnect"
    RR_START = "RRstart"
    RR_STOP = "RRstop"
    RR_GET_DATA = "RR_getData"
    RR_INIT = "RRinit"
    SET_NAV = "setNav"
    RR_MAN2AUT = "RR_Man2Aut"
    RR_AUT2MAN = "RR_Aut2Man"
    RR_RELAY_MAN = "RRrelayMan"
    RR_RELAY_AUT = "RRrelayAut"
    EB_CONNECT = "EBconnect"
    EB_GET_DATA = "EB_getData"


RR_OPS = frozenset(op for op in Op if not op.name.startswith("EB"))
ACKNOWLEDGED = frozenset({Op.RR_START, Op.RR_STOP, Op.RR_INIT, Op.RR_MAN2AUT, Op.RR_AUT2MAN,
                          Op.RR_RELAY_MAN, Op.RR_RELAY_AUT})
REASONS = ("oversized", "not_ascii", "unknown", "malformed", "out_of_range")

# The compiled side's numbering: an op is its index in OPS, a reason its index in REASONS.
OPS = tuple(Op)
CODE = {op: k for k, op in enumerate(OPS)}
(RR_CONNECT, RR_START, RR_STOP, RR_GET_DATA, RR_INIT, SET_NAV, RR_MAN2AUT, RR_AUT2MAN,
 RR_RELAY_MAN, RR_RELAY_AUT, EB_CONNECT, EB_GET_DATA) = range(len(OPS))
OVERSIZED, NOT_ASCII, UNKNOWN, MALFORMED, OUT_OF_RANGE = range(len(REASONS))
RR_OP_CODE = np.array([op in RR_OPS for op in OPS])
_TEXT = np.zeros((len(OPS), 16), dtype=np.uint8)  # each op's command text, padded
_TEXT_LEN = np.array([len(op.value) for op in OPS], dtype=np.int64)
for _k, _op in enumerate(OPS):
    _TEXT[_k, :len(_op.value)] = np.frombuffer(_op.value.encode("ascii"), dtype=np.uint8)
# Status flags of a Rescuerunner's data line, in the order they are printed.
STATUS_FLAGS = "KEASIF"
(STATUS_CRANKING, STATUS_ENGINE, STATUS_THROTTLE_AUTO, STATUS_STEERING_AUTO,
 STATUS_INITIALISED, STATUS_FAILSAFE) = (1 << k for k in range(len(STATUS_FLAGS)))
_FLAG_BYTES = np.frombuffer(STATUS_FLAGS.encode("ascii"), dtype=np.uint8).copy()
SLASH, DOT, MINUS, ZERO = ord("/"), ord("."), ord("-"), ord("0")


@dataclass(frozen=True)
class Command:
    op: Op
    steering_deg: int = 0  # setNav only
    throttle_pct: int = 0


@dataclass(frozen=True)
class Rejected:
    reason: str  # one of REASONS


# -- compiled ---------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _digits(buf, start, count):
    """The integer of buf[start:start+count] if all are ASCII digits, else -1."""
    value = 0
    for k in range(start, start + count):
        c = int(buf[k])  # not the buffer's uint8, which wraps when negated
        if c < ZERO or c > ZERO + 9:
            return -1
        value = value * 10 + (c - ZERO)
    return value


@njit(cache=True, inline="always")
def parse_command(buf, n):
    """One received datagram buf[:n]: (op code, steering deg, throttle %), or
    (-1 - reason, 0, 0)."""
    if n > MAX_DATAGRAM:
        return -1 - OVERSIZED, 0, 0
    for k in range(n):
        if buf[k] >= 128:
            return -1 - NOT_ASCII, 0, 0
    for op in range(_TEXT.shape[0]):
        if op != SET_NAV and _TEXT_LEN[op] == n:
            same = True
            for k in range(n):
                if buf[k] != _TEXT[op, k]:
                    same = False
                    break
            if same:
                return op, 0, 0
    head = _TEXT_LEN[SET_NAV]
    if n < head:
        return -1 - UNKNOWN, 0, 0
    for k in range(head):
        if buf[k] != _TEXT[SET_NAV, k]:
            return -1 - UNKNOWN, 0, 0
    # setNav then a signed 3-character steering field (-30 .. 030 degrees, + = starboard),
    # '/', a 3-digit throttle field (000 .. 100 per cent).
    if n != head + 7 or buf[head + 3] != SLASH:
        return -1 - MALFORMED, 0, 0
    if buf[head] == MINUS:
        magnitude = _digits(buf, head + 1, 2)
        steering = -magnitude
    else:
        magnitude = _digits(buf, head, 3)
        steering = magnitude
    throttle = _digits(buf, head + 4, 3)
    if magnitude < 0 or throttle < 0:
        return -1 - MALFORMED, 0, 0
    if abs(steering) > STEERING_LIMIT_DEG or throttle > 100:
        return -1 - OUT_OF_RANGE, 0, 0
    return SET_NAV, steering, throttle


@njit(cache=True, inline="always")
def _put_uint(out, at, value, width):
    """value (>= 0) in decimal, zero-padded to width digits, at out[at:]; the new end."""
    digits = 1
    v = value
    while v >= 10:
        v //= 10
        digits += 1
    digits = max(digits, width)
    for k in range(digits - 1, -1, -1):
        out[at + k] = ZERO + value % 10
        value //= 10
    return at + digits


@njit(cache=True, inline="always")
def write_command(op, out):
    """The text of command op (not setNav) into out; its length."""
    for k in range(_TEXT_LEN[op]):
        out[k] = _TEXT[op, k]
    return _TEXT_LEN[op]


@njit(cache=True, inline="always")
def write_reply(op, out):
    """The answer of a state-changing command ("ACK <command>") or of RRconnect / EBconnect
    ("RRconnected" / "EBconnected") into out; its length."""
    if op == RR_CONNECT or op == EB_CONNECT:
        n = write_command(op, out)
        out[n], out[n + 1] = ord("e"), ord("d")
        return n + 2
    out[0], out[1], out[2], out[3] = ord("A"), ord("C"), ord("K"), ord(" ")
    for k in range(_TEXT_LEN[op]):
        out[4 + k] = _TEXT[op, k]
    return 4 + _TEXT_LEN[op]


@njit(cache=True, inline="always")
def write_set_nav(steering_deg, throttle_pct, out):
    """The setNav datagram for a steering angle and throttle, rounded (half to even) and
    clamped to range, into out; its length."""
    s = int(max(-STEERING_LIMIT_DEG, min(STEERING_LIMIT_DEG, np.rint(steering_deg))))
    t = int(max(0, min(100, np.rint(throttle_pct))))
    n = write_command(SET_NAV, out)
    if s < 0:
        out[n] = MINUS
        n = _put_uint(out, n + 1, -s, 2)
    else:
        n = _put_uint(out, n, s, 3)
    out[n] = SLASH
    return _put_uint(out, n + 1, t, 3)


@njit(cache=True, inline="always")
def _put_fixed7(out, at, value_e7):
    """A 1e-7 degree integer as TinyGPS-style fixed point with seven decimals."""
    if value_e7 < 0:
        out[at] = MINUS
        at += 1
        value_e7 = -value_e7
    at = _put_uint(out, at, value_e7 // LAT_LON_SCALE, 1)
    out[at] = DOT
    return _put_uint(out, at + 1, value_e7 % LAT_LON_SCALE, 7)


@njit(cache=True, inline="always")
def write_data(lon_e7, lat_e7, speed_cms, heading_deg, imu_deg, status, out):
    """Longitude/Latitude/Speed/HeadingAngle[/HeadingAngleIMU/Status] into out; its length.
    imu_deg < 0: an ego boat's line (four fields); status: STATUS_* bits."""
    n = _put_fixed7(out, 0, lon_e7)
    out[n] = SLASH
    n = _put_fixed7(out, n + 1, lat_e7)
    out[n] = SLASH
    n = _put_uint(out, n + 1, speed_cms // 100, 1)
    out[n] = DOT
    n = _put_uint(out, n + 1, speed_cms % 100, 2)
    out[n] = SLASH
    n = _put_uint(out, n + 1, heading_deg % 360, 1)
    if imu_deg < 0:
        return n
    out[n] = SLASH
    n = _put_uint(out, n + 1, imu_deg % 360, 1)
    out[n] = SLASH
    n += 1
    if status == 0:
        out[n] = MINUS
        return n + 1
    for k in range(_FLAG_BYTES.size):
        if status & (1 << k):
            out[n] = _FLAG_BYTES[k]
            n += 1
    return n


@njit(cache=True, inline="always")
def _field_end(buf, start, n):
    k = start
    while k < n and buf[k] != SLASH:
        k += 1
    return k


@njit(cache=True, inline="always")
def _number(buf, start, end, signed, max_whole, decimals):
    """[-]D{1,max_whole}[.D{decimals}] in buf[start:end] as an integer scaled by
    10**decimals; (ok, value)."""
    negative = signed and start < end and buf[start] == MINUS
    if negative:
        start += 1
    whole_end = end - decimals - 1 if decimals else end
    whole = whole_end - start
    if whole < 1 or whole > max_whole:
        return False, 0
    value = _digits(buf, start, whole)
    if value < 0:
        return False, 0
    if decimals:
        frac = _digits(buf, whole_end + 1, decimals)
        if buf[whole_end] != DOT or frac < 0:
            return False, 0
        value = value * 10 ** decimals + frac
    return True, -value if negative else value


@njit(cache=True, inline="always")
def parse_data_reply(buf, n):
    """A getData answer buf[:n] back into integers (the controller's side):
    (0 or -1 - reason, lon_e7, lat_e7, speed_cms, heading_deg, imu_deg (-1: none),
    status bits (-1: none))."""
    slashes = 0
    for k in range(n):
        if buf[k] >= 128:
            return -1 - NOT_ASCII, 0, 0, 0, 0, -1, -1
        slashes += buf[k] == SLASH
    fields = slashes + 1
    if fields != 4 and fields != 6:
        return -1 - MALFORMED, 0, 0, 0, 0, -1, -1
    # where each '/'-separated field ends (the last at n)
    e0 = _field_end(buf, 0, n)
    e1 = _field_end(buf, e0 + 1, n)
    e2 = _field_end(buf, e1 + 1, n)
    e3 = _field_end(buf, e2 + 1, n)
    e4 = _field_end(buf, e3 + 1, n) if fields == 6 else n
    ok1, lon = _number(buf, 0, e0, True, 3, 7)
    ok2, lat = _number(buf, e0 + 1, e1, True, 3, 7)
    ok3, speed = _number(buf, e1 + 1, e2, False, 3, 2)
    ok4, heading = _number(buf, e2 + 1, e3, False, 3, 0)
    if not (ok1 and ok2 and ok3 and ok4):
        return -1 - MALFORMED, 0, 0, 0, 0, -1, -1
    imu, status = -1, -1
    if fields == 6:
        ok5, imu = _number(buf, e3 + 1, e4, False, 3, 0)
        start, end = e4 + 1, n
        status = 0
        ok6 = end > start
        if end - start == 1 and buf[start] == MINUS:
            pass
        else:
            for k in range(start, end):
                flag = -1
                for b in range(_FLAG_BYTES.size):
                    if buf[k] == _FLAG_BYTES[b]:
                        flag = b
                if flag < 0:
                    ok6 = False
                else:
                    status |= 1 << flag
        if not (ok5 and ok6):
            return -1 - MALFORMED, 0, 0, 0, 0, -1, -1
    if abs(lat) > 90 * LAT_LON_SCALE or abs(lon) > 180 * LAT_LON_SCALE or heading > 359 \
            or imu > 359:
        return -1 - OUT_OF_RANGE, 0, 0, 0, 0, -1, -1
    return 0, lon, lat, speed, heading, imu, status


# -- the Python faces -------------------------------------------------------------------------
def _buffer(data: bytes) -> np.ndarray:
    return np.frombuffer(data, dtype=np.uint8)


def _written(writer, *args) -> bytes:
    out = np.zeros(MAX_REPLY, dtype=np.uint8)
    return out[:writer(*args, out)].tobytes()


def parse(datagram: bytes) -> Command | Rejected:
    """One received datagram: a Command, or why it is rejected."""
    code, steering, throttle = parse_command(_buffer(datagram), len(datagram))
    if code < 0:
        return Rejected(REASONS[-1 - code])
    return Command(OPS[code], steering, throttle)


def set_nav(steering_deg: float, throttle_pct: float) -> bytes:
    """The setNav datagram for a steering angle and throttle, rounded and clamped to range."""
    return _written(write_set_nav, float(steering_deg), float(throttle_pct))


def encode(op: Op) -> bytes:
    """A command without arguments."""
    if op is Op.SET_NAV:
        raise ValueError("use set_nav() for setNav")
    return op.value.encode("ascii")


def ack(op: Op) -> bytes:
    return _written(write_reply, CODE[op])


def connected(op: Op) -> bytes:
    """The answer to RRconnect / EBconnect."""
    if op not in (Op.RR_CONNECT, Op.EB_CONNECT):
        raise KeyError(op)
    return _written(write_reply, CODE[op])


@dataclass(frozen=True)
class BoatData:
    """What RR_getData / EB_getData report; integers, as the firmware holds them."""

    lon_e7: int
    lat_e7: int
    speed_cms: int  # speed over ground, cm/s
    heading_deg: int  # GPS course, 0..359
    heading_imu_deg: int | None = None  # tilt-compensated compass, 0..359 (RR only)
    status: str | None = None  # RR only: flags, see docs/protocol.md


def status_bits(status: str | None) -> int:
    return sum(1 << STATUS_FLAGS.index(c) for c in set(status or "") if c in STATUS_FLAGS)


def status_text(bits: int) -> str:
    return "".join(c for k, c in enumerate(STATUS_FLAGS) if bits & (1 << k)) or "-"


def format_data(d: BoatData) -> bytes:
    """Longitude/Latitude/Speed/HeadingAngle[/HeadingAngleIMU/Status], '/'-separated."""
    imu = -1 if d.heading_imu_deg is None else d.heading_imu_deg % 360
    return _written(write_data, d.lon_e7, d.lat_e7, d.speed_cms, d.heading_deg, imu,
                    status_bits(d.status))


def parse_data(reply: bytes) -> BoatData | Rejected:
    """A getData answer back into numbers (the controller's side)."""
    code, lon, lat, speed, heading, imu, _bits = parse_data_reply(_buffer(reply), len(reply))
    if code < 0:
        return Rejected(REASONS[-1 - code])
    if imu < 0:
        return BoatData(lon, lat, speed, heading)
    return BoatData(lon, lat, speed, heading, imu, reply.rsplit(b"/", 1)[1].decode("ascii"))
