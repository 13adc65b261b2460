"""Datagram delivery between the nodes of the thesis's network (chapter 5).

Nodes are the boats' Arduinos, the controller host and the router on the ego boat, each with
an (address, port). A datagram from one node to another crosses the hops of its route: wired
hops (the ego boat's Ethernet: lossless, WIRED_LATENCY_S) and at most one Wi-Fi hop between a
boat and the router, decided by links.radio. Two implementations of one interface:

- `SimNetwork`: in simulated time. `send` decides the datagram's fate at once and queues it
  with its delivery time; `due(t)` hands out what has arrived by t, in delivery order (ties in
  send order). The queue, the decision and the per-link records are compiled functions over
  tables (`net_send`, `net_pop`), which the networked loop calls from its compiled exchange.
- `UdpNetwork`: real UDP sockets on 127.0.0.1 for serving in real time; every node is a bound
  socket and `due()` returns what the sockets have received.
"""

from __future__ import annotations

import selectors
import socket
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from links.arduino import MAX_REPLY
from links.compiled import hypot, leaf
from links.radio import RadioLinks, transmit_one
from links.table import Fields

WIRED_LATENCY_S = 0.0002  # Ethernet hop and the router's switching
MAX_PAYLOAD = MAX_REPLY  # bytes a queued datagram can hold; longer ones are cut (counted)

class QueueTime(Fields):
    """Columns of a queued datagram's times (a row per queue slot)."""

    SENT_T = "s", "when it was sent"
    DELIVER_T = "s", "when it arrives"


class QueueInt(Fields):
    """Columns of a queued datagram's integers (a row per queue slot)."""

    SEQ = "-", "send number: ties in delivery time go in send order"
    SRC = "-", "sending node"
    DST = "-", "receiving node"
    LENGTH = "bytes", "payload length"


class NetCount(Fields):
    """The queue's counters (one column)."""

    HEAP_SIZE = "-", "datagrams queued"
    FREE_TOP = "-", "free slots"
    NEXT_SEQ = "-", "the next send number"
    LOG_SIZE = "-", "Wi-Fi records since the last take_log"
    TRUNCATED = "datagrams", "queued cut to MAX_PAYLOAD (on a Wi-Fi link: counted there too)"
    SEND_FAILED = "datagrams", "refused for full tables (a bug, see net_send)"


class LinkCount(Fields):
    """Datagrams per Wi-Fi link (one column per link)."""

    SENT = "datagrams", "sent on the link"
    DELIVERED = "datagrams", "delivered"
    LOST = "datagrams", "lost"
    TRUNCATED = "datagrams", "delivered cut to MAX_PAYLOAD"


class LinkRadio(Fields):
    """The last datagram's radio figures per link (NaN before one)."""

    LAST_RSSI = "dBm", "received power"
    LAST_SNR = "dB", "signal to noise"


class LogField(Fields):
    """Columns of the Wi-Fi record: one row per datagram on a Wi-Fi hop."""

    T = "s", "when it was sent"
    LINK = "-", "the link"
    DISTANCE = "m", "between the link's ends"
    RSSI = "dBm", "received power of the first attempt"
    SNR = "dB", "SNR of the first attempt"
    DELIVERED = "0/1", "it arrived"
    LATENCY = "s", "one-way latency (where delivered)"
    ATTEMPTS = "-", "802.11 attempts made"


class NetTables(NamedTuple):
    """What the compiled network functions take (SimNetwork.tables)."""

    q_time: np.ndarray  # (slots, QueueTime)
    q_int: np.ndarray  # (slots, QueueInt)
    q_payload: np.ndarray  # (slots, MAX_PAYLOAD) uint8
    heap: np.ndarray  # (slots,): queued slots, a binary heap on (delivery time, send number)
    heap_key: np.ndarray  # (slots, 2): each heap entry's (delivery time, send number)
    free: np.ndarray  # (slots,): a stack of free slots
    count: np.ndarray  # NetCount
    node_link: np.ndarray  # per node: its Wi-Fi link, -1: wired
    link_count: np.ndarray  # LinkCount
    link_radio: np.ndarray  # LinkRadio
    log: np.ndarray  # (records, LogField)
    link_ends: np.ndarray  # (2, links): the vessels at each link's ends
    pose: np.ndarray  # (vessels, >= 2): north, east (the world's, updated in place)
    velocity: np.ndarray  # (vessels, 2): NED m/s (the world's)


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


@dataclass
class LinkCounters:
    sent: int = 0
    delivered: int = 0
    lost: int = 0
    truncated: int = 0


# -- compiled ---------------------------------------------------------------------------------
# The heap keeps each entry's key (delivery time, send number) beside its slot: the sifts
# compare scalars, not rows of other tables through a helper (links.compiled: reference
# counting).
@njit(cache=True)
def _before(t_a, seq_a, t_b, seq_b):
    return t_a < t_b or (t_a == t_b and seq_a < seq_b)


@njit(cache=True, inline="always")
def _enqueue(net, deliver_t, sent_t, src, dst, buf, n, link):
    """Queue a datagram (over Wi-Fi link `link`, -1: wired) for delivery at deliver_t; False
    when the queue is full."""
    qt, qi, qp, heap, key, free, count = (net.q_time, net.q_int, net.q_payload,
                                          net.heap, net.heap_key, net.free,
                                          net.count)
    if count[NetCount.FREE_TOP] == 0:
        count[NetCount.SEND_FAILED] += 1
        return False
    count[NetCount.FREE_TOP] -= 1
    slot = free[count[NetCount.FREE_TOP]]
    qt[slot, QueueTime.SENT_T], qt[slot, QueueTime.DELIVER_T] = sent_t, deliver_t
    if n > qp.shape[1]:
        count[NetCount.TRUNCATED] += 1
        if link >= 0:
            net.link_count[LinkCount.TRUNCATED, link] += 1
        n = qp.shape[1]
    seq = count[NetCount.NEXT_SEQ]
    qi[slot, QueueInt.SEQ], qi[slot, QueueInt.SRC] = seq, src
    qi[slot, QueueInt.DST], qi[slot, QueueInt.LENGTH] = dst, n
    count[NetCount.NEXT_SEQ] += 1
    for b in range(n):  # byte by byte: a slice assignment may copy its source
        qp[slot, b] = buf[b]
    j = count[NetCount.HEAP_SIZE]
    count[NetCount.HEAP_SIZE] += 1
    while j > 0:  # sift up: parents later than the new entry move down
        parent = (j - 1) // 2
        if not _before(deliver_t, seq, key[parent, 0], key[parent, 1]):
            break
        heap[j], key[j, 0], key[j, 1] = heap[parent], key[parent, 0], key[parent, 1]
        j = parent
    heap[j], key[j, 0], key[j, 1] = slot, deliver_t, seq
    return True


@leaf
def net_send(net, radio, t, src, dst, buf, n):
    """Send buf[:n] from node src to node dst at t: the Wi-Fi hop (if any) decided and
    recorded, the datagram queued with its delivery time. False (and counted in SEND_FAILED)
    when a table is full or the link's draws ran out: the caller reserves room for a step's
    traffic (SimNetwork.reserve, RadioLinks.refill), so this is a bug, not a loss."""
    link = net.node_link[src]
    if link < 0:
        link = net.node_link[dst]
    if link < 0:
        return _enqueue(net, t + WIRED_LATENCY_S, t, src, dst, buf, n, -1)
    a, b = net.link_ends[0, link], net.link_ends[1, link]
    d = hypot(net.pose[a, 0] - net.pose[b, 0], net.pose[a, 1] - net.pose[b, 1])
    v = hypot(net.velocity[a, 0] - net.velocity[b, 0],
                   net.velocity[a, 1] - net.velocity[b, 1])
    ok, latency, attempts, rssi, snr = transmit_one(radio, link, t, d, v, n)
    row = net.count[NetCount.LOG_SIZE]
    if ok < 0 or row >= net.log.shape[0]:
        net.count[NetCount.SEND_FAILED] += 1
        return False
    net.link_count[LinkCount.SENT, link] += 1
    net.link_count[LinkCount.DELIVERED if ok else LinkCount.LOST, link] += 1
    net.link_radio[LinkRadio.LAST_RSSI, link], net.link_radio[LinkRadio.LAST_SNR, link] = rssi, snr
    net.count[NetCount.LOG_SIZE] += 1
    net.log[row, LogField.T], net.log[row, LogField.LINK], net.log[row,
                                                                   LogField.DISTANCE] = t, link, d
    net.log[row, LogField.RSSI], net.log[row, LogField.SNR], net.log[row, LogField.DELIVERED] = (
        rssi, snr, ok)
    net.log[row, LogField.LATENCY], net.log[row, LogField.ATTEMPTS] = latency, attempts
    if not ok:
        return True
    return _enqueue(net, t + 2 * WIRED_LATENCY_S + latency, t, src, dst, buf, n, link)


@leaf
def net_pop(net, t):
    """The slot of the earliest datagram delivered by t, out of the queue, or -1. The caller
    reads it (q_int, q_payload) and then returns the slot with net_release."""
    heap, key, count = net.heap, net.heap_key, net.count
    size = count[NetCount.HEAP_SIZE]
    if size == 0 or key[0, 0] > t:
        return -1
    top = heap[0]
    size -= 1
    count[NetCount.HEAP_SIZE] = size
    last, last_t, last_seq = heap[size], key[size, 0], key[size, 1]
    j = 0
    while True:  # sift down: the last entry sinks from the root to its place
        child = 2 * j + 1
        if child >= size:
            break
        if child + 1 < size and _before(key[child + 1, 0], key[child + 1, 1], key[child, 0],
                                        key[child, 1]):
            child += 1
        if not _before(key[child, 0], key[child, 1], last_t, last_seq):
            break
        heap[j], key[j, 0], key[j, 1] = heap[child], key[child, 0], key[child, 1]
        j = child
    heap[j], key[j, 0], key[j, 1] = last, last_t, last_seq
    return top


@leaf
def net_release(net, slot):
    count = net.count
    net.free[count[NetCount.FREE_TOP]] = slot
    count[NetCount.FREE_TOP] += 1


class SimNetwork:
    """Delivery in simulated time. Wi-Fi link k joins vessels link_ends[:, k]; their
    distance and relative speed at the time of sending come from `pose` (N, >= 2: north,
    east) and `velocity` (N, 2: NED m/s), arrays the world updates in place."""

    def __init__(self, nodes: list[Node], radio: RadioLinks | None, link_ends: np.ndarray,
                 pose: np.ndarray, velocity: np.ndarray, capacity: int = 256):
        self.node_names = [n.name for n in nodes]
        self.index = {n.name: k for k, n in enumerate(nodes)}
        self.radio = radio or RadioLinks([], [])
        links = self.radio.n
        self.tables = NetTables(
            q_time=np.zeros((0, len(QueueTime))),
            q_int=np.zeros((0, len(QueueInt)), dtype=np.int64),
            q_payload=np.zeros((0, MAX_PAYLOAD), dtype=np.uint8),
            heap=np.zeros(0, dtype=np.int64), heap_key=np.zeros((0, 2)),
            free=np.zeros(0, dtype=np.int64), count=np.zeros(len(NetCount), dtype=np.int64),
            node_link=np.array([n.wifi_link for n in nodes], dtype=np.int64),
            link_count=LinkCount.zeros(links, dtype=np.int64),
            link_radio=np.full((len(LinkRadio), links), np.nan),
            log=np.zeros((0, len(LogField))),
            link_ends=np.asarray(link_ends, dtype=np.int64).reshape(2, links),
            pose=pose, velocity=velocity)
        self.reserve(capacity, capacity)

    def reserve(self, in_flight: int, records: int) -> None:
        """Room for in_flight more queued datagrams and `records` more Wi-Fi records (the
        tables grow into new arrays: take `tables` again after a call)."""
        t = self.tables
        count = t.count
        grown = {}
        if count[NetCount.FREE_TOP] < in_flight:
            old = t.q_time.shape[0]
            new = max(2 * old, old + in_flight - count[NetCount.FREE_TOP])
            for name in ("q_time", "q_int", "q_payload", "heap", "heap_key"):
                a = getattr(t, name)
                grown[name] = np.concatenate([a, np.zeros((new - old, *a.shape[1:]), a.dtype)])
            grown["free"] = np.concatenate([t.free[:count[NetCount.FREE_TOP]],
                                            np.arange(old, new, dtype=np.int64),
                                            np.zeros(old - count[NetCount.FREE_TOP],
                                                     dtype=np.int64)])
            count[NetCount.FREE_TOP] += new - old
        size = count[NetCount.LOG_SIZE]
        if t.log.shape[0] - size < records:
            log = np.zeros((max(2 * t.log.shape[0], size + records), len(LogField)))
            log[:size] = t.log[:size]
            grown["log"] = log
        if grown:
            self.tables = t._replace(**grown)

    def send(self, t: float, src: str, dst: str, payload: bytes) -> None:
        """Decide a datagram sent at t and queue it."""
        self.reserve(1, 1)
        self.radio.refill()
        net_send(self.tables, self.radio.tables, t, self.index[src], self.index[dst],
                 np.frombuffer(payload, dtype=np.uint8), len(payload))
        self.check()

    def flush(self, t: float) -> None:
        """Nothing left to decide: send() decides at once (as UdpNetwork's kernel does)."""

    def due(self, t: float) -> list[Datagram]:
        out = []
        tables = self.tables
        while (slot := net_pop(tables, t)) >= 0:
            seq, src, dst, n = tables.q_int[slot].tolist()
            out.append(Datagram(float(tables.q_time[slot, QueueTime.DELIVER_T]), seq,
                                self.node_names[src], self.node_names[dst],
                                tables.q_payload[slot, :n].tobytes(),
                                float(tables.q_time[slot, QueueTime.SENT_T])))
            net_release(tables, slot)
        return out

    @property
    def counters(self) -> list[LinkCounters]:
        return [self.counters_of(k) for k in range(self.tables.link_count.shape[1])]

    def counters_of(self, link: int) -> LinkCounters:
        """One link's counters (fleet serve asks for each vessel's, every stream)."""
        return LinkCounters(*self.tables.link_count[:, link].tolist())

    def take_log(self) -> np.ndarray:
        """The Wi-Fi records (LogField columns) since the last call."""
        count = self.tables.count
        out = self.tables.log[:count[NetCount.LOG_SIZE]].copy()
        count[NetCount.LOG_SIZE] = 0
        return out

    def check(self) -> None:
        """Raise if a send found its tables full since the start."""
        if self.tables.count[NetCount.SEND_FAILED]:
            raise RuntimeError("network tables full: reserve() was not called for a step")

    @property
    def truncated(self) -> int:
        """Datagrams longer than MAX_PAYLOAD, queued cut."""
        return int(self.tables.count[NetCount.TRUNCATED])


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
