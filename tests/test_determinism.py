"""Same scenario and seed: the same bytes out."""

import hashlib

from conftest import ROOT

from fleet.run import run_scenario
from fleet.scenario import load_scenario


def digest(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_two_runs_give_identical_outputs(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "convoy.yaml")
    for name in ("a", "b"):
        run_scenario(sc, tmp_path / name, duration=60.0, plots=False)
    for f in ("tracks.parquet", "events.jsonl", "metrics.json", "scenario.yaml"):
        assert digest(tmp_path / "a" / f) == digest(tmp_path / "b" / f), f


def test_the_resolved_scenario_reruns_to_the_same_tracks(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "convoy.yaml")
    run_scenario(sc, tmp_path / "first", duration=30.0, plots=False)
    again = load_scenario(tmp_path / "first" / "scenario.yaml")
    run_scenario(again, tmp_path / "second", duration=30.0, plots=False)
    assert digest(tmp_path / "first" / "tracks.parquet") == \
        digest(tmp_path / "second" / "tracks.parquet")
