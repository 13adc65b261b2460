"""Hull contact through pymunk: two boats colliding give a contact event."""

import json

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import completed, scenario

from fleet.apps.run import run_scenario

pytestmark = pytest.mark.boundscheck  # also run with NUMBA_BOUNDSCHECK=1

HEAD_ON = """
name: head-on
duration: 20
vessels:
  - id: north
    type: rescuerunner
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 5}
    route: {waypoints: [[200, 0]]}
    autopilot: {v_max_mps: 5, v_min_mps: 5}
  - id: south
    type: rescuerunner
    start: {x: 60, y: 0.5, heading_deg: 180, speed_mps: 5}
    route: {waypoints: [[-200, 0.5]]}
    autopilot: {v_max_mps: 5, v_min_mps: 5}
"""


def test_head_on_collision_is_a_contact_event(tmp_path):
    result = run_scenario(scenario(HEAD_ON), tmp_path)
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    contacts = [e for e in events if e["type"] == "contact"]
    assert len(contacts) >= 1
    first = contacts[0]
    assert {first["vessel"], first["other"]} == {"north", "south"}
    # they meet after about 60 m / 10 m/s closing, less the two half lengths
    assert 4.0 < first["t"] < 7.0
    assert 5.0 < first["impact_speed_mps"] < 12.0  # closing speed about 10 m/s
    m = result.metrics["vessels"]
    assert m["north"]["contacts"] >= 1 and m["south"]["contacts"] >= 1


def test_the_contact_changes_the_motion(tmp_path):
    """The impact takes most of the closing speed: pymunk's impulse reaches the hull state."""
    run_scenario(scenario(HEAD_ON), tmp_path)
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    t_contact = next(e["t"] for e in events if e["type"] == "contact")
    t = pq.read_table(tmp_path / "tracks.parquet")
    north = np.array(t.column("vessel").to_pylist()) == "north"
    time, u = t.column("t").to_numpy()[north], t.column("u").to_numpy()[north]
    before = u[np.searchsorted(time, t_contact - 0.4)]
    after = u[np.searchsorted(time, t_contact + 0.4)]
    assert before > 4.5
    assert after < before - 1.0  # a glancing blow of two pointed bows, 0.5 m apart


def test_boats_far_apart_never_touch():
    text = HEAD_ON.replace("y: 0.5", "y: 40").replace("-200, 0.5", "-200, 40")
    result = completed(run_scenario(scenario(text), None))
    assert len(result.metrics["vessels"]) == 2
    assert all(v["contacts"] == 0 for v in result.metrics["vessels"].values())
