"""A scenario's coastline: land as GeoJSON polygons (lon, lat, RFC 7946), for the station's
chart. The file is named by the scenario's `coastline` (relative to the scenario file) and
read once; its rings go to the page in the scenario's local frame, (north, east) metres."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from fleet.schema import TooLarge, read_limited

MAX_POINTS = 200_000  # a coastline larger than this is refused: the page draws every point


class CoastlineError(ValueError):
    """A coastline file that cannot be drawn: the message names the file and why."""


def _polygons(geometry: dict) -> list:
    kind = geometry.get("type") if isinstance(geometry, dict) else None
    if kind == "Polygon":
        return [geometry.get("coordinates")]
    if kind == "MultiPolygon":
        return list(geometry.get("coordinates") or [])
    if kind == "GeometryCollection":
        return [p for g in geometry.get("geometries") or [] for p in _polygons(g)]
    return []


def read_rings(path: str | Path) -> list[np.ndarray]:
    """Every polygon ring of the file's Polygons and MultiPolygons, each (K, 2) lon, lat."""
    path = Path(path)
    try:
        doc = json.loads(read_limited(path).decode("utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, TooLarge,
            RecursionError) as exc:
        raise CoastlineError(f"coastline {path}: cannot read it as JSON: {exc}") from None
    kind = doc.get("type") if isinstance(doc, dict) else None
    if kind == "FeatureCollection":
        geometries = [f.get("geometry") for f in doc.get("features") or []
                      if isinstance(f, dict)]
    elif kind == "Feature":
        geometries = [doc.get("geometry")]
    else:
        geometries = [doc]
    rings = []
    try:
        for g in geometries:
            for polygon in _polygons(g):
                for ring in polygon:
                    a = np.asarray(ring, dtype=float)[:, :2]
                    if len(a) >= 3 and np.isfinite(a).all():
                        rings.append(a)
    except (TypeError, ValueError, IndexError):
        raise CoastlineError(f"coastline {path}: a polygon's coordinates are not "
                             "[lon, lat] pairs") from None
    if not rings:
        raise CoastlineError(f"coastline {path}: no Polygon or MultiPolygon in it")
    if sum(len(r) for r in rings) > MAX_POINTS:
        raise CoastlineError(f"coastline {path}: more than {MAX_POINTS} points")
    return rings


def land_rings(sc) -> list[list[list[float]]]:
    """The scenario's land as rings of [north, east] metres (none without a coastline)."""
    if sc.coastline is None:
        return []
    plane = sc.origin_frame()
    out = []
    for ring in read_rings(sc.coastline):
        north, east = plane.to_ned_many(ring[:, 1], ring[:, 0])
        out.append(np.stack([north, east], 1).round(1).tolist())
    return out
