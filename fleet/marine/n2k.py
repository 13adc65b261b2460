"""The vessels as nodes on an NMEA 2000 bus (python-can), each with its own claimed address.

Every TICK_S of the run's time the nodes send the PGNs that are due (links.nmea2000's
INTERVAL_S, canboat's defaults; attitude only from a 6-DOF vessel), once their claim's
250 ms are over: every node's frames of the tick are written by one compiled pass
(`_encode`, with links.nmea2000's writers). The bus's frames from other nodes are read:
address claims (the procedure of links.nmea2000.AddressClaim) and ISO requests (address
claim, product information, a NAK for anything else addressed to a node). A frame that is
not NMEA 2000 (an 11-bit id, a request that is not 3 bytes) is counted and dropped; an event
says so at most once a second.

Outputs: can.log (candump -L lines: `(seconds) channel ID#DATA T|R`, the run's clock from
midnight UTC of its date; can-utils' canplayer and python-can's LogReader read it) when
asked, and a gateway: the same frames as Yacht Devices RAW lines in UDP datagrams, as a
YDWG-02 sends them.
"""

from __future__ import annotations

import calendar
import math
import socket
import zlib
from pathlib import Path

import can
import numpy as np
from can.interfaces.virtual import VirtualBus
from numba import njit

from fleet.config.scenario import Scenario, VesselConfig
from fleet.config.serving import Nmea2000Settings
from fleet.marine.drops import Drops
from fleet.marine.instruments import Reading, utc_of
from fleet.outputs.record import WriteError
from fleet.schema import loopback_address
from links import nmea2000 as n2k

TICK_S = 0.05
CLAIM_WAIT_S = 0.25  # a node sends nothing else for this long after its claim
DATAGRAM_MAX = 1400
DEFAULT_CHANNEL = {"virtual": "fleet", "udp_multicast": "239.74.163.2", "socketcan": "can0"}
PERIODIC = (n2k.PGN_POSITION_RAPID, n2k.PGN_COG_SOG_RAPID, n2k.PGN_HEADING,
            n2k.PGN_RATE_OF_TURN, n2k.PGN_ENGINE_RAPID, n2k.PGN_RUDDER, n2k.PGN_GNSS_POSITION,
            n2k.PGN_ATTITUDE, n2k.PGN_SYSTEM_TIME)
EVERY_TICKS = {pgn: round(n2k.INTERVAL_S[pgn] / TICK_S) for pgn in PERIODIC}


class MarineError(ValueError):
    """The marine network cannot be set up (a bus that will not open): the run never
    starts."""


def channel_of(s: Nmea2000Settings) -> str:
    return s.channel or DEFAULT_CHANNEL[s.interface]


def open_bus(s: Nmea2000Settings) -> can.BusABC:
    channel = channel_of(s)
    extra = {"preserve_timestamps": True} if s.interface == "virtual" else {}
    try:
        return can.Bus(interface=s.interface, channel=channel, **extra)
    except (can.CanError, OSError, ImportError, ValueError) as exc:
        raise MarineError(f"nmea2000: cannot open the {s.interface} bus {channel!r}: "
                          f"{exc}") from None


PGNS = np.array(PERIODIC, dtype=np.int64)
EVERY = np.array([EVERY_TICKS[p] for p in PERIODIC], dtype=np.int64)
PRIORITIES = np.array([n2k.PRIORITY[p] for p in PERIODIC], dtype=np.int64)
FRAMES_PER_NODE = 16  # at most, in one tick: every PGN due, 129029's seven frames among them


def hex_digits(rows: np.ndarray, m: int) -> np.ndarray:
    """The bytes of m rows as upper-case hex digits, (m, 2 x bytes per row) ASCII codes."""
    text = np.ascontiguousarray(rows).tobytes().hex().upper().encode("ascii")
    return np.frombuffer(text, np.uint8).reshape(m, -1)


@njit(cache=True)
def _encode(tick, sid, days, secs, r, columns, address, sequence, ids, data, scratch):
    """The tick's periodic frames of every node with an address into ids and data; how
    many. sequence: each node's fast-packet counter."""
    m = 0
    for j in range(columns.size):
        a = address[j]
        if a == n2k.NULL_ADDRESS:
            continue
        c = columns[j]
        for q in range(PGNS.size):
            if tick % EVERY[q] != 0:
                continue
            pgn = PGNS[q]
            frames = 1
            if pgn == n2k.PGN_POSITION_RAPID:
                n2k.position_rapid(data, m, r[Reading.LAT, c], r[Reading.LON, c])
            elif pgn == n2k.PGN_COG_SOG_RAPID:
                n2k.cog_sog_rapid(data, m, sid, r[Reading.COG, c], r[Reading.SOG, c])
            elif pgn == n2k.PGN_HEADING:
                n2k.vessel_heading(data, m, sid, r[Reading.HEADING, c])
            elif pgn == n2k.PGN_RATE_OF_TURN:
                n2k.rate_of_turn(data, m, sid, r[Reading.RATE, c])
            elif pgn == n2k.PGN_ENGINE_RAPID:
                n2k.engine_rapid(data, m, 0, r[Reading.RPM, c])
            elif pgn == n2k.PGN_RUDDER:
                n2k.rudder(data, m, 0, r[Reading.RUDDER, c])
            elif pgn == n2k.PGN_ATTITUDE:
                if math.isnan(r[Reading.ROLL, c]):  # a 3-DOF vessel: none
                    continue
                n2k.attitude(data, m, sid, r[Reading.HEADING, c], r[Reading.PITCH, c],
                             r[Reading.ROLL, c])
            elif pgn == n2k.PGN_SYSTEM_TIME:
                n2k.system_time(data, m, sid, days, secs)
            else:  # 129029, a fast packet
                n2k.gnss_position(scratch, 0, sid, days, secs, r[Reading.LAT, c],
                                  r[Reading.LON, c], int(r[Reading.SATELLITES, c]),
                                  r[Reading.HDOP, c])
                sequence[j] = (sequence[j] + 1) & 0x7
                frames = n2k.fast_packet(scratch, 0, n2k.GNSS_POSITION_SIZE, sequence[j], data,
                                         m)
            for f in range(frames):
                ids[m + f] = (PRIORITIES[q] << 26) | (pgn << 8) | a
            m += frames
    return m


class FrameLog:
    """can.log: candump -L lines, written as the frames go."""

    def __init__(self, path: Path, channel: str):
        self.file = path.open("wb")
        self.channel = channel

    def write(self, stamp: float, ids: np.ndarray, data: np.ndarray, sent: bool) -> None:
        """Frames of 8 bytes (data: one row each), one line each."""
        head = f"({stamp:.6f}) {self.channel} ".encode("ascii")
        p, m = len(head), ids.size
        lines = np.empty((m, p + 28), dtype=np.uint8)
        lines[:, :p] = np.frombuffer(head, np.uint8)
        lines[:, p:p + 8] = hex_digits(ids.astype(">u4"), m)
        lines[:, p + 8] = ord("#")
        lines[:, p + 9:p + 25] = hex_digits(data, m)
        lines[:, p + 25:] = np.frombuffer(b" T\n" if sent else b" R\n", np.uint8)
        self._write(lines.tobytes())

    def write_one(self, stamp: float, m: can.Message) -> None:
        self._write(f"({stamp:.6f}) {self.channel} {m.arbitration_id:08X}#"
                    f"{bytes(m.data).hex().upper()} R\n".encode("ascii"))

    def _write(self, data: bytes) -> None:
        try:
            self.file.write(data)
        except OSError as exc:  # a full disk: the run's one line names the file
            raise WriteError("can.log", exc) from None

    def close(self) -> None:
        try:
            self.file.close()
        except OSError as exc:
            raise WriteError("can.log", exc) from None


class Nmea2000Bus:
    def __init__(self, sc: Scenario, s: Nmea2000Settings, vessels: list[VesselConfig],
                 rows: list[int], columns: list[int], emit):
        """rows: the vessels on the bus; columns: theirs in the Reading table; emit(t, kind, i,
        **fields): an event. Nothing is sent before start()."""
        self.sc, self.rows, self.emit = sc, rows, emit
        self.columns = np.array(columns, dtype=np.int64)
        self.ids = [vessels[i].id for i in rows]
        self.models = [vessels[i].type for i in rows]
        self.nodes = [n2k.AddressClaim(n2k.Name(zlib.crc32(v.encode()) & 0x1FFFFF),
                                       (s.first_address + k) % (n2k.MAX_ADDRESS + 1))
                      for k, v in enumerate(self.ids)]
        self.epoch_s = calendar.timegm(sc.date.timetuple())
        self.bus = open_bus(s)
        self.interface, self.channel = s.interface, channel_of(s)
        self.log_wanted, self.log = s.log, None
        self.gateway = None
        if s.gateway is not None:
            self.gateway_address = loopback_address(s.gateway)
            self.gateway = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.next_t, self.tick = 0.0, 0
        self.sequence = np.zeros(len(rows), dtype=np.int64)  # each node's fast-packet count
        self.ids_buf = np.zeros(FRAMES_PER_NODE * len(rows), dtype=np.int64)
        self.data_buf = np.zeros((FRAMES_PER_NODE * len(rows), 8), dtype=np.uint8)
        self.scratch = np.zeros((1, n2k.GNSS_POSITION_SIZE), dtype=np.uint8)
        self.sent = self.received = 0
        self.dropped = Drops(emit, "nmea2000_frame_dropped", rows[0])
        self.address_changes = 0
        self._ids: list[np.ndarray] = []  # the tick's frames: identifiers and 8-byte payloads
        self._data: list[np.ndarray] = []

    def open(self, out_dir: Path | None) -> None:
        """can.log opened in out_dir (when asked), every node's address claimed."""
        if self.log_wanted and out_dir is not None:
            self.log = FrameLog(out_dir / "can.log", self.channel)
        for k, node in enumerate(self.nodes):
            node.claim()
            self._claim(k, 0.0)
        self._flush(0.0)

    # -- the schedule -----------------------------------------------------------------------
    def due(self, t: float) -> bool:
        return t + 1e-9 >= self.next_t

    def publish(self, t: float, r: np.ndarray) -> None:
        """r: the fleet.marine.instruments.Reading table."""
        self.next_t += TICK_S
        self._read_bus(t)
        if t + 1e-9 >= CLAIM_WAIT_S:
            self._periodic(t, r)
        self.tick += 1
        self._flush(t)

    def _periodic(self, t: float, r: np.ndarray) -> None:
        days, secs = utc_of(self.sc, t)
        address = np.array([node.address for node in self.nodes], dtype=np.int64)
        m = _encode(self.tick, self.tick % 250, days, secs, r, self.columns, address,
                    self.sequence, self.ids_buf, self.data_buf, self.scratch)
        self._ids.append(self.ids_buf[:m].copy())
        self._data.append(self.data_buf[:m].copy())

    def _queue(self, pgn: int, source: int, node: int, payload: bytes,
               destination: int = n2k.GLOBAL) -> None:
        """One network-management frame (or fast packet) from node k's source address."""
        frames = [payload]
        if pgn in n2k.FAST_PACKET_PGNS:
            self.sequence[node] = (self.sequence[node] + 1) & 0x7
            frames = n2k.fast_packet_frames(payload, int(self.sequence[node]))
        self._ids.append(np.full(len(frames), n2k.can_id(pgn, source, destination),
                                 dtype=np.int64))
        self._data.append(np.frombuffer(b"".join(frames), np.uint8).reshape(-1, 8))

    def _send_one(self, k: int, pgn: int, data: bytes, destination: int = n2k.GLOBAL,
                  source: int | None = None) -> None:
        self._queue(pgn, self.nodes[k].address if source is None else source, k, data,
                    destination)

    def _others_listen(self) -> bool:
        """Whether a frame sent reaches anyone: python-can's virtual bus hands frames to the
        other connections on its channel, and with none a send does nothing (then skipped:
        at 100 vessels a frame object each would cost more than the rest of the bus)."""
        queues = getattr(self.bus, "channel", None)
        return not (isinstance(self.bus, VirtualBus) and isinstance(queues, list)
                    and len(queues) <= 1)

    def _flush(self, t: float) -> None:
        """The tick's frames onto the bus, into can.log and through the gateway."""
        if not self._ids:
            return
        ids, data = np.concatenate(self._ids), np.concatenate(self._data)
        self._ids, self._data = [], []
        if not ids.size:
            return
        stamp = self.epoch_s + t
        if self._others_listen():
            raw, send = data.tobytes(), self.bus.send
            for k, a in enumerate(ids.tolist()):
                try:
                    send(can.Message(timestamp=stamp, arbitration_id=a,
                                     data=raw[8 * k:8 * k + 8], is_extended_id=True,
                                     is_rx=False))
                except can.CanError:
                    self.dropped.count(t, "the bus refused a frame")
                    self.sent -= 1
        self.sent += ids.size
        if self.log is not None:
            self.log.write(stamp, ids, data, sent=True)
        if self.gateway is not None:
            self._forward(t, ids, data)

    def _forward(self, t: float, ids: np.ndarray, data: np.ndarray) -> None:
        """Frames of 8 bytes through the gateway, as Yacht Devices RAW lines
        (hh:mm:ss.sss R ID DATA)."""
        clock = t % 86400.0
        head = (f"{int(clock // 3600):02d}:{int(clock // 60) % 60:02d}:{clock % 60:06.3f} R "
                .encode("ascii"))
        m = ids.size
        lines = np.empty((m, 49), dtype=np.uint8)
        lines[:, :15] = np.frombuffer(head, np.uint8)
        lines[:, 15:23] = hex_digits(ids.astype(">u4"), m)
        spaced = lines[:, 23:47].reshape(m, 8, 3)
        spaced[:, :, 0] = ord(" ")
        spaced[:, :, 1:] = hex_digits(data, m).reshape(m, 8, 2)
        lines[:, 47:] = np.frombuffer(b"\r\n", np.uint8)
        per = DATAGRAM_MAX // 49
        for k in range(0, m, per):
            try:
                self.gateway.sendto(lines[k:k + per].tobytes(), self.gateway_address)
            except OSError:  # nobody listening (yet)
                pass

    # -- what other nodes send -----------------------------------------------------------------
    def _read_bus(self, t: float) -> None:
        heard = []
        while True:
            try:
                m = self.bus.recv(0.0)
            except can.CanError:
                self.dropped.count(t, "bus error")
                continue
            if m is None:
                break
            heard.append(m)
            self.received += 1
            if not m.is_extended_id or m.is_remote_frame or m.is_error_frame or m.dlc > 8:
                self.dropped.count(t, "not an NMEA 2000 frame")
                continue
            _, pgn, src, dst = n2k.parse_can_id(m.arbitration_id)
            if pgn == n2k.PGN_ADDRESS_CLAIM:
                if len(m.data) != 8:
                    self.dropped.count(t, "address claim not 8 bytes")
                    continue
                self._heard_claim(src, int.from_bytes(m.data, "little"), t)
            elif pgn == n2k.PGN_ISO_REQUEST:
                if len(m.data) != 3:
                    self.dropped.count(t, "ISO request not 3 bytes")
                    continue
                self._request(int.from_bytes(m.data, "little"), src, dst)
        if heard and self.log is not None:
            for m in heard:
                self.log.write_one(self.epoch_s + t, m)
        whole = [m for m in heard if m.is_extended_id and len(m.data) == 8]
        if whole and self.gateway is not None:
            self._forward(t, np.array([m.arbitration_id for m in whole], dtype=np.int64),
                          np.frombuffer(b"".join(bytes(m.data) for m in whole),
                                        np.uint8).reshape(-1, 8))

    def _heard_claim(self, src: int, name_value: int, t: float) -> None:
        """A claim from another node: on the bus, or one of this process's own (the bus does
        not hand a connection its own frames)."""
        if src == n2k.NULL_ADDRESS:  # "cannot claim": it holds nothing
            return
        for k, node in enumerate(self.nodes):
            before = node.address
            answer = node.on_claim(src, name_value)
            if answer is None:
                continue
            self._claim(k, t)
            if node.address != before:
                self.address_changes += 1
                self.emit(t, "nmea2000_address", self.rows[k], address=node.address,
                          was=before, reason=f"address {before} claimed by a lower NAME")

    def _request(self, pgn: int, src: int, dst: int) -> None:
        for k, node in enumerate(self.nodes):
            if node.address == n2k.NULL_ADDRESS or dst not in (n2k.GLOBAL, node.address):
                continue
            if pgn == n2k.PGN_ADDRESS_CLAIM:
                self._send_one(k, pgn, node.name.data())
            elif pgn == n2k.PGN_PRODUCT_INFO:
                self._send_one(k, pgn, n2k.product_information(self.models[k], self.ids[k]))
            elif dst != n2k.GLOBAL:
                self._send_one(k, n2k.PGN_ISO_ACK, n2k.iso_nak(pgn), destination=src)

    def _claim(self, k: int, t: float) -> None:
        node = self.nodes[k]
        self._send_one(k, n2k.PGN_ADDRESS_CLAIM, node.name.data(), source=node.address)
        self._heard_claim(node.address, node.name.value(), t)  # the other nodes here

    def metrics(self) -> dict:
        return {"frames_sent": self.sent, "frames_received": self.received,
                "frames_dropped": self.dropped.total, "dropped_by_reason": self.dropped.by_reason,
                "address_changes": self.address_changes,
                "addresses": {v: node.address for v, node in zip(self.ids, self.nodes,
                                                                 strict=True)}}

    def close(self) -> None:
        self.bus.shutdown()
        if self.log is not None:
            self.log.close()
        if self.gateway is not None:
            self.gateway.close()
