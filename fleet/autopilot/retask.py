"""Giving one vessel's autopilot a new task while it runs (a GCS's mode change, a mission, a
go-to point, a new leader): the row's queue is cleared and its mode set. Used by the MAVLink
vehicles (fleet.apps.vehicles) on the world's autopilot and on the controller's."""

from __future__ import annotations

import math

import numpy as np

from fleet.autopilot.autopilot import Autopilot
from fleet.autopilot.tables import ApInt, ApMode, ApParam, ApState
from fleet.autopilot.waypoints import append


def _clear(ap: Autopilot, i: int, x: float, y: float) -> None:
    """An empty queue whose first leg starts at (x, y); no leader."""
    s, si = ap.state, ap.ints
    si[ApInt.COUNT, i] = si[ApInt.ACTIVE, i] = 0
    si[ApInt.LEADER, i] = -1
    s[ApState.LEG_X, i], s[ApState.LEG_Y, i] = x, y
    s[ApState.TIME_ON_WP, i] = 0.0
    s[ApState.CLOSEST, i] = math.inf
    s[ApState.DIST_AT_START, i] = math.nan
    s[ApState.DROP_X, i] = s[ApState.DROP_Y, i] = math.nan
    s[ApState.DROP_T, i] = -math.inf


def hold(ap: Autopilot, i: int, x: float, y: float) -> None:
    _clear(ap, i, x, y)
    ap.ints[ApInt.MODE, i] = ApMode.HOLD


def route(ap: Autopilot, i: int, x: float, y: float, points: np.ndarray) -> None:
    """Steer through points (K, 2) NED from (x, y); more than the queue holds is refused."""
    if len(points) > ap.points.shape[1]:
        raise ValueError(f"{len(points)} waypoints: the queue holds {ap.points.shape[1]}")
    _clear(ap, i, x, y)
    for px, py in points:
        append(i, float(px), float(py), ap.params, ap.state, ap.ints, ap.points, ap.leg_speed)
    ap.ints[ApInt.MODE, i] = ApMode.ROUTE if len(points) else ApMode.HOLD


def follow(ap: Autopilot, i: int, x: float, y: float, leader: int, distance_m: float,
           angle_rad: float) -> None:
    """Follow me behind row `leader` at distance and angle (thesis 3.3; 180 deg: behind)."""
    _clear(ap, i, x, y)
    ap.ints[ApInt.LEADER, i] = leader
    ap.params[ApParam.FOLLOW_DISTANCE, i] = distance_m
    ap.params[ApParam.FOLLOW_ANGLE, i] = angle_rad
    ap.ints[ApInt.MODE, i] = ApMode.FOLLOW


def course(ap: Autopilot, i: int, x: float, y: float, heading_rad: float,
           speed_mps: float) -> None:
    """Hold a heading at a speed (the GUI's Semi manual)."""
    _clear(ap, i, x, y)
    ap.params[ApParam.COURSE_HEADING, i] = heading_rad
    ap.params[ApParam.COURSE_SPEED, i] = speed_mps
    ap.ints[ApInt.MODE, i] = ApMode.COURSE


def orbit(ap: Autopilot, i: int, x: float, y: float, cx: float, cy: float,
          radius_m: float) -> None:
    """Keep circling (cx, cy) clockwise at radius_m, at idle once on the circle: how a water
    jet, which cannot stop with its engine running, holds a position (docs/mavlink.md)."""
    _clear(ap, i, x, y)
    ap.params[ApParam.ORBIT_N, i], ap.params[ApParam.ORBIT_E, i] = cx, cy
    ap.params[ApParam.ORBIT_RADIUS, i] = radius_m
    ap.ints[ApInt.MODE, i] = ApMode.ORBIT
