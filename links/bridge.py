"""The companion between a GCS and a Rescuerunner: MAVLink intent to the thesis's Arduino
commands over the (simulated) Wi-Fi link. It replaces the thesis's GUI program (appendix C).

The table (docs/mavlink.md):

| MAVLink | Arduino commands (resent until ACK) | then each control period |
|---|---|---|
| arm / disarm | `RRstart` / `RRstop` | |
| MANUAL (0) | `RRrelayMan`, `RR_Aut2Man` | nothing: the rider drives |
| STEERING (3), remote driving | automatic relays* | `setNav` from MANUAL_CONTROL sticks |
| HOLD (4) | automatic relays* | `setNav` circling where HOLD came, as tight as it turns |
| LOITER (5) | automatic relays* | `setNav` circling on LOIT_RADIUS |
| AUTO (10) | automatic relays* | `setNav` from the autopilot on the uploaded mission |
| GUIDED (15) | automatic relays* | `setNav` to the DO_REPOSITION / SET_POSITION_TARGET point |
| ACRO (1), SIMPLE (7) | automatic relays* | `setNav` on the course the sticks set |
| SMART_RTL (12) | automatic relays* | `setNav` back along the path driven, then circling |
| FOLLOW (6) | automatic relays* | `setNav` following FOLL_SYSID at FOLL_OFS_X/Y |
| RTL (11) | automatic relays* | `setNav` home, then circling there; behind FOLL_SYSID if set |

*automatic relays: `RR_Man2Aut`, `RRinit` (unless the boat reports its steering initialised),
`RRrelayAut`, each only when the boat's status flags do not already show it.

The bridge sees its boat only through what `RR_getData` returned: position, speed, heading
and status flags, with their age; RADIO_STATUS comes from the link's last radio figures. A
mode change or arm is acknowledged to the GCS when the boat has acknowledged every command it
needed (links.mavlink holds a pending Outcome's ACK until then: FAILED after
COMMAND_TIMEOUT_S); until then the heartbeat shows the mode the boat is in.
"""

from __future__ import annotations

import math
from typing import Protocol

from links.arduino import STEERING_LIMIT_DEG, BoatData, Op
from links.commands import ACCEPTED, STEER_AUTO, STEER_OFF, STEER_STICKS, Outcome
from links.mavlink import Mode, Telemetry
from links.vehicle import NavigatedVehicle, Navigator

STALE_S = 3.0  # data older than this: the position is reported invalid
RSSI_PER_DB = 1.9  # SiK-style RSSI byte, QGC's inverse: dBm = rssi / 1.9 - 127


class BoatLink(Protocol):
    """The controller's handle on one boat (fleet.networked.controller)."""

    def command(self, op: Op) -> Outcome: ...
    def steer(self, kind: str, sticks: tuple[float, float] = (0.0, 0.0)) -> None: ...
    def data(self) -> tuple[BoatData | None, float]: ...  # last answer, its time
    def radio(self) -> tuple[float, float, int, int] | None: ...  # rssi dBm, noise dBm, lost, sent
    def now(self) -> float: ...


class AllOf(Outcome):
    """ACCEPTED once every part is; the first failure otherwise."""

    def __init__(self, parts: list[Outcome]):
        self.parts = parts

    @property
    def result(self) -> int | None:
        for p in self.parts:
            if p.result is None:
                return None
            if p.result != ACCEPTED:
                return p.result
        return ACCEPTED


def rssi_byte(dbm: float) -> int:
    """SiK-style 0..254; 255 when the link model has no RSSI (disc, fixed)."""
    if not math.isfinite(dbm):
        return 255
    return int(min(254, max(0, round((dbm + 127.0) * RSSI_PER_DB))))


class Bridge(NavigatedVehicle):
    """A links.mavlink.Vehicle for one Rescuerunner behind the Arduino link."""

    def __init__(self, link: BoatLink, nav: Navigator, home: tuple[float, float],
                 params: dict[str, float], mode: Mode):
        super().__init__(nav, home, params, mode)
        self.link = link
        self.last_status = ""

    def _status(self) -> str:
        data, _ = self.link.data()
        return (data.status or "") if data is not None else ""

    def telemetry(self) -> Telemetry:
        data, data_t = self.link.data()
        t = Telemetry(mode=self.mode, home=self.home)
        if data is not None:
            heading = data.heading_imu_deg if data.heading_imu_deg is not None \
                else data.heading_deg
            speed = data.speed_cms / 100.0
            t.lat_deg, t.lon_deg = data.lat_e7 / 1e7, data.lon_e7 / 1e7
            t.heading_deg = float(heading)
            t.vn_mps = speed * math.cos(math.radians(data.heading_deg))
            t.ve_mps = speed * math.sin(math.radians(data.heading_deg))
            status = data.status or ""
            t.armed = "E" in status or "K" in status
            t.failsafe = "F" in status
        t.position_valid = data is not None and self.link.now() - data_t < STALE_S
        radio = self.link.radio()
        if radio is not None:
            rssi, noise, lost, _ = radio
            t.link = True
            t.rssi = t.remrssi = rssi_byte(rssi)
            t.noise = rssi_byte(noise)
            t.rx_errors = lost
        self.nav.fill(t)
        self._fill(t)
        return t

    def take_events(self) -> list[tuple[str, int]]:
        status = self._status()
        if ("F" in status) != ("F" in self.last_status):
            self.events.append(("Link-loss failsafe" if "F" in status
                                else "Link-loss failsafe cleared", -1))
        self.last_status = status
        return super().take_events()

    def arm(self, armed: bool) -> Outcome:
        return self.link.command(Op.RR_START if armed else Op.RR_STOP)

    def _enter(self, mode: Mode) -> Outcome:
        """The steering each period, and the commands the boat needs for the mode."""
        self.link.steer({Mode.MANUAL: STEER_OFF, Mode.STEERING: STEER_STICKS}.get(mode,
                                                                                  STEER_AUTO))
        status = self._status()
        if mode == Mode.MANUAL:
            ops = [op for op, flag in ((Op.RR_RELAY_MAN, "A"), (Op.RR_AUT2MAN, "S"))
                   if flag in status or not status]
        else:  # the pulley before the initialisation (fleet.networked.controller.AUTO_STARTUP: why)
            ops = [op for op, flag in ((Op.RR_MAN2AUT, "S"), (Op.RR_INIT, "I"),
                                       (Op.RR_RELAY_AUT, "A")) if flag not in status]
        return AllOf([self.link.command(op) for op in ops])

    def _drive(self, steering: float, throttle: float) -> None:
        if self.mode == Mode.STEERING:
            self.link.steer(STEER_STICKS, (steering * STEERING_LIMIT_DEG,
                                           max(0.0, throttle) * 100.0))
