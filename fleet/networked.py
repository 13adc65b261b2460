"""The thesis's real architecture inside the world: boards, radio, network and controller.

For every networked Rescuerunner: its board (vessels.onboard) drives its actuators; the
controller host on the router's vessel (fleet.controller) talks to the boards over
links.network, whose Wi-Fi hop between each boat and its router is decided by links.radio.
A Rescuerunner's router is the ego boat it follows (up a convoy), else links.router.
Vessels the controller polls as leaders get a board too (sensors and replies only).
Per world step: actuators from the boards -> world.step() -> boards read their sensors ->
datagrams due are handled (boards answer, the controller listens) -> the controller's tick
-> the network decides what was sent.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from fleet.autopilot.tuning import nomoto_first_order
from fleet.controller import AUTO_STARTUP, MANUAL_STARTUP, Controlled, Controller
from fleet.firmware import FirmwareBoard
from fleet.scenario import Scenario, VesselConfig, start_ned
from fleet.world import World
from links.network import Node, SimNetwork
from links.radio import RadioLinks, link_generators
from vessels.onboard import EgoBoatBoard, RescuerunnerBoard, SensorSettings
from vessels.waterjet import ENGINE_ON, PULSE_COUNT

CONTROLLER = "ctl"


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
        self.out_slot = {i: k for k, i in enumerate(networked)}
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
        self.boards: dict[int, RescuerunnerBoard | EgoBoatBoard | FirmwareBoard] = {}
        try:
            for i, rng in zip(boarded, board_rngs, strict=True):
                self.boards[i] = self._board(o, vessels[i].type, world, i, rng, sensors)
        except BaseException:
            self.close()
            raise
        self.board_vessels = np.array(boarded, dtype=np.int64)
        self.board_slot = {i: k for k, i in enumerate(boarded)}
        self.due_t = np.zeros(len(boarded))  # each board's next_due_t()
        self.node_of = {i: node_name(vessels[i]) for i in boarded}
        self.vessel_of_node = {n: i for i, n in self.node_of.items()}

        # Wi-Fi links: one per boarded vessel that is not itself a router's boat, to its router.
        routers = {i: router_of(i, vessels, index, links.router) for i in boarded}
        wifi = [i for i in boarded if routers[i] != i]
        self.link_vessel = np.array(wifi, dtype=np.int64)
        self.link_router = np.array([routers[i] for i in wifi], dtype=np.int64)
        link_index = {i: k for k, i in enumerate(wifi)}
        params = [links.per_link.get(vessels[i].id, links.radio) for i in wifi]
        self.radio = RadioLinks(params, link_generators(link_seq, len(wifi)))
        nodes = [Node(CONTROLLER, "192.168.0.10", 0)] + [
            Node(self.node_of[i], f"192.168.{k // 100}.{101 + k % 100}",
                 2390 if vessels[i].type == "rescuerunner" else 2391, link_index.get(i, -1))
            for k, i in enumerate(boarded)]
        self.net = SimNetwork(nodes, self.radio, self._geometry)
        self.link_names = [vessels[i].id for i in wifi]

        # The controller tracks the networked vessels and their leaders, in its own tables.
        rows = networked + polled
        row_of = {i: r for r, i in enumerate(rows)}
        plans, controlled = [], []
        for i in rows:
            v = vessels[i]
            lead = index[v.follow.leader] if v.follow is not None else -1
            if i in networked:
                plans.append(plan_of(sampled(v, links.controller.rate_hz),
                                     row_of.get(lead, -1)))
                manual = v.controller is not None and v.controller.mode == "manual"
                controlled.append(Controlled(
                    row=row_of[i], node=self.node_of[i], manual=manual,
                    nomoto=functools.partial(nomoto_first_order, world.types[i]),
                    startup=MANUAL_STARTUP if manual else AUTO_STARTUP))
            else:
                plans.append(plan_of(VesselConfig(id=v.id, type=v.type), -1))  # hold
        start = np.array([(*start_ned(vessels[i].start, self.origin),
                           math.radians(vessels[i].start.heading_deg)) for i in rows])
        c = links.controller
        self.controller = Controller(CONTROLLER, controlled, plans,
                                     {row_of[i]: self.node_of[i] for i in rows}, start,
                                     self.origin, c.rate_hz, c.reply_wait_s,
                                     mission_capacity)
        self.row_of = row_of  # vessel index -> controller row
        self.controlled_of = {i: ctl for i, ctl in zip(networked, controlled, strict=True)}
        self.link_of = link_index  # vessel index -> its Wi-Fi link
        self.last_radio = np.full((len(wifi), 2), np.nan)  # per link: last RSSI, SNR (dB)
        self.events: list[tuple[float, str, int, dict]] = []  # (t, type, vessel, fields)
        # Per link and 10 m range bin: datagrams sent and lost, for loss_pct_by_range.
        self.range_sent: dict[tuple[int, int], int] = {}
        self.range_lost: dict[tuple[int, int], int] = {}
        for i in networked:
            self._outputs(i)

    @staticmethod
    def _board(o, kind: str, world: World, i: int, rng, sensors: SensorSettings):
        """Vessel i's board: the Python model, or the firmware in a process."""
        role = "eb" if kind == "egoboat" else "rr"
        if o.firmware != "python":
            pulses = functools.partial(lambda k: float(world.prop.state[PULSE_COUNT, k]), i)
            return FirmwareBoard(o.firmware, role, rng, sensors, o.failsafe_timeout_s,
                                 pulses if role == "rr" else None)
        if role == "eb":
            return EgoBoatBoard(rng, sensors)
        vt = world.types[i]
        return RescuerunnerBoard(rng, sensors, o.failsafe_timeout_s, vt.handlebar_max_deg,
                                 vt.handlebar_rate_deg_s)

    def close(self) -> None:
        """Stop the firmware processes, if any."""
        for b in self.boards.values():
            if isinstance(b, FirmwareBoard):
                b.close()

    def _geometry(self, links: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance and relative speed of the two ends of each of `links`."""
        w, i, r = self.world, self.link_vessel[links], self.link_router[links]
        d = np.hypot(w.eta[i, 0] - w.eta[r, 0], w.eta[i, 1] - w.eta[r, 1])
        return d, np.hypot(w.world_vel[i, 0] - w.world_vel[r, 0],
                           w.world_vel[i, 1] - w.world_vel[r, 1])

    # -- per step -----------------------------------------------------------------------------
    def actuate(self) -> None:
        """The boards' outputs onto the world's actuators (before world.step())."""
        w, i = self.world, self.networked
        w.external_handlebar[i] = self.out_handlebar
        w.external_throttle[i] = self.out_throttle
        w.prop.state[ENGINE_ON, i] = self.out_engine
        w.external_motor[i] = self.out_motor

    def _outputs(self, i: int) -> None:
        """Read networked board i's outputs; they change only when it handles or steps."""
        k = self.out_slot.get(i)
        if k is None:
            return
        b = self.boards[i]
        target = b.handlebar_target_deg
        self.out_handlebar[k] = math.radians(target) if target is not None else 0.0
        self.out_throttle[k] = b.throttle_pct
        self.out_engine[k] = float(b.engine_on)
        motor = b.motor_dir
        self.out_motor[k] = np.nan if motor is None else motor

    def exchange(self, t: float, link_log=None) -> None:
        """Deliveries, sensors and timers, the controller, the network (after world.step()).
        The step's radio decisions go to link_log (a fleet.record.LinkRecorder) and leave
        memory."""
        self._deliver(t)  # what arrived during the step, before the boards' timers run
        w = self.world
        slots = np.flatnonzero(self.due_t <= t + 1e-9)  # boards with a fix or a timer due
        idx = self.board_vessels[slots]
        lat, lon = self.origin.to_geodetic(w.eta[idx, 0], w.eta[idx, 1])
        cog = np.arctan2(w.world_vel[idx, 1], w.world_vel[idx, 0])
        sog = np.hypot(w.world_vel[idx, 0], w.world_vel[idx, 1])
        for k, (slot, i) in enumerate(zip(slots.tolist(), idx.tolist(), strict=True)):
            b = self.boards[i]
            b.step(t, float(lat[k]), float(lon[k]), float(sog[k]), float(cog[k]),
                   float(w.eta[i, 2]))
            self.due_t[slot] = b.next_due_t()
            self._outputs(i)
            if b.events:
                self.events += [(et, kind, i, f) for et, kind, f in b.events]
                b.events.clear()
        self.controller.tick(t, self.net.send)
        self.net.flush(t)
        for et, kind, node, f in self.controller.events:
            self.events.append((et, kind, self.vessel_of_node[node], f))
        self.controller.events.clear()
        for rec in self.net.log:
            self.last_radio[rec.link] = rec.rssi_dbm, rec.snr_db
            key = (rec.link, int(rec.distance_m // 10))
            self.range_sent[key] = self.range_sent.get(key, 0) + 1
            if not rec.delivered:
                self.range_lost[key] = self.range_lost.get(key, 0) + 1
                self.events.append((rec.t, "packet_lost", int(self.link_vessel[rec.link]),
                                    {"distance_m": round(rec.distance_m, 1),
                                     "attempts": rec.attempts}))
        if link_log is not None:
            link_log.extend(self.net.log)
        self.net.log.clear()

    def _deliver(self, t: float) -> None:
        """Handle every datagram due by t at its delivery time, answers sent then: a request
        and its answer can both arrive within one world step (the field's 6 ms round trip)."""
        while due := self.net.due(t):
            for d in due:
                if d.dst == CONTROLLER:
                    self.controller.receive(d.deliver_t, d.src, d.payload)
                    continue
                i = self.vessel_of_node[d.dst]
                reply = self.boards[i].handle(d.deliver_t, d.payload)
                self.due_t[self.board_slot[i]] = self.boards[i].next_due_t()
                self._outputs(i)
                if reply is not None:
                    self.net.send(d.deliver_t, d.dst, d.src, reply)
            self.net.flush(t)

    # -- results ------------------------------------------------------------------------------
    def link_metrics(self) -> list[dict]:
        rtt = {c.node: c for c in self.controller.controlled}
        out = []
        for k, name in enumerate(self.link_names):
            c = self.net.counters[k]
            by_range = {f"{b * 10}-{b * 10 + 10}": round(
                100.0 * self.range_lost.get((k, b), 0) / self.range_sent[(k, b)], 2)
                for kk, b in sorted(self.range_sent) if kk == k}
            polled = rtt.get(self.node_of[int(self.link_vessel[k])])
            mean_rtt = (round(1000 * polled.rtt_sum_s / polled.rtt_count, 3)
                        if polled is not None and polled.rtt_count else None)
            out.append({"link": name, "packets_sent": c.sent, "packets_received": c.delivered,
                        "loss_pct": round(100.0 * c.lost / c.sent, 3) if c.sent else 0.0,
                        "rtt_mean_ms": mean_rtt, "loss_pct_by_range": by_range})
        return out
