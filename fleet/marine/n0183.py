"""NMEA 0183 over IP for `fleet serve`: each vessel's own-ship sentences, a chart plotter's RMB in.

Vessel k (of those served: every vessel, or the one nmea0183.vessel names) has a TCP server on
HOST:PORT + k and sends the same sentences as UDP datagrams to HOST:PORT + k, every
interval_s: RMC, GGA, VTG (its GNSS), HDT and ROT (its AHRS) and RSA (its nozzle), all from
fleet.marine.instruments.
Lines from a TCP client are read as NMEA 0183: a bad one (framing, checksum, not ASCII, too
long) is counted and dropped, an event saying so at most once a second; an RMB (OpenCPN's
autopilot output) is handed to `on_steer(vessel_index, SteerTarget)` when nmea0183.steer is set.
"""

from __future__ import annotations

import datetime
import math
import selectors
import socket

import numpy as np

from fleet.config.scenario import Scenario, VesselConfig
from fleet.marine.drops import Drops
from fleet.marine.instruments import EPOCH, Reading, utc_of
from fleet.schema import loopback_address
from links import nmea0183 as n0183
from links.tcp import TcpClients, listener

OUTBOX_MAX = 1 << 16  # a client that cannot take this much is dropped
LINE_MAX = 256  # an inbound line longer than this is garbage


class Nmea0183Server:
    def __init__(self, sc: Scenario, vessels: list[VesselConfig], rows: list[int],
                 columns: list[int], emit):
        self.sc, self.rows, self.columns, self.emit = sc, rows, columns, emit
        s = sc.nmea0183
        self.interval_s, self.steer = s.interval_s, s.steer
        host, port = loopback_address(s.address)
        self.addresses = [(host, port + k) for k in range(len(rows))]
        self.on_steer = lambda i, target: None
        self.sel = selectors.DefaultSelector()
        self.listeners: list[socket.socket] = []
        self.clients = TcpClients(self.sel, OUTBOX_MAX)
        self.inbox: dict[socket.socket, bytearray] = {}  # each client's unfinished line
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            for k, address in enumerate(self.addresses):
                srv = listener(address, "NMEA 0183", f"vessel {vessels[rows[k]].id}",
                               "--nmea0183 HOST:PORT")
                self.listeners.append(srv)
                self.sel.register(srv, selectors.EVENT_READ, ("listen", k))
        except OSError:
            self.close()
            raise
        self.next_t = 0.0
        self.sentences = self.lines_in = 0
        self.dropped = Drops(emit, "nmea0183_sentence_dropped", rows[0])
        self.steered = 0

    def due(self, t: float) -> bool:
        return t + 1e-9 >= self.next_t

    def publish(self, t: float, r: np.ndarray) -> None:
        """r: the fleet.marine.instruments.Reading table."""
        self.next_t += self.interval_s
        days, secs = utc_of(self.sc, t)
        ddmmyy = (EPOCH + datetime.timedelta(days=days)).strftime("%d%m%y")
        columns = r[:, self.columns].T.tolist()
        for k, v in enumerate(columns):
            lat, lon, sog = v[Reading.LAT], v[Reading.LON], v[Reading.SOG]
            cog = math.degrees(v[Reading.COG])
            out = [n0183.rmc(secs, ddmmyy, lat, lon, sog, cog),
                   n0183.gga(secs, lat, lon, int(v[Reading.SATELLITES]), v[Reading.HDOP]),
                   n0183.vtg(sog, cog), n0183.hdt(math.degrees(v[Reading.HEADING])),
                   n0183.rot(math.degrees(v[Reading.RATE]) * 60.0),
                   n0183.rsa(math.degrees(v[Reading.RUDDER]))]
            data = ("\r\n".join(out) + "\r\n").encode("ascii")
            self.sentences += len(out)
            try:
                self.udp.sendto(data, self.addresses[k])
            except OSError:
                pass
            for c in self.clients.of(k):
                self.clients.send(c, data)

    def poll(self, t: float) -> None:
        """New clients taken, what they sent read; never waits."""
        for key, _ in self.sel.select(0):
            kind, k = key.data[0], key.data[1]
            if kind == "listen":
                c = self.clients.accept(key.fileobj, k)
                if c is not None:
                    self.inbox[c] = bytearray()
                continue
            sock = key.fileobj
            data = self.clients.recv(sock)
            if not data:
                if data == b"":  # gone
                    del self.inbox[sock]
                continue
            inbox = self.inbox[sock]
            inbox += data
            *lines, rest = inbox.split(b"\n")
            inbox[:] = rest
            if len(inbox) > LINE_MAX:
                self.dropped.count(t, "line too long")
                inbox.clear()
            for line in lines:
                self._line(k, line, t)

    def _line(self, k: int, raw: bytes, t: float) -> None:
        self.lines_in += 1
        try:
            _, kind, fields = n0183.parse(raw.decode("ascii"))
            if kind == "RMB" and self.steer:
                target = n0183.steer_target(fields)
                if target is not None:
                    self.steered += 1
                    self.on_steer(self.rows[k], target)
        except UnicodeDecodeError:
            self.dropped.count(t, "not ASCII")
        except n0183.NmeaError as exc:
            self.dropped.count(t, str(exc))

    def metrics(self) -> dict:
        return {"sentences_sent": self.sentences, "lines_received": self.lines_in,
                "lines_dropped": self.dropped.total, "dropped_by_reason": self.dropped.by_reason,
                "rmb_steered": self.steered}

    def close(self) -> None:
        self.clients.close()
        for srv in self.listeners:
            try:
                self.sel.unregister(srv)
            except (KeyError, ValueError):
                pass
            srv.close()
        self.udp.close()
        self.sel.close()
