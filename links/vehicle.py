"""What a MAVLink vehicle does with modes, a mission, a go-to point, a speed, parameters and a
lost GCS, whatever steers it: the part that links.bridge.Bridge (a Rescuerunner behind the
Arduino link) and fleet.apps.vehicles.DirectVehicle (a vessel on the world's autopilot) share.
The autopilot itself is behind a Navigator (fleet.apps.vehicles.RowNavigator implements it).

Holding still, for a water jet: its idle thrust drives it at about 2 m/s, so it cannot stop
with its engine running. HOLD (and GUIDED before it has a point) circles where the mode was
entered, as tight as the vessel turns; LOITER circles on LOIT_RADIUS; GUIDED and RTL loiter
so at their point once there. A circle it has drifted off is driven back to (docs/mavlink.md).

Fences (links.fence): with FENCE_ENABLE, leaving the fence is a breach: STATUSTEXT, an event,
and FENCE_ACTION (1 RTL, 2 HOLD; 0 reports only) unless someone drives the boat by hand. RTL
goes to the nearest rally point within RALLY_LIMIT_KM, or home.
"""


from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

from links.commands import ACCEPTED, DENIED, Outcome
from links.fence import FENCE_TYPE_CIRCLE, Zones, breached, rally_or_home, zones
from links.geodesy import distance_m, on_globe
from links.mavlink import STICK_MODES, M, Mode, Telemetry
from links.mission import NAV_COMMANDS, Item, MissionRun, is_nav

STICK_COURSE_MODES = frozenset({Mode.ACRO, Mode.SIMPLE})  # the sticks steer the autopilot
ACRO_LEAD_RAD = math.radians(45.0)  # ACRO's heading reference runs at most this far ahead
SMART_RTL_POINTS_MAX = 128  # the path back is thinned to this many waypoints at most
PATH_EVERY_S = 1.0  # SMART_RTL's path: a point at most this often (and SRTL_ACCURACY apart)
# FENCE_ACTION: the mode a breach switches to (3 and 4, SmartRTL or RTL / HOLD: RTL / HOLD).
FENCE_ACTIONS = {1: Mode.RTL, 2: Mode.HOLD, 3: Mode.RTL, 4: Mode.HOLD}


class Navigator(Protocol):
    def hold(self) -> None: ...  # nothing steered: the vessel is driven from outside
    def course(self, heading_rad: float, speed_mps: float) -> None: ...
    def route(self, points: list[tuple[float, float]], radius_m: float) -> None: ...
    def orbit(self, centre: tuple[float, float] | None, radius_m: float) -> None: ...
    def follow(self, sysid: int, ofs_x_m: float, ofs_y_m: float) -> bool: ...
    def set_speed(self, speed_mps: float) -> None: ...
    def set_param(self, name: str, value: float) -> bool: ...
    def fill(self, t: Telemetry) -> None: ...  # waypoint distance, bearing, xtrack
    def take_reached(self) -> list[int]: ...  # the route's waypoints passed since the last call
    def here(self) -> tuple[float, float]: ...  # lat, lon the rows steer on
    def heading_rad(self) -> float: ...
    def params(self) -> dict[str, float]: ...


class NavigatedVehicle:
    """links.mavlink.Vehicle less telemetry(), arm() and sticks(); subclasses add those and
    _enter(mode), what a mode needs beyond the navigation (commands to a boat, actuators).
    It is the links.mission.Helm of the missions it runs."""

    def __init__(self, nav: Navigator, home: tuple[float, float], params: dict[str, float],
                 mode: Mode):
        self.nav, self.home, self.p, self.mode = nav, home, dict(params), mode
        self.items: list[Item] = []  # the mission; item 0 is home
        self.run: MissionRun | None = None  # AUTO's
        self.resume_seq = 1  # where AUTO starts the mission (ArduPilot resumes it)
        self.mission_state = M.MISSION_STATE_NO_MISSION
        self.arrival: tuple[float, float] | None = None  # GUIDED, RTL: loiter there on arrival
        self.pending: tuple[Mode, Mode, Outcome] | None = None  # (to, from, the boat's answer)
        self.events: list[tuple[str, int]] = []
        self.t = 0.0
        self.fence_items: list[Item] = []  # MAVLink mission type 1, as uploaded
        self.rally_items: list[Item] = []  # type 2
        self.zones = Zones()
        self.breached, self.breaches, self.breach_t = False, 0, 0.0
        self.stick = (0.0, 0.0)  # ACRO, SIMPLE: steering -1..1, throttle (SIMPLE: -1..1)
        self.course_ref = 0.0  # rad: the heading ACRO and SIMPLE steer
        self.simple_heading = 0.0  # rad: SIMPLE's "forward", the heading when it came
        self.path: list[tuple[float, float]] = []  # SMART_RTL's way back, oldest first
        self.path_t = -math.inf
        # Told of what a run's events.jsonl records (kind, fields): fleet.apps.serve sets it.
        self.on_event: Callable[..., None] = lambda kind, **fields: None

    def _enter(self, mode: Mode) -> Outcome:
        raise NotImplementedError

    # -- modes --------------------------------------------------------------------------
    def set_mode(self, mode: Mode) -> Outcome:
        """The mode's navigation at once; the mode is in effect (and reported) once the boat
        has confirmed what it needed for it."""
        if not self._navigate(mode):
            return Outcome(DENIED)
        outcome = self._enter(mode)
        if outcome.result is None:
            self.pending = (mode, self.mode, outcome)
        elif outcome.result == ACCEPTED:
            self._in_effect(mode)
        else:
            self._back_to(self.mode)
        return outcome

    def _back_to(self, mode: Mode) -> None:
        """A mode change the boat refused: the mode in effect steers again (its commands'
        answers are not waited for: what the boat already does is what they ask)."""
        self._navigate(mode)
        self._enter(mode)

    def _in_effect(self, mode: Mode) -> None:
        self.mode, self.pending = mode, None
        self.events.append((f"Mode {mode.name}", -1))

    def _navigate(self, mode: Mode) -> bool:
        """Retask the navigator for mode; False: it cannot be entered."""
        if mode == Mode.FOLLOW or (mode == Mode.RTL and self.p["FOLL_SYSID"]):
            lead = int(self.p["FOLL_SYSID"])
            if not self.nav.follow(lead, self.p["FOLL_OFS_X"], self.p["FOLL_OFS_Y"]):
                self.events.append((f"FOLLOW: no vessel {lead} to follow", -1))
                return False
        elif mode == Mode.AUTO and not self.has_mission():
            return False
        elif mode == Mode.SMART_RTL and len(self.path) < 2:
            self.events.append(("SmartRTL: no path back", -1))
            return False
        self.nav.set_speed(self.p["CRUISE_SPEED"] if mode in (Mode.GUIDED, Mode.RTL)
                           else self.p["WP_SPEED"])
        self.run, self.arrival = None, None
        if mode == Mode.AUTO:
            rest = self.items[self.resume_seq:]
            self._run_mission(self.resume_seq if any(it.command in NAV_COMMANDS for it in rest)
                              else 1)
        elif mode == Mode.RTL and not self.p["FOLL_SYSID"]:
            self.arrival = self.rtl_point()
            self.route([self.arrival], self.p["WP_RADIUS"])
        elif mode in (Mode.HOLD, Mode.GUIDED):
            self.orbit(None, 0.0)
        elif mode == Mode.LOITER:
            self.orbit(None, self.p["LOIT_RADIUS"])
        elif mode == Mode.SMART_RTL:
            back = self.path[::-1]
            step = math.ceil(len(back) / SMART_RTL_POINTS_MAX)
            back = back[:-1:step] + back[-1:]  # every step-th, and the first point driven
            self.route(back, self.p["WP_RADIUS"])
            self.arrival, self.path = back[-1], []
        elif mode in STICK_COURSE_MODES:
            self.stick = (0.0, 0.0)
            self.course_ref = self.simple_heading = self.nav.heading_rad()
            self.nav.course(self.course_ref, 0.0)
        elif mode != Mode.FOLLOW:  # the manual modes
            self.nav.hold()
        if self.mission_state == M.MISSION_STATE_ACTIVE and mode != Mode.AUTO:
            self.mission_state = M.MISSION_STATE_PAUSED
        return True

    # -- missions -----------------------------------------------------------------------
    def has_mission(self) -> bool:
        return any(it.command in NAV_COMMANDS for it in self.items[1:])

    def set_mission(self, items: list[Item]) -> None:
        self.items, self.resume_seq = list(items), 1
        self.mission_state = M.MISSION_STATE_NOT_STARTED if self.has_mission() \
            else M.MISSION_STATE_NO_MISSION
        if self.mode == Mode.AUTO:
            self.run = None
            if self.has_mission():
                self._run_mission(1)

    def set_current(self, seq: int) -> bool:
        """The mission goes on from item seq (the first navigation command from it on)."""
        if not 1 <= seq < len(self.items) or \
                not any(is_nav(it.command) for it in self.items[seq:]):
            return False
        self.resume_seq = seq
        if self.mode == Mode.AUTO:
            self._run_mission(seq)
        return True

    def _run_mission(self, seq: int) -> None:
        self.run = MissionRun(self.items, self, self.t, seq)
        self.mission_state = M.MISSION_STATE_ACTIVE

    def _mission_events(self) -> None:
        run = self.run
        self.events += [("", seq) for seq in run.reached]
        run.reached.clear()
        self.resume_seq = run.seq
        if run.done:
            self.run, self.resume_seq = None, 1
            self.mission_state = M.MISSION_STATE_COMPLETE
            self.events.append(("Mission Complete", -1))
            self.set_mode(Mode.HOLD)

    # -- the links.mission.Helm ---------------------------------------------------------
    def route(self, points: list[tuple[float, float]], radius_m: float) -> None:
        self.nav.route(points, radius_m)

    def orbit(self, centre: tuple[float, float] | None, radius_m: float) -> None:
        self.nav.orbit(centre, radius_m)

    def here(self) -> tuple[float, float]:
        return self.nav.here()

    def param(self, name: str) -> float:
        return self.p[name]

    def rtl_point(self) -> tuple[float, float]:
        return rally_or_home(self.rally_items, self.here(), self.home,
                             self.p["RALLY_LIMIT_KM"], bool(self.p["RALLY_INCL_HOME"]))

    # -- fences and rally points --------------------------------------------------------
    def set_fence(self, items: list[Item]) -> str | None:
        """The fence of an upload; why it is refused, if it is."""
        z = zones(items)
        if isinstance(z, str):
            return z
        self.fence_items, self.zones = list(items), z
        return None

    def set_rally(self, items: list[Item]) -> None:
        self.rally_items = list(items)

    def _check_fence(self) -> None:
        if not self.p["FENCE_ENABLE"]:
            self.breached = False
            return
        out = breached(self.zones, self.here(), self.home, int(self.p["FENCE_TYPE"]),
                       self.p["FENCE_RADIUS"])
        if out == self.breached:
            return
        self.breached = out
        if not out:
            self.events.append(("Fence breach cleared", -1))
            return
        self.breaches, self.breach_t = self.breaches + 1, self.t
        mode = FENCE_ACTIONS.get(int(self.p["FENCE_ACTION"]))
        if mode is None or self.mode in STICK_MODES or not self.telemetry().armed:
            mode = None  # reported only; a rider or a remote driver has the boat
        self.events.append(("Fence breach" + (f": {mode.name}" if mode else ""), -1))
        self.on_event("fence_breach", action=mode.name.lower() if mode else "report")
        if mode is not None and self.mode != mode:
            self.set_mode(mode)

    # -- the rest of links.mavlink.Vehicle ----------------------------------------------
    def goto(self, lat_deg: float, lon_deg: float) -> Outcome:
        if not on_globe(lat_deg, lon_deg):  # whoever asks: MAVLink, a chart plotter, a page
            return Outcome(DENIED)
        outcome = Outcome(ACCEPTED) if self.mode == Mode.GUIDED else self.set_mode(Mode.GUIDED)
        if outcome.result in (None, ACCEPTED):
            self.route([(lat_deg, lon_deg)], self.p["WP_RADIUS"])
            self.arrival = (lat_deg, lon_deg)
        return outcome

    def sticks(self, steering: float, throttle: float) -> None:
        """steering -1..1 (+ starboard), throttle 0..1 (SIMPLE: -1..1, - astern)."""
        if self.mode in STICK_COURSE_MODES:
            self.stick = (steering, throttle)
        else:
            self._drive(steering, throttle)

    def _drive(self, steering: float, throttle: float) -> None:
        """The manual modes' sticks: the subclass knows the actuators."""
        raise NotImplementedError

    def _steer_by_stick(self, dt: float) -> None:
        """ACRO: the steering stick is a turn rate (ACRO_TURN_RATE at full), the throttle a
        speed (CRUISE_SPEED at full). SIMPLE: the sticks are a direction and a speed, forward
        being the heading SIMPLE came in on. Both through the autopilot's course mode."""
        steering, throttle = self.stick
        psi = self.nav.heading_rad()
        if self.mode == Mode.ACRO:
            ahead = self.course_ref + math.radians(self.p["ACRO_TURN_RATE"]) * steering * dt - psi
            ahead = (ahead + math.pi) % (2 * math.pi) - math.pi
            self.course_ref = psi + max(-ACRO_LEAD_RAD, min(ACRO_LEAD_RAD, ahead))
            speed = max(0.0, throttle)
        else:
            speed = min(1.0, math.hypot(steering, throttle))
            if speed > 0.05:
                self.course_ref = self.simple_heading + math.atan2(steering, throttle)
        self.nav.course(self.course_ref, speed * self.p["CRUISE_SPEED"])

    def _record_path(self) -> None:
        """SMART_RTL's path: where the vessel has been, SRTL_ACCURACY apart, at most
        SRTL_POINTS (thinned to every other point when full, its start kept)."""
        if self.mode == Mode.SMART_RTL or self.t - self.path_t < PATH_EVERY_S:
            return
        self.path_t = self.t
        here = self.here()
        if self.path and distance_m(self.path[-1], here) < self.p["SRTL_ACCURACY"]:
            return
        self.path.append(here)
        if len(self.path) > self.p["SRTL_POINTS"]:
            self.path = self.path[:1] + self.path[2::2]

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

    def _fill(self, t: Telemetry) -> None:
        """What the vehicle itself knows: the mission's progress, the fence's state."""
        t.fence_present = bool(self.zones.inclusion or self.zones.exclusion) or \
            bool(int(self.p["FENCE_TYPE"]) & FENCE_TYPE_CIRCLE)
        t.fence_enabled = bool(self.p["FENCE_ENABLE"])
        t.fence_breached, t.fence_breaches, t.fence_breach_t = (self.breached, self.breaches,
                                                                 self.breach_t)
        t.mission_seq = self.run.seq if self.run is not None else \
            (len(self.items) - 1 if self.mission_state == M.MISSION_STATE_COMPLETE
             else min(self.resume_seq, max(len(self.items) - 1, 0)))
        t.mission_state = self.mission_state

    def step(self, t: float) -> None:
        """What time does: a mode the boat has confirmed comes into effect (or the last one
        stays, its navigation back, if refused); the mission goes on; an arrival loiters."""
        dt, self.t = t - self.t, t
        if self.mode in STICK_COURSE_MODES:
            self._steer_by_stick(dt)
        self._record_path()
        if self.pending is not None and self.pending[2].result is not None:
            to, before, outcome = self.pending
            self.pending = None
            if outcome.result == ACCEPTED:
                self._in_effect(to)
            else:
                self._back_to(before)
        self._check_fence()
        passed = self.nav.take_reached()
        if self.run is not None:
            self.run.step(t, passed)
            self._mission_events()
        elif passed and self.arrival is not None:
            self.orbit(self.arrival, self.p["LOIT_RADIUS"])
            self.arrival = None

    def take_events(self) -> list[tuple[str, int]]:
        out, self.events = self.events, []
        return out
