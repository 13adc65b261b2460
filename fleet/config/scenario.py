"""Scenario files: the YAML schema (pydantic) and a loader whose errors name file, line, field.

A scenario is the whole input of a run: name, seed, duration, dt, geodetic origin,
environment, vessels (type, start pose, route or follow target, autopilot settings, control
loop), groups of vessels repeated on a grid (large fleets), and outputs. Positions are local
NED metres from the origin (x north, y east) or geodetic {lat, lon}.
"""

from __future__ import annotations

import datetime
import itertools
import re
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import yaml
from pydantic import (
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from fleet.autopilot.settings import AutopilotSettings, FollowSettings
from fleet.config.links import ControllerMode, Links
from fleet.config.sea import Environment
from fleet.config.serving import MavlinkSettings, Nmea0183Settings, Nmea2000Settings
from fleet.config.sumo_net import check
from fleet.config.traffic import (
    TRAFFIC_MMSI_BLOCK,
    AisSettings,
    ColregsScoring,
    EncounterRanges,
    Traffic,
)
from fleet.schema import (
    MAX_DEPTH,
    MAX_SCENARIO_BYTES,
    MAX_SEED,
    MAX_VESSELS,
    MAX_WAYPOINTS,
    Strict,
    TooLarge,
    loopback_address,
    read_limited,
)
from fleet.sim.geo import Origin
from vessels.catalog import CATALOG


class Geodetic(Strict):
    lat: float = Field(ge=-90, le=90, description="degrees, WGS84")
    lon: float = Field(ge=-180, le=180, description="degrees, WGS84")


class PointSpec(Strict):
    """A position as a mapping: {x, y} in local NED metres or {lat, lon} in degrees."""

    x: float | None = Field(None, description="metres north of the origin")
    y: float | None = Field(None, description="metres east of the origin")
    lat: float | None = Field(None, ge=-90, le=90, description="degrees north, WGS84")
    lon: float | None = Field(None, ge=-180, le=180, description="degrees east, WGS84")

    @model_validator(mode="after")
    def _one_pair(self) -> PointSpec:
        local = self.x is not None and self.y is not None
        geo = self.lat is not None and self.lon is not None
        given = sum(v is not None for v in (self.x, self.y, self.lat, self.lon))
        if not ((local or geo) and given == 2):
            raise ValueError("a position is {x: .., y: ..} or {lat: .., lon: ..}")
        return self


# A vessel without an MMSI of its own gets the lowest free one from here (265: Sweden's
# maritime identification digits; 265 9xx xxx is not given to ships here).
DEFAULT_MMSI_FIRST = 265_900_001
XY = Annotated[tuple[float, float], Field(description="[x north m, y east m]")]


Point = XY | PointSpec


class Start(Strict):
    x: float | None = Field(None, description="metres north of the origin (default 0)")
    y: float | None = Field(None, description="metres east of the origin (default 0)")
    lat: float | None = Field(
        None, ge=-90, le=90, description="degrees north, WGS84 (with lon, in place of x and y)")
    lon: float | None = Field(None, ge=-180, le=180, description="degrees east, WGS84")
    heading_deg: float = Field(0.0, description="degrees clockwise from north")
    speed_mps: float = Field(
        0.0, ge=0, description="surge speed at t = 0 (the engines that run hold it)")
    engine_running: bool | None = Field(
        None, description="default: running, except on a networked Rescuerunner, whose "
        "controller starts it with RRstart")

    @model_validator(mode="after")
    def _one_form(self) -> Start:
        if (self.lat is None) != (self.lon is None):
            raise ValueError("give lat and lon together (or x and y)")
        if self.lat is None:
            self.x, self.y = self.x or 0.0, self.y or 0.0
        elif self.x is not None or self.y is not None:
            raise ValueError("a start is {x: .., y: ..} or {lat: .., lon: ..}, not both")
        return self


class Route(Strict):
    waypoints: list[Point] = Field(
        min_length=1, max_length=MAX_WAYPOINTS, description="in order: [x, y] pairs (m), "
        "{x, y} or {lat, lon} (thesis 3.1.1)")


class VesselConfig(Strict):
    id: str = Field(
        pattern=r"^[A-Za-z0-9_.-]+$", max_length=64, description="unique; names the vessel in "
        "every output")
    type: str = Field(
        description="a type of the catalog (docs/vessels.md): egoboat or rescuerunner")
    start: Start = Field(Start(), description="pose and speed at t = 0")
    route: Route | None = Field(None, description="a predefined route (thesis 3.1.1)")
    follow: FollowSettings | None = Field(
        None, description="Follow me behind another vessel instead of a route (thesis 3.1.2)")
    autopilot: AutopilotSettings = Field(
        AutopilotSettings(), description="the thesis's guidance and control")
    control_loop: Literal["ideal", "networked"] = Field(
        "ideal", description="ideal: the autopilot reads the true state every physics step; "
        "networked: the controller on the router's boat polls the boards and sends setNav "
        "over the simulated link (links:)")
    controller: ControllerMode | None = Field(
        None, description="networked only: what the controller does with this vessel; default "
        "its route or follow target (auto)")
    sysid: int | None = Field(
        None, ge=1, le=254, description="its MAVLink system id in fleet serve (default: its "
        "position in the vessel list, from 1)")
    mmsi: int | None = Field(
        None, ge=200_000_000, le=799_999_999, description="its AIS identity (default: the "
        f"lowest free one from {DEFAULT_MMSI_FIRST})")
    dynamics: Literal["3dof", "6dof"] | None = Field(
        None, description="6dof: it heaves, rolls and pitches too (default: its type's, "
        "3dof for both types)")
    contact_group: str | None = Field(
        None, pattern=r"^[A-Za-z0-9_.-]+$", description="hulls of the same contact group "
        "pass through each other (a benchmark's targets that must hold their courses, as "
        "fleet colregs's do); every other pair touches")
    nmea2000: bool | None = Field(
        None, description="a node on the NMEA 2000 bus (default: every vessel when the "
        "scenario has an nmea2000 section, none otherwise)")

    @field_validator("type")
    @classmethod
    def _known_type(cls, v: str) -> str:
        if v not in CATALOG:
            known = ", ".join(sorted(CATALOG))
            raise ValueError(f"unknown vessel type {v!r}; known types: {known}")
        return v


class Group(Strict):
    """`count` copies of a set of vessels, placed on a grid; ids become PREFIX0007-ID."""

    count: int = Field(ge=1, le=100_000, description="how many copies")
    id_prefix: str = Field(
        "g", pattern=r"^[A-Za-z0-9_.-]*$", description="a copy's ids are PREFIX0007-ID")
    spacing_m: float = Field(300.0, gt=0, description="grid spacing between copies")
    columns: int = Field(
        32, ge=1, description="copies in a row of the grid (east), then the next row (north)")
    vessels: list[VesselConfig] = Field(
        min_length=1, description="the vessels copied; follow leaders among them are renamed with "
        "them")


class Outputs(Strict):
    track_interval_s: float = Field(0.2, gt=0, description="sampling of tracks.parquet")
    plots: bool = Field(True, description="draw plots/ when the run ends")
    plot_vessels_max: int = Field(12, ge=0, description="speed plots for at most this many")
    station_settle_s: float = Field(
        60.0, ge=0, description="a follower's station is judged after this long "
        "(mean_follow_distance_settled_m, station_held)")
    station_tolerance_pct: float = Field(
        20.0, gt=0, description="station_held: the settled mean follow distance within this of "
        "the set distance; station_recovery_s: back within this after an outage")


SCHEMA_VERSION = 1  # today's; a file that leaves it out is of this version


class Scenario(Strict):
    schema_version: Literal[1] = Field(
        SCHEMA_VERSION, description="the version of the schema the file is written for")
    name: str = Field(
        pattern=r"^[A-Za-z0-9_.-]+$", max_length=80, description="names the run and its folder")
    description: str = Field("", description="free text")
    seed: int = Field(
        0, ge=0, le=MAX_SEED, description="the run's seed: every random stream (sensors, "
        "radio, sea, traffic) is spawned from it")
    duration: float = Field(gt=0, le=7 * 24 * 3600, description="seconds")
    dt: float = Field(0.02, gt=0, le=0.1, description="physics step, seconds")
    origin: Geodetic = Field(
        Geodetic(lat=57.6742, lon=11.8385), description="the local NED frame's origin (default: "
        "Långedrag, where the thesis tested)")
    date: datetime.date = Field(
        datetime.date(2015, 6, 1), description="the day of the run: the Earth's magnetic field "
        "at the origin is the World Magnetic Model's for it")
    environment: Environment = Field(
        Environment(), description="the sea: current, wind and waves (calm by default)")
    vessels: list[VesselConfig] = Field([], description="the fleet")
    groups: list[Group] = Field(
        [], description="large fleets: copies of a set of vessels on a grid")
    links: Links = Field(
        Links(), description="the network of the networked vessels (docs/links.md)")
    mavlink: MavlinkSettings = Field(
        MavlinkSettings(), description="fleet serve's MAVLink endpoints (docs/mavlink.md)")
    nmea2000: Nmea2000Settings | None = Field(
        None, description="every vessel a node on an NMEA 2000 bus (docs/marine.md); none by "
        "default")
    nmea0183: Nmea0183Settings | None = Field(
        None, description="fleet serve: NMEA 0183 over IP (docs/marine.md); none by default")
    outputs: Outputs = Field(Outputs(), description="what the run folder holds")
    encounters: EncounterRanges = Field(
        EncounterRanges(), description="closest approaches reported as events (docs/traffic.md)")
    colregs: ColregsScoring = Field(
        ColregsScoring(), description="how encounters are judged against the rules of the road "
        "(docs/traffic.md)")
    ais: AisSettings = Field(
        AisSettings(), description="every vessel's AIS transponder (docs/traffic.md)")
    traffic: Traffic | None = Field(
        None, description="SUMO's ships (docs/traffic.md); none by default")
    coastline: str | None = Field(
        None, description="GeoJSON of the land (Polygons, lon/lat) for the station's chart "
        "(fleet serve --web, fleet view); relative to the scenario file")

    @model_validator(mode="after")
    def _not_too_many(self) -> Scenario:
        total = len(self.vessels) + sum(g.count * len(g.vessels) for g in self.groups)
        if total > MAX_VESSELS:
            raise ValueError(f"{total} vessels with the groups' copies, more than "
                             f"{MAX_VESSELS}, the limit")
        return self

    def all_vessels(self) -> list[VesselConfig]:
        """The vessels with every group expanded, each copy shifted to its grid cell."""
        out = list(self.vessels)
        origin = self.origin_frame()
        for g in self.groups:
            ids = {v.id for v in g.vessels}
            for k in range(g.count):
                dx = (k // g.columns) * g.spacing_m
                dy = (k % g.columns) * g.spacing_m
                prefix = f"{g.id_prefix}{k:04d}-"
                for v in g.vessels:
                    out.append(_shifted(v, prefix, ids, dx, dy, origin))
        return out

    def origin_frame(self) -> Origin:
        return Origin(self.origin.lat, self.origin.lon)


def _moved(p: Start | PointSpec, dx: float, dy: float, origin: Origin) -> dict:
    """The fields of position p moved dx m north and dy m east, in the form it was given."""
    if p.lat is None:
        return {"x": p.x + dx, "y": p.y + dy}
    x, y = origin.to_ned(p.lat, p.lon)
    lat, lon = origin.to_geodetic(np.array([x + dx]), np.array([y + dy]))
    return {"lat": float(lat[0]), "lon": float(lon[0])}


def _shifted(v: VesselConfig, prefix: str, group_ids: set[str], dx: float, dy: float,
             origin: Origin) -> VesselConfig:
    start = v.start.model_copy(update=_moved(v.start, dx, dy, origin))
    update: dict = {"id": prefix + v.id, "start": start}
    if v.route is not None:
        shifted = [(p[0] + dx, p[1] + dy) if isinstance(p, tuple)
                   else PointSpec(**_moved(p, dx, dy, origin)) for p in v.route.waypoints]
        update["route"] = Route(waypoints=shifted)
    if v.follow is not None and v.follow.leader in group_ids:
        update["follow"] = v.follow.model_copy(update={"leader": prefix + v.follow.leader})
    return v.model_copy(update=update)


# -- resolving positions ----------------------------------------------------------------------
def point_ned(p: XY | PointSpec, origin: Origin) -> tuple[float, float]:
    if isinstance(p, tuple):
        return p
    if p.x is not None:
        return (p.x, p.y)
    return origin.to_ned(p.lat, p.lon)


def start_ned(s: Start, origin: Origin) -> tuple[float, float]:
    if s.lat is not None and s.lon is not None:
        return origin.to_ned(s.lat, s.lon)
    return (s.x, s.y)


def route_ned(v: VesselConfig, origin: Origin) -> np.ndarray | None:
    if v.route is None:
        return None
    return np.array([point_ned(p, origin) for p in v.route.waypoints], dtype=np.float64)


def vessel_mmsis(vessels: list[VesselConfig]) -> list[int]:
    """Each vessel's AIS MMSI: its own, else the lowest free one from DEFAULT_MMSI_FIRST."""
    taken = {v.mmsi for v in vessels if v.mmsi is not None}
    free = (k for k in itertools.count(DEFAULT_MMSI_FIRST) if k not in taken)
    return [v.mmsi if v.mmsi is not None else next(free) for v in vessels]


def mavlink_sysids(vessels: list[VesselConfig]) -> list[int]:
    """Each vessel's MAVLink sysid: its own, else the lowest free one from 1 (0: none left)."""
    taken = {v.sysid for v in vessels if v.sysid is not None}
    free = (k for k in range(1, 255) if k not in taken)
    return [v.sysid if v.sysid is not None else next(free, 0) for v in vessels]


class ScenarioError(Exception):
    """One or more problems, each as 'FILE:LINE: field: what is wrong'."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


def _field_path(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "(top level)"


def _line_of(node: yaml.Node | None, loc: tuple) -> int:
    """1-based line of the deepest YAML node the location reaches."""
    line = node.start_mark.line + 1 if node is not None else 1
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            match = next((v for k, v in node.value if k.value == part), None)
            if match is None:
                key = next((k for k, _ in node.value if k.value == part), None)
                if key is None:
                    continue  # a pydantic union tag or a missing key: stay on this node
                match = key
            node = match
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int):
            if part >= len(node.value):
                break
            node = node.value[part]
        else:
            continue
        line = node.start_mark.line + 1
    return line


_UNION_TAG = re.compile(r"^(tuple|list|dict|function-|PointSpec|json-or-python)")


def _message(err: dict) -> str:
    if err["type"] == "extra_forbidden":
        return "unknown field"
    if err["type"] == "missing":
        return "required field is missing"
    if err["type"] == "string_pattern_mismatch":
        return "use letters, digits, '_', '.' and '-' only"
    return err["msg"].removeprefix("Value error, ")


_BRANCH_MISMATCH = {"model_type", "dict_type", "tuple_type", "model_attributes_type"}


def _union_resolved(errors: list[dict]) -> list[tuple[tuple, str]]:
    """Located messages, one per problem: a value that may take one of several forms (a
    waypoint: [x, y], {x, y} or {lat, lon}) fails every form; report the form it came closest
    to (the deepest error), or say which forms are allowed when it fits none of them."""
    located = [(tuple(p for p in e["loc"] if not (isinstance(p, str) and _UNION_TAG.match(p))),
                e) for e in errors]
    out = []
    for loc, err in located:
        if err["type"] in _BRANCH_MISMATCH:
            if any(other[:len(loc)] == loc and e2["type"] not in _BRANCH_MISMATCH
                   for other, e2 in located):
                continue
            if len(loc) >= 2 and loc[-2] == "waypoints":
                out.append((loc, "a waypoint is [x, y], {x: .., y: ..} or {lat: .., lon: ..}"))
                continue
        out.append((loc, _message(err)))
    return out


Problems = list[tuple[tuple, str]]  # (the field's location, what is wrong with it)


def _where(sc: Scenario, i: int, *field) -> tuple:
    """Where vessel i of all_vessels() is written: its entry, or the groups."""
    return ("vessels", i, *field) if i < len(sc.vessels) else ("groups",)


def _identities(sc: Scenario, vessels: list[VesselConfig]) -> Problems:
    """Every vessel's id, MMSI and sysid its own; ours outside the traffic's MMSI block."""
    problems: Problems = []
    seen: set[str] = set()
    for i, v in enumerate(vessels):
        if v.id in seen:
            problems.append((_where(sc, i, "id"), f"duplicate vessel id {v.id!r}"))
        seen.add(v.id)
    mmsis: dict[int, str] = {}
    for i, v in enumerate(vessels):
        if v.mmsi is None:
            continue
        if v.mmsi in mmsis:
            problems.append((_where(sc, i, "mmsi"),
                             f"AIS MMSI {v.mmsi} is given to {mmsis[v.mmsi]} too"))
        mmsis[v.mmsi] = v.id
    if sc.traffic is not None:
        first = sc.traffic.mmsi_first
        for i, (v, mmsi) in enumerate(zip(vessels, vessel_mmsis(vessels), strict=True)):
            if first <= mmsi < first + TRAFFIC_MMSI_BLOCK:
                loc = _where(sc, i, "mmsi") if v.mmsi is not None and i < len(sc.vessels) \
                    else ("traffic", "mmsi_first")
                problems.append((loc, f"AIS MMSI {mmsi} of {v.id} is in the traffic ships' "
                                 f"block {first}-{first + TRAFFIC_MMSI_BLOCK - 1}"))
    if sc.colregs.safe_cpa_m < sc.encounters.near_miss_m:
        problems.append((("colregs", "safe_cpa_m"), f"colregs.safe_cpa_m ({sc.colregs.safe_cpa_m})"
                         f" is inside encounters.near_miss_m ({sc.encounters.near_miss_m})"))
    sysids = [v.sysid for v in vessels if v.sysid is not None]
    for k in sorted({k for k in sysids if sysids.count(k) > 1}):
        problems.append((("vessels",), f"sysid {k} is given to more than one vessel"))
    if not vessels:
        problems.append((("vessels",), "a scenario needs at least one vessel"))
    return problems


def _templates(sc: Scenario) -> list[tuple[tuple, VesselConfig, set[str]]]:
    """Each vessel as written (the top level's, each group's), with where it is written and
    the ids its follow target may name."""
    top_ids = {v.id for v in sc.vessels}
    out = [(("vessels", i), v, top_ids) for i, v in enumerate(sc.vessels)]
    out += [(("groups", gi, "vessels", vi), v, top_ids | {w.id for w in g.vessels})
            for gi, g in enumerate(sc.groups) for vi, v in enumerate(g.vessels)]
    return out


def _follow_targets(sc: Scenario) -> Problems:
    problems: Problems = []
    for loc, v, known in _templates(sc):
        if v.route is not None and v.follow is not None:
            problems.append(((*loc, "follow"), "give a route or a follow target, not both"))
        if v.follow is not None:
            if v.follow.leader == v.id:
                problems.append(((*loc, "follow", "leader"), "a vessel cannot follow itself"))
            elif v.follow.leader not in known:
                problems.append(((*loc, "follow", "leader"),
                                 f"no vessel with id {v.follow.leader!r}"))
    return problems


def _networked(sc: Scenario, vessels: list[VesselConfig]) -> Problems:
    """The network: a router, Rescuerunners on it, the options only it has, its links."""
    problems: Problems = []
    by_id = {v.id for v in vessels}
    networked = [(i, v) for i, v in enumerate(vessels) if v.control_loop == "networked"]
    router = sc.links.router or next((v.id for v in vessels if v.type == "egoboat"), None)
    if networked and router is None:
        problems.append((("links", "router"), "networked vessels need a router: name the "
                         "vessel that carries it, or add an egoboat"))
    elif sc.links.router is not None and sc.links.router not in by_id:
        problems.append((("links", "router"), f"no vessel with id {sc.links.router!r}"))
    for i, v in networked:
        if v.type != "rescuerunner":
            problems.append((_where(sc, i, "control_loop"), "only a rescuerunner has the "
                             "Arduino a networked loop talks to"))
    for loc, v, _ in _templates(sc):
        if v.controller is not None and v.control_loop != "networked":
            problems.append(((*loc, "controller"), "controller modes apply to networked "
                             "vessels only (control_loop: networked)"))
        for field in ("link_aware", "pursuit_distance_m"):
            if (v.follow is not None and getattr(v.follow, field) is not None
                    and v.control_loop != "networked"):
                problems.append(((*loc, "follow", field), f"follow.{field} applies to "
                                 "networked followers only (control_loop: networked)"))
    for name in sc.links.per_link:
        if name not in by_id:
            problems.append((("links", "per_link", name), f"no vessel with id {name!r}"))
    return problems


def _nmea0183(sc: Scenario, vessels: list[VesselConfig]) -> Problems:
    n0183 = sc.nmea0183
    if n0183 is None:
        return []
    port = loopback_address(n0183.address)[1]
    if n0183.vessel is not None and n0183.vessel not in {v.id for v in vessels}:
        return [(("nmea0183", "vessel"), f"no vessel with id {n0183.vessel!r}")]
    if n0183.vessel is None and port + len(vessels) - 1 > 65535:
        return [(("nmea0183", "address"), f"{len(vessels)} vessels from port {port} go past "
                 "65535: name one vessel, or a lower port")]
    return []


def _follow_cycles(vessels: list[VesselConfig]) -> Problems:
    """A follow chain must end at a vessel that follows no one (the first cycle found)."""
    by_id = {v.id: v for v in vessels}
    for v in vessels:
        chain, cur = [v.id], v
        while cur.follow is not None and cur.follow.leader in by_id:
            cur = by_id[cur.follow.leader]
            if cur.id in chain:
                return [(("vessels",), f"follow cycle: {' -> '.join([*chain, cur.id])}")]
            chain.append(cur.id)
    return []


def _cross_checks(sc: Scenario) -> Problems:
    """What the sections' own validators cannot see: references between them."""
    vessels = sc.all_vessels()
    return (_identities(sc, vessels) + _follow_targets(sc) + _networked(sc, vessels)
            + _nmea0183(sc, vessels) + _follow_cycles(vessels))


def _node_problems(root: yaml.Node | None) -> list[tuple[int, str]]:
    """What the YAML tree may not be, by line: deeper than MAX_DEPTH, a key given twice, a
    sequence of vessels or waypoints past its limit (found before any of it is validated)."""
    problems: list[tuple[int, str]] = []
    todo = [(root, 1)] if root is not None else []
    while todo:
        node, depth = todo.pop()
        line = node.start_mark.line + 1
        if depth > MAX_DEPTH:
            problems.append((line, f"nested deeper than {MAX_DEPTH} levels, the limit"))
            continue
        if isinstance(node, yaml.MappingNode):
            seen: dict[str, int] = {}
            for key, value in node.value:
                name = key.value if isinstance(key, yaml.ScalarNode) else None
                if name in seen:
                    problems.append((key.start_mark.line + 1, f"{name!r} is given twice "
                                     f"(first at line {seen[name]})"))
                elif name is not None:
                    seen[name] = key.start_mark.line + 1
                if name in ("vessels", "waypoints") and isinstance(value, yaml.SequenceNode):
                    limit = MAX_VESSELS if name == "vessels" else MAX_WAYPOINTS
                    if len(value.value) > limit:
                        problems.append((value.start_mark.line + 1, f"{name}: "
                                         f"{len(value.value)}, more than {limit}, the limit"))
                        continue
                todo.append((value, depth + 1))
        elif isinstance(node, yaml.SequenceNode):
            todo += [(item, depth + 1) for item in node.value]
        elif node.tag == "tag:yaml.org,2002:int" and len(node.value) > 40:
            problems.append((line, f"an integer of {len(node.value)} digits"))
    return sorted(problems)


def parse_scenario(text: str, filename: str = "<scenario>") -> Scenario:
    """Validate YAML text; raises ScenarioError with every problem located."""
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        problems = _node_problems(root)
        if problems:
            raise ScenarioError([f"{filename}:{line}: yaml: {what}" for line, what in problems])
        data = yaml.safe_load(text)
    except RecursionError:  # nesting far past MAX_DEPTH: the parser's own stack gave out
        raise ScenarioError([f"{filename}:1: yaml: nested deeper than {MAX_DEPTH} levels, "
                             "the limit"]) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        line = mark.line + 1 if mark is not None else 1
        raise ScenarioError([f"{filename}:{line}: yaml: {exc.problem}"]) from None
    except yaml.reader.ReaderError as exc:  # a character YAML does not allow
        line = text.count("\n", 0, exc.position) + 1
        raise ScenarioError([f"{filename}:{line}: yaml: {exc.reason} "
                             f"(character #x{exc.character:04x})"]) from None
    if not isinstance(data, dict):
        raise ScenarioError([f"{filename}:1: (top level): expected a mapping of scenario fields"])
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        problems = []
        for loc, msg in _union_resolved(exc.errors()):
            problems.append(f"{filename}:{_line_of(root, loc)}: {_field_path(loc)}: {msg}")
        raise ScenarioError(list(dict.fromkeys(problems))) from None
    cross = _cross_checks(sc)
    if cross:
        raise ScenarioError([f"{filename}:{_line_of(root, loc)}: {_field_path(loc)}: {msg}"
                             for loc, msg in cross])
    return sc


def with_sections(sc: Scenario, where: str, **sections: dict) -> Scenario:
    """sc with its named sections' fields updated (each a dict of fields, on top of the
    section as it is), validated as a scenario file's would be; ScenarioError naming `where`
    (the command line's options) for anything wrong."""
    update = {}
    try:
        for name, fields in sections.items():
            current = getattr(sc, name)
            model = Scenario.model_fields[name].annotation.__args__[0]
            base = current.model_dump() if current is not None else {}
            update[name] = model.model_validate({**base, **fields})
    except ValidationError as exc:
        raise ScenarioError([f"{where}: {_field_path(e['loc'])}: {e['msg']}"
                             for e in exc.errors()]) from None
    sc = sc.model_copy(update=update)
    cross = _cross_checks(sc)
    if cross:
        raise ScenarioError([f"{where}: {_field_path(loc)}: {msg}" for loc, msg in cross])
    return sc


def load_scenario(path: str | Path) -> Scenario:
    path = Path(path)
    try:
        text = read_limited(path, MAX_SCENARIO_BYTES).decode("utf-8")
    except (OSError, UnicodeDecodeError, TooLarge) as exc:
        raise ScenarioError([f"{path}:1: (file): cannot read: {exc}"]) from None
    sc = parse_scenario(text, str(path))
    if sc.coastline is not None:
        from fleet.sim.coastline import CoastlineError, read_rings

        # absolute from here on: the run folder's copy of the scenario finds it too
        sc = sc.model_copy(update={"coastline": str((path.parent / sc.coastline).resolve())})
        try:
            read_rings(sc.coastline)
        except CoastlineError as exc:
            line = next((k + 1 for k, t in enumerate(text.splitlines())
                         if t.startswith("coastline:")), 1)
            raise ScenarioError([f"{path}:{line}: coastline: {exc}"]) from None
    if sc.traffic is not None:
        sc = _traffic_checked(sc, path, text)
    return sc


def files_resolved(doc: dict, sc: Scenario) -> dict:
    """doc, the YAML mapping of a scenario file, with the files that sc, its load, found
    (coastline, the traffic's net and routes) named as sc names them: absolute."""
    if sc.coastline is not None:
        doc["coastline"] = sc.coastline
    if sc.traffic is not None:
        for k in ("net", "routes"):
            if getattr(sc.traffic, k) is not None:
                doc["traffic"][k] = getattr(sc.traffic, k)
    return doc


def _traffic_checked(sc: Scenario, path: Path, text: str) -> Scenario:
    """sc with its traffic's files absolute (the run folder's copy of the scenario finds them
    too), once the net, the flows on it and the route file are found sound."""

    t = sc.traffic
    files = {k: str((path.parent / getattr(t, k)).resolve())
             for k in ("net", "routes") if getattr(t, k) is not None}
    sc = sc.model_copy(update={"traffic": t.model_copy(update=files)})
    problems = check(sc.traffic)
    if problems:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
        raise ScenarioError([f"{path}:{_line_of(root, loc)}: {_field_path(loc)}: {msg}"
                             for loc, msg in problems])
    return sc


def dump_scenario(sc: Scenario) -> str:
    """The resolved scenario (every default filled in) as YAML; loading it gives the same run."""
    data = sc.model_dump(mode="json")
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
