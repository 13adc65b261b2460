"""The readable reference tier: with NUMBA_DISABLE_JIT=1 every kernel runs as the plain Python
it is written in, and a few short scenarios must give the compiled code's results byte for
byte (make test runs this file in that mode: `NUMBA_DISABLE_JIT=1 pytest -m reference`)."""

import numba
import pytest
from compiled_runs import assert_same_outputs, run_in_process, without_plots
from conftest import ROOT, completed

from fleet.apps.run import run_scenario
from fleet.config.scenario import dump_scenario, load_scenario
from fleet.config.serving import Nmea2000Settings

pytestmark = pytest.mark.reference

# Short runs of each kind: the ideal loop with breadcrumbs and a convoy, hull contacts
# through pymunk, the networked loop (boards, radio, network, controller) near and far.
CASES = [("convoy.yaml", 8.0), ("thesis/test09.yaml", 8.0), ("loss_study.yaml", 8.0),
         ("range_test.yaml", 8.0)]
HEAD_ON = """name: head-on
duration: 8
outputs: {plots: false}
vessels:
  - {id: north, type: rescuerunner, start: {x: 0, y: 0, speed_mps: 5},
     route: {waypoints: [[200, 0]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
  - {id: south, type: rescuerunner, start: {x: 60, y: 0.5, heading_deg: 180, speed_mps: 5},
     route: {waypoints: [[-200, 0.5]]}, autopilot: {v_max_mps: 5, v_min_mps: 5}}
"""


@pytest.fixture(autouse=True)
def _plain_python():
    if not numba.config.DISABLE_JIT:
        pytest.fail("the reference tier runs with NUMBA_DISABLE_JIT=1 (make test does)")


@pytest.mark.parametrize(("shipped", "duration"), CASES)
def test_plain_python_gives_the_compiled_results(tmp_path, shipped, duration):
    path = without_plots(shipped, tmp_path)
    completed(run_scenario(load_scenario(path), tmp_path / "plain", duration=duration))
    run_in_process(path, tmp_path / "compiled", duration)
    assert_same_outputs(tmp_path / "plain", tmp_path / "compiled")


def test_a_hull_contact_is_the_same_in_plain_python(tmp_path):
    path = tmp_path / "head_on.yaml"
    path.write_text(HEAD_ON)
    result = completed(run_scenario(load_scenario(path), tmp_path / "plain"))
    assert all(v["contacts"] >= 1 for v in result.metrics["vessels"].values())
    run_in_process(path, tmp_path / "compiled", 8.0)
    assert_same_outputs(tmp_path / "plain", tmp_path / "compiled")


def test_the_marine_bus_is_the_same_in_plain_python(tmp_path):
    """Its instruments and the frame encoders (6-DOF vessels: attitude too), compiled or not."""
    sc = load_scenario(ROOT / "scenarios" / "rough_sea.yaml")
    path = tmp_path / "rough_sea_bus.yaml"
    path.write_text(dump_scenario(sc.model_copy(update={
        "outputs": sc.outputs.model_copy(update={"plots": False}),
        "nmea2000": Nmea2000Settings(log=True)})))
    completed(run_scenario(load_scenario(path), tmp_path / "plain", duration=6.0))
    run_in_process(path, tmp_path / "compiled", 6.0)
    assert_same_outputs(tmp_path / "plain", tmp_path / "compiled")
    assert (tmp_path / "plain" / "can.log").stat().st_size > 10_000
