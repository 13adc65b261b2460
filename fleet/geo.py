"""Geodetic edges of the local NED frame (WGS84 through pymap3d)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymap3d


@dataclass(frozen=True)
class Origin:
    lat: float  # degrees
    lon: float  # degrees

    def to_ned(self, lat: float, lon: float) -> tuple[float, float]:
        n, e, _ = pymap3d.geodetic2ned(lat, lon, 0.0, self.lat, self.lon, 0.0)
        return float(n), float(e)

    def to_geodetic(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """lat, lon in degrees of NED points on the sea surface (z = 0 at the origin)."""
        lat, lon, _ = pymap3d.ned2geodetic(x, y, np.zeros_like(x), self.lat, self.lon, 0.0)
        return np.asarray(lat), np.asarray(lon)
