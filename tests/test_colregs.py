"""COLREGs (issue 14): the helm that gives way as the rules of the road say, the judge that
scores every encounter after Woerner et al., and `fleet colregs` on Imazu's 22 cases, all on
the stepped world. The references are the tracks' own geometry (which side a vessel passed,
whether it crossed ahead) and scripted routes whose verdict is known."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import completed, scenario, twice

from fleet.apps.imazu import CASES, DOC_BEGIN, DOC_END, MEETING_S, case_scenario, markdown
from fleet.apps.run import Run
from fleet.outputs.tables_doc import splice

DOCS = Path(__file__).resolve().parent.parent / "docs" / "traffic.md"
NEAR_MISS_M = 6.0


@pytest.fixture(scope="module")
def imazu(tmp_path_factory):
    out = tmp_path_factory.mktemp("colregs")
    done = subprocess.run([sys.executable, "-m", "fleet", "colregs", "--out", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    assert "colregs.md" in done.stdout
    return out, json.loads((out / "colregs.json").read_text())


def _row(results, case, on):
    return next(r for r in results if r["case"] == case and r["avoidance"] == on)


def test_without_the_helm_every_imazu_case_ends_in_a_collision_as_its_geometry_says(imazu):
    _, results = imazu
    for case in CASES:
        off = _row(results, case, False)
        assert off["min_distance_m"] < NEAR_MISS_M, case  # all meet at one point
        assert not off["passed"], case


def test_with_the_helm_no_case_comes_to_a_near_miss_and_most_pass(imazu):
    out, results = imazu
    on = [_row(results, case, True) for case in CASES]
    assert all(r["min_distance_m"] > 2.5 * NEAR_MISS_M for r in on), \
        [(r["case"], r["min_distance_m"]) for r in on]
    assert sum(r["passed"] for r in on) >= 17  # 18 of 22 when this was written
    for case in CASES:
        assert (out / f"case_{case:02d}.png").stat().st_size > 20_000
        assert (out / "runs" / f"imazu{case:02d}_on" / "tracks.parquet").exists()


def test_the_one_target_cases_are_judged_by_their_rules(imazu):
    _, results = imazu
    rules = {1: ("head_on", 14), 2: ("crossing_give_way", 16), 3: ("overtaking", 13),
             4: ("crossing_stand_on", 17)}
    for case, (situation, rule) in rules.items():
        for on in (False, True):
            [target] = _row(results, case, on)["targets"]
            first = target["encounters"][0]
            assert (first["situation"], first["rule"]) == (situation, rule), (case, on)
    for case in (1, 2, 3):  # give-way: early, apparent, starboard, astern: full marks
        [target] = _row(results, case, True)["targets"]
        assert [e["score"] for e in target["encounters"]] == [1.0], case


def test_docs_show_the_table_the_command_makes(imazu):
    _, results = imazu
    doc = DOCS.read_text()
    assert DOC_BEGIN in doc and DOC_END in doc
    assert splice(doc, markdown(results, "rescuerunner"), DOC_BEGIN, DOC_END) == doc, \
        "docs/traffic.md is stale: python -m fleet.apps.imazu docs/traffic.md (make docs)"


def _tracks(folder: Path) -> dict[str, np.ndarray]:
    import pyarrow.parquet as pq

    with (folder / "tracks.parquet").open("rb") as f:
        t = pq.read_table(f, columns=["vessel", "t", "x", "y", "psi"]).to_pydict()
    v = np.array(t["vessel"])
    cols = np.column_stack([t["t"], t["x"], t["y"], t["psi"]])
    return {name: cols[v == name] for name in set(t["vessel"])}


def _run_case(case, tmp_path, on=True):
    sc = case_scenario(case, "rescuerunner", on)
    completed(Run(sc, tmp_path).execute(sc.duration))
    return _tracks(tmp_path), [json.loads(x) for x in
                               (tmp_path / "events.jsonl").read_text().splitlines()]


def test_head_on_both_pass_port_to_port_after_a_turn_to_starboard(tmp_path):
    tr, events = _run_case(1, tmp_path)
    own, tgt = tr["own"], tr["target1"]
    k = int(np.argmin(np.hypot(*(own[:, 1:3] - tgt[:, 1:3]).T)))
    # at the closest point the target is on the own vessel's port side (west of it)
    assert tgt[k, 2] < own[k, 2] - 20.0
    before = own[own[:, 0] < own[k, 0]]
    assert before[:, 2].max() > 20.0 and before[:, 2].min() > -1.0  # starboard, never port
    start = next(e for e in events if e["type"] == "avoidance" and e["state"] == "start")
    assert start["situations"] == ["head_on"] and start["offset_deg"] >= 30.0
    assert MEETING_S - start["t"] > 30.0  # early


def test_the_give_way_vessel_of_a_crossing_passes_astern_of_the_stand_on(tmp_path):
    tr, _ = _run_case(2, tmp_path)  # the target crosses from starboard, westward along x = 0
    own, tgt = tr["own"], tr["target1"]
    k = int(np.argmax(own[:, 1] >= 0.0))  # the own vessel crosses the target's track
    assert own[k, 1] >= 0.0
    assert tgt[k, 2] < own[k, 2] - 20.0  # the target had passed by: astern of it


def test_the_stand_on_vessel_holds_its_course_and_speed_until_extremis(tmp_path):
    tr, events = _run_case(4, tmp_path)  # a target from the port quarter, converging
    own = tr["own"]
    early = own[own[:, 0] < MEETING_S - 20.0]
    assert np.degrees(np.abs(early[:, 3])).max() < 2.0
    starts = [e for e in events if e["type"] == "avoidance" and e["state"] == "start"]
    assert starts and starts[0]["t"] > MEETING_S - 20.0


def _crossing(waypoints: str, target_route: str = "[[0, -300]]", avoid: bool = False) -> str:
    """Case 2's crossing (a target from starboard) with the own vessel on a scripted route."""
    own_autopilot = "{v_max_mps: 5, v_min_mps: 2.1, missed_factor_k: null, avoidance: " \
        f"{{enabled: {str(avoid).lower()}}}}}"
    return f"""
name: scripted
duration: 140
vessels:
  - {{id: own, type: rescuerunner, start: {{x: -300, y: 0, speed_mps: 5, engine_running: true}},
     route: {{waypoints: {waypoints}}}, autopilot: {own_autopilot}}}
  - {{id: target1, type: rescuerunner,
     start: {{x: 0, y: 300, heading_deg: 270, speed_mps: 5, engine_running: true}},
     route: {{waypoints: {target_route}}},
     autopilot: {{v_max_mps: 5, v_min_mps: 2.1, missed_factor_k: null}}}}
"""


def _judged(text, tmp_path):
    run = Run(scenario(text), tmp_path)
    m = completed(run.execute(run.sc.duration)).metrics["vessels"]["own"]
    events = [e for e in map(json.loads, (tmp_path / "events.jsonl").read_text().splitlines())
              if e["type"] == "colregs" and e["vessel"] == "own"]
    return events, m


def test_the_judge_fails_a_turn_to_port_and_passes_an_early_bold_one_to_starboard(tmp_path):
    # to port, across the stand-on vessel's bow
    port, m = _judged(_crossing("[[-200, 0], [-80, -60], [300, -60]]"), tmp_path / "port")
    assert [e["situation"] for e in port] == ["crossing_give_way"]
    assert port[0]["port_turn"] and port[0]["crossed_ahead"] and not port[0]["passed"]
    assert m["colregs_encounters"] == 1 and m["colregs_passed"] == 0
    # 40 s before the meeting, 60 degrees to starboard, behind the stand-on vessel
    stbd, m = _judged(_crossing("[[-200, 0], [-60, 80], [300, 80]]"), tmp_path / "stbd")
    assert [e["situation"] for e in stbd] == ["crossing_give_way"]
    e = stbd[0]
    assert not e["port_turn"] and not e["crossed_ahead"] and e["passed"]
    assert e["delay_penalty"] == 0.0 and e["apparent_penalty"] == 0.0
    assert e["score"] == pytest.approx(e["safety"]) and e["action_s"] > 30.0
    assert m["colregs_passed"] == 1 and m["colregs_score_min"] == e["score"]
    # the target held on: as the stand-on vessel it scores its safety
    other = [json.loads(x) for x in (tmp_path / "stbd" / "events.jsonl").read_text()
             .splitlines() if '"colregs"' in x and '"vessel":"target1"' in x]
    assert other[0]["situation"] == "crossing_stand_on"
    assert other[0]["stand_on_penalty"] < 0.05


CONVOY = """
name: convoy_helm
duration: 90
vessels:
  - {id: eb, type: egoboat, start: {speed_mps: 4}, route: {waypoints: [[400, 0]]},
     autopilot: {v_max_mps: 4, avoidance: {enabled: true}}}
  - {id: rr1, type: rescuerunner, start: {x: -150, speed_mps: 8},
     follow: {leader: eb, distance_m: 25}, autopilot: {v_max_mps: 10,
                                                        avoidance: {enabled: true}}}
"""


CONVOY_MEETS_A_SHIP = """
name: convoy_and_ship
duration: 170
vessels:
  - {id: eb, type: egoboat, start: {speed_mps: 5}, route: {waypoints: [[600, 0], [1200, 0]]},
     autopilot: {v_max_mps: 5, missed_factor_k: null, avoidance: {enabled: HELM}}}
  - {id: rr1, type: rescuerunner, start: {x: -25, speed_mps: START}, control_loop: LOOP,
     follow: {leader: eb, distance_m: 25},
     autopilot: {r_a_m: 15, v_max_mps: 10, avoidance: {enabled: HELM}}}
  - {id: ship, type: egoboat, start: {x: 300, y: 300, heading_deg: 270, speed_mps: 5},
     route: {waypoints: [[300, -600]]}, autopilot: {v_max_mps: 5, missed_factor_k: null}}
links: {radio: {model: fixed, drop_pct: 0, latency_ms: 3}}
"""


@pytest.mark.parametrize("loop", ["ideal", "networked"])
def test_a_convoy_gives_way_to_a_crossing_ship_and_keeps_its_route_and_station(tmp_path, loop):
    # the ship crosses the convoy's track from starboard, at the ego boat's position after
    # 60 s: without the helm the ego boat runs into it. The follower is steered by the
    # world's autopilot (ideal) or by the controller host over its link (networked: its
    # helm decides on the controller's estimates), and starts from rest when networked
    text = CONVOY_MEETS_A_SHIP.replace("LOOP", loop).replace(
        "START", "0" if loop == "networked" else "5")
    off = Run(scenario(text.replace("HELM", "false")), tmp_path / "off")
    m_off = completed(off.execute(off.sc.duration)).metrics["vessels"]
    assert m_off["eb"]["collisions"] + m_off["eb"]["near_misses"] >= 1
    run = Run(scenario(text.replace("HELM", "true")), tmp_path / "on")
    m = completed(run.execute(run.sc.duration)).metrics["vessels"]
    tr = _tracks(tmp_path / "on")
    eb, rr, ship = tr["eb"], tr["rr1"], tr["ship"]
    for own in (eb, rr):  # both clear of the ship, and both passed astern of it
        assert np.hypot(*(own[:, 1:3] - ship[:, 1:3]).T).min() > 20.0
        k = int(np.argmax(own[:, 1] >= 300.0))  # crossing the ship's track
        assert ship[k, 2] < own[k, 2] - 20.0
    assert m["eb"]["colregs_passed"] == m["eb"]["colregs_encounters"] >= 1
    # back on its route (its first waypoint reached, within r_a) and at the station at the end
    assert m["eb"]["waypoints_reached"] == 1
    late = eb[:, 0] > run.sc.duration - 20.0
    gap = np.hypot(*(eb[late, 1:3] - rr[late, 1:3]).T)
    assert abs(gap.mean() - 25.0) < 5.0, gap.mean()


def test_a_convoy_is_not_traffic_to_itself(tmp_path):
    # the follower runs up from 150 m astern, straight at its leader's stern (to traffic
    # that would be overtaking), and takes its station
    run = Run(scenario(CONVOY), tmp_path)
    m = completed(run.execute(run.sc.duration)).metrics["vessels"]
    assert m["rr1"]["mean_follow_distance_settled_m"] == pytest.approx(25.0, abs=5.0)
    kinds = {json.loads(x)["type"] for x in (tmp_path / "events.jsonl").read_text().splitlines()}
    assert "avoidance" not in kinds and "colregs" not in kinds


def test_the_helm_sees_only_what_ais_reported(tmp_path):
    # the helm knows a target by its AIS reports, dead-reckoned between them: here the target
    # turns toward the own vessel between two reports
    text = _crossing("[[300, 0]]", target_route="[[0, 200], [-150, 0]]", avoid=True)
    run = Run(scenario(text), tmp_path)
    seen = []
    [(helm, _)] = run.loop.stage("helm").helms
    step = helm.step

    def spy(t, eta, world_vel, external, picture):  # the helm decides once a second
        known, pos, _ = picture
        if known[1]:
            seen.append((t, float(np.hypot(*(pos[1] - eta[1, :2]))),
                         t - float(run.ais.reported_t[1])))
        return step(t, eta, world_vel, external, picture)

    helm.step = spy
    completed(run.execute(40.0))
    # the class B target reports at 0.2 s and every 30 s after (above 2 knots): the picture
    # is all but exact just after a report, then drifts as the target slows for its turn
    # and turns
    reports = sorted({round(t - age, 2) for t, _, age in seen})
    assert reports == [0.2, 30.2]
    assert all(err < 1.0 for _, err, age in seen if age < 1.0)
    assert max(err for t, err, _ in seen if t < 30.2) > 20.0


def test_a_helm_that_stops_its_vessel_idles_it_for_as_long_as_it_holds(make_run):
    # speed share 0: the reference speed settles on zero (a hair below it, once, was a NaN
    # throttle and a blow-up in bench/colregs_scaling.py)
    from fleet.autopilot.tables import ApState

    run = make_run(_crossing("[[2000, 0]]"))
    run.execute(10.0)
    run.autopilot.state[ApState.AVOID_SPEED_CUT, 0] = 1.0
    result = completed(run.execute(120.0))
    own = run.world.nu[0]
    assert result.status == "completed"
    assert own[0] == pytest.approx(run.world.types[0].idle_speed, abs=0.2)


def test_same_case_same_seed_same_outputs(tmp_path):
    twice(case_scenario(13, "rescuerunner", True), tmp_path, 2.0 * MEETING_S,
          ("tracks.parquet", "events.jsonl", "metrics.json"))


def test_bad_avoidance_settings_are_scenario_errors(tmp_path):
    text = ("name: bad\nduration: 10\nvessels:\n  - {id: eb, type: egoboat}\n"
            "  - {id: rr, type: rescuerunner, follow: {leader: eb},\n"
            "     autopilot: {avoidance: {enabled: true, speed_shares: [1.5]}}}\n")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    out = subprocess.run([sys.executable, "-m", "fleet", "validate", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{bad}:6:" in out.stderr, out.stderr
    assert "speed_shares must lie between 0 and 1" in out.stderr, out.stderr


def test_a_late_s_past_early_s_is_a_scenario_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: 10\nvessels:\n  - {id: eb, type: egoboat}\n"
                   "colregs:\n  early_s: 10\n  late_s: 20\n")
    out = subprocess.run([sys.executable, "-m", "fleet", "validate", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "late_s (20.0) must be less than early_s" in out.stderr
    assert f"{bad}:6:" in out.stderr, out.stderr


def test_the_situations_follow_the_sectors_of_rules_13_to_15():
    from fleet.traffic.helm import Situation, classify

    own = np.zeros(2)

    def seen(bearing_deg, target_course_deg, own_speed=5.0, target_speed=5.0):
        b = math.radians(bearing_deg)
        return classify(own, 0.0, own_speed, 100.0 * np.array([math.cos(b), math.sin(b)]),
                        math.radians(target_course_deg), target_speed, 12.0, 67.5)

    assert seen(0, 180) == Situation.HEAD_ON
    assert seen(5, 185) == Situation.HEAD_ON
    assert seen(20, 180) == Situation.CROSSING_GIVE_WAY  # a little on the starboard bow
    assert seen(90, 270) == Situation.CROSSING_GIVE_WAY
    assert seen(-90, 90) == Situation.CROSSING_STAND_ON
    assert seen(0, 0, 5.0, 2.0) == Situation.OVERTAKING  # dead ahead, slower, same course
    assert seen(0, 0, 5.0, 8.0) != Situation.OVERTAKING  # ahead and faster: no overtaking
    assert seen(180, 0, 5.0, 8.0) == Situation.OVERTAKEN
    assert seen(-110, 90) == Situation.CROSSING_STAND_ON  # 20 deg abaft the port beam
