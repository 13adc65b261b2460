"""Encounters between vessels, as MOOS-IvP's uFldCollisionDetect reports them.

Every pair of vessels within the watch range (1.5 x the encounter range, as its CPAMonitor
ignores pairs beyond) is followed from look to look: its range, whether it is closing, and
the least range of the current approach. When a closing pair turns to opening (the range has
risen more than the swing range above that least range: the hysteresis that keeps a follower
wobbling at a steady distance from reporting at every wobble), its closest point of approach
is an event if it lies within the encounter range: a `collision` at or under the collision
range, a `near_miss` at or under the near-miss range, otherwise an `encounter`. Every one
counts as an encounter of both vessels, as uFldCollisionDetect counts them.

Ranges are between the vessels' reference points (their centres), as MOOS-IvP's node reports
give them; hull contact is fleet.sim.contact's. The pairs are looked at every interval_s (0.1 s by
default: uFldCollisionDetect sees node reports at their rate), and the least range between
two looks is the relative motion's closest point (`cpa_tcpa`, the vessels taken at their
velocities of the look), not only the ranges looked at. The pairs that could come within
the watch range are found on a uniform grid (fleet.sim.grid), linear in the fleet, out to SKIN_M
beyond it, and the search runs again only once the fleet's top speed could have closed that
margin (a Verlet list): a look takes those candidates alone. Tracked pairs live in arrays
sorted by pair key (i * n + j).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from fleet.sim.grid import fastest, near_pairs
from links.compiled import hypot
from links.table import Fields

EVENT_KINDS = ("encounter", "near_miss", "collision")
ENCOUNTER, NEAR_MISS, COLLISION = range(3)
WATCH_FACTOR = 1.5  # uFldCollisionDetect: pairs beyond 1.5 x the encounter range are ignored
SKIN_M = 20.0  # candidates are searched for this far beyond the watch range


class Pair(Fields):
    """A tracked pair, a row per pair (the rows sorted by pair key, i * n + j)."""

    RANGE = "m", "the range at the last look"
    CLOSING = "0/1", "the range is falling (past the swing range)"
    LEAST = "m", "the least range of the current approach"
    MOST = "m", "the greatest range since the pair last closed"
    LEAST_T = "s", "when the least range was"
    MID_N = "m", "north of the pair's midpoint then"
    MID_E = "m", "east of the pair's midpoint then"


class Report(Fields):
    """A closest approach reported, a row per event."""

    A = "-", "the first vessel (the lower index)"
    B = "-", "the second vessel"
    KIND = "-", "EVENT_KINDS by index"
    CPA = "m", "the range at the closest point of approach"
    T = "s", "when it was"
    MID_N = "m", "north of the pair's midpoint then"
    MID_E = "m", "east of the pair's midpoint then"
    BEARING_AB = "deg", "B's bearing from A's bow, clockwise, 0-360, as the pair opens"
    BEARING_BA = "deg", "A's bearing from B's bow"


PAIR_FIELDS, REPORT_FIELDS = len(Pair), len(Report)


@njit(cache=True, inline="always")
def cpa_tcpa(dn, de, vn, ve):
    """(CPA, TCPA) of a pair at relative position (dn, de) (m) and relative velocity
    (vn, ve) (m/s), both of the second from the first: the least range ahead at constant
    velocities and when (0 if they are already opening or not moving relative to each
    other)."""
    closing_rate = dn * vn + de * ve
    speed2 = vn * vn + ve * ve
    if closing_rate >= 0.0 or speed2 == 0.0:
        return hypot(dn, de), 0.0
    t = -closing_rate / speed2
    return hypot(dn + vn * t, de + ve * t), t


@njit(cache=True, inline="always")
def _bearing_deg(eta, a, b):
    """b's bearing from a's bow, clockwise, in [0, 360)."""
    bearing = math.atan2(eta[b, 1] - eta[a, 1], eta[b, 0] - eta[a, 0]) - eta[a, 2]
    return math.degrees(bearing) % 360.0


@njit(cache=True, inline="always")
def _report(r, i, j, row, eta, near_miss, collision):
    """Report row r: pair (i, j)'s closest approach, from its tracked row."""
    cpa = row[Pair.LEAST]
    r[Report.A], r[Report.B], r[Report.CPA], r[Report.T] = i, j, cpa, row[Pair.LEAST_T]
    r[Report.KIND] = COLLISION if cpa <= collision else (
        NEAR_MISS if cpa <= near_miss else ENCOUNTER)
    r[Report.MID_N], r[Report.MID_E] = row[Pair.MID_N], row[Pair.MID_E]
    r[Report.BEARING_AB], r[Report.BEARING_BA] = _bearing_deg(eta, i, j), _bearing_deg(eta, j, i)


@njit(cache=True)
def _track(t, dt, eta, vel, candidates, keys_before, pairs_before, ranges, closest):
    """One look, dt after the last, at every candidate pair within watch: (keys, pairs,
    reports). ranges: (encounter, near miss, collision, swing, watch), m; closest: each
    vessel's least range so far, lowered in place."""
    n = eta.shape[0]
    encounter, near_miss, collision, swing = ranges[0], ranges[1], ranges[2], ranges[3]
    keys = np.empty(candidates.size, dtype=np.int64)
    pairs = np.empty((candidates.size, PAIR_FIELDS))
    reports = np.empty((candidates.size, REPORT_FIELDS))
    count = tracked = 0
    for key in candidates:
        i, j = key // n, key % n
        dn, de = eta[j, 0] - eta[i, 0], eta[j, 1] - eta[i, 1]
        now = hypot(dn, de)
        if now > ranges[4]:
            continue
        p = tracked
        keys[p] = key
        tracked += 1
        mid_n, mid_e = 0.5 * (eta[i, 0] + eta[j, 0]), 0.5 * (eta[i, 1] + eta[j, 1])
        row = pairs[p]
        q = np.searchsorted(keys_before, key)
        if q == keys_before.size or keys_before[q] != key:  # new: watched from now
            row[Pair.RANGE] = row[Pair.LEAST] = row[Pair.MOST] = now
            row[Pair.CLOSING], row[Pair.LEAST_T] = 0.0, t
            row[Pair.MID_N], row[Pair.MID_E] = mid_n, mid_e
            closest[i], closest[j] = min(closest[i], now), min(closest[j], now)
            continue
        row[:] = pairs_before[q]
        vn, ve = vel[j, 0] - vel[i, 0], vel[j, 1] - vel[i, 1]
        # the least range since the last look: back along the relative motion from now
        least, back = cpa_tcpa(dn, de, -vn, -ve)
        if back > dt:
            least, back = row[Pair.RANGE], dt
        closest[i], closest[j] = min(closest[i], least), min(closest[j], least)
        if now < row[Pair.RANGE] and row[Pair.CLOSING] == 0.0 and row[Pair.MOST] - now > swing:
            row[Pair.CLOSING], row[Pair.LEAST] = 1.0, np.inf  # a new approach
        if least < row[Pair.LEAST]:
            row[Pair.LEAST], row[Pair.LEAST_T] = least, t - back
            row[Pair.MID_N] = mid_n - 0.5 * (vel[i, 0] + vel[j, 0]) * back
            row[Pair.MID_E] = mid_e - 0.5 * (vel[i, 1] + vel[j, 1]) * back
        if now > row[Pair.RANGE]:
            if row[Pair.CLOSING] == 1.0 and now - row[Pair.LEAST] > swing:  # past its closest
                row[Pair.CLOSING], row[Pair.MOST] = 0.0, now
                if row[Pair.LEAST] <= encounter:
                    _report(reports[count], i, j, row, eta, near_miss, collision)
                    count += 1
            row[Pair.MOST] = max(row[Pair.MOST], now)
        row[Pair.RANGE] = now
    return keys[:tracked], pairs[:tracked], reports[:count]


@njit(cache=True)
def _step(t, dt, eta, vel, candidates, skin_left, keys, pairs, ranges, closest):
    """(candidates, skin_left, keys, pairs, reports) at t, dt after the last look: the
    candidates searched for again once the skin is used up, then tracked."""
    skin_left -= 2.0 * fastest(vel) * dt
    if skin_left < 0.0:
        candidates, skin_left = near_pairs(eta, ranges[4] + SKIN_M), SKIN_M
    keys, pairs, reports = _track(t, dt, eta, vel, candidates, keys, pairs, ranges, closest)
    return candidates, skin_left, keys, pairs, reports


@dataclass(frozen=True)
class Encounter:
    a: int
    b: int
    kind: str  # one of EVENT_KINDS
    cpa_m: float
    t: float  # s, the moment of the closest approach
    mid_ne: tuple[float, float]  # m, the pair's midpoint then
    bearing_ab_deg: float  # b's bearing from a's bow as they open
    bearing_ba_deg: float


class Encounters:
    """Every pair's approaches in a world of n vessels, stepped with it."""

    def __init__(self, n: int, encounter_m: float, near_miss_m: float, collision_m: float,
                 swing_m: float, interval_s: float):
        self.interval_s = interval_s
        self.last_t = self.next_t = 0.0
        self.ranges = np.array([encounter_m, near_miss_m, collision_m, swing_m,
                                WATCH_FACTOR * encounter_m])
        self.keys = np.zeros(0, dtype=np.int64)
        self.candidates = np.zeros(0, dtype=np.int64)
        self.skin_left_m = 0.0  # how much nearer any two vessels may have come since the search
        self.pairs = np.zeros((0, len(Pair)))
        self.closest = np.full(n, np.inf)  # m, each vessel's least range to any within watch
        self.counts = np.zeros((len(EVENT_KINDS), n), dtype=np.int64)

    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray) -> list[Encounter]:
        """After the world's step to t: the closest approaches that have ended, every
        interval_s (between looks, each pair's closest point is its relative motion's)."""
        if t < self.next_t or self.closest.size < 2:
            return []
        dt, self.last_t, self.next_t = t - self.last_t, t, t + self.interval_s - 1e-9
        self.candidates, self.skin_left_m, self.keys, self.pairs, reports = _step(
            t, dt, eta, world_vel, self.candidates, self.skin_left_m, self.keys, self.pairs,
            self.ranges, self.closest)
        if not reports.shape[0]:
            return []
        out = []
        for row in reports.tolist():
            a, b, kind = int(row[Report.A]), int(row[Report.B]), int(row[Report.KIND])
            self.counts[kind, [a, b]] += 1
            out.append(Encounter(a, b, EVENT_KINDS[kind], row[Report.CPA], row[Report.T],
                                 (row[Report.MID_N], row[Report.MID_E]),
                                 row[Report.BEARING_AB], row[Report.BEARING_BA]))
        return out

    def metrics(self, i: int) -> dict[str, float | int | None]:
        """Vessel i's: its closest approach to any other vessel within the watch range (None:
        none came so close), and its reported approaches by kind (encounters: all of them)."""
        closest = self.closest[i]
        return {"closest_approach_m": float(closest) if math.isfinite(closest) else None,
                "encounters": int(self.counts[:, i].sum()),
                "near_misses": int(self.counts[NEAR_MISS, i]),
                "collisions": int(self.counts[COLLISION, i])}
