"""Follow-me for the followers among N vessels (thesis 3.1.2, 5.4; MOOS-IvP's convoy scheme).

The leader drops breadcrumbs, every so many metres it travels and/or seconds: each one is the
station point at that moment, the point at the chosen distance and bearing from the leader
(angle clockwise from the leader's bow, 180 = dead astern). The follower steers through them
with the ordinary waypoint switch and, having caught up, to a point `lookahead_m` ahead of the
live station point along the leader's heading (aiming at the station itself would make the
line of sight spin once the follower is on it). Its speed
is the leader's speed plus gap_gain times how far the station lies ahead along the leader's
heading, between v_min and v_max. A follower can lead others: convoys.
"""

from __future__ import annotations

import numpy as np


class FollowMe:
    def __init__(self, followers: np.ndarray, leaders: np.ndarray, distance, angle_rad,
                 spacing, interval, gap_gain, lookahead):
        self.followers = np.asarray(followers, dtype=np.int64)  # vessel indices
        self.leaders = np.asarray(leaders, dtype=np.int64)
        self.distance = np.asarray(distance, dtype=np.float64)
        self.angle = np.asarray(angle_rad, dtype=np.float64)
        self.spacing = np.asarray(spacing, dtype=np.float64)  # inf: no distance trigger
        self.interval = np.asarray(interval, dtype=np.float64)  # inf: no time trigger
        self.gap_gain = np.asarray(gap_gain, dtype=np.float64)
        self.lookahead = np.asarray(lookahead, dtype=np.float64)
        self.last_drop_pos = np.full((self.followers.size, 2), np.nan)
        self.last_drop_t = np.full(self.followers.size, -np.inf)

    def station(self, pos: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """Station points (F, 2) from the leaders' poses."""
        lead_psi = psi[self.leaders]
        bearing = lead_psi + self.angle
        return pos[self.leaders] + self.distance[:, None] * np.stack(
            (np.cos(bearing), np.sin(bearing)), axis=1)

    def carrot(self, pos: np.ndarray, psi: np.ndarray) -> np.ndarray:
        """The point a caught-up follower steers to: lookahead ahead of its station."""
        lead_psi = psi[self.leaders]
        return self.station(pos, psi) + self.lookahead[:, None] * np.stack(
            (np.cos(lead_psi), np.sin(lead_psi)), axis=1)

    def drops(self, t: float, pos: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Which followers get a breadcrumb now (indices into self.followers) and where.

        A breadcrumb that would land behind its follower (measured along the leader's heading:
        the follower is ahead of its station) is not given to it; turning back for it would
        take the follower away from its station.
        """
        lead_pos = pos[self.leaders]
        moved = np.hypot(*(lead_pos - self.last_drop_pos).T)
        due = ~(moved < self.spacing) | (t - self.last_drop_t >= self.interval)
        k = np.flatnonzero(due)
        if not k.size:
            return k, np.empty((0, 2))
        self.last_drop_pos[k] = lead_pos[k]
        self.last_drop_t[k] = t
        points = self.station(pos, psi)[k]
        lead_psi = psi[self.leaders[k]]
        ahead = points - pos[self.followers[k]]
        keep = ahead[:, 0] * np.cos(lead_psi) + ahead[:, 1] * np.sin(lead_psi) > 0.0
        return k[keep], points[keep]

    def speed(self, pos: np.ndarray, psi: np.ndarray, sog: np.ndarray,
              v_min: np.ndarray, v_max: np.ndarray) -> np.ndarray:
        """Desired speed of each follower (F,)."""
        lead_psi = psi[self.leaders]
        ahead = self.station(pos, psi) - pos[self.followers]
        gap = ahead[:, 0] * np.cos(lead_psi) + ahead[:, 1] * np.sin(lead_psi)
        return np.clip(sog[self.leaders] + self.gap_gain * gap, v_min, v_max)
