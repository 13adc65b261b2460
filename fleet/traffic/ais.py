"""AIS from every vessel, as its transponder would send it (ITU-R M.1371), encoded as !AIVDM
sentences with pyais.

- Class A (a vessel type's `ais_class`, the ego boat's): position reports (type 1) every 10 s
  up to 14 knots, 6 s to 23 knots, 2 s above, and every 3 1/3 s (up to 14 knots) or 2 s while
  changing course (Table 1 of ITU-R M.1371; decided here: changing course is turning faster
  than CHANGING_COURSE_DEG_S); static and voyage data (type 5) every 6 minutes.
- Class B "CS" (the Rescuerunners'): position reports (type 18) every 30 s above 2 knots,
  3 minutes at or below; static data (type 24, parts A and B) every 6 minutes.
A vessel reports at its new rate from the moment its speed or turning calls for a quicker one.
The first reports are spread over the first 2 s. Positions, speeds and headings are the
world's (a transponder's own GNSS error is not modelled); the time stamp (the UTC second) is
the scenario's date from midnight UTC plus the simulated time. Sentences alternate between
channels A and B, and a type 5 takes two sentences, with a sequential message id.
"""

from __future__ import annotations

import math
import socket
from collections.abc import Callable
from pathlib import Path

import numpy as np
from pyais.encode import encode_dict

from fleet.outputs.record import WriteError
from fleet.sim.geo import Origin
from vessels.catalog import VesselType

KNOT = 0.514444  # m/s
CHANGING_COURSE_DEG_S = 1.0
STATIC_INTERVAL_S = 360.0
SHORTEST_INTERVAL_S = 2.0  # class A above 23 knots, or above 14 changing course
FIRST_SPREAD_S = 2.0
NO_COURSE_BELOW_KN = 0.2  # a vessel slower than this reports its course as not available
SHIPNAME_CHARS = 20


def class_a_interval_s(sog_kn: np.ndarray, turning: np.ndarray) -> np.ndarray:
    """Seconds between class A position reports (ITU-R M.1371 Table 1, under way)."""
    steady = np.where(sog_kn > 23.0, 2.0, np.where(sog_kn > 14.0, 6.0, 10.0))
    return np.where(turning, np.where(sog_kn > 14.0, 2.0, 10.0 / 3.0), steady)


def class_b_interval_s(sog_kn: np.ndarray) -> np.ndarray:
    """Seconds between class B "CS" position reports."""
    return np.where(sog_kn > 2.0, 30.0, 180.0)


def _name(vessel_id: str) -> str:
    """A vessel id in AIS's six-bit characters (upper case, letters, digits, some signs)."""
    allowed = set("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 -.")
    return "".join(c if c in allowed else " " for c in vessel_id.upper())[:SHIPNAME_CHARS]


class AisTransmitters:
    """Every vessel's transponder, and one for each traffic slot (class A, silent while the
    slot is free: `assign`, `release`); `step` hands each sentence due to `send`."""

    def __init__(self, ids: list[str], types: list[VesselType], mmsis: list[int],
                 origin: Origin, send: Callable[[str], None], slots: int = 0):
        n = len(ids) + slots
        self.names = [*ids, *[""] * slots]
        self.mmsis = [*mmsis, *[0] * slots]
        self.origin, self.send = origin, send
        g = [t.geometry for t in types]
        self.length = np.array([x.length for x in g] + [0.0] * slots)  # m
        self.beam = np.array([x.beam for x in g] + [0.0] * slots)  # m
        self.draught = np.array([x.draft for x in g] + [0.0] * slots)  # m
        self.ship_type = [*(t.ais_ship_type for t in types), *[0] * slots]
        self.class_b = np.array([t.ais_class == "B" for t in types] + [False] * slots)
        self.on = np.arange(n) < len(ids)  # a transponder that transmits
        spread = FIRST_SPREAD_S * (np.arange(n) % 10) / 10.0
        self.last_position = spread - 1e9  # due at once
        self.first_position = np.where(self.on, spread, np.inf)
        self.next_static = np.where(self.on, spread + 0.5 * FIRST_SPREAD_S, np.inf)
        self.messages = 0  # reports transmitted (a type 24's parts A and B two)
        self._sent = 0  # of them encoded
        self._message_id = 0
        self._next_look = 0.0  # no report can be due before this
        # What every receiver knows of each vessel: its last position report (when, north,
        # east, velocity north and east; NaN before the first), for the COLREGs helm
        self.reported_t = np.full(n, np.nan)
        self.reported = np.zeros((n, 4))

    def assign(self, i: int, t: float, name: str, mmsi: int, length: float, beam: float,
               draught: float, ship_type: int) -> None:
        """Slot row i's transponder is a new ship's from t: it reports at once."""
        self.names[i], self.mmsis[i], self.ship_type[i] = name, mmsi, ship_type
        self.length[i], self.beam[i], self.draught[i] = length, beam, draught
        self.on[i] = True
        self.first_position[i], self.last_position[i] = t, -1e9
        self.next_static[i] = t
        self._next_look = t

    def release(self, i: int) -> None:
        """Slot row i's ship is gone: silent, and out of every receiver's picture."""
        self.on[i] = False
        self.first_position[i] = self.next_static[i] = np.inf
        self.reported_t[i] = np.nan

    def picture(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(known, position, velocity): which vessels have reported, and each one's position
        at t dead-reckoned from its last report at the velocity it reported (NED m, m/s)."""
        known = ~np.isnan(self.reported_t)
        age = np.where(known, t - self.reported_t, 0.0)
        vel = self.reported[:, 2:]
        return known, self.reported[:, :2] + vel * age[:, None], vel

    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray, r: np.ndarray,
             encode: bool = True) -> None:
        """The reports due at t; encode: make their sentences for `send` (False: only the
        picture and the count, nobody listening)."""
        if t < self._next_look:
            return
        sog_kn = np.hypot(world_vel[:, 0], world_vel[:, 1]) / KNOT
        turning = np.abs(np.degrees(r)) > CHANGING_COURSE_DEG_S
        interval = np.where(self.class_b, class_b_interval_s(sog_kn),
                            class_a_interval_s(sog_kn, turning))
        due = np.flatnonzero((t >= self.first_position)
                             & (t >= self.last_position + interval))
        if due.size:
            self.reported_t[due] = t
            self.reported[due, :2], self.reported[due, 2:] = eta[due, :2], world_vel[due]
            self.messages += due.size
            if encode:
                lat, lon = self.origin.to_geodetic(eta[due, 0], eta[due, 1])
                for k, i in enumerate(due.tolist()):
                    self._position(i, t, float(lat[k]), float(lon[k]), eta[i, 2],
                                   world_vel[i], float(sog_kn[i]), float(r[i]))
            self.last_position[due] = t
        for i in np.flatnonzero(t >= self.next_static).tolist():
            self.messages += 2 if self.class_b[i] else 1
            if encode:
                self._static(i)
            self.next_static[i] = t + STATIC_INTERVAL_S
        # the quickest rate of all is one report each SHORTEST_INTERVAL_S
        self._next_look = min(float(np.maximum(self.first_position, self.last_position
                                               + SHORTEST_INTERVAL_S).min()),
                              float(self.next_static.min()))

    def _emit(self, data: dict, multi: bool = False) -> None:
        seq = None
        if multi:
            seq, self._message_id = self._message_id, (self._message_id + 1) % 10
        channel = "AB"[self._sent % 2]
        self._sent += 1
        for sentence in encode_dict(data, talker_id="AI", sentence_type="VDM",
                                    radio_channel=channel, seq_id=seq):
            self.send(sentence)

    def _position(self, i: int, t: float, lat: float, lon: float, psi: float,
                  vel: np.ndarray, sog_kn: float, r: float) -> None:
        course = (math.degrees(math.atan2(vel[1], vel[0])) % 360.0
                  if sog_kn >= NO_COURSE_BELOW_KN else 360.0)  # 360: not available
        data = {"mmsi": self.mmsis[i], "speed": round(min(sog_kn, 102.2), 1), "accuracy": 0,
                "lon": lon, "lat": lat, "course": round(course, 1),
                "heading": round(math.degrees(psi)) % 360, "second": int(t) % 60}
        if self.class_b[i]:
            data.update(type=18, cs=1, band=1, msg22=1)
        else:
            data.update(type=1, status=0, maneuver=0,
                        turn=max(-708.0, min(708.0, math.degrees(r) * 60.0)))  # deg/min
        self._emit(data)

    def _static(self, i: int) -> None:
        mmsi, name, ship_type = self.mmsis[i], _name(self.names[i]), self.ship_type[i]
        half_length = max(1, round(self.length[i] / 2))
        half_beam = max(1, round(self.beam[i] / 2))
        size = {"to_bow": half_length, "to_stern": half_length, "to_port": half_beam,
                "to_starboard": half_beam}
        if self.class_b[i]:
            self._emit({"type": 24, "mmsi": mmsi, "partno": 0, "shipname": name})
            self._emit({"type": 24, "mmsi": mmsi, "partno": 1, "ship_type": ship_type,
                        "vendorid": "FLT", **size})
        else:
            self._emit({"type": 5, "mmsi": mmsi, "ais_version": 0, "shipname": name,
                        "ship_type": ship_type, "epfd": 1, "month": 0, "day": 0,
                        "hour": 24, "minute": 60, "draught": round(float(self.draught[i]), 1),
                        **size}, multi=True)


class AisLog:
    """ais.nmea: every sentence sent, one a line, as a receiver would log them."""

    def __init__(self, path: Path):
        self._file = path.open("w", encoding="ascii", newline="\n")

    def write(self, sentence: str) -> None:
        try:
            self._file.write(sentence + "\n")
        except OSError as exc:
            raise WriteError("ais.nmea", exc) from None

    def close(self) -> None:
        try:
            self._file.close()
        except OSError as exc:
            raise WriteError("ais.nmea", exc) from None


class AisUdp:
    """fleet serve: each sentence a UDP datagram to address (NMEA over UDP, CR LF ended); a
    datagram the system refuses (its buffer full) is dropped, as a radio would drop it."""

    def __init__(self, address: tuple[str, int]):
        self.address = address
        self._socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.setblocking(False)

    def send(self, sentence: str) -> None:
        try:
            self._socket.sendto(sentence.encode("ascii") + b"\r\n", self.address)
        except OSError:
            pass

    def close(self) -> None:
        self._socket.close()
