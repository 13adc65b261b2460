"""Follow me that survives the link (issue 17): a networked follower steered by the controller
host over a lossy, interrupted or range-limited Wi-Fi link keeps or regains its station, the
controller's estimates of it stay close to the truth through the gaps, and the board's
failsafe is not set off by random loss. Whole worlds stepped; the truth is the world's."""

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import completed, needs_firmware

from fleet.apps.run import Run, run_scenario
from fleet.config.scenario import load_scenario
from fleet.networked.estimation import EstimateField

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def with_radio(path, seed: int | None = None, **radio):
    """A committed scenario with its links.radio fields replaced."""
    sc = load_scenario(path)
    links = sc.links.model_copy(update={"radio": sc.links.radio.model_copy(update=radio)})
    return sc.model_copy(update={"links": links, "seed": seed if seed is not None else sc.seed})


def failsafes(folder):
    return [e for e in map(json.loads, (folder / "events.jsonl").read_text().splitlines())
            if e["type"] == "failsafe" and e["state"] == "active"]


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_half_of_all_datagrams_lost_and_the_station_is_held_without_a_failsafe(tmp_path, seed):
    """Before this work no seed in twenty held its station at 50 % loss (1 of 20)."""
    sc = with_radio(SCENARIOS / "loss_study.yaml", seed, drop_pct=50)
    m = completed(run_scenario(sc, tmp_path, plots=False)).metrics
    rr = m["vessels"]["rr"]
    assert m["links"][0]["loss_pct"] > 45
    assert rr["station_held"] == 1.0
    assert rr["mean_follow_distance_settled_m"] == pytest.approx(25.0, rel=0.2)
    assert failsafes(tmp_path) == []  # the copies keep a setNav coming through random loss


def test_catching_up_from_far_behind_the_follower_does_not_overshoot_its_station(tmp_path):
    """loss_study.yaml's follower waits out its crank and is 57 m behind when it sets off;
    it closes on the gap it will have when its speed has answered, not the gap now: it came
    up at 9-10 m/s and ran on to 8-16 m from its leader (a 25 m station) in all 20 seeds."""
    sc = with_radio(SCENARIOS / "loss_study.yaml", 14, drop_pct=0)
    completed(run_scenario(sc.model_copy(update={"duration": 45.0}), tmp_path, plots=False))
    t = pq.read_table(tmp_path / "tracks.parquet")
    vessel = np.array(t.column("vessel").to_pylist())
    x, y = (t.column(c).to_numpy() for c in ("x", "y"))
    d = np.hypot(x[vessel == "rr"] - x[vessel == "eb"], y[vessel == "rr"] - y[vessel == "eb"])
    farthest = int(np.argmax(d))
    assert d[farthest] > 50.0  # it did have to catch up
    assert d[farthest:].min() > 0.8 * 25.0  # the ego boat's route is straight until 50 s


def test_after_a_ten_second_outage_the_follower_is_back_on_station_within_30_s(tmp_path):
    sc = load_scenario(SCENARIOS / "link_outage.yaml")
    m = completed(run_scenario(sc, tmp_path, plots=False)).metrics["vessels"]["rr"]
    assert m["station_recovery_s"] is not None and m["station_recovery_s"] < 30.0
    assert m["station_held"] == 1.0
    # the outage is total: the board's failsafe is the last line, and it does fire
    fired = [e["t"] for e in failsafes(tmp_path)]
    # once, 1.5 s after the last setNav before the outage (one at least each 1/3 s)
    assert len(fired) == 1 and 68.0 + 1.5 - 1 / 3 <= fired[0] <= 68.0 + 1.6


def test_the_controllers_estimate_of_the_follower_stays_with_the_truth_through_the_gaps():
    """At 50 % loss a quarter of the polls is answered (a fix every 1.3 s on average, gaps of
    several seconds): predicted under the commands believed, the estimate stays within a few
    metres of the world's boat (its GPS is 3 m rms off by itself); the old estimator (speed
    held, every command taken as arrived) was 12.7 m rms off, 50 m at its 99th percentile,
    2.2 m/s in speed."""
    run = Run(with_radio(SCENARIOS / "loss_study.yaml", 12, drop_pct=50), None)
    ctl, world = run.networked.controller, run.world
    row, vessel = 0, int(run.networked.steered[0])
    errors, speed_errors = [], []
    for k in range(round(120.0 / run.sc.dt)):
        run.loop.step()
        if k % 25 == 0 and world.t > 10.0:
            errors.append(math.hypot(*(world.eta[vessel, :2] - ctl.eta[row, :2])))
            speed_errors.append(abs(world.nu[vessel, 0] - ctl.nu[row, 0]))
    run.loop.close()
    errors = np.array(errors)
    assert np.sqrt(np.mean(errors ** 2)) < 4.0
    assert np.percentile(errors, 99) < 10.0
    assert np.mean(speed_errors) < 0.3


def heading_errors_deg(run, seconds):
    """|controller's heading of the follower - the world's|, each step after 6 s."""
    ctl, world = run.networked.controller, run.world
    row, vessel = 0, int(run.networked.steered[0])
    errors = []
    for _ in range(round(seconds / run.sc.dt)):
        run.loop.step()
        if world.t > 6.0:
            errors.append(abs((ctl.eta[row, 2] - world.eta[vessel, 2] + math.pi)
                              % (2 * math.pi) - math.pi))
    run.loop.close()
    return np.degrees(errors)


def test_the_heading_estimate_knows_what_speeding_up_does_to_the_compass():
    """Seed 11's follower sets off from rest at up to 0.2 g, turning to port: its board's
    complementary filter takes the acceleration for a pitch, and the tilt compensation turns
    that into a heading 5.5 degrees off for 3 s. The controller expects the compass to read
    so from the fixes' speeds and the field's dip and declination; taken as it reads (dip
    zero), its heading estimate was 6 degrees off and the follower overshot its line."""
    sc = with_radio(SCENARIOS / "loss_study.yaml", 11, drop_pct=0)
    knowing = heading_errors_deg(Run(sc, None), 20.0)
    naive_run = Run(sc, None)
    naive_run.networked.controller.tables.estimates.f[EstimateField.TAN_DIP] = 0.0
    naive = heading_errors_deg(naive_run, 20.0)
    assert naive.max() > 5.0  # the compass does err, and the naive filter follows it
    assert knowing.max() < 3.5
    assert np.sqrt(np.mean(knowing ** 2)) < 0.5 * np.sqrt(np.mean(naive ** 2))


def test_link_aware_station_keeping_stays_inside_the_range_the_link_has_shown(tmp_path):
    """Set 145 m astern, at the edge of the Wi-Fi's range (next to nothing gets through from
    150 m): link-aware, the station closes in to where the polls are answered and the follower
    keeps it; without, it drives out to where the link is gone and its failsafe stops it."""
    sc = load_scenario(SCENARIOS / "link_edge.yaml").model_copy(update={"seed": 12})
    aware = completed(run_scenario(sc, tmp_path / "aware", plots=False)).metrics
    rr = sc.vessels[1]
    plain_rr = rr.model_copy(update={"follow": rr.follow.model_copy(update={"link_aware": None})})
    plain = sc.model_copy(update={"vessels": [sc.vessels[0], plain_rr]})
    fixed = completed(run_scenario(plain, tmp_path / "plain", plots=False)).metrics
    a, f = aware["vessels"]["rr"], fixed["vessels"]["rr"]
    assert a["station_held"] == 1.0  # within 20 % of the band 60-150 m
    assert 60.0 < a["mean_follow_distance_settled_m"] < 145.0
    assert f["station_held"] == 0.0 and f["mean_follow_distance_settled_m"] > 300.0
    assert aware["links"][0]["loss_pct"] < 0.5 * fixed["links"][0]["loss_pct"]


def test_at_the_edge_of_range_a_leaders_turn_does_not_take_the_follower_out_of_it(tmp_path):
    """Seed 15 of link_edge.yaml: at the leader's first turn its station, some 80 m astern,
    swings wide, and the breadcrumbs laid to it led the follower 50 m behind and out of the
    link's range (72 % of the datagrams lost, the failsafe fired and held the boat). Near
    the range the link has shown, the follower makes for its station directly instead, and
    keeps the link. (Since the speed feed-forward's clamp at zero, ba79520, which changed the
    controller's first seconds, one poll gap of 1.52 s at 119 s trips the failsafe for
    0.16 s; the boat is never held.)"""
    sc = load_scenario(SCENARIOS / "link_edge.yaml").model_copy(update={"seed": 15})
    m = completed(run_scenario(sc, tmp_path, plots=False)).metrics
    assert m["links"][0]["loss_pct"] < 15.0
    assert m["vessels"]["rr"]["station_held"] == 1.0
    events = [e for e in map(json.loads, (tmp_path / "events.jsonl").read_text().splitlines())
              if e["type"] == "failsafe"]
    held_s = sum(b["t"] - a["t"] for a, b in zip(events[::2], events[1::2], strict=False))
    assert len(events) % 2 == 0 and held_s < 1.0, events  # every trip cleared within a second


@needs_firmware
@pytest.mark.parametrize(("firmware", "duration", "lag_allowed"),
                         [("sitl", 90.0, 1.2), ("simavr", 40.0, 1.2)])
def test_the_real_firmware_is_steered_through_the_loss(tmp_path, firmware, duration,
                                                       lag_allowed):
    """The boards do not change: the compiled firmware (host build, and the AVR image under
    simavr, at about real time) follows at 50 % loss without its failsafe firing, and holds
    its station as the Python model of the board does. (Under simavr the follower weaved and
    lagged, 36-49 m against 24-28 m, until the controller engaged the pulley before RRinit;
    since then 26 m, seed 11.)"""
    sc = with_radio(SCENARIOS / "loss_study.yaml", 11, drop_pct=50)
    onboard = sc.links.onboard.model_copy(update={"firmware": firmware})
    outputs = sc.outputs.model_copy(update={"station_settle_s": 30.0})
    sc = sc.model_copy(update={"links": sc.links.model_copy(update={"onboard": onboard}),
                               "outputs": outputs})
    m = completed(run_scenario(sc, tmp_path, duration=duration, plots=False)).metrics
    assert m["vessels"]["rr"]["mean_follow_distance_settled_m"] < lag_allowed * 25.0
    assert failsafes(tmp_path) == []
