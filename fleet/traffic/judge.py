"""Every encounter judged against the rules of the road, after Woerner, Benjamin, Novitzky and
Leonard, "Quantifying protocol evaluation for autonomous collision avoidance" (Autonomous
Robots, 2018): from the tracks, as their post-mission evaluation does, not from what a helm
believed.

A pair of vessels of different convoys within `detect_m` makes an encounter when, at their
velocities, it would close within `risk_m` within `horizon_s`; a pair that has had one
makes another only when that holds look after look for `risk_hold_s` (a vessel turning back
to its route after giving way points its velocity across the other's track for a moment).
Each vessel's situation is decided when the risk was first seen (fleet.traffic.helm `classify`,
on its course over ground), with its heading and speed. Until the pair opens again (past
its least range and well beyond risk_m) every look notes how far each vessel has turned each
way and changed its speed since, its first detectable manoeuvre, and what it changed before
the closest approach first came within extremis_s (or the range within risk_m); at the
least range (between looks, the relative motion's closest point) it notes who was ahead of
whom. Then, for each vessel:

    safety     1 at or beyond safe_cpa_m, falling by NEAR_MISS_DROP linearly to the near
               miss range, by COLLISION_DROP more to the collision range, 0 within it
    delay      P_delay = (early_s - lead) / (early_s - late_s), clipped to 0..1, with lead
               the time from the first manoeuvre to when the closest approach was due as
               the risk was first seen (1: none; a turn that itself brings the least range
               early is not late)
    apparent   P_na = 1 - max(course change / apparent_course_deg,
                              speed change / apparent_speed_pct), clipped
    give-way (rule 16; 13, 14 and 15 add their own):
               score = safety (1 - P_delay) (1 - P_na)
                       - PORT_PENALTY if it turned to port (head-on, crossing)
                       - AHEAD_PENALTY if it crossed ahead of the stand-on vessel (crossing)
    stand-on (rule 17):
               score = safety - P_so - PORT_PENALTY if it turned to port for a vessel on
               its port side, with P_so the course and speed it changed (summed look to
               look) before extremis as a share of the apparent change, leaving out what it
               changed while it gave way to another vessel (it cannot hold on for one and
               keep out of another's way)
and the encounter passes with a score of pass_score or more and no near miss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from fleet.sim.grid import near_pairs
from fleet.traffic.encounters import cpa_tcpa
from fleet.traffic.helm import (
    GIVES_WAY,
    RULES,
    SITUATION_NAMES,
    Situation,
    classify,
    convoys,
    course_of,
    wrap_deg,
)
from links.table import Fields

NEAR_MISS_DROP = 0.4  # safety lost from safe_cpa_m to the near-miss range
COLLISION_DROP = 0.6  # ... and from there to the collision range
PORT_PENALTY = 0.5
AHEAD_PENALTY = 0.5
MIN_SPEED_MPS = 0.5  # speed changes are shares of at least this
GIVE_WAY_CODES = np.array([int(s) for s in GIVES_WAY])


class Watched(Fields):
    """An encounter being watched, a column per encounter."""

    A = "-", "the first vessel (the lower index)"
    B = "-", "the second vessel"
    T0 = "s", "when its risk was first seen"
    DUE_T = "s", "when the closest approach was due then"
    LEAST = "m", "the least range so far (between looks: the relative motion's closest point)"
    LEAST_T = "s", "when"
    IN_EXTREMIS = "0/1", "the closest approach has come within extremis_s, or the range within "\
        "risk_m"
    OVER = "0/1", "set by a look: the pair has opened well clear, or left detect_m"


class Side(Fields):
    """One vessel's part of a watched encounter: table[side, FIELD, encounter], side 0 the
    encounter's A, 1 its B."""

    SITUATION = "-", "fleet.traffic.helm Situation toward the other, as the risk was first seen"
    PSI0 = "rad", "its heading then"
    U0 = "m/s", "its speed then"
    STARBOARD = "deg", "the greatest turn to starboard since"
    PORT = "deg", "... to port"
    SPEED_CHANGE = "-", "the greatest speed change since, a share of U0"
    HELD_COURSE = "deg", "course changed, look to look, before extremis, giving way to no other"
    HELD_SPEED = "-", "speed changed likewise, shares of U0"
    OWN_PORT = "deg", "turned to port while closing, giving way to no other"
    LAST_PSI = "rad", "its heading at the last look (NaN: none yet)"
    LAST_SPEED = "m/s", "its speed then"
    ACTED_T = "s", "its first detectable manoeuvre (NaN: none)"
    AT_STARBOARD = "deg", "STARBOARD at the least range"
    AT_PORT = "deg", "PORT at the least range"
    AT_SPEED = "-", "SPEED_CHANGE at the least range"
    AHEAD = "0/1", "it was ahead of the other's beam at the least range"


class Knob(Fields):
    """The scoring's knobs as the compiled look takes them."""

    DETECT = "m", "colregs.detect_m"
    RISK = "m", "colregs.risk_m"
    EXTREMIS = "s", "colregs.extremis_s"
    INTERVAL = "s", "colregs.interval_s"
    DETECTABLE_COURSE = "deg", "colregs.detectable_course_deg"
    DETECTABLE_SPEED = "-", "colregs.detectable_speed_pct / 100"


@njit(cache=True)
def _look_all(t, eta, world_vel, w, side, count, knob, give_way_codes):
    """One look at the first `count` watched encounters (columns of w and side) at t: each
    vessel's turns and speed changes, the least range, extremis; sets w[OVER]."""
    giving_way = np.zeros(eta.shape[0], dtype=np.bool_)
    for c in range(count):
        for s, field_ in ((0, Watched.A), (1, Watched.B)):
            for code in give_way_codes:
                if side[s, Side.SITUATION, c] == code:
                    giving_way[int(w[field_, c])] = True
    for c in range(count):
        a, b = int(w[Watched.A, c]), int(w[Watched.B, c])
        dx, dy = eta[b, 0] - eta[a, 0], eta[b, 1] - eta[a, 1]
        vx, vy = world_vel[b, 0] - world_vel[a, 0], world_vel[b, 1] - world_vel[a, 1]
        r = math.sqrt(dx * dx + dy * dy)
        _, tc = cpa_tcpa(dx, dy, vx, vy)
        speed2, closing = vx * vx + vy * vy, dx * vx + dy * vy
        # the least range since the last look: the relative motion's closest point in it
        back = min(max(-closing / speed2, -knob[Knob.INTERVAL]), 0.0) if speed2 > 0.0 else 0.0
        r_least = math.sqrt((dx + vx * back) ** 2 + (dy + vy * back) ** 2)
        for s in range(2):
            k = a if s == 0 else b
            p = side[s, :, c]
            speed = math.sqrt(world_vel[k, 0] ** 2 + world_vel[k, 1] ** 2)
            turn = wrap_deg(math.degrees(eta[k, 2] - p[Side.PSI0]))
            dv = abs(speed - p[Side.U0]) / max(p[Side.U0], MIN_SPEED_MPS)
            p[Side.STARBOARD] = max(p[Side.STARBOARD], turn)
            p[Side.PORT] = max(p[Side.PORT], -turn)
            p[Side.SPEED_CHANGE] = max(p[Side.SPEED_CHANGE], dv)
            if math.isnan(p[Side.ACTED_T]) and (abs(turn) >= knob[Knob.DETECTABLE_COURSE]
                                                or dv >= knob[Knob.DETECTABLE_SPEED]):
                p[Side.ACTED_T] = t
            if not giving_way[k] and not math.isnan(p[Side.LAST_PSI]):
                step = wrap_deg(math.degrees(eta[k, 2] - p[Side.LAST_PSI]))
                if r <= w[Watched.LEAST, c]:  # still closing
                    p[Side.OWN_PORT] += max(-step, 0.0)
                if w[Watched.IN_EXTREMIS, c] == 0.0:
                    p[Side.HELD_COURSE] += abs(step)
                    p[Side.HELD_SPEED] += abs(speed - p[Side.LAST_SPEED]) / max(
                        p[Side.U0], MIN_SPEED_MPS)
            p[Side.LAST_PSI], p[Side.LAST_SPEED] = eta[k, 2], speed
        if (0.0 < tc <= knob[Knob.EXTREMIS]) or r < knob[Knob.RISK]:
            w[Watched.IN_EXTREMIS, c] = 1.0
        if r_least < w[Watched.LEAST, c]:
            w[Watched.LEAST, c], w[Watched.LEAST_T, c] = r_least, t + back
            for s in range(2):
                k, other = (a, b) if s == 0 else (b, a)
                p = side[s, :, c]
                p[Side.AT_STARBOARD], p[Side.AT_PORT] = p[Side.STARBOARD], p[Side.PORT]
                p[Side.AT_SPEED] = p[Side.SPEED_CHANGE]
                ahead = ((eta[k, 0] - eta[other, 0]) * math.cos(eta[other, 2])
                         + (eta[k, 1] - eta[other, 1]) * math.sin(eta[other, 2]))
                p[Side.AHEAD] = 1.0 if ahead > 0.0 else 0.0
        # over once it opens well clear (a stand-on vessel's late turn may open the range
        # for a while before the pair closes again)
        risk = knob[Knob.RISK]
        w[Watched.OVER, c] = 1.0 if ((tc == 0.0 and r > max(2.0 * risk,
                                                             w[Watched.LEAST, c] + risk))
                                     or r > knob[Knob.DETECT]) else 0.0


@njit(cache=True)
def _risky(keys, eta, world_vel, convoy, risk, horizon):
    """Of the pair keys (i * n + j) given, those of different convoys that would close within
    risk (m) within horizon (s) at their velocities (a big fleet has many pairs in range and
    few risks)."""
    n = eta.shape[0]
    out = np.empty(keys.size, dtype=np.int64)
    count = 0
    for key in keys:
        a, b = key // n, key % n
        if convoy[a] == convoy[b]:
            continue
        miss, tc = cpa_tcpa(eta[b, 0] - eta[a, 0], eta[b, 1] - eta[a, 1],
                            world_vel[b, 0] - world_vel[a, 0], world_vel[b, 1] - world_vel[a, 1])
        if 0.0 < tc <= horizon and miss < risk:
            out[count] = key
            count += 1
    return out[:count]


@dataclass
class Judged:
    """One vessel's encounter, judged."""

    vessel: int
    other: int
    situation: str
    rule: int | None
    cpa_m: float
    cpa_t: float
    safety: float
    score: float
    delay_penalty: float
    apparent_penalty: float
    port_turn: bool
    crossed_ahead: bool
    stand_on_penalty: float
    action_s: float | None  # s from its first manoeuvre to when the closest approach was due
    passed: bool


@dataclass
class _Tally:
    scores: list[float] = field(default_factory=list)
    safety: list[float] = field(default_factory=list)
    passed: int = 0


class ColregsEvaluation:
    """The judged encounters of a world of vessels whose leaders are `leaders`."""

    def __init__(self, leaders: list[int], scoring, near_miss_m: float, collision_m: float):
        """scoring: the scenario's colregs (fleet.config.scenario.ColregsScoring)."""
        self.x, self.near_miss_m, self.collision_m = scoring, near_miss_m, collision_m
        x = scoring
        self.knob = np.array([x.detect_m, x.risk_m, x.extremis_s, x.interval_s,
                              x.detectable_course_deg, x.detectable_speed_pct / 100.0])
        self.convoy = convoys(leaders)
        self.column: dict[tuple[int, int], int] = {}  # a watched pair's column
        self.w = Watched.zeros(16)
        self.side = np.zeros((2, len(Side), 16))
        self.pending: dict[tuple[int, int], tuple] = {}  # risks seen, not yet for risk_hold_s
        self.judged: set[tuple[int, int]] = set()  # pairs that have had an encounter
        self.next_t = self.last_look_t = 0.0
        self.tally = [_Tally() for _ in leaders]

    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray) -> list[Judged]:
        if t < self.next_t or eta.shape[0] < 2:
            return []
        self.next_t = t + self.x.interval_s - 1e-9
        self.last_look_t = t
        seen = {}
        for a, b in self._new_risks(eta, world_vel):
            if (a, b) in self.column:
                continue
            first = self.pending.get((a, b)) or self._sighting(t, a, b, eta, world_vel)
            if (a, b) not in self.judged or t - first[0] >= self.x.risk_hold_s:
                self._open((a, b), first)
            else:
                seen[(a, b)] = first
        self.pending = seen  # a risk that is not seen again is forgotten
        count = len(self.column)
        if not count:
            return []
        _look_all(t, eta, world_vel, self.w, self.side, count, self.knob, GIVE_WAY_CODES)
        out = []
        for c in sorted(np.flatnonzero(self.w[Watched.OVER, :count]).tolist(), reverse=True):
            key = (int(self.w[Watched.A, c]), int(self.w[Watched.B, c]))
            out += self._judge(c)
            self.judged.add(key)
            self._close(c)
        return out

    def finish(self) -> list[Judged]:
        """At the run's end: the encounters already past their closest approach (the range
        has risen since its least); one still closing cannot be judged."""
        out = []
        for c in range(len(self.column)):
            if self.w[Watched.LEAST_T, c] < self.last_look_t - 1e-9:
                out += self._judge(c)
        self.column.clear()
        return out

    def _new_risks(self, eta, world_vel) -> list[tuple[int, int]]:
        """The pairs of different convoys within detect_m that would close within risk_m
        within horizon_s at their velocities."""
        x = self.x
        keys = _risky(near_pairs(eta, x.detect_m), eta, world_vel, self.convoy, x.risk_m,
                      x.horizon_s)
        return [divmod(k, eta.shape[0]) for k in keys.tolist()]

    def _sighting(self, t, a, b, eta, world_vel) -> tuple:
        """The encounter as it stands when its risk is first seen: (t0, due_t, and each
        vessel's situation, heading and speed)."""
        x = self.x
        ca, cb = course_of(world_vel[a], eta[a, 2]), course_of(world_vel[b], eta[b, 2])
        ua, ub = float(np.hypot(*world_vel[a])), float(np.hypot(*world_vel[b]))
        sa = classify(eta[a, :2], ca, ua, eta[b, :2], cb, ub, x.head_on_deg, x.overtaking_deg)
        sb = classify(eta[b, :2], cb, ub, eta[a, :2], ca, ua, x.head_on_deg, x.overtaking_deg)
        _, tc = cpa_tcpa(*(eta[b, :2] - eta[a, :2]), *(world_vel[b] - world_vel[a]))
        return t, t + tc, (sa, eta[a, 2], ua), (sb, eta[b, 2], ub)

    def _open(self, key: tuple[int, int], first: tuple) -> None:
        c = len(self.column)
        if c == self.w.shape[1]:  # room for twice as many
            self.w = np.concatenate((self.w, np.zeros_like(self.w)), axis=1)
            self.side = np.concatenate((self.side, np.zeros_like(self.side)), axis=2)
        self.column[key] = c
        t0, due_t, *sides = first
        self.w[:, c] = 0.0
        self.w[Watched.A, c], self.w[Watched.B, c] = key
        self.w[Watched.T0, c], self.w[Watched.DUE_T, c] = t0, due_t
        self.w[Watched.LEAST, c] = math.inf
        self.side[:, :, c] = 0.0
        for s, (situation, psi0, u0) in enumerate(sides):
            p = self.side[s, :, c]
            p[Side.SITUATION], p[Side.PSI0], p[Side.U0] = int(situation), psi0, u0
            p[Side.LAST_PSI] = p[Side.ACTED_T] = math.nan

    def _close(self, c: int) -> None:
        """Column c's encounter is over: the last column takes its place."""
        last = len(self.column) - 1
        del self.column[(int(self.w[Watched.A, c]), int(self.w[Watched.B, c]))]
        if c != last:
            self.w[:, c], self.side[:, :, c] = self.w[:, last], self.side[:, :, last]
            self.column[(int(self.w[Watched.A, c]), int(self.w[Watched.B, c]))] = c

    def _safety(self, r: float) -> float:
        x, nm, col = self.x, self.near_miss_m, self.collision_m
        if r >= x.safe_cpa_m:
            return 1.0
        if r >= nm:
            return 1.0 - NEAR_MISS_DROP * (x.safe_cpa_m - r) / max(x.safe_cpa_m - nm, 1e-9)
        if r >= col:
            return 1.0 - NEAR_MISS_DROP - COLLISION_DROP * (nm - r) / max(nm - col, 1e-9)
        return 0.0

    def _judge(self, c: int) -> list[Judged]:
        x, w = self.x, self.w[:, c]
        least, least_t = float(w[Watched.LEAST]), float(w[Watched.LEAST_T])
        safety = self._safety(least)
        a, b = int(w[Watched.A]), int(w[Watched.B])
        out = []
        for s, (k, other) in enumerate(((a, b), (b, a))):
            p = self.side[s, :, c]
            situation = Situation(int(p[Side.SITUATION]))
            acted = float(p[Side.ACTED_T])
            # how long before the closest approach was due (when nobody had acted) it acted
            lead = float(w[Watched.DUE_T]) - acted if not math.isnan(acted) and \
                acted <= least_t else None
            delay = 1.0 if lead is None else \
                min(max((x.early_s - lead) / (x.early_s - x.late_s), 0.0), 1.0)
            made = max(max(p[Side.AT_STARBOARD], p[Side.AT_PORT]) / x.apparent_course_deg,
                       100.0 * p[Side.AT_SPEED] / x.apparent_speed_pct)
            apparent = 1.0 - min(float(made), 1.0)
            # a give-way vessel's turn from its heading at detection; a stand-on vessel's
            # own turns for this encounter, not those it made giving way to another vessel
            port_turn = bool((p[Side.AT_PORT] if situation in GIVES_WAY else p[Side.OWN_PORT])
                             >= x.detectable_course_deg)
            ahead = bool(p[Side.AHEAD]) and situation == Situation.CROSSING_GIVE_WAY \
                and least < x.risk_m
            stand_on = 0.0
            if situation in GIVES_WAY:
                score = safety * (1.0 - delay) * (1.0 - apparent)
                if situation in (Situation.HEAD_ON, Situation.CROSSING_GIVE_WAY) and port_turn:
                    score -= PORT_PENALTY
                if ahead:
                    score -= AHEAD_PENALTY
            else:
                stand_on = min(max(p[Side.HELD_COURSE] / x.apparent_course_deg,
                                   100.0 * p[Side.HELD_SPEED] / x.apparent_speed_pct), 1.0)
                score = safety - stand_on
                if situation == Situation.CROSSING_STAND_ON and port_turn:
                    score -= PORT_PENALTY
            score = min(max(float(score), 0.0), 1.0)
            passed = least > self.near_miss_m and score >= x.pass_score
            tally = self.tally[k]
            tally.scores.append(score)
            tally.safety.append(safety)
            tally.passed += passed
            out.append(Judged(k, other, SITUATION_NAMES[situation], RULES.get(situation),
                              least, least_t, safety, score, delay, apparent, port_turn,
                              ahead, float(stand_on), lead, passed))
        return out

    def metrics(self, i: int) -> dict[str, float | int | None]:
        """Vessel i's judged encounters: how many, how many passed, the least and mean rule
        score and the least safety (None: none judged)."""
        t = self.tally[i]
        return {"colregs_encounters": len(t.scores), "colregs_passed": t.passed,
                "colregs_score_min": min(t.scores) if t.scores else None,
                "colregs_score_mean": float(np.mean(t.scores)) if t.scores else None,
                "colregs_safety_min": min(t.safety) if t.safety else None}
