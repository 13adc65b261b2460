"""One world step as an ordered list of stages, and the loop that runs them.

A stage is one part of the step (the autopilot, the plant, the exchange over the links, the
traffic, the encounters, ..., the recording) behind one small interface: `start(t)` once
before the first step, `step(t)` every step at the world's time as the stage runs, then
`close()` and `metrics()`. PIPELINE is their order, written once: whoever adds a stage (fleet
run, fleet serve, a test) gets it in its place. docs/architecture.md is drawn from PIPELINE
and the stage classes that declare its names (fleet.outputs.pipeline_doc; a test keeps it
current).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Protocol

# The stages of one world step, in the order they run; a run has those its scenario needs.
PIPELINE: tuple[tuple[str, str], ...] = (
    ("sensing", "the sensed vessels' estimates of their own state, from their sensors"),
    ("autopilot", "guidance and control of the vessels it steers, into the command"),
    ("plant", "World.step(command): propulsion, hull, pose, hull contacts; t moves on by dt"),
    ("traffic", "SUMO's ships at the world's new time, into the world's kinematic rows"),
    ("events", "the step's waypoint, mode and contact events and their counters"),
    ("encounters", "closest approaches between every pair within range, by rank"),
    ("judge", "each encounter judged against the rules of the road"),
    ("exchange", "networked vessels: datagrams delivered, boards sense, the controller "
     "polls and steers; what the boards drive into the command for the next step"),
    ("metrics", "cross-track error, follow distance, station keeping"),
    ("ais", "the transponders' reports that are due, and the AIS picture"),
    ("helm", "the COLREGs helms decide on the AIS picture (applied from the next step)"),
    ("marine", "the marine instruments sampled and sent on NMEA 2000 and 0183"),
    ("tracks", "a row of tracks.parquet every outputs.track_interval_s"),
    ("mavlink", "fleet serve: each vessel's MAVLink endpoint streams and times out "
     "(links.mavlink.Endpoint.tick)"),
    ("nmea0183-in", "fleet serve: what chart plotters send in NMEA 0183 "
     "(fleet.marine.n0183.Nmea0183Server.poll)"),
    ("station", "fleet serve --web: the operator station's pages "
     "(fleet.station.station.Station.poll)"),
    ("foxglove", "fleet serve --foxglove: the fleet published to Foxglove "
     "(fleet.station.foxglove.FoxgloveLive.poll)"),
    ("pace", "fleet serve: the wall clock waited for, ground stations' messages delivered"),
)
ORDER = [name for name, _ in PIPELINE]


class Stage(Protocol):
    name: str  # one of PIPELINE's

    def start(self, t: float) -> None: ...

    def step(self, t: float) -> None: ...

    def close(self) -> None: ...

    def metrics(self) -> dict:
        """What the stage adds to metrics.json: per vessel under "vessels" ({id: {...}}),
        anything else at the top."""
        ...


class Part:
    """A stage's defaults: nothing to start, step, close or report."""

    name = ""

    def start(self, t: float) -> None:
        pass

    def step(self, t: float) -> None:
        pass

    def close(self) -> None:
        pass

    def metrics(self) -> dict:
        return {}


class Callback(Part):
    """A stage that is one call, call(t), every step: a part whose step is all it has (fleet
    serve's station), or a caller's own look at the world at its place (Loop.add_after)."""

    def __init__(self, call: Callable[[float], None], name: str = "callback"):
        self.call, self.name = call, name

    def step(self, t: float) -> None:
        self.call(t)


class Loop:
    def __init__(self, clock: Callable[[], float]):
        """clock(): the world's time, read as each stage runs (the plant moves it on)."""
        self.clock = clock
        self.stages: list[Stage] = []

    def add(self, stage: Stage) -> Stage:
        """stage in its place of PIPELINE (one of each name)."""
        if stage.name not in ORDER or self.has(stage.name):
            raise ValueError(f"stage {stage.name!r}: not in PIPELINE, or there already")
        rank = ORDER.index(stage.name)
        at = next((k for k, s in enumerate(self.stages)
                   if s.name in ORDER and ORDER.index(s.name) > rank), len(self.stages))
        self.stages.insert(at, stage)
        return stage

    def stage(self, name: str) -> Stage:
        for s in self.stages:
            if s.name == name:
                return s
        raise KeyError(f"no stage {name!r} in this run ({', '.join(self.names)})")

    def has(self, name: str) -> bool:
        return name in self.names

    @property
    def names(self) -> list[str]:
        return [s.name for s in self.stages]

    def add_after(self, name: str, stage: Stage) -> Stage:
        """A stage of the caller's own (not in PIPELINE) right after the named one: a test
        looks at the world at that point of every step in this way."""
        self.stages.insert(self.names.index(name) + 1, stage)
        return stage

    def start(self) -> None:
        for s in self.stages:
            s.start(self.clock())

    def step(self) -> None:
        for s in self.stages:
            s.step(self.clock())

    def close(self) -> None:
        """Every stage closed, in order, even when one raises (the first error goes on)."""
        error = None
        for s in self.stages:
            try:
                s.close()
            except BaseException as exc:  # the others still close their files and processes
                error = error or exc
        if error is not None:
            raise error

    def metrics(self, order: Iterable[str]) -> dict:
        """The stages' metrics merged in the order given (the names of stages this run may
        lack are passed over): per vessel into "vessels", the rest at the top."""
        out: dict = {}
        for name in order:
            if not self.has(name):
                continue
            m = dict(self.stage(name).metrics())
            for vid, entry in m.pop("vessels", {}).items():
                out.setdefault("vessels", {}).setdefault(vid, {}).update(entry)
            out.update(m)
        return out
