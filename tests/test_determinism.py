"""Same scenario and seed: the same bytes out."""

from conftest import ROOT, completed, digest, twice

from fleet.run import run_scenario
from fleet.scenario import load_scenario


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
