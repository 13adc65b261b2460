"""What a MAVLink vehicle does with modes, a mission, a go-to point, a speed, parameters and a
lost GCS, whatever steers it: the part that links.bridge.Bridge (a Rescuerunner behind the
Arduino link) and fleet.vehicles.DirectVehicle (a vessel on the world's autopilot) share.
The autopilot itself is behind a Navigator (fleet.vehicles.RowNavigator implements it)."""

from __future__ import annotations

from typing import Protocol

from links.commands import ACCEPTED, DENIED, Outcome
from links.mavlink import Mode, Telemetry


class Navigator(Protocol):
    def hold(self) -> None: ...
    def route(self, points: list[tuple[float, float]], speeds: list[float],
              first_index: int = 0) -> None: ...
    def goto(self, lat_deg: float, lon_deg: float) -> None: ...
    def follow(self, sysid: int, ofs_x_m: float, ofs_y_m: float) -> bool: ...
    def set_speed(self, speed_mps: float) -> None: ...
    def set_param(self, name: str, value: float) -> bool: ...
    def fill(self, t: Telemetry) -> None: ...  # mission seq, waypoint distance, bearing, xtrack
    def take_reached(self) -> list[int]: ...  # mission waypoints passed since the last call
    def params(self) -> dict[str, float]: ...


class NavigatedVehicle:
    """links.mavlink.Vehicle less telemetry(), arm() and sticks(); subclasses add those and
    _enter(mode), what a mode needs beyond the navigation (commands to a boat, actuators)."""

    def __init__(self, nav: Navigator, home: tuple[float, float], params: dict[str, float],
                 mode: Mode):
        self.nav, self.home, self.p, self.mode = nav, home, dict(params), mode
        self.mission: list[tuple[float, float]] = []
        self.speeds: list[float] = []  # per waypoint: the mission's speed there (nan: none)
        self.events: list[tuple[str, int]] = []

    def _enter(self, mode: Mode) -> Outcome:
        raise NotImplementedError

    def set_mode(self, mode: Mode) -> Outcome:
        if mode == Mode.FOLLOW or (mode == Mode.RTL and self.p["FOLL_SYSID"]):
            lead = int(self.p["FOLL_SYSID"])
            if not self.nav.follow(lead, self.p["FOLL_OFS_X"], self.p["FOLL_OFS_Y"]):
                self.events.append((f"FOLLOW: no vessel {lead} to follow", -1))
                return Outcome(DENIED)
        elif mode == Mode.AUTO:
            if not self.mission:
                return Outcome(DENIED)
            self.nav.route(self.mission, self.speeds)
        elif mode == Mode.RTL:
            self.nav.goto(*self.home)
        else:  # HOLD; GUIDED until a point comes; the manual modes
            self.nav.hold()
        self.nav.set_speed(self.p["CRUISE_SPEED"] if mode in (Mode.GUIDED, Mode.RTL)
                           else self.p["WP_SPEED"])
        outcome = self._enter(mode)
        self.mode = mode
        self.events.append((f"Mode {mode.name}", -1))
        return outcome

    def set_mission(self, points: list[tuple[float, float]], speeds: list[float]) -> None:
        self.mission, self.speeds = list(points), list(speeds)
        if self.mode == Mode.AUTO:
            self.nav.route(self.mission, self.speeds)

    def set_current(self, index: int) -> bool:
        if not 0 <= index < len(self.mission):
            return False
        if self.mode == Mode.AUTO:
            self.nav.route(self.mission, self.speeds, index)
        return True

    def goto(self, lat_deg: float, lon_deg: float) -> Outcome:
        outcome = Outcome(ACCEPTED) if self.mode == Mode.GUIDED else self.set_mode(Mode.GUIDED)
        self.nav.goto(lat_deg, lon_deg)
        return outcome

    def set_speed(self, speed_mps: float) -> bool:
        if not 0.0 < speed_mps <= 20.0:
            return False
        self.nav.set_speed(speed_mps)
        return True

    def set_home(self, lat_deg: float, lon_deg: float) -> None:
        self.home = (lat_deg, lon_deg)

    def set_param(self, name: str, value: float) -> bool:
        if not self.nav.set_param(name, value):
            return False
        self.p[name] = value
        return True

    def gcs_lost(self, action: int) -> None:
        if action == 1:
            self.set_mode(Mode.RTL)
        elif action == 2:
            self.set_mode(Mode.HOLD)

    def take_events(self) -> list[tuple[str, int]]:
        out = self.events + [("", seq) for seq in self.nav.take_reached()]
        self.events = []
        return out
