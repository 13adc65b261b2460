"""The vessels on a marine network: which vessels are on it, and the network that samples
their instruments (fleet.marine.instruments) when an output is due and hands the readings to
the NMEA 2000 bus (fleet.marine.n2k) and the NMEA 0183 server (fleet.marine.n0183).
"""

from __future__ import annotations

from pathlib import Path

from fleet.config.scenario import Scenario, VesselConfig
from fleet.config.serving import Nmea2000Settings
from fleet.loop import Part
from fleet.marine.instruments import Instruments
from fleet.marine.n0183 import Nmea0183Server
from fleet.marine.n2k import MarineError, Nmea2000Bus

__all__ = ["Marine", "MarineError", "bus_vessels", "nmea0183_vessels", "wanted"]


def bus_vessels(sc: Scenario, vessels: list[VesselConfig]) -> list[int]:
    """The vessels on the NMEA 2000 bus: those that say so, else all when the scenario has
    an nmea2000 section."""
    return [i for i, v in enumerate(vessels)
            if (v.nmea2000 if v.nmea2000 is not None else sc.nmea2000 is not None)]


def nmea0183_vessels(sc: Scenario, vessels: list[VesselConfig]) -> list[int]:
    s = sc.nmea0183
    if s is None:
        return []
    ids = [v.id for v in vessels]
    return [ids.index(s.vessel)] if s.vessel is not None else list(range(len(vessels)))


def wanted(sc: Scenario, vessels: list[VesselConfig], serving: bool) -> bool:
    """Whether the run has a marine network."""
    return bool(bus_vessels(sc, vessels)) or (serving and sc.nmea0183 is not None)


class Marine(Part):
    """The run's marine network: the bus vessels' and the NMEA 0183 vessels' instruments,
    sampled when their output is due, and that output (a stage of the step)."""

    name = "marine"

    def __init__(self, sc: Scenario, vessels: list[VesselConfig], world, emit, serving: bool):
        """emit(t, kind, vessel_index, **fields): an event into the run's events.jsonl. Its
        bus is open and its ports bound; nothing is sent before open()."""
        on_bus = bus_vessels(sc, vessels)
        on_0183 = nmea0183_vessels(sc, vessels) if serving else []
        rows = sorted(set(on_bus) | set(on_0183))
        self.instruments = Instruments(sc, world, rows)
        column = {i: c for c, i in enumerate(rows)}
        self.bus, self.n0183, self.closed = None, None, False
        try:
            if on_bus:
                self.bus = Nmea2000Bus(sc, sc.nmea2000 or Nmea2000Settings(), vessels, on_bus,
                                       [column[i] for i in on_bus], emit)
            if on_0183:
                self.n0183 = Nmea0183Server(sc, vessels, on_0183,
                                            [column[i] for i in on_0183], emit)
        except BaseException:
            self.close()
            raise

    def open(self, out_dir: Path | None) -> None:
        """The bus's log opened in out_dir and its addresses claimed."""
        if self.bus is not None:
            self.bus.open(out_dir)

    def step(self, t: float) -> None:
        due = [x for x in (self.bus, self.n0183) if x is not None and x.due(t)]
        if due:
            self.instruments.update(t)
            for x in due:
                x.publish(t, self.instruments.r)

    def metrics(self) -> dict:
        out = {}
        if self.bus is not None:
            out["nmea2000"] = self.bus.metrics()
        if self.n0183 is not None:
            out["nmea0183"] = self.n0183.metrics()
        return out

    def close(self) -> None:
        """Idempotent: the run closes it at its end, a server that failed to start too."""
        if not self.closed:
            for x in (self.bus, self.n0183):
                if x is not None:
                    x.close()
        self.closed = True
