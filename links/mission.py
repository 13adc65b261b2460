"""A mission as ArduPilot Rover runs it in AUTO: one navigation command at a time, and the DO
commands after it, held back by any CONDITION before them.

Item 0 is home and never run. From the current navigation command the run goes on to the
next; a DO_JUMP on the way is taken while its repeat count lasts (-1: for ever), and a search
for the next navigation command that takes more than MAX_JUMPS jumps ends the mission, as
ArduPilot's does (a loop of jumps with nothing to drive to in it).

- NAV_WAYPOINT: drive to it; its radius of acceptance is param2 if > 0, else WP_RADIUS. Done
  inside it (or past it, or timed out: thesis Eq. 3.4), then param1 s holding there.
- NAV_LOITER_TIME: circle its point (0, 0: where the vessel is) on param3 if > 0, else
  LOIT_RADIUS; done param1 s after reaching the circle. NAV_LOITER_UNLIM: the same, never done.
- NAV_RETURN_TO_LAUNCH: drive home (or to the nearest rally point); done inside WP_RADIUS.
- DO_CHANGE_SPEED: param2 m/s (if > 0; at most MAX_SPEED_MPS) from now on.
- DO_SET_HOME: param1 1: home here; else home at its point.
- CONDITION_DELAY: the DO commands after it wait param1 s; CONDITION_DISTANCE: ... until the
  vessel is within param1 m of the point it drives to.

Other commands are skipped. Consecutive waypoints with the same radius and no hold are given
to the navigator as one route (up to MAX_ROUTE of them), so that its speed profile sees the
turns ahead (thesis Eq. 3.12); a hold, a different radius, a jump or another kind of command
starts a new one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from pymavlink.dialects.v20 import ardupilotmega as M

from links.geodesy import distance_m

MAX_JUMPS = 64  # jumps one search for the next navigation command may take
MAX_ROUTE = 64  # waypoints given to the navigator at once (its queue holds more: 256)
MAX_SPEED_MPS = 20.0  # DO_CHANGE_SPEED above this is taken as this (WP_SPEED's maximum)
WAYPOINT, LOITER_TIME, LOITER_UNLIM, RTL = (M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_TIME,
                                            M.MAV_CMD_NAV_LOITER_UNLIM,
                                            M.MAV_CMD_NAV_RETURN_TO_LAUNCH)
NAV_COMMANDS = frozenset({WAYPOINT, LOITER_TIME, LOITER_UNLIM, RTL})


@dataclass(frozen=True)
class Item:
    """One mission item as a GCS uploaded it (seq is its place in the list)."""

    command: int
    frame: int
    params: tuple[float, float, float, float]
    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


def is_nav(command: int) -> bool:
    """A navigation command (MAVLink numbers them up to NAV_LAST), run or skipped."""
    return command <= M.MAV_CMD_NAV_LAST


class Helm(Protocol):
    """What a mission steers with (links.vehicle.NavigatedVehicle provides it)."""

    home: tuple[float, float]

    def route(self, points: list[tuple[float, float]], radius_m: float) -> None: ...
    def orbit(self, centre: tuple[float, float] | None, radius_m: float) -> None: ...
    def set_speed(self, speed_mps: float) -> bool: ...
    def here(self) -> tuple[float, float]: ...
    def rtl_point(self) -> tuple[float, float]: ...  # home, or the nearest rally point
    def param(self, name: str) -> float: ...


class MissionRun:
    """One run of a mission from item `seq` on; step() each tick with the route waypoints the
    navigator passed since the last one."""

    def __init__(self, items: list[Item], helm: Helm, t: float, seq: int = 1):
        self.items, self.helm = items, helm
        self.jumps_done: dict[int, int] = {}  # DO_JUMP seq: times taken
        self.reached: list[int] = []  # items done since the caller last took them (the
        # navigation commands when complete, the DO commands and conditions as they run)
        self.done = False
        self.seq = 0  # the navigation command being run
        self.route_seqs: list[int] = []  # the waypoints of the route the navigator steers
        self.route_at = 0  # route_seqs[route_at] is self.seq (on a route)
        self.until_t = math.inf  # a hold or timed loiter ends then (inf: not started)
        self.do_seq = 0  # the next DO command or condition to run
        self.condition_t = math.nan  # when the pending condition began
        self.rtl_target = helm.home  # where a NAV_RETURN_TO_LAUNCH drives
        self._start(self._next_nav(seq, jumps=0), t, dos_from=seq)

    # -- finding commands ---------------------------------------------------------------
    def _next_nav(self, seq: int, jumps: int) -> int | None:
        """The first navigation command from seq on, jumps taken; None: the mission ends."""
        while seq < len(self.items):
            it = self.items[seq]
            if it.command == M.MAV_CMD_DO_JUMP:
                target, repeat = it.params[0], it.params[1]  # floats, NaN perhaps
                if 1 <= target < len(self.items) and \
                        (repeat < 0 or self.jumps_done.get(seq, 0) < repeat):
                    target = int(target)
                    if jumps >= MAX_JUMPS:
                        return None
                    self.jumps_done[seq] = self.jumps_done.get(seq, 0) + 1
                    seq, jumps = target, jumps + 1
                    continue
            elif is_nav(it.command):
                if it.command in NAV_COMMANDS:
                    return seq
            seq += 1
        return None

    def _route_from(self, seq: int) -> list[int]:
        """The waypoints, from the one at seq on, the navigator can be given as one route."""
        seqs = [seq]
        radius = self._radius(self.items[seq])
        k = seq + 1
        while self.items[seqs[-1]].params[0] <= 0 and k < len(self.items) \
                and len(seqs) < MAX_ROUTE:
            it = self.items[k]
            if it.command == M.MAV_CMD_DO_JUMP:
                break
            if is_nav(it.command):
                if it.command != WAYPOINT or self._radius(it) != radius:
                    break
                seqs.append(k)
            k += 1
        return seqs

    def _radius(self, it: Item) -> float:
        return it.params[1] if it.params[1] > 0 else self.helm.param("WP_RADIUS")

    def _point(self, it: Item) -> tuple[float, float]:
        return self.helm.here() if it.lat_deg == 0 and it.lon_deg == 0 \
            else (it.lat_deg, it.lon_deg)

    # -- running ------------------------------------------------------------------------
    def _start(self, seq: int | None, t: float, dos_from: int | None = None) -> None:
        """Run the navigation command at seq (None: the mission is over), and the DO commands
        after it (from dos_from on: a run's first start takes those before it too)."""
        if seq is None:
            self.done = True
            return
        self.seq, self.condition_t = seq, math.nan
        self.do_seq = seq + 1 if dos_from is None else dos_from
        self.until_t = math.inf
        it = self.items[seq]
        if it.command == WAYPOINT:
            if seq in self.route_seqs[self.route_at + 1:self.route_at + 2]:
                self.route_at += 1  # the navigator is already on its way there
            else:
                self.route_seqs, self.route_at = self._route_from(seq), 0
                self.helm.route([(self.items[s].lat_deg, self.items[s].lon_deg)
                                 for s in self.route_seqs], self._radius(it))
        elif it.command == RTL:
            self.route_seqs, self.route_at = [seq], 0
            self.rtl_target = self.helm.rtl_point()
            self.helm.route([self.rtl_target], self.helm.param("WP_RADIUS"))
        else:  # the loiters
            self.route_seqs = []
            self.helm.orbit(self._point(it), self._loiter_radius(it))
        self._run_dos(t)

    def _loiter_radius(self, it: Item) -> float:
        return it.params[2] if it.params[2] > 0 else self.helm.param("LOIT_RADIUS")

    def _run_dos(self, t: float) -> None:
        """The DO commands up to the next navigation command or jump, until one waits on a
        condition."""
        while self.do_seq < len(self.items):
            it = self.items[self.do_seq]
            if self.do_seq == self.seq or (self.do_seq < self.seq and is_nav(it.command)):
                self.do_seq += 1  # the command being run, or one skipped before it
                continue
            if is_nav(it.command) or it.command == M.MAV_CMD_DO_JUMP:
                if self.do_seq > self.seq:
                    return
                self.do_seq = self.seq + 1  # jumped over on the way to the first command
                continue
            if it.command in (M.MAV_CMD_CONDITION_DELAY, M.MAV_CMD_CONDITION_DISTANCE):
                if math.isnan(self.condition_t):
                    self.condition_t = t
                if not self._condition_met(it, t):
                    return
                self.condition_t = math.nan
            elif it.command == M.MAV_CMD_DO_CHANGE_SPEED and it.params[1] > 0:
                self.helm.set_speed(min(it.params[1], MAX_SPEED_MPS))
            elif it.command == M.MAV_CMD_DO_SET_HOME:
                self.helm.home = self.helm.here() if it.params[0] > 0.5 \
                    else (it.lat_deg, it.lon_deg)
            self.reached.append(self.do_seq)  # done (ArduPilot reports a DO as it runs)
            self.do_seq += 1

    def _condition_met(self, it: Item, t: float) -> bool:
        if it.command == M.MAV_CMD_CONDITION_DELAY:
            return t - self.condition_t >= it.params[0]
        target = self.items[self.seq]
        lat, lon = self.rtl_target if target.command == RTL else self._point(target)
        return distance_m(self.helm.here(), (lat, lon)) <= it.params[0]

    def step(self, t: float, passed: list[int]) -> None:
        """passed: the route's waypoints (their index in it) the navigator went past."""
        if self.done:
            return
        it = self.items[self.seq]
        if it.command in (WAYPOINT, RTL):
            for k in passed:
                if k < self.route_at or self.items[self.seq].command not in (WAYPOINT, RTL):
                    continue
                if self.items[self.seq].params[0] > 0 and self.items[self.seq].command == \
                        WAYPOINT:  # hold there, circling as tight as the vessel turns
                    self.until_t = t + self.items[self.seq].params[0]
                    self.helm.orbit(self._point(self.items[self.seq]), 0.0)
                    break
                self._complete(t)
        elif it.command == LOITER_TIME and self.until_t == math.inf:
            lat, lon = self._point(it)
            if distance_m(self.helm.here(), (lat, lon)) <= self._loiter_radius(it) + \
                    self.helm.param("WP_RADIUS"):
                self.until_t = t + it.params[0]
        if not self.done and t >= self.until_t:
            self._complete(t)
        if not self.done:
            self._run_dos(t)

    def _complete(self, t: float) -> None:
        self.reached.append(self.seq)
        self._start(self._next_nav(self.seq + 1, jumps=0), t)
