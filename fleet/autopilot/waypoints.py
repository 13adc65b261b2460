"""Waypoint queues of N vessels in one padded ring buffer, and the waypoint switch.

A predefined route is appended once at the start; breadcrumbs dropped by a leader are appended
as they come. Slot k of vessel i holds waypoint number k of that vessel modulo the capacity.
`count` is how many were ever appended, `active` the number of the one being steered to.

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

from dataclasses import dataclass

import numpy as np

from fleet.autopilot.guidance import gaussian_speed, turn_angle

SOG_FLOOR = 0.5  # m/s: below this Eq. 3.4's allowed time is computed with this speed
SLIP_HYSTERESIS = 0.05  # m: distance growth that counts as "moving away again"


@dataclass
class SwitchResult:
    reached: np.ndarray  # vessel indices whose active waypoint was reached this step
    reached_wp: np.ndarray  # the numbers of those waypoints
    reached_rule: np.ndarray  # per reached entry: 0 radius, 1 slip radius, 2 capture line
    missed: np.ndarray
    missed_wp: np.ndarray


class WaypointTable:
    def __init__(self, n: int, capacity: int, r_a, slip_radius, capture_line, missed_k, v_min,
                 v_max, sigma):
        self.capacity = capacity
        self.points = np.zeros((n, capacity, 2))
        self.leg_speed = np.zeros((n, capacity))  # Eq. 3.12 speed for the leg into each slot
        self.count = np.zeros(n, dtype=np.int64)
        self.active = np.zeros(n, dtype=np.int64)
        self.leg_start = np.zeros((n, 2))  # where the current leg began
        self.time_on_wp = np.zeros(n)
        self.closest = np.full(n, np.inf)
        self.distance_at_start = np.full(n, np.nan)  # distance to the waypoint on activation
        self.r_a = np.asarray(r_a, dtype=np.float64)
        self.slip_radius = np.asarray(slip_radius, dtype=np.float64)  # 0 disables
        self.capture_line = np.asarray(capture_line, dtype=bool)
        self.missed_k = np.asarray(missed_k, dtype=np.float64)  # inf disables
        self.v_min = np.asarray(v_min, dtype=np.float64)
        self.v_max = np.asarray(v_max, dtype=np.float64)
        self.sigma = np.asarray(sigma, dtype=np.float64)
        self._rows = np.arange(n)

    # -- filling ------------------------------------------------------------------------------
    def append(self, vessels: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Append one waypoint to each of `vessels` (indices, (M,)); points is (M, 2).

        Returns the vessels whose oldest unvisited waypoint was overwritten (queue full): that
        waypoint is skipped and counts as missed by the caller.
        """
        k = self.count[vessels]
        self.points[vessels, k % self.capacity] = points
        self.leg_speed[vessels, k % self.capacity] = self.v_max[vessels]
        # The turn at the previous waypoint is known now that its outgoing leg is.
        has_prev = k >= 1
        v, kp = vessels[has_prev], k[has_prev] - 1
        before = np.where((kp >= 1)[:, None], self.points[v, (kp - 1) % self.capacity],
                          self.leg_start[v])
        prev = self.points[v, kp % self.capacity]
        alpha = turn_angle(prev - before, points[has_prev] - prev)
        self.leg_speed[v, kp % self.capacity] = gaussian_speed(
            alpha, self.v_min[v], self.v_max[v], self.sigma[v])
        self.count[vessels] = k + 1
        overflow = vessels[self.count[vessels] - self.active[vessels] > self.capacity]
        return overflow

    def set_route(self, vessel: int, start: np.ndarray, route: np.ndarray) -> None:
        self.leg_start[vessel] = start
        for p in route:
            self.append(np.array([vessel]), p[None, :])

    # -- reading ------------------------------------------------------------------------------
    @property
    def has_target(self) -> np.ndarray:
        return self.active < self.count

    def target(self) -> np.ndarray:
        return self.points[self._rows, self.active % self.capacity]

    def target_speed(self) -> np.ndarray:
        return self.leg_speed[self._rows, self.active % self.capacity]

    def cross_track(self, pos: np.ndarray) -> np.ndarray:
        """Distance of each vessel from the line of its current leg (0 without a target)."""
        leg = self.target() - self.leg_start
        length = np.hypot(leg[:, 0], leg[:, 1])
        rel = pos - self.leg_start
        cross = np.abs(leg[:, 0] * rel[:, 1] - leg[:, 1] * rel[:, 0])
        e = np.where(length > 1e-9, cross / np.maximum(length, 1e-9),
                     np.hypot(rel[:, 0], rel[:, 1]))
        return np.where(self.has_target, e, 0.0)

    # -- switching ----------------------------------------------------------------------------
    def switch(self, pos: np.ndarray, sog: np.ndarray, dt: float) -> SwitchResult:
        live = self.has_target
        tgt = self.target()
        s = np.hypot(tgt[:, 0] - pos[:, 0], tgt[:, 1] - pos[:, 1])
        self.time_on_wp += dt
        inside = live & (s < self.r_a)
        passed = (live & ~inside & (s < self.slip_radius)
                   & (s > self.closest + SLIP_HYSTERESIS))
        leg = tgt - self.leg_start
        beyond = ((tgt[:, 0] - pos[:, 0]) * leg[:, 0] + (tgt[:, 1] - pos[:, 1]) * leg[:, 1]) < 0
        passed |= live & ~inside & self.capture_line & beyond
        self.closest = np.minimum(self.closest, s)
        self.distance_at_start = np.where(np.isnan(self.distance_at_start), s,
                                          self.distance_at_start)
        leg_len = np.maximum(np.hypot(leg[:, 0], leg[:, 1]), self.distance_at_start)
        allowed = self.missed_k * leg_len / np.maximum(sog, SOG_FLOOR)
        missed = live & ~inside & ~passed & (self.time_on_wp > allowed)

        reached = inside | passed
        done = reached | missed
        idx = np.flatnonzero(done)
        if idx.size:
            self.leg_start[idx] = tgt[idx]
            self.active[idx] += 1
            self.time_on_wp[idx] = 0.0
            self.closest[idx] = np.inf
            self.distance_at_start[idx] = np.nan
        r_idx = np.flatnonzero(reached)
        m_idx = np.flatnonzero(missed)
        rule = np.where(inside, 0, np.where(self.capture_line, 2, 1))
        return SwitchResult(r_idx, self.active[r_idx] - 1, rule[r_idx], m_idx,
                            self.active[m_idx] - 1)

    def skip_oldest(self, vessels: np.ndarray) -> np.ndarray:
        """Drop the oldest unvisited waypoint of `vessels`; returns the waypoint numbers."""
        skipped = self.active[vessels].copy()
        self.active[vessels] += 1
        self.time_on_wp[vessels] = 0.0
        self.closest[vessels] = np.inf
        self.distance_at_start[vessels] = np.nan
        return skipped
