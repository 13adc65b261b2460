"""NMEA 0183 sentences: a vessel's own-ship data out, a chart plotter's autopilot sentences in.

Out (what a vessel's instruments would put on the wire): RMC, GGA, VTG from its GNSS (talker
GP), HDT from its heading sensor (HE), ROT (TI) and RSA (II). Each is a str without the line
end; a field with no value is empty, as the standard says.

In: `parse(line)` checks the framing and checksum and returns the talker, the sentence type
and its fields, or raises NmeaError (the caller counts and drops it). `steer_target(fields)`
reads a chart plotter's RMB (OpenCPN's, when it drives an autopilot): the active leg's
destination.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

KNOTS_PER_MPS = 3600.0 / 1852.0
MAX_SENTENCE = 82  # the standard's limit, "$" to the line end


class NmeaError(ValueError):
    """A sentence that is not one: its framing, checksum or fields."""


def nmea(body: str) -> str:
    """A sentence with its checksum: body is what goes between '$' and '*'."""
    check = 0
    for c in body.encode("ascii"):
        check ^= c
    return f"${body}*{check:02X}"


def _clock(seconds_of_day: float) -> str:
    cs = round(seconds_of_day * 100) % 8_640_000
    return f"{cs // 360000:02d}{cs // 6000 % 60:02d}{cs // 100 % 60:02d}.{cs % 100:02d}"


def _latlon(lat_deg: float, lon_deg: float) -> str:
    """ddmm.mmmmm,N,dddmm.mmmmm,E (1e-5 minutes: 2 cm)."""
    out = []
    for v, digits, hemi in ((lat_deg, 2, "NS"), (lon_deg, 3, "EW")):
        m = round(abs(v) * 60.0 * 1e5)
        side = hemi[1 if v < 0 else 0]
        out.append(f"{m // 6_000_000:0{digits}d}{m % 6_000_000 / 1e5:08.5f},{side}")
    return ",".join(out)


def _num(value: float, fmt: str, limit: float = 9999.0) -> str:
    """value formatted, held within +-limit (a sentence keeps its 82 characters)."""
    return format(min(max(value, -limit), limit), fmt) if math.isfinite(value) else ""


def rmc(seconds_of_day: float, ddmmyy: str, lat_deg: float, lon_deg: float, sog_mps: float,
        cog_deg: float) -> str:
    """RMC; no fix (lat NaN): status V and empty fields."""
    if not math.isfinite(lat_deg):
        return nmea(f"GPRMC,{_clock(seconds_of_day)},V,,,,,,,{ddmmyy},,,N")
    knots, cog = _num(sog_mps * KNOTS_PER_MPS, ".2f"), _num(cog_deg % 360.0, ".1f")
    return nmea(f"GPRMC,{_clock(seconds_of_day)},A,{_latlon(lat_deg, lon_deg)},{knots},{cog},"
                f"{ddmmyy},,,A")


def gga(seconds_of_day: float, lat_deg: float, lon_deg: float, satellites: int,
        hdop: float) -> str:
    if not math.isfinite(lat_deg):
        return nmea(f"GPGGA,{_clock(seconds_of_day)},,,,,0,00,,,M,,M,,")
    return nmea(f"GPGGA,{_clock(seconds_of_day)},{_latlon(lat_deg, lon_deg)},1,"
                f"{satellites:02d},{_num(hdop, '.1f')},0.0,M,0.0,M,,")


def vtg(sog_mps: float, cog_deg: float) -> str:
    if not math.isfinite(sog_mps):
        return nmea("GPVTG,,T,,M,,N,,K,N")
    knots, cog = _num(sog_mps * KNOTS_PER_MPS, ".2f"), _num(cog_deg % 360.0, ".1f")
    return nmea(f"GPVTG,{cog},T,,M,{knots},N,{_num(sog_mps * 3.6, '.2f')},K,A")


def hdt(heading_deg: float) -> str:
    return nmea(f"HEHDT,{_num(heading_deg % 360.0, '.1f')},T")


def rot(rate_deg_per_min: float) -> str:
    valid = "A" if math.isfinite(rate_deg_per_min) else "V"
    return nmea(f"TIROT,{_num(rate_deg_per_min, '.1f')},{valid}")


def rsa(rudder_deg: float) -> str:
    """The starboard (single) rudder's angle, + = starboard."""
    valid = "A" if math.isfinite(rudder_deg) else "V"
    return nmea(f"IIRSA,{_num(rudder_deg, '.1f', 180.0)},{valid},,V")


# -- in ---------------------------------------------------------------------------------------
def parse(line: str) -> tuple[str, str, list[str]]:
    """(talker, sentence type, fields) of one sentence ('$' ... '*hh', the line end optional);
    NmeaError for anything else."""
    line = line.rstrip("\r\n")
    if len(line) > MAX_SENTENCE:
        raise NmeaError(f"longer than {MAX_SENTENCE} characters")
    if not line.startswith("$") or len(line) < 9 or line[-3] != "*":
        raise NmeaError("not $...*hh")
    body = line[1:-3]
    try:
        given = int(line[-2:], 16)
        body.encode("ascii")
    except (ValueError, UnicodeEncodeError):
        raise NmeaError("not ASCII, or the checksum is not hex") from None
    if nmea(body)[-2:] != f"{given:02X}":
        raise NmeaError("wrong checksum")
    address, *fields = body.split(",")
    if len(address) != 5 or not address.isalnum():
        raise NmeaError(f"address {address!r} is not a talker and a sentence type")
    return address[:2], address[2:], fields


@dataclass(frozen=True)
class SteerTarget:
    """The active leg's destination, as a chart plotter's RMB gives it."""

    waypoint: str
    lat_deg: float
    lon_deg: float
    arrived: bool


def _angle(text: str, hemisphere: str, degree_digits: int, hemispheres: str) -> float:
    if hemisphere not in hemispheres or len(text) < degree_digits + 2:
        raise NmeaError(f"bad position field {text!r},{hemisphere!r}")
    try:
        v = int(text[:degree_digits]) + float(text[degree_digits:]) / 60.0
    except ValueError:
        raise NmeaError(f"bad position field {text!r}") from None
    if not math.isfinite(v) or v > (90.0 if degree_digits == 2 else 180.0):
        raise NmeaError(f"position field out of range: {text!r}")
    return -v if hemisphere == hemispheres[1] else v


def steer_target(fields: list[str]) -> SteerTarget | None:
    """An RMB's destination; None when its status is V (no active leg)."""
    if len(fields) < 13:
        raise NmeaError(f"RMB has {len(fields)} fields, not 13 or 14")
    if fields[0] != "A":
        return None
    return SteerTarget(fields[4], _angle(fields[5], fields[6], 2, "NS"),
                       _angle(fields[7], fields[8], 3, "EW"), fields[12] == "A")
