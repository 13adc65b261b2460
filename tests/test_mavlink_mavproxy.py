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


def drive_mavproxy(served, folder) -> str:
    """MAVProxy on vessel 1's TCP port, a few commands on its stdin; what it printed."""
    env = dict(os.environ, MAVLINK20="1")
    mp = subprocess.Popen(
        [MAVPROXY, f"--master=tcp:127.0.0.1:{served.tcp_base + 10}", "--target-system=2",
         "--nowait", "--no-state"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        env=env, cwd=folder)
    try:
        time.sleep(6)  # heartbeat, parameters
        for command, pause in (("mode HOLD", 3), ("arm throttle", 3), ("wp list", 4),
                               ("param show WP_RADIUS", 2)):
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
