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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from fleet.autopilot import tables as T
from fleet.autopilot.autopilot import Autopilot, VesselPlan
from fleet.autopilot.follow import drop_breadcrumbs
from fleet.geo import Origin
from links.arduino import BoatData, Op, ack, connected, encode, parse, parse_data, set_nav
from links.bridge import STEER_AUTO, STEER_OFF, STEER_STICKS
from links.mavlink import ACCEPTED

AUTO_STARTUP = (Op.RR_CONNECT, Op.RR_START, Op.RR_INIT, Op.RR_MAN2AUT, Op.RR_RELAY_AUT)
MANUAL_STARTUP = (Op.RR_CONNECT,)
CONTROL_SUBSTEP_S = 0.02
YAW_RATE_GAIN = 0.3  # beta of the alpha-beta heading estimate


@dataclass
class Controlled:
    """One networked vessel as the controller sees it."""

    row: int  # its row in the controller's autopilot tables
    node: str  # its board's node name
    manual: bool
    startup: tuple[Op, ...] = AUTO_STARTUP
    # State-changing commands still to be acknowledged, first the startup sequence; each is
    # resent every period until its ACK, which resolves its Outcome (links.mavlink), and the
    # next goes out at once (send_next) rather than a period later.
    queue: list = field(default_factory=list)
    send_next: bool = False
    started: bool = False  # the startup sequence is through
    steer: str = STEER_AUTO
    sticks: tuple[float, float] = (0.0, 0.0)  # handlebar deg, throttle % (STEER_STICKS)
    data: BoatData | None = None  # the last RR_getData answer, and when it came
    data_t: float = -math.inf
    poll_sent_t: float = math.nan
    rtt_sum_s: float = 0.0  # RR_getData to its answer, summed over rtt_count polls
    rtt_count: int = 0
    nomoto: object = None  # (u) -> (K, T) of the vessel type, for the heading prediction
    handlebar_rad: float = 0.0  # what the last setNav asked for
    last_fix_t: float = -math.inf

    def __post_init__(self):
        self.queue = [(op, None) for op in self.startup]
        if self.manual:
            self.steer = STEER_OFF


class Controller:
    def __init__(self, name: str, controlled: list[Controlled], rows: list[VesselPlan],
                 node_of_row: dict[int, str], start_eta: np.ndarray, origin: Origin,
                 rate_hz: float, reply_wait_s: float, mission_capacity: int = 1):
        """rows: the autopilot plans of every vessel the controller tracks (the controlled
        ones and their leaders, whose plans hold); start_eta their poses at t = 0, the
        controller's first estimate."""
        self.name = name
        self.controlled = controlled
        self.as_boat = {c.node: c for c in controlled}
        # The other boats tracked (leaders): polled once a period each, EBconnect first.
        self.leaders = {node: row for row, node in node_of_row.items()
                        if node not in self.as_boat}
        self.leaders_connected: set[str] = set()
        self.origin = origin
        self.period = 1.0 / rate_hz
        self.reply_wait = reply_wait_s
        self.eta = np.array(start_eta, dtype=np.float64)
        self.nu = np.zeros_like(self.eta)
        self.estimate_t = np.zeros(len(self.eta))  # when each row's estimate was last moved
        self.autopilot = Autopilot(rows, self.eta, self.nu, mission_capacity)
        self.next_poll_t = 0.0
        self.next_steer_t = math.inf
        self.events: list[tuple[float, str, str, dict]] = []  # (t, type, node, fields)

    # -- receiving ----------------------------------------------------------------------------
    def receive(self, t: float, src: str, payload: bytes) -> None:
        if src in self.as_boat:
            self._from_boat(t, self.as_boat[src], payload)
        elif src in self.leaders:
            self._from_leader(t, src, payload)

    def _from_boat(self, t: float, c: Controlled, payload: bytes) -> None:
        if c.queue:
            op, outcome = c.queue[0]
            want = connected(op) if op is Op.RR_CONNECT else ack(op)
            if payload == want:
                c.queue.pop(0)
                c.send_next = bool(c.queue)
                if outcome is not None:
                    outcome.result = ACCEPTED
                if not c.queue and not c.started:
                    c.started = True
                    self.events.append((t, "mode", c.node, {"mode": "manual" if c.manual
                                                           else "networked"}))
                return
        data = parse_data(payload)
        if isinstance(data, BoatData):
            if not math.isnan(c.poll_sent_t):
                c.rtt_sum_s += t - c.poll_sent_t
                c.rtt_count += 1
                c.poll_sent_t = math.nan
            self._estimate(t, c.row, data, c)
            c.data, c.data_t = data, t

    def _from_leader(self, t: float, node: str, payload: bytes) -> None:
        if payload in (b"EBconnected", b"RRconnected"):
            self.leaders_connected.add(node)
            return
        data = parse_data(payload)
        if isinstance(data, BoatData):
            self._estimate(t, self.leaders[node], data, None)

    def _estimate(self, t: float, row: int, d: BoatData, c: Controlled | None) -> None:
        """A fix replaces position, heading and speed; a controlled boat's yaw rate stays the
        Nomoto prediction (differencing 2-degree IMU noise at 3 Hz gives ~9 deg/s of noise)."""
        self._predict(t, row, c)
        x, y = self.origin.to_ned(d.lat_e7 / 1e7, d.lon_e7 / 1e7)
        heading = math.radians(d.heading_imu_deg if d.heading_imu_deg is not None
                               else d.heading_deg)
        if c is not None:  # the prediction's heading error corrects its yaw rate (alpha-beta)
            miss = (heading - self.eta[row, 2] + math.pi) % (2 * math.pi) - math.pi
            since = t - c.last_fix_t
            if 0.0 < since < 2.0:
                self.nu[row, 2] += YAW_RATE_GAIN * miss / since
            c.last_fix_t = t
        self.eta[row, 0], self.eta[row, 1] = x, y
        self.eta[row, 2] = heading
        self.nu[row, 0] = d.speed_cms / 100.0

    # -- sending ------------------------------------------------------------------------------
    def tick(self, t: float, send) -> None:
        """Call every world step; send(t, src, dst, payload) puts a datagram on the network."""
        if t + 1e-9 >= self.next_poll_t:
            self.next_poll_t += self.period
            for node in self.leaders:
                eb = node.startswith("eb:")
                if node in self.leaders_connected:
                    op = Op.EB_GET_DATA if eb else Op.RR_GET_DATA
                else:
                    op = Op.EB_CONNECT if eb else Op.RR_CONNECT
                send(t, self.name, node, encode(op))
            for c in self.controlled:
                if c.queue:  # resend until acknowledged
                    send(t, self.name, c.node, encode(c.queue[0][0]))
                else:
                    c.poll_sent_t = t
                    send(t, self.name, c.node, encode(Op.RR_GET_DATA))
            self.next_steer_t = t + self.reply_wait
        for c in self.controlled:
            if c.send_next and c.queue:
                send(t, self.name, c.node, encode(c.queue[0][0]))
            c.send_next = False
        if t + 1e-9 >= self.next_steer_t:
            self.next_steer_t = math.inf
            self._steer(t, send)

    def _predict(self, t: float, row: int, c: Controlled | None) -> None:
        """Move row's estimate to time t: position along its heading at its speed; for a
        controlled boat the heading and yaw rate by the first-order Nomoto model under the
        handlebar last commanded, r -> K delta with time constant T (Eq. 3.26). Without it an
        answer lost during a turn leaves the heading 10-20 degrees stale and the loop
        overshoots; a leader's heading is held."""
        age = t - self.estimate_t[row]
        if age <= 0.0:
            return
        psi0 = self.eta[row, 2]
        if c is not None:
            k, tau = c.nomoto(max(self.nu[row, 0], 1.0))
            r_ss, r0 = k * c.handlebar_rad, self.nu[row, 2]
            decay = math.exp(-age / tau)
            self.eta[row, 2] += r_ss * age + (r0 - r_ss) * tau * (1.0 - decay)
            self.nu[row, 2] = r_ss + (r0 - r_ss) * decay
        mid = 0.5 * (psi0 + self.eta[row, 2])
        self.eta[row, 0] += self.nu[row, 0] * math.cos(mid) * age
        self.eta[row, 1] += self.nu[row, 0] * math.sin(mid) * age
        self.estimate_t[row] = t

    def _dead_reckon(self, t: float) -> None:
        by_row = {c.row: c for c in self.controlled}
        for row in range(len(self.eta)):
            self._predict(t, row, by_row.get(row))

    def _steer(self, t: float, send) -> None:
        self._dead_reckon(t)
        ap = self.autopilot
        drop_breadcrumbs(t, ap.params, ap.state, ap.ints, ap.points, ap.leg_speed, self.eta,
                         ap.events, 0)
        for _ in range(max(1, round(self.period / CONTROL_SUBSTEP_S))):
            ap.control(self.eta, self.nu, CONTROL_SUBSTEP_S)
        for c in self.controlled:
            if not c.started or c.steer == STEER_OFF:
                continue
            if c.steer == STEER_AUTO:
                steering_deg = math.degrees(ap.state[T.HANDLEBAR_CMD, c.row])
                throttle_pct = ap.state[T.THROTTLE_CMD, c.row]
            elif c.steer == STEER_STICKS:
                steering_deg, throttle_pct = c.sticks
            else:
                steering_deg = throttle_pct = 0.0
            datagram = set_nav(steering_deg, throttle_pct)
            c.handlebar_rad = math.radians(parse(datagram).steering_deg)
            send(t, self.name, c.node, datagram)

    def command(self, c: Controlled, op: Op, outcome) -> None:
        """Queue a state-changing command for boat c; outcome.result is set on its ACK."""
        c.send_next = c.send_next or not c.queue
        c.queue.append((op, outcome))
