"""The boards' behaviour (vessels/onboard.py) through the shared state-sequence vectors."""

import json
import math

import numpy as np
import pytest
from conftest import ROOT

from vessels.onboard import EgoBoatBoard, RescuerunnerBoard, SensorSettings

DOC = json.loads((ROOT / "tests" / "vectors" / "onboard_sequences.json").read_text())
QUIET = SensorSettings(gps_sigma_m=0.0, gps_speed_sigma_mps=0.0, imu_sigma_deg=0.0)


def board(kind):
    rng = np.random.default_rng(0)
    if kind == "eb":
        return EgoBoatBoard(rng, QUIET)
    return RescuerunnerBoard(rng, QUIET, DOC["failsafe_timeout_s"], DOC["handlebar_max_deg"],
                             DOC["handlebar_rate_deg_s"])


def observed(b, key):
    value = getattr(b, key)
    return dict(value) if key == "rejected" else (value() if callable(value) else value)


@pytest.mark.parametrize("seq", DOC["sequences"], ids=lambda s: s["name"])
def test_state_sequence(seq):
    b = board(seq["board"])
    p = DOC["position"]
    for step in seq["steps"]:
        b.step(step["t"], p["lat"], p["lon"], p["sog_mps"], math.radians(p["cog_deg"]),
               math.radians(p["psi_deg"]))
        if step.get("request") is not None:
            reply = b.handle(step["t"], step["request"].encode("ascii"))
            want = step["reply"]
            assert reply == (None if want is None else want.encode("ascii")), step
        for key, want in step.get("state", {}).items():
            assert observed(b, key) == want, (step, key)


def test_failsafe_is_an_event_with_its_silence():
    b = board("rr")
    b.handle(0.0, b"RRrelayAut")
    for k in range(30):
        b.step(k * 0.1, 57.0, 11.0, 0.0, 0.0, 0.0)
    kinds = [(e[1], e[2]["state"]) for e in b.events]
    assert kinds == [("failsafe", "active")]
    assert b.events[0][2]["silence_s"] == pytest.approx(DOC["failsafe_timeout_s"] + 0.1, abs=0.11)


def test_gps_fixes_come_at_their_rate_with_noise_and_course_only_when_moving():
    b = RescuerunnerBoard(np.random.default_rng(1), SensorSettings(gps_rate_hz=2.0))
    fixes = set()
    for k in range(100):  # 10 s at 10 Hz, moving north-east at 3 m/s, then still
        moving = k < 50
        b.step(k * 0.1, 57.0, 11.0, 3.0 if moving else 0.0, math.radians(45), 0.0)
        fixes.add(b.sensors.data)
    assert 19 <= len(fixes) <= 21  # 2 Hz over 10 s
    assert b.sensors.data.heading_deg == 45  # the course held from the last fix while moving
    errors_m = []
    for k in range(100, 2100):  # 200 s still: 400 fixes
        b.step(k * 0.1, 57.0, 11.0, 0.0, 0.0, 0.0)
        if k % 5 == 0:
            errors_m.append((b.sensors.data.lat_e7 - 570000000) / 1e7 * 111320)
    assert np.std(errors_m) == pytest.approx(1.5, rel=0.2)
