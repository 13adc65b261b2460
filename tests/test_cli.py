"""`fleet run` as a user runs it: the run folder, bad arguments, a blow-up keeps its outputs."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
from conftest import ROOT, scenario

from fleet.run import Run

TRACK_COLUMNS = {"t", "vessel", "x", "y", "psi", "u", "v", "r", "lat", "lon", "throttle",
                 "steering", "active_waypoint"}
METRICS = {"waypoints_total", "waypoints_reached", "waypoints_missed", "max_cross_track_m",
           "mean_cross_track_m", "mean_speed_mps", "contacts"}


def fleet(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "fleet.cli", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def test_run_writes_the_run_folder(tmp_path):
    out = tmp_path / "convoy"
    res = fleet("run", "scenarios/convoy.yaml", "--out", str(out), "--duration", "30",
                "--seed", "5", "--quiet")
    assert res.returncode == 0, res.stderr
    assert {p.name for p in out.iterdir()} >= {"scenario.yaml", "tracks.parquet", "events.jsonl",
                                              "metrics.json", "plots"}
    table = pq.read_table(out / "tracks.parquet")
    assert TRACK_COLUMNS <= set(table.column_names)
    assert set(table.column("vessel").to_pylist()) == {"eb", "rr1", "rr2", "rr3"}
    t = table.column("t").to_numpy()
    assert t.min() == 0.0 and abs(t.max() - 30.0) < 1e-9
    lat = table.column("lat").to_numpy()
    assert np.all(np.abs(lat - 57.6742) < 0.01)  # geodetic columns near the origin
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["seed"] == 5 and metrics["status"] == "completed"
    for vid, m in metrics["vessels"].items():
        assert METRICS <= set(m)
        assert ("mean_follow_distance_m" in m) == vid.startswith("rr")
    for line in (out / "events.jsonl").read_text().splitlines():
        e = json.loads(line)
        assert {"t", "type", "vessel"} <= set(e)
    resolved = (out / "scenario.yaml").read_text()
    assert "seed: 5" in resolved and "duration: 30.0" in resolved
    pictures = {p.name for p in (out / "plots").iterdir()}
    assert "tracks.png" in pictures and "speed-rr1.png" in pictures


def test_bad_arguments_are_clear_errors(tmp_path):
    res = fleet("run", "scenarios/convoy.yaml", "--duration", "-5")
    assert res.returncode == 2 and "must be greater than 0" in res.stderr
    res = fleet("run", str(tmp_path / "missing.yaml"))
    assert res.returncode == 2 and "cannot read" in res.stderr
    assert "Traceback" not in res.stderr


def test_a_blow_up_stops_the_run_naming_vessel_and_time_and_keeps_the_outputs(tmp_path):
    sc = scenario("""
name: blow
duration: 10
outputs: {track_interval_s: 0.1}
vessels:
  - {id: calm, type: egoboat, route: {waypoints: [[100, 0]]}}
  - {id: wild, type: rescuerunner, start: {x: 50}, route: {waypoints: [[100, 50]]}}
""")
    run = Run(sc, tmp_path)
    for _ in range(100):  # two seconds of normal running
        run.loop.step()
    run.world.nu[1, 0] = 1e6  # as if the integration had diverged
    result = run.execute(10.0)
    assert result.status == "failed"
    assert "vessel wild" in result.error and "t=2.02 s" in result.error
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "failed" and metrics["error"] == result.error
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert events[-1]["type"] == "blow_up" and events[-1]["vessel"] == "wild"
    assert pq.read_table(tmp_path / "tracks.parquet").num_rows > 0


def test_ctrl_c_stops_serve_even_when_it_was_started_with_sigint_ignored(tmp_path):
    """A background job of a non-interactive shell (`fleet serve ... &` in a script, a CI job)
    starts with SIGINT ignored; Ctrl-C (kill -INT) must still stop it and leave its outputs."""
    from serving import FLEET, free_tcp_base, free_udp_port

    path = tmp_path / "serve.yaml"
    path.write_text((ROOT / "scenarios" / "serve.yaml").read_text()
                    + f"\nmavlink: {{tcp_base_port: {free_tcp_base(4)}}}\n")
    proc = subprocess.Popen(
        [FLEET, "serve", str(path), "--out", str(tmp_path / "run"), "--gcs",
         f"127.0.0.1:{free_udp_port()}"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        while not (line := proc.stdout.readline()).startswith("serving"):
            assert line, "fleet serve did not start"
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, out
    assert "interrupted" in out
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["status"] == "interrupted"
