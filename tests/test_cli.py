"""`fleet run` as a user runs it: the run folder, bad arguments, a blow-up keeps its outputs."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, scenario

from fleet.apps.run import Run

TRACK_COLUMNS = {"t", "vessel", "x", "y", "psi", "u", "v", "r", "lat", "lon", "throttle",
                 "steering", "active_waypoint"}
METRICS = {"waypoints_total", "waypoints_reached", "waypoints_missed", "max_cross_track_m",
           "mean_cross_track_m", "mean_speed_mps", "contacts"}


def fleet(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "fleet", *args], capture_output=True,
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


def test_version_and_a_subcommands_own_usage():
    res = fleet("--version")
    assert res.returncode == 0 and res.stdout.startswith("fleet ")
    res = fleet("run", "scenarios/convoy.yaml", "--bogus")
    assert res.returncode == 2
    assert res.stderr.startswith("usage: fleet run ")
    assert "fleet run: error: unrecognized arguments: --bogus" in res.stderr


def test_out_is_a_writable_empty_folder_or_a_one_line_error(tmp_path):
    a_file = tmp_path / "afile"
    a_file.write_text("mine")
    for out, says in ((a_file, "exists and is not a folder"), ("/proc/x", "cannot write there")):
        res = fleet("run", "scenarios/convoy.yaml", "--out", str(out), "--duration", "1")
        assert res.returncode == 2, res.stderr
        assert res.stderr.startswith(f"fleet run: --out {out}: {says}")
        assert len(res.stderr.strip().splitlines()) == 1
    assert a_file.read_text() == "mine"

    run = tmp_path / "run"
    assert fleet("run", "scenarios/convoy.yaml", "--out", str(run), "--duration", "4",
                 "--quiet").returncode == 0
    before = (run / "metrics.json").read_text()
    for command in (["run", "scenarios/convoy.yaml", "--duration", "1"], ["thesis"],
                    ["sweep", "scenarios/convoy.yaml", "--set", "seed=1"]):
        res = fleet(*command, "--out", str(run), "--quiet")
        assert res.returncode == 2 and "not empty" in res.stderr and "--force" in res.stderr
    assert (run / "metrics.json").read_text() == before  # nothing was touched
    res = fleet("run", "scenarios/convoy.yaml", "--out", str(run), "--duration", "1", "--quiet",
                "--force")
    assert res.returncode == 0, res.stderr
    assert json.loads((run / "metrics.json").read_text())["duration_s"] == 1.0


def test_serve_on_a_busy_port_names_it_and_the_option_and_leaves_no_folder(tmp_path):
    import socket

    from serving import free_tcp_base, free_udp_port

    base = free_tcp_base(4)
    out = tmp_path / "run"
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", base + 10))  # vessel 1's TCP port
        busy.listen()
        res = fleet("serve", "scenarios/serve.yaml", "--tcp-base-port", str(base),
                    "--duration", "1", "--out", str(out), "--gcs", f"127.0.0.1:{free_udp_port()}")
    assert res.returncode == 2
    assert res.stderr.strip() == (f"fleet serve: TCP port 127.0.0.1:{base + 10} (vessel 1) is "
                                  "in use; move it with --tcp-base-port N, or --no-tcp")
    assert not out.exists()

    udp_base = free_udp_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        try:
            busy.bind(("127.0.0.1", udp_base + 2))
        except OSError:
            pytest.skip("the port above a free one is taken")
        res = fleet("serve", "scenarios/serve.yaml", "--no-tcp", "--udp-base-port",
                    str(udp_base), "--duration", "1", "--out", str(out))
    assert res.returncode == 2
    assert f"UDP port 127.0.0.1:{udp_base + 2} (vessel 2) is in use; move it with " \
        "--udp-base-port N" in res.stderr
    assert not out.exists()

    out.mkdir()  # another run's folder, written into with --force: a failed start keeps it
    (out / "metrics.json").write_text("theirs")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", base))
        busy.listen()
        res = fleet("serve", "scenarios/serve.yaml", "--tcp-base-port", str(base), "--force",
                    "--duration", "1", "--out", str(out), "--gcs", f"127.0.0.1:{free_udp_port()}")
    assert res.returncode == 2 and "is in use" in res.stderr
    assert [p.name for p in out.iterdir()] == ["metrics.json"]
    assert (out / "metrics.json").read_text() == "theirs"


def test_serve_sends_to_a_gcs_named_localhost_from_the_udp_ports_asked_for(tmp_path):
    import socket

    from serving import free_udp_port

    gcs, udp_base = free_udp_port(), free_udp_port()
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", gcs))
        sock.settimeout(0.5)
        proc = subprocess.Popen(
            [sys.executable, "-m", "fleet", "serve", "scenarios/serve.yaml", "--gcs",
             f"localhost:{gcs}", "--no-tcp", "--udp-base-port", str(udp_base), "--duration",
             "3", "--out", str(tmp_path / "run")], cwd=ROOT, stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT, text=True)
        try:
            senders = set()
            deadline = time.monotonic() + 120
            while len(senders) < 4 and time.monotonic() < deadline and proc.poll() is None:
                try:
                    senders.add(sock.recvfrom(4096)[1])
                except TimeoutError:
                    continue
            out, _ = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert senders == {("127.0.0.1", udp_base + i) for i in range(4)}, out
    assert proc.returncode == 0, out
    assert f"udp localhost:{gcs} from 127.0.0.1:{udp_base}" in out and "tcp " not in out
    assert (tmp_path / "run" / "plots" / "tracks.png").exists()  # fleet run's files, all


def test_the_first_run_says_it_is_compiling_and_later_runs_do_not(tmp_path):
    import os

    empty_cache = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    proc = subprocess.Popen([sys.executable, "-m", "fleet", "run", "scenarios/convoy.yaml",
                             "--out", str(tmp_path / "first"), "--quiet"], cwd=ROOT,
                            env=empty_cache, stderr=subprocess.PIPE, text=True)
    try:
        first_line = proc.stderr.readline()  # said before compiling starts: stop it there
    finally:
        proc.kill()
        proc.communicate()
    assert first_line == "fleet: compiling kernels, first run only (a minute or two)\n"
    for later in ("warm", "later"):  # the first of them may be the suite's first run
        res = fleet("run", "scenarios/convoy.yaml", "--out", str(tmp_path / later),
                    "--duration", "1", "--quiet")
    assert res.returncode == 0 and res.stderr == ""
