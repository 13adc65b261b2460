"""The controller host on the ego boat: the thesis's GUI program (appendix C) as a network node.

For each networked Rescuerunner it connects, starts the engine, initialises the steering,
takes the steering and the throttle (each command resent every control period until its ACK
arrives), then every period polls RR_getData (and each tracked leader's getData, once),
waits `reply_wait_s` for the answers and sends setNav from the autopilot of fleet.autopilot,
run on what it received, never on the true state: positions from GPS, heading from the IMU
(the leader's from its GPS course), each boat's Kalman filter predicted to the moment of
steering and through gaps (fleet.networked.estimation). As its own count of missing answers rises it
sends each period's setNav and poll in copies (so that the board's failsafe is left for real
outages), widens the radius of acceptance and sends a handlebar that can be held until the
next setNav is likely through (see ANSWER_AVERAGING).
Modes (5.4):
Manual (the rider: only polling), Semi manual (hold a heading at a speed) and auto (the
vessel's route, or Follow me behind its leader, with breadcrumbs from the leader's GPS).

Its state is a set of tables (`Controller.tables`) and its work compiled functions over them:
`controller_receive` takes one answer, `controller_tick` polls and steers; they send through
links.network's compiled `net_send`. `Controlled` is the Python face of one boat (the MAVLink
bridge's handle on it).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from fleet.autopilot.autopilot import Autopilot, VesselPlan, control_step
from fleet.autopilot.follow import drop_breadcrumbs
from fleet.autopilot.guidance import wrap_pi
from fleet.autopilot.tables import ApInt, ApParam, ApState
from fleet.autopilot.tuning import NOMOTO_SPEEDS, nomoto, nomoto_params, surge_params
from fleet.networked.estimation import (
    HEADING_SOURCES,
    EstimateField,
    Estimates,
    believe_command,
    estimates,
    predict,
    take_fix,
)
from fleet.sim.geo import Origin
from links import arduino as A
from links.arduino import BoatData, Op, status_text
from links.commands import (
    ACCEPTED,
    FAILED,
    STEER_AUTO,
    STEER_OFF,
    STEER_STICKS,
    Outcome,
)
from links.compiled import leaf
from links.network import net_send
from links.table import Fields
from vessels.catalog import VesselType
from vessels.sensors import SensorSettings
from vessels.waterjet import Actuation

# The pulley is engaged before the steering is initialised: RRinit with it slack drives nothing,
# takes the handlebar where it stands for the left stop and centres it up to 30 degrees off
# (at 30-60 % loss, when RR_Man2Aut came late, the boat then turned on its own and was lost).
AUTO_STARTUP = (Op.RR_CONNECT, Op.RR_START, Op.RR_MAN2AUT, Op.RR_INIT, Op.RR_RELAY_AUT)
MANUAL_STARTUP = (Op.RR_CONNECT,)
MAX_SUBSTEP_S = 0.05  # the controller's autopilot advances a period in steps of at most this
QUEUE_CAPACITY = 32  # state-changing commands waiting for their ACK, per boat
STEER_KINDS = (STEER_AUTO, STEER_STICKS, STEER_OFF)
AUTO, STICKS, OFF = range(len(STEER_KINDS))
# Degrading gracefully as the link's loss rises, judged by the controller's own count of the
# answers missing (BoatFloat.ANSWERED, its moving average over about 1 / ANSWER_AVERAGING
# polls; one hop delivers with about its square root):
ANSWER_AVERAGING = 0.05
# - the period's setNav (and a poll) go out in up to MAX_COPIES copies spread over the period,
#   as many as keep the chance that the failsafe timeout passes without one under
#   FAILSAFE_CHANCE: the board's failsafe stays the last line, not a reaction to random loss;
MAX_COPIES = 4
FAILSAFE_CHANCE = 1e-3
# - the radius of acceptance grows, up to twice the set one when nothing is answered;
# - the handlebar sent is one that can be held until the next setNav is likely through: no
#   more than turns the boat through its heading error in that time (never under
#   HOLD_MIN_HANDLEBAR_RAD);
HOLD_MIN_HANDLEBAR_RAD = math.radians(3.0)
# - link-aware station keeping, on a quicker average (over about 1 / LINK_AVERAGING polls: the
#   edge of the range comes within seconds): when more than CLOSE_IN_LOSS of the polls go
#   unanswered the follower's distance from its leader is taken as the link's range and the
#   station closes in to RANGE_MARGIN of it at once (0.85 and 0.7 left too little room for
#   the swing of a leader's turn: 7 of 10 runs held at 0.7, 19 of 20 at 0.6); while fewer
#   than OPEN_OUT_LOSS go unanswered the range is trusted OPEN_OUT_MPS further each second and
#   the station follows. With the link failing, or farther from its leader than EDGE_FRACTION
#   of that range, the follower makes for its station directly (its pursuit distance drops
#   to its radius of acceptance): round its breadcrumbs, which a leader's turn swings wide
#   of a far station, it fell 50 m behind and out of range (3 runs of 20).
LINK_AVERAGING = 0.2
CLOSE_IN_LOSS, OPEN_OUT_LOSS = 0.3, 0.05
RANGE_MARGIN = 0.6
OPEN_OUT_MPS = 0.2
EDGE_FRACTION = 0.9

class BoatFloat(Fields):
    """Per controlled boat: timers and the last commands (one column per boat)."""

    DATA_T = "s", "when its last answer came (-inf: none yet)"
    POLL_SENT_T = "s", "when the pending RR_getData went out (NaN: none pending)"
    RTT_SUM = "s", "round trips of answered polls, summed"
    STICK_DEG = "deg", "a remote driver's handlebar"
    STICK_PCT = "%", "a remote driver's throttle"
    ANSWERED = "-", "answers per poll, a moving average over about 1 / ANSWER_AVERAGING polls"
    SENT_DEG = "deg", "the period's setNav: handlebar"
    SENT_PCT = "%", "the period's setNav: throttle"
    NEXT_COPY_T = "s", "when the next copy of the period's setNav and poll goes out"
    COPY_SPACING = "s", "between the copies of this period's setNav"
    ANSWERED_NOW = "-", "answers per poll, a quick moving average (LINK_AVERAGING)"
    MIN_DISTANCE = "m", "link-aware station keeping: the closest station (NaN: off)"
    MAX_DISTANCE = "m", "link-aware station keeping: the farthest station"
    RANGE = "m", "link-aware station keeping: how far from its leader the link was last good"
    PURSUIT_SET = "m", "follow-me: the pursuit distance set (ApParam.PURSUIT_DISTANCE)"


class BoatInt(Fields):
    """Per controlled boat: its rows, the steering, the command queue and the last answer."""

    ROW = "-", "its row in the controller's autopilot"
    NODE = "-", "its board's network node"
    MANUAL = "0/1", "the rider drives (the Manual mode)"
    STARTED = "0/1", "its startup commands are through"
    STEER = "-", "what each period sends: AUTO, STICKS or OFF"
    SEND_NEXT = "0/1", "send the next queued command now (an ACK came)"
    RTT_COUNT = "-", "answered polls"
    Q_HEAD = "-", "the command queue's head"
    Q_LEN = "-", "commands waiting for their ACK"
    COPIES_LEFT = "-", "copies of the period's setNav and poll still to go out"
    HAS_DATA = "0/1", "an answer has come"
    D_LON = "1e-7 deg", "the last answer's longitude"
    D_LAT = "1e-7 deg", "the last answer's latitude"
    D_SPEED = "cm/s", "the last answer's speed"
    D_HEADING = "deg", "the last answer's GPS course"
    D_IMU = "deg", "the last answer's IMU heading"
    D_STATUS = "-", "the last answer's status flags (links.arduino.STATUS_*)"


class Leader(Fields):
    """Per tracked leader (polled, not steered)."""

    ROW = "-", "its row in the controller's autopilot"
    NODE = "-", "its board's network node"
    EB = "0/1", "an ego boat (EB_getData), else a Rescuerunner"
    CONNECTED = "0/1", "it has answered its connect"


class CtlScalar(Fields):
    """The controller's own timers and settings."""

    NEXT_POLL_T = "s", "when the next period's polls go out"
    NEXT_STEER_T = "s", "when the period's setNavs go out (inf: sent)"
    PERIOD = "s", "the control period"
    REPLY_WAIT = "s", "how long answers are awaited before steering"
    SELF_NODE = "-", "the controller's own network node"
    FAILSAFE_S = "s", "the boards' link-loss failsafe timeout"


# Events: rows (t, kind, boat, value).
EV_ACKED, EV_STARTED = range(2)


class CtlTables(NamedTuple):
    """What the compiled controller functions take (Controller.tables)."""

    bf: np.ndarray  # BoatFloat
    bi: np.ndarray  # BoatInt
    queue: np.ndarray  # (boats, QUEUE_CAPACITY): command codes waiting for their ACK
    leaders: np.ndarray  # Leader
    scalars: np.ndarray  # CtlScalar
    estimates: Estimates  # fleet.networked.estimation: what is known of each row
    node_boat: np.ndarray  # per network node: its controlled boat, -1: none
    node_leader: np.ndarray  # per network node: its tracked leader, -1: none
    events: np.ndarray  # (rows, 4): t, kind, boat, value
    event_count: np.ndarray  # (1,)
    scratch: np.ndarray  # uint8: a datagram being written
    command: np.ndarray  # Actuation: what the controller's autopilot asks of each row
    unsteered: np.ndarray  # bool per row: its autopilot follows the boat (see _steer)
    plane: np.ndarray  # the origin's tangent plane (fleet.sim.geo)


# -- compiled ---------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _event(ctl, t, kind, j, value):
    ev, count = ctl.events, ctl.event_count
    n = count[0]
    if n < ev.shape[0]:
        ev[n, 0], ev[n, 1], ev[n, 2], ev[n, 3] = t, kind, j, value
    count[0] = n + 1  # past the buffer: the caller sees the overflow


@njit(cache=True, inline="always")
def _same(buf, n, want, m):
    if n != m:
        return False
    for k in range(n):
        if buf[k] != want[k]:
            return False
    return True


@leaf
def controller_receive(ctl, t, src, buf, n):
    """An answer from node src at t: a command's ACK, a connect, or data."""
    j = ctl.node_boat[src]
    bf, bi, scratch = ctl.bf, ctl.bi, ctl.scratch
    if j >= 0:
        if bi[BoatInt.Q_LEN, j]:
            m = A.write_reply(ctl.queue[j, bi[BoatInt.Q_HEAD, j]], scratch)
            if _same(buf, n, scratch, m):
                bi[BoatInt.Q_HEAD, j] = (bi[BoatInt.Q_HEAD, j] + 1) % ctl.queue.shape[1]
                bi[BoatInt.Q_LEN, j] -= 1
                bi[BoatInt.SEND_NEXT, j] = bi[BoatInt.Q_LEN, j] > 0
                _event(ctl, t, EV_ACKED, j, 0.0)
                if bi[BoatInt.Q_LEN, j] == 0 and not bi[BoatInt.STARTED, j]:
                    bi[BoatInt.STARTED, j] = 1
                    _event(ctl, t, EV_STARTED, j, bi[BoatInt.MANUAL, j])
                return
        code, lon, lat, speed, heading, imu, status = A.parse_data_reply(buf, n)
        if code < 0:
            return
        if not math.isnan(bf[BoatFloat.POLL_SENT_T, j]):
            bf[BoatFloat.RTT_SUM, j] += t - bf[BoatFloat.POLL_SENT_T, j]
            bi[BoatInt.RTT_COUNT, j] += 1
            bf[BoatFloat.POLL_SENT_T, j] = np.nan
        row = bi[BoatInt.ROW, j]
        take_fix(ctl.estimates, ctl.plane, t, row, lon, lat, speed, heading, imu)
        ctl.estimates.f[EstimateField.FAILSAFE, row] = (status & A.STATUS_FAILSAFE) != 0
        ctl.estimates.f[EstimateField.ENGINE, row] = (status & A.STATUS_ENGINE) != 0
        bf[BoatFloat.ANSWERED, j] = min(1.0, bf[BoatFloat.ANSWERED, j] + ANSWER_AVERAGING)
        bf[BoatFloat.ANSWERED_NOW, j] = min(1.0, bf[BoatFloat.ANSWERED_NOW, j] + LINK_AVERAGING)
        bi[BoatInt.HAS_DATA, j] = 1
        bi[BoatInt.D_LON, j], bi[BoatInt.D_LAT, j], bi[BoatInt.D_SPEED, j] = lon, lat, speed
        bi[BoatInt.D_HEADING, j], bi[BoatInt.D_IMU, j] = heading, imu
        bi[BoatInt.D_STATUS, j] = status
        bf[BoatFloat.DATA_T, j] = t
        return
    lead = ctl.node_leader[src]
    if lead < 0:
        return
    leaders = ctl.leaders
    for op in (A.EB_CONNECT, A.RR_CONNECT):
        m = A.write_reply(op, scratch)
        if _same(buf, n, scratch, m):
            leaders[Leader.CONNECTED, lead] = 1
            return
    code, lon, lat, speed, heading, imu, status = A.parse_data_reply(buf, n)
    if code == 0:
        take_fix(ctl.estimates, ctl.plane, t, leaders[Leader.ROW, lead], lon, lat, speed,
                 heading, imu)


@njit(cache=True, inline="always")
def _send_command(ctl, net, radio, t, node, op):
    scratch = ctl.scratch
    net_send(net, radio, t, int(ctl.scalars[CtlScalar.SELF_NODE]), node, scratch,
             A.write_command(op, scratch))


@njit(cache=True)
def controller_tick(ctl, ap, net, radio, t):
    """Every world step: the period's polls (and commands still unacknowledged), the next
    command after an ACK, and setNav once the answers have had reply_wait to come."""
    cs, bf, bi, queue, leaders = ctl.scalars, ctl.bf, ctl.bi, ctl.queue, ctl.leaders
    if t + 1e-9 >= cs[CtlScalar.NEXT_POLL_T]:
        cs[CtlScalar.NEXT_POLL_T] += cs[CtlScalar.PERIOD]
        for lead in range(leaders.shape[1]):
            eb = leaders[Leader.EB, lead]
            if leaders[Leader.CONNECTED, lead]:
                op = A.EB_GET_DATA if eb else A.RR_GET_DATA
            else:
                op = A.EB_CONNECT if eb else A.RR_CONNECT
            _send_command(ctl, net, radio, t, leaders[Leader.NODE, lead], op)
        for j in range(bi.shape[1]):
            if bi[BoatInt.Q_LEN, j]:  # resend until acknowledged
                _send_command(ctl, net, radio, t, bi[BoatInt.NODE, j],
                              queue[j, bi[BoatInt.Q_HEAD, j]])
            else:
                _poll(ctl, net, radio, t, j)
        cs[CtlScalar.NEXT_STEER_T] = t + cs[CtlScalar.REPLY_WAIT]
    for j in range(bi.shape[1]):
        if bi[BoatInt.SEND_NEXT, j] and bi[BoatInt.Q_LEN, j]:
            _send_command(ctl, net, radio, t, bi[BoatInt.NODE, j],
                          queue[j, bi[BoatInt.Q_HEAD, j]])
        bi[BoatInt.SEND_NEXT, j] = 0
        if bi[BoatInt.COPIES_LEFT, j] and t + 1e-9 >= bf[BoatFloat.NEXT_COPY_T, j]:
            bi[BoatInt.COPIES_LEFT, j] -= 1
            bf[BoatFloat.NEXT_COPY_T, j] += bf[BoatFloat.COPY_SPACING, j]
            _set_nav(ctl, net, radio, t, j, bf[BoatFloat.SENT_DEG, j], bf[BoatFloat.SENT_PCT, j])
            _poll(ctl, net, radio, t, j)
    if t + 1e-9 >= cs[CtlScalar.NEXT_STEER_T]:
        cs[CtlScalar.NEXT_STEER_T] = np.inf
        _steer(ctl, ap, net, radio, t)


@njit(cache=True, inline="always")
def _poll(ctl, net, radio, t, j):
    ctl.bf[BoatFloat.POLL_SENT_T, j] = t
    ctl.bf[BoatFloat.ANSWERED, j] *= 1.0 - ANSWER_AVERAGING
    ctl.bf[BoatFloat.ANSWERED_NOW, j] *= 1.0 - LINK_AVERAGING
    _send_command(ctl, net, radio, t, ctl.bi[BoatInt.NODE, j], A.RR_GET_DATA)


@njit(cache=True, inline="always")
def _delivered(ctl, j):
    """The chance that one datagram to boat j gets through (one hop of a round trip)."""
    return math.sqrt(max(ctl.bf[BoatFloat.ANSWERED, j], 0.0))


@njit(cache=True, inline="always")
def _copies(ctl, j):
    """How many copies of each period's setNav boat j needs (see MAX_COPIES)."""
    lost = 1.0 - _delivered(ctl, j)
    if lost <= 0.0:
        return 1
    if lost >= 1.0:
        return MAX_COPIES
    periods = max(math.floor(ctl.scalars[CtlScalar.FAILSAFE_S] / ctl.scalars[CtlScalar.PERIOD]),
                  1)
    return min(max(math.ceil(math.log(FAILSAFE_CHANCE) / (math.log(lost) * periods)), 1),
               MAX_COPIES)


@njit(cache=True, inline="always")
def _set_nav(ctl, net, radio, t, j, steering_deg, throttle_pct):
    """Send boat j a setNav; what it is believed to hold follows the chance it got there."""
    scratch, est = ctl.scratch, ctl.estimates
    n = A.write_set_nav(steering_deg, throttle_pct, scratch)
    _, sent_deg, sent_pct = A.parse_command(scratch, n)
    ctl.bf[BoatFloat.SENT_DEG, j], ctl.bf[BoatFloat.SENT_PCT, j] = sent_deg, sent_pct
    believe_command(est, ctl.bi[BoatInt.ROW, j], math.radians(sent_deg), sent_pct,
                    _delivered(ctl, j))
    net_send(net, radio, t, int(ctl.scalars[CtlScalar.SELF_NODE]), ctl.bi[BoatInt.NODE, j],
             scratch, n)


@njit(cache=True, inline="always")
def _degrade(ctl, ap, j):
    """Boat j's radius of acceptance and, link-aware, its station distance for the loss now."""
    bf, row, p = ctl.bf, ctl.bi[BoatInt.ROW, j], ap.params
    lost = 1.0 - bf[BoatFloat.ANSWERED, j]
    p[ApParam.R_A, row] = p[ApParam.R_A_SET, row] * (1.0 + lost)
    lead = ap.ints[ApInt.LEADER, row]
    if math.isnan(bf[BoatFloat.MIN_DISTANCE, j]) or lead < 0:
        return
    eta = ctl.estimates.eta
    apart = math.hypot(eta[row, 0] - eta[lead, 0], eta[row, 1] - eta[lead, 1])
    lost_now = 1.0 - bf[BoatFloat.ANSWERED_NOW, j]
    if lost_now > CLOSE_IN_LOSS:
        bf[BoatFloat.RANGE, j] = min(bf[BoatFloat.RANGE, j], apart)
    elif lost_now < OPEN_OUT_LOSS:
        bf[BoatFloat.RANGE, j] += OPEN_OUT_MPS * ctl.scalars[CtlScalar.PERIOD]
    d = min(max(RANGE_MARGIN * bf[BoatFloat.RANGE, j], bf[BoatFloat.MIN_DISTANCE, j]),
            bf[BoatFloat.MAX_DISTANCE, j])
    p[ApParam.FOLLOW_DISTANCE, row] = d  # the station's distance now
    edge = lost_now > CLOSE_IN_LOSS or apart > EDGE_FRACTION * bf[BoatFloat.RANGE, j]
    p[ApParam.PURSUIT_DISTANCE, row] = p[ApParam.R_A, row] if edge \
        else bf[BoatFloat.PURSUIT_SET, j]


@njit(cache=True, inline="always")
def _held_handlebar(ctl, ap, j, handlebar_rad, copies):
    """The handlebar that can be held until the next setNav (sent in copies this period) is
    likely through (see HOLD_MIN_HANDLEBAR_RAD): the heading error over the turn rate it
    gives in that time."""
    est, row, period = ctl.estimates, ctl.bi[BoatInt.ROW, j], ctl.scalars[CtlScalar.PERIOD]
    held_s = period / copies / max(_delivered(ctl, j), 0.05)
    if held_s <= period:
        return handlebar_rad
    k, _ = nomoto(est.nomoto[:, row], max(est.nu[row, 0], 1.0))
    error = abs(wrap_pi(ap.state[ApState.HEAD_REF, row] - est.eta[row, 2]))
    limit = max(error / (k * (held_s - period)), HOLD_MIN_HANDLEBAR_RAD)
    return min(max(handlebar_rad, -limit), limit)


@njit(cache=True)
def _steer(ctl, ap, net, radio, t):
    cs, bf, bi, est = ctl.scalars, ctl.bf, ctl.bi, ctl.estimates
    for row in range(est.eta.shape[0]):  # every estimate predicted to now
        predict(est, t, row)
    for j in range(bi.shape[1]):
        if bi[BoatInt.STEER, j] == AUTO:
            _degrade(ctl, ap, j)
        if t - bf[BoatFloat.DATA_T, j] > cs[CtlScalar.FAILSAFE_S]:  # silent that long: its
            est.f[EstimateField.FAILSAFE, bi[BoatInt.ROW, j]] = 1.0  # failsafe may well hold
        # Not started, on the sticks or off, or its engine said to be stopped: the boat cannot
        # answer the autopilot, whose loops would wind up (a follower waiting for its crank
        # held 18 degrees of handlebar and 70-85 % throttle, and swung 27-47 degrees off its
        # track when the engine caught); its references follow the boat: a bumpless start.
        row = bi[BoatInt.ROW, j]
        ctl.unsteered[row] = not (bi[BoatInt.STARTED, j] and bi[BoatInt.STEER, j] == AUTO
                                  and est.f[EstimateField.ENGINE, row])
    drop_breadcrumbs(t, ap.params, ap.state, ap.ints, ap.points, ap.leg_speed, est.eta,
                     ap.events, 0)
    period = cs[CtlScalar.PERIOD]
    substeps = math.ceil(period / MAX_SUBSTEP_S)
    for _ in range(substeps):
        control_step(ap, est.eta, est.nu, period / substeps, ctl.command, ctl.unsteered, 0)
    for j in range(bi.shape[1]):
        if not bi[BoatInt.STARTED, j] or bi[BoatInt.STEER, j] == OFF:
            continue
        row, copies = bi[BoatInt.ROW, j], _copies(ctl, j)
        if bi[BoatInt.STEER, j] == AUTO and not ctl.unsteered[row]:
            steering_deg = math.degrees(_held_handlebar(
                ctl, ap, j, ctl.command[Actuation.HELM_RAD, row], copies))
            throttle_pct = ctl.command[Actuation.THROTTLE_PCT, row]
        elif bi[BoatInt.STEER, j] == STICKS:
            steering_deg, throttle_pct = bf[BoatFloat.STICK_DEG, j], bf[BoatFloat.STICK_PCT, j]
        else:  # its engine said to be stopped: centred and idle
            steering_deg = throttle_pct = 0.0
        _set_nav(ctl, net, radio, t, j, steering_deg, throttle_pct)
        bi[BoatInt.COPIES_LEFT, j] = copies - 1
        bf[BoatFloat.COPY_SPACING, j] = cs[CtlScalar.PERIOD] / copies
        bf[BoatFloat.NEXT_COPY_T, j] = t + bf[BoatFloat.COPY_SPACING, j]


# -- the Python side --------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class BoatSpec:
    """A networked boat as the controller is told of it."""

    row: int  # its row in the controller's autopilot tables
    node: int  # its board's node (links.network)
    name: str  # the node's name
    vtype: VesselType
    manual: bool = False
    heading_source: str = "imu"  # fleet.networked.estimation.HEADING_SOURCES
    heading_switch_mps: float = 2.0
    pursuit_distance_m: float = math.inf  # follow-me: ApParam.PURSUIT_DISTANCE
    min_distance_m: float = math.nan  # link-aware station keeping (NaN: off)
    max_distance_m: float = math.nan


class Controlled:
    """The Python face of controlled boat j (the MAVLink bridge's handle on it)."""

    def __init__(self, controller: Controller, j: int, spec: BoatSpec):
        self.ctl, self.j, self.row, self.node, self.manual = (controller, j, spec.row,
                                                               spec.name, spec.manual)

    def _i(self, field: BoatInt) -> int:
        return int(self.ctl.bi[field, self.j])

    @property
    def steer(self) -> str:
        return STEER_KINDS[self._i(BoatInt.STEER)]

    @steer.setter
    def steer(self, kind: str) -> None:
        self.ctl.bi[BoatInt.STEER, self.j] = STEER_KINDS.index(kind)

    @property
    def sticks(self) -> tuple[float, float]:
        """Handlebar deg and throttle % sent while steering is STEER_STICKS."""
        bf = self.ctl.bf
        return float(bf[BoatFloat.STICK_DEG, self.j]), float(bf[BoatFloat.STICK_PCT, self.j])

    @sticks.setter
    def sticks(self, value: tuple[float, float]) -> None:
        self.ctl.bf[BoatFloat.STICK_DEG, self.j], self.ctl.bf[BoatFloat.STICK_PCT, self.j] = \
            value

    @property
    def started(self) -> bool:
        """The startup sequence is through."""
        return bool(self._i(BoatInt.STARTED))

    @property
    def data(self) -> BoatData | None:
        """The last RR_getData answer (data_t: when it came)."""
        if not self._i(BoatInt.HAS_DATA):
            return None
        return BoatData(self._i(BoatInt.D_LON), self._i(BoatInt.D_LAT),
                        self._i(BoatInt.D_SPEED), self._i(BoatInt.D_HEADING),
                        self._i(BoatInt.D_IMU), status_text(self._i(BoatInt.D_STATUS)))

    @property
    def data_t(self) -> float:
        if not self._i(BoatInt.HAS_DATA):
            return -math.inf
        return float(self.ctl.bf[BoatFloat.DATA_T, self.j])

    @property
    def rtt_count(self) -> int:
        return self._i(BoatInt.RTT_COUNT)

    @property
    def rtt_sum_s(self) -> float:
        """RR_getData to its answer, summed over rtt_count polls."""
        return float(self.ctl.bf[BoatFloat.RTT_SUM, self.j])


class Controller:
    def __init__(self, *, node: int, boats: list[BoatSpec], plans: list[VesselPlan],
                 leaders: list[tuple[int, int, bool]], start_eta: np.ndarray, origin: Origin,
                 rate_hz: float, reply_wait_s: float, mission_capacity: int = 1,
                 failsafe_s: float = math.inf, fix_age_s: float = 0.0,
                 field_ned_nt: tuple[float, float, float] = SensorSettings().field_ned_nt):
        """node: the controller's own node; boats: the networked ones; plans: the autopilot
        plans of every row the controller tracks (the controlled boats and their leaders,
        whose plans hold); leaders: (row, node, is an ego boat) of each tracked leader;
        start_eta: the rows' poses at t = 0, the controller's first estimate; failsafe_s:
        the boards' failsafe timeout; fix_age_s: how old an answer's fix is (estimation);
        field_ned_nt: the Earth's field where the boats are (their compasses' error)."""
        n, rows = len(boats), len(plans)
        nomotos, steered = np.zeros((3 * NOMOTO_SPEEDS, rows)), np.zeros(rows)
        surges = np.zeros_like(nomotos)
        source, switch = np.zeros(rows), np.zeros(rows)
        for b in boats:
            nomotos[:, b.row], steered[b.row] = nomoto_params(b.vtype), 1.0
            surges[:, b.row] = surge_params(b.vtype)
            source[b.row] = HEADING_SOURCES.index(b.heading_source)
            switch[b.row] = b.heading_switch_mps
        est = estimates(start_eta, nomotos, surges, steered, source, switch, fix_age_s,
                        field_ned_nt)
        self.eta, self.nu = est.eta, est.nu
        self.autopilot = Autopilot(plans, self.eta, self.nu, mission_capacity)
        ap = self.autopilot.params
        self.bf = BoatFloat.zeros(n)
        self.bf[BoatFloat.POLL_SENT_T] = np.nan
        self.bf[BoatFloat.DATA_T] = -np.inf
        self.bf[BoatFloat.ANSWERED] = self.bf[BoatFloat.ANSWERED_NOW] = 1.0
        for j, b in enumerate(boats):
            ap[ApParam.PURSUIT_DISTANCE, b.row] = b.pursuit_distance_m
            bf = self.bf[:, j]
            bf[BoatFloat.PURSUIT_SET] = b.pursuit_distance_m
            bf[BoatFloat.MIN_DISTANCE], bf[BoatFloat.MAX_DISTANCE] = (b.min_distance_m,
                                                                      b.max_distance_m)
            bf[BoatFloat.RANGE] = ap[ApParam.FOLLOW_DISTANCE, b.row] / RANGE_MARGIN
        self.bi = BoatInt.zeros(n, dtype=np.int64)
        self.queue = np.zeros((n, QUEUE_CAPACITY), dtype=np.int64)
        self.outcomes: list[deque[Outcome | None]] = [deque() for _ in boats]
        nodes = 1 + max([node] + [b.node for b in boats] + [x[1] for x in leaders])
        node_boat = np.full(nodes, -1, dtype=np.int64)
        node_leader = np.full(nodes, -1, dtype=np.int64)
        for j, b in enumerate(boats):
            self.bi[BoatInt.ROW, j], self.bi[BoatInt.NODE, j] = b.row, b.node
            self.bi[BoatInt.MANUAL, j] = b.manual
            self.bi[BoatInt.STEER, j] = OFF if b.manual else AUTO
            node_boat[b.node] = j
            for op in MANUAL_STARTUP if b.manual else AUTO_STARTUP:
                self._push(j, op, None)
        lead_table = Leader.zeros(len(leaders), dtype=np.int64)
        for lead, (row, x, eb) in enumerate(leaders):
            lead_table[:, lead] = row, x, eb, 0
            node_leader[x] = lead
        scalars = np.zeros(len(CtlScalar))
        scalars[CtlScalar.NEXT_STEER_T] = np.inf
        scalars[CtlScalar.PERIOD], scalars[CtlScalar.REPLY_WAIT] = 1.0 / rate_hz, reply_wait_s
        scalars[CtlScalar.SELF_NODE] = node
        scalars[CtlScalar.FAILSAFE_S] = failsafe_s
        self.event_count = np.zeros(1, dtype=np.int64)
        self.tables = CtlTables(
            bf=self.bf, bi=self.bi, queue=self.queue, leaders=lead_table, scalars=scalars,
            estimates=est, node_boat=node_boat,
            node_leader=node_leader, events=np.zeros((0, 4)), event_count=self.event_count,
            scratch=np.zeros(A.MAX_REPLY, dtype=np.uint8),
            command=Actuation.zeros(rows), unsteered=np.zeros(rows, dtype=np.bool_),
            plane=origin.plane)
        self.reserve_events(4 * n + 16)
        self.controlled = [Controlled(self, j, b) for j, b in enumerate(boats)]

    @property
    def events(self) -> np.ndarray:
        return self.tables.events

    def own_view(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """What the controller knows of its rows (its estimates, as of its last tick): pose,
        NED velocity R(psi) nu, and which rows its autopilot does not steer now."""
        c, s = np.cos(self.eta[:, 2]), np.sin(self.eta[:, 2])
        u, v = self.nu[:, 0], self.nu[:, 1]
        return self.eta, np.column_stack((u * c - v * s, u * s + v * c)), self.tables.unsteered

    def reserve_events(self, n: int) -> None:
        """Room for n events before the next take_events (one per answer delivered, and a
        boat's start); take `tables` again after a call."""
        if self.events.shape[0] < n:
            self.tables = self.tables._replace(events=np.zeros((n, 4)))

    def _push(self, j: int, op: Op, outcome: Outcome | None) -> bool:
        head, size = self.bi[BoatInt.Q_HEAD, j], self.bi[BoatInt.Q_LEN, j]
        if size == QUEUE_CAPACITY:
            return False
        self.queue[j, (head + size) % QUEUE_CAPACITY] = A.CODE[op]
        self.bi[BoatInt.Q_LEN, j] += 1
        self.outcomes[j].append(outcome)
        return True

    def command(self, c: Controlled, op: Op, outcome: Outcome) -> None:
        """Queue a state-changing command for boat c; outcome.result is set on its ACK (FAILED
        at once when the boat has QUEUE_CAPACITY commands waiting)."""
        if self.bi[BoatInt.Q_LEN, c.j] == 0:
            self.bi[BoatInt.SEND_NEXT, c.j] = 1
        if not self._push(c.j, op, outcome):
            outcome.result = FAILED

    def take_events(self) -> list[tuple[float, str, str, dict]]:
        """(t, type, node, fields) of the events since the last call; resolves the Outcomes
        of the commands acknowledged."""
        n = int(self.event_count[0])
        if n > self.events.shape[0]:
            raise RuntimeError(f"{n} controller events in one exchange: reserve_events too low")
        out = []
        for t, kind, j, value in self.events[:n].tolist():
            c = self.controlled[int(j)]
            if kind == EV_ACKED:
                outcome = self.outcomes[c.j].popleft()
                if outcome is not None:
                    outcome.result = ACCEPTED
            else:
                out.append((t, "mode", c.node, {"mode": "manual" if value else "networked"}))
        self.event_count[0] = 0
        return out
