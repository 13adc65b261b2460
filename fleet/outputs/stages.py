"""The run's records as stages of the world step (fleet.loop): the step's events, the metrics'
accumulators and the tracks."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from fleet.autopilot.autopilot import Autopilot
from fleet.autopilot.stage import AutopilotStage
from fleet.autopilot.tables import MODE_NAMES, ApEvent, ApState
from fleet.loop import Part
from fleet.outputs.record import EventLog, Metrics, TrackRecorder
from fleet.sim.stage import PlantStage
from fleet.sim.world import World
from vessels.waterjet import Actuation

REACHED_RULES = {ApEvent.REACHED_RADIUS: "radius", ApEvent.REACHED_SLIP: "slip_radius",
                 ApEvent.REACHED_CAPTURE_LINE: "capture_line"}
MISSED_RULES = {ApEvent.MISSED_TIMEOUT: "timeout", ApEvent.MISSED_QUEUE_FULL: "queue_full"}

# (the rows it reads, what it reads there now): a source of one track column for some vessels
Source = tuple[np.ndarray, Callable[[], np.ndarray]]


class EventsStage(Part):
    """What the autopilot decided in the step (waypoints reached or missed, a route
    complete) and the plant's new hull contacts, into events.jsonl and their counters; every
    vessel's mode at the start."""

    name = "events"

    def __init__(self, log: EventLog, counters: Metrics, autopilot: AutopilotStage,
                 plant: PlantStage, names: list[str]):
        self.log, self.counters, self.autopilot, self.plant = log, counters, autopilot, plant
        self.names, self.n = names, plant.world.n

    def start(self, t: float) -> None:
        ap = self.autopilot.autopilot
        for i in range(self.n):
            self.log.emit(t, "mode", self.names[i], mode=MODE_NAMES[ap.mode[i]],
                          reason="start")

    def step(self, t: float) -> None:
        a = self.autopilot
        if a.dropped:  # the breadcrumbs of the step's start
            self._autopilot_events(a.t_start, 0, a.dropped)
        if a.events > a.dropped:  # what the autopilot decided in the step
            self._autopilot_events(t, a.dropped, a.events)
        for c in self.plant.contacts:
            self.log.emit(t, "contact", self.names[c.a], other=self.names[c.b],
                          impact_speed_mps=c.impact_speed)
            self.counters.contacts[[i for i in (c.a, c.b) if i < self.n]] += 1
        self.log.keep()  # the events so far on disk now and then: a kill loses few

    def _autopilot_events(self, t: float, first: int, count: int) -> None:
        """Events first..count of the autopilot's buffer as events.jsonl lines and counts."""
        ap, m, log, ids = self.autopilot.autopilot, self.counters, self.log, self.names
        for kind, i, wp in ap.events[:, first:count].T.tolist():
            if kind in REACHED_RULES:
                log.emit(t, "waypoint_reached", ids[i], waypoint=wp, rule=REACHED_RULES[kind])
                m.reached[i] += 1
            elif kind in MISSED_RULES:
                log.emit(t, "waypoint_missed", ids[i], waypoint=wp, rule=MISSED_RULES[kind])
                m.missed[i] += 1
            else:
                log.emit(t, "mode", ids[i], mode=MODE_NAMES[ap.mode[i]],
                         reason="route complete")


class MetricsStage(Part):
    """The per-vessel accumulators of metrics.json (cross-track error, speed, follow
    distance and station keeping), every step."""

    name = "metrics"

    def __init__(self, metrics: Metrics, world: World, autopilot: Autopilot):
        self.m, self.world, self.autopilot = metrics, world, autopilot

    def step(self, t: float) -> None:
        self.m.update(t, self.world.eta, self.world.nu, self.autopilot)

    def metrics(self) -> dict:
        ap = self.autopilot
        return {"vessels": self.m.summary(ap.count, ap.followers)}


class TracksStage(Part):
    """A row of tracks.parquet per vessel (and per traffic ship) at the start and every
    `every` steps: pose, velocity, actuators, the autopilot's waypoint and asked speed, the
    6-DOF motions, and what the boats' own sensors say of their heading."""

    name = "tracks"

    def __init__(self, tracks: TrackRecorder, world: World, autopilot: Autopilot,
                 command: np.ndarray, names: list[str], *, every: int,
                 speed_asked: list[Source], headings: list[Source],
                 ships: Callable[[], tuple[list[int], list[str]]] | None):
        """speed_asked: who else asks some vessels' speed (the controller host of the
        networked ones); headings: sensors that read some vessels' IMU heading and GPS course
        (deg; NaN elsewhere; counted into their sensor metrics as they are read); ships(): the
        rows that hold traffic ships now and their classes."""
        self.tracks, self.world, self.autopilot, self.command = tracks, world, autopilot, command
        self.names, self.every, self.k = names, every, 0
        self.speed_asked, self.headings, self.ships = speed_asked, headings, ships

    def start(self, t: float) -> None:
        self._sample()

    def step(self, t: float) -> None:
        self.k += 1
        if self.k % self.every == 0:
            self._sample()

    def close(self) -> None:
        self.tracks.close()

    def _sample(self) -> None:
        w, ap, cmd = self.world, self.autopilot, self.command
        if self.ships is not None:
            rows, classes = self.ships()
            at = np.array(rows, dtype=np.int64)
            eta, nu = w.eta_all[at], w.nu_all[at]
            self.tracks.sample_ships(
                w.t, [self.names[i] for i in rows], classes,
                {"x": eta[:, 0], "y": eta[:, 1], "psi": eta[:, 2], "u": nu[:, 0],
                 "v": nu[:, 1], "r": nu[:, 2], "sog": np.hypot(nu[:, 0], nu[:, 1])})
        desired = ap.state[ApState.DESIRED_SPEED] * (1.0 - ap.state[ApState.AVOID_SPEED_CUT])
        for rows, read in self.speed_asked:
            desired[rows] = read()
        sensed = np.full((2, w.n), np.nan)
        for rows, read in self.headings:
            sensed[:, rows] = read()[:2]
        self.tracks.sample(w.t, {
            "x": w.eta[:, 0], "y": w.eta[:, 1], "psi": w.eta[:, 2],
            "u": w.nu[:, 0], "v": w.nu[:, 1], "r": w.nu[:, 2], "sog": w.sog,
            "throttle": cmd[Actuation.THROTTLE_PCT], "steering": np.degrees(w.prop.handlebar),
            "active_waypoint": ap.active, "desired_speed": desired,
            "z": w.vert[:, 0], "phi": w.vert[:, 1], "theta": w.vert[:, 2],
            "wave_elevation": w.wave_elevation(), "heading_imu": sensed[0],
            "course_gps": sensed[1],
        })
