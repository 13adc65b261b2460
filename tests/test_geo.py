"""The geodetic edges of the NED frame (fleet.sim.geo) against WGS84's own radii."""

import math

import numpy as np
import pytest

from fleet.sim.geo import WGS84_A, WGS84_E2, Origin


@pytest.mark.parametrize("lat0", [0.0, 57.7, -33.9, 80.0])
def test_small_steps_follow_the_ellipsoids_radii_of_curvature(lat0):
    o = Origin(lat0, 11.9)
    s2 = math.sin(math.radians(lat0)) ** 2
    meridian = WGS84_A * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5  # m per radian north
    normal = WGS84_A / math.sqrt(1 - WGS84_E2 * s2)  # m per radian east, times cos(lat)
    lat, lon = o.to_geodetic(np.array([10.0, 0.0]), np.array([0.0, 10.0]))
    assert math.radians(lat[0] - lat0) * meridian == pytest.approx(10.0, abs=1e-5)
    assert math.radians(lon[1] - 11.9) * normal * math.cos(math.radians(lat0)) \
        == pytest.approx(10.0, abs=1e-5)


def test_round_trip_differs_only_by_the_drop_of_the_tangent_plane():
    o = Origin(57.7, 11.9)
    rng = np.random.default_rng(1)
    x, y = rng.uniform(-2e4, 2e4, 200), rng.uniform(-2e4, 2e4, 200)
    lat, lon = o.to_geodetic(x, y)
    back = np.array([o.to_ned(a, b) for a, b in zip(lat, lon, strict=True)])
    # a point of the plane is taken down to the sea surface (the plane lies ~30 m above it
    # 20 km out) and comes back a little short: 0.2 m at 20 km, a micrometre at 100 m
    assert np.abs(back - np.c_[x, y]).max() < 0.4
    near = np.hypot(x, y) < 2000
    assert np.abs(back[near] - np.c_[x, y][near]).max() < 1e-3


def _converged_latitude(x, y, z):
    """The geodetic latitude of an Earth-centred point by fixed-point iteration to the last
    bit (the reference for the closed form fleet.sim.geo uses)."""
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1 - WGS84_E2))
    for _ in range(20):
        n = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1 - WGS84_E2 * n / (n + h)))
    return math.degrees(lat)


@pytest.mark.parametrize("lat0", [0.0, 45.0, 57.7, -80.0])
def test_latitude_is_the_converged_one_to_a_micrometre_50_km_out(lat0):
    o = Origin(lat0, 11.9)
    g = np.linspace(-5e4, 5e4, 21)
    x, y = (a.ravel() for a in np.meshgrid(g, g))
    lat, _ = o.to_geodetic(x, y)
    x0, y0, z0, sl, cl, sp, cp = o.plane
    for k in range(x.size):  # the same point of the tangent plane, Earth-centred
        ex = x0 - sl * y[k] - sp * cl * x[k]
        ey = y0 + cl * y[k] - sp * sl * x[k]
        ez = z0 + cp * x[k]
        assert abs(lat[k] - _converged_latitude(ex, ey, ez)) * 111_000 < 1e-6
