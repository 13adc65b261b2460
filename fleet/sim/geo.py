"""Geodetic edges of the local NED frame: WGS84, through Earth-centred coordinates.

The conversions are compiled so the networked loop can turn GPS fixes into positions, and
positions into fixes, inside its compiled exchange; `Origin` is their Python face.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from links.compiled import hypot

WGS84_A = 6_378_137.0  # m, semi-major axis
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)  # first eccentricity squared
WGS84_B = WGS84_A * (1.0 - WGS84_F)  # m, semi-minor axis
WGS84_EP2 = WGS84_E2 / (1.0 - WGS84_E2)  # second eccentricity squared


@njit(cache=True)
def _ecef(lat_rad, lon_rad, h):
    s = math.sin(lat_rad)
    n = WGS84_A / math.sqrt(1.0 - WGS84_E2 * s * s)
    c = (n + h) * math.cos(lat_rad)
    return c * math.cos(lon_rad), c * math.sin(lon_rad), (n * (1.0 - WGS84_E2) + h) \
        * math.sin(lat_rad)


@njit(cache=True)
def tangent_plane(lat0_deg, lon0_deg):
    """What both conversions need of the origin, computed once: its Earth-centred position
    and the sines and cosines of its longitude and latitude (a tuple of seven floats)."""
    la0, lo0 = math.radians(lat0_deg), math.radians(lon0_deg)
    x0, y0, z0 = _ecef(la0, lo0, 0.0)
    return x0, y0, z0, math.sin(lo0), math.cos(lo0), math.sin(la0), math.cos(la0)


@njit(cache=True)
def geodetic_to_ned(plane, lat_deg, lon_deg):
    """North and east (m) of a point on the ellipsoid from the origin's tangent plane."""
    x0, y0, z0, sl, cl, sp, cp = plane
    x, y, z = _ecef(math.radians(lat_deg), math.radians(lon_deg), 0.0)
    dx, dy, dz = x - x0, y - y0, z - z0
    east = -sl * dx + cl * dy
    north = -sp * cl * dx - sp * sl * dy + cp * dz
    return north, east


@njit(cache=True)
def ned_to_geodetic(plane, north, east):
    """Latitude and longitude (degrees) of a point of the origin's tangent plane (down 0)."""
    x0, y0, z0, sl, cl, sp, cp = plane
    x = x0 - sl * east - sp * cl * north
    y = y0 + cl * east - sp * sl * north
    z = z0 + cp * north
    # Bowring's closed form (1976) through the parametric latitude: within 0.2 um of the
    # converged latitude at sea level 50 km from the origin, in one step.
    p = hypot(x, y)
    beta = math.atan2(z * WGS84_A, p * WGS84_B)
    sb, cb = math.sin(beta), math.cos(beta)  # cubes as products: the same compiled or not
    lat = math.atan2(z + WGS84_EP2 * WGS84_B * sb * sb * sb,
                     p - WGS84_E2 * WGS84_A * cb * cb * cb)
    return math.degrees(lat), math.degrees(math.atan2(y, x))


@njit(cache=True)
def _to_geodetic(plane, x, y, lat, lon):
    for k in range(x.size):
        lat[k], lon[k] = ned_to_geodetic(plane, x[k], y[k])


@njit(cache=True)
def _to_ned(plane, lat, lon, north, east):
    for k in range(lat.size):
        north[k], east[k] = geodetic_to_ned(plane, lat[k], lon[k])


@dataclass(frozen=True)
class Origin:
    lat: float  # degrees
    lon: float  # degrees

    @functools.cached_property
    def plane(self) -> tuple[float, ...]:
        """tangent_plane of this origin, for the compiled conversions."""
        return tangent_plane(float(self.lat), float(self.lon))

    def to_ned(self, lat: float, lon: float) -> tuple[float, float]:
        return geodetic_to_ned(self.plane, float(lat), float(lon))

    def to_ned_many(self, lat: np.ndarray, lon: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """North and east (m) of geodetic points (degrees), as arrays."""
        lat = np.ascontiguousarray(lat, dtype=np.float64).ravel()
        lon = np.ascontiguousarray(lon, dtype=np.float64).ravel()
        north, east = np.empty_like(lat), np.empty_like(lat)
        _to_ned(self.plane, lat, lon, north, east)
        return north, east

    def to_geodetic(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """lat, lon in degrees of NED points on the sea surface (z = 0 at the origin)."""
        shape = np.shape(x)
        x = np.ascontiguousarray(x, dtype=np.float64).ravel()
        y = np.ascontiguousarray(y, dtype=np.float64).ravel()
        lat, lon = np.empty_like(x), np.empty_like(x)
        _to_geodetic(self.plane, x, y, lat, lon)
        return lat.reshape(shape), lon.reshape(shape)
