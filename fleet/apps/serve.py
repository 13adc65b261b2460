"""`fleet serve`: the world paced against the wall clock, every vessel a MAVLink vehicle.

Each vessel i gets an endpoint (links.mavlink) with its sysid, on two transports:
  - a UDP socket of its own on 127.0.0.1 that sends its stream to the GCS (127.0.0.1:14550 by
    default) and takes the GCS's commands on that same socket (QGroundControl's and MAVSDK's
    `udpin://0.0.0.0:14550`);
  - a TCP server on 127.0.0.1:5760+10*i, like ArduPilot's SITL instance i.
A networked Rescuerunner is a links.bridge.Bridge: its commands go out as Arduino datagrams
over the simulated Wi-Fi link; any other vessel (a lead boat, an ideal-loop boat) is a
fleet.apps.vehicles.DirectVehicle on the world's autopilot. The run folder is fleet run's, plus a
.tlog per vessel; Ctrl-C (or SIGTERM) stops cleanly and leaves it complete.
"""

from __future__ import annotations

import dataclasses
import math
import selectors
import signal
import socket
import sys
import time
from pathlib import Path

from fleet.apps.run import Run, RunResult, write_metrics, write_plots
from fleet.apps.vehicles import ControllerLink, DirectVehicle, Row, RowNavigator
from fleet.autopilot.tables import ApMode
from fleet.config.scenario import Scenario, mavlink_sysids, route_ned
from fleet.config.serving import Nmea2000Settings
from fleet.loop import Callback, Part
from fleet.marine.network import bus_vessels
from fleet.outputs.record import WriteError
from fleet.schema import loopback_address
from fleet.traffic.ais import AisUdp
from links.bridge import Bridge
from links.mavlink import Endpoint, M, Mode, passphrase_key
from links.mission import Item
from links.tcp import TcpClients, bind, listener

TCP_BACKLOG = 4
TCP_OUTBOX_MAX = 1 << 20  # a TCP client that cannot keep up with this much is dropped
# What one socket may bring in one world step (at dt 0.02: 3,200 datagrams or 12.8 MB a
# second, far past any ground station); past it a UDP socket's datagrams are read and
# dropped, counted, up to DISCARD_PER_STEP, and then it is not read again until the next
# step (a TCP connection is not read: TCP holds its sender back).
STEP_DATAGRAMS = 64
STEP_BYTES = 256 << 10
DISCARD_PER_STEP = 1024
TLOG_FLUSH_S = 1.0  # wall seconds between the .tlogs' flushes to the disk
UDP_PEERS_MAX = 8  # the most recent ground stations a vessel's UDP stream also goes to
MODE_OF_AUTOPILOT = {ApMode.HOLD: Mode.HOLD, ApMode.ROUTE: Mode.AUTO, ApMode.FOLLOW: Mode.FOLLOW,
                     ApMode.COURSE: Mode.GUIDED}


class Transports:
    """The sockets of every vessel; `send(i, data)` reaches all of vessel i's peers."""

    def __init__(self, n: int, gcs: tuple[str, int], tcp_base_port: int, udp_base_port: int = 0):
        """Vessel i's UDP socket on udp_base_port + i (0: a port the system picks), its TCP
        server on tcp_base_port + 10 i (0: none). A port in use: links.tcp.PortInUse."""
        self.gcs = gcs
        self.sel = selectors.DefaultSelector()
        self.udp: list[socket.socket] = []
        self.listeners: list[socket.socket | None] = []
        self.clients = TcpClients(self.sel, TCP_OUTBOX_MAX)
        self.udp_peers: list[dict] = [{} for _ in range(n)]  # peer -> None, oldest first
        self.dropped = [0] * n  # datagrams past a step's budget, per vessel
        self.left: dict[socket.socket, list[int]] = {}  # this step's budget: datagrams, bytes
        self.muted: dict[socket.socket, tuple] = {}  # out of budget: its selector data
        try:
            for i in range(n):
                u = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                u.setblocking(False)
                self.udp.append(u)
                bind(u, ("127.0.0.1", udp_base_port + i if udp_base_port else 0), "UDP",
                     f"vessel {i}", "--udp-base-port N")
                self.sel.register(u, selectors.EVENT_READ, ("udp", i))
                server = None
                if tcp_base_port:
                    server = listener(("127.0.0.1", tcp_base_port + 10 * i), "TCP",
                                      f"vessel {i}", "--tcp-base-port N, or --no-tcp",
                                      TCP_BACKLOG)
                    self.sel.register(server, selectors.EVENT_READ, ("listen", i))
                self.listeners.append(server)
        except OSError:
            self.close()
            raise

    def send(self, i: int, data: bytes, conn=None) -> None:
        """data to vessel i's connection conn (("udp", peer) or ("tcp", socket)), or to all
        of them."""
        if conn is None:
            peers, clients = {self.gcs, *self.udp_peers[i]}, self.clients.of(i)
        elif conn[0] == "udp":
            peers, clients = {conn[1]}, []
        else:  # a TCP client, while it is connected
            peers, clients = set(), [conn[1]]
        for peer in peers:
            try:
                self.udp[i].sendto(data, peer)
            except OSError:  # nobody listening there (yet): a GCS comes and goes
                pass
        for c in clients:
            self.clients.send(c, data)

    def new_step(self) -> None:
        """Every socket's budget for the step to come, the muted ones heard again."""
        self.left.clear()
        for sock, data in self.muted.items():
            if sock.fileno() >= 0:  # not a TCP client let go meanwhile
                self.sel.register(sock, selectors.EVENT_READ, data)
        self.muted.clear()

    def _budget(self, sock: socket.socket) -> list[int]:
        return self.left.setdefault(sock, [STEP_DATAGRAMS, STEP_BYTES])

    def _mute(self, sock: socket.socket, data: tuple) -> None:
        self.sel.unregister(sock)
        self.muted[sock] = data

    def poll(self, timeout_s: float, deliver) -> None:
        """Wait at most timeout_s; deliver(i, conn, data) for what arrived, within each
        socket's budget for the step."""
        for key, _ in self.sel.select(max(timeout_s, 0.0)):
            kind, i = key.data[0], key.data[1]
            sock = key.fileobj
            if kind == "udp":
                self._read_udp(i, sock, key.data, deliver)
            elif kind == "listen":
                self.clients.accept(sock, i)
            else:
                left = self._budget(sock)
                data = self.clients.recv(sock, min(65536, left[1]))
                if data == b"":
                    deliver(i, ("tcp-closed", sock), b"")
                elif data is not None:
                    deliver(i, ("tcp", key.data[2]), data)
                    left[1] -= len(data)
                    if left[1] <= 0:
                        self._mute(sock, key.data)

    def _read_udp(self, i: int, sock: socket.socket, data_of_key: tuple, deliver) -> None:
        left = self._budget(sock)
        while left[0] > 0 and left[1] > 0:
            try:
                data, peer = sock.recvfrom(4096)
            except OSError:  # nothing more now (BlockingIOError), or refused
                return
            left[0] -= 1
            left[1] -= len(data)
            if peer != self.gcs:
                peers = self.udp_peers[i]
                peers.pop(peer, None)
                peers[peer] = None
                if len(peers) > UDP_PEERS_MAX:
                    del peers[next(iter(peers))]
            deliver(i, ("udp", peer), data)
        for _ in range(DISCARD_PER_STEP):  # past the budget: read, counted, dropped
            try:
                sock.recvfrom(4096)
            except OSError:
                return
            self.dropped[i] += 1
        self._mute(sock, data_of_key)

    def close(self) -> None:
        self.new_step()  # the muted ones back on the selector, to be let go with the rest
        self.clients.close()
        for s in self.udp + [x for x in self.listeners if x is not None]:
            try:
                self.sel.unregister(s)
            except (KeyError, ValueError):
                pass
            s.close()
        self.sel.close()


class Pace(Part):
    """The step's end waited for on the wall clock (speedup times real time), the ground
    stations' messages delivered as they arrive meanwhile."""

    name = "pace"

    def __init__(self, transports: Transports, deliver, dt: float, speedup: float):
        self.transports, self.deliver, self.dt, self.speedup = transports, deliver, dt, speedup
        self.wall0 = time.monotonic()

    def start(self, t: float) -> None:
        self.wall0 = time.monotonic() - t / self.speedup

    def step(self, t: float) -> None:
        due = self.wall0 + (t + self.dt) / self.speedup
        self.transports.new_step()
        while True:
            left = due - time.monotonic()
            self.transports.poll(left, self.deliver)
            if left <= 0:
                return


WARM_UP_S = 3.0  # simulated: polls answered, setNavs and copies sent, crumbs dropped


def warm_up(sc: Scenario) -> None:
    """A few seconds of the same fleet in memory (on the Python boards), so that numba has
    compiled or loaded the kernels the serve loop calls before the server says it is
    serving: an interrupt can only be taken between steps (fleet.apps.run), and one that came
    during a first compile would wait for it."""
    onboard = sc.links.onboard.model_copy(update={"firmware": "python"})
    quiet = sc.outputs.model_copy(update={"plots": False})
    # The marine network's kernels too, on a bus of its own and with no ports of its own.
    on_bus = bus_vessels(sc, sc.all_vessels())
    bus = Nmea2000Settings(channel="fleet-warm-up") if on_bus else None
    # no traffic: its kernels are the fleet's, and SUMO takes one simulation a process
    Run(sc.model_copy(update={"links": sc.links.model_copy(update={"onboard": onboard}),
                              "outputs": quiet, "nmea2000": bus, "nmea0183": None,
                              "traffic": None}),
        None, serving=True).execute(WARM_UP_S)


class Server:
    def __init__(self, sc: Scenario, out_dir: Path | None, speedup: float = 1.0,
                 gcs: str | None = None, web: tuple[str, int] | None = None,
                 foxglove: tuple[str, int] | None = None):
        """gcs: HOST:PORT in place of the scenario's mavlink.gcs; web: where the operator
        station serves its page (fleet.station.station; None: no station); foxglove: where the fleet
        is published on the Foxglove WebSocket protocol (fleet.station.foxglove; None: not)."""
        self.sc, self.speedup = sc, speedup
        self.sysids = mavlink_sysids(sc.all_vessels())
        if 0 in self.sysids:
            raise ValueError("fleet serve takes at most 254 vessels (MAVLink sysids 1..254)")
        index_of_sysid = {s: i for i, s in enumerate(self.sysids)}
        key = passphrase_key(sc.mavlink.signing_passphrase) \
            if sc.mavlink.signing_passphrase else None
        # The sockets first: a port in use ends the start before the run folder is written.
        self.transports = Transports(len(self.sysids), loopback_address(gcs or sc.mavlink.gcs),
                                     sc.mavlink.tcp_base_port, sc.mavlink.udp_base_port)
        try:
            self.run = Run(sc, out_dir, serving=True)
        except BaseException:
            self.transports.close()
            raise
        self.ais_udp = AisUdp(loopback_address(sc.ais.udp))
        self.run.ais_sinks.append(self.ais_udp.send)
        world, vessels, origin = self.run.world, self.run.vessels, sc.origin_frame()
        self.tlogs = []
        self.tlogs_flushed = time.monotonic()
        self.endpoints: list[Endpoint] = []
        try:
            for i, v in enumerate(vessels):
                vehicle = self._vehicle(i, v, world, origin, index_of_sysid)
                tlog = open(out_dir / f"{v.id}.tlog", "wb") if out_dir is not None else None
                if tlog is not None:
                    self.tlogs.append(tlog)
                ep = Endpoint(self.sysids[i], vehicle,
                              lambda data, conn, i=i: self.transports.send(i, data, conn),
                              vehicle.p, key, tlog)
                ep.on_problem = lambda kind, what, detail, vid=v.id: self._problem(
                    vid, kind, what, detail)
                self.endpoints.append(ep)
        except BaseException:
            self.close()
            raise
        self.station = self.foxglove = None
        try:
            if web is not None:
                from fleet.station.station import Station

                self.station = Station(self, web)
            if foxglove is not None:
                from fleet.station.foxglove import FoxgloveLive

                self.foxglove = FoxgloveLive(self, foxglove)
        except BaseException:
            self.close()
            raise
        marine = self.run.marine
        self.n0183 = marine.n0183 if marine is not None else None
        if self.n0183 is not None:
            self.n0183.on_steer = self._steer
        self._add_stages()

    def marine_banner(self) -> list[str]:
        """What the console says of the marine network (docs/marine.md)."""
        marine, out = self.run.marine, []
        if marine is not None and marine.bus is not None:
            b = marine.bus
            gateway = f", gateway udp {b.gateway_address[0]}:{b.gateway_address[1]}" \
                if b.gateway is not None else ""
            out.append(f"nmea2000: {len(b.nodes)} nodes on the {b.interface} bus "
                       f"{b.channel!r}{gateway}")
        if self.n0183 is not None:
            for i, (host, port) in zip(self.n0183.rows, self.n0183.addresses, strict=True):
                out.append(f"nmea0183: {self.run.ids[i]} -> tcp and udp {host}:{port}")
        out.append(f"ais: !AIVDM -> udp {self.ais_udp.address[0]}:{self.ais_udp.address[1]}")
        return out

    def _problem(self, vid: str, kind: str, what: str, detail: str) -> None:
        """A message refused or a handler's fault, the first of its kind: an event and a line
        on the console; the serve loop goes on."""
        self.run.events.emit(self.run.world.t, kind, vid, message=what, detail=detail)
        print(f"fleet serve: {vid}: {kind.removeprefix('mavlink_').replace('_', ' ')} "
              f"({what}): {detail}", file=sys.stderr, flush=True)

    def _steer(self, i: int, target) -> None:
        """A chart plotter's RMB: vessel i goes to the active leg's destination (GUIDED)."""
        ep = self.endpoints[i]
        if ep.vehicle.arrival == (target.lat_deg, target.lon_deg):
            return  # the same leg, said again
        ep.vehicle.goto(target.lat_deg, target.lon_deg)
        self.run.events.emit(self.run.world.t, "nmea0183_steer", self.run.ids[i],
                             waypoint=target.waypoint, lat=target.lat_deg, lon=target.lon_deg)

    def _vehicle(self, i, v, world, origin, index_of_sysid):
        lat, lon = origin.to_geodetic(world.eta[i:i + 1, 0], world.eta[i:i + 1, 1])
        home = (float(lat[0]), float(lon[0]))
        leader_sysid = 0
        follow = (-25.0, 0.0)
        if v.follow is not None:
            leader_sysid = self.sysids[[w.id for w in self.run.vessels].index(v.follow.leader)]
            a = math.radians(v.follow.angle_deg)
            follow = (v.follow.distance_m * math.cos(a), v.follow.distance_m * math.sin(a))
        rows = [Row(self.run.autopilot, i, world.eta, index_of_sysid)]
        net = self.run.networked
        bridged = net is not None and i in net.controlled_of
        if bridged:  # steered on what the controller received; the world's row judges
            ctl = net.controller
            ctl_rows = {s: net.row_of[k] for s, k in index_of_sysid.items() if k in net.row_of}
            rows.insert(0, Row(ctl.autopilot, net.row_of[i], ctl.eta, ctl_rows))
        h = v.autopilot.heading
        route = route_ned(v, origin)
        nav = RowNavigator(rows, origin, (h.reference_omega, h.reference_zeta), leader_sysid,
                           follow)
        mode = MODE_OF_AUTOPILOT[int(self.run.autopilot.mode[i])]
        if bridged:
            link = ControllerLink(net.controller, net.controlled_of[i],
                                  lambda i=i: self._radio(i), world)
            vehicle = Bridge(link, nav, home, nav.params(), mode)
        else:
            vehicle = DirectVehicle(self.run.loop.stage("autopilot"), i, nav, origin, home,
                                    nav.params(), mode)
        vehicle.on_event = lambda kind, vid=v.id, **fields: self.run.events.emit(
            self.run.world.t, kind, vid, **fields)
        if mode == Mode.HOLD:  # a vessel with no plan holds as MAVLink's HOLD does: circling
            vehicle.orbit(None, 0.0)
        if route is not None:  # the scenario's route is the mission (in AUTO: run from the start)
            lat_r, lon_r = origin.to_geodetic(route[:, 0], route[:, 1])
            vehicle.set_mission([Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0),
                                      *home)]
                                + [Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                        (0, 0, 0, 0), float(a), float(b))
                                   for a, b in zip(lat_r, lon_r, strict=True)])
        return vehicle

    def _radio(self, i: int):
        net = self.run.networked
        k = net.link_of.get(i)
        if k is None:
            return None
        rssi, snr = net.last_radio[k]  # nan before the first datagram, or without a model
        c = net.net.counters_of(k)
        return float(rssi), float(rssi - snr), c.lost, c.sent

    def _deliver(self, i: int, conn, data: bytes) -> None:
        ep = self.endpoints[i]
        if conn[0] == "tcp-closed":
            ep.forget(("tcp", conn[1]))
        else:
            ep.receive(conn, data, self.run.world.t)

    def _add_stages(self) -> None:
        """Serving's stages, after the run's own (fleet.loop.PIPELINE)."""
        loop = self.run.loop
        loop.add(Callback(self._tick, "mavlink"))
        for part, name in ((self.n0183, "nmea0183-in"), (self.station, "station"),
                           (self.foxglove, "foxglove")):
            if part is not None:
                loop.add(Callback(part.poll, name))
        loop.add(Pace(self.transports, self._deliver, self.sc.dt, self.speedup))

    def _tick(self, t: float) -> None:
        for ep in self.endpoints:
            ep.tick(t)
        if time.monotonic() - self.tlogs_flushed > TLOG_FLUSH_S:  # a kill loses little
            self.tlogs_flushed = time.monotonic()
            for f in self.tlogs:
                try:
                    f.flush()
                except OSError as exc:
                    raise WriteError(Path(f.name).name, exc) from None

    def serve(self, duration: float = math.inf) -> RunResult:
        previous = signal.signal(signal.SIGTERM, _interrupt)
        try:
            result = self.run.execute(duration)
        finally:
            signal.signal(signal.SIGTERM, previous)
            self.close()
        result.metrics["mavlink"] = [
            {"vessel": vid, "sysid": ep.sysid, **dataclasses.asdict(ep.counters),
             "datagrams_dropped": dropped}
            for vid, ep, dropped in zip(self.run.ids, self.endpoints, self.transports.dropped,
                                        strict=True)]
        if self.station is not None:
            result.metrics["station"] = self.station.metrics()
        write_metrics(result)
        return write_plots(self.sc, result)

    def close(self) -> None:
        self.transports.close()
        if getattr(self, "ais_udp", None) is not None:
            self.ais_udp.close()
        for extra in (getattr(self, "station", None), getattr(self, "foxglove", None)):
            if extra is not None:
                extra.close()
        for f in self.tlogs:
            f.close()
        if getattr(self, "run", None) is not None and self.run.marine is not None:
            self.run.marine.close()


def _interrupt(signum, frame):
    raise KeyboardInterrupt

