"""SUMO nets and route files, read without SUMO, so that a scenario's traffic is checked
before a run starts (`check`); fleet.traffic.routes draws the departures on the net.

A net is netconvert's .net.xml: edges of lanes (each lane's `allow` / `disallow` vehicle
classes) and the connections between edges. A ship may use an edge one of whose lanes
allows vClass ship. Routes are the shortest chains of such edges by length (Dijkstra).
"""

from __future__ import annotations

import heapq
import itertools
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from fleet.config.traffic import Traffic
from fleet.schema import TooLarge, read_limited


class NetError(ValueError):
    """A net or route file that cannot be used: says why."""


@dataclass
class Net:
    edges: dict[str, float] = field(default_factory=dict)  # edge id -> length, m
    ship_edges: set[str] = field(default_factory=set)
    successors: dict[str, list[str]] = field(default_factory=dict)


def _allows_ship(lane: ET.Element) -> bool:
    allow, disallow = lane.get("allow"), lane.get("disallow")
    if allow is not None:
        return bool({"ship", "all"} & set(allow.split()))
    return disallow is None or "ship" not in disallow.split()


def _parse(path: Path, root_tag: str, what: str) -> ET.Element:
    if not path.is_file():
        raise NetError(f"no such file: {path}")
    try:
        root = ET.fromstring(read_limited(path))
    except TooLarge as exc:
        raise NetError(f"{path}: {exc}") from None
    except ET.ParseError as exc:
        raise NetError(f"{path}:{exc.position[0]}: not XML: {exc}") from None
    if root.tag != root_tag:
        raise NetError(f"{path} is not a SUMO {what} (its root is <{root.tag}>, not "
                       f"<{root_tag}>)")
    return root


def read_net(path: Path) -> Net:
    root = _parse(path, "net", "net")
    if root.find("location") is None:
        raise NetError(f"{path} has no <location>: build it with netconvert")
    net = Net()
    for edge in root.iter("edge"):
        if edge.get("function") == "internal":
            continue
        lanes = edge.findall("lane")
        if not lanes:
            continue
        eid = edge.get("id")
        net.edges[eid] = float(lanes[0].get("length", "0"))
        net.successors[eid] = []
        if any(_allows_ship(lane) for lane in lanes):
            net.ship_edges.add(eid)
    for c in root.iter("connection"):
        a, b = c.get("from"), c.get("to")
        if a in net.successors and b in net.edges and b not in net.successors[a]:
            net.successors[a].append(b)
    if not net.ship_edges:
        raise NetError(f"{path}: no edge allows ships (vClass ship)")
    return net


def route(net: Net, start: str, end: str) -> list[str] | None:
    """The shortest chain of ship edges from start to end (both included), or None."""
    best = {start: 0.0}
    back: dict[str, str] = {}
    queue = [(0.0, start)]
    while queue:
        d, e = heapq.heappop(queue)
        if e == end:
            chain = [e]
            while chain[-1] != start:
                chain.append(back[chain[-1]])
            return chain[::-1]
        if d > best[e]:
            continue
        for nxt in net.successors[e]:
            if nxt in net.ship_edges and d + net.edges[nxt] < best.get(nxt, math.inf):
                best[nxt], back[nxt] = d + net.edges[nxt], e
                heapq.heappush(queue, (best[nxt], nxt))
    return None


def check(traffic: Traffic) -> list[tuple[tuple, str]]:
    """What is wrong with a traffic section whose paths are resolved, located as scenario
    fields: the net, the flows' edges and routes, the route file."""
    try:
        net = read_net(Path(traffic.net))
    except NetError as exc:
        return [(("traffic", "net"), str(exc))]
    problems = []
    for k, f in enumerate(traffic.flows):
        for end, edge in (("from", f.from_edge), ("to", f.to_edge)):
            if edge not in net.edges:
                problems.append((("traffic", "flows", k, end), f"no edge {edge!r} in the net"))
            elif edge not in net.ship_edges:
                problems.append((("traffic", "flows", k, end), f"edge {edge!r} does not "
                                 "allow ships (no lane allows vClass ship)"))
        if not problems and route(net, f.from_edge, f.to_edge) is None:
            problems.append((("traffic", "flows", k), f"no waterway from {f.from_edge!r} to "
                             f"{f.to_edge!r}"))
    if traffic.routes is not None:
        try:
            check_route_file(Path(traffic.routes), net)
        except NetError as exc:
            problems.append((("traffic", "routes"), str(exc)))
    return problems


def check_route_file(path: Path, net: Net) -> None:
    """A user's route file: its vehicles' departures in order (SUMO drops the ones out of
    order without a word), their types its own ships' (SUMO drops a vehicle of an unknown
    type, as quietly) and their routes on ship edges."""
    root = _parse(path, "routes", "route file")
    routes = {r.get("id"): r.get("edges", "").split() for r in root.iter("route")}
    types = {t.get("id"): t.get("vClass") for t in root.iter("vType")}
    last = -math.inf
    for v in root.iter("vehicle"):
        vid = v.get("id")
        kind = v.get("type")
        if types.get(kind, "ship") != "ship" or kind not in types:
            raise NetError(f"{path}: vehicle {vid!r} is of type {kind!r}, which is not a "
                           "vType of vClass ship in this file")
        try:
            depart = float(v.get("depart", "0"))
        except ValueError:  # "now", "triggered": SUMO's to judge
            continue
        if depart < last:
            raise NetError(f"{path}: vehicle {vid!r} departs at {depart} s, before the one "
                           "above it: sort the vehicles by departure time")
        last = depart
        inline = v.find("route")
        edges = inline.get("edges", "").split() if inline is not None \
            else routes.get(v.get("route"), [])
        bad = [e for e in edges if e not in net.ship_edges]
        if bad:
            raise NetError(f"{path}: vehicle {vid!r} routes over {bad[0]!r}, which is not an "
                           "edge of the net that allows ships")
        for a, b in itertools.pairwise(edges):
            if b not in net.successors[a]:
                raise NetError(f"{path}: vehicle {vid!r} routes from {a!r} to {b!r}, which "
                               "the net does not connect")
