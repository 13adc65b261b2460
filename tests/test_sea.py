"""Wind, waves and 6-DOF motions, stepped by the world and read from a run's tracks."""

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import completed, scenario

from fleet.apps.run import Run, run_scenario
from fleet.config.scenario import ScenarioError, parse_scenario
from fleet.config.sea import Environment
from fleet.sim.environment import GUST_BAND_HZ, build_sea, npd
from fleet.sim.world import BlowUp, World, actuation
from vessels.catalog import CATALOG, RESCUERUNNER
from vessels.hull import G, Vertical
from vessels.waterjet import Actuation

DT = 0.02


def drifting(hs=0.0, tp=5.0, wind=0.0, gusts="none", dynamics="3dof", duration=60.0,
             seed=0, extra=""):
    return f"""
name: sea
duration: {duration}
seed: {seed}
outputs: {{track_interval_s: 0.5, plots: false}}
environment:
  waves: {{significant_height_m: {hs}, peak_period_s: {tp}, direction_deg: 30}}
  wind: {{speed_mps: {wind}, direction_deg: 90, gusts: {gusts}}}
vessels:
  - id: rr
    type: rescuerunner
    dynamics: {dynamics}
    start: {{engine_running: false}}
    route: {{waypoints: [[1000, 0]]}}
{extra}"""


def tracks(folder):
    t = pq.read_table(folder / "tracks.parquet")
    return {c: t.column(c).to_numpy() for c in t.column_names if c != "vessel"}


def test_the_seas_significant_height_is_the_one_asked_for(tmp_path):
    """4 sigma of the elevation at a drifting vessel over an hour: within 5 % of H_s."""
    completed(run_scenario(scenario(drifting(hs=1.5, tp=6.0, duration=3600)), tmp_path))
    zeta = tracks(tmp_path)["wave_elevation"]
    assert 4 * zeta.std() == pytest.approx(1.5, rel=0.05)
    assert abs(zeta.mean()) < 0.05


def test_the_same_seed_gives_the_same_sea_and_another_seed_another():
    env = Environment.model_validate({"waves": {"significant_height_m": 1.0},
                                      "wind": {"speed_mps": 10}})
    a, b, c = build_sea(env, 1), build_sea(env, 1), build_sea(env, 2)
    assert np.array_equal(a.waves, b.waves) and np.array_equal(a.gusts, b.gusts)
    assert not np.array_equal(a.waves, c.waves)
    assert a.wind_ned(12.3) == b.wind_ned(12.3) != c.wind_ned(12.3)


def test_gusts_have_the_npd_spectrums_variance():
    env = Environment.model_validate({"wind": {"speed_mps": 12, "components": 200}})
    sea = build_sea(env, 4)
    t = np.arange(0, 36000, 0.5)
    speed = np.array([math.hypot(*sea.wind_ned(x)) for x in t])
    f = np.geomspace(*GUST_BAND_HZ, 20001)
    variance = np.trapezoid(npd(f, 12.0), f)
    assert speed.mean() == pytest.approx(12.0, rel=0.02)
    assert speed.std() == pytest.approx(math.sqrt(variance), rel=0.1)


def test_a_beam_wind_blows_a_stopped_boat_downwind_at_its_balance_speed(tmp_path):
    """Steady wind from the east on a boat heading north, engine off: it drifts west at the
    speed where the wind's side force equals the hull's sway damping at rest and its
    cross-flow drag (both computed here from the catalog)."""
    completed(run_scenario(scenario(drifting(wind=15.0, duration=120)), tmp_path))
    tr = tracks(tmp_path)
    v_east = np.diff(tr["y"][-20:]).mean() / 0.5
    vt = RESCUERUNNER
    (_, side), (_, c_y, _) = vt.windage, vt.wind_coefficients
    d = vt.model3.damping
    drift = np.linspace(0.0, 3.0, 300001)
    wind_force = 0.5 * 1.225 * c_y * side * (15.0 - drift) ** 2
    hull_force = d.at_rest[0] * drift + d.cross_flow * d.length * drift**2
    expected = drift[np.argmin(np.abs(wind_force - hull_force))]
    assert -v_east == pytest.approx(expected, rel=0.02)
    assert abs(tr["psi"][-1]) < 0.01  # abeam, with no forward speed: no yaw moment


def test_the_roll_period_is_the_one_of_its_inertia_and_restoring():
    vt = CATALOG["rescuerunner"]
    w = World([vt], np.array([[0.0, 0.0, 0.0, 0.0]]), DT, engine_on=np.zeros(1),
              six_dof=np.array([True]))
    w.vert[0, 1] = math.radians(10.0)
    command = actuation(1, np.zeros(1))
    roll = []
    for _ in range(1000):
        w.step(command)
        roll.append(w.vert[0, 1])
    roll = np.array(roll)
    ups = np.flatnonzero((roll[:-1] < 0) & (roll[1:] >= 0))
    period = np.diff(ups).mean() * DT
    p = w.vert_p[:, 0]
    omega_n = math.sqrt(p[Vertical.C44] / p[Vertical.M44])
    zeta = p[Vertical.B44] / (2 * math.sqrt(p[Vertical.C44] * p[Vertical.M44]))
    assert period == pytest.approx(2 * math.pi / (omega_n * math.sqrt(1 - zeta**2)), rel=0.02)
    assert 1.5 < period < 3.0  # a jet ski's: about 2 s


def test_a_six_dof_jet_ski_leans_into_a_turn_and_moves_in_waves(tmp_path):
    text = drifting(hs=1.0, tp=5.0, dynamics="6dof", duration=60).replace(
        "start: {engine_running: false}\n    route: {waypoints: [[1000, 0]]}",
        "start: {speed_mps: 8}\n    route: {waypoints: [[60, 0], [60, 60], [0, 60], [0, 0]]}")
    completed(run_scenario(scenario(text), tmp_path))
    tr = tracks(tmp_path)
    assert np.ptp(tr["z"]) > 0.3 and np.ptp(tr["theta"]) > 0.02  # heave and pitch in waves
    turning = tr["r"] > 0.2
    assert turning.sum() > 10
    assert np.median(tr["phi"][turning]) > 0  # to starboard in starboard turns
    calm = tmp_path / "calm"
    completed(run_scenario(scenario(text.replace("significant_height_m: 1.0",
                                                 "significant_height_m: 0")), calm))
    assert np.ptp(tracks(calm)["z"]) == 0.0  # no waves, no heave: it is the waves that move it


def test_in_calm_water_the_heel_is_the_banked_turns():
    vt = CATALOG["rescuerunner"]
    w = World([vt], np.array([[0.0, 0.0, 0.0, 8.0]]), DT, six_dof=np.array([True]))
    command = actuation(1, np.ones(1))
    command[Actuation.THROTTLE_PCT], command[Actuation.HELM_RAD] = 40.0, math.radians(20.0)
    for _ in range(3000):
        w.step(command)
    u, _, r = w.nu[0]
    assert w.vert[0, 1] == pytest.approx(vt.bank * math.atan(u * r / G), rel=0.01)
    assert abs(w.vert[0, 0]) < 1e-9 and abs(w.vert[0, 2]) < 1e-9  # no heave or trim


def test_a_capsize_stops_the_world_naming_the_vessel():
    vt = CATALOG["rescuerunner"]
    w = World([vt, vt], np.array([[0.0, 0.0, 0.0, 0.0], [50.0, 0.0, 0.0, 0.0]]), DT,
              six_dof=np.array([False, True]))
    w.vert[1, 1] = math.radians(89.0)
    w.vert[1, 4] = 3.0  # rolling over
    with pytest.raises(BlowUp) as exc:
        for _ in range(50):
            w.step(actuation(2, np.ones(2)))
    assert exc.value.vessel == 1 and exc.value.kind == "capsized"
    assert "roll" in exc.value.what


@pytest.mark.parametrize(("field", "value", "says"), [
    ("significant_height_m", -1, "greater than or equal to 0"),
    ("peak_period_s", 0.5, "greater than or equal to 1"),
    ("significant_height_m", 9, "would break"),
])
def test_a_sea_that_cannot_be_is_a_located_error(field, value, says):
    waves = {"peak_period_s": 4, field: value}  # the field asked about in place of the 4
    text = "name: bad\nduration: 10\nenvironment:\n  waves:\n" + "".join(
        f"    {k}: {v}\n" for k, v in waves.items())
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(text, "sea.yaml")
    assert any(p.startswith("sea.yaml:") and says in p for p in exc.value.problems), \
        exc.value.problems


def test_wind_over_60_mps_is_a_located_error():
    with pytest.raises(ScenarioError) as exc:
        parse_scenario("name: bad\nduration: 10\nenvironment:\n  wind: {speed_mps: 61}\n",
                       "wind.yaml")
    assert exc.value.problems == [
        "wind.yaml:4: environment.wind.speed_mps: Input should be less than or equal to 60"]


def test_a_run_whose_vessel_capsizes_stops_and_keeps_its_outputs(tmp_path):
    run = Run(scenario(drifting(dynamics="6dof", duration=30)), tmp_path)
    run.world.vert[0, 1], run.world.vert[0, 4] = math.radians(80.0), 5.0  # a breaking crest
    result = run.execute(30.0)
    assert result.status == "failed"
    assert result.error.startswith("capsized: vessel rr at t=0.")
    events = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert [e["type"] for e in events if e["type"] == "capsize"] == ["capsize"]
    assert json.loads((tmp_path / "metrics.json").read_text())["status"] == "failed"
    assert pq.read_table(tmp_path / "tracks.parquet").num_rows > 0
