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

import math
import selectors
import socket
from dataclasses import dataclass

import numpy as np
from numba import njit

from links.arduino import MAX_REPLY
from links.compiled import leaf
from links.radio import RadioLinks, transmit_one

WIRED_LATENCY_S = 0.0002  # Ethernet hop and the router's switching
MAX_PAYLOAD = MAX_REPLY  # bytes a queued datagram can hold; longer ones are cut (counted)

# The queue's tables, in the order of SimNetwork.tables.
(Q_TIME, Q_INT, Q_PAYLOAD, Q_HEAP, Q_FREE, Q_COUNT, NODE_LINK, LINK_COUNT, LINK_RADIO,
 LOG, LINK_ENDS, POSE, VELOCITY, Q_HEAP_KEY) = range(14)
SENT_T, DELIVER_T = range(2)  # Q_TIME columns
SEQ, SRC, DST, LENGTH = range(4)  # Q_INT columns
HEAP_SIZE, FREE_TOP, NEXT_SEQ, LOG_SIZE, TRUNCATED, SEND_FAILED = range(6)  # Q_COUNT entries
SENT, DELIVERED, LOST = range(3)  # LINK_COUNT rows
LAST_RSSI, LAST_SNR = range(2)  # LINK_RADIO rows
# LOG columns: one row per Wi-Fi datagram.
(LOG_T, LOG_LINK, LOG_DISTANCE, LOG_RSSI, LOG_SNR, LOG_DELIVERED, LOG_LATENCY,
 LOG_ATTEMPTS) = range(8)
LOG_FIELDS = 8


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


# -- compiled ---------------------------------------------------------------------------------
# The heap keeps each entry's key (delivery time, send number) beside its slot: the sifts
# compare scalars, not rows of other tables through a helper (numba counts references to the
# arrays a helper is handed, atomically, at every call).
@njit(cache=True)
def _before(t_a, seq_a, t_b, seq_b):
    return t_a < t_b or (t_a == t_b and seq_a < seq_b)


@njit(cache=True, inline="always")
def _enqueue(net, deliver_t, sent_t, src, dst, buf, n):
    """Queue a datagram for delivery at deliver_t; False when the queue is full."""
    qt, qi, qp, heap, key, free, count = (net[Q_TIME], net[Q_INT], net[Q_PAYLOAD],
                                          net[Q_HEAP], net[Q_HEAP_KEY], net[Q_FREE],
                                          net[Q_COUNT])
    if count[FREE_TOP] == 0:
        count[SEND_FAILED] += 1
        return False
    count[FREE_TOP] -= 1
    slot = free[count[FREE_TOP]]
    qt[slot, SENT_T], qt[slot, DELIVER_T] = sent_t, deliver_t
    if n > qp.shape[1]:
        count[TRUNCATED] += 1
        n = qp.shape[1]
    seq = count[NEXT_SEQ]
    qi[slot, SEQ], qi[slot, SRC], qi[slot, DST], qi[slot, LENGTH] = seq, src, dst, n
    count[NEXT_SEQ] += 1
    for b in range(n):  # byte by byte: a slice assignment may copy its source
        qp[slot, b] = buf[b]
    j = count[HEAP_SIZE]
    count[HEAP_SIZE] += 1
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
    link = net[NODE_LINK][src]
    if link < 0:
        link = net[NODE_LINK][dst]
    if link < 0:
        return _enqueue(net, t + WIRED_LATENCY_S, t, src, dst, buf, n)
    a, b = net[LINK_ENDS][0, link], net[LINK_ENDS][1, link]
    d = math.hypot(net[POSE][a, 0] - net[POSE][b, 0], net[POSE][a, 1] - net[POSE][b, 1])
    v = math.hypot(net[VELOCITY][a, 0] - net[VELOCITY][b, 0],
                   net[VELOCITY][a, 1] - net[VELOCITY][b, 1])
    ok, latency, attempts, rssi, snr = transmit_one(radio, link, t, d, v, n, False)
    row = net[Q_COUNT][LOG_SIZE]
    if ok < 0 or row >= net[LOG].shape[0]:
        net[Q_COUNT][SEND_FAILED] += 1
        return False
    net[LINK_COUNT][SENT, link] += 1
    net[LINK_COUNT][DELIVERED if ok else LOST, link] += 1
    net[LINK_RADIO][LAST_RSSI, link], net[LINK_RADIO][LAST_SNR, link] = rssi, snr
    net[Q_COUNT][LOG_SIZE] += 1
    net[LOG][row, LOG_T], net[LOG][row, LOG_LINK], net[LOG][row, LOG_DISTANCE] = t, link, d
    net[LOG][row, LOG_RSSI], net[LOG][row, LOG_SNR], net[LOG][row, LOG_DELIVERED] = (
        rssi, snr, ok)
    net[LOG][row, LOG_LATENCY], net[LOG][row, LOG_ATTEMPTS] = latency, attempts
    if not ok:
        return True
    return _enqueue(net, t + 2 * WIRED_LATENCY_S + latency, t, src, dst, buf, n)


@leaf
def net_pop(net, t):
    """The slot of the earliest datagram delivered by t, out of the queue, or -1. The caller
    reads it (Q_INT, Q_PAYLOAD) and then returns the slot with net_release."""
    heap, key, count = net[Q_HEAP], net[Q_HEAP_KEY], net[Q_COUNT]
    size = count[HEAP_SIZE]
    if size == 0 or key[0, 0] > t:
        return -1
    top = heap[0]
    size -= 1
    count[HEAP_SIZE] = size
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
    count = net[Q_COUNT]
    net[Q_FREE][count[FREE_TOP]] = slot
    count[FREE_TOP] += 1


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
        self._tables = [
            np.zeros((0, 2)), np.zeros((0, 4), dtype=np.int64),
            np.zeros((0, MAX_PAYLOAD), dtype=np.uint8), np.zeros(0, dtype=np.int64),
            np.zeros(0, dtype=np.int64), np.zeros(6, dtype=np.int64),
            np.array([n.wifi_link for n in nodes], dtype=np.int64),
            np.zeros((3, links), dtype=np.int64), np.full((2, links), np.nan),
            np.zeros((0, LOG_FIELDS)), np.asarray(link_ends, dtype=np.int64).reshape(2, links),
            pose, velocity, np.zeros((0, 2))]
        self.reserve(capacity, capacity)

    @property
    def tables(self) -> tuple:
        return tuple(self._tables)

    def reserve(self, in_flight: int, records: int) -> None:
        """Room for in_flight more queued datagrams and `records` more Wi-Fi records."""
        t = self._tables
        count = t[Q_COUNT]
        if count[FREE_TOP] < in_flight:
            old = t[Q_TIME].shape[0]
            new = max(2 * old, old + in_flight - count[FREE_TOP])
            t[Q_TIME] = np.concatenate([t[Q_TIME], np.zeros((new - old, 2))])
            t[Q_INT] = np.concatenate([t[Q_INT], np.zeros((new - old, 4), dtype=np.int64)])
            t[Q_PAYLOAD] = np.concatenate([t[Q_PAYLOAD],
                                           np.zeros((new - old, MAX_PAYLOAD), dtype=np.uint8)])
            t[Q_HEAP] = np.concatenate([t[Q_HEAP], np.zeros(new - old, dtype=np.int64)])
            t[Q_HEAP_KEY] = np.concatenate([t[Q_HEAP_KEY], np.zeros((new - old, 2))])
            free = np.concatenate([t[Q_FREE][:count[FREE_TOP]],
                                   np.arange(old, new, dtype=np.int64),
                                   np.zeros(old - count[FREE_TOP], dtype=np.int64)])
            t[Q_FREE] = free
            count[FREE_TOP] += new - old
        if t[LOG].shape[0] - count[LOG_SIZE] < records:
            grown = np.zeros((max(2 * t[LOG].shape[0], count[LOG_SIZE] + records), LOG_FIELDS))
            grown[:count[LOG_SIZE]] = t[LOG][:count[LOG_SIZE]]
            t[LOG] = grown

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
            seq, src, dst, n = tables[Q_INT][slot].tolist()
            out.append(Datagram(float(tables[Q_TIME][slot, DELIVER_T]), seq,
                                self.node_names[src], self.node_names[dst],
                                tables[Q_PAYLOAD][slot, :n].tobytes(),
                                float(tables[Q_TIME][slot, SENT_T])))
            net_release(tables, slot)
        return out

    @property
    def counters(self) -> list[LinkCounters]:
        c = self._tables[LINK_COUNT]
        return [LinkCounters(int(a), int(b), int(x)) for a, b, x in c.T.tolist()]

    def take_log(self) -> np.ndarray:
        """The Wi-Fi records (LOG_* columns) since the last call."""
        count = self._tables[Q_COUNT]
        out = self._tables[LOG][:count[LOG_SIZE]].copy()
        count[LOG_SIZE] = 0
        return out

    def check(self) -> None:
        """Raise if a send found its tables full since the start."""
        if self._tables[Q_COUNT][SEND_FAILED]:
            raise RuntimeError("network tables full: reserve() was not called for a step")

    @property
    def truncated(self) -> int:
        """Datagrams longer than MAX_PAYLOAD, queued cut."""
        return int(self._tables[Q_COUNT][TRUNCATED])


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
