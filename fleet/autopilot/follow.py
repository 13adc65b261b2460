"""Follow-me (thesis 3.1.2, 5.4; MOOS-IvP's convoy scheme), compiled, per follower.

The leader drops breadcrumbs, every so many metres it travels and/or seconds: each one is the
station point at that moment, the point at the chosen distance and bearing from the leader
(angle clockwise from the leader's bow, 180 = dead astern). The follower steers through them
with the ordinary waypoint switch and, having caught up, to a point LOOKAHEAD ahead of the
live station point along the leader's heading (aiming at the station itself would make the
line of sight spin once the follower is on it). Its speed is the leader's speed plus GAP_GAIN
times how far the station lies ahead along the leader's heading, between v_min and v_max.
A follower can lead others: convoys. A follower that finds itself farther than its pursuit
distance from its station (the networked controller sets one: after an outage, or lost
breadcrumbs) drops its queue and makes for the station directly, the leader's next
breadcrumbs starting a new path from where it is.
"""

from __future__ import annotations

import math

from numba import njit

from fleet.autopilot.tables import ApEvent, ApInt, ApParam, ApState, EventRow
from fleet.autopilot.waypoints import advance, append
from links.compiled import hypot


@njit(cache=True, inline="always")
def station(i, lead, eta, p):
    """Follower i's station point from its leader's pose."""
    bearing = eta[lead, 2] + p[ApParam.FOLLOW_ANGLE, i]
    d = p[ApParam.FOLLOW_DISTANCE, i]
    return eta[lead, 0] + d * math.cos(bearing), eta[lead, 1] + d * math.sin(bearing)


@njit(cache=True, inline="always")
def carrot(i, lead, eta, nu, p):
    """The point a caught-up follower steers to: LOOKAHEAD ahead of its station, or of
    itself when it is ahead of the station (it slows down on the station's line rather than
    turn back for it), shortened in proportion while the leader is slower than the
    follower's v_min (a leader lying still: the station itself, not a point next to the
    leader's hull)."""
    sx, sy = station(i, lead, eta, p)
    psi = eta[lead, 2]
    lead_sog = hypot(nu[lead, 0], nu[lead, 1])
    past = (eta[i, 0] - sx) * math.cos(psi) + (eta[i, 1] - sy) * math.sin(psi)
    ahead = (p[ApParam.LOOKAHEAD, i] + max(past, 0.0)) * min(
        1.0, lead_sog / max(p[ApParam.V_MIN, i], 1e-6))
    return sx + ahead * math.cos(psi), sy + ahead * math.sin(psi)


@njit(cache=True, inline="always")
def follow_speed(i, lead, eta, nu, p):
    """Desired speed of follower i: the leader's speed plus the gap gain times the gap it
    will have when its speed has answered, the gap less the closing speed times the speed
    reference model's lag (a2 / a3, the model's mean delay: 6 s at 0.5 rad/s). On the gap
    now a follower catching up at 10 m/s kept its speed until it was past its station: from
    57 m back it overshot a 25 m station by 9-17 m."""
    sx, sy = station(i, lead, eta, p)
    psi = eta[lead, 2]
    c, s = math.cos(psi), math.sin(psi)
    gap = (sx - eta[i, 0]) * c + (sy - eta[i, 1]) * s
    lead_sog = hypot(nu[lead, 0], nu[lead, 1])
    along = nu[i, 0] * math.cos(eta[i, 2] - psi) - nu[i, 1] * math.sin(eta[i, 2] - psi)
    lag = p[ApParam.SPEED_A2, i] / p[ApParam.SPEED_A3, i]
    ahead = gap - max(along - lead_sog, 0.0) * lag
    return min(max(lead_sog + p[ApParam.GAP_GAIN, i] * ahead, p[ApParam.V_MIN, i]),
               p[ApParam.V_MAX, i])


@njit(cache=True, inline="always")
def pursue_if_far(i, lead, eta, p, s, si):
    """Follower i, farther than its pursuit distance from its station: its breadcrumbs are
    dropped (the next leg starts where it is)."""
    if si[ApInt.ACTIVE, i] >= si[ApInt.COUNT, i]:
        return
    sx, sy = station(i, lead, eta, p)
    if hypot(sx - eta[i, 0], sy - eta[i, 1]) <= p[ApParam.PURSUIT_DISTANCE, i]:
        return
    si[ApInt.ACTIVE, i] = si[ApInt.COUNT, i]
    s[ApState.LEG_X, i], s[ApState.LEG_Y, i] = eta[i, 0], eta[i, 1]
    s[ApState.TIME_ON_WP, i] = 0.0
    s[ApState.CLOSEST, i] = math.inf
    s[ApState.DIST_AT_START, i] = math.nan


@njit(cache=True)
def drop_breadcrumbs(t, p, s, si, points, leg_speed, eta, events, n_events):
    """Every leader drops what is due into its followers' queues; returns the event count.

    A breadcrumb that would land behind its follower (measured along the leader's heading:
    the follower is ahead of its station) is not given to it; turning back for it would take
    the follower away from its station. A full queue skips its oldest waypoint (an event).
    """
    for i in range(eta.shape[0]):
        lead = si[ApInt.LEADER, i]
        if lead < 0:
            continue
        moved = hypot(eta[lead, 0] - s[ApState.DROP_X, i], eta[lead, 1] - s[ApState.DROP_Y, i])
        if not (moved >= p[ApParam.CRUMB_SPACING, i] or math.isnan(moved)
                or t - s[ApState.DROP_T, i] >= p[ApParam.CRUMB_INTERVAL, i]):
            continue
        s[ApState.DROP_X, i], s[ApState.DROP_Y, i], s[ApState.DROP_T, i] = eta[lead, 0], eta[lead,
                                                                                             1], t
        sx, sy = station(i, lead, eta, p)
        psi = eta[lead, 2]
        if (sx - eta[i, 0]) * math.cos(psi) + (sy - eta[i, 1]) * math.sin(psi) <= 0.0:
            continue
        if append(i, sx, sy, p, s, si, points, leg_speed):
            events[EventRow.KIND, n_events] = ApEvent.MISSED_QUEUE_FULL
            events[EventRow.VESSEL, n_events] = i
            events[EventRow.WAYPOINT, n_events] = si[ApInt.ACTIVE, i]
            n_events += 1
            advance(i, s, si, points)
    return n_events
