"""Waypoint switching: radius of acceptance, missed-waypoint timeout (Eq. 3.4), slip radius."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import completed, run_in_memory, scenario

from fleet.apps.run import run_scenario

pytestmark = pytest.mark.boundscheck  # also run with NUMBA_BOUNDSCHECK=1

STRAIGHT = """
name: straight
duration: 60
vessels:
  - id: rr
    type: rescuerunner
    start: {speed_mps: 4}
    route: {waypoints: [[50, 0], [100, 10], [150, 0]]}
    autopilot: {r_a_m: 5, v_max_mps: 6}
"""

# A waypoint abeam at close range is unreachable at speed: it must be missed, then the route
# goes on. (The turning circle at 10 m/s is far larger than the 6 m the waypoint is away.)
UNREACHABLE = """
name: unreachable
duration: 60
vessels:
  - id: rr
    type: rescuerunner
    start: {{speed_mps: 10}}
    route: {{waypoints: [[20, 0], [26, 8], [120, 0]]}}
    autopilot: {{r_a_m: 2, v_max_mps: 10, v_min_mps: 10, missed_factor_k: {k}}}
"""


def test_radius_of_acceptance_reaches_every_waypoint(tmp_path):
    result = run_scenario(scenario(STRAIGHT), tmp_path)
    m = result.metrics["vessels"]["rr"]
    assert (m["waypoints_total"], m["waypoints_reached"], m["waypoints_missed"]) == (3, 3, 0)
    events = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    reached = [e for e in events if e["type"] == "waypoint_reached"]
    assert [e["waypoint"] for e in reached] == [0, 1, 2]
    assert all(e["vessel"] == "rr" and e["rule"] == "radius" for e in reached)
    assert reached[0]["t"] < reached[1]["t"] < reached[2]["t"]
    modes = [e for e in events if e["type"] == "mode"]
    assert [m["mode"] for m in modes] == ["route", "hold"]  # hold once the route is done


def test_unreachable_waypoint_is_missed_by_timeout_and_the_route_goes_on():
    m = run_in_memory(UNREACHABLE.format(k=2.0)).metrics["vessels"]["rr"]
    assert m["waypoints_missed"] >= 1
    assert m["waypoints_reached"] + m["waypoints_missed"] == 3


def test_without_the_timeout_the_vessel_circles_its_waypoint_for_ever(tmp_path):
    """The thesis's reason for Eq. 3.4: held at 10 m/s, the boat's turning circle is wider
    than the reach to a waypoint 10 m abeam, and it orbits it."""
    with_timeout = completed(run_scenario(scenario(UNREACHABLE.format(k=2.0)), tmp_path / "k"))
    without = completed(run_scenario(scenario(UNREACHABLE.format(k="null")),
                                     tmp_path / "none"))
    m = without.metrics["vessels"]["rr"]
    assert (m["waypoints_reached"], m["waypoints_missed"]) == (1, 0)  # stuck on the second

    def modes(folder):
        events = [json.loads(x) for x in (folder / "events.jsonl").read_text().splitlines()]
        return [e["mode"] for e in events if e["type"] == "mode"]

    assert modes(tmp_path / "none") == ["route"]  # never done
    assert modes(tmp_path / "k") == ["route", "hold"]  # the timeout lets the route go on
    assert with_timeout.metrics["vessels"]["rr"]["waypoints_missed"] >= 1
    track = pq.read_table(tmp_path / "none" / "tracks.parquet")
    t, x, y = (track.column(c).to_numpy() for c in ("t", "x", "y"))
    late = t > 30
    assert np.hypot(x[late] - 26, y[late] - 8).max() < 40  # circling it, not gone away


def test_slip_radius_takes_a_waypoint_passed_just_outside_r_a(tmp_path):
    text = """
name: slip
duration: 40
vessels:
  - id: rr
    type: rescuerunner
    start: {{speed_mps: 6}}
    route: {{waypoints: [[60, 7], [200, 7]]}}
    autopilot: {{r_a_m: 2, v_max_mps: 6, v_min_mps: 6, switching: {rule}, slip_radius_m: 10,
                 missed_factor_k: null, heading: {{omega_b: 0.1, reference_omega: 0.05}}}}
"""
    # A very sluggish heading loop makes the boat pass the first waypoint a few metres off.
    slip = run_scenario(scenario(text.format(rule="slip")), tmp_path)
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    first = next(e for e in events if e["type"] == "waypoint_reached")
    assert first["waypoint"] == 0 and first["rule"] == "slip_radius"
    assert slip.metrics["vessels"]["rr"]["waypoints_reached"] >= 1
    radius_only = run_in_memory(text.format(rule="radius")).metrics["vessels"]["rr"]
    assert radius_only["waypoints_reached"] == 0
