"""Same scenario and seed: the same bytes out."""

from compiled_runs import assert_same_outputs, run_in_process
from conftest import ROOT, completed, digest, twice

from fleet.apps.run import run_scenario
from fleet.config.scenario import load_scenario
from links.compiled import PARALLEL_MIN_VESSELS


def test_two_runs_give_identical_outputs(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "convoy.yaml")
    twice(sc, tmp_path, 60.0, ("tracks.parquet", "events.jsonl", "metrics.json", "scenario.yaml"))


def test_the_resolved_scenario_reruns_to_the_same_tracks(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "convoy.yaml")
    completed(run_scenario(sc, tmp_path / "first", duration=30.0, plots=False))
    again = load_scenario(tmp_path / "first" / "scenario.yaml")
    completed(run_scenario(again, tmp_path / "second", duration=30.0, plots=False))
    assert digest(tmp_path / "first" / "tracks.parquet") == \
        digest(tmp_path / "second" / "tracks.parquet")


def test_networked_runs_are_deterministic(tmp_path):
    """Boards, radio, network and controller: the same seed gives the same bytes."""
    sc = load_scenario(ROOT / "scenarios" / "range_test.yaml")
    twice(sc, tmp_path, 40.0, ("tracks.parquet", "events.jsonl", "metrics.json",
                               "links.parquet"))
    other = sc.model_copy(update={"seed": sc.seed + 1})
    completed(run_scenario(other, tmp_path / "c", duration=40.0, plots=False))
    assert digest(tmp_path / "a" / "links.parquet") != digest(tmp_path / "c" / "links.parquet")


def test_wind_waves_and_six_dof_runs_are_deterministic(tmp_path):
    """The sea is drawn from the seed: the same seed, the same waves, gusts and motions."""
    sc = load_scenario(ROOT / "scenarios" / "rough_sea.yaml")
    twice(sc, tmp_path, 40.0, ("tracks.parquet", "events.jsonl", "metrics.json"))
    other = sc.model_copy(update={"seed": sc.seed + 1})
    completed(run_scenario(other, tmp_path / "c", duration=40.0, plots=False))
    assert digest(tmp_path / "a" / "tracks.parquet") != digest(tmp_path / "c" / "tracks.parquet")


NETWORKED_FLEET = """
name: networked-fleet
seed: 3
dt: 0.02
duration: 8
outputs: {track_interval_s: 0.2, plots: false}
groups:
  - count: 130
    id_prefix: p
    spacing_m: 400
    columns: 13
    vessels:
      - id: eb
        type: egoboat
        start: {speed_mps: 4}
        route: {waypoints: [[150, 0], [150, 150]]}
      - id: rr
        type: rescuerunner
        control_loop: networked
        start: {x: -25}
        follow: {leader: eb, distance_m: 25, angle_deg: 180}
"""


def test_a_large_networked_fleet_is_the_same_on_one_thread_or_two(tmp_path):
    """260 vessels: the kernels, the boards' IMU sticks among them, share the vessels among
    numba's threads; one thread or two give the same bytes."""
    scenario = tmp_path / "fleet.yaml"
    scenario.write_text(NETWORKED_FLEET, encoding="utf-8")
    assert len(load_scenario(scenario).all_vessels()) >= PARALLEL_MIN_VESSELS
    for threads in ("1", "2"):
        run_in_process(scenario, tmp_path / threads, 8.0, NUMBA_NUM_THREADS=threads)
    assert_same_outputs(tmp_path / "1", tmp_path / "2")
