"""The controller host on the ego boat: the thesis's GUI program (appendix C) as a network node.

For each networked Rescuerunner it connects, starts the engine, initialises the steering,
takes the steering and the throttle (each command resent every control period until its ACK
arrives), then every period polls RR_getData (and each tracked leader's getData, once),
waits `reply_wait_s` for the answers and sends setNav from the autopilot of fleet.autopilot,
run on what it received, never on the true state: positions from GPS, heading from the IMU
(the leader's from its GPS course), and between fixes each estimate predicted to the moment
of steering (heading and yaw rate by the Nomoto model under the handlebar it commanded).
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

import numpy as np
from numba import njit

from fleet.autopilot import tables as T
from fleet.autopilot.autopilot import Autopilot, VesselPlan, control_step
from fleet.autopilot.follow import drop_breadcrumbs
from fleet.autopilot.tuning import nomoto, nomoto_params
from fleet.geo import Origin, geodetic_to_ned
from links import arduino as A
from links.arduino import BoatData, Op, status_text
from links.bridge import STEER_AUTO, STEER_IDLE, STEER_OFF, STEER_STICKS
from links.compiled import leaf
from links.mavlink import ACCEPTED, FAILED, Outcome
from links.network import net_send
from vessels.catalog import VesselType

AUTO_STARTUP = (Op.RR_CONNECT, Op.RR_START, Op.RR_INIT, Op.RR_MAN2AUT, Op.RR_RELAY_AUT)
MANUAL_STARTUP = (Op.RR_CONNECT,)
MAX_SUBSTEP_S = 0.05  # the controller's autopilot advances a period in steps of at most this
YAW_RATE_GAIN = 0.3  # beta of the alpha-beta heading estimate
QUEUE_CAPACITY = 32  # state-changing commands waiting for their ACK, per boat
STEER_KINDS = (STEER_AUTO, STEER_STICKS, STEER_IDLE, STEER_OFF)
AUTO, STICKS, IDLE, OFF = range(len(STEER_KINDS))

# Per controlled boat, float fields: the last answer's time, the pending poll's send time
# (NaN: none), round trips summed, the last setNav's handlebar, the last fix's time, sticks.
(DATA_T, POLL_SENT_T, RTT_SUM, HANDLEBAR_RAD, LAST_FIX_T, STICK_DEG, STICK_PCT) = range(7)
BOAT_FLOATS = 7
# Integer fields: its autopilot row and node, the mode, the command queue, the last answer.
(ROW, NODE, MANUAL, STARTED, STEER, SEND_NEXT, RTT_COUNT, Q_HEAD, Q_LEN, HAS_DATA, D_LON,
 D_LAT, D_SPEED, D_HEADING, D_IMU, D_STATUS) = range(16)
BOAT_INTS = 16
# Per tracked leader: its row and node, an ego boat or not, connected yet.
L_ROW, L_NODE, L_EB, L_CONNECTED = range(4)
# Scalars.
NEXT_POLL_T, NEXT_STEER_T, PERIOD, REPLY_WAIT, SELF_NODE = range(5)
# Events: rows (t, kind, boat, value).
EV_ACKED, EV_STARTED = range(2)
# The tables, in the order of Controller.tables.
(C_BF, C_BI, C_QUEUE, C_LEADERS, C_SCALARS, C_ETA, C_NU, C_ESTIMATE_T, C_BOAT_OF_ROW,
 C_NODE_BOAT, C_NODE_LEADER, C_NOMOTO, C_EVENTS, C_EVENT_COUNT, C_SCRATCH,
 C_NONE_EXTERNAL, C_PLANE) = range(17)


# -- compiled ---------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _event(ctl, t, kind, j, value):
    ev, count = ctl[C_EVENTS], ctl[C_EVENT_COUNT]
    n = count[0]
    if n < ev.shape[0]:
        ev[n, 0], ev[n, 1], ev[n, 2], ev[n, 3] = t, kind, j, value
    count[0] = n + 1  # past the buffer: the caller sees the overflow


# What the estimates need, as a tuple of its own (eta, nu, estimate time, boat floats, Nomoto
# parameters): numba counts a reference to every array of a tuple handed to a helper, at
# every call, so the prediction of every row at each steering takes five, not seventeen.
TRACK_ETA, TRACK_NU, TRACK_T, TRACK_BF, TRACK_NOMOTO = range(5)


@njit(cache=True, inline="always")
def _track(ctl):
    """The estimates' tables of the controller's, once a kernel call."""
    return ctl[C_ETA], ctl[C_NU], ctl[C_ESTIMATE_T], ctl[C_BF], ctl[C_NOMOTO]


@njit(cache=True, inline="always")
def _predict(track, t, row, j):
    """Move row's estimate to time t: position along its heading at its speed; for a
    controlled boat j the heading and yaw rate by the first-order Nomoto model under the
    handlebar last commanded, r -> K delta with time constant T (Eq. 3.26). Without it an
    answer lost during a turn leaves the heading 10-20 degrees stale and the loop
    overshoots; a leader's heading (j < 0) is held."""
    eta, nu, est = track[TRACK_ETA], track[TRACK_NU], track[TRACK_T]
    age = t - est[row]
    if age <= 0.0:
        return
    psi0 = eta[row, 2]
    if j >= 0:
        k, tau = nomoto(track[TRACK_NOMOTO][:, j], max(nu[row, 0], 1.0))
        r_ss, r0 = k * track[TRACK_BF][HANDLEBAR_RAD, j], nu[row, 2]
        decay = math.exp(-age / tau)
        eta[row, 2] += r_ss * age + (r0 - r_ss) * tau * (1.0 - decay)
        nu[row, 2] = r_ss + (r0 - r_ss) * decay
    mid = 0.5 * (psi0 + eta[row, 2])
    eta[row, 0] += nu[row, 0] * math.cos(mid) * age
    eta[row, 1] += nu[row, 0] * math.sin(mid) * age
    est[row] = t


@njit(cache=True, inline="always")
def _estimate(track, plane, t, row, j, lon_e7, lat_e7, speed_cms, heading_deg, imu_deg):
    """A fix replaces position, heading and speed; a controlled boat's yaw rate stays the
    Nomoto prediction (differencing 2-degree IMU noise at 3 Hz gives ~9 deg/s of noise)."""
    _predict(track, t, row, j)
    eta, nu = track[TRACK_ETA], track[TRACK_NU]
    x, y = geodetic_to_ned(plane, lat_e7 / 1e7, lon_e7 / 1e7)
    heading = math.radians(imu_deg if imu_deg >= 0 else heading_deg)
    if j >= 0:  # the prediction's heading error corrects its yaw rate (alpha-beta)
        bf = track[TRACK_BF]
        miss = (heading - eta[row, 2] + math.pi) % (2 * math.pi) - math.pi
        since = t - bf[LAST_FIX_T, j]
        if 0.0 < since < 2.0:
            nu[row, 2] += YAW_RATE_GAIN * miss / since
        bf[LAST_FIX_T, j] = t
    eta[row, 0], eta[row, 1], eta[row, 2] = x, y, heading
    nu[row, 0] = speed_cms / 100.0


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
    j, track = ctl[C_NODE_BOAT][src], _track(ctl)
    bf, bi, scratch = ctl[C_BF], ctl[C_BI], ctl[C_SCRATCH]
    if j >= 0:
        if bi[Q_LEN, j]:
            m = A.write_reply(ctl[C_QUEUE][j, bi[Q_HEAD, j]], scratch)
            if _same(buf, n, scratch, m):
                bi[Q_HEAD, j] = (bi[Q_HEAD, j] + 1) % ctl[C_QUEUE].shape[1]
                bi[Q_LEN, j] -= 1
                bi[SEND_NEXT, j] = bi[Q_LEN, j] > 0
                _event(ctl, t, EV_ACKED, j, 0.0)
                if bi[Q_LEN, j] == 0 and not bi[STARTED, j]:
                    bi[STARTED, j] = 1
                    _event(ctl, t, EV_STARTED, j, bi[MANUAL, j])
                return
        code, lon, lat, speed, heading, imu, status = A.parse_data_reply(buf, n)
        if code < 0:
            return
        if not math.isnan(bf[POLL_SENT_T, j]):
            bf[RTT_SUM, j] += t - bf[POLL_SENT_T, j]
            bi[RTT_COUNT, j] += 1
            bf[POLL_SENT_T, j] = np.nan
        _estimate(track, ctl[C_PLANE], t, bi[ROW, j], j, lon, lat, speed, heading, imu)
        bi[HAS_DATA, j] = 1
        bi[D_LON, j], bi[D_LAT, j], bi[D_SPEED, j] = lon, lat, speed
        bi[D_HEADING, j], bi[D_IMU, j], bi[D_STATUS, j] = heading, imu, status
        bf[DATA_T, j] = t
        return
    lead = ctl[C_NODE_LEADER][src]
    if lead < 0:
        return
    leaders = ctl[C_LEADERS]
    for op in (A.EB_CONNECT, A.RR_CONNECT):
        m = A.write_reply(op, scratch)
        if _same(buf, n, scratch, m):
            leaders[L_CONNECTED, lead] = 1
            return
    code, lon, lat, speed, heading, imu, status = A.parse_data_reply(buf, n)
    if code == 0:
        _estimate(track, ctl[C_PLANE], t, leaders[L_ROW, lead], -1, lon, lat, speed, heading,
                  imu)


@njit(cache=True, inline="always")
def _send_command(ctl, net, radio, t, node, op):
    scratch = ctl[C_SCRATCH]
    net_send(net, radio, t, int(ctl[C_SCALARS][SELF_NODE]), node, scratch,
             A.write_command(op, scratch))


@njit(cache=True)
def controller_tick(ctl, ap, net, radio, t):
    """Every world step: the period's polls (and commands still unacknowledged), the next
    command after an ACK, and setNav once the answers have had reply_wait to come."""
    cs, bf, bi, queue, leaders = (ctl[C_SCALARS], ctl[C_BF], ctl[C_BI], ctl[C_QUEUE],
                                  ctl[C_LEADERS])
    if t + 1e-9 >= cs[NEXT_POLL_T]:
        cs[NEXT_POLL_T] += cs[PERIOD]
        for lead in range(leaders.shape[1]):
            eb = leaders[L_EB, lead]
            if leaders[L_CONNECTED, lead]:
                op = A.EB_GET_DATA if eb else A.RR_GET_DATA
            else:
                op = A.EB_CONNECT if eb else A.RR_CONNECT
            _send_command(ctl, net, radio, t, leaders[L_NODE, lead], op)
        for j in range(bi.shape[1]):
            if bi[Q_LEN, j]:  # resend until acknowledged
                _send_command(ctl, net, radio, t, bi[NODE, j], queue[j, bi[Q_HEAD, j]])
            else:
                bf[POLL_SENT_T, j] = t
                _send_command(ctl, net, radio, t, bi[NODE, j], A.RR_GET_DATA)
        cs[NEXT_STEER_T] = t + cs[REPLY_WAIT]
    for j in range(bi.shape[1]):
        if bi[SEND_NEXT, j] and bi[Q_LEN, j]:
            _send_command(ctl, net, radio, t, bi[NODE, j], queue[j, bi[Q_HEAD, j]])
        bi[SEND_NEXT, j] = 0
    if t + 1e-9 >= cs[NEXT_STEER_T]:
        cs[NEXT_STEER_T] = np.inf
        _steer(ctl, ap, net, radio, t)


@njit(cache=True)
def _steer(ctl, ap, net, radio, t):
    cs, bf, bi, eta, nu = ctl[C_SCALARS], ctl[C_BF], ctl[C_BI], ctl[C_ETA], ctl[C_NU]
    boat_of_row, track = ctl[C_BOAT_OF_ROW], _track(ctl)
    for row in range(eta.shape[0]):  # dead reckoning to now
        _predict(track, t, row, boat_of_row[row])
    p, s, si, points, leg_speed, events = ap
    drop_breadcrumbs(t, p, s, si, points, leg_speed, eta, events, 0)
    substeps = math.ceil(cs[PERIOD] / MAX_SUBSTEP_S)
    for _ in range(substeps):
        control_step(p, s, si, points, leg_speed, eta, nu, cs[PERIOD] / substeps, events,
                     ctl[C_NONE_EXTERNAL])
    scratch = ctl[C_SCRATCH]
    for j in range(bi.shape[1]):
        if not bi[STARTED, j] or bi[STEER, j] == OFF:
            continue
        if bi[STEER, j] == AUTO:
            steering_deg = math.degrees(s[T.HANDLEBAR_CMD, bi[ROW, j]])
            throttle_pct = s[T.THROTTLE_CMD, bi[ROW, j]]
        elif bi[STEER, j] == STICKS:
            steering_deg, throttle_pct = bf[STICK_DEG, j], bf[STICK_PCT, j]
        else:
            steering_deg = throttle_pct = 0.0
        n = A.write_set_nav(steering_deg, throttle_pct, scratch)
        _, sent_deg, _ = A.parse_command(scratch, n)
        bf[HANDLEBAR_RAD, j] = math.radians(sent_deg)
        net_send(net, radio, t, int(cs[SELF_NODE]), bi[NODE, j], scratch, n)


# -- the Python side --------------------------------------------------------------------------
@dataclass(frozen=True)
class BoatSpec:
    """A networked boat as the controller is told of it."""

    row: int  # its row in the controller's autopilot tables
    node: int  # its board's node (links.network)
    name: str  # the node's name
    vtype: VesselType
    manual: bool = False


class Controlled:
    """The Python face of controlled boat j (the MAVLink bridge's handle on it)."""

    def __init__(self, controller: Controller, j: int, spec: BoatSpec):
        self.ctl, self.j, self.row, self.node, self.manual = (controller, j, spec.row,
                                                               spec.name, spec.manual)

    def _i(self, field: int) -> int:
        return int(self.ctl.bi[field, self.j])

    @property
    def steer(self) -> str:
        return STEER_KINDS[self._i(STEER)]

    @steer.setter
    def steer(self, kind: str) -> None:
        self.ctl.bi[STEER, self.j] = STEER_KINDS.index(kind)

    @property
    def sticks(self) -> tuple[float, float]:
        """Handlebar deg and throttle % sent while steering is STEER_STICKS."""
        return float(self.ctl.bf[STICK_DEG, self.j]), float(self.ctl.bf[STICK_PCT, self.j])

    @sticks.setter
    def sticks(self, value: tuple[float, float]) -> None:
        self.ctl.bf[STICK_DEG, self.j], self.ctl.bf[STICK_PCT, self.j] = value

    @property
    def started(self) -> bool:
        """The startup sequence is through."""
        return bool(self._i(STARTED))

    @property
    def data(self) -> BoatData | None:
        """The last RR_getData answer (data_t: when it came)."""
        if not self._i(HAS_DATA):
            return None
        return BoatData(self._i(D_LON), self._i(D_LAT), self._i(D_SPEED), self._i(D_HEADING),
                        self._i(D_IMU), status_text(self._i(D_STATUS)))

    @property
    def data_t(self) -> float:
        return float(self.ctl.bf[DATA_T, self.j]) if self._i(HAS_DATA) else -math.inf

    @property
    def rtt_count(self) -> int:
        return self._i(RTT_COUNT)

    @property
    def rtt_sum_s(self) -> float:
        """RR_getData to its answer, summed over rtt_count polls."""
        return float(self.ctl.bf[RTT_SUM, self.j])


class Controller:
    def __init__(self, node: int, boats: list[BoatSpec], plans: list[VesselPlan],
                 leaders: list[tuple[int, int, bool]], start_eta: np.ndarray, origin: Origin,
                 rate_hz: float, reply_wait_s: float, mission_capacity: int = 1):
        """node: the controller's own node; boats: the networked ones; plans: the autopilot
        plans of every row the controller tracks (the controlled boats and their leaders,
        whose plans hold); leaders: (row, node, is an ego boat) of each tracked leader;
        start_eta: the rows' poses at t = 0, the controller's first estimate."""
        n, rows = len(boats), len(plans)
        self.eta = np.array(start_eta, dtype=np.float64)
        self.nu = np.zeros_like(self.eta)
        self.autopilot = Autopilot(plans, self.eta, self.nu, mission_capacity)
        self.bf = np.zeros((BOAT_FLOATS, n))
        self.bf[POLL_SENT_T] = np.nan
        self.bf[DATA_T] = self.bf[LAST_FIX_T] = -np.inf
        self.bi = np.zeros((BOAT_INTS, n), dtype=np.int64)
        self.queue = np.zeros((n, QUEUE_CAPACITY), dtype=np.int64)
        self.outcomes: list[deque[Outcome | None]] = [deque() for _ in boats]
        nodes = 1 + max([node] + [b.node for b in boats] + [x[1] for x in leaders])
        node_boat = np.full(nodes, -1, dtype=np.int64)
        node_leader = np.full(nodes, -1, dtype=np.int64)
        boat_of_row = np.full(rows, -1, dtype=np.int64)
        for j, b in enumerate(boats):
            self.bi[ROW, j], self.bi[NODE, j], self.bi[MANUAL, j] = b.row, b.node, b.manual
            self.bi[STEER, j] = OFF if b.manual else AUTO
            node_boat[b.node], boat_of_row[b.row] = j, j
            for op in MANUAL_STARTUP if b.manual else AUTO_STARTUP:
                self._push(j, op, None)
        self.leaders = np.array([[r for r, _, _ in leaders], [x for _, x, _ in leaders],
                                 [int(eb) for _, _, eb in leaders], [0] * len(leaders)],
                                dtype=np.int64).reshape(4, -1)
        for lead, (_, x, _) in enumerate(leaders):
            node_leader[x] = lead
        self.scalars = np.array([0.0, np.inf, 1.0 / rate_hz, reply_wait_s, node])
        nomotos = np.zeros((10, n))
        for j, b in enumerate(boats):
            nomotos[:, j] = nomoto_params(b.vtype)
        self.event_count = np.zeros(1, dtype=np.int64)
        self._tables = [self.bf, self.bi, self.queue, self.leaders, self.scalars, self.eta,
                        self.nu, np.zeros(rows), boat_of_row, node_boat, node_leader, nomotos,
                        np.zeros((0, 4)), self.event_count,
                        np.zeros(A.MAX_REPLY, dtype=np.uint8), self.autopilot.none_external,
                        origin.plane]
        self.reserve_events(4 * n + 16)
        self.controlled = [Controlled(self, j, b) for j, b in enumerate(boats)]

    @property
    def tables(self) -> tuple:
        """What the compiled functions take (C_* order)."""
        return tuple(self._tables)

    @property
    def events(self) -> np.ndarray:
        return self._tables[C_EVENTS]

    def reserve_events(self, n: int) -> None:
        """Room for n events before the next take_events (one per answer delivered, and a
        boat's start)."""
        if self.events.shape[0] < n:
            self._tables[C_EVENTS] = np.zeros((n, 4))

    @property
    def autopilot_tables(self) -> tuple:
        ap = self.autopilot
        return ap.params, ap.state, ap.ints, ap.points, ap.leg_speed, ap.events

    def _push(self, j: int, op: Op, outcome: Outcome | None) -> bool:
        head, size = self.bi[Q_HEAD, j], self.bi[Q_LEN, j]
        if size == QUEUE_CAPACITY:
            return False
        self.queue[j, (head + size) % QUEUE_CAPACITY] = A.CODE[op]
        self.bi[Q_LEN, j] += 1
        self.outcomes[j].append(outcome)
        return True

    def command(self, c: Controlled, op: Op, outcome: Outcome) -> None:
        """Queue a state-changing command for boat c; outcome.result is set on its ACK (FAILED
        at once when the boat has QUEUE_CAPACITY commands waiting)."""
        if self.bi[Q_LEN, c.j] == 0:
            self.bi[SEND_NEXT, c.j] = 1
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
