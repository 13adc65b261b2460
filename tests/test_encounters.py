"""Encounters (issue 14): closest approaches between vessels reported as uFldCollisionDetect
reports them, on a stepped world, against an independent reference (every pair's range at
every step, no grid), with the pair search and the CPA algebra checked on their own."""

import itertools
import json
import math
import subprocess
import sys

import numpy as np
from conftest import completed, scenario
from hypothesis import example, given, settings
from hypothesis import strategies as st

from fleet.apps.run import Run
from fleet.loop import Callback
from fleet.sim.grid import near_pairs
from fleet.traffic.encounters import cpa_tcpa

# Three pairs meeting head-on, 100 m apart: 4 m abeam (a near miss), 12 m (an encounter) and
# 40 m (nothing); then a follower 10 m behind its leader, wobbling at a steady distance.
PASSING = """
name: passing
duration: 70
vessels:
  - {id: a1, type: rescuerunner, start: {x: 0, y: 0, speed_mps: 5},
     route: {waypoints: [[400, 0]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: a2, type: rescuerunner, start: {x: 300, y: 4, heading_deg: 180, speed_mps: 5},
     route: {waypoints: [[-100, 4]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: b1, type: rescuerunner, start: {x: 0, y: 100, speed_mps: 5},
     route: {waypoints: [[400, 100]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: b2, type: rescuerunner, start: {x: 300, y: 112, heading_deg: 180, speed_mps: 5},
     route: {waypoints: [[-100, 112]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: c1, type: rescuerunner, start: {x: 0, y: 200, speed_mps: 5},
     route: {waypoints: [[400, 200]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: c2, type: rescuerunner, start: {x: 300, y: 240, heading_deg: 180, speed_mps: 5},
     route: {waypoints: [[-100, 240]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: lead, type: egoboat, start: {x: 0, y: 400, speed_mps: 4},
     route: {waypoints: [[400, 400]]}, autopilot: {v_max_mps: 4, v_min_mps: 4}}
  - {id: trail, type: rescuerunner, start: {x: -10, y: 400, speed_mps: 4},
     follow: {leader: lead, distance_m: 10}}
"""


def test_head_on_passes_are_reported_at_their_closest_points_as_every_pair_shows_them(
        tmp_path):
    run = Run(scenario(PASSING), tmp_path)
    w = run.world
    pairs = list(itertools.combinations(range(w.n), 2))
    least = {p: math.inf for p in pairs}  # every pair, every step: the reference

    def look(t):
        for i, j in pairs:
            least[i, j] = min(least[i, j], math.hypot(*(w.eta[i, :2] - w.eta[j, :2])))

    run.loop.add_after("plant", Callback(look))
    m = completed(run.execute(run.sc.duration)).metrics["vessels"]
    events = [e for e in map(json.loads, (tmp_path / "events.jsonl").read_text().splitlines())
              if e["type"] in ("encounter", "near_miss", "collision")]
    ids = run.ids
    reported = {(e["vessel"], e["other"]): e for e in events}
    assert set(reported) == {("a1", "a2"), ("b1", "b2")}, events
    near, enc = reported["a1", "a2"], reported["b1", "b2"]
    assert near["type"] == "near_miss" and enc["type"] == "encounter"
    for e, (i, j) in ((near, (0, 1)), (enc, (2, 3))):
        # the CPA within the step, at most the closest sampled range and hardly below it
        assert least[i, j] - 0.05 <= e["cpa_m"] <= least[i, j]
        assert 25.0 < e["cpa_t"] < 35.0  # 300 m apart at 10 m/s closing
        # reported as the pair opens, each abaft the other's starboard beam
        assert 90.0 < e["bearing_deg"] < 180.0 and 90.0 < e["other_bearing_deg"] < 180.0
    assert 3.0 < near["cpa_m"] <= 6.0 and 6.0 < enc["cpa_m"] <= 20.0
    assert m["a1"]["near_misses"] == m["a2"]["near_misses"] == 1
    assert m["b1"]["encounters"] == 1 and m["b1"]["near_misses"] == 0
    assert m["c1"]["encounters"] == 0 and m["c1"]["closest_approach_m"] is None  # 40 m
    assert m["a1"]["closest_approach_m"] == near["cpa_m"]
    # the follower wobbling about 10 m behind its leader reports nothing
    assert m["trail"]["encounters"] == 0
    assert 7.0 < m["trail"]["closest_approach_m"] < 10.0
    assert least[ids.index("lead"), ids.index("trail")] < 20.0


def test_bad_ranges_are_a_scenario_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(PASSING + "encounters: {encounter_m: 20, near_miss_m: 2, collision_m: 3}\n")
    line = len(PASSING.splitlines()) + 1
    out = subprocess.run([sys.executable, "-m", "fleet", "validate", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{bad}:{line}: encounters:" in out.stderr
    assert "collision_m <= near_miss_m <= encounter_m" in out.stderr


COORD = st.floats(-300, 300, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(COORD, COORD), min_size=0, max_size=40),
       st.floats(1.0, 200.0))
@example(points=[(0.0, 1.0), (0.0, -6.847362352740136e-303)], watch=1.0)  # range rounds to 1
def test_the_grid_finds_exactly_the_pairs_all_pairs_find(points, watch):
    eta = np.array([(x, y, 0.0) for x, y in points]).reshape(-1, 3)
    n = len(points)
    brute = sorted(i * n + j for i, j in itertools.combinations(range(n), 2)
                   if math.hypot(*(eta[i, :2] - eta[j, :2])) <= watch)
    assert near_pairs(eta, watch).tolist() == brute


SPEED = st.floats(-20, 20, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(COORD, COORD, SPEED, SPEED)
def test_cpa_and_tcpa_are_the_least_range_ahead(dn, de, vn, ve):
    cpa, tcpa = cpa_tcpa(dn, de, vn, ve)
    times = np.linspace(0.0, max(2.0 * tcpa, 1.0), 20001)
    ranges = np.hypot(dn + vn * times, de + ve * times)
    assert tcpa >= 0.0
    assert abs(math.hypot(dn + vn * tcpa, de + ve * tcpa) - cpa) < 1e-9
    assert cpa <= ranges.min() + 1e-9
    spacing_m = math.hypot(vn, ve) * (times[1] - times[0])
    assert ranges.min() - cpa <= spacing_m + 1e-9
