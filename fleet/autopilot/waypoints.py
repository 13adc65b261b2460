"""Waypoint queues in one padded ring buffer, and the waypoint switch; compiled, per vessel.

A predefined route is appended once at the start; breadcrumbs dropped by a leader are appended
as they come. points[i, k % capacity] holds waypoint number k of vessel i; ApInt.COUNT is how many
were ever appended, ApInt.ACTIVE the number of the one being steered to. leg_speed holds the
Eq. 3.12 speed of the leg into each waypoint, known once the waypoint after it is.

Switching (thesis 3.2.1 and MOOS-IvP's waypoint behaviour):
  - reached when inside the radius of acceptance, s < r_a (Eq. 3.2);
  - optionally reached by the slip radius: inside slip_radius and the distance has started to
    grow again since its closest approach (MOOS-IvP slip_radius);
  - optionally reached by the capture line: the vessel has crossed the line through the
    waypoint square to its leg (MOOS-IvP capture_line); followers use it by default, so a
    breadcrumb they have overtaken is not chased;
  - missed when the time on this waypoint exceeds k times the leg length over the speed over
    ground (Eq. 3.4; the thesis's |u + v| is read as the speed over ground). The length used is
    the longer of the leg and the vessel's distance to the waypoint when it became active:
    a vessel far off its leg (catching up with breadcrumbs 5 m apart, say) gets the time it
    needs to get there, which is what Eq. 3.4 intends for a vessel on its leg.
"""

from __future__ import annotations

import math

from numba import njit

from fleet.autopilot.guidance import gaussian_speed, turn_angle
from fleet.autopilot.tables import ApEvent, ApInt, ApParam, ApState
from links.compiled import hypot

SOG_FLOOR = 0.5  # m/s: below this Eq. 3.4's allowed time is computed with this speed
SLIP_HYSTERESIS = 0.05  # m: distance growth that counts as "moving away again"
NO_SWITCH = -1


@njit(cache=True)
def append(i, px, py, p, s, si, points, leg_speed):
    """Append waypoint (px, py) to vessel i's queue; True if the queue overflowed (then the
    oldest unvisited waypoint was overwritten and the caller must skip it)."""
    cap = points.shape[1]
    k = si[ApInt.COUNT, i]
    points[i, k % cap, 0] = px
    points[i, k % cap, 1] = py
    leg_speed[i, k % cap] = p[ApParam.V_MAX, i]
    if k >= 1:  # the turn at the previous waypoint is known now that its outgoing leg is
        prev_x, prev_y = points[i, (k - 1) % cap, 0], points[i, (k - 1) % cap, 1]
        if k >= 2:
            before_x, before_y = points[i, (k - 2) % cap, 0], points[i, (k - 2) % cap, 1]
        else:
            before_x, before_y = s[ApState.LEG_X, i], s[ApState.LEG_Y, i]
        alpha = turn_angle(prev_x - before_x, prev_y - before_y, px - prev_x, py - prev_y)
        leg_speed[i, (k - 1) % cap] = gaussian_speed(alpha, p[ApParam.V_MIN, i], p[ApParam.V_MAX,
                                                                                   i],
                                                     p[ApParam.SIGMA, i])
    si[ApInt.COUNT, i] = k + 1
    return si[ApInt.COUNT, i] - si[ApInt.ACTIVE, i] > cap


@njit(cache=True, inline="always")
def advance(i, s, si, points):
    """Make the next waypoint active; the one passed or missed starts the new leg."""
    cap = points.shape[1]
    k = si[ApInt.ACTIVE, i]
    s[ApState.LEG_X, i] = points[i, k % cap, 0]
    s[ApState.LEG_Y, i] = points[i, k % cap, 1]
    si[ApInt.ACTIVE, i] = k + 1
    s[ApState.TIME_ON_WP, i] = 0.0
    s[ApState.CLOSEST, i] = math.inf
    s[ApState.DIST_AT_START, i] = math.nan


@njit(cache=True, inline="always")
def switch(i, x, y, sog, dt, p, s, si, points):
    """Test vessel i's active waypoint; returns an event kind (REACHED_*, MISSED_TIMEOUT) and
    advances the queue, or returns NO_SWITCH."""
    cap = points.shape[1]
    k = si[ApInt.ACTIVE, i]
    if k >= si[ApInt.COUNT, i]:
        return NO_SWITCH
    tx, ty = points[i, k % cap, 0], points[i, k % cap, 1]
    dist = hypot(tx - x, ty - y)
    leg_x, leg_y = tx - s[ApState.LEG_X, i], ty - s[ApState.LEG_Y, i]
    s[ApState.TIME_ON_WP, i] += dt
    kind = NO_SWITCH
    if dist < p[ApParam.R_A, i]:
        kind = ApEvent.REACHED_RADIUS
    elif dist < p[ApParam.SLIP_RADIUS, i] and dist > s[ApState.CLOSEST, i] + SLIP_HYSTERESIS:
        kind = ApEvent.REACHED_SLIP
    elif si[ApInt.CAPTURE_LINE, i] and (tx - x) * leg_x + (ty - y) * leg_y < 0.0:
        kind = ApEvent.REACHED_CAPTURE_LINE
    s[ApState.CLOSEST, i] = min(s[ApState.CLOSEST, i], dist)
    if math.isnan(s[ApState.DIST_AT_START, i]):
        s[ApState.DIST_AT_START, i] = dist
    if kind == NO_SWITCH:
        length = max(hypot(leg_x, leg_y), s[ApState.DIST_AT_START, i])
        if s[ApState.TIME_ON_WP, i] > p[ApParam.MISSED_K, i] * length / max(sog, SOG_FLOOR):
            kind = ApEvent.MISSED_TIMEOUT
    if kind != NO_SWITCH:
        advance(i, s, si, points)
    return kind


@njit(cache=True, inline="always")
def cross_track(i, x, y, s, si, points):
    """Distance of vessel i from the line of its current leg (0 without a target)."""
    cap = points.shape[1]
    k = si[ApInt.ACTIVE, i]
    if k >= si[ApInt.COUNT, i]:
        return 0.0
    lx = points[i, k % cap, 0] - s[ApState.LEG_X, i]
    ly = points[i, k % cap, 1] - s[ApState.LEG_Y, i]
    rx, ry = x - s[ApState.LEG_X, i], y - s[ApState.LEG_Y, i]
    length = hypot(lx, ly)
    if length < 1e-9:
        return hypot(rx, ry)
    return abs(lx * ry - ly * rx) / length
