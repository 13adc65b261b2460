"""The thesis's real architecture inside the world: boards, radio, network and controller.

For every networked Rescuerunner: its board (fleet.networked.boards: the Python model or the
firmware) drives its actuators; the controller host on the router's vessel
(fleet.networked.controller) talks to the boards over links.network, whose Wi-Fi hop
between each boat and its router is decided by links.radio when a datagram is sent. A
Rescuerunner's router is the ego boat it follows (up a convoy), else links.router. Vessels the
controller polls as leaders get a board too (sensors and replies only).

Built from the scenario in three parts: the topology (who is boarded, polled, routed where;
the network's nodes and ports), the boards, the controller. The boards' outputs go into the
actuator command (`actuate`) before the first step; every step after the plant's (the
exchange stage, fleet.networked.stage), `exchange`: datagrams due are handled at their
delivery times (boards answer, the controller listens), boards with a fix or a timer due step,
the controller ticks, and the boards drive the command for the next step. With the model's
boards this is four compiled calls a step, whatever the fleet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fleet.autopilot.autopilot import VesselPlan
from fleet.autopilot.tables import ApState
from fleet.config.links import ControllerMode, Links
from fleet.config.scenario import Scenario, ScenarioError, VesselConfig, start_ned
from fleet.config.streams import run_streams
from fleet.networked.boards import BoardSet, FirmwareBoards, ModelBoards, wire
from fleet.networked.controller import BoatSpec, Controller
from fleet.outputs.record import SensorErrors
from fleet.sensors.settings import calibrations, sensor_settings
from fleet.sim.geo import Origin
from fleet.sim.world import World
from links.board_config import (
    BOARDS_PER_SUBNET,
    CONTROLLER_HOST,
    COURSE_MIN_SPEED_CMS,
    EB_UDP_PORT,
    NET_OCTET_A,
    NET_OCTET_B,
    RR_HOST,
    RR_UDP_PORT,
)
from links.network import LogField, NetCount, Node, SimNetwork
from links.radio import RANGE_BIN_M, RANGE_BINS, RadioLinks, link_generators, range_bin_label
from vessels.episodes import MAX_EPISODES
from vessels.imu import FAULT_KINDS
from vessels.onboard import ROLE_EB, ROLE_RR
from vessels.sensors import GpsEvent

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


def address(subnet: int, host: int) -> str:
    """A node's IPv4 address on the boats' network (firmware/core/config.h)."""
    return f"{NET_OCTET_A}.{NET_OCTET_B}.{subnet}.{host}"


@dataclass(frozen=True)
class Topology:
    """Who is on the network: the networked vessels, the leaders the controller polls, a
    board on each (board k is vessel boarded[k], node 1 + k), each Wi-Fi link's vessel and
    router, and the network's nodes."""

    networked: list[int]
    polled: list[int]
    boarded: list[int]
    wifi: list[int]  # vessel at each Wi-Fi link's far end
    routers: list[int]  # the router's vessel of each Wi-Fi link
    nodes: list[Node]

    @classmethod
    def of(cls, vessels: list[VesselConfig], links: Links,
           poll_every_egoboat: bool) -> Topology:
        index = {v.id: i for i, v in enumerate(vessels)}
        networked = [i for i, v in enumerate(vessels) if v.control_loop == "networked"]
        polled = {index[vessels[i].follow.leader] for i in networked
                  if vessels[i].follow is not None}
        if poll_every_egoboat:
            polled |= {i for i, v in enumerate(vessels) if v.type == "egoboat"}
        boarded = networked + sorted(polled - set(networked))
        routers = {i: router_of(i, vessels, index, links.router) for i in boarded}
        wifi = [i for i in boarded if routers[i] != i]
        link_of = {i: k for k, i in enumerate(wifi)}
        nodes = [Node(CONTROLLER, address(0, CONTROLLER_HOST), 0)] + [
            Node(node_name(vessels[i]),
                 address(k // BOARDS_PER_SUBNET, RR_HOST + k % BOARDS_PER_SUBNET),
                 RR_UDP_PORT if vessels[i].type == "rescuerunner" else EB_UDP_PORT,
                 link_of.get(i, -1))
            for k, i in enumerate(boarded)]
        return cls(networked, boarded[len(networked):], boarded, wifi,
                   [routers[i] for i in wifi], nodes)


def _board_of(field: str, vessel: str, vessels: list[VesselConfig], boarded: list[int]) -> int:
    for k, i in enumerate(boarded):
        if vessels[i].id == vessel:
            return k
    raise ScenarioError([f"links.onboard.{field}: {vessel!r} has no board (not a networked "
                         f"vessel or a leader the controller polls)"])


def imu_faults(sc: Scenario, vessels: list[VesselConfig],
               boarded: list[int]) -> dict[int, list[tuple[int, float, float]]]:
    """links.onboard.imu.faults by board."""
    out: dict[int, list] = {}
    for f in sc.links.onboard.imu.faults:
        out.setdefault(_board_of("imu.faults", f.vessel, vessels, boarded), []).append(
            (FAULT_KINDS.index(f.kind), f.at_s, f.at_s + f.duration_s))
    return _at_most("imu.faults", out, vessels, boarded)


def gps_events(sc: Scenario, vessels: list[VesselConfig],
               boarded: list[int]) -> dict[int, list[GpsEvent]]:
    """links.onboard.gps_events by board."""
    out: dict[int, list] = {}
    for e in sc.links.onboard.gps_events:
        out.setdefault(_board_of("gps_events", e.vessel, vessels, boarded), []).append(
            GpsEvent(e.kind, e.at_s, e.at_s + e.duration_s, e.offset_m))
    return _at_most("gps_events", out, vessels, boarded)


def _at_most(field: str, by_board: dict[int, list], vessels: list[VesselConfig],
             boarded: list[int]) -> dict[int, list]:
    for k, rows in by_board.items():
        if len(rows) > MAX_EPISODES:
            raise ScenarioError([f"links.onboard.{field}: {len(rows)} for "
                                 f"{vessels[boarded[k]].id!r}, at most {MAX_EPISODES}"])
    return by_board


def board_generators(sc: Scenario, n: int) -> list[np.random.Generator]:
    """Each board's generator (its GPS and IMU stick), board k the k-th boarded vessel."""
    return [np.random.default_rng(s) for s in run_streams(sc.seed).boards.spawn(n)]


def build_boards(sc: Scenario, vessels: list[VesselConfig], top: Topology,
                 rngs: list[np.random.Generator], origin: Origin, radio: RadioLinks) -> BoardSet:
    """The boards of the boarded vessels: the Python model's, or the firmware's processes;
    their IMU sticks calibrated before the run."""
    o = sc.links.onboard
    sensors = sensor_settings(sc)
    board_vessels = np.array(top.boarded, dtype=np.int64)
    outputs = np.array([i if i in top.networked else -1 for i in top.boarded], dtype=np.int64)
    egoboat = [vessels[i].type == "egoboat" for i in top.boarded]
    faults = imu_faults(sc, vessels, top.boarded)
    events = gps_events(sc, vessels, top.boarded)
    if o.firmware == "python":
        boards = ModelBoards([ROLE_EB if eb else ROLE_RR for eb in egoboat],
                             vessels=board_vessels, outputs=outputs, rngs=rngs, sensors=sensors,
                             failsafe_timeout_s=o.failsafe_timeout_s, origin=origin, radio=radio,
                             imu_faults=faults, gps_events=events)
        boards.table.calibrate(calibrations(sc, vessels, top.boarded, boards.table.imu,
                                            sensors.field_ned_nt))
        return boards
    return FirmwareBoards(o.firmware, ["eb" if eb else "rr" for eb in egoboat],
                          vessels=board_vessels, outputs=outputs, rngs=rngs, sensors=sensors,
                          failsafe_timeout_s=o.failsafe_timeout_s, origin=origin, radio=radio,
                          imu_faults=faults, gps_events=events,
                          calibrations=lambda imu: calibrations(sc, vessels, top.boarded, imu,
                                                                sensors.field_ned_nt))


def build_controller(sc: Scenario, vessels: list[VesselConfig], world: World, top: Topology,
                     plan_of, origin: Origin, mission_capacity: int) -> Controller:
    """The controller host: it tracks the networked vessels and their leaders, in rows of
    its own (the networked ones first)."""
    index = {v.id: i for i, v in enumerate(vessels)}
    rows = top.networked + top.polled
    row_of = {i: r for r, i in enumerate(rows)}
    plans: list[VesselPlan] = []
    boats = []
    for i in rows:
        v = vessels[i]
        if i in top.networked:
            lead = index[v.follow.leader] if v.follow is not None else -1
            plans.append(plan_of(sampled(v, sc.links.controller.rate_hz), row_of.get(lead, -1)))
            mode = v.controller or ControllerMode()
            band = ((v.follow.min_distance_m, v.follow.max_distance_m)
                    if v.follow is not None and v.follow.link_aware is not None
                    else (math.nan, math.nan))
            boats.append(BoatSpec(
                row=row_of[i], node=1 + top.boarded.index(i), name=node_name(v),
                vtype=world.types[i], manual=mode.mode == "manual",
                heading_source=mode.heading_source, heading_switch_mps=mode.heading_switch_mps,
                pursuit_distance_m=v.follow.pursuit_m if v.follow is not None else math.inf,
                min_distance_m=band[0], max_distance_m=band[1]))
        else:
            plans.append(plan_of(VesselConfig(id=v.id, type=v.type), -1))  # hold
    leaders = [(row_of[i], 1 + top.boarded.index(i), vessels[i].type == "egoboat")
               for i in top.polled]
    start = np.array([(*start_ned(vessels[i].start, origin),
                       math.radians(vessels[i].start.heading_deg)) for i in rows])
    c = sc.links.controller
    return Controller(node=0, boats=boats, plans=plans, leaders=leaders,
                      start_eta=start.reshape(-1, 3), origin=origin, rate_hz=c.rate_hz,
                      reply_wait_s=c.reply_wait_s, mission_capacity=mission_capacity,
                      failsafe_s=sc.links.onboard.failsafe_timeout_s, fix_age_s=c.fix_age_s,
                      field_ned_nt=sensor_settings(sc).field_ned_nt)


class Networked:
    """The networked vessels of a run: who is on the network, the radio and the network, the
    boards and the controller host."""

    def __init__(self, sc: Scenario, vessels: list[VesselConfig], world: World, plan_of,
                 mission_capacity: int = 1, poll_every_egoboat: bool = False):
        """plan_of(vessel, leader_row) gives a vessel's autopilot plan (fleet.apps.run).
        poll_every_egoboat: the controller tracks every ego boat, not only the leaders of
        its followers (a GCS may send a boat to follow any of them)."""
        self.world = world
        self.origin = sc.origin_frame()
        top = Topology.of(vessels, sc.links, poll_every_egoboat)
        self.steered = np.array(top.networked, dtype=np.int64)  # what their boards steer
        self.board_vessels = np.array(top.boarded, dtype=np.int64)
        self.link_vessel = np.array(top.wifi, dtype=np.int64)
        self.link_names = [vessels[i].id for i in top.wifi]
        self.link_of = {i: k for k, i in enumerate(top.wifi)}  # vessel -> its Wi-Fi link
        self.link_router = np.array(top.routers, dtype=np.int64)  # each link's router vessel
        self.node_of = {i: node_name(vessels[i]) for i in top.boarded}
        self.vessel_of_node = {n: i for i, n in self.node_of.items()}

        params = [sc.links.per_link.get(vessels[i].id, sc.links.radio) for i in top.wifi]
        self.radio = RadioLinks(params, link_generators(run_streams(sc.seed).links, len(top.wifi)))
        self.net = SimNetwork(top.nodes, self.radio, np.array([top.wifi, top.routers]),
                              world.eta, world.world_vel)
        self.boards = build_boards(sc, vessels, top, board_generators(sc, len(top.boarded)),
                                   self.origin, self.radio)
        self.controller = build_controller(sc, vessels, world, top, plan_of, self.origin,
                                           mission_capacity)
        rows = top.networked + top.polled
        self.row_of = {i: r for r, i in enumerate(rows)}  # vessel -> controller row
        self.controlled_rows = np.arange(len(top.networked), dtype=np.int64)
        self.controlled_of = dict(zip(top.networked, self.controller.controlled, strict=True))
        # A step's sends at most: every poll or command, a command after an ACK and a setNav
        # per boat, and as many answers.
        self.sends_per_step = 2 * (len(top.polled) + 3 * len(top.networked)) + 16
        self.events: list[tuple[float, str, int, dict]] = []  # (t, type, vessel, fields)
        # Per link and range bin: datagrams sent and lost, for loss_pct_by_range.
        self.range_sent = np.zeros((len(top.wifi), RANGE_BINS), dtype=np.int64)
        self.range_lost = np.zeros_like(self.range_sent)
        self.sensor_errors = SensorErrors(len(top.boarded))  # per board

    def close(self) -> None:
        """Stop the firmware processes, if any."""
        self.boards.close()

    @property
    def last_radio(self) -> np.ndarray:
        """Per link: RSSI and SNR (dB) of its last datagram (nan before one)."""
        return self.net.tables.link_radio.T

    @property
    def desired_speed(self) -> np.ndarray:
        """What the controller asks of each networked vessel (m/s), in steered's order."""
        return self.controller.autopilot.state[ApState.DESIRED_SPEED, self.controlled_rows]

    # -- per step -----------------------------------------------------------------------------
    def actuate(self, command: np.ndarray) -> None:
        """What the boards drive, into the networked vessels' columns of command."""
        wire(self.boards.pins, self.boards.outputs, command)

    def exchange(self, t: float, command: np.ndarray, link_log=None) -> None:
        """Deliveries, sensors and timers, the controller (after the plant's step), and what
        the boards drive into command, for the next step. The step's radio decisions go to
        link_log (a fleet.outputs.record.LinkRecorder) and leave memory."""
        net, w = self.net, self.world
        in_flight = int(net.tables.count[NetCount.HEAP_SIZE])
        net.reserve(self.sends_per_step + in_flight, self.sends_per_step)
        # every answer that can reach the controller this step, and each boat's start
        self.controller.reserve_events(in_flight + self.sends_per_step + len(self.steered))
        self.radio.refill()
        self.boards.exchange(t, net, self.controller, w, command)
        net.check()
        self._collect(link_log)

    def sample_sensors(self) -> np.ndarray:
        """Each board's readings now (BoardSet.readings), counted against its vessel's truth
        into the sensor metrics (the course above COURSE_MIN_SPEED_CMS, where the board takes
        it); the run calls this at every track sample."""
        w, k = self.world, self.board_vessels
        r = self.boards.readings(self.origin)
        counted = r.copy()
        counted[1, w.sog[k] < COURSE_MIN_SPEED_CMS / 100.0] = np.nan
        self.sensor_errors.add(counted, np.degrees(w.eta[k, 2]), w.eta[k, 0], w.eta[k, 1])
        return r

    def sensor_metrics(self) -> dict[int, dict]:
        """metrics.json's sensor entries by boarded vessel (fleet.outputs.record.SensorErrors)."""
        return {i: self.sensor_errors.metrics(b)
                for b, i in enumerate(self.board_vessels.tolist())}

    def _collect(self, link_log) -> None:
        """The step's events, and its Wi-Fi records into the range bins and link_log."""
        self.events += [(t, kind, int(self.board_vessels[k]), f)
                        for t, kind, k, f in self.boards.take_events()]
        self.events += [(t, kind, self.vessel_of_node[node], f)
                        for t, kind, node, f in self.controller.take_events()]
        log = self.net.take_log()
        if not log.size:
            return
        links = log[:, LogField.LINK].astype(np.int64)
        bins = (log[:, LogField.DISTANCE] // RANGE_BIN_M).astype(np.int64)
        if bins.max() >= self.range_sent.shape[1]:
            extra = bins.max() + 1 - self.range_sent.shape[1]
            self.range_sent = np.pad(self.range_sent, ((0, 0), (0, extra)))
            self.range_lost = np.pad(self.range_lost, ((0, 0), (0, extra)))
        lost = log[:, LogField.DELIVERED] == 0
        np.add.at(self.range_sent, (links, bins), 1)
        np.add.at(self.range_lost, (links[lost], bins[lost]), 1)
        for t, k, d, attempts in log[lost][:, [LogField.T, LogField.LINK, LogField.DISTANCE,
                                               LogField.ATTEMPTS]].tolist():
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
            by_range = {range_bin_label(b): round(100.0 * lost[b] / sent[b], 2)
                        for b in np.flatnonzero(sent).tolist()}
            polled = rtt.get(self.node_of[int(self.link_vessel[k])])
            mean_rtt = (round(1000 * polled.rtt_sum_s / polled.rtt_count, 3)
                        if polled is not None and polled.rtt_count else None)
            out.append({"link": name, "packets_sent": c.sent, "packets_received": c.delivered,
                        "loss_pct": round(100.0 * c.lost / c.sent, 3) if c.sent else 0.0,
                        "rtt_mean_ms": mean_rtt, "loss_pct_by_range": by_range,
                        "datagrams_truncated": c.truncated})
        return out
