"""The pictures explain themselves: tracks.png marks starts, missed waypoints and contacts where
the run's events put them; a held boat's speed has no autopilot limits; a sweep's axes carry
their units and its error bars say what they are."""

import matplotlib
import numpy as np
import pytest
from conftest import ROOT, completed, scenario

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from fleet.apps.run import run_scenario
from fleet.config.scenario import load_scenario, route_ned
from fleet.outputs.plots import (
    MARKS,
    _events,
    _tracks,
    axis_label,
    draw_sweep_metric,
    mark_events,
    speed_limits,
)

HEAD_ON = """
name: head-on
duration: 30
outputs: {plots: true}
vessels:
  - {id: a, type: rescuerunner, start: {x: 0, speed_mps: 4}, route: {waypoints: [[200, 0]]}}
  - {id: b, type: rescuerunner, start: {x: 120, heading_deg: 180, speed_mps: 4},
     route: {waypoints: [[-100, 0]]}}
"""


def markers(ax, kind):
    style = MARKS[kind]
    return [(float(line.get_xdata()[0]), float(line.get_ydata()[0])) for line in ax.lines
            if line.get_marker() == style["marker"] and line.get_color() == style["color"]]


def test_missed_waypoints_are_marked_on_their_route(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "thesis" / "test08.yaml")
    result = completed(run_scenario(sc, tmp_path))
    missed = result.metrics["vessels"]["rr"]["waypoints_missed"]
    assert missed >= 3  # the thesis's test 8 misses most of its zigzag
    route = route_ned(sc.vessels[0], sc.origin_frame())
    events = _events(tmp_path, {"waypoint_missed", "contact"})
    fig, ax = plt.subplots()
    drawn = mark_events(ax, events, _tracks(tmp_path), {"rr": route})
    plt.close(fig)
    assert drawn == {"missed waypoint": missed, "contact": 0}
    expected = {(float(route[e["waypoint"], 1]), float(route[e["waypoint"], 0]))
                for e in events}
    assert set(markers(ax, "missed waypoint")) == expected
    assert (tmp_path / "plots" / "tracks.png").stat().st_size > 0


def test_a_contact_is_marked_where_it_happened(tmp_path):
    result = completed(run_scenario(scenario(HEAD_ON), tmp_path))
    assert result.metrics["vessels"]["a"]["contacts"] >= 1
    contact = next(e for e in _events(tmp_path, {"contact"}))
    tracks = _tracks(tmp_path)
    fig, ax = plt.subplots()
    drawn = mark_events(ax, [contact], tracks, {"a": None, "b": None})
    plt.close(fig)
    assert drawn["contact"] == 1
    (east, north), = markers(ax, "contact")
    tr = tracks[contact["vessel"]]
    k = np.searchsorted(tr["t"], contact["t"])
    assert abs(north - tr["x"][k]) < 1.0 and abs(east - tr["y"][k]) < 1.0  # 0.2 s at 4 m/s
    assert 50 < north < 70  # they meet halfway
    assert any(f"t={contact['t']:.1f} s" in t.get_text() for t in ax.texts)


def test_a_held_boat_has_no_autopilot_speed_limits():
    sc = load_scenario(ROOT / "scenarios" / "range_test.yaml")
    eb, rr = sc.vessels
    assert speed_limits(eb) is None  # engine off, no route: it lies still
    assert speed_limits(rr) == (rr.autopilot.v_min_mps, rr.autopilot.v_max_mps)


@pytest.mark.parametrize(("name", "label"), [
    ("vessels.rr.mean_follow_distance_m", "vessels.rr: mean follow distance [m]"),
    ("links.rr.rtt_mean_ms", "links.rr: rtt mean [ms]"),
    ("vessels.eb.waypoints_missed", "vessels.eb: waypoints missed"),
    ("seed", "seed"),
    ("links.radio.drop_pct", "links.radio: drop [%]"),
    ("vessels.rr.autopilot.v_max_mps", "vessels.rr.autopilot: v max [m/s]"),
])
def test_axis_labels_carry_the_unit_of_the_name(name, label):
    assert axis_label(name) == label


def test_sweep_error_bars_say_what_they_are():
    rows = [{"status": "completed", "seed": s, "set.links.radio.drop_pct": d,
             "vessels.rr.mean_follow_distance_m": 25.0 + d / 10 + s}
            for d in (0, 20, 40) for s in range(3)]
    fig, ax = plt.subplots()
    draw_sweep_metric(ax, rows, "vessels.rr.mean_follow_distance_m", ["links.radio.drop_pct"])
    plt.close(fig)
    assert ax.get_xlabel() == "links.radio: drop [%]"
    assert ax.get_ylabel() == "vessels.rr: mean follow distance [m]"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["mean ± 1 s.d. over 3 seeds"]
    means = ax.containers[0].lines[0].get_ydata()
    assert list(means) == pytest.approx([26.0, 28.0, 30.0])

