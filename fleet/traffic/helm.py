"""The rules of the road (COLREGs rules 13-17) for the autonomous boats: which situation two
vessels are in, and the helm that gives way as the rules say.

Situations, from the own vessel's point of view, decided when a target first makes a risk of
collision and kept until the encounter is over (the rules bind from that moment: a give-way
vessel's own turn must not make it a stand-on one):

- overtaking (rule 13): the own vessel comes up on the target from within `overtaking_deg`
  of dead astern of it, faster: it keeps out of the way;
- overtaken: the target does that to the own vessel: the own vessel stands on (rule 17);
- head-on (rule 14): each within `head_on_deg` of dead ahead of the other: both alter course
  to starboard;
- crossing, give-way (rules 15, 16): the target is on the own vessel's starboard side: keep
  out of its way, avoid crossing ahead of it, act early and substantially;
- crossing, stand-on (rule 17): the target is on the port side: keep course and speed, act
  only when the give-way vessel does not (here: extremis_s before the closest approach), and
  then not to port.

The helm (`ColregsHelm`) is scenario-based, as the SB-MPC of Johansen et al. (2016): every
interval_s each vessel with `autopilot.avoidance.enabled` tries every course offset from the
guidance's course and every share of its desired speed, predicts itself on that velocity and
each AIS target dead-reckoned from its last report at the velocity it reported, over the
horizon, and takes the candidate of least cost:

    collision  COLLISION_WEIGHT x (1 + the depth of the intrusion) x exp(-t / (horizon / 2))
               at the worst time t the candidate comes within safety_m of a target, and
               CLOSE_WEIGHT x the time it spends within risk_m, each moment weighted by how
               far in and by the same exp(-t / (horizon / 2)), per horizon / 2 (a pass that
               makes a new risk of collision, as a return to the route too soon would, and
               a run alongside a target that never draws clear)
    rules      APPARENT_WEIGHT for an alteration smaller than apparent_deg (and less than
               half the speed) as the give-way vessel;
               PORT_WEIGHT for a course to port of the heading the encounter began with,
               in a head-on, as give-way or (in extremis) as stand-on of a crossing;
               AHEAD_WEIGHT for crossing ahead of a stand-on vessel within risk_m;
               STAND_ON_WEIGHT for any change of course or speed (from the last decision)
               as the stand-on vessel before extremis_s, unless it gives way to another
               target (it cannot keep out of one vessel's way and hold on for another)
    deviation  (offset / 90 deg)^2 (port twice), SLOW_WEIGHT x the speed taken off, and
               CHANGE_WEIGHT x the change from the last decision (no dithering; none for
               going back to the guidance's course and speed once no encounter lasts)

An encounter is over once the target is past and clear: opening even on the guidance's
course and speed, to which the vessel will go back, and completed_m off. The offset is added
to the guidance's course and the share to its speed in the autopilot's compiled step
(ApState.AVOID_COURSE, AVOID_SPEED_CUT); with no encounter left going back to 0 and 1 costs
nothing, and the vessel makes for its waypoint, its station or its course again. A vessel's own
convoy (its leader's chain and their followers) is not traffic to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numba import njit

from fleet.autopilot.settings import AvoidanceSettings
from fleet.autopilot.tables import ApMode, ApState

COLLISION_WEIGHT = 10.0
PORT_WEIGHT = 3.0
AHEAD_WEIGHT = 3.0
APPARENT_WEIGHT = 1.0
CLOSE_WEIGHT = 2.0
STAND_ON_WEIGHT = 30.0  # above any collision cost: the stand-on vessel holds on
SLOW_WEIGHT = 2.0  # a turn is the more apparent action (rule 8 b): slowing costs more
CHANGE_WEIGHT = 0.5
PREDICT_STEP_S = 0.5
MIN_COURSE_SPEED = 0.5  # m/s: slower than this a vessel's course is its heading
PORT_TOLERANCE = math.radians(5.0)  # a course this far to port of the heading is a port turn


class Situation(IntEnum):
    NONE = 0
    HEAD_ON = 1
    CROSSING_GIVE_WAY = 2
    CROSSING_STAND_ON = 3
    OVERTAKING = 4
    OVERTAKEN = 5


SITUATION_NAMES = tuple(s.name.lower() for s in Situation)
RULES = {Situation.HEAD_ON: 14, Situation.CROSSING_GIVE_WAY: 16,
         Situation.CROSSING_STAND_ON: 17, Situation.OVERTAKING: 13, Situation.OVERTAKEN: 17}
GIVES_WAY = (Situation.HEAD_ON, Situation.CROSSING_GIVE_WAY, Situation.OVERTAKING)
STANDS_ON = (Situation.CROSSING_STAND_ON, Situation.OVERTAKEN)


@njit(cache=True)
def wrap_deg(a: float) -> float:
    """a in (-180, 180]."""
    return -((-a + 180.0) % 360.0 - 180.0)


def wrap_pi_array(a: np.ndarray) -> np.ndarray:
    """a (rad) in [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def course_of(vel: np.ndarray, psi: float) -> float:
    """A vessel's course over ground (rad), its heading when it hardly moves."""
    return math.atan2(vel[1], vel[0]) if math.hypot(*vel) >= MIN_COURSE_SPEED else psi


def classify(own: np.ndarray, own_course: float, own_speed: float, target: np.ndarray,
             target_course: float, target_speed: float, head_on_deg: float,
             overtaking_deg: float) -> Situation:
    """The own vessel's situation toward a target (positions NED m, courses rad, m/s)."""
    d = target - own
    beta = wrap_deg(math.degrees(math.atan2(d[1], d[0]) - own_course))  # target from own bow
    alpha = wrap_deg(math.degrees(math.atan2(-d[1], -d[0]) - target_course))  # own from its
    astern = 180.0 - overtaking_deg
    if abs(alpha) > astern and own_speed > target_speed:
        return Situation.OVERTAKING
    if abs(beta) > astern and target_speed > own_speed:
        return Situation.OVERTAKEN
    if abs(beta) < head_on_deg and abs(alpha) < head_on_deg:
        return Situation.HEAD_ON
    return Situation.CROSSING_GIVE_WAY if beta > 0.0 else Situation.CROSSING_STAND_ON


def convoys(leaders: list[int]) -> np.ndarray:
    """Each vessel's convoy: the row of the vessel at the head of its leader chain."""
    head = np.arange(len(leaders))
    for i in range(len(leaders)):
        seen, k = {i}, i
        while leaders[k] >= 0 and leaders[k] not in seen:
            k = leaders[k]
            seen.add(k)
        head[i] = k
    return head


@dataclass
class AvoidanceEvent:
    """The helm of vessel `vessel` began (`start`) or ended giving way."""

    vessel: int
    state: str  # "start" or "end"
    offset_deg: float
    speed_share: float
    targets: list[int]
    situations: list[str]


class ColregsHelm:
    """The COLREGs helm of the rows of one autopilot's tables that have it on: the world's
    autopilot (a row per vessel) or the controller host's (its own rows)."""

    def __init__(self, helmed: dict[int, tuple[int, AvoidanceSettings]], convoy: np.ndarray,
                 state: np.ndarray, mode: np.ndarray):
        """helmed: each helmed row of the autopilot's state and mode -> (its vessel in the
        world, its settings); convoy: each vessel's convoy (`convoys`)."""
        self.rows = sorted(helmed)
        self.vessel = {row: v for row, (v, _) in helmed.items()}
        self.settings = {row: x for row, (_, x) in helmed.items()}
        self.state, self.mode, self.convoy = state, mode, convoy
        self.next_t = {i: 0.0 for i in self.rows}
        self._next_any = 0.0
        self.locked: dict[tuple[int, int], Situation] = {}  # (row, target): its situation
        self.lock_heading: dict[tuple[int, int], float] = {}  # rad, the own heading then
        self.in_extremis: set[tuple[int, int]] = set()  # encounters come within extremis_s
        self.avoiding: set[int] = set()
        self._candidates = {i: self._candidate_table(x) for i, x in self.settings.items()}

    @staticmethod
    def _candidate_table(x: AvoidanceSettings) -> tuple[np.ndarray, np.ndarray]:
        offsets = np.radians(np.repeat(x.course_offsets_deg, len(x.speed_shares)))
        shares = np.tile(np.asarray(x.speed_shares, dtype=float), len(x.course_offsets_deg))
        return offsets, shares

    def due(self, t: float) -> bool:
        """Some row decides at t (the others wait for their interval)."""
        return t >= self._next_any

    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray, external: np.ndarray,
             picture: tuple[np.ndarray, np.ndarray, np.ndarray]) -> list[AvoidanceEvent]:
        """Decide for the rows due at t, on the AIS picture (fleet.traffic.ais `picture`, a row per
        vessel); eta, world_vel and external are the autopilot's, by its rows: what it
        knows of its own vessels (pose, NED velocity) and which of them it does not steer."""
        out = []
        for i in self.rows:
            if t < self.next_t[i]:
                continue
            x = self.settings[i]
            self.next_t[i] = t + x.interval_s - 1e-9
            steering = not external[i] and self.mode[i] != ApMode.HOLD
            offset, share, targets = self._decide(i, x, eta, world_vel, picture) \
                if steering else (0.0, 1.0, [])
            was = i in self.avoiding
            now = offset != 0.0 or share != 1.0
            self.state[ApState.AVOID_COURSE, i] = offset
            self.state[ApState.AVOID_SPEED_CUT, i] = 1.0 - share
            if now != was:
                (self.avoiding.add if now else self.avoiding.discard)(i)
                out.append(AvoidanceEvent(
                    self.vessel[i], "start" if now else "end", round(math.degrees(offset), 1),
                    share,
                    targets, [SITUATION_NAMES[self.locked.get((i, j), Situation.NONE)]
                              for j in targets]))
        self._next_any = min(self.next_t.values())
        return out

    def _decide(self, i: int, x: AvoidanceSettings, eta: np.ndarray, world_vel: np.ndarray,
                picture) -> tuple[float, float, list[int]]:
        """Row i's (course offset rad, speed share, the targets weighed)."""
        known, pos, vel = picture
        p0, v0 = eta[i, :2], world_vel[i]
        rng = np.hypot(*(pos - p0).T)
        own = self.vessel[i]
        near = known & (self.convoy != self.convoy[own]) & (rng <= x.active_m)
        near[own] = False
        targets = np.flatnonzero(near).tolist()
        # the situation is judged on the course the guidance steers, not on a turn the helm
        # has already made for another target
        chi = self.state[ApState.LOS_PREV, i]
        own_speed = float(math.hypot(*v0))
        d, v = pos[targets] - p0, vel[targets] - v0
        speed2 = np.einsum("ij,ij->i", v, v)
        tc = np.maximum(-np.einsum("ij,ij->i", d, v) / np.where(speed2 > 0.0, speed2, 1.0), 0.0)
        c = np.hypot(*(d + v * tc[:, None]).T)
        # past and clear: opening even on the guidance's course and speed, to which the
        # vessel goes back when the encounter is over (its own alteration may be what opens)
        u = self.state[ApState.DESIRED_SPEED, i]
        v_back = vel[targets] - (u if math.isfinite(u) else own_speed) * np.array(
            [math.cos(chi), math.sin(chi)])
        opening_back = np.einsum("ij,ij->i", d, v_back) >= 0.0
        for k, j in enumerate(targets):
            key = (i, j)
            if key not in self.locked:
                if c[k] < x.risk_range_m and 0.0 < tc[k] < x.horizon_s:
                    self.lock_heading[key] = eta[i, 2]
                    self.locked[key] = classify(p0, chi, own_speed, pos[j],
                                                course_of(vel[j], 0.0),
                                                float(math.hypot(*vel[j])), x.head_on_deg,
                                                x.overtaking_deg)
                else:
                    continue
            elif tc[k] == 0.0 and opening_back[k] and rng[j] > x.completed_range_m:
                self._over(key)
                continue
            if tc[k] <= x.extremis_s:
                self.in_extremis.add(key)  # from now on the stand-on vessel may act
        weighed = set(targets)
        for key in [k for k in self.locked if k[0] == i and k[1] not in weighed]:
            self._over(key)  # out of range
        if not targets or not math.isfinite(u) or u <= 0.0:
            return 0.0, 1.0, []
        offsets, shares = self._candidates[i]
        course = chi + offsets
        v_cand = (shares * u)[:, None] * np.stack((np.cos(course), np.sin(course)), axis=1)
        cost, least, at_least = predicted_costs(p0, v_cand, pos[targets], vel[targets],
                                                x.horizon_s, x.safety_m, x.risk_range_m)
        cost += self._deviation_cost(i, offsets, shares)
        # a vessel that must keep out of the way of one target cannot stand on for another
        giving_way = any(self.locked.get((i, j)) in GIVES_WAY for j in targets)
        # holding on: the course offset and speed share of the last decision (an alteration
        # made for another target, now past, is the course the stand-on vessel keeps)
        held = (offsets == self.state[ApState.AVOID_COURSE, i]) & \
            (shares == 1.0 - self.state[ApState.AVOID_SPEED_CUT, i])
        for k, j in enumerate(targets):
            if (i, j) not in self.locked:
                continue
            # to port: of the heading the vessel had when the encounter began (a return to
            # the route before it is over is a turn to port too)
            port = wrap_pi_array(course - self.lock_heading[(i, j)]) < -PORT_TOLERANCE
            cost += self._rule_cost(self.locked[(i, j)], x, offsets, shares, port, held,
                                    least[:, k], at_least[:, k], vel[j],
                                    giving_way or (i, j) in self.in_extremis)
        k = int(np.argmin(cost))
        return float(offsets[k]), float(shares[k]), targets

    def _over(self, key: tuple[int, int]) -> None:
        del self.locked[key]
        del self.lock_heading[key]
        self.in_extremis.discard(key)

    def _deviation_cost(self, i: int, offsets: np.ndarray, shares: np.ndarray) -> np.ndarray:
        off = offsets / (0.5 * math.pi)
        prev_off = self.state[ApState.AVOID_COURSE, i] / (0.5 * math.pi)
        prev_share = 1.0 - self.state[ApState.AVOID_SPEED_CUT, i]
        # changing an alteration costs while an encounter it was made for lasts (rule 8 d:
        # until the other is finally past and clear); once none does, going back to the
        # guidance is free (else the alteration would be kept while any target is in range)
        change = np.abs(off - prev_off) + np.abs(shares - prev_share)
        if not any(key[0] == i for key in self.locked):
            change = np.where((offsets == 0.0) & (shares == 1.0), 0.0, change)
        return (np.where(off < 0.0, 2.0, 1.0) * off * off + SLOW_WEIGHT * (1.0 - shares)
                + CHANGE_WEIGHT * change)

    @staticmethod
    def _rule_cost(situation: Situation, x: AvoidanceSettings, offsets: np.ndarray,
                   shares: np.ndarray, port: np.ndarray, held: np.ndarray, least: np.ndarray,
                   at_least: np.ndarray, target_vel: np.ndarray, free: bool) -> np.ndarray:
        """The rules' costs of each candidate toward one target: least, each one's least
        range to it; at_least, where the own vessel is from it then; free: the stand-on
        vessel may act (in extremis, or giving way to another)."""
        cost = np.zeros(offsets.size)
        if situation in GIVES_WAY:  # an alteration, if any, readily apparent
            slight = (np.abs(offsets) < math.radians(x.apparent_deg)) & (shares > 0.5)
            cost += APPARENT_WEIGHT * (slight & ((offsets != 0.0) | (shares != 1.0)))
        if situation in (Situation.HEAD_ON, Situation.CROSSING_GIVE_WAY):
            cost += PORT_WEIGHT * port
        if situation == Situation.CROSSING_GIVE_WAY:
            # ahead of the stand-on vessel at the closest point, and near it
            speed = math.hypot(*target_vel)
            forward = at_least @ (target_vel / speed) if speed > 0.0 else np.zeros(offsets.size)
            cost += AHEAD_WEIGHT * ((forward > 0.0) & (least < x.risk_range_m))
        if situation in STANDS_ON:
            if not free:
                cost += STAND_ON_WEIGHT * ~held
            elif situation == Situation.CROSSING_STAND_ON:
                cost += PORT_WEIGHT * port  # rule 17 c: not to port for a vessel on the port side
        return cost


@njit(cache=True)
def predicted_costs(p0, v_cand, pos, vel, horizon, safety, risk):
    """Each candidate velocity's collision cost (see the module's docstring) against all the
    targets (positions pos, velocities vel), sampled every PREDICT_STEP_S over the horizon
    while within risk of a target; and per candidate and target the least range over the
    horizon and where the own vessel is from the target then (m)."""
    n_cand, n_tgt = v_cand.shape[0], pos.shape[0]
    cost = np.zeros(n_cand)
    least = np.empty((n_cand, n_tgt))
    at_least = np.empty((n_cand, n_tgt, 2))
    tau = 0.5 * horizon
    for k in range(n_cand):
        for j in range(n_tgt):
            rx, ry = p0[0] - pos[j, 0], p0[1] - pos[j, 1]
            vx, vy = v_cand[k, 0] - vel[j, 0], v_cand[k, 1] - vel[j, 1]
            v2, rv = vx * vx + vy * vy, rx * vx + ry * vy
            t_least = min(max(-rv / v2, 0.0), horizon) if v2 > 0.0 else 0.0
            x, y = rx + vx * t_least, ry + vy * t_least
            least[k, j] = math.sqrt(x * x + y * y)
            at_least[k, j, 0], at_least[k, j, 1] = x, y
            if least[k, j] >= risk:
                continue
            # the times within risk: |r + v t| < risk
            if v2 > 0.0:
                half = math.sqrt(max(rv * rv - v2 * (rx * rx + ry * ry - risk * risk), 0.0))
                first = max(math.ceil((-rv - half) / v2 / PREDICT_STEP_S), 0)
                last = min(math.floor((-rv + half) / v2 / PREDICT_STEP_S),
                           int(horizon / PREDICT_STEP_S + 1e-9))
            else:
                first, last = 0, int(horizon / PREDICT_STEP_S + 1e-9)
            intrusion = near = 0.0
            for m in range(first, last + 1):
                t = m * PREDICT_STEP_S
                x, y = rx + vx * t, ry + vy * t
                dist = math.sqrt(x * x + y * y)
                w = math.exp(-t / tau)
                if dist < safety:
                    intrusion = max(intrusion, (1.0 + (safety - dist) / safety) * w)
                near += min(max((risk - dist) / (risk - safety), 0.0), 1.0) * w
            cost[k] += COLLISION_WEIGHT * intrusion + CLOSE_WEIGHT * near * PREDICT_STEP_S / tau
    return cost, least, at_least
