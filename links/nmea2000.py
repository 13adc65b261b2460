"""NMEA 2000 on CAN: identifiers, the PGNs a vessel publishes, fast packets, ISO address claim.

Field layouts are canboat's (docs/canboat.json), checked in tests against an independent
decoder (the `nmea2000` package, canboat's own database compiled in):

    29-bit id = priority << 26 | PGN << 8 | source   (PDU1 PGNs, PF < 240: the low PGN byte
                                                     is the destination, 255 = everyone)
    a field not available = all ones of its width (0xFF, 0x7FFF, 0xFFFF, ...); reserved bits
    are ones.

A payload longer than 8 bytes goes as a fast packet: frame 0 = sequence << 5 | 0, the total
length, 6 bytes; frame k = sequence << 5 | k, 7 bytes; the last padded with 0xFF.

An `AddressClaim` is one node's side of ISO 11783-5 as NMEA 2000 uses it: claim the preferred
address; on a claim for the same address from another NAME the lower NAME keeps it and the
other moves to the next address nobody holds (every node here is arbitrary-address capable),
or to one a higher NAME holds, or says it cannot claim (source 254) when none is left.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

import numpy as np

from links.compiled import leaf

PGN_ISO_ACK = 59392
PGN_ISO_REQUEST = 59904
PGN_ADDRESS_CLAIM = 60928
PGN_SYSTEM_TIME = 126992
PGN_PRODUCT_INFO = 126996
PGN_RUDDER = 127245
PGN_HEADING = 127250
PGN_RATE_OF_TURN = 127251
PGN_ATTITUDE = 127257
PGN_ENGINE_RAPID = 127488
PGN_POSITION_RAPID = 129025
PGN_COG_SOG_RAPID = 129026
PGN_GNSS_POSITION = 129029

GLOBAL = 255  # the destination "everyone"
NULL_ADDRESS = 254  # the source of a node that cannot claim an address
MAX_ADDRESS = 251  # 0..251 can be claimed
FAST_PACKET_PGNS = frozenset({PGN_PRODUCT_INFO, PGN_GNSS_POSITION})
PRIORITY = {PGN_ISO_ACK: 6, PGN_ISO_REQUEST: 6, PGN_ADDRESS_CLAIM: 6, PGN_SYSTEM_TIME: 3,
            PGN_PRODUCT_INFO: 6, PGN_RUDDER: 2, PGN_HEADING: 2, PGN_RATE_OF_TURN: 2,
            PGN_ATTITUDE: 3, PGN_ENGINE_RAPID: 2, PGN_POSITION_RAPID: 2, PGN_COG_SOG_RAPID: 2,
            PGN_GNSS_POSITION: 3}

# canboat's default transmission intervals of the periodic PGNs (s)
INTERVAL_S = {PGN_POSITION_RAPID: 0.1, PGN_COG_SOG_RAPID: 0.25, PGN_GNSS_POSITION: 1.0,
              PGN_HEADING: 0.1, PGN_RATE_OF_TURN: 0.1, PGN_ATTITUDE: 1.0,
              PGN_ENGINE_RAPID: 0.1, PGN_RUDDER: 0.1, PGN_SYSTEM_TIME: 1.0}

U16_NA, I16_NA, I32_NA = 0xFFFF, 0x7FFF, 0x7FFFFFFF
I64_NA = 0x7FFFFFFFFFFFFFFF
I64_MAX = I64_NA - 4096  # the largest a float scaled into an int64 field is held at
ROT_UNIT = 1e-3 / 32.0 / 1000.0  # 127251's rate: 3.125e-8 rad/s per count


def can_id(pgn: int, source: int, destination: int = GLOBAL, priority: int | None = None) -> int:
    """The 29-bit identifier of pgn from source (to destination when the PGN is PDU1)."""
    p = PRIORITY.get(pgn, 6) if priority is None else priority
    if (pgn >> 8) & 0xFF < 240:  # PDU1: the destination in the low byte
        pgn = (pgn & 0x3FF00) | destination
    return (p << 26) | (pgn << 8) | source


def parse_can_id(arbitration_id: int) -> tuple[int, int, int, int]:
    """(priority, pgn, source, destination) of a 29-bit identifier."""
    priority = (arbitration_id >> 26) & 0x7
    pgn = (arbitration_id >> 8) & 0x3FFFF
    source = arbitration_id & 0xFF
    destination = GLOBAL
    if (pgn >> 8) & 0xFF < 240:
        destination, pgn = pgn & 0xFF, pgn & 0x3FF00
    return priority, pgn, source, destination


@leaf
def scaled(value, unit, na, lo, hi):
    """value / unit rounded half up into [lo, hi]; not finite (or too big to scale): na."""
    v = value / unit
    if not math.isfinite(v):
        return na
    return int(min(max(math.floor(v + 0.5), lo), hi))


@leaf
def put(out, row, offset, value, nbytes):
    """value (an int, two's complement when negative) little-endian into out[row, offset:]."""
    for k in range(nbytes):
        out[row, offset + k] = (value >> (8 * k)) & 0xFF


@leaf
def _u16(out, row, offset, value, unit):
    put(out, row, offset, scaled(value, unit, U16_NA, 0, U16_NA - 3), 2)  # FFFE, FFFD: error


@leaf
def _i16(out, row, offset, value, unit):
    put(out, row, offset, scaled(value, unit, I16_NA, -I16_NA, I16_NA - 3), 2)


@leaf
def _i32(out, row, offset, value, unit):
    put(out, row, offset, scaled(value, unit, I32_NA, -I32_NA, I32_NA - 3), 4)


@leaf
def _angle(out, row, offset, rad):
    """An angle 0..2 pi at 1e-4 rad (heading, course)."""
    v = rad % (2.0 * math.pi) if math.isfinite(rad) else rad
    _u16(out, row, offset, v, 1e-4)


@leaf
def _ones(out, row, start, stop):
    for k in range(start, stop):
        out[row, k] = 0xFF


# -- the periodic PGNs: each writes its payload into out[row] ---------------------------------
@leaf
def position_rapid(out, row, lat_deg, lon_deg):
    _i32(out, row, 0, lat_deg, 1e-7)
    _i32(out, row, 4, lon_deg, 1e-7)


@leaf
def cog_sog_rapid(out, row, sid, cog_rad, sog_mps):
    """COG referenced to true north (reference 0, reserved bits ones)."""
    out[row, 0], out[row, 1] = sid, 0xFC
    _angle(out, row, 2, cog_rad)
    _u16(out, row, 4, sog_mps, 0.01)
    _ones(out, row, 6, 8)


@leaf
def vessel_heading(out, row, sid, heading_rad):
    """Heading (true); deviation and variation not available."""
    out[row, 0] = sid
    _angle(out, row, 1, heading_rad)
    put(out, row, 3, I16_NA, 2)
    put(out, row, 5, I16_NA, 2)
    out[row, 7] = 0xFC


@leaf
def rate_of_turn(out, row, sid, rate_rad_s):
    out[row, 0] = sid
    _i32(out, row, 1, rate_rad_s, ROT_UNIT)
    _ones(out, row, 5, 8)


@leaf
def attitude(out, row, sid, yaw_rad, pitch_rad, roll_rad):
    out[row, 0] = sid
    _i16(out, row, 1, yaw_rad, 1e-4)
    _i16(out, row, 3, pitch_rad, 1e-4)
    _i16(out, row, 5, roll_rad, 1e-4)
    out[row, 7] = 0xFF


@leaf
def engine_rapid(out, row, instance, rpm):
    """Speed at 0.25 rpm; boost pressure and tilt/trim not available."""
    out[row, 0] = instance
    _u16(out, row, 1, rpm, 0.25)
    put(out, row, 3, U16_NA, 2)
    out[row, 5] = 0x7F
    _ones(out, row, 6, 8)


@leaf
def rudder(out, row, instance, position_rad):
    """Rudder position (+ = starboard); direction order and angle order not available."""
    out[row, 0], out[row, 1] = instance, 0xFF
    put(out, row, 2, I16_NA, 2)
    _i16(out, row, 4, position_rad, 1e-4)
    _ones(out, row, 6, 8)


@leaf
def _clock(out, row, offset, days, seconds):
    put(out, row, offset, days, 2)
    put(out, row, offset + 2, math.floor(seconds * 1e4 + 0.5) % 864_000_000, 4)


@leaf
def system_time(out, row, sid, days, seconds):
    """Days since 1970-01-01 and seconds since midnight (UTC), source GPS (0)."""
    out[row, 0], out[row, 1] = sid, 0xF0
    _clock(out, row, 2, days, seconds)


GNSS_POSITION_SIZE = 43


@leaf
def gnss_position(out, row, sid, days, seconds, lat_deg, lon_deg, satellites, hdop):
    """129029 (43 bytes): a GPS fix (type 0, method 1), altitude 0, integrity "no
    checking", no reference stations; no fix (lat NaN): lat and lon not available, method 0."""
    fix = math.isfinite(lat_deg) and math.isfinite(lon_deg)
    out[row, 0] = sid
    _clock(out, row, 1, days, seconds)
    put(out, row, 7, scaled(lat_deg, 1e-16, I64_NA, -I64_MAX, I64_MAX) if fix else I64_NA, 8)
    put(out, row, 15, scaled(lon_deg, 1e-16, I64_NA, -I64_MAX, I64_MAX) if fix else I64_NA, 8)
    put(out, row, 23, 0, 8)
    out[row, 31] = 0x10 if fix else 0x00
    out[row, 32] = 0xFC
    out[row, 33] = satellites & 0xFF
    _i16(out, row, 34, hdop, 0.01)
    put(out, row, 36, I16_NA, 2)
    put(out, row, 38, 0, 4)
    out[row, 42] = 0


@leaf
def fast_packet(payload, row, size, sequence, out, first):
    """payload[row, :size] (up to 223 bytes) as the frames of one fast packet, written into
    out[first:]; the number of frames."""
    head = (sequence & 0x7) << 5
    out[first, 0], out[first, 1] = head, size
    for k in range(6):
        out[first, 2 + k] = payload[row, k] if k < size else 0xFF
    frames = 1
    done = 6
    while done < size:
        out[first + frames, 0] = head | (frames & 0x1F)
        for k in range(7):
            out[first + frames, 1 + k] = payload[row, done + k] if done + k < size else 0xFF
        done += 7
        frames += 1
    return frames


def frame(writer, *values) -> bytes:
    """One PGN's payload as bytes (writer: one of the periodic PGNs' above)."""
    out = np.full((1, GNSS_POSITION_SIZE if writer is gnss_position else 8), 0xFF,
                  dtype=np.uint8)
    writer(out, 0, *values)
    return out.tobytes()


def fast_packet_frames(payload: bytes, sequence: int) -> list[bytes]:
    """A payload's fast-packet frames (8 bytes each)."""
    if len(payload) > 223:
        raise ValueError(f"a fast packet carries at most 223 bytes, not {len(payload)}")
    out = np.empty((32, 8), dtype=np.uint8)
    n = fast_packet(np.frombuffer(payload, dtype=np.uint8).reshape(1, -1), 0, len(payload),
                    sequence, out, 0)
    return [out[k].tobytes() for k in range(n)]


# -- the network management PGNs --------------------------------------------------------------
@dataclass(frozen=True)
class Name:
    """A node's 64-bit ISO NAME (its identity; the lower value wins an address)."""

    unique_number: int  # 21 bits
    manufacturer_code: int = 2046  # unassigned by NMEA: what a simulator may use
    device_function: int = 145  # Ownship Position (GNSS)
    device_class: int = 60  # Navigation
    device_instance: int = 0
    system_instance: int = 0
    industry_group: int = 4  # Marine

    def value(self) -> int:
        return (self.unique_number & 0x1FFFFF
                | (self.manufacturer_code & 0x7FF) << 21
                | (self.device_instance & 0xFF) << 32
                | (self.device_function & 0xFF) << 40
                | (self.device_class & 0x7F) << 49
                | (self.system_instance & 0xF) << 56
                | (self.industry_group & 0x7) << 60
                | 1 << 63)  # arbitrary address capable

    def data(self) -> bytes:
        return self.value().to_bytes(8, "little")


def iso_request(pgn: int) -> bytes:
    return pgn.to_bytes(3, "little")


def iso_nak(pgn: int) -> bytes:
    """59392 control 1 (NAK): the requested pgn is not supported (sent to the requester)."""
    return bytes([1, 0xFF, 0xFF, 0xFF, 0xFF]) + pgn.to_bytes(3, "little")


def product_information(model: str, serial: str, software: str = "fleet",
                        version: str = "1") -> bytes:
    """126996: NMEA 2000 version 2.100, the four 32-byte strings (padded with 0xFF)."""
    def text(s: str) -> bytes:
        b = s.encode("ascii", "replace")[:32]
        return b + b"\xff" * (32 - len(b))
    return (struct.pack("<HH", 2100, 1) + text(model) + text(software) + text(version)
            + text(serial) + bytes([1, 1]))


# -- one node's address -----------------------------------------------------------------------
@dataclass
class AddressClaim:
    """One node's address on the bus: `claim()` at start, then `on_claim(address, name)` for
    every claim heard; both return the claim to send (60928 from the node's address, or from
    NULL_ADDRESS when it cannot claim one), or None."""

    name: Name
    preferred: int
    address: int = NULL_ADDRESS
    taken: dict[int, int] = field(default_factory=dict)  # address -> the NAME value holding it

    def claim(self) -> int:
        self.address = self._free(self.preferred)
        return self.address

    def on_claim(self, address: int, name_value: int) -> int | None:
        """A claim heard from another node; the address this node claims in answer (which
        may be its own again: it defends it), or None when it need not answer."""
        mine = self.name.value()
        if name_value == mine:
            return None
        self.taken[address] = name_value
        if address != self.address:
            return None
        if mine < name_value:  # ours wins: defend it
            return self.address
        self.address = self._free(self.address)
        return self.address

    def _free(self, start: int) -> int:
        """The first address from start that nobody holds; else one a higher NAME holds
        (this node would win it); else NULL_ADDRESS."""
        order = [(start + k) % (MAX_ADDRESS + 1) for k in range(MAX_ADDRESS + 1)]
        for a in order:
            if a not in self.taken:
                return a
        for a in order:
            if self.taken[a] > self.name.value():
                return a
        return NULL_ADDRESS
