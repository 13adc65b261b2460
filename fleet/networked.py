"""The thesis's real architecture inside the world: boards, radio, network and controller.

For every networked Rescuerunner: its board (vessels.onboard) drives its actuators; the
controller host on the router's vessel (fleet.controller) talks to the boards over
links.network, whose Wi-Fi hop between each boat and its router is decided by links.radio.
A Rescuerunner's router is the ego boat it follows (up a convoy), else links.router.
Vessels the controller polls as leaders get a board too (sensors and replies only).
Per world step: actuators from the boards -> world.step() -> datagrams due are handled at
their delivery times (boards answer, the controller listens) -> boards with a fix or a timer
due step -> the boards' outputs -> the controller's tick; every datagram is decided by the
radio when it is sent. The exchange runs in compiled code over the tables of the boards, the
network, the radio and the controller: four calls a step, whatever the fleet. Firmware
boards (processes) are the exception: their datagrams come back to Python, one by one.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from fleet.autopilot import tables as T
from fleet.controller import BoatSpec, Controller, controller_receive, controller_tick
from fleet.firmware import FirmwareBoard
from fleet.geo import ned_to_geodetic
from fleet.scenario import Scenario, VesselConfig, start_ned
from fleet.world import World
from links import network as N
from links.arduino import MAX_REPLY
from links.network import Node, SimNetwork, net_pop, net_release, net_send
from links.radio import RadioLinks, link_generators
from vessels.onboard import (
    ENGINE,
    ENGINE_RUNNING,
    FAILSAFE_ACTIVE,
    ROLE_EB,
    ROLE_RR,
    Boards,
    SensorSettings,
    board_event,
    board_handle,
    board_handlebar_deg,
    board_next_due,
    board_step,
    board_throttle_pct,
)
from vessels.waterjet import ENGINE_ON, PULSE_COUNT

CONTROLLER = "ctl"  # node 0; board k is node 1 + k


# A loop closed at the controller's rate through the link: its heading bandwidth at most a
# sixth, its reference model at most a third, of the rate (rad/s per Hz). At 3 Hz: 0.5 and
# 1.0 rad/s; the 0.8 and 2.0 rad/s of the continuous loop make the handlebar bang between
# its stops (it needs 1.3 s from one to the other).
BANDWIDTH_PER_HZ = 1.0 / 6.0
REFERENCE_PER_HZ = 1.0 / 3.0


def sampled(v: VesselConfig, rate_hz: float) -> VesselConfig:
    """v with its heading loop slowed to what a loop sampled at rate_hz can hold."""
    h = v.autopilot.heading
    heading = h.model_copy(update={
        "omega_b": min(h.omega_b, BANDWIDTH_PER_HZ * rate_hz),
        "reference_omega": min(h.reference_omega, REFERENCE_PER_HZ * rate_hz)})
    return v.model_copy(update={"autopilot": v.autopilot.model_copy(update={"heading": heading})})


def router_of(i: int, vessels: list[VesselConfig], index: dict[str, int],
              default: str | None) -> int:
    """The vessel whose router a board talks to: the first ego boat up its follow chain (a
    Rescuerunner and the rescue boat it follows form one network), else links.router, else
    the first ego boat. An ego boat carries its own router."""
    seen, cur = set(), i
    while cur not in seen:
        seen.add(cur)
        if vessels[cur].type == "egoboat":
            return cur
        if vessels[cur].follow is None:
            break
        cur = index[vessels[cur].follow.leader]
    if default is not None:
        return index[default]
    return next(k for k, v in enumerate(vessels) if v.type == "egoboat")


def node_name(v: VesselConfig) -> str:
    return ("eb:" if v.type == "egoboat" else "rr:") + v.id


# -- compiled ---------------------------------------------------------------------------------
@njit(cache=True)
def board_outputs(bf, bi, out_slot, handlebar, throttle, engine):
    """Every networked board's outputs, for the world's actuators: once an exchange (the
    world reads them only before its next step)."""
    for k in range(out_slot.size):
        slot = out_slot[k]
        if slot < 0:
            continue
        target = board_handlebar_deg(bf, bi, k)
        handlebar[slot] = 0.0 if math.isnan(target) else math.radians(target)
        throttle[slot] = board_throttle_pct(bi, k)
        engine[slot] = 1.0 if bi[ENGINE, k] == ENGINE_RUNNING else 0.0


@njit(cache=True)
def deliver(t, net, radio, bt, ctl, due_t):
    """Handle every datagram due by t at its delivery time, answers sent then (a request and
    its answer can both arrive within one world step: the field's 6 ms round trip). Returns
    the queue slot of a datagram for a board that is not in the table (a firmware process),
    for the caller to handle and release, or -1 when all due are handled."""
    qt, qi, qp = net[N.Q_TIME], net[N.Q_INT], net[N.Q_PAYLOAD]
    bf, bi, _, events, count, reply = bt
    while True:
        slot = net_pop(net, t)
        if slot < 0:
            return -1
        src, dst, n = qi[slot, N.SRC], qi[slot, N.DST], qi[slot, N.LENGTH]
        at = qt[slot, N.DELIVER_T]
        k = dst - 1
        if dst == 0:
            controller_receive(ctl, at, src, qp[slot], n)
        elif k < bi.shape[1]:
            m = board_handle(bf, bi, k, at, qp[slot], n, reply, events, count)
            due_t[k] = board_next_due(bf, bi, k)
            if m >= 0:
                net_send(net, radio, at, dst, src, reply, m)
        else:
            return slot
        net_release(net, slot)


@njit(cache=True)
def step_boards(t, bt, vessels, eta, world_vel, plane, due_t):
    """Every board with a fix or a timer due by t, on its vessel's true pose; failsafe
    events recorded in board order."""
    bf, bi, noise, events, count, _ = bt
    n = bi.shape[1]
    fired = np.full(n, np.nan)
    for k in range(n):
        if due_t[k] > t + 1e-9:
            continue
        i = vessels[k]
        lat, lon = ned_to_geodetic(plane, eta[i, 0], eta[i, 1])
        cog = math.atan2(world_vel[i, 1], world_vel[i, 0])
        sog = math.hypot(world_vel[i, 0], world_vel[i, 1])
        fired[k] = board_step(bf, bi, noise, k, t, lat, lon, sog, cog, eta[i, 2])
        due_t[k] = board_next_due(bf, bi, k)
    for k in range(n):
        if not math.isnan(fired[k]):
            board_event(events, count, t, FAILSAFE_ACTIVE, k, fired[k])


class NetworkedLoop:
    def __init__(self, sc: Scenario, vessels: list[VesselConfig], world: World, plan_of,
                 mission_capacity: int = 1, poll_every_egoboat: bool = False):
        """plan_of(vessel, leader_row) gives a vessel's autopilot plan (fleet.run).
        poll_every_egoboat: the controller tracks every ego boat, not only the leaders of
        its followers (a GCS may send a boat to follow any of them)."""
        self.world = world
        index = {v.id: i for i, v in enumerate(vessels)}
        self.origin = sc.origin_frame()
        links = sc.links
        networked = [i for i, v in enumerate(vessels) if v.control_loop == "networked"]
        polled = {index[vessels[i].follow.leader] for i in networked
                  if vessels[i].follow is not None}
        if poll_every_egoboat:
            polled |= {i for i, v in enumerate(vessels) if v.type == "egoboat"}
        polled = sorted(polled - set(networked))
        self.networked = np.array(networked, dtype=np.int64)
        world.external = self.networked
        self.out_handlebar = np.zeros(len(networked))  # rad, where each board drives the bar
        self.out_throttle = np.zeros(len(networked))  # %, what reaches each engine
        self.out_engine = np.zeros(len(networked))  # 1.0 when running
        self.out_motor = np.full(len(networked), np.nan)  # a firmware's motor output

        # Deterministic streams: boards first, then links, from the run's seed.
        root = np.random.SeedSequence(sc.seed)
        board_seq, link_seq = root.spawn(2)
        boarded = networked + polled
        board_rngs = [np.random.default_rng(s) for s in board_seq.spawn(len(boarded))]
        o = links.onboard
        sensors = SensorSettings(gps_rate_hz=o.gps_rate_hz, gps_sigma_m=o.gps_sigma_m,
                                 gps_speed_sigma_mps=o.gps_speed_sigma_mps,
                                 imu_sigma_deg=o.imu_sigma_deg)
        # Board k (node 1 + k) is vessel boarded[k]: the Python model's in one table, or
        # the firmware's, a process each.
        self.board_vessels = np.array(boarded, dtype=np.int64)
        self.out_slot = np.array([networked.index(i) if i in networked else -1
                                  for i in boarded], dtype=np.int64)
        self.firmware: list[FirmwareBoard] = []
        python = o.firmware == "python"
        modelled = boarded if python else []  # the boards in the compiled table
        types = [world.types[i] for i in modelled]
        self.boards = Boards(
            [ROLE_EB if vessels[i].type == "egoboat" else ROLE_RR for i in modelled],
            board_rngs[:len(modelled)], sensors, o.failsafe_timeout_s,
            [t.handlebar_max_deg for t in types], [t.handlebar_rate_deg_s for t in types])
        try:
            if not python:
                for i, rng in zip(boarded, board_rngs, strict=True):
                    self.firmware.append(self._firmware(o, vessels[i].type, world, i, rng,
                                                        sensors))
        except BaseException:
            self.close()
            raise
        self._reply = np.zeros(MAX_REPLY, dtype=np.uint8)
        self.due_t = np.zeros(len(boarded))  # each board's next fix or timer
        self.node_of = {i: node_name(vessels[i]) for i in boarded}
        self.vessel_of_node = {n: i for i, n in self.node_of.items()}

        # Wi-Fi links: one per boarded vessel that is not itself a router's boat, to its router.
        routers = {i: router_of(i, vessels, index, links.router) for i in boarded}
        wifi = [i for i in boarded if routers[i] != i]
        self.link_vessel = np.array(wifi, dtype=np.int64)
        link_index = {i: k for k, i in enumerate(wifi)}
        params = [links.per_link.get(vessels[i].id, links.radio) for i in wifi]
        self.radio = RadioLinks(params, link_generators(link_seq, len(wifi)))
        nodes = [Node(CONTROLLER, "192.168.0.10", 0)] + [
            Node(self.node_of[i], f"192.168.{k // 100}.{101 + k % 100}",
                 2390 if vessels[i].type == "rescuerunner" else 2391, link_index.get(i, -1))
            for k, i in enumerate(boarded)]
        self.net = SimNetwork(nodes, self.radio, np.array([wifi, [routers[i] for i in wifi]]),
                              world.eta, world.world_vel)
        self.link_names = [vessels[i].id for i in wifi]

        # The controller tracks the networked vessels and their leaders, in its own tables.
        rows = networked + polled
        row_of = {i: r for r, i in enumerate(rows)}
        plans, boats = [], []
        for i in rows:
            v = vessels[i]
            lead = index[v.follow.leader] if v.follow is not None else -1
            if i in networked:
                plans.append(plan_of(sampled(v, links.controller.rate_hz),
                                     row_of.get(lead, -1)))
                manual = v.controller is not None and v.controller.mode == "manual"
                boats.append(BoatSpec(row_of[i], 1 + boarded.index(i), self.node_of[i],
                                      world.types[i], manual))
            else:
                plans.append(plan_of(VesselConfig(id=v.id, type=v.type), -1))  # hold
        leaders = [(row_of[i], 1 + boarded.index(i), vessels[i].type == "egoboat")
                   for i in polled]
        start = np.array([(*start_ned(vessels[i].start, self.origin),
                           math.radians(vessels[i].start.heading_deg)) for i in rows])
        c = links.controller
        self.controller = Controller(0, boats, plans, leaders, start.reshape(-1, 3),
                                     self.origin, c.rate_hz, c.reply_wait_s, mission_capacity)
        # A step's sends at most: every poll or command, a command after an ACK and a setNav
        # per boat, and as many answers.
        self.sends_per_step = 2 * (len(polled) + 3 * len(networked)) + 16
        self.row_of = row_of  # vessel index -> controller row
        self.controlled_rows = np.array([row_of[i] for i in networked], dtype=np.int64)
        self.controlled_of = dict(zip(networked, self.controller.controlled, strict=True))
        self.link_of = link_index  # vessel index -> its Wi-Fi link
        self.events: list[tuple[float, str, int, dict]] = []  # (t, type, vessel, fields)
        # Per link and 10 m range bin: datagrams sent and lost, for loss_pct_by_range.
        self.range_sent = np.zeros((len(wifi), 32), dtype=np.int64)
        self.range_lost = np.zeros_like(self.range_sent)
        self._read_outputs()

    @staticmethod
    def _firmware(o, kind: str, world: World, i: int, rng, sensors: SensorSettings):
        role = "eb" if kind == "egoboat" else "rr"
        pulses = functools.partial(lambda k: float(world.prop.state[PULSE_COUNT, k]), i)
        return FirmwareBoard(o.firmware, role, rng, sensors, o.failsafe_timeout_s,
                             pulses if role == "rr" else None)

    def close(self) -> None:
        """Stop the firmware processes, if any."""
        for b in self.firmware:
            b.close()

    @property
    def last_radio(self) -> np.ndarray:
        """Per link: RSSI and SNR (dB) of its last datagram (nan before one)."""
        return self.net.tables[N.LINK_RADIO].T

    # -- per step -----------------------------------------------------------------------------
    def actuate(self) -> None:
        """The boards' outputs onto the world's actuators (before world.step())."""
        w, i = self.world, self.networked
        w.external_handlebar[i] = self.out_handlebar
        w.external_throttle[i] = self.out_throttle
        w.prop.state[ENGINE_ON, i] = self.out_engine
        w.external_motor[i] = self.out_motor

    @property
    def _board_tables(self) -> tuple:
        b = self.boards
        return b.f, b.i, b.noise, b.events, b.event_count, self._reply

    def _read_outputs(self) -> None:
        """The boards' outputs: the model's (compiled), or the firmware processes'."""
        if not self.firmware:
            board_outputs(self.boards.f, self.boards.i, self.out_slot, self.out_handlebar,
                          self.out_throttle, self.out_engine)
            return
        for k, b in enumerate(self.firmware):
            slot = self.out_slot[k]
            if slot < 0:
                continue
            target = b.handlebar_target_deg
            self.out_handlebar[slot] = math.radians(target) if target is not None else 0.0
            self.out_throttle[slot] = b.throttle_pct
            self.out_engine[slot] = float(b.engine_on)
            self.out_motor[slot] = b.motor_dir

    def exchange(self, t: float, link_log=None) -> None:
        """Deliveries, sensors and timers, the controller (after world.step()). The step's
        radio decisions go to link_log (a fleet.record.LinkRecorder) and leave memory."""
        net, w = self.net, self.world
        in_flight = int(net.tables[N.Q_COUNT][N.HEAP_SIZE])
        net.reserve(self.sends_per_step + in_flight, self.sends_per_step)
        # every answer that can reach the controller this step, and each boat's start
        self.controller.reserve_events(in_flight + self.sends_per_step + len(self.networked))
        self.radio.refill()
        self.boards.refill()
        tables, radio, ctl, bt = net.tables, self.radio.tables, self.controller.tables, \
            self._board_tables
        while (slot := deliver(t, tables, radio, bt, ctl, self.due_t)) >= 0:
            self._firmware_delivery(slot)
        if self.firmware:
            self._step_firmware(t)
        else:
            step_boards(t, bt, self.board_vessels, w.eta, w.world_vel, self.origin.plane,
                        self.due_t)
        self._read_outputs()
        controller_tick(ctl, self.controller.autopilot_tables, tables, radio, t)
        net.check()
        # What the controller asks of each networked boat is its desired speed in the tracks.
        w.autopilot.state[T.DESIRED_SPEED, self.networked] = \
            self.controller.autopilot.state[T.DESIRED_SPEED, self.controlled_rows]
        self._collect(link_log)

    def _firmware_delivery(self, slot: int) -> None:
        """A datagram for firmware board k: the process answers at its delivery time."""
        tables = self.net.tables
        src, dst, n = tables[N.Q_INT][slot, N.SRC:].tolist()
        at = float(tables[N.Q_TIME][slot, N.DELIVER_T])
        k = dst - 1
        b = self.firmware[k]
        reply = b.handle(at, tables[N.Q_PAYLOAD][slot, :n].tobytes())
        net_release(tables, slot)
        self.due_t[k] = b.next_due_t()
        if reply is not None:
            net_send(tables, self.radio.tables, at, dst, src,
                     np.frombuffer(reply, dtype=np.uint8), len(reply))

    def _step_firmware(self, t: float) -> None:
        w = self.world
        due = np.flatnonzero(self.due_t <= t + 1e-9)
        idx = self.board_vessels[due]
        lat, lon = self.origin.to_geodetic(w.eta[idx, 0], w.eta[idx, 1])
        cog = np.arctan2(w.world_vel[idx, 1], w.world_vel[idx, 0])
        sog = np.hypot(w.world_vel[idx, 0], w.world_vel[idx, 1])
        for j, (k, i) in enumerate(zip(due.tolist(), idx.tolist(), strict=True)):
            b = self.firmware[k]
            b.step(t, float(lat[j]), float(lon[j]), float(sog[j]), float(cog[j]),
                   float(w.eta[i, 2]))
            self.due_t[k] = b.next_due_t()
            self.events += [(et, kind, i, f) for et, kind, f in b.events]
            b.events.clear()

    def _collect(self, link_log) -> None:
        """The step's events, and its Wi-Fi records into the range bins and link_log."""
        self.events += [(t, kind, int(self.board_vessels[k]), f)
                        for t, kind, k, f in self.boards.take_events()]
        self.events += [(t, kind, self.vessel_of_node[node], f)
                        for t, kind, node, f in self.controller.take_events()]
        log = self.net.take_log()
        if not log.size:
            return
        links = log[:, N.LOG_LINK].astype(np.int64)
        bins = (log[:, N.LOG_DISTANCE] // 10).astype(np.int64)
        if bins.max() >= self.range_sent.shape[1]:
            extra = bins.max() + 1 - self.range_sent.shape[1]
            self.range_sent = np.pad(self.range_sent, ((0, 0), (0, extra)))
            self.range_lost = np.pad(self.range_lost, ((0, 0), (0, extra)))
        lost = log[:, N.LOG_DELIVERED] == 0
        np.add.at(self.range_sent, (links, bins), 1)
        np.add.at(self.range_lost, (links[lost], bins[lost]), 1)
        for t, k, d, attempts in log[lost][:, [N.LOG_T, N.LOG_LINK, N.LOG_DISTANCE,
                                               N.LOG_ATTEMPTS]].tolist():
            self.events.append((t, "packet_lost", int(self.link_vessel[int(k)]),
                                {"distance_m": round(d, 1), "attempts": int(attempts)}))
        if link_log is not None:
            link_log.extend(log)

    # -- results ------------------------------------------------------------------------------
    def link_metrics(self) -> list[dict]:
        rtt = {c.node: c for c in self.controller.controlled}
        counters = self.net.counters
        out = []
        for k, name in enumerate(self.link_names):
            c = counters[k]
            sent, lost = self.range_sent[k], self.range_lost[k]
            by_range = {f"{b * 10}-{b * 10 + 10}": round(100.0 * lost[b] / sent[b], 2)
                        for b in np.flatnonzero(sent).tolist()}
            polled = rtt.get(self.node_of[int(self.link_vessel[k])])
            mean_rtt = (round(1000 * polled.rtt_sum_s / polled.rtt_count, 3)
                        if polled is not None and polled.rtt_count else None)
            out.append({"link": name, "packets_sent": c.sent, "packets_received": c.delivered,
                        "loss_pct": round(100.0 * c.lost / c.sent, 3) if c.sent else 0.0,
                        "rtt_mean_ms": mean_rtt, "loss_pct_by_range": by_range})
        return out
