"""`fleet serve` as an attacker meets it, through real UDP sockets: no single datagram stops a
served fleet (every message type the vehicles handle, with any field values), and a flood on
one vessel's port neither slows the world nor silences the other vessels."""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from serving import RawGcs, Served, mavutil

from links.mavlink import Endpoint, Mode

M = mavutil.mavlink
FLEET_OF_FOUR = """
name: hostile-serve
duration: 86400
vessels:
  - id: eb
    type: egoboat
    route: {waypoints: [[400, 0], [400, 400]]}
  - id: rr1
    type: rescuerunner
    follow: {leader: eb, distance_m: 20}
  - id: rr2
    type: rescuerunner
    start: {x: -40}
    follow: {leader: eb, distance_m: 40}
  - id: rr3
    type: rescuerunner
    start: {y: 60}
    route: {waypoints: [[300, 60]]}
"""
# Fields whose meaning picks the handler's branch: drawn mostly from the values that matter
# (the rest of the time anything), so that the fuzz reaches the branches behind them.
CHOSEN = {"current": [0, 1, 2, 3], "mission_type": [0, 1, 2, 255],
          "frame": [0, 3, 5, 6, 10, 255], "seq": [0, 1, 2, 65535], "count": [0, 1, 2, 65535],
          "command": [16, 17, 20, 21, 176, 178, 179, 192, 400, 410, 511, 512, 520, 0, 65535]}
HANDLED = sorted(name[len("_on_"):].upper() for name in vars(Endpoint)
                 if name.startswith("_on_"))
MODES = {int(m) for m in Mode}
EXTREMES = [math.nan, math.inf, -math.inf, 1e30, -1e30, 214.0, -91.0, 0.0, 57.68, 11.84]


def _field(ftype: str, length: int):
    """Any value of a MAVLink field type: floats with NaN, infinities and extremes."""
    base = ftype.split("[")[0]
    if base in ("float", "double"):
        value = st.one_of(st.sampled_from(EXTREMES), st.floats(
            allow_nan=True, allow_infinity=True, width=32 if base == "float" else 64))
    elif base == "char":
        return st.binary(max_size=length or 1)
    else:
        bits = int("".join(c for c in base if c.isdigit()) or 8)
        lo, hi = (0, 2**bits - 1) if base.startswith("u") else (-(2**(bits - 1)),
                                                                2**(bits - 1) - 1)
        value = st.one_of(st.integers(lo, hi), st.sampled_from([lo, hi, 0, 1, 2]))
    return st.lists(value, min_size=length, max_size=length) if length else value


def any_message(kind: str, target: int):
    """A message of a type the vehicles handle, each field any value of its type; the target
    mostly the vessel, sometimes 0 (all) or another."""
    cls = getattr(M, f"MAVLink_{kind.lower()}_message")
    fields = []
    for name, ftype, length in zip(cls.fieldnames, cls.fieldtypes, cls.array_lengths,
                                   strict=True):
        if name == "target_system":
            fields.append(st.sampled_from([target, target, 0, 77]))
        elif name == "target_component":
            fields.append(st.sampled_from([1, 0, 190]))
        elif name in CHOSEN:
            fields.append(st.one_of(st.sampled_from(CHOSEN[name]), _field(ftype, length)))
        else:
            fields.append(_field(ftype, length))
    return st.tuples(*fields).map(lambda args: cls(*args))


@pytest.fixture(scope="module")
def served_fleet(tmp_path_factory):
    """One fleet of four served for the fuzz (tests/serving.py's Served), with a raw GCS and
    each vessel's address."""
    s = Served(FLEET_OF_FOUR, tmp_path_factory.mktemp("fuzz"), 4)
    gcs = RawGcs(s.gcs_port)
    try:
        yield s, gcs, vessel_addresses(gcs, 4)
    finally:
        gcs.close()
        s.stop()


def vessel_addresses(gcs: RawGcs, n: int) -> dict[int, tuple]:
    gcs.find(n)
    assert len(gcs.where) == n, gcs.where
    return gcs.where


def still_serving(gcs: RawGcs, n: int, seconds: float) -> dict[int, list]:
    """Every vessel's heartbeats and positions over the next seconds."""
    seen: dict[int, list] = {k: [] for k in range(1, n + 1)}
    for m in gcs.receive(seconds):
        if m.get_type() in ("HEARTBEAT", "GLOBAL_POSITION_INT"):
            seen.setdefault(m.get_srcSystem(), []).append(m)
    return seen


def test_a_guided_go_to_off_the_globe_is_refused_and_the_fleet_serves_on(served):
    s = served(FLEET_OF_FOUR, 4)
    gcs = RawGcs(s.gcs_port)
    try:
        where = vessel_addresses(gcs, 4)
        for lat, lon in ((math.nan, math.nan), (214.0, 11.8), (1e30, 1e30), (57.7, math.inf)):
            gcs.send(M.MAVLink_mission_item_message(1, 1, 0, M.MAV_FRAME_GLOBAL, 16, 2, 1, 0, 0,
                                                    0, 0, lat, lon, 0), where[1])
            acks = [m for m in gcs.receive(1.0) if m.get_type() == "MISSION_ACK"]
            assert acks and acks[0].type == M.MAV_MISSION_INVALID, (lat, lon, acks)
        seen = still_serving(gcs, 4, 3.0)
        for sysid in range(1, 5):
            beats = [m for m in seen[sysid] if m.get_type() == "HEARTBEAT"]
            assert len(beats) >= 2, sysid
            assert beats[-1].custom_mode != Mode.GUIDED  # never sent anywhere
    finally:
        gcs.close()
    code, out = s.stop()
    assert code == 0 and "Traceback" not in out, out
    assert "refused (MISSION_ITEM)" in out  # said once on the console, not four times
    assert out.count("refused (MISSION_ITEM)") == 1
    m = s.metrics()
    assert m["status"] == "interrupted" and m["mavlink"][0]["refused"] == 4
    events = [json.loads(x) for x in (s.out / "events.jsonl").read_text().splitlines()]
    assert [e["message"] for e in events if e["type"] == "mavlink_refused"] == ["MISSION_ITEM"]


@pytest.mark.parametrize("kind", HANDLED)
@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture,
                                 HealthCheck.too_slow])
@given(data=st.data())
def test_no_message_of_any_kind_with_any_fields_stops_or_breaks_the_fleet(served_fleet, kind,
                                                                          data):
    s, gcs, where = served_fleet
    for _ in range(data.draw(st.integers(1, 4))):
        sysid = data.draw(st.integers(1, 4))
        msg = data.draw(any_message(kind, sysid))
        try:
            packet = msg.pack(gcs.mav)
        except struct.error:  # fields no GCS could send either (random bytes are below)
            continue
        gcs.sock.sendto(packet, where[sysid])
        gcs.sock.sendto(data.draw(st.binary(max_size=280)), where[sysid])
    time.sleep(0.05)  # a step or two for what it did to show
    assert s.proc.poll() is None


def test_after_the_fuzz_every_vessel_serves_with_a_finite_state_and_a_valid_mode(served_fleet):
    s, gcs, _ = served_fleet
    seen = still_serving(gcs, 4, 3.0)
    for sysid in range(1, 5):
        beats = [m for m in seen[sysid] if m.get_type() == "HEARTBEAT"]
        fixes = [m for m in seen[sysid] if m.get_type() == "GLOBAL_POSITION_INT"]
        assert beats and fixes, sysid
        assert all(b.custom_mode in MODES for b in beats)
        assert all(abs(f.lat) <= 90e7 and abs(f.lon) <= 180e7 and f.lat != 0 for f in fixes)
    code, out = s.stop()
    assert code == 0 and "Traceback" not in out, out
    m = s.metrics()
    assert m["status"] == "interrupted"
    assert sum(v["refused"] for v in m["mavlink"]) > 0  # the fuzz did reach the checks


FLOOD_S = 6.0
FLOODER = """
import os, socket, sys, time
target = ("127.0.0.1", int(sys.argv[1])); stop = time.monotonic() + float(sys.argv[2])
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
junk = [os.urandom(n) for n in (8, 40, 120, 280)]
sent = 0
while time.monotonic() < stop:
    for d in junk * 64:
        s.sendto(d, target)
    sent += 256 * len(junk)
print(sent)
"""


def test_a_flood_on_one_port_keeps_real_time_and_every_vessels_heartbeat(served):
    s = served(FLEET_OF_FOUR, 4)
    gcs = RawGcs(s.gcs_port)
    try:
        where = vessel_addresses(gcs, 4)
        flood = subprocess.Popen([sys.executable, "-c", FLOODER, str(where[1][1]),
                                  str(FLOOD_S)], stdout=subprocess.PIPE, text=True)
        try:
            start = time.monotonic()
            seen = still_serving(gcs, 4, FLOOD_S - 0.5)
            wall = time.monotonic() - start
        finally:
            out, _ = flood.communicate(timeout=30)
        rate = int(out) / FLOOD_S
        assert rate > 100_000, f"the flood was {rate:.0f} datagrams/s"
        for sysid in range(1, 5):
            beats = [m for m in seen[sysid] if m.get_type() == "HEARTBEAT"]
            assert len(beats) >= wall - 1.5, (sysid, len(beats), wall)
        # the world's clock in the vessels' own messages against the wall's
        boot = [m.time_boot_ms for m in seen[2] if m.get_type() == "GLOBAL_POSITION_INT"]
        assert (boot[-1] - boot[0]) / 1000.0 >= 0.9 * (wall - 1.0), (boot[0], boot[-1], wall)
    finally:
        gcs.close()
    code, out = s.stop()
    assert code == 0, out
    dropped = s.metrics()["mavlink"][0]["datagrams_dropped"]
    assert dropped > 0  # the flood past each step's budget, counted


