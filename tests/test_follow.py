"""Follow-me: a follower keeps its distance and angle behind a leader; convoys."""

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import scenario

from fleet.apps.run import run_scenario

pytestmark = pytest.mark.boundscheck  # also run with NUMBA_BOUNDSCHECK=1

LEADER_AND_FOLLOWER = """
name: follow
duration: 150
vessels:
  - id: eb
    type: egoboat
    start: {{speed_mps: 5}}
    route: {{waypoints: [[300, 0], [400, 150], [600, 150]]}}
    autopilot: {{r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}}
  - id: rr
    type: rescuerunner
    start: {{x: -60, y: -10, speed_mps: 3}}
    follow: {{leader: eb, distance_m: {d}, angle_deg: {a}}}
    autopilot: {{r_a_m: 10, v_max_mps: 10}}
"""


def tracks(folder):
    t = pq.read_table(folder / "tracks.parquet")
    vessel = np.array(t.column("vessel").to_pylist())
    return {k: {c: t.column(c).to_numpy()[vessel == k] for c in ("t", "x", "y", "psi")}
            for k in np.unique(vessel)}


@pytest.mark.parametrize(("distance", "angle"), [(25, 180), (30, 225)])
def test_follower_holds_its_station_behind_the_leader(tmp_path, distance, angle):
    result = run_scenario(scenario(LEADER_AND_FOLLOWER.format(d=distance, a=angle)), tmp_path)
    tr = tracks(tmp_path)
    lead, fol = tr["eb"], tr["rr"]
    settled = lead["t"] > 30.0  # after catching up from its start 60 m back
    rel = np.stack((fol["x"] - lead["x"], fol["y"] - lead["y"]), axis=1)[settled]
    dist = np.hypot(rel[:, 0], rel[:, 1])
    # bearing of the follower from the leader's bow, clockwise
    bearing = np.degrees(np.arctan2(rel[:, 1], rel[:, 0]) - lead["psi"][settled]) % 360
    assert np.median(dist) == pytest.approx(distance, rel=0.25)
    assert np.median(np.abs((bearing - angle + 180) % 360 - 180)) < 20.0
    m = result.metrics["vessels"]["rr"]
    assert "mean_follow_distance_m" in m
    assert m["waypoints_total"] > 20  # breadcrumbs dropped by the leader
    assert m["waypoints_reached"] > 0.8 * m["waypoints_total"]
    assert "mean_follow_distance_m" not in result.metrics["vessels"]["eb"]


def test_convoy_a_follower_can_lead(tmp_path):
    text = LEADER_AND_FOLLOWER.format(d=25, a=180) + """
  - id: rr2
    type: rescuerunner
    start: {x: -90, speed_mps: 3}
    follow: {leader: rr, distance_m: 20, angle_deg: 180}
    autopilot: {r_a_m: 10, v_max_mps: 10}
"""
    run_scenario(scenario(text), tmp_path)
    tr = tracks(tmp_path)
    settled = tr["rr"]["t"] > 40.0
    gap = np.hypot(tr["rr2"]["x"] - tr["rr"]["x"], tr["rr2"]["y"] - tr["rr"]["y"])[settled]
    # the second follower trails a trail that itself weaves a little: looser than the first
    assert np.median(gap) == pytest.approx(20, rel=0.4)
