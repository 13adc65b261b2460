"""`fleet serve` against MAVProxy, scripted through its stdin over one vessel's TCP port
(ArduPilot SITL's 5760 + 10 i layout): it sees the vehicle and its mode, changes the mode,
arms and lists the waypoints of the vessel's route."""

import os
import re
import subprocess
import sys
import time
from pathlib import Path

from serving import Served

SCENARIO = """
name: mavproxy
duration: 3600
vessels:
  - id: eb
    type: egoboat
    start: {engine_running: false}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {x: -30}
    route: {waypoints: [[-30, 40], [10, 40], [10, 0]]}
"""
MAVPROXY = str(Path(sys.executable).with_name("mavproxy.py"))


def drive_mavproxy(served, folder, commands=(("mode HOLD", 3), ("arm throttle", 3),
                                             ("wp list", 4), ("param show WP_RADIUS", 2))) -> str:
    """MAVProxy on vessel 1's TCP port, commands (and a pause after each, s) on its stdin;
    what it printed."""
    env = dict(os.environ, MAVLINK20="1")
    mp = subprocess.Popen(
        [MAVPROXY, f"--master=tcp:127.0.0.1:{served.tcp_base + 10}", "--target-system=2",
         "--nowait", "--no-state"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=env, cwd=folder)
    try:
        time.sleep(6)  # heartbeat, parameters
        for command, pause in commands:
            mp.stdin.write(command + "\n")
            mp.stdin.flush()
            time.sleep(pause)
    finally:
        mp.terminate()
        try:
            out, _ = mp.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            mp.kill()
            out, _ = mp.communicate()
    return out


def test_mavproxy_sees_the_vehicle_changes_mode_arms_and_lists_waypoints(tmp_path):
    served = Served(SCENARIO, tmp_path, 2)
    try:
        out = drive_mavproxy(served, tmp_path)
    finally:
        code, served_out = served.stop()  # whatever MAVProxy did
    assert "Detected vehicle 2:1" in out, out
    assert re.search(r"Received \d+ parameters", out), out
    assert "AUTO>" in out  # the vessel started on its route: MAVProxy's prompt shows AUTO
    # SYS_STATUS's geofence health bit is set unless a fence is breached, as ArduPilot's
    # (MAVProxy's fence module took its absence for a breach)
    assert "fence breach" not in out, out
    assert "DO_SET_MODE: ACCEPTED" in out and "HOLD>" in out, out
    assert "COMPONENT_ARM_DISARM: ACCEPTED" in out, out
    rows = re.findall(r"^\d+ \d+ (\d+\.\d+) (\d+\.\d+) ", out, re.MULTILINE)
    assert len(rows) == 4, out  # home and the three waypoints of the route
    assert re.search(r"WP_RADIUS\s+8\.0", out), out
    assert code == 0, served_out


def test_mavproxy_loads_and_lists_a_fence_and_sees_the_breach_when_it_is_enabled(tmp_path):
    """MAVProxy's fence module uploads a polygon from a file (mission type 1) and reads it
    back; the fence lies away from the boat, so FENCE_ENABLE makes a breach: the vehicle says
    so and goes RTL (FENCE_ACTION 1), and MAVProxy reads SYS_STATUS as enabled, then
    breached; its rally module lists the (empty) rally points."""
    square = [(57.6765, 11.8395), (57.6765, 11.8405), (57.6755, 11.8405), (57.6755, 11.8395)]
    lines = ["QGC WPL 110"] + [f"{k}\t0\t0\t5001\t4\t0\t0\t0\t{la}\t{lo}\t0\t1"
                               for k, (la, lo) in enumerate(square)]
    (tmp_path / "fence.txt").write_text("\n".join(lines) + "\n")
    served = Served(SCENARIO, tmp_path, 2)
    try:
        out = drive_mavproxy(served, tmp_path, (
            ("fence load fence.txt", 4), ("fence list", 4), ("param set FENCE_ENABLE 1", 4),
            ("rally list", 3)))
    finally:
        code, served_out = served.stop()
    assert "Loaded 4 fence items" in out, out
    assert "Sent all 4 fence items" in out, out
    assert out.count("57.6765") >= 2 and out.count("11.8405") >= 2, out  # listed back
    before, enabled, after = out.partition("fence enabled")
    assert enabled and "fence breach" not in before, out
    assert "AP: Fence breach: RTL" in out and "fence breach" in after and "RTL>" in after, out
    assert "Requesting 0 rally items" in out, out
    assert code == 0, served_out
