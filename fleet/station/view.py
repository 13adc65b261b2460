"""`fleet view RUN_DIR`: a finished run folder replayed in the station's page.

The page is the live station's (fleet/station/page/) with a time slider, play and pause and a
speed instead of the controls. Each page has a clock of its own: it plays at its speed and
jumps where its slider is put; the server sends it the state at its clock at STATE_HZ, and
with a jump the last TRAIL_S of each vessel's track. What it shows comes from the folder:
tracks.parquet (poses and the waypoint each vessel steered to), scenario.yaml (routes and
their radius of acceptance, vessel types, the coastline), events.jsonl (contacts, failsafes)
and links.parquet (the share of each link's datagrams lost over the last LOSS_WINDOW_S).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from fleet.config.scenario import ScenarioError, load_scenario, route_ned
from fleet.networked.exchange import Topology
from fleet.sim.coastline import land_rings
from fleet.station.station import LOSS_WINDOW_S, STATE_HZ, WAYPOINTS_SHOWN, ship_entry, vessel_list
from fleet.station.web import Pace, Page, WebServer

TRAIL_S = 120.0  # of track sent with a jump
TRAIL_POINTS = 240  # at most, per vessel
SPEED_RANGE = (0.1, 100.0)  # the replay speeds a page may ask for
START_SPEED = 5.0


class ViewError(Exception):
    """A folder that cannot be replayed: the message says what is missing."""


def _table(path: Path) -> dict:
    with open(path, "rb") as f:  # one open file (docs/outputs.md)
        return pq.read_table(f).to_pydict()


@dataclass
class Clock:
    """One page's replay clock."""

    wall: float  # when it was last advanced
    t: float = 0.0
    playing: bool = False
    speed: float = START_SPEED
    jumped: bool = True  # the next state starts the page's tracks again, with a trail


class Replay:
    def __init__(self, run_dir: Path, address: tuple[str, int]):
        for name in ("tracks.parquet", "scenario.yaml"):
            if not (run_dir / name).is_file():
                raise ViewError(f"{run_dir}: no {name} (a run folder is what fleet run and "
                                "fleet serve write)")
        try:
            sc = load_scenario(run_dir / "scenario.yaml")
        except ScenarioError as exc:
            raise ViewError("; ".join(exc.problems)) from None
        self.sc, self.vessels = sc, sc.all_vessels()
        self.ids = [v.id for v in self.vessels]
        self.tracks = self._tracks(run_dir / "tracks.parquet")
        self.duration = max((float(tr["t"][-1]) for tr in self.tracks.values() if len(tr["t"])),
                            default=0.0)
        origin = sc.origin_frame()
        self.routes = [route_ned(v, origin) for v in self.vessels]
        contacts, self.failsafes = _events(run_dir / "events.jsonl")
        self.contacts = [(when, *self._at(vid, when)) for when, vid in contacts
                         if vid in self.tracks]
        self.links = _links(run_dir / "links.parquet")
        top = Topology.of(self.vessels, sc.links, False)
        self.router = dict(zip(top.wifi, top.routers, strict=True))
        self.hello = json.dumps({"type": "hello", "mode": "replay", "scenario": sc.name,
                                 "duration_s": self.duration, "land": land_rings(sc),
                                 "vessels": vessel_list(self.vessels, set())})
        self.web = WebServer(address, self._open, self._message)
        self.clocks: dict[Page, Clock] = {}

    def _tracks(self, path: Path) -> dict[str, dict[str, np.ndarray]]:
        """Our vessels' tracks; the traffic's ships' go into self.ships (with their class)."""
        t = _table(path)
        names, code = np.unique(np.array(t["vessel"], dtype=object), return_inverse=True)
        order = np.argsort(code, kind="stable")  # each vessel's rows together, in time order
        bounds = np.searchsorted(code[order], np.arange(len(names) + 1))
        columns = {k: np.asarray(t[k], dtype=float)[order]
                   for k in ("t", "x", "y", "psi", "sog", "active_waypoint")}
        classes = np.array(t["class"], dtype=object)[order] if "class" in t else None
        out = {}
        self.ships: dict[str, tuple[str, dict[str, np.ndarray]]] = {}
        for k, vid in enumerate(names.tolist()):
            rows = slice(bounds[k], bounds[k + 1])
            cols = {c: v[rows] for c, v in columns.items()}
            if vid in self.ids:
                out[vid] = cols
            elif classes is not None:
                self.ships[vid] = (str(classes[bounds[k]]), cols)
        for vid in self.ids:
            if vid not in out:
                raise ViewError(f"{path}: no track of vessel {vid!r}")
        return out

    def _ships_at(self, t: float) -> list[dict]:
        """The ships in the world at t (between their first and last samples), each of its
        class's size (a class the scenario does not define: a 10 m boat)."""
        classes = self.sc.traffic.classes if self.sc.traffic is not None else {}
        out = []
        for vid, (kind, tr) in self.ships.items():
            if not tr["t"][0] <= t <= tr["t"][-1]:
                continue
            k = max(int(np.searchsorted(tr["t"], t, side="right")) - 1, 0)
            c = classes.get(kind)
            out.append(ship_entry(vid, kind, float(tr["x"][k]), float(tr["y"][k]),
                                  float(tr["psi"][k]), float(tr["sog"][k]),
                                  c.length_m if c else 10.0, c.beam_m if c else 4.0))
        return out

    def _at(self, vid: str, t: float) -> tuple[float, float]:
        tr = self.tracks[vid]
        k = max(int(np.searchsorted(tr["t"], t, side="right")) - 1, 0)
        return round(float(tr["x"][k]), 1), round(float(tr["y"][k]), 1)

    # -- pages --------------------------------------------------------------------------------
    def _open(self, page: Page) -> None:
        self.clocks[page] = Clock(wall=time.monotonic())
        self.web.send(page, self.hello)

    def _message(self, page: Page, m: dict) -> bool:
        c = self.clocks.get(page)
        kind = m["type"]
        if c is None:
            return False
        if kind in ("play", "pause"):
            c.playing = kind == "play"
        elif kind == "speed" and _finite(m.get("speed")):
            c.speed = min(max(float(m["speed"]), SPEED_RANGE[0]), SPEED_RANGE[1])
        elif kind == "seek" and _finite(m.get("t")):
            c.t, c.jumped = min(max(float(m["t"]), 0.0), self.duration), True
        else:
            return False
        return True

    def serve(self) -> None:
        """Until interrupted (KeyboardInterrupt goes to the caller)."""
        pace = Pace(STATE_HZ)
        try:
            while True:
                self.web.poll(max(0.0, pace.next - time.monotonic()))
                now = time.monotonic()
                if not pace.due(now):
                    continue
                for page in self.web.open_pages:
                    c = self.clocks[page]
                    if c.playing:
                        c.t = min(c.t + (now - c.wall) * c.speed, self.duration)
                        c.playing = c.t < self.duration
                    c.wall = now
                    self.web.send(page, json.dumps(self.state(c.t, c.jumped)))
                    c.jumped = False
                for page in [p for p in self.clocks if p not in self.web.pages.values()]:
                    del self.clocks[page]
        finally:
            self.web.close()

    # -- the state at a time ------------------------------------------------------------------
    def state(self, t: float, jumped: bool) -> dict:
        vessels = []
        for i, v in enumerate(self.vessels):
            tr = self.tracks[v.id]
            k = max(int(np.searchsorted(tr["t"], t, side="right")) - 1, 0)
            s = {"id": v.id, "x": round(float(tr["x"][k]), 2), "y": round(float(tr["y"][k]), 2),
                 "psi": round(float(tr["psi"][k]), 4), "sog": round(float(tr["sog"][k]), 2),
                 "failsafe": _within(self.failsafes.get(v.id, []), t)}
            route = self.routes[i]
            if route is not None:
                ahead = int(tr["active_waypoint"][k])
                s["wps"] = route[ahead:ahead + WAYPOINTS_SHOWN].round(1).tolist()
                s["ra"] = v.autopilot.r_a_m
            if i in self.router:
                s["link"] = {"to": self.ids[self.router[i]],
                             "loss": round(self._loss(v.id, t), 3)}
            if jumped:
                lo = int(np.searchsorted(tr["t"], t - TRAIL_S))
                step = max(1, (k - lo) // TRAIL_POINTS)
                s["trail"] = np.stack([tr["x"][lo:k:step], tr["y"][lo:k:step]],
                                      1).round(1).tolist()
            vessels.append(s)
        shown = [[x, y] for when, x, y in self.contacts if when <= t] if jumped else \
            [[x, y] for when, x, y in self.contacts if t - 1.0 / STATE_HZ < when <= t]
        return {"type": "state", "t": round(t, 2), "reset": jumped, "vessels": vessels,
                "ships": self._ships_at(t), "contacts": shown, "panels": []}

    def _loss(self, link: str, t: float) -> float:
        times, lost = self.links.get(link, (None, None))
        if times is None:
            return 0.0
        lo, hi = np.searchsorted(times, [t - LOSS_WINDOW_S, t])
        return float(lost[lo:hi].mean()) if hi > lo else 0.0


def _finite(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _within(spans: list[tuple[float, float]], t: float) -> bool:
    return any(a <= t < b for a, b in spans)


def _events(path: Path) -> tuple[list, dict]:
    """Contacts (t, vessel) and each vessel's failsafe spans, from events.jsonl (none
    without the file)."""
    contacts, failsafes, since = [], {}, {}
    if not path.is_file():
        return contacts, failsafes
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            e = json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut by an interrupted run
        if e.get("type") == "contact":
            contacts.append((e["t"], e["vessel"]))
        elif e.get("type") == "failsafe":
            if e.get("state") == "active":
                since[e["vessel"]] = e["t"]
            elif e["vessel"] in since:
                failsafes.setdefault(e["vessel"], []).append((since.pop(e["vessel"]), e["t"]))
    for vid, t0 in since.items():
        failsafes.setdefault(vid, []).append((t0, math.inf))
    return contacts, failsafes


def _links(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Per link, the times of its datagrams and whether each was lost."""
    if not path.is_file():
        return {}
    t = _table(path)
    names = np.array(t["link"], dtype=object)
    times = np.asarray(t["t"], dtype=float)
    lost = ~np.asarray(t["delivered"], dtype=bool)
    return {name: (times[names == name], lost[names == name]) for name in set(t["link"])}
