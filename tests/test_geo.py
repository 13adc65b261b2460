"""The geodetic edges of the NED frame (fleet.geo) against WGS84's own radii."""

import math

import numpy as np
import pytest

from fleet.geo import WGS84_A, WGS84_E2, Origin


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
