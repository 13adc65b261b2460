"""fleet serve's and the marine network's scenario sections: the MAVLink endpoints (mavlink),
the NMEA 2000 bus (nmea2000) and NMEA 0183 over IP (nmea0183)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from fleet.schema import LoopbackHostPort, Strict


class MavlinkSettings(Strict):
    """fleet serve's MAVLink endpoints (docs/mavlink.md)."""

    gcs: LoopbackHostPort = Field("127.0.0.1:14550",
                                  description="where every vessel sends its stream")

    tcp_base_port: int = Field(
        5760, ge=0, le=65000, description="vessel i also serves TCP on base + 10 i; 0: none")
    udp_base_port: int = Field(
        0, ge=0, le=65000, description="vessel i's UDP socket on base + i; 0: a port the "
        "system picks")
    signing_passphrase: str | None = Field(
        None, min_length=1, description="MAVLink 2 signing key = SHA-256 of this passphrase "
        "(as MAVProxy's `signing key`); unsigned and wrongly signed commands are dropped")


class Nmea2000Settings(Strict):
    """The vessels' NMEA 2000 bus (docs/marine.md)."""

    interface: Literal["virtual", "udp_multicast", "socketcan"] = Field(
        "virtual", description="python-can's interface: virtual (in this process), "
        "udp_multicast (between processes on this machine), socketcan (a real CAN port)")
    channel: str | None = Field(
        None, min_length=1, description="its channel (default: fleet for virtual, python-can's "
        "group for udp_multicast, can0 for socketcan)")
    log: bool = Field(False, description="write every frame on the bus to can.log (candump -L)")
    gateway: LoopbackHostPort | None = Field(
        None, description="every frame also as Yacht Devices RAW lines over UDP, as a "
        "YDWG-02 Wi-Fi gateway sends them (what Signal K's ydwg02-udp-canboatjs provider reads)")
    first_address: int = Field(
        10, ge=0, le=251, description="the address vessel k prefers: first_address + k "
        "(the claim procedure moves it where another node holds it)")


class Nmea0183Settings(Strict):
    """NMEA 0183 over IP (docs/marine.md): own-ship sentences out, RMB in."""

    address: LoopbackHostPort = Field(
        "127.0.0.1:10110", description="a TCP server there and UDP datagrams to it; vessel k "
        "on PORT + k")
    vessel: str | None = Field(
        None, description="only this vessel, on PORT (default: every vessel)")
    steer: bool = Field(
        False, description="an RMB from a TCP client (a chart plotter's autopilot output) "
        "sends that vessel to its destination in GUIDED (fleet serve)")
    interval_s: float = Field(1.0, gt=0, description="how often the sentences go out")
