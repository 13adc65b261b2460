"""Distances between geodetic points on a plane tangent at the first: what links needs for
harbour-sized geometry (fences, rally points, mission conditions). links is the bottom layer
and cannot use fleet.sim.geo, the world's own origin and frame."""

from __future__ import annotations

import math

EARTH_RADIUS_M = 6_371_000.0


def metres(origin: tuple[float, float], point: tuple[float, float]) -> tuple[float, float]:
    """North, east of point (lat, lon deg) from origin, on the plane tangent at origin."""
    north = math.radians(point[0] - origin[0]) * EARTH_RADIUS_M
    east = math.radians(point[1] - origin[1]) * EARTH_RADIUS_M * math.cos(math.radians(origin[0]))
    return north, east


def distance_m(a: tuple[float, float], b: tuple[float, float]) -> float:
    return math.hypot(*metres(a, b))


def on_globe(lat: float, lon: float) -> bool:
    """A point a vessel can be sent to: finite, on the globe, and not 0, 0 (MAVLink's "none")."""
    return math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90 and abs(lon) <= 180 \
        and not (lat == 0 and lon == 0)
