"""The real firmware steering a simulated Rescuerunner: `fleet run --firmware sitl|simavr`
behaves like the same run on the Python model of the boards."""

import json
import subprocess

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import needs_firmware, scenario, twice

from fleet.apps.cli import main
from fleet.apps.run import run_scenario
from fleet.networked.firmware import SITL

FOLLOW = """
name: firmware-follow
seed: 3
duration: 60
vessels:
  - id: eb
    type: egoboat
    start: {speed_mps: 4}
    route: {waypoints: [[150, 0], [150, 150], [0, 150], [0, 0]]}
    autopilot: {r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {x: -25}
    follow: {leader: eb, distance_m: 25, angle_deg: 180}
    autopilot: {r_a_m: 15, v_max_mps: 10}
"""


def follower_track(folder):
    t = pq.read_table(folder / "tracks.parquet").to_pydict()
    rows = [k for k, v in enumerate(t["vessel"]) if v == "rr"]
    return np.array([[t["x"][k], t["y"][k]] for k in rows])


def run(tmp_path, firmware, duration=None):
    sc = scenario(FOLLOW)
    onboard = sc.links.onboard.model_copy(update={"firmware": firmware})
    sc = sc.model_copy(update={"links": sc.links.model_copy(update={"onboard": onboard})})
    result = run_scenario(sc, tmp_path / firmware, duration=duration, plots=False)
    assert result.status == "completed", result.error
    return result.metrics["vessels"] | {"link": result.metrics["links"][0]}, tmp_path / firmware


@needs_firmware
def test_follow_me_on_the_sitl_firmware_behaves_like_the_python_model(tmp_path):
    python, py_dir = run(tmp_path, "python")
    sitl, fw_dir = run(tmp_path, "sitl")
    assert sitl["eb"] == python["eb"]  # the leader is not networked: the same run
    for m in (python["rr"], sitl["rr"]):
        assert m["waypoints_missed"] == 0
        assert m["waypoints_reached"] == m["waypoints_total"] >= 15
    assert sitl["rr"]["mean_follow_distance_m"] == pytest.approx(
        python["rr"]["mean_follow_distance_m"], abs=1.5)
    gap = np.hypot(*(follower_track(py_dir) - follower_track(fw_dir)).T)
    assert gap.max() < 10.0  # tracks close, not identical (pot bytes, NMEA rounding)
    events = [json.loads(x) for x in (fw_dir / "events.jsonl").read_text().splitlines()]
    assert [e["mode"] for e in events if e["type"] == "mode" and e["vessel"] == "rr"] == \
        ["follow", "networked"]  # the startup sequence was acknowledged by the firmware
    assert not [e for e in events if e["type"] == "failsafe"]


@needs_firmware
def test_sitl_runs_are_deterministic(tmp_path):
    sc = scenario(FOLLOW.replace("duration: 60", "duration: 20"))
    onboard = sc.links.onboard.model_copy(update={"firmware": "sitl"})
    sc = sc.model_copy(update={"links": sc.links.model_copy(update={"onboard": onboard})})
    twice(sc, tmp_path, 20.0, ("tracks.parquet", "events.jsonl", "metrics.json"))


@needs_firmware
def test_the_avr_image_under_simavr_takes_the_boat_out_of_the_harbour(tmp_path):
    """The AVR build runs at about real time under simavr: 15 s of the same follow-me."""
    avr, _ = run(tmp_path, "simavr", duration=15.0)
    python, _ = run(tmp_path, "python", duration=15.0)
    assert avr["rr"]["waypoints_reached"] >= 3 and avr["rr"]["waypoints_missed"] == 0
    assert avr["rr"]["mean_follow_distance_m"] == pytest.approx(
        python["rr"]["mean_follow_distance_m"], abs=3.0)
    # The AVR answers once it has taken the datagram off its UART and through a loop pass,
    # in a later world step (20 ms): not when the next datagram comes (66.8 ms, once).
    assert python["link"]["rtt_mean_ms"] < avr["link"]["rtt_mean_ms"] < \
        python["link"]["rtt_mean_ms"] + 2 * 20.0


@needs_firmware
def test_cli_firmware_option_and_bad_values(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(FOLLOW.replace("duration: 60", "duration: 5"))
    assert main(["run", str(path), "--firmware", "sitl", "--quiet", "--out",
                 str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "tracks.parquet").exists()
    with pytest.raises(SystemExit) as exc:
        main(["run", str(path), "--firmware", "arduino-ide"])
    assert exc.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


@needs_firmware
def test_fleet_serve_runs_the_firmware_too_and_stops_its_processes(tmp_path):
    from serving import free_tcp_base, free_udp_port

    path = tmp_path / "s.yaml"
    path.write_text(FOLLOW.replace("duration: 60", "duration: 600")
                    + f"mavlink: {{tcp_base_port: {free_tcp_base(2)}}}\n")
    out = tmp_path / "served"
    assert main(["serve", str(path), "--firmware", "sitl", "--duration", "8", "--speedup", "4",
                 "--gcs", f"127.0.0.1:{free_udp_port()}", "--out", str(out)]) == 0
    events = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    assert {"vessel": "rr", "mode": "networked"}.items() <= next(
        e for e in events if e.get("mode") == "networked").items()
    assert (out / "rr.tlog").stat().st_size > 0
    left = subprocess.run(["pgrep", "-f", str(SITL)], capture_output=True, text=True).stdout
    assert left == ""  # every firmware process the run started is gone
