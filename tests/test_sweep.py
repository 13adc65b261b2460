"""`fleet sweep` as a user runs it: overrides checked before any run, failures on the console
and in the exit status, an unreachable scheduler in one line, Ctrl-C keeping what finished."""

import os
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
from conftest import ROOT

from fleet.apps.sweep import write_results

SHORT = """
name: short
duration: {duration}
outputs: {{plots: false}}
vessels:
  - {{id: eb, type: egoboat, route: {{waypoints: [[100, 0]]}}}}
  - {{id: rr, type: rescuerunner, start: {{x: 20}}, route: {{waypoints: [[100, 20]]}}}}
"""
SPEED = "vessels.rr.start.speed_mps"


def short(folder, duration=3):
    path = folder / "short.yaml"
    path.write_text(SHORT.format(duration=duration))
    return path


def sweep(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "fleet", "sweep", *args, "--quiet"],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT)


def test_an_override_the_schema_rejects_is_an_error_before_any_run(tmp_path):
    out = tmp_path / "out"
    res = sweep(str(short(tmp_path)), "--set", "autopilt.r_a_m=5", "--out", str(out))
    assert res.returncode == 2
    assert res.stderr == "fleet sweep: --set autopilt.r_a_m=5: short.yaml:2: autopilt: " \
        "unknown field\n"
    res = sweep(str(short(tmp_path)), "--set", "vessels.rr.autopilot.r_a_m=10,-1", "--out",
                str(out))
    assert res.returncode == 2
    assert res.stderr.startswith("fleet sweep: --set vessels.rr.autopilot.r_a_m=-1: ")
    assert not out.exists()


def test_failed_runs_are_listed_and_the_exit_status_says_how_many(tmp_path):
    path = short(tmp_path)
    res = sweep(str(path), "--set", f"{SPEED}=0,1e200", "--out", str(tmp_path / "some"))
    assert res.returncode == 3, res.stderr
    assert res.stderr == f"failed: {SPEED}=1e200 seed=0: numerical blow-up: vessel rr at " \
        "t=0.02 s: state is not finite\n"
    assert res.stdout.startswith("2 runs (1 failed): ")
    rows = pq.read_table(tmp_path / "some" / "results.parquet").to_pylist()
    assert [r["status"] for r in rows] == ["completed", "failed"]

    res = sweep(str(path), "--set", f"{SPEED}=1e200", "--out", str(tmp_path / "all"))
    assert res.returncode == 1 and res.stdout.startswith("1 runs (1 failed)")
    res = sweep(str(path), "--set", f"{SPEED}=0,1", "--out", str(tmp_path / "none"))
    assert res.returncode == 0 and not res.stderr


def test_an_unreachable_scheduler_is_one_line_naming_it(tmp_path):
    import socket

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    t0 = time.monotonic()
    res = sweep(str(short(tmp_path)), "--scheduler", address, "--out", str(tmp_path / "out"))
    assert time.monotonic() - t0 < 60
    assert res.returncode == 2
    assert res.stderr == f"fleet sweep: --scheduler {address}: no Dask scheduler answered " \
        "there within 5 s\n"
    assert not (tmp_path / "out").exists()


def test_ctrl_c_mid_sweep_keeps_every_finished_run_and_shows_only_fleets_words(tmp_path):
    """Ctrl-C at a terminal reaches the whole process group: fleet and Dask's workers."""
    out = tmp_path / "out"
    results = out / "results.parquet"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fleet", "sweep", str(short(tmp_path, duration=20)),
         "--repeats", "40", "--out", str(out), "--quiet"], cwd=ROOT,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        seen = 0
        while time.monotonic() < deadline and proc.poll() is None and seen < 2:
            time.sleep(0.2)
            if results.exists():
                with results.open("rb") as f:  # one open: the sweep may replace it meanwhile
                    seen = pq.read_table(f).num_rows
        assert seen >= 2, "no run finished"
        os.killpg(proc.pid, signal.SIGINT)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 130, stderr
    assert stderr == "fleet: interrupted; what had finished is written\n"
    rows = pq.read_table(results).to_pylist()
    assert len(rows) == 40 and [r["seed"] for r in rows] == list(range(40))
    done = [r for r in rows if r["status"] == "completed"]
    assert len(done) >= seen
    assert {r["status"] for r in rows} == {"completed", "cancelled"}
    assert all(r["vessels.rr.mean_speed_mps"] > 0 for r in done)
    # --resume keeps the completed runs (one of them marked, to see that it is not run again)
    # and runs the rest
    marked = done[0]["seed"]
    for r in rows:
        if r["seed"] == marked:
            r["vessels.rr.mean_speed_mps"] = -1.0
    write_results(results, rows)
    again = sweep(str(short(tmp_path, duration=20)), "--repeats", "40", "--out", str(out),
                  "--resume")
    assert again.returncode == 0, again.stderr
    resumed = pq.read_table(results).to_pylist()
    assert [r["seed"] for r in resumed] == list(range(40))
    assert {r["status"] for r in resumed} == {"completed"}
    speed = {r["seed"]: r["vessels.rr.mean_speed_mps"] for r in resumed}
    assert speed[marked] == -1.0 and all(v > 0 for k, v in speed.items() if k != marked)
    other = sweep(str(short(tmp_path, duration=20)), "--repeats", "7", "--out", str(out),
                  "--resume")
    assert other.returncode == 2 and "holds another sweep" in other.stderr


def test_a_sweep_on_a_running_scheduler_and_on_one_without_workers(tmp_path):
    from distributed import LocalCluster

    path = short(tmp_path)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        res = sweep(str(path), "--set", f"{SPEED}=0,1", "--scheduler",
                    cluster.scheduler_address, "--out", str(tmp_path / "out"))
        assert res.returncode == 0, res.stderr
        rows = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
        assert [r["status"] for r in rows] == ["completed", "completed"]
    with LocalCluster(n_workers=0, processes=True, host="127.0.0.1",
                      dashboard_address=None) as idle:
        t0 = time.monotonic()
        res = sweep(str(path), "--scheduler", idle.scheduler_address, "--out",
                    str(tmp_path / "idle"))
        assert time.monotonic() - t0 < 120
    assert res.returncode == 2
    assert res.stderr.startswith(f"fleet sweep: --scheduler {idle.scheduler_address}: no "
                                 "worker joined it within 30 s")
    assert not (tmp_path / "idle").exists()
