"""The thesis's plain-text UDP protocol (appendix B, C; docs/protocol.md): one codec for the
controller, the onboard behaviour and the firmware's tests.

A datagram is ASCII, at most MAX_DATAGRAM bytes, one command, matched exactly (the thesis's
sketches used startsWith; here "RRstartX" is rejected, not taken for RRstart). Commands that
change state are acknowledged with "ACK <command>" (the thesis's own remedy, 7.2.3); setNav
stays unacknowledged; the getData commands answer with the boat's data. Anything else is
rejected with a reason, counted by the receiver and never answered.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import Enum

RR_PORT = 2390
EB_PORT = 2391
MAX_DATAGRAM = 24  # bytes: UDP_TX_PACKET_MAX_SIZE of the Arduino WiFi and Ethernet libraries
STEERING_LIMIT_DEG = 30  # the handlebar's mechanical stop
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
EB_OPS = frozenset({Op.EB_CONNECT, Op.EB_GET_DATA})
ACKNOWLEDGED = frozenset({Op.RR_START, Op.RR_STOP, Op.RR_INIT, Op.RR_MAN2AUT, Op.RR_AUT2MAN,
                          Op.RR_RELAY_MAN, Op.RR_RELAY_AUT})
_PLAIN = {op.value: op for op in Op if op is not Op.SET_NAV}
# setNav then a signed 3-character steering field (-30 .. 030 degrees, + = starboard),
# '/', a 3-digit throttle field (000 .. 100 per cent).
_SET_NAV = re.compile(rb"setNav(-\d\d|\d\d\d)/(\d\d\d)")


@dataclass(frozen=True)
class Command:
    op: Op
    steering_deg: int = 0  # setNav only
    throttle_pct: int = 0


@dataclass(frozen=True)
class Rejected:
    reason: str  # "oversized", "not_ascii", "unknown", "malformed", "out_of_range"


def parse(datagram: bytes) -> Command | Rejected:
    """One received datagram: a Command, or why it is rejected."""
    if len(datagram) > MAX_DATAGRAM:
        return Rejected("oversized")
    if not datagram.isascii():
        return Rejected("not_ascii")
    text = datagram.decode("ascii")
    if text in _PLAIN:
        return Command(_PLAIN[text])
    if not datagram.startswith(b"setNav"):
        return Rejected("unknown")
    m = _SET_NAV.fullmatch(datagram)
    if m is None:
        return Rejected("malformed")
    steering, throttle = int(m.group(1)), int(m.group(2))
    if abs(steering) > STEERING_LIMIT_DEG or throttle > 100:
        return Rejected("out_of_range")
    return Command(Op.SET_NAV, steering, throttle)


def set_nav(steering_deg: float, throttle_pct: float) -> bytes:
    """The setNav datagram for a steering angle and throttle, rounded and clamped to range."""
    s = max(-STEERING_LIMIT_DEG, min(STEERING_LIMIT_DEG, round(steering_deg)))
    t = max(0, min(100, round(throttle_pct)))
    field = f"-{-s:02d}" if s < 0 else f"{s:03d}"
    return f"setNav{field}/{t:03d}".encode("ascii")


def encode(op: Op) -> bytes:
    """A command without arguments."""
    if op is Op.SET_NAV:
        raise ValueError("use set_nav() for setNav")
    return op.value.encode("ascii")


def ack(op: Op) -> bytes:
    return f"ACK {op.value}".encode("ascii")


def connected(op: Op) -> bytes:
    """The answer to RRconnect / EBconnect."""
    return {Op.RR_CONNECT: b"RRconnected", Op.EB_CONNECT: b"EBconnected"}[op]


def _fixed7(value_e7: int) -> str:
    """A 1e-7 degree integer as TinyGPS-style fixed point with seven decimals."""
    sign = "-" if value_e7 < 0 else ""
    whole, frac = divmod(abs(value_e7), LAT_LON_SCALE)
    return f"{sign}{whole}.{frac:07d}"


@dataclass(frozen=True)
class BoatData:
    """What RR_getData / EB_getData report; integers, as the firmware holds them."""

    lon_e7: int
    lat_e7: int
    speed_cms: int  # speed over ground, cm/s
    heading_deg: int  # GPS course, 0..359
    heading_imu_deg: int | None = None  # tilt-compensated compass, 0..359 (RR only)
    status: str | None = None  # RR only: flags, see docs/protocol.md


def format_data(d: BoatData) -> bytes:
    """Longitude/Latitude/Speed/HeadingAngle[/HeadingAngleIMU/Status], '/'-separated."""
    fields = [_fixed7(d.lon_e7), _fixed7(d.lat_e7), f"{d.speed_cms // 100}.{d.speed_cms % 100:02d}",
              str(d.heading_deg % 360)]
    if d.heading_imu_deg is not None:
        fields += [str(d.heading_imu_deg % 360), d.status or "-"]
    return "/".join(fields).encode("ascii")


_NUMBER7 = re.compile(r"-?\d{1,3}\.\d{7}")
_SPEED = re.compile(r"\d{1,3}\.\d{2}")
_HEADING = re.compile(r"\d{1,3}")
_STATUS = re.compile(r"-|[EKASIF]+")


def parse_data(reply: bytes) -> BoatData | Rejected:
    """A getData answer back into numbers (the controller's side)."""
    if not reply.isascii():
        return Rejected("not_ascii")
    parts = reply.decode("ascii").split("/")
    if len(parts) not in (4, 6):
        return Rejected("malformed")
    lon, lat, speed, heading = parts[:4]
    if not (_NUMBER7.fullmatch(lon) and _NUMBER7.fullmatch(lat) and _SPEED.fullmatch(speed)
            and _HEADING.fullmatch(heading)):
        return Rejected("malformed")
    imu = status = None
    if len(parts) == 6:
        if not (_HEADING.fullmatch(parts[4]) and _STATUS.fullmatch(parts[5])):
            return Rejected("malformed")
        imu, status = int(parts[4]), parts[5]
    lon_e7, lat_e7 = (round(float(x) * LAT_LON_SCALE) for x in (lon, lat))
    if abs(lat_e7) > 90 * LAT_LON_SCALE or abs(lon_e7) > 180 * LAT_LON_SCALE \
            or int(heading) > 359 or (imu is not None and imu > 359):
        return Rejected("out_of_range")
    whole, cents = speed.split(".")
    return BoatData(lon_e7, lat_e7, int(whole) * 100 + int(cents), int(heading), imu, status)
