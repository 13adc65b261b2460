"""What the Arduinos on the boats do (thesis appendix B), in Python, for in-process worlds.

`RescuerunnerBoard`: relays (handlebar or digital throttle; rider or motor steering), engine
start (a 4 s crank) and stop, the steering initialisation (handlebar full left, count pulses
back to centre), setNav targets, a link-loss failsafe, GPS fixes and an IMU heading, and the
replies of docs/protocol.md. `EgoBoatBoard`: EBconnect and EB_getData.
Both take datagrams through `handle(t, datagram)` and advance with `step(...)`, which has
work only at `next_due_t()`; neither does I/O. Rejected datagrams are counted by reason.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import numpy as np

from links.arduino import (
    ACKNOWLEDGED,
    EB_OPS,
    LAT_LON_SCALE,
    RR_OPS,
    BoatData,
    Command,
    Op,
    Rejected,
    ack,
    connected,
    format_data,
    parse,
)

CRANK_S = 4.0  # RR_start(): the starter runs for four seconds
M_PER_DEG_LAT = 111_320.0


@dataclass
class SensorSettings:
    gps_rate_hz: float = 5.0
    gps_sigma_m: float = 1.5  # horizontal position noise, 1 sigma per axis
    gps_speed_sigma_mps: float = 0.05
    course_min_speed_mps: float = 1.0  # below this GPS course is not updated (thesis ch. 4)
    imu_sigma_deg: float = 2.0


class GpsImu:
    """GPS fixes at a rate with noise, course only when moving; an IMU compass heading."""

    def __init__(self, rng: np.random.Generator, s: SensorSettings):
        self.rng, self.s = rng, s
        self.next_fix_t = 0.0
        self.data = BoatData(0, 0, 0, 0, 0, None)

    def step(self, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad) -> None:
        if t + 1e-9 < self.next_fix_t:
            return
        self.next_fix_t = t + 1.0 / self.s.gps_rate_hz
        n = self.rng.standard_normal(4)
        lat = lat_deg + n[0] * self.s.gps_sigma_m / M_PER_DEG_LAT
        lon = lon_deg + n[1] * self.s.gps_sigma_m / (M_PER_DEG_LAT * math.cos(math.radians(lat)))
        speed = max(0.0, sog_mps + n[2] * self.s.gps_speed_sigma_mps)
        course = round(math.degrees(cog_rad)) % 360 if sog_mps >= self.s.course_min_speed_mps \
            else self.data.heading_deg
        imu = round(math.degrees(psi_rad) + n[3] * self.s.imu_sigma_deg) % 360
        self.data = BoatData(round(lon * LAT_LON_SCALE), round(lat * LAT_LON_SCALE),
                             round(speed * 100), course, imu, None)


class RescuerunnerBoard:
    """One Rescuerunner's Arduino. Outputs: engine_on, throttle_pct (what reaches the engine
    through the relays and the potentiometer), handlebar_target_deg (where the motor is driven;
    None when the rider steers)."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings | None = None,
                 failsafe_timeout_s: float = 1.5, handlebar_max_deg: float = 30.0,
                 handlebar_rate_deg_s: float = 45.0):
        self.sensors = GpsImu(rng, sensors or SensorSettings())
        self.failsafe_timeout_s = failsafe_timeout_s
        self.handlebar_max_deg = handlebar_max_deg
        self.init_half_s = handlebar_max_deg / handlebar_rate_deg_s  # one sweep, stop to centre
        self.engine = "off"  # off, cranking, running
        self.crank_until = 0.0
        self.throttle_auto = False  # relays: False = handlebar throttle (the rider)
        self.steering_auto = False  # pulley: False = the rider steers
        self.steering_initialised = False
        self.init_until = -1.0  # the steering initialisation runs until then
        self.steering_deg = 0
        self.throttle_cmd_pct = 0
        self.last_set_nav_t = -math.inf
        self.failsafe = False
        self.rejected: Counter[str] = Counter()
        self.events: list[tuple[float, str, dict]] = []  # (t, type, fields) for the event log

    # -- the protocol -------------------------------------------------------------------------
    def handle(self, t: float, datagram: bytes) -> bytes | None:
        cmd = parse(datagram)
        if isinstance(cmd, Rejected) or cmd.op not in RR_OPS:
            self.rejected[cmd.reason if isinstance(cmd, Rejected) else "unknown"] += 1
            return None
        return self._apply(t, cmd)

    def _apply(self, t: float, cmd: Command) -> bytes | None:
        op = cmd.op
        if op is Op.RR_CONNECT:
            return connected(op)
        if op is Op.RR_GET_DATA:
            d = self.sensors.data
            return format_data(BoatData(d.lon_e7, d.lat_e7, d.speed_cms, d.heading_deg,
                                        d.heading_imu_deg, self.status()))
        if op is Op.SET_NAV:
            self.steering_deg, self.throttle_cmd_pct = cmd.steering_deg, cmd.throttle_pct
            self.last_set_nav_t = t
            if self.failsafe:
                self.failsafe = False
                self.events.append((t, "failsafe", {"state": "cleared"}))
            return None
        if op is Op.RR_START and self.engine == "off":
            self.engine, self.crank_until = "cranking", t + CRANK_S
        elif op is Op.RR_STOP:
            self.engine = "off"
        elif op is Op.RR_INIT:
            self.steering_initialised = False
            self.init_until = t + 3 * self.init_half_s  # to the left stop, worst case, and back
        elif op is Op.RR_MAN2AUT:
            self.steering_auto = True
        elif op is Op.RR_AUT2MAN:
            self.steering_auto = False
        elif op in (Op.RR_RELAY_AUT, Op.RR_RELAY_MAN):
            self.throttle_cmd_pct = 0  # "set minimum throttle" before switching the relays
            self.throttle_auto = op is Op.RR_RELAY_AUT
            self.last_set_nav_t = t
        assert op in ACKNOWLEDGED
        return ack(op)

    def status(self) -> str:
        flags = ("K" if self.engine == "cranking" else "") + ("E" if self.engine == "running"
                                                              else "")
        flags += ("A" if self.throttle_auto else "") + ("S" if self.steering_auto else "")
        flags += ("I" if self.steering_initialised else "") + ("F" if self.failsafe else "")
        return flags or "-"

    # -- time ---------------------------------------------------------------------------------
    def step(self, t: float, lat_deg: float, lon_deg: float, sog_mps: float, cog_rad: float,
             psi_rad: float) -> None:
        if self.engine == "cranking" and t >= self.crank_until:
            self.engine = "running"
        if self.init_until >= 0 and t >= self.init_until:
            self.init_until, self.steering_initialised = -1.0, True
        if (self.throttle_auto and not self.failsafe
                and t - self.last_set_nav_t > self.failsafe_timeout_s):
            self.failsafe = True
            self.events.append((t, "failsafe", {"state": "active",
                                                "silence_s": round(t - self.last_set_nav_t, 3)}))
        self.sensors.step(t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad)

    def next_due_t(self) -> float:
        """The earliest time at which step() has something to do (a fix, a timer)."""
        due = self.sensors.next_fix_t
        if self.engine == "cranking":
            due = min(due, self.crank_until)
        if self.init_until >= 0:
            due = min(due, self.init_until)
        if self.throttle_auto and not self.failsafe:
            due = min(due, self.last_set_nav_t + self.failsafe_timeout_s)
        return due

    @property
    def engine_on(self) -> bool:
        """The engine drives the jet: not yet while the starter cranks."""
        return self.engine == "running"

    @property
    def throttle_pct(self) -> float:
        """Digital throttle when the relays give it the engine; 0 (idle) otherwise: the rider's
        handlebar throttle is not modelled, and the failsafe sets idle."""
        if not self.throttle_auto or self.failsafe or self.engine != "running":
            return 0.0
        return float(self.throttle_cmd_pct)

    @property
    def motor_dir(self) -> None:
        """The model leaves the motor to the world, which chases handlebar_target_deg."""
        return None

    @property
    def handlebar_target_deg(self) -> float | None:
        """Where the motor drives the handlebar; None while the rider steers."""
        if not self.steering_auto:
            return None
        if self.init_until >= 0:  # the initialisation sweep: to the left stop, then centre
            return -self.handlebar_max_deg
        if self.failsafe:
            return 0.0
        return float(self.steering_deg)


class EgoBoatBoard:
    """The ego boat's Arduino: GPS only."""

    def __init__(self, rng: np.random.Generator, sensors: SensorSettings | None = None):
        self.sensors = GpsImu(rng, sensors or SensorSettings())
        self.rejected: Counter[str] = Counter()
        self.events: list[tuple[float, str, dict]] = []  # none: the ego boat has no failsafe

    def handle(self, t: float, datagram: bytes) -> bytes | None:
        cmd = parse(datagram)
        if isinstance(cmd, Rejected) or cmd.op not in EB_OPS:
            self.rejected[cmd.reason if isinstance(cmd, Rejected) else "unknown"] += 1
            return None
        if cmd.op is Op.EB_CONNECT:
            return connected(cmd.op)
        d = self.sensors.data
        return format_data(BoatData(d.lon_e7, d.lat_e7, d.speed_cms, d.heading_deg))

    def step(self, t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad) -> None:
        self.sensors.step(t, lat_deg, lon_deg, sog_mps, cog_rad, psi_rad)

    def next_due_t(self) -> float:
        return self.sensors.next_fix_t
