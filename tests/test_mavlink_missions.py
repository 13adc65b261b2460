"""`fleet serve` runs missions and holds position as ArduPilot Rover does, checked with a real
pymavlink GCS on loopback: a water jet that cannot stop holds and loiters within a small
circle, a mission's hold time, acceptance radius, speed and return to launch are flown as
uploaded, a jump loop with nothing to drive to ends, item 0 is home, answers go back on the
link the request came on, and the heartbeat reports the mode in effect."""

from __future__ import annotations

import math
import socket
import time

from serving import bridged, mavutil, wait_for

from links.mavlink import Mode

M = mavutil.mavlink
M_PER_DEG = 111_320.0
JET = """
name: jet
duration: 3600
vessels:
  - id: rr
    type: rescuerunner
    start: {speed_mps: 8}
    route: {waypoints: [[3000, 0]]}
    autopilot: {v_max_mps: 8}
"""
SPEEDUP = 8.0


def metres(a, b) -> tuple[float, float]:
    """North, east of GLOBAL_POSITION_INT-like b from a (lat, lon in 1e-7 degrees)."""
    north = (b[0] - a[0]) / 1e7 * M_PER_DEG
    return north, (b[1] - a[1]) / 1e7 * M_PER_DEG * math.cos(math.radians(a[0] / 1e7))


def track(gcs, sim_s: float, sysid: int = 1) -> list[tuple[float, float, float]]:
    """(lat_e7, lon_e7, speed m/s) of the vessel over sim_s simulated seconds."""
    out = []
    deadline = time.monotonic() + sim_s / SPEEDUP
    while time.monotonic() < deadline:
        m = wait_for(gcs, "GLOBAL_POSITION_INT", 2, sysid)
        if m is not None:
            out.append((m.lat, m.lon, math.hypot(m.vx, m.vy) / 100))
    return out


def entered(gcs, mode: int, sysid: int = 1) -> tuple[int, int]:
    """Set mode; where the vessel was when it came into effect."""
    gcs.mav.command_long_send(sysid, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, mode, 0, 0, 0, 0, 0)
    assert wait_for(gcs, "HEARTBEAT", 5, sysid, lambda m: m.custom_mode == mode) is not None
    here = wait_for(gcs, "GLOBAL_POSITION_INT", 5, sysid)
    return here.lat, here.lon


def farthest_m(centre, points) -> tuple[float, float]:
    """The nearest and farthest the points are from centre."""
    d = [math.hypot(*metres(centre, p)) for p in points]
    return min(d), max(d)


def test_hold_and_loiter_keep_a_running_jet_within_its_turning_circle(served):
    """At 8 m/s, then HOLD: a jet idling runs on at 2.1 m/s (fleet's HOLD once did, 76 m in
    25 s); now it circles where HOLD came, as tight as it turns (the Rescuerunner's idle
    turning circle is 34 m across: docs/vessels.md). LOITER does the same on LOIT_RADIUS, and
    GUIDED before it is given a point as HOLD (fleet's ran on at 2.2 m/s)."""
    s = served(JET, 1, speedup=SPEEDUP)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 10, 1) is not None
    centre = entered(gcs, Mode.HOLD)
    track(gcs, 40)  # the run at 8 m/s carried on, and turned into the circle
    held = track(gcs, 80)
    assert farthest_m(centre, held)[1] < 30.0
    assert max(p[2] for p in held) < 4.5

    gcs.mav.param_set_send(1, 1, b"LOIT_RADIUS", 40.0, M.MAV_PARAM_TYPE_REAL32)
    assert wait_for(gcs, "PARAM_VALUE", 5, 1, lambda m: m.param_id == "LOIT_RADIUS")
    centre = entered(gcs, Mode.LOITER)
    track(gcs, 60)
    nearest, farthest = farthest_m(centre, track(gcs, 80))
    assert 30.0 < nearest and farthest < 50.0  # on its 40 m circle

    centre = entered(gcs, Mode.GUIDED)  # no point yet: it holds as HOLD does
    track(gcs, 30)
    assert farthest_m(centre, track(gcs, 60))[1] < 30.0


def mission(gcs, items, sysid=1):
    """Upload items [(command, frame, p1..p4, lat_e7, lon_e7)] after home at item 0."""
    gcs.mav.mission_count_send(sysid, 1, len(items), M.MAV_MISSION_TYPE_MISSION)
    for seq, (cmd, frame, p1, p2, p3, p4, lat, lon) in enumerate(items):
        asked = wait_for(gcs, "MISSION_REQUEST_INT", 5, sysid, lambda m, k=seq: m.seq == k)
        assert asked is not None, seq
        gcs.mav.mission_item_int_send(sysid, 1, seq, frame, cmd, int(seq == 0), 1, p1, p2, p3,
                                      p4, lat, lon, 0, M.MAV_MISSION_TYPE_MISSION)
    ack = wait_for(gcs, "MISSION_ACK", 5, sysid)
    assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED


def offset(here, north_m: float, east_m: float = 0.0) -> tuple[int, int]:
    lat = here[0] + round(north_m / M_PER_DEG * 1e7)
    return lat, here[1] + round(east_m / (M_PER_DEG * math.cos(math.radians(lat / 1e7))) * 1e7)


WP, REL = M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def flown(gcs, sim_s: float):
    """A mission watched until "Mission Complete" (or sim_s simulated seconds): the items
    reached {seq: (t, position)}, the STATUSTEXTs, and [(t, speed, position)]; t in
    simulated seconds (wall x SPEEDUP)."""
    reached, texts, speeds = {}, [], []
    deadline = time.monotonic() + sim_s / SPEEDUP
    while time.monotonic() < deadline and "Mission Complete" not in texts:
        m = gcs.recv_match(type=["MISSION_ITEM_REACHED", "STATUSTEXT", "GLOBAL_POSITION_INT"],
                           blocking=True, timeout=1)
        if m is None or m.get_srcSystem() != 1:
            continue
        now = time.monotonic() * SPEEDUP
        if m.get_type() == "MISSION_ITEM_REACHED":
            reached.setdefault(m.seq, (now, speeds[-1][2] if speeds else None))
        elif m.get_type() == "STATUSTEXT":
            texts.append(m.text)
        else:
            speeds.append((now, math.hypot(m.vx, m.vy) / 100, (m.lat, m.lon)))
    return reached, texts, speeds


def test_a_mission_with_hold_time_radius_speed_and_return_to_launch(served):
    """QGC's order: uploaded in HOLD (DO_CHANGE_SPEED first), then MISSION_START. The legs run
    at 2.5 m/s, not WP_SPEED (fleet once ran them at WP_SPEED); the first waypoint holds 6 s;
    the second counts as reached 20 m off (its param2); RTL drives home, then "Mission
    Complete" and HOLD (fleet once stayed in AUTO 455 m from home)."""
    s = served(JET, 1, speedup=SPEEDUP)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 10, 1) is not None
    entered(gcs, Mode.HOLD)
    track(gcs, 60)  # settled on its circle
    here = wait_for(gcs, "GLOBAL_POSITION_INT", 5, 1)
    here = (here.lat, here.lon)
    gcs.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_HOME, 0, 1, 0, 0, 0, 0, 0, 0)
    assert wait_for(gcs, "HOME_POSITION", 5, 1) is not None
    wp1, wp2 = offset(here, 150, 60), offset(here, 250, -40)
    mission(gcs, [(WP, REL, 0, 0, 0, 0, *here),
                  (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, 1, 2.5, -1, 0, 0, 0),
                  (WP, REL, 6, 0, 0, 0, *wp1),
                  (WP, REL, 0, 20, 0, 0, *wp2),
                  (M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_FRAME_MISSION, 0, 0, 0, 0, 0, 0)])
    gcs.mav.command_long_send(1, 1, M.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
    assert wait_for(gcs, "HEARTBEAT", 5, 1, lambda m: m.custom_mode == Mode.AUTO) is not None

    reached, texts, speeds = flown(gcs, 600)
    assert "Mission Complete" in texts, (texts, reached)
    assert sorted(reached) == [1, 2, 3, 4]  # the speed as it ran, then the navigation
    assert wait_for(gcs, "HEARTBEAT", 5, 1, lambda m: m.custom_mode == Mode.HOLD) is not None
    # The legs at 2.5 m/s (the jet's idle is 2.1): nowhere near WP_SPEED's 8.
    t_wp1 = reached[2][0]
    cruise = [v for t, v, _ in speeds if t_wp1 + 10 < t < reached[3][0] - 5]
    assert cruise and max(cruise) < 3.5
    # Six seconds held at the first waypoint: its arrival is the first point within its
    # radius; MISSION_ITEM_REACHED came after the hold.
    arrived = min(t for t, _, p in speeds if math.hypot(*metres(wp1, p)) < 10.0)
    assert t_wp1 - arrived >= 5.5
    # The second waypoint's 20 m radius: reached from about 20 m off.
    assert math.hypot(*metres(wp2, reached[3][1])) < 25.0
    assert math.hypot(*metres(wp2, reached[3][1])) > 8.0
    # Home at the end.
    assert math.hypot(*metres(here, reached[4][1])) < 15.0


def test_a_timed_loiter_and_a_distance_condition(served):
    """CONDITION_DISTANCE holds back the speed change after it until the boat is within 40 m
    of the waypoint it drives to; NAV_LOITER_TIME circles its point on its 25 m radius for
    25 s, then the mission goes on (fleet once accepted these and skipped them)."""
    s = served(JET, 1, speedup=SPEEDUP)
    gcs = s.gcs()
    p = wait_for(gcs, "GLOBAL_POSITION_INT", 10, 1)
    here = (p.lat, p.lon)
    a, b, c = offset(here, 150), offset(here, 300), offset(here, 400)
    mission(gcs, [(WP, REL, 0, 0, 0, 0, *here),
                  (WP, REL, 0, 0, 0, 0, *a),
                  (M.MAV_CMD_CONDITION_DISTANCE, M.MAV_FRAME_MISSION, 40, 0, 0, 0, 0, 0),
                  (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, 1, 3.0, -1, 0, 0, 0),
                  (M.MAV_CMD_NAV_LOITER_TIME, REL, 25, 0, 25, 0, *b),
                  (WP, REL, 0, 0, 0, 0, *c)])  # uploaded in AUTO: run at once
    reached, texts, speeds = flown(gcs, 400)
    assert "Mission Complete" in texts, (texts, reached)
    assert sorted(reached) == [1, 2, 3, 4, 5]  # the condition and the speed as they ran

    t_a = reached[1][0]

    def speed_at(lo_m, hi_m):  # speeds on the way to a, lo..hi metres from it
        return [v for t, v, q in speeds if t < t_a and lo_m < math.hypot(*metres(a, q)) < hi_m]

    assert min(v for t, v, q in speeds[:len(speeds) // 8]) > 6.0  # WP_SPEED's 8 at first
    slowed = [v for t, v, q in speeds if t_a + 15 < t < reached[4][0] - 40]
    assert slowed and max(slowed) < 4.0  # 3 m/s, from 40 m before a
    assert speed_at(60, 100) and min(speed_at(60, 100)) > 5.0  # not before
    # The loiter: 25 s on its circle about b, then on to c.
    on_circle = [t for t, _, q in speeds if 15 < math.hypot(*metres(b, q)) < 35]
    assert reached[4][0] - min(on_circle) >= 24.0
    late = [q for t, _, q in speeds if min(on_circle) + 5 < t < reached[4][0]]
    assert all(math.hypot(*metres(b, q)) < 40.0 for q in late)


def test_jumps_that_never_reach_a_waypoint_end_the_mission_and_item_0_is_home(served):
    """Item 0 is home even when marked current (MAVProxy's `wp load` sends it so; fleet once
    flew it as a waypoint 150 m away); a DO_JUMP to itself for ever, with nothing to drive to
    in the loop, ends the mission after its one waypoint, as ArduPilot's jump search does;
    a CONDITION_DELAY longer than the leg holds back the speed change after it for good."""
    s = served(JET, 1, speedup=SPEEDUP)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 10, 1) is not None
    here = wait_for(gcs, "GLOBAL_POSITION_INT", 5, 1)
    here = (here.lat, here.lon)
    decoy = offset(here, -150)  # item 0: a home that is not where the boat is
    wp = offset(here, 120, 40)
    mission(gcs, [(WP, REL, 0, 0, 0, 0, *decoy),
                  (WP, REL, 0, 0, 0, 0, *wp),
                  (M.MAV_CMD_CONDITION_DELAY, M.MAV_FRAME_MISSION, 20, 0, 0, 0, 0, 0),
                  (M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_FRAME_MISSION, 1, 500, -1, 0, 0, 0),
                  (M.MAV_CMD_DO_JUMP, M.MAV_FRAME_MISSION, 4, -1, 0, 0, 0, 0)])
    gcs.mav.mission_request_int_send(1, 1, 0, M.MAV_MISSION_TYPE_MISSION)
    home = wait_for(gcs, "MISSION_ITEM_INT", 5, 1)
    assert home is not None and home.seq == 0
    assert abs(home.x - decoy[0]) > 1000  # read back as home, not as the item sent
    gcs.mav.command_long_send(1, 1, M.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
    first, fastest = None, 0.0
    deadline = time.monotonic() + 120 / SPEEDUP + 30
    while first is None and time.monotonic() < deadline:
        m = gcs.recv_match(type=["MISSION_ITEM_REACHED", "GLOBAL_POSITION_INT"], blocking=True,
                           timeout=1)
        if m is not None and m.get_srcSystem() == 1:
            if m.get_type() == "MISSION_ITEM_REACHED":
                first = m
            else:
                fastest = max(fastest, math.hypot(m.vx, m.vy) / 100)
    assert first is not None and first.seq == 1  # not item 0
    assert fastest < 9.0  # WP_SPEED's 8 m/s: the 500 (taken as 20) waited on the delay
    done = wait_for(gcs, "STATUSTEXT", 10, 1, lambda m: m.text == "Mission Complete")
    assert done is not None
    assert wait_for(gcs, "HEARTBEAT", 5, 1, lambda m: m.custom_mode == Mode.HOLD) is not None
    assert s.proc.poll() is None  # no hang, no crash: the server goes on


BRIDGED_OUT_OF_RANGE = bridged("out-of-range", drop_pct=100)


def test_the_heartbeat_shows_the_mode_in_effect_and_acks_go_back_on_their_link(served):
    """A mode change to a Rescuerunner the link cannot reach: its heartbeat keeps the mode the
    boat is in, and the command is answered FAILED after 10 s (fleet once showed the new mode
    at once). A command from a TCP client is answered on that connection only (fleet once sent
    the ACK to the UDP GCS as well)."""
    s = served(BRIDGED_OUT_OF_RANGE, 2, speedup=2.0)
    gcs = s.gcs()
    first = wait_for(gcs, "HEARTBEAT", 20, 2)
    assert first is not None
    before = first.custom_mode
    tcp = mavutil.mavlink_connection(f"tcp:127.0.0.1:{s.tcp_base + 10}", source_system=254,
                                     autoreconnect=False)
    try:
        assert wait_for(tcp, "HEARTBEAT", 10, 2) is not None
        tcp.mav.command_long_send(2, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.MANUAL, 0, 0, 0, 0, 0)
        results, modes = [], []
        deadline = time.monotonic() + 12 / 2.0 + 5
        while time.monotonic() < deadline and M.MAV_RESULT_FAILED not in results:
            m = tcp.recv_match(type=["COMMAND_ACK", "HEARTBEAT"], blocking=True, timeout=0.5)
            if m is None or m.get_srcSystem() != 2:
                continue
            if m.get_type() == "COMMAND_ACK":
                results.append(m.result)
            else:
                modes.append(m.custom_mode)
        assert results[-1] == M.MAV_RESULT_FAILED
        assert modes and set(modes) == {before}  # never MANUAL
        # The UDP GCS saw none of it.
        seen = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
        while seen is not None and seen.command != M.MAV_CMD_DO_SET_MODE:
            seen = gcs.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0)
        assert seen is None
    finally:
        tcp.close()
    with socket.create_connection(("127.0.0.1", s.tcp_base + 10), timeout=5):
        pass  # the server still takes connections
    code, out = s.stop()
    assert code == 0, out


def heading_deg(gcs, sysid: int = 1) -> float:
    return wait_for(gcs, "VFR_HUD", 5, sysid).heading


def turned_deg(a: float, b: float) -> float:
    """b's heading from a's, -180..180, + to starboard."""
    return (b - a + 180.0) % 360.0 - 180.0


def test_acro_and_simple_steer_from_the_sticks_and_smart_rtl_drives_back(served):
    """ACRO: full starboard stick turns the boat to starboard, centred it holds on; SIMPLE:
    the stick to starboard is 90 deg from the heading SIMPLE came in on; SMART_RTL: back the
    way it came, through where it has been, to where it began (fleet refused all three)."""
    s = served(JET, 1, speedup=SPEEDUP)
    gcs = s.gcs()
    start = wait_for(gcs, "GLOBAL_POSITION_INT", 10, 1)
    start = (start.lat, start.lon)
    track(gcs, 25)  # north on its route, about 200 m
    midway = wait_for(gcs, "GLOBAL_POSITION_INT", 5, 1)
    midway = (midway.lat, midway.lon)
    track(gcs, 25)

    entered(gcs, Mode.ACRO)
    before = heading_deg(gcs)
    gcs.mav.manual_control_send(1, 0, 1000, 600, 0, 0)  # full starboard, 60 % speed
    track(gcs, 6)
    turned = turned_deg(before, heading_deg(gcs))
    assert turned > 30.0  # to starboard, about as fast as the jet turns
    gcs.mav.manual_control_send(1, 0, 0, 600, 0, 0)  # centred
    track(gcs, 4)
    steady = heading_deg(gcs)
    track(gcs, 6)
    assert abs(turned_deg(steady, heading_deg(gcs))) < 10.0

    entered(gcs, Mode.SIMPLE)
    forward = heading_deg(gcs)
    gcs.mav.manual_control_send(1, 0, 1000, 0, 0, 0)  # stick to starboard: east of "forward"
    track(gcs, 20)
    assert abs(turned_deg(forward + 90.0, heading_deg(gcs))) < 20.0

    entered(gcs, Mode.SMART_RTL)
    back = track(gcs, 200)
    assert min(math.hypot(*metres(midway, p)) for p in back) < 15.0  # the way it came
    assert min(math.hypot(*metres(start, p)) for p in back) < 25.0  # to where it began
    assert wait_for(gcs, "HEARTBEAT", 5, 1).custom_mode == Mode.SMART_RTL
    code, out = s.stop()
    assert code == 0, out
