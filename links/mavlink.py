"""One MAVLink endpoint per vessel: an ArduPilot Rover in boat frame, as GCSs see it.

notes/mavlink.md lists what QGroundControl, MAVProxy and MAVSDK need; this module serves it:
heartbeat, modes, AUTOPILOT_VERSION, parameters, the mission protocol (missions, fences and
rally points), commands with acknowledgements, telemetry streams at requested rates,
HOME_POSITION, FENCE_STATUS, STATUSTEXT on events, RADIO_STATUS (as a radio component),
UNSUPPORTED for what it does not serve, MAVLink 2 signing, and a .tlog.

The endpoint does no I/O and knows nothing of the world: `receive(conn, data, t)` takes bytes
from one connection (a UDP peer, a TCP client), `tick(t)` emits what is due, and everything
goes out through `send(bytes, conn)`: answers to the connection the request came on, the rest
to all of the vessel's connections. What the vehicle is and does comes from a `Vehicle`
(links.vehicle: modes, and missions run by links.mission, fences by links.fence;
fleet.apps.vehicles: a vessel on the world's autopilot; links.bridge: a Rescuerunner driven over
the Arduino link).
"""

from __future__ import annotations

import hashlib
import math
import os
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from typing import BinaryIO, Protocol

os.environ.setdefault("MAVLINK20", "1")  # before pymavlink: signing needs MAVLink 2
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from links.commands import ACCEPTED, DENIED, FAILED, UNSUPPORTED, Outcome
from links.fence import FENCE_COMMANDS, RALLY_COMMANDS
from links.geodesy import on_globe
from links.mavlink_checks import GUIDED_ITEM, refusal
from links.mission import NAV_COMMANDS, Item

M = mavlink
COMPONENT = 1  # MAV_COMP_ID_AUTOPILOT1: GCSs make vehicles of compid 1 only
RADIO_COMPONENT = 68  # MAV_COMP_ID_TELEMETRY_RADIO: RADIO_STATUS comes from here
VERSION = (4, 5, 0)  # reported as flight_sw_version, the ArduPilot Rover release mirrored
MISSION_RETRY_S = 1.0
MISSION_TRIES = 5
COMMAND_TIMEOUT_S = 10.0  # a command the boat has not confirmed by then is acked FAILED
STATUSTEXT_LEN = 50


class Mode(IntEnum):
    """ArduPilot Rover's custom_mode numbers."""

    MANUAL = 0
    ACRO = 1
    STEERING = 3
    HOLD = 4
    LOITER = 5
    FOLLOW = 6
    SIMPLE = 7
    AUTO = 10
    RTL = 11
    SMART_RTL = 12
    GUIDED = 15
    INITIALISING = 16


SERVED_MODES = frozenset(set(Mode) - {Mode.INITIALISING})
MANUAL_MODES = frozenset({Mode.MANUAL, Mode.STEERING})  # the sticks drive the actuators
STICK_MODES = MANUAL_MODES | {Mode.ACRO, Mode.SIMPLE}  # MANUAL_CONTROL is taken


@dataclass
class Telemetry:
    """The vehicle as the endpoint reports it (for a bridged boat: what came over the link)."""

    lat_deg: float = 0.0
    lon_deg: float = 0.0
    vn_mps: float = 0.0
    ve_mps: float = 0.0
    heading_deg: float = 0.0
    yaw_rate_rad_s: float = 0.0
    throttle_pct: float = 0.0
    steering: float = 0.0  # -1 .. 1 of the handlebar's range, + = starboard
    armed: bool = False
    mode: Mode = Mode.HOLD
    home: tuple[float, float] = (0.0, 0.0)
    mission_seq: int = 0  # the mission item being run, or to run when AUTO resumes it
    mission_state: int = M.MISSION_STATE_NO_MISSION
    fence_present: bool = False  # a fence is uploaded, or FENCE_TYPE has its circle
    fence_enabled: bool = False
    fence_breached: bool = False
    fence_breaches: int = 0
    fence_breach_t: float = 0.0  # s, simulated: the last breach
    wp_dist_m: float = 0.0
    target_bearing_deg: float = 0.0
    xtrack_m: float = 0.0
    position_valid: bool = True
    failsafe: bool = False
    # Link quality (bridged boats): 0..254, 255 unknown; errors = datagrams lost.
    link: bool = False  # a radio link is behind this vehicle: RADIO_STATUS is sent
    rssi: int = 255
    remrssi: int = 255
    noise: int = 255
    rx_errors: int = 0
    fixed: int = 0


class Vehicle(Protocol):
    def telemetry(self) -> Telemetry: ...
    def arm(self, armed: bool) -> Outcome: ...
    def set_mode(self, mode: Mode) -> Outcome: ...
    items: list[Item]  # the mission (links.mission); item 0 is home
    fence_items: list[Item]  # mission type 1 (links.fence)
    rally_items: list[Item]  # mission type 2
    def set_fence(self, items: list[Item]) -> str | None: ...  # why it is refused, or None
    def set_rally(self, items: list[Item]) -> None: ...
    def set_mission(self, items: list[Item]) -> None: ...
    def set_current(self, seq: int) -> bool: ...  # the mission goes on from item seq
    def goto(self, lat_deg: float, lon_deg: float) -> Outcome: ...
    def set_speed(self, speed_mps: float) -> bool: ...
    def set_home(self, lat_deg: float, lon_deg: float) -> None: ...
    def sticks(self, steering: float, throttle: float) -> None: ...
    def set_param(self, name: str, value: float) -> bool: ...
    def gcs_lost(self, action: int) -> None: ...  # FS_ACTION: 0 none, 1 RTL, 2 hold
    def has_mission(self) -> bool: ...  # something to drive to in it
    def step(self, t: float) -> None: ...  # modes confirmed, the mission run, arrivals
    def take_events(self) -> list[tuple[str, int]]: ...  # (STATUSTEXT, item reached or -1)


# -- parameters -----------------------------------------------------------------------------
INT8, INT16, REAL32 = M.MAV_PARAM_TYPE_INT8, M.MAV_PARAM_TYPE_INT16, M.MAV_PARAM_TYPE_REAL32


@dataclass(frozen=True)
class Param:
    name: str
    kind: int  # MAV_PARAM_TYPE
    low: float
    high: float
    doc: str
    writable: bool = True


PARAMS = (
    Param("SYSID_THISMAV", INT16, 1, 254, "this vessel's sysid (set in the scenario)", False),
    Param("SYSID_MYGCS", INT16, 1, 255, "the GCS's sysid"),
    Param("FRAME_CLASS", INT8, 2, 2, "2: boat", False),
    Param("WP_RADIUS", REAL32, 0.5, 100, "m: radius of acceptance r_a (Eq. 3.2)"),
    Param("WP_SPEED", REAL32, 0.5, 20, "m/s: v_max of the speed profile in AUTO, FOLLOW"),
    Param("LOIT_RADIUS", REAL32, 0, 200, "m: LOITER's circle, and GUIDED's and RTL's at the end"),
    Param("ACRO_TURN_RATE", REAL32, 1, 360, "deg/s: ACRO's turn rate at full steering stick"),
    Param("SRTL_ACCURACY", REAL32, 0, 50, "m: SMART_RTL's path keeps points this far apart"),
    Param("SRTL_POINTS", INT16, 10, 1000, "SMART_RTL's path: at most this many points"),
    Param("CRUISE_SPEED", REAL32, 0.5, 20, "m/s: v_max in GUIDED and RTL"),
    Param("FS_ACTION", INT8, 0, 2, "GCS failsafe action: 0 none, 1 RTL, 2 hold"),
    Param("FS_TIMEOUT", REAL32, 1, 100, "s: GCS heartbeat silence before FS_ACTION"),
    Param("FS_GCS_ENABLE", INT8, 0, 1, "1: the GCS failsafe is armed"),
    Param("FENCE_ENABLE", INT8, 0, 1, "1: the fence is checked"),
    Param("FENCE_TYPE", INT8, 0, 15, "bits: 2 the circle of FENCE_RADIUS about home, 4 the "
          "uploaded zones (altitude bits 1, 8: no meaning on water)"),
    Param("FENCE_ACTION", INT8, 0, 4, "on a breach: 0 report, 1 RTL, 2 HOLD, 3 and 4 as 1, 2"),
    Param("FENCE_RADIUS", REAL32, 30, 10000, "m: the circle fence about home"),
    Param("FENCE_MARGIN", REAL32, 1, 10, "m: kept, for ArduPilot's avoidance (not modelled)"),
    Param("RALLY_LIMIT_KM", REAL32, 0, 1000, "km: a nearest rally point farther: RTL goes home "
          "(0: no limit)"),
    Param("RALLY_INCL_HOME", INT8, 0, 1, "1: RTL goes home when home is nearer than a rally point"),
    Param("FOLL_ENABLE", INT8, 0, 1, "1: FOLLOW mode may be entered"),
    Param("FOLL_SYSID", INT16, 0, 254, "sysid of the vessel FOLLOW follows (0: none)"),
    Param("FOLL_DIST_MAX", REAL32, 1, 10000, "m: farther than this, FOLLOW is refused"),
    Param("FOLL_OFS_X", REAL32, -500, 500, "m: station ahead (+) of the lead, along its bow"),
    Param("FOLL_OFS_Y", REAL32, -500, 500, "m: station to starboard (+) of the lead"),
    Param("FOLL_OFS_TYPE", INT8, 1, 1, "1: offsets relative to the lead's heading"),
    Param("ATC_STR_RAT_P", REAL32, 0, 100, "heading PID K_p (Eq. 3.30; both schedule sets)"),
    Param("ATC_STR_RAT_I", REAL32, 0, 100, "heading PID K_i (Eq. 3.31)"),
    Param("ATC_STR_RAT_D", REAL32, -100, 100, "heading PID K_d (Eq. 3.32)"),
    Param("ATC_SPEED_P", REAL32, 0, 1000, "speed PI K_p, % throttle per m/s"),
    Param("ATC_SPEED_I", REAL32, 0, 1000, "speed PI K_i"),
    Param("THS_VMIN", REAL32, 0, 20, "m/s: v_min of the Gaussian speed profile (Eq. 3.12)"),
    Param("THS_SIGMA", REAL32, 0.05, 10, "rad: sigma of the Gaussian speed profile"),
    Param("THS_MISSED_K", REAL32, 0, 100, "k of the missed-waypoint timeout (Eq. 3.4); 0 off"),
    Param("THS_REF_OMEGA", REAL32, 0.01, 10, "rad/s: heading reference model bandwidth"),
    Param("THS_REF_ZETA", REAL32, 0.1, 2, "heading reference model damping"),
)
PARAM_INDEX = {p.name: k for k, p in enumerate(PARAMS)}

# -- telemetry streams ------------------------------------------------------------------------
DEFAULT_RATES_HZ = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0, M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 5.0, M.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0, M.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0, M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 2.0,
    M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 2.0, M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0, M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    M.MAVLINK_MSG_ID_RADIO_STATUS: 1.0, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 0.0,
}
# REQUEST_DATA_STREAM's groups (MAV_DATA_STREAM), as ArduPilot fills them.
STREAM_GROUPS = {
    M.MAV_DATA_STREAM_RAW_SENSORS: (M.MAVLINK_MSG_ID_GPS_RAW_INT,),
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_GPS_RAW_INT,
                                        M.MAVLINK_MSG_ID_MISSION_CURRENT,
                                        M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT),
    M.MAV_DATA_STREAM_RC_CHANNELS: (M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE,),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_BATTERY_STATUS,
                               M.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
                               M.MAVLINK_MSG_ID_SYSTEM_TIME),
}
# SYS_STATUS sensor bits: gyro, accel, mag, GPS, RC, prearm checks.
SENSORS = 1 | 2 | 4 | 32 | 0x10000 | 0x10000000
# ArduPilot sets the geofence's health bit unless a fence is breached, present or not: GCSs
# read its absence as a breach (MAVProxy says "fence breach").
FENCE_BIT = M.MAV_SYS_STATUS_GEOFENCE
GLOBAL_FRAMES = frozenset({M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                           M.MAV_FRAME_GLOBAL_INT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                           M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT})
FTP_NAK, FTP_FILE_NOT_FOUND = 129, 10


def passphrase_key(passphrase: str) -> bytes:
    """The 32-byte signing key of a passphrase, as MAVProxy's `signing key` makes it."""
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def signing_timestamp(unix_s: float) -> int:
    """MAVLink 2 signing time: 10 us units since 2015-01-01 00:00 UTC."""
    return int((unix_s - 1420070400) * 100_000)


class _Collector:
    """The file pymavlink's encoder writes to: collects the bytes of one message."""

    def __init__(self):
        self.buf = bytearray()

    def write(self, b: bytes) -> None:
        self.buf += b


@dataclass
class Counters:
    received: int = 0
    malformed: int = 0  # bad CRC, junk, truncated
    foreign: int = 0  # addressed to another sysid
    rejected_signature: int = 0  # unsigned or wrongly signed with a key configured
    refused: int = 0  # well-formed, but a field no handler may act on (links.mavlink_checks)
    handler_errors: int = 0  # a handler that raised on a message: that message lost, no more
    tick_errors: int = 0  # a tick that raised: its streams lost for that tick, no more
    sent: int = 0


@dataclass
class _Upload:
    """A mission upload under way: from whom, on which connection, how far."""

    count: int
    sender: tuple[int, int]
    conn: object
    mission_type: int = M.MAV_MISSION_TYPE_MISSION
    items: list = field(default_factory=list)
    asked_t: float = 0.0
    tries: int = 0


@dataclass
class _PendingAck:
    command: int
    outcome: Outcome
    target: tuple[int, int]  # the sender's sysid, compid
    deadline_t: float
    conn: object  # the connection it came on: the answer goes back there


class Endpoint:
    """One vessel's MAVLink vehicle. send(bytes, conn) goes to connection conn, or to all of
    its connections when conn is None: answers (COMMAND_ACK, the mission protocol, MAVFTP) go
    back on the connection their request came on, as ArduPilot answers on its channel."""

    def __init__(self, sysid: int, vehicle: Vehicle, send: Callable[[bytes, object], None],
                 params: dict[str, float], key: bytes | None = None,
                 tlog: BinaryIO | None = None, clock: Callable[[], float] = time.time):
        self.sysid, self.vehicle, self._send = sysid, vehicle, send
        self.key, self.tlog, self.clock = key, tlog, clock
        self.counters = Counters()
        self.values = {p.name: float(params.get(p.name, p.low)) for p in PARAMS}
        self.values["SYSID_THISMAV"] = float(sysid)
        self._out = _Collector()
        self.mav = self._encoder(COMPONENT)
        self.radio = self._encoder(RADIO_COMPONENT)
        self.parsers: dict[object, M.MAVLink] = {}
        self.intervals = {m: (1.0 / hz if hz > 0 else None) for m, hz in DEFAULT_RATES_HZ.items()}
        self.next_due = dict.fromkeys(self.intervals, 0.0)
        self.conn = None  # the connection of the message being handled
        self.upload: _Upload | None = None
        self.pending: list[_PendingAck] = []
        self.param_queue: list[int] = []  # indices of a PARAM_REQUEST_LIST still to stream
        self.last_gcs_heartbeat_t: float | None = None
        self.gcs_failsafe = False
        self.t = 0.0
        self.last_mode_armed: tuple[Mode, bool] | None = None
        # on_problem(kind, what, detail): a refused message or a handler's fault, told once
        # per kind and message type (fleet serve logs it as an event and on the console)
        self.on_problem: Callable[[str, str, str], None] = lambda kind, what, detail: None
        self.problems_seen: set[tuple[str, str]] = set()

    def _encoder(self, compid: int) -> M.MAVLink:
        mav = M.MAVLink(self._out, srcSystem=self.sysid, srcComponent=compid)
        if self.key is not None:
            mav.signing.secret_key = self.key
            mav.signing.sign_outgoing = True
            mav.signing.link_id = compid & 0xFF
            mav.signing.timestamp = signing_timestamp(self.clock())
        return mav

    # -- output ---------------------------------------------------------------------------
    def emit(self, msg, radio: bool = False, conn=None) -> None:
        """msg to connection conn, or to all of them."""
        mav = self.radio if radio else self.mav
        self._out.buf.clear()
        mav.send(msg)
        data = bytes(self._out.buf)
        self.counters.sent += 1
        self._log(data)
        self._send(data, conn)

    def reply(self, msg) -> None:
        """msg to the connection the message being handled came on."""
        self.emit(msg, conn=self.conn)

    def _log(self, data: bytes) -> None:
        if self.tlog is not None:  # .tlog: 8-byte big-endian microseconds, then the packet
            self.tlog.write(struct.pack(">Q", int(self.clock() * 1e6)) + data)

    def statustext(self, text: str, severity: int = M.MAV_SEVERITY_INFO) -> None:
        self.emit(M.MAVLink_statustext_message(severity, text[:STATUSTEXT_LEN].encode()))

    # -- input ----------------------------------------------------------------------------
    def _parser(self, conn) -> M.MAVLink:
        p = self.parsers.get(conn)
        if p is None:
            p = M.MAVLink(None, srcSystem=self.sysid, srcComponent=COMPONENT)
            p.robust_parsing = True
            if self.key is not None:
                p.signing.secret_key = self.key
                # ArduPilot lets only RADIO_STATUS through unsigned.
                p.signing.allow_unsigned_callback = \
                    lambda _mav, msg_id: msg_id == M.MAVLINK_MSG_ID_RADIO_STATUS
            self.parsers[conn] = p
        return p

    def forget(self, conn) -> None:
        self.parsers.pop(conn, None)

    def receive(self, conn, data: bytes, t: float) -> None:
        """Bytes from one connection (UDP datagram or TCP chunk)."""
        self.t, self.conn = t, conn
        p = self._parser(conn)
        before = (p.signing.reject_count, p.signing.badsig_count) if self.key else (0, 0)
        try:
            msgs = p.parse_buffer(data) or []
        except (M.MAVError, struct.error, ValueError, IndexError):
            self.counters.malformed += 1
            return
        if self.key is not None:
            self.counters.rejected_signature += (p.signing.reject_count - before[0]
                                                 + p.signing.badsig_count - before[1])
        for msg in msgs:
            if msg.get_type() == "BAD_DATA":
                if not (self.key is not None and "signature" in str(getattr(msg, "reason", ""))):
                    self.counters.malformed += 1
                continue
            self.counters.received += 1
            if self.tlog is not None:
                self._log(msg.get_msgbuf())
            try:
                self._dispatch(msg)
            except Exception as exc:  # a handler's fault costs its message, never the fleet
                self.counters.handler_errors += 1
                self._problem("mavlink_handler_error", msg.get_type(),
                              f"{type(exc).__name__}: {exc}")

    def _problem(self, kind: str, what: str, detail: str) -> None:
        """on_problem(kind, what, detail) the first time kind befalls what (a message type,
        "tick"): a flood of one bad message is one line."""
        if (kind, what) not in self.problems_seen:
            self.problems_seen.add((kind, what))
            self.on_problem(kind, what, detail)

    def _for_me(self, msg) -> bool:
        target = getattr(msg, "target_system", None)
        if target is None or target in (0, self.sysid):
            comp = getattr(msg, "target_component", 0)
            if comp in (0, COMPONENT):
                return True
        self.counters.foreign += 1
        return False

    def _dispatch(self, msg) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == M.MAV_TYPE_GCS:
                self.last_gcs_heartbeat_t = self.t
                if self.gcs_failsafe:
                    self.gcs_failsafe = False
                    self.statustext("GCS failsafe cleared")
            return
        if not self._for_me(msg):
            return
        handler = getattr(self, "_on_" + kind.lower(), None)
        if handler is None:
            return
        why = refusal(msg)
        if why is not None:
            self.counters.refused += 1
            self._problem("mavlink_refused", kind, why)
            self._refuse(msg)
            return
        handler(msg)

    def _refuse(self, msg) -> None:
        """The protocol's answer to a refused message, where it has one."""
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.get_type()
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._ack(msg.command, DENIED, sender, self.conn)
        elif kind in ("MISSION_ITEM", "MISSION_ITEM_INT"):
            self._mission_ack(sender, M.MAV_MISSION_INVALID, msg.mission_type)

    # -- commands -------------------------------------------------------------------------
    def _ack(self, command: int, result: int, target: tuple[int, int], conn) -> None:
        self.emit(M.MAVLink_command_ack_message(command, result, 0, 0, target[0], target[1]),
                  conn=conn)

    def _on_command_long(self, msg) -> None:
        self._command(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4,
                                    msg.param5, msg.param6, msg.param7),
                      (msg.get_srcSystem(), msg.get_srcComponent()), None)

    def _on_command_int(self, msg) -> None:
        self._command(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4,
                                    msg.x, msg.y, msg.z),
                      (msg.get_srcSystem(), msg.get_srcComponent()), msg.frame)

    def _command(self, cmd: int, p: tuple, sender: tuple[int, int], frame: int | None) -> None:
        if any(a.command == cmd and a.target == sender for a in self.pending):
            return  # a GCS's retry of a command the boat has yet to confirm: one answer comes
        v = self.vehicle
        outcome: Outcome | int
        if cmd == M.MAV_CMD_COMPONENT_ARM_DISARM:
            outcome = v.arm(p[0] > 0.5)
        elif cmd == M.MAV_CMD_DO_SET_MODE:
            outcome = self._mode(int(p[1])) if int(p[0]) & 1 else DENIED
        elif cmd == M.MAV_CMD_MISSION_START:
            outcome = self._mode(Mode.AUTO)
        elif cmd == M.MAV_CMD_DO_SET_MISSION_CURRENT:  # as ArduPilot: FAILED past the end
            outcome = ACCEPTED if self._set_current(int(p[0])) else FAILED
        elif cmd == M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            outcome = v.set_mode(Mode.RTL)
        elif cmd == M.MAV_CMD_DO_CHANGE_SPEED:
            outcome = ACCEPTED if v.set_speed(p[1]) else DENIED
        elif cmd == M.MAV_CMD_DO_REPOSITION:
            lat, lon = (p[4] / 1e7, p[5] / 1e7) if frame is not None else (p[4], p[5])
            outcome = v.goto(lat, lon) if on_globe(lat, lon) else DENIED
        elif cmd == M.MAV_CMD_DO_SET_HOME:
            t = v.telemetry()
            lat, lon = (t.lat_deg, t.lon_deg) if p[0] > 0.5 else \
                ((p[4] / 1e7, p[5] / 1e7) if frame is not None else (p[4], p[5]))
            if on_globe(lat, lon):
                v.set_home(lat, lon)
                self._home_position()  # unasked, as ArduPilot tells its GCSs of a new home
                outcome = ACCEPTED
            else:
                outcome = DENIED
        elif cmd == M.MAV_CMD_GET_HOME_POSITION:
            self._home_position()
            outcome = ACCEPTED
        elif cmd == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            outcome = self._set_interval(int(p[0]), p[1])
        elif cmd == M.MAV_CMD_REQUEST_MESSAGE:
            outcome = ACCEPTED if self._send_once(int(p[0])) else UNSUPPORTED
        elif cmd == M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._send_once(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            outcome = ACCEPTED
        else:
            outcome = UNSUPPORTED
        self._resolve(cmd, outcome, sender)

    def _resolve(self, cmd: int, outcome: Outcome | int, sender: tuple[int, int]) -> None:
        if isinstance(outcome, int):
            self._ack(cmd, outcome, sender, self.conn)
        elif outcome.result is not None:
            self._ack(cmd, outcome.result, sender, self.conn)
        else:  # the boat has not confirmed yet: ack when it does (tick)
            self.pending.append(_PendingAck(cmd, outcome, sender, self.t + COMMAND_TIMEOUT_S,
                                            self.conn))

    def _mode(self, mode: int) -> Outcome | int:
        try:
            m = Mode(mode)
        except ValueError:
            return DENIED
        if m not in SERVED_MODES:
            return UNSUPPORTED
        if m == Mode.AUTO and not self.vehicle.has_mission():
            return DENIED
        if m == Mode.FOLLOW and not (self.values["FOLL_ENABLE"] and self.values["FOLL_SYSID"]):
            return DENIED
        return self.vehicle.set_mode(m)

    def _on_set_mode(self, msg) -> None:
        outcome = self._mode(msg.custom_mode) if msg.base_mode & 1 else DENIED
        self._resolve(M.MAVLINK_MSG_ID_SET_MODE, outcome,
                      (msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_set_position_target_global_int(self, msg) -> None:
        if self.vehicle.telemetry().mode != Mode.GUIDED:
            return
        lat, lon = msg.lat_int / 1e7, msg.lon_int / 1e7
        if on_globe(lat, lon):
            self.vehicle.goto(lat, lon)
            self.emit(M.MAVLink_position_target_global_int_message(
                int(self.t * 1000) & 0xFFFFFFFF, msg.coordinate_frame, msg.type_mask,
                msg.lat_int, msg.lon_int, msg.alt, 0, 0, 0, 0, 0, 0, 0, 0))

    def _on_manual_control(self, msg) -> None:
        """y: steering, z: throttle, both -1000..1000 (a Rover's, as QGC's joystick sends)."""
        if self.vehicle.telemetry().mode not in STICK_MODES:
            return
        steer = 0.0 if msg.y == 32767 else max(-1.0, min(1.0, msg.y / 1000.0))
        throttle = 0.0 if msg.z == 32767 else max(-1.0, min(1.0, msg.z / 1000.0))
        self.vehicle.sticks(steer, throttle)

    def _on_rc_channels_override(self, msg) -> None:
        if self.vehicle.telemetry().mode not in STICK_MODES:
            return
        def pwm(v):  # 0 and 65535 release the channel
            return 0.0 if v in (0, 65535) else max(-1.0, min(1.0, (v - 1500) / 500.0))
        self.vehicle.sticks(pwm(msg.chan1_raw), pwm(msg.chan3_raw))

    def _on_file_transfer_protocol(self, msg) -> None:
        """MAVFTP: no files here (NAK, file not found): QGC falls back to the parameter list."""
        req = bytes(msg.payload)
        seq = struct.unpack_from("<H", req)[0] if len(req) >= 2 else 0
        nak = struct.pack("<HBBBBBBI", (seq + 1) & 0xFFFF, req[2] if len(req) > 2 else 0,
                          FTP_NAK, 1, req[3] if len(req) > 3 else 0, 0, 0, 0)
        payload = list(nak + bytes([FTP_FILE_NOT_FOUND])) + [0] * (251 - len(nak) - 1)
        self.reply(M.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(),
                                                            msg.get_srcComponent(), payload))

    # -- parameters -----------------------------------------------------------------------
    def _param_value(self, k: int) -> None:
        p = PARAMS[k]
        self.emit(M.MAVLink_param_value_message(p.name.encode(), self.values[p.name], p.kind,
                                                len(PARAMS), k))

    def _on_param_request_list(self, msg) -> None:
        self.param_queue = list(range(len(PARAMS)))

    def _on_param_request_read(self, msg) -> None:
        name = _text(msg.param_id)
        k = msg.param_index if msg.param_index >= 0 else PARAM_INDEX.get(name, -1)
        if 0 <= k < len(PARAMS):
            self._param_value(k)

    def _on_param_set(self, msg) -> None:
        k = PARAM_INDEX.get(_text(msg.param_id))
        if k is None:
            return  # unknown: no answer, as ArduPilot
        p = PARAMS[k]
        value = float(msg.param_value)
        if p.kind != REAL32:
            value = float(round(value))
        if p.writable and math.isfinite(value) and p.low <= value <= p.high \
                and self.vehicle.set_param(p.name, value):
            self.values[p.name] = value
        self._param_value(k)  # the new value, or the old one: that is the answer

    # -- missions -----------------------------------------------------------------------
    # The mission is the vehicle's (links.mission runs it); item 0 is home, as ArduPilot's.
    def _reached(self, seq: int) -> None:
        """Item seq done (links.mission says when, as ArduPilot does)."""
        if 0 < seq < len(self.vehicle.items):
            self.emit(M.MAVLink_mission_item_reached_message(seq))

    def _items(self, mission_type: int) -> list[Item] | None:
        """The vehicle's items of a mission type (None: a type not served)."""
        v = self.vehicle
        return {M.MAV_MISSION_TYPE_MISSION: v.items, M.MAV_MISSION_TYPE_FENCE: v.fence_items,
                M.MAV_MISSION_TYPE_RALLY: v.rally_items}.get(mission_type)

    def _adopt(self, mission_type: int, items: list[Item]) -> str | None:
        """Items of a mission type for the vehicle; why they are refused, if they are."""
        if mission_type == M.MAV_MISSION_TYPE_FENCE:
            return self.vehicle.set_fence(items)
        if mission_type == M.MAV_MISSION_TYPE_RALLY:
            self.vehicle.set_rally(items)
        else:
            self.vehicle.set_mission(items)
        return None

    def _on_mission_count(self, msg) -> None:
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        if self._items(msg.mission_type) is None:
            self._mission_ack(sender, M.MAV_MISSION_UNSUPPORTED, msg.mission_type)
            return
        if msg.count == 0:
            self._adopt(msg.mission_type, [])
            self._mission_ack(sender, M.MAV_MISSION_ACCEPTED, msg.mission_type)
            return
        self.upload = _Upload(msg.count, sender, self.conn, msg.mission_type)
        self._request_item()

    def _request_item(self) -> None:
        up = self.upload
        up.asked_t, up.tries = self.t, up.tries + 1
        self.emit(M.MAVLink_mission_request_int_message(up.sender[0], up.sender[1],
                                                        len(up.items), up.mission_type),
                  conn=up.conn)

    def _on_mission_item_int(self, msg) -> None:
        self._item(msg, msg.x / 1e7, msg.y / 1e7)

    def _on_mission_item(self, msg) -> None:
        self._item(msg, msg.x, msg.y)

    def _item(self, msg, lat: float, lon: float) -> None:
        up = self.upload
        sender = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.mission_type
        if up is None:
            if msg.current == GUIDED_ITEM and kind == M.MAV_MISSION_TYPE_MISSION:
                self.vehicle.goto(lat, lon)  # a guided go-to (its point checked: refusal)
                self._mission_ack(sender, M.MAV_MISSION_ACCEPTED)
            return
        if kind != up.mission_type or msg.seq != len(up.items):  # a duplicate or out of
            self._mission_ack(sender, M.MAV_MISSION_INVALID_SEQUENCE, kind)  # order: refused,
            return  # as ArduPilot does; the upload goes on (the item is asked for again)
        if msg.command not in M.enums["MAV_CMD"]:  # a command no autopilot knows: the upload
            self._mission_ack(sender, M.MAV_MISSION_UNSUPPORTED, kind)  # refused, as ArduPilot
            self.upload = None
            return
        item = Item(msg.command, msg.frame, (msg.param1, msg.param2, msg.param3, msg.param4),
                    lat, lon, msg.z)
        if ((msg.seq > 0 or kind != M.MAV_MISSION_TYPE_MISSION) and not _placed(item)) or \
                (kind == M.MAV_MISSION_TYPE_RALLY and item.command not in RALLY_COMMANDS):
            self._mission_ack(sender, M.MAV_MISSION_INVALID, kind)  # a point off the globe
            self.upload = None
            return
        up.items.append(item)
        up.tries = 0
        if len(up.items) < up.count:
            self._request_item()
            return
        self.upload = None
        refused = self._adopt(kind, up.items)
        if refused:
            self.statustext(refused, M.MAV_SEVERITY_WARNING)
        self._mission_ack(sender, M.MAV_MISSION_INVALID if refused else M.MAV_MISSION_ACCEPTED,
                          kind)

    def _mission_ack(self, sender, result: int, mission_type: int = 0) -> None:
        self.reply(M.MAVLink_mission_ack_message(sender[0], sender[1], result, mission_type))

    def _on_mission_request_list(self, msg) -> None:
        count = len(self._items(msg.mission_type) or [])
        self.reply(M.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                   count, msg.mission_type))

    def _on_mission_request_int(self, msg) -> None:
        self._send_item(msg, legacy=False)

    def _on_mission_request(self, msg) -> None:
        self._send_item(msg, legacy=True)

    def _send_item(self, msg, legacy: bool) -> None:
        """The item a MISSION_REQUEST_INT asked for as a MISSION_ITEM_INT; a legacy
        MISSION_REQUEST's as a MISSION_ITEM (degrees in floats), as ArduPilot answers."""
        items = self._items(msg.mission_type) or []
        if msg.seq >= len(items):
            self._mission_ack((msg.get_srcSystem(), msg.get_srcComponent()),
                              M.MAV_MISSION_INVALID_SEQUENCE, msg.mission_type)
            return
        t = self.vehicle.telemetry()
        it = items[msg.seq]
        mission = msg.mission_type == M.MAV_MISSION_TYPE_MISSION
        lat, lon = t.home if msg.seq == 0 and mission else (it.lat_deg, it.lon_deg)
        kind, x, y = (M.MAVLink_mission_item_message, lat, lon) if legacy else \
            (M.MAVLink_mission_item_int_message, round(lat * 1e7), round(lon * 1e7))
        self.reply(kind(msg.get_srcSystem(), msg.get_srcComponent(), msg.seq, it.frame,
                        it.command, int(mission and msg.seq == t.mission_seq), 1, *it.params,
                        x, y, it.alt_m, msg.mission_type))

    def _on_mission_clear_all(self, msg) -> None:
        for kind in (M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_FENCE,
                     M.MAV_MISSION_TYPE_RALLY):
            if msg.mission_type in (kind, M.MAV_MISSION_TYPE_ALL):
                self._adopt(kind, [])
        self._mission_ack((msg.get_srcSystem(), msg.get_srcComponent()), M.MAV_MISSION_ACCEPTED,
                          msg.mission_type)

    def _on_mission_set_current(self, msg) -> None:
        self._set_current(msg.seq)

    def _set_current(self, seq: int) -> bool:
        """The mission goes on from item seq; MISSION_CURRENT tells."""
        if not self.vehicle.set_current(seq):
            return False
        self._mission_current()
        return True

    # -- streams --------------------------------------------------------------------------
    def _on_request_data_stream(self, msg) -> None:
        groups = STREAM_GROUPS.values() if msg.req_stream_id == M.MAV_DATA_STREAM_ALL else \
            [STREAM_GROUPS.get(msg.req_stream_id, ())]
        for group in groups:
            for m in group:
                hz = msg.req_message_rate if msg.start_stop else 0
                self.intervals[m] = 1.0 / hz if hz > 0 else None
                self.next_due[m] = self.t

    def _set_interval(self, msg_id: int, interval_us: float) -> int:
        if not math.isfinite(interval_us):
            return DENIED
        if msg_id not in self.intervals and msg_id not in (M.MAVLINK_MSG_ID_HOME_POSITION,):
            return UNSUPPORTED
        if interval_us == 0:  # default rate
            hz = DEFAULT_RATES_HZ.get(msg_id, 0.0)
            self.intervals[msg_id] = 1.0 / hz if hz > 0 else None
        elif interval_us < 0:
            self.intervals[msg_id] = None
        else:
            self.intervals[msg_id] = max(interval_us / 1e6, 0.01)
        self.next_due[msg_id] = self.t
        return ACCEPTED

    def _send_once(self, msg_id: int) -> bool:
        if msg_id == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                    | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                    | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
            major, minor, patch = VERSION
            self.emit(M.MAVLink_autopilot_version_message(
                caps, major << 24 | minor << 16 | patch << 8 | 255, 0, 0, 0,
                [0] * 8, [0] * 8, [0] * 8, 0, 0, self.sysid))
            return True
        if msg_id == M.MAVLINK_MSG_ID_HOME_POSITION:
            self._home_position()
            return True
        if msg_id == M.MAVLINK_MSG_ID_FENCE_STATUS:
            self._fence_status(self.vehicle.telemetry())
            return True
        if msg_id in DEFAULT_RATES_HZ:
            self._stream(msg_id, self.vehicle.telemetry())
            return True
        return False

    def _home_position(self) -> None:
        lat, lon = self.vehicle.telemetry().home
        self.emit(M.MAVLink_home_position_message(round(lat * 1e7), round(lon * 1e7), 0, 0, 0, 0,
                                                  [1.0, 0.0, 0.0, 0.0], 0, 0, 0))

    def _mission_current(self) -> None:
        t = self.vehicle.telemetry()
        self.emit(M.MAVLink_mission_current_message(t.mission_seq, len(self.vehicle.items),
                                                    t.mission_state, 0))

    def _stream(self, msg_id: int, t: Telemetry) -> None:
        ms = int(self.t * 1000) & 0xFFFFFFFF
        lat, lon = round(t.lat_deg * 1e7), round(t.lon_deg * 1e7)
        sog = math.hypot(t.vn_mps, t.ve_mps)
        hdg = t.heading_deg % 360.0
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            self._heartbeat(t)
        elif msg_id == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            self.emit(M.MAVLink_global_position_int_message(
                ms, lat, lon, 0, 0, round(t.vn_mps * 100), round(t.ve_mps * 100), 0,
                round(hdg * 100) % 36000))
        elif msg_id == M.MAVLINK_MSG_ID_ATTITUDE:
            yaw = math.radians(hdg if hdg <= 180 else hdg - 360)
            self.emit(M.MAVLink_attitude_message(ms, 0.0, 0.0, yaw, 0.0, 0.0, t.yaw_rate_rad_s))
        elif msg_id == M.MAVLINK_MSG_ID_VFR_HUD:
            self.emit(M.MAVLink_vfr_hud_message(sog, sog, round(hdg) % 360,
                                                round(t.throttle_pct), 0.0, 0.0))
        elif msg_id == M.MAVLINK_MSG_ID_SYS_STATUS:
            present = SENSORS | (FENCE_BIT if t.fence_present else 0)
            enabled = SENSORS | (FENCE_BIT if t.fence_enabled else 0)
            health = (SENSORS & ~(32 if not t.position_valid else 0)) | \
                (0 if t.fence_breached else FENCE_BIT)
            self.emit(M.MAVLink_sys_status_message(present, enabled, health, 100, 12600, 100,
                                                   90, 0, t.rx_errors & 0xFFFF, 0, 0, 0, 0))
            if t.fence_enabled:  # with SYS_STATUS while the fence is enabled, as ArduPilot
                self._fence_status(t)
        elif msg_id == M.MAVLINK_MSG_ID_GPS_RAW_INT:
            self.emit(M.MAVLink_gps_raw_int_message(
                int(self.t * 1e6), 3 if t.position_valid else 0, lat, lon, 0, 150, 200,
                round(sog * 100), round(hdg * 100) % 36000, 12))
        elif msg_id == M.MAVLINK_MSG_ID_MISSION_CURRENT:
            self._mission_current()
        elif msg_id == M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT:
            self.emit(M.MAVLink_nav_controller_output_message(
                0.0, 0.0, round(t.target_bearing_deg), round(t.target_bearing_deg),
                min(round(t.wp_dist_m), 65535), 0.0, 0.0, t.xtrack_m))
        elif msg_id == M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW:
            self.emit(M.MAVLink_servo_output_raw_message(
                int(self.t * 1e6) & 0xFFFFFFFF, 0, round(1500 + 500 * t.steering), 0,
                round(1000 + 10 * t.throttle_pct), 0, 0, 0, 0, 0))
        elif msg_id == M.MAVLINK_MSG_ID_BATTERY_STATUS:
            self.emit(M.MAVLink_battery_status_message(0, 0, 0, 32767, [12600] + [65535] * 9,
                                                       100, -1, -1, 90))
        elif msg_id == M.MAVLINK_MSG_ID_EKF_STATUS_REPORT:
            flags = 0x37F if t.position_valid else 0  # all good, not constant-position mode
            self.emit(M.MAVLink_ekf_status_report_message(flags, 0.1, 0.1, 0.1, 0.1, 0.0))
        elif msg_id == M.MAVLINK_MSG_ID_SYSTEM_TIME:
            self.emit(M.MAVLink_system_time_message(int(self.clock() * 1e6), ms))
        elif msg_id == M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            self.emit(M.MAVLink_extended_sys_state_message(0, M.MAV_LANDED_STATE_ON_GROUND))
        elif msg_id == M.MAVLINK_MSG_ID_RADIO_STATUS:
            if t.link:
                self.emit(M.MAVLink_radio_status_message(t.rssi, t.remrssi, 100, t.noise,
                                                         t.noise, t.rx_errors & 0xFFFF,
                                                         t.fixed & 0xFFFF), radio=True)

    def _fence_status(self, t: Telemetry) -> None:
        self.emit(M.MAVLink_fence_status_message(
            int(t.fence_breached), t.fence_breaches & 0xFFFF,
            M.FENCE_BREACH_BOUNDARY if t.fence_breaches else M.FENCE_BREACH_NONE,
            int(t.fence_breach_t * 1000) & 0xFFFFFFFF, M.FENCE_MITIGATE_UNKNOWN))

    def _heartbeat(self, t: Telemetry) -> None:
        base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if t.mode in STICK_MODES:
            base |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if t.mode in (Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.FOLLOW, Mode.LOITER,
                      Mode.SMART_RTL):
            base |= M.MAV_MODE_FLAG_GUIDED_ENABLED
        if t.armed:
            base |= M.MAV_MODE_FLAG_SAFETY_ARMED
        status = (M.MAV_STATE_CRITICAL if t.failsafe or self.gcs_failsafe else
                  M.MAV_STATE_ACTIVE if t.armed else M.MAV_STATE_STANDBY)
        self.emit(M.MAVLink_heartbeat_message(M.MAV_TYPE_SURFACE_BOAT,
                                              M.MAV_AUTOPILOT_ARDUPILOTMEGA, base, int(t.mode),
                                              status, 3))

    # -- time -----------------------------------------------------------------------------
    def tick(self, t: float) -> None:
        """Emit what is due at simulated time t; a fault in it costs this tick, never the
        fleet."""
        try:
            self._tick(t)
        except Exception as exc:
            self.counters.tick_errors += 1
            self._problem("mavlink_tick_error", "tick", f"{type(exc).__name__}: {exc}")

    def _tick(self, t: float) -> None:
        self.t = t
        tel = self.vehicle.telemetry()
        if (tel.mode, tel.armed) != self.last_mode_armed:  # GCSs read both from heartbeats
            self.last_mode_armed = (tel.mode, tel.armed)
            self._heartbeat(tel)
            self.next_due[M.MAVLINK_MSG_ID_HEARTBEAT] = t + 1.0
        for msg_id, interval in self.intervals.items():
            if interval is not None and t >= self.next_due[msg_id]:
                self.next_due[msg_id] = max(self.next_due[msg_id] + interval, t)
                self._stream(msg_id, tel)
        for _ in range(min(len(self.param_queue), 8)):  # a burst per tick, not a flood
            self._param_value(self.param_queue.pop(0))
        for p in list(self.pending):
            if p.outcome.result is not None or t >= p.deadline_t:
                self.pending.remove(p)
                self._ack(p.command, FAILED if p.outcome.result is None else p.outcome.result,
                          p.target, p.conn)
        if self.upload is not None and t - self.upload.asked_t >= MISSION_RETRY_S:
            if self.upload.tries >= MISSION_TRIES:
                up, self.upload = self.upload, None
                self.emit(M.MAVLink_mission_ack_message(
                    up.sender[0], up.sender[1], M.MAV_MISSION_OPERATION_CANCELLED,
                    up.mission_type), conn=up.conn)
            else:
                self._request_item()
        self.vehicle.step(t)
        for text, reached in self.vehicle.take_events():
            if text:
                self.statustext(text)
            self._reached(reached)
        self._gcs_failsafe(t)

    def _gcs_failsafe(self, t: float) -> None:
        if not self.values["FS_GCS_ENABLE"] or self.gcs_failsafe \
                or self.last_gcs_heartbeat_t is None:
            return
        if t - self.last_gcs_heartbeat_t > self.values["FS_TIMEOUT"]:
            self.gcs_failsafe = True
            self.statustext("GCS failsafe", M.MAV_SEVERITY_CRITICAL)
            self.vehicle.gcs_lost(int(self.values["FS_ACTION"]))


def _text(field) -> str:
    raw = field if isinstance(field, str) else field.decode("ascii", "replace")
    return raw.rstrip("\x00")


def _placed(it: Item) -> bool:
    """The point a mission item needs is on the globe, in a global frame (a loiter's 0, 0 is
    where the vessel is; RTL and DO_SET_HOME 'here' need none)."""
    if it.command == M.MAV_CMD_DO_SET_HOME:
        needs = it.params[0] < 0.5
    elif it.command in FENCE_COMMANDS or it.command in RALLY_COMMANDS:
        needs = True
    elif it.command in NAV_COMMANDS and it.command != M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        needs = it.command == M.MAV_CMD_NAV_WAYPOINT or (it.lat_deg, it.lon_deg) != (0, 0)
    else:
        return True
    return not needs or (it.frame in GLOBAL_FRAMES and on_globe(it.lat_deg, it.lon_deg))



