"""A run's folder survives what can befall it: a SIGKILL leaves tracks and links that `fleet
repair` (or the next `fleet view`) makes a readable folder with metrics marked killed."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest
from conftest import ROOT


def fleet(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "fleet", *args], capture_output=True,
                          text=True, timeout=timeout, cwd=ROOT)


def test_a_killed_run_keeps_what_it_wrote_and_fleet_repair_makes_its_folder_readable(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "fleet", "run", "scenarios/large_fleet.yaml",
                             "--duration", "3000", "--out", str(out), "--quiet"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    stream = out / "tracks.parquet.stream"
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:  # a few row groups on disk, the run going on
            if stream.exists() and stream.stat().st_size > 3_000_000:
                break
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.2)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert not (out / "tracks.parquet").exists() and not (out / "metrics.json").exists()
    done = fleet("repair", str(out))
    assert done.returncode == 0, done.stderr
    assert "tracks.parquet:" in done.stdout and "status killed" in done.stdout
    tracks = pq.read_table(out / "tracks.parquet")
    t = tracks["t"].to_numpy()
    assert tracks.num_rows > 10_000 and (t[1:] >= t[:-1]).all() and t[-1] > 20.0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "killed" and metrics["duration_s"] == t[-1]
    for line in (out / "events.jsonl").read_text().splitlines():
        json.loads(line)  # no line cut short
    again = fleet("repair", str(out))
    assert again.returncode == 0 and "nothing to repair" in again.stdout


def test_repair_refuses_a_folder_that_is_no_run(tmp_path):
    done = fleet("repair", str(tmp_path))
    assert done.returncode == 2 and "not a run folder" in done.stderr


def test_a_full_disk_is_one_line_and_what_was_written_stays_readable(tmp_path):
    disk = tmp_path / "disk"
    disk.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(disk)],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {mounted.stderr.strip()}")
    try:
        done = fleet("run", "scenarios/convoy.yaml", "--duration", "3000", "--out",
                     str(disk / "run"), "--quiet", timeout=300)
        assert done.returncode == 1, done.stderr
        said = [x for x in done.stderr.splitlines() if x.startswith("fleet run:")]
        assert len(said) == 1 and "Traceback" not in done.stderr, done.stderr
        assert "No space left on device while writing" in said[0] and "is kept" in said[0]
        for line in (disk / "run" / "events.jsonl").read_text().splitlines()[:-1]:
            json.loads(line)  # all but the line the disk cut
        shutil.copytree(disk / "run", tmp_path / "moved")  # to a disk with room
    finally:
        subprocess.run(["umount", str(disk)], check=False)
    repaired = fleet("repair", str(tmp_path / "moved"))
    assert repaired.returncode == 0, repaired.stderr
    assert pq.read_table(tmp_path / "moved" / "tracks.parquet").num_rows > 0
    assert json.loads((tmp_path / "moved" / "metrics.json").read_text())["status"] == "killed"


def test_ctrl_c_while_the_plots_are_drawn_never_leaves_a_completed_run_without_them(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "fleet", "run", "scenarios/large_fleet.yaml",
                             "--out", str(out), "--quiet"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 240
        while not (out / "metrics.json").exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)  # the run has ended: the plots are being drawn
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    metrics = json.loads((out / "metrics.json").read_text())
    if metrics["status"] == "completed":  # the plots were done before the signal came
        assert (out / "plots" / "tracks.png").exists()
    else:
        assert metrics["status"] == "interrupted" and "plots" in metrics["error"]
        assert proc.returncode == 130 and "Traceback" not in err, err


def test_a_killed_serve_keeps_its_tlogs_to_the_last_second_and_repairs(tmp_path):
    from serving import Served, mavutil

    s = Served((ROOT / "scenarios" / "serve.yaml").read_text(), tmp_path, 4)
    try:
        time.sleep(6.0)
        s.proc.kill()  # SIGKILL: no clean stop, no flush at the end
        s.proc.wait(timeout=30)
    finally:
        s.stop()
    tlog = mavutil.mavlink_connection(str(s.out / "eb.tlog"))
    beats = 0
    while tlog.recv_match(type="HEARTBEAT") is not None:
        beats += 1
    assert beats >= 2  # the streams' first seconds, flushed as they went
    done = fleet("repair", str(s.out))  # too short for a row group of tracks: metrics only
    assert done.returncode == 0 and "status killed" in done.stdout, done.stdout + done.stderr
    assert json.loads((s.out / "metrics.json").read_text())["status"] == "killed"
