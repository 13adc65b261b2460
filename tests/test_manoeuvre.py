"""`fleet manoeuvre`: the IMO standard manoeuvres, run on the world, as a user runs them."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from fleet.apps.manoeuvre import DOC_BEGIN, DOC_END, markdown
from fleet.outputs.tables_doc import splice

DOCS = Path(__file__).resolve().parent.parent / "docs" / "vessels.md"


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = tmp_path_factory.mktemp("manoeuvre")
    done = subprocess.run([sys.executable, "-m", "fleet", "manoeuvre", "--out", str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "manoeuvres.json" in done.stdout
    return out, json.loads((out / "manoeuvres.json").read_text())


def test_it_writes_the_results_the_tables_and_the_pictures(results):
    out, res = results
    assert [r["vessel"] for r in res] == ["egoboat", "rescuerunner"]
    for name in ("egoboat", "rescuerunner"):
        for picture in (f"turning_{name}.png", f"zigzag_{name}.png"):
            assert (out / picture).stat().st_size > 10_000
    assert (out / "manoeuvres.md").read_text() == markdown(res)


def test_docs_show_the_tables_the_command_makes(results):
    _, res = results
    doc = DOCS.read_text()
    assert DOC_BEGIN in doc and DOC_END in doc
    assert splice(doc, markdown(res), DOC_BEGIN, DOC_END) == doc, \
        "docs/vessels.md is stale: python -m fleet.apps.manoeuvre docs/vessels.md (make docs)"


def test_turns_are_the_same_both_ways_and_consistent(results):
    _, res = results
    for r in res:
        turns = r["turning_circles"]
        for starboard, port in zip(turns[::2], turns[1::2], strict=True):
            assert (starboard["side"], port["side"]) == ("starboard", "port")
            for key in ("advance_m", "transfer_m", "tactical_diameter_m", "steady_speed_mps"):
                assert port[key] == pytest.approx(starboard[key], rel=1e-6)
        for c in turns:
            assert 0 < c["transfer_m"] < c["tactical_diameter_m"]
            assert c["steady_diameter_m"] < c["tactical_diameter_m"]
            assert c["steady_speed_mps"] < c["approach_speed_mps"]  # a turn costs speed
            assert c["drift_angle_deg"] > 0  # the bow points into the turn
        # yaw rate x radius is the speed on the steady circle
        for c in turns:
            assert c["yaw_rate_deg_s"] / 57.2958 * c["steady_diameter_m"] / 2 == pytest.approx(
                c["steady_speed_mps"], rel=0.03)


def test_zig_zags_overshoot_more_at_the_larger_angle(results):
    _, res = results
    for r in res:
        z10, z20 = r["zigzags"]
        assert 0 < z10["first_overshoot_deg"] < z20["first_overshoot_deg"]
        assert z10["time_to_first_execute_s"] < z20["time_to_first_execute_s"]


def test_acceleration_and_coast_down_are_ordered(results):
    _, res = results
    for r in res:
        a, c = r["acceleration"], r["coast_down"]
        assert a["time_to_30_kmh_s"] < a["time_to_60_kmh_s"]
        assert a["time_to_90_pct_top_s"] < a["time_to_98_pct_top_s"]
        assert c["time_s"] > 0 and c["distance_m"] > 0


def test_one_type_and_a_bad_type(tmp_path):
    done = subprocess.run([sys.executable, "-m", "fleet", "manoeuvre", "--vessel",
                           "rescuerunner", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert [r["vessel"] for r in json.loads((tmp_path / "manoeuvres.json").read_text())] == \
        ["rescuerunner"]
    bad = subprocess.run([sys.executable, "-m", "fleet", "manoeuvre", "--vessel", "yacht"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "invalid choice: 'yacht'" in bad.stderr
    a_file = tmp_path / "manoeuvres.json"  # a file where the folder should go
    bad = subprocess.run([sys.executable, "-m", "fleet", "manoeuvre", "--vessel",
                          "rescuerunner", "--out", str(a_file)],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2, bad.stderr
    assert bad.stderr.startswith(f"fleet manoeuvre: --out {a_file}: exists and is not a folder")
    assert "Traceback" not in bad.stderr
