"""The boards' behaviour (vessels/onboard.py) through the shared state-sequence vectors."""

import json
import math

import numpy as np
import pytest
from conftest import ROOT
from handlebar import Handlebar

from vessels.imu import ImuSettings, at_rest
from vessels.onboard import BoardInt, EgoBoatBoard, RescuerunnerBoard
from vessels.sensors import SensorSettings

pytestmark = pytest.mark.boundscheck  # also run with NUMBA_BOUNDSCHECK=1

DOC = json.loads((ROOT / "tests" / "vectors" / "onboard_sequences.json").read_text())
# noise-free sensors, a stick without errors in a field without declination
QUIET = SensorSettings(gps_sigma_m=0.0, gps_speed_sigma_mps=0.0, imu=ImuSettings(*[0.0] * 9),
                       field_ned_nt=(16000.0, 0.0, 48000.0))
STILL = at_rest(0.0)
TICK_S = 0.01  # the board and its handlebar advance in steps of this


def board(kind):
    rng = np.random.default_rng(0)
    if kind == "eb":
        return EgoBoatBoard(rng, QUIET)
    return RescuerunnerBoard(rng, QUIET, DOC["failsafe_timeout_s"])


def observed(b, key):
    value = getattr(b, key)
    return dict(value) if key == "rejected" else (value() if callable(value) else value)


def advance(b, bar, t_from, t_to):
    """Step board b and its handlebar from t_from to t_to."""
    p = DOC["position"]
    t = t_from
    while True:
        t = min(t + TICK_S, t_to)
        pins = b.pins
        pulses = bar.advance(TICK_S, pins["motor"], bool(pins["steering_auto"]))
        b.step(t, p["lat"], p["lon"], p["sog_mps"], math.radians(p["cog_deg"]),
               at_rest(math.radians(p["psi_deg"])), pulses)
        if t >= t_to - 1e-9:
            return


@pytest.mark.parametrize("seq", DOC["sequences"], ids=lambda s: s["name"])
def test_state_sequence(seq):
    b, bar, t = board(seq["board"]), Handlebar(), 0.0
    for step in seq["steps"]:
        advance(b, bar, t, step["t"])
        t = step["t"]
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
        b.step(k * 0.1, 57.0, 11.0, 0.0, 0.0, STILL)
    kinds = [(e[1], e[2]["state"]) for e in b.events]
    assert b.pins["pot"] == 26  # idle
    assert kinds == [("failsafe", "active")]
    assert b.events[0][2]["silence_s"] == pytest.approx(DOC["failsafe_timeout_s"] + 0.1, abs=0.11)


def test_gps_fixes_come_at_their_rate_with_noise_and_course_only_when_moving():
    b = RescuerunnerBoard(np.random.default_rng(1),
                          SensorSettings(gps_rate_hz=2.0, gps_correlation_s=0.0))  # white
    fixes = set()
    for k in range(100):  # 10 s at 10 Hz, moving north-east at 3 m/s, then still
        moving = k < 50
        b.step(k * 0.1, 57.0, 11.0, 3.0 if moving else 0.0, math.radians(45), STILL)
        d = b.data  # position and speed (the IMU heading has noise of its own)
        fixes.add((d.lon_e7, d.lat_e7, d.speed_cms))
    assert 19 <= len(fixes) <= 21  # 2 Hz over 10 s
    assert b.data.heading_deg == 45  # the course held from the last fix while moving
    errors_m = []
    for k in range(100, 2100):  # 200 s still: 400 fixes
        b.step(k * 0.1, 57.0, 11.0, 0.0, 0.0, STILL)
        if k % 5 == 0:
            errors_m.append((b.data.lat_e7 - 570000000) / 1e7 * 111320)
    assert np.std(errors_m) == pytest.approx(1.5, rel=0.2)


def test_the_motor_chases_a_set_nav_target_on_the_pulse_count_within_half_a_pulse():
    b, bar = board("rr"), Handlebar()
    for request in (b"RR_Man2Aut", b"RRrelayAut", b"setNav020/000"):
        b.handle(0.0, request)
    advance(b, bar, 0.0, 1.0)  # 20 degrees at 45 deg/s: 0.44 s
    assert b.pins["motor"] == 0
    assert abs(b.table.i[BoardInt.HANDLEBAR_MDEG, 0] - 20_000) <= 330  # counted: within half
    assert abs(bar.deg - 20.0) <= 0.66 + 0.45  # the handlebar: a pulse and a tick's travel
    b.handle(1.0, b"setNav-20/000")
    advance(b, bar, 1.0, 2.5)
    assert abs(b.table.i[BoardInt.HANDLEBAR_MDEG, 0] + 20_000) <= 330
    assert abs(bar.deg + 20.0) <= 0.66 + 0.45
