"""Geofences and rally points as ArduPilot keeps them: the items of MAVLink mission types 1
(FENCE) and 2 (RALLY) made into zones, checked, and the nearest rally point found.

A fence upload is its items in order: polygon vertices (NAV_FENCE_POLYGON_VERTEX_INCLUSION or
_EXCLUSION, param1 the polygon's vertex count, each polygon's vertices consecutive), circles
(NAV_FENCE_CIRCLE_INCLUSION or _EXCLUSION, param1 the radius in m) and a return point
(NAV_FENCE_RETURN_POINT). An upload whose polygon has fewer than 3 vertices, a vertex count
that disagrees with its items, a circle of no radius, or a polygon whose edges cross is
refused, as ArduPilot's fence loader refuses what it cannot use.

Breached: outside every inclusion zone while there is one, or inside an exclusion zone; and,
with FENCE_TYPE's circle bit, farther than FENCE_RADIUS from home. Distances are on a plane
tangent at the point checked (links.geodesy: the zones are harbour-sized). A return point is
accepted and kept with the items; a boat's breach drives it by FENCE_ACTION, not to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import ardupilotmega as M

from links.geodesy import distance_m, metres
from links.mission import Item

POLYGON_INCLUSION, POLYGON_EXCLUSION = (M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                        M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
CIRCLE_INCLUSION, CIRCLE_EXCLUSION = (M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                      M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION)
FENCE_COMMANDS = frozenset({POLYGON_INCLUSION, POLYGON_EXCLUSION, CIRCLE_INCLUSION,
                            CIRCLE_EXCLUSION, M.MAV_CMD_NAV_FENCE_RETURN_POINT})
RALLY_COMMANDS = frozenset({M.MAV_CMD_NAV_RALLY_POINT})
FENCE_TYPE_CIRCLE = 2  # FENCE_TYPE bit: the circle of FENCE_RADIUS about home
FENCE_TYPE_POLYGON = 4  # FENCE_TYPE bit: the uploaded zones


@dataclass
class Zones:
    inclusion: list = field(default_factory=list)  # polygons [(lat, lon)...] and circles
    exclusion: list = field(default_factory=list)  # (lat, lon, radius_m)


def _crosses(polygon: list[tuple[float, float]]) -> bool:
    """Two edges that are not neighbours cross (in degrees: a crossing is one on any map)."""
    n = len(polygon)
    edges = [(polygon[k], polygon[(k + 1) % n]) for k in range(n)]

    def side(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue  # they share the first vertex
            (a, b), (c, d) = edges[i], edges[j]
            if side(a, b, c) * side(a, b, d) < 0 and side(c, d, a) * side(c, d, b) < 0:
                return True
    return False


def zones(items: list[Item]) -> Zones | str:
    """The zones of a fence upload, or why it is refused."""
    out = Zones()
    k = 0
    while k < len(items):
        it = items[k]
        if it.command in (POLYGON_INCLUSION, POLYGON_EXCLUSION):
            count = it.params[0]
            if not (math.isfinite(count) and count >= 3 and count == int(count)):
                return f"Fence: polygon at item {k} has {count} vertices"
            vertices = items[k:k + int(count)]
            if len(vertices) < count or any(v.command != it.command or v.params[0] != count
                                            for v in vertices):
                return f"Fence: polygon at item {k} does not have its {int(count)} vertices"
            polygon = [(v.lat_deg, v.lon_deg) for v in vertices]
            if _crosses(polygon):
                return f"Fence: polygon at item {k} crosses itself"
            (out.inclusion if it.command == POLYGON_INCLUSION else out.exclusion).append(polygon)
            k += int(count)
            continue
        if it.command in (CIRCLE_INCLUSION, CIRCLE_EXCLUSION):
            if not (math.isfinite(it.params[0]) and it.params[0] > 0):
                return f"Fence: circle at item {k} has radius {it.params[0]}"
            circle = (it.lat_deg, it.lon_deg, it.params[0])
            (out.inclusion if it.command == CIRCLE_INCLUSION else out.exclusion).append(circle)
        elif it.command != M.MAV_CMD_NAV_FENCE_RETURN_POINT:
            return f"Fence: item {k} is command {it.command}, not a fence's"
        k += 1
    return out


def _inside(zone, point: tuple[float, float]) -> bool:
    if isinstance(zone, tuple):  # a circle
        return distance_m(zone[:2], point) <= zone[2]
    xy = [metres(point, v) for v in zone]  # the point at the origin: count crossings of +north
    inside = False
    for (n1, e1), (n2, e2) in zip(xy, xy[1:] + xy[:1], strict=True):
        if (e1 > 0) != (e2 > 0) and n1 + (0 - e1) * (n2 - n1) / (e2 - e1) > 0:
            inside = not inside
    return inside


def breached(z: Zones, point: tuple[float, float], home: tuple[float, float],
             fence_type: int, radius_m: float) -> bool:
    if fence_type & FENCE_TYPE_CIRCLE and distance_m(home, point) > radius_m:
        return True
    if not fence_type & FENCE_TYPE_POLYGON:
        return False
    if z.inclusion and not any(_inside(zone, point) for zone in z.inclusion):
        return True
    return any(_inside(zone, point) for zone in z.exclusion)


def rally_or_home(rally: list[Item], point: tuple[float, float], home: tuple[float, float],
                  limit_km: float, include_home: bool) -> tuple[float, float]:
    """Where RTL goes from point: the nearest rally point (or home, if it is nearer and
    RALLY_INCL_HOME), home when the nearest rally point is beyond RALLY_LIMIT_KM (0: none)."""
    best, best_m = None, math.inf
    for it in rally:
        d = distance_m(point, (it.lat_deg, it.lon_deg))
        if d < best_m:
            best, best_m = (it.lat_deg, it.lon_deg), d
    if best is None or (limit_km > 0 and best_m > limit_km * 1000.0):
        return home
    if include_home and distance_m(point, home) < best_m:
        return home
    return best
