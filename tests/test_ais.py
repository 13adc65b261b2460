"""AIS (issue 14): every vessel's transponder on a stepped world, read back by gpsd's own
decoder (gpsdecode, Debian's gpsd-clients) from ais.nmea and from fleet serve's UDP."""

import json
import math
import shutil
import socket
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import completed, scenario
from serving import Served

from fleet.apps.run import run_scenario
from fleet.sim.geo import Origin
from fleet.traffic.ais import class_a_interval_s, class_b_interval_s

KNOT = 0.514444
# An ego boat at 8 knots that turns through 90 degrees at 200 m, a Rescuerunner at 19 knots
# (its own MMSI) and one holding: class A at 10 s (3 1/3 s while turning), class B at 30 s;
# static data every 6 minutes.
FLEET = """
name: ais
duration: 400
vessels:
  - {id: eb, type: egoboat, start: {x: 0, y: 0, speed_mps: 4},
     route: {waypoints: [[200, 0], [200, 1400]]}, autopilot: {v_max_mps: 4, v_min_mps: 4}}
  - {id: rr1, type: rescuerunner, mmsi: 265123456, start: {x: 0, y: 100, speed_mps: 10},
     route: {waypoints: [[4000, 100]]}, autopilot: {v_max_mps: 10, v_min_mps: 10}}
  - {id: rr2, type: rescuerunner, start: {x: -100, y: -100}}
"""


def gpsdecode(text: str) -> list[dict]:
    out = subprocess.run(["gpsdecode", "-j"], input=text, capture_output=True, text=True,
                         timeout=60, check=True)
    return [json.loads(line) for line in out.stdout.splitlines()]


pytestmark = pytest.mark.skipif(shutil.which("gpsdecode") is None,
                                reason="gpsdecode (gpsd-clients) is installed by make test")


def test_every_vessel_reports_at_its_class_rate_where_the_world_has_it(tmp_path):
    sc = scenario(FLEET)
    completed(run_scenario(sc, tmp_path, plots=False))
    lines = (tmp_path / "ais.nmea").read_text().splitlines()
    assert all(line.startswith("!AIVDM,") for line in lines)
    reports = gpsdecode("\n".join(lines) + "\n")
    by = {}
    for r in reports:
        by.setdefault((r["mmsi"], r["type"]), []).append(r)
    eb, rr1, rr2 = 265900001, 265123456, 265900002
    assert {m for m, _ in by} == {eb, rr1, rr2}
    assert {t for m, t in by if m == eb} == {1, 5}  # class A
    assert {t for m, t in by if m in (rr1, rr2)} == {18, 24}  # class B
    # static data at the start and 6 minutes on (a type 5 in two sentences; a type 24 in
    # parts A and B, which gpsd reports together once it has both)
    assert len(by[eb, 5]) == 2 and by[eb, 5][0]["shipname"] == "EB"
    assert by[eb, 5][0]["shiptype"] == 51 and by[eb, 5][0]["to_bow"] == 6
    assert sum(line.startswith("!AIVDM,1,1,,") and ",H" in line for line in lines) == 8
    static_b = by[rr1, 24][0]
    assert static_b["shipname"] == "RR1" and static_b["to_bow"] == 2
    # class B above 2 knots (a Rescuerunner idles at 4): every 30 s, t = 0, 30, ..., 390
    assert len(by[rr1, 18]) == len(by[rr2, 18]) == 14
    assert [r["second"] for r in by[rr1, 18]][:3] == [0, 30, 0]
    # class A: 10 s apart on the straight legs, 3 1/3 s while it turns
    t = pq.read_table(tmp_path / "tracks.parquet")
    vessel = np.array(t.column("vessel").to_pylist())
    times = t.column("t").to_numpy()[vessel == "eb"]
    r_deg = np.degrees(np.abs(t.column("r").to_numpy()[vessel == "eb"]))
    turning_s = float(np.count_nonzero(r_deg > 1.0)) * (times[1] - times[0])
    straight = 400.0 - turning_s
    expected = straight / 10.0 + turning_s / (10.0 / 3.0)
    assert turning_s > 5.0  # it did turn
    assert abs(len(by[eb, 1]) - expected) <= 3.0
    assert len(by[eb, 1]) > 400.0 / 10.0 + 1  # more than straight alone would give
    # positions, speeds and headings are the world's at the report's time
    origin = Origin(sc.origin.lat, sc.origin.lon)
    x, y = (t.column(c).to_numpy() for c in ("x", "y"))
    on = vessel == "rr1"
    for k, r in enumerate(by[rr1, 18]):
        n, e = origin.to_ned(r["lat"], r["lon"])
        at = 0.2 + 30.0 * k  # the second vessel's first report, 0.2 s into the run
        assert math.hypot(n - np.interp(at, times, x[on]), e - np.interp(at, times, y[on])) \
            < 0.5
        assert r["speed"] == pytest.approx(10.0 / KNOT, abs=0.6)
        assert r["heading"] in (359, 0, 1)
        assert min(r["course"], 360.0 - r["course"]) < 1.5  # due north


def test_the_reporting_intervals_are_itu_r_m1371s():
    knots = np.array([0.0, 2.0, 2.1, 13.9, 14.1, 23.0, 23.1, 40.0])
    steady, turning = np.zeros(8, dtype=bool), np.ones(8, dtype=bool)
    assert class_a_interval_s(knots, steady).tolist() == [10, 10, 10, 10, 6, 6, 2, 2]
    assert class_a_interval_s(knots, turning).tolist() == pytest.approx(
        [10 / 3] * 4 + [2] * 4)
    assert class_b_interval_s(knots).tolist() == [180, 180, 30, 30, 30, 30, 30, 30]


def test_an_mmsi_given_twice_is_a_scenario_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = FLEET.replace("{id: rr2, type: rescuerunner,",
                         "{id: rr2, type: rescuerunner, mmsi: 265123456,")
    bad.write_text(text)
    out = subprocess.run([sys.executable, "-m", "fleet", "validate", str(bad)],
                         capture_output=True, text=True, timeout=60)
    line = 1 + next(k for k, s in enumerate(text.splitlines()) if "rr2" in s)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{bad}:{line}: vessels[2].mmsi: AIS MMSI 265123456 is given to rr1 too" in out.stderr


def test_fleet_serve_sends_the_sentences_on_udp(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx:
        rx.bind(("127.0.0.1", 0))
        rx.settimeout(0.5)
        port = rx.getsockname()[1]
        text = FLEET.replace("duration: 400", "duration: 600") + \
            f"ais: {{udp: '127.0.0.1:{port}'}}\n"
        served = Served(text, tmp_path, 3, speedup=10.0)
        datagrams = []
        try:
            assert any(f"ais: !AIVDM -> udp 127.0.0.1:{port}" in line for line in served.banner)
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and len(datagrams) < 12:
                try:
                    datagrams.append(rx.recv(2048))
                except TimeoutError:
                    continue
        finally:
            code, out = served.stop()
        assert code == 0, out
    assert len(datagrams) >= 12
    assert all(d.startswith(b"!AIVDM,") and d.endswith(b"\r\n") for d in datagrams)
    reports = gpsdecode(b"".join(datagrams).decode("ascii"))
    assert {r["mmsi"] for r in reports} == {265900001, 265123456, 265900002}
    # what went out on UDP is what the run logged
    logged = (served.out / "ais.nmea").read_text().splitlines()
    sent = [d.decode("ascii").rstrip("\r\n") for d in datagrams]
    assert sent == logged[:len(sent)]
