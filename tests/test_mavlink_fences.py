"""Geofences and rally points on `fleet serve`, as ArduPilot Rover keeps them: a fence
uploaded and read back with MAVSDK's Geofence plugin, rally points with pymavlink (mission
type 2), and a Rescuerunner that runs out of its fence turned back by FENCE_ACTION to the
nearest rally point, with FENCE_STATUS, SYS_STATUS and events.jsonl telling; a fence that
crosses itself or miscounts its vertices is refused."""

from __future__ import annotations

import json
import math
import time

import pytest
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.geofence.geofence import (
    Circle,
    FenceType,
    Geofence,
    GeofenceData,
    Point,
    Polygon,
)
from serving import Served, mavutil, until, wait_for

from links.mavlink import Mode

M = mavutil.mavlink
M_PER_DEG = 111_320.0
SPEEDUP = 4.0
JET = """
name: fenced
duration: 3600
vessels:
  - id: rr
    type: rescuerunner
    start: {speed_mps: 6}
    route: {waypoints: [[3000, 0]]}
    autopilot: {v_max_mps: 6}
"""


def at(here: tuple[float, float], north_m: float, east_m: float) -> tuple[float, float]:
    lat = here[0] + north_m / M_PER_DEG
    return lat, here[1] + east_m / (M_PER_DEG * math.cos(math.radians(lat)))


def metres_from(here: tuple[float, float], lat: float, lon: float) -> float:
    return math.hypot((lat - here[0]) * M_PER_DEG,
                      (lon - here[1]) * M_PER_DEG * math.cos(math.radians(here[0])))


@pytest.fixture
def fleet(tmp_path):
    served = Served(JET, tmp_path, 1, speedup=SPEEDUP)
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    tcp = None
    try:
        sdk.add_any_connection(f"udpin://127.0.0.1:{served.gcs_port}")
        tcp = mavutil.mavlink_connection(f"tcp:127.0.0.1:{served.tcp_base}", source_system=254,
                                         autoreconnect=False)
        yield served, sdk, tcp
    finally:
        if tcp is not None:
            tcp.close()
        sdk.destroy()
        served.stop()


def upload(conn, mission_type: int, items, said: list | None = None) -> int:
    """items [(command, param1, lat, lon)]: the MISSION_ACK's type; the STATUSTEXTs that came
    before it into said."""
    conn.mav.mission_count_send(1, 1, len(items), mission_type)
    for seq, (command, p1, lat, lon) in enumerate(items):
        asked = wait_for(conn, "MISSION_REQUEST_INT", 5, 1, lambda m, k=seq: m.seq == k)
        assert asked is not None and asked.mission_type == mission_type, seq
        conn.mav.mission_item_int_send(1, 1, seq, M.MAV_FRAME_GLOBAL_INT, command, 0, 1, p1, 0,
                                       0, 0, round(lat * 1e7), round(lon * 1e7), 0,
                                       mission_type)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["MISSION_ACK", "STATUSTEXT"], blocking=True, timeout=0.5)
        if m is None or m.get_srcSystem() != 1:
            continue
        if m.get_type() == "MISSION_ACK":
            return m.type
        if said is not None:
            said.append(m.text)
    raise AssertionError("no MISSION_ACK")


def param(conn, name: str, value: float) -> None:
    conn.mav.param_set_send(1, 1, name.encode(), value, M.MAV_PARAM_TYPE_REAL32)
    got = wait_for(conn, "PARAM_VALUE", 5, 1, lambda m: m.param_id == name)
    assert got is not None and got.param_value == value


def test_a_boat_that_runs_out_of_its_fence_returns_to_the_nearest_rally_point(fleet):
    served, sdk, tcp = fleet
    assert until(lambda: sdk.system_count() == 1, 20)
    system = sdk.get_systems()[0]
    assert wait_for(tcp, "HEARTBEAT", 10, 1) is not None
    tcp.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                              M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    version = wait_for(tcp, "AUTOPILOT_VERSION", 5, 1)
    for bit in (M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE, M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY):
        assert version is not None and version.capabilities & bit
    tcp.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.HOLD, 0, 0, 0, 0, 0)
    assert wait_for(tcp, "HEARTBEAT", 5, 1, lambda m: m.custom_mode == Mode.HOLD)
    time.sleep(40 / SPEEDUP)  # on its circle
    p = wait_for(tcp, "GLOBAL_POSITION_INT", 5, 1)
    here = (p.lat / 1e7, p.lon / 1e7)

    # The fence: a box 200 m either side, from 200 m south to 300 m north, less a circle.
    corners = [at(here, n, e) for n, e in ((-200, -200), (300, -200), (300, 200), (-200, 200))]
    shoal = at(here, 100, 150)
    fence = GeofenceData(polygons=[Polygon([Point(a, b) for a, b in corners], FenceType.INCLUSION)],
                         circles=[Circle(Point(*shoal), 30.0, FenceType.EXCLUSION)])
    Geofence(system).upload_geofence(fence)
    back = Geofence(system).download_geofence()
    assert len(back.polygons) == 1 and len(back.polygons[0].points) == 4
    assert back.polygons[0].fence_type == FenceType.INCLUSION
    for got, sent in zip(back.polygons[0].points, corners, strict=True):
        assert metres_from(sent, got.latitude_deg, got.longitude_deg) < 0.1
    assert len(back.circles) == 1 and back.circles[0].radius == pytest.approx(30.0)

    # Rally points: one inside the fence, one 50 km off (kept, and beyond RALLY_LIMIT_KM).
    rally = at(here, 150, -100)
    far = at(here, 50_000, 0)
    assert upload(tcp, M.MAV_MISSION_TYPE_RALLY, [(M.MAV_CMD_NAV_RALLY_POINT, 0, *rally),
                                                  (M.MAV_CMD_NAV_RALLY_POINT, 0, *far)]) \
        == M.MAV_MISSION_ACCEPTED
    tcp.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_RALLY)
    count = wait_for(tcp, "MISSION_COUNT", 5, 1)
    assert count is not None and count.count == 2 and count.mission_type == 2

    param(tcp, "RALLY_INCL_HOME", 0)  # home is nearer, but the rally point is where to go
    param(tcp, "FENCE_TYPE", 4)  # the uploaded zones only
    param(tcp, "FENCE_ACTION", 1)  # RTL
    param(tcp, "FENCE_ENABLE", 1)
    status = wait_for(tcp, "SYS_STATUS", 5, 1)
    fence_bit = M.MAV_SYS_STATUS_GEOFENCE
    assert status.onboard_control_sensors_present & fence_bit
    assert status.onboard_control_sensors_enabled & fence_bit
    assert status.onboard_control_sensors_health & fence_bit  # inside: healthy
    assert wait_for(tcp, "FENCE_STATUS", 5, 1, lambda m: m.breach_status == 0) is not None

    # Off north on its route, out through the fence 300 m on.
    tcp.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.AUTO, 0, 0, 0, 0, 0)
    text = wait_for(tcp, "STATUSTEXT", 200 / SPEEDUP, 1, lambda m: "Fence breach" in m.text)
    assert text is not None and "RTL" in text.text
    assert wait_for(tcp, "HEARTBEAT", 5, 1, lambda m: m.custom_mode == Mode.RTL) is not None
    out = wait_for(tcp, "FENCE_STATUS", 5, 1, lambda m: m.breach_status == 1)
    assert out is not None and out.breach_count == 1 and out.breach_type == M.FENCE_BREACH_BOUNDARY
    assert not wait_for(tcp, "SYS_STATUS", 5, 1).onboard_control_sensors_health & fence_bit

    def at_rally(m):
        return metres_from(rally, m.lat / 1e7, m.lon / 1e7) < 30.0

    assert wait_for(tcp, "GLOBAL_POSITION_INT", 300 / SPEEDUP, 1, at_rally) is not None
    assert wait_for(tcp, "FENCE_STATUS", 5, 1, lambda m: m.breach_status == 0) is not None
    code, log = served.stop()
    assert code == 0, log
    events = [json.loads(line) for line in
              (served.out / "events.jsonl").read_text(encoding="utf-8").splitlines()]
    breaches = [e for e in events if e["type"] == "fence_breach"]
    assert len(breaches) == 1 and breaches[0]["action"] == "rtl" and breaches[0]["vessel"] == "rr"


def test_a_fence_that_crosses_itself_or_miscounts_is_refused(fleet):
    served, _, tcp = fleet
    assert wait_for(tcp, "HEARTBEAT", 10, 1) is not None
    p = wait_for(tcp, "GLOBAL_POSITION_INT", 5, 1)
    here = (p.lat / 1e7, p.lon / 1e7)
    vertex = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    bow_tie = [at(here, n, e) for n, e in ((0, 0), (100, 100), (100, 0), (0, 100))]
    said = []
    assert upload(tcp, M.MAV_MISSION_TYPE_FENCE, [(vertex, 4, *c) for c in bow_tie], said) \
        == M.MAV_MISSION_INVALID
    assert any("crosses itself" in text for text in said), said
    square = [at(here, n, e) for n, e in ((0, 0), (100, 0), (100, 100), (0, 100))]
    assert upload(tcp, M.MAV_MISSION_TYPE_FENCE, [(vertex, 5, *c) for c in square]) \
        == M.MAV_MISSION_INVALID  # says five vertices, sends four
    tcp.mav.mission_request_list_send(1, 1, M.MAV_MISSION_TYPE_FENCE)
    count = wait_for(tcp, "MISSION_COUNT", 5, 1)
    assert count is not None and count.count == 0  # nothing kept
    assert upload(tcp, M.MAV_MISSION_TYPE_FENCE, [(vertex, 4, *c) for c in square]) \
        == M.MAV_MISSION_ACCEPTED
    assert served.proc.poll() is None
