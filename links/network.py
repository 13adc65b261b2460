"""Datagram delivery between the nodes of the thesis's network (chapter 5).

Nodes are the boats' Arduinos, the controller host and the router on the ego boat, each with
an (address, port). A datagram from one node to another crosses the hops of its route: wired
hops (the ego boat's Ethernet: lossless, WIRED_LATENCY_S) and at most one Wi-Fi hop between a
boat and the router, decided by links.radio. Two implementations of one interface:

- `SimNetwork`: in simulated time. `send` decides the datagram's fate at once and queues it
  with its delivery time; `due(t)` hands out what has arrived by t, in delivery order.
- `UdpNetwork`: real UDP sockets on 127.0.0.1 for serving in real time; every node is a bound
  socket and `due()` returns what the sockets have received.
"""

from __future__ import annotations

import heapq
import selectors
import socket
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from links.radio import Delivery, RadioLinks

WIRED_LATENCY_S = 0.0002  # Ethernet hop and the router's switching


@dataclass(frozen=True)
class Node:
    name: str
    address: str
    port: int
    wifi_link: int = -1  # index into the RadioLinks of this node's Wi-Fi hop to the router


@dataclass
class Datagram:
    deliver_t: float
    seq: int  # ties broken by send order: deterministic
    src: str
    dst: str
    payload: bytes
    sent_t: float = 0.0


class LinkRecord(NamedTuple):
    """One Wi-Fi datagram as the radio decided it."""

    t: float
    link: int
    distance_m: float
    rssi_dbm: float
    snr_db: float
    delivered: bool
    latency_s: float
    attempts: int


@dataclass
class LinkCounters:
    sent: int = 0
    delivered: int = 0
    lost: int = 0


class SimNetwork:
    """Delivery in simulated time. geometry(links) must give (distance m, relative speed m/s)
    arrays of the Wi-Fi links' two ends at the time of sending."""

    def __init__(self, nodes: list[Node], radio: RadioLinks | None, geometry):
        self.nodes = {n.name: n for n in nodes}
        self.radio = radio
        self.geometry = geometry
        self.queue: list[tuple[float, int, Datagram]] = []  # a heap on (deliver_t, seq)
        self.seq = 0
        self.counters = [LinkCounters() for _ in range(radio.n if radio else 0)]
        self.log: list[LinkRecord] = []
        self._pending: dict[int, list[tuple]] = {}

    def send(self, t: float, src: str, dst: str, payload: bytes) -> None:
        """Queue a datagram sent at t; its fate is decided when `flush(t)` runs."""
        a, b = self.nodes[src], self.nodes[dst]
        link = a.wifi_link if a.wifi_link >= 0 else b.wifi_link
        self._pending.setdefault(link, []).append((t, src, dst, payload))

    def flush(self, t: float) -> None:
        """Decide every datagram sent since the last flush: all Wi-Fi links at once."""
        pending, self._pending = self._pending, {}
        wired = pending.pop(-1, [])
        for sent_t, src, dst, payload in wired:
            self._enqueue(sent_t + WIRED_LATENCY_S, sent_t, src, dst, payload)
        rounds = max((len(v) for v in pending.values()), default=0)
        for r in range(rounds):  # one datagram per link per radio call
            batch = [(k, v[r]) for k, v in sorted(pending.items()) if r < len(v)]
            links = np.array([k for k, _ in batch])
            dist, speed = self.geometry(links)
            sizes = [len(item[3]) for _, item in batch]
            sent = min(item[0] for _, item in batch)
            out: Delivery = self.radio.transmit(links, sent, dist, speed, sizes)
            for j, (k, (sent_t, src, dst, payload)) in enumerate(batch):
                c = self.counters[k]
                c.sent += 1
                ok = bool(out.delivered[j])
                c.delivered += ok
                c.lost += not ok
                self.log.append(LinkRecord(sent_t, int(k), float(dist[j]),
                                           float(out.rssi_dbm[j]), float(out.snr_db[j]), ok,
                                           float(out.latency_s[j]), int(out.attempts[j])))
                if ok:
                    self._enqueue(sent_t + 2 * WIRED_LATENCY_S + float(out.latency_s[j]),
                                  sent_t, src, dst, payload)

    def _enqueue(self, deliver_t, sent_t, src, dst, payload) -> None:
        d = Datagram(deliver_t, self.seq, src, dst, payload, sent_t)
        heapq.heappush(self.queue, (deliver_t, self.seq, d))
        self.seq += 1

    def due(self, t: float) -> list[Datagram]:
        out = []
        while self.queue and self.queue[0][0] <= t:
            out.append(heapq.heappop(self.queue)[2])
        return out


class UdpNetwork:
    """The same interface over real UDP sockets on 127.0.0.1 (one bound socket per node)."""

    def __init__(self, nodes: list[Node]):
        self.nodes = {n.name: n for n in nodes}
        self.by_port = {n.port: n.name for n in nodes}
        self.sel = selectors.DefaultSelector()
        self.socks: dict[str, socket.socket] = {}
        for n in nodes:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setblocking(False)
            s.bind(("127.0.0.1", n.port))
            self.socks[n.name] = s
            self.sel.register(s, selectors.EVENT_READ, n.name)
        self.seq = 0

    def send(self, t: float, src: str, dst: str, payload: bytes) -> None:
        self.socks[src].sendto(payload, ("127.0.0.1", self.nodes[dst].port))

    def flush(self, t: float) -> None:
        """Nothing to decide: the kernel delivers."""

    def due(self, t: float, timeout_s: float = 0.0) -> list[Datagram]:
        out = []
        for key, _ in self.sel.select(timeout_s):
            sock, dst = key.fileobj, key.data
            while True:
                try:
                    payload, (_, port) = sock.recvfrom(2048)
                except BlockingIOError:
                    break
                out.append(Datagram(t, self.seq, self.by_port.get(port, f"?:{port}"), dst,
                                    payload, t))
                self.seq += 1
        return out

    def close(self) -> None:
        for s in self.socks.values():
            self.sel.unregister(s)
            s.close()
        self.sel.close()
