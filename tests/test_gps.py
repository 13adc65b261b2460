"""The GPS shield: fixes with a wandering error and a lag, what its sentences carry, and the
dropouts, glitches and corrupt sentences a board counts, drops and logs, in the Python boards
and the real firmware alike."""

import math

import numpy as np
import pytest
from conftest import needs_firmware

from fleet.networked.firmware import FirmwareBoard
from vessels.imu import Imu, at_rest
from vessels.onboard import BoardInt, RescuerunnerBoard
from vessels.sensors import (
    FIX_OK,
    BoardSensors,
    GpsEvent,
    SensorFix,
    Sensors,
    SensorSettings,
    fix_sentences,
    nmea_angle_e7,
    sense,
)

M_PER_DEG = 111_320.0


def errors_north(settings: SensorSettings, fixes: int, seed: int = 3) -> np.ndarray:
    """The north error (m) of a still receiver's fixes."""
    g = Sensors([np.random.default_rng(seed)], settings)
    out = []
    t = 0.0
    for _ in range(fixes):
        g.refill()
        assert sense(g.tables, 0, t, 57.0, 11.0, 0.0, 0.0)
        out.append((g.tables.fix[SensorFix.LAT_E7, 0] / 1e7 - 57.0) * M_PER_DEG)
        t += 0.2
    return np.array(out)


def autocorrelation(x: np.ndarray, lag: int) -> float:
    x = x - x.mean()
    return float(np.dot(x[:-lag], x[lag:]) / np.dot(x, x))


def test_the_error_wanders_with_its_correlation_time_and_white_when_asked():
    wandering = errors_north(SensorSettings(gps_correlation_s=60.0), 30_000)  # 6000 s
    white = errors_north(SensorSettings(gps_correlation_s=0.0), 30_000)
    assert np.std(wandering) == pytest.approx(1.5, rel=0.15)
    assert np.std(white) == pytest.approx(1.5, rel=0.05)
    # a Gauss-Markov error correlates as exp(-lag / tau): 10 s apart at tau 60 s, 0.85
    assert autocorrelation(wandering, 50) == pytest.approx(math.exp(-10 / 60), abs=0.05)
    assert abs(autocorrelation(white, 50)) < 0.03
    # successive fixes of a still boat: steps of a few centimetres, not a metre and a half
    assert np.std(np.diff(wandering)) < 0.2


def test_a_fix_reports_where_the_boat_was_a_lag_ago():
    g = Sensors([np.random.default_rng(0)], SensorSettings(gps_sigma_m=0.0, gps_lag_s=0.3))
    assert sense(g.tables, 0, 0.0, 57.0, 11.0, 10.0, 0.0)  # 10 m/s north
    behind_m = (57.0 - g.tables.fix[SensorFix.LAT_E7, 0] / 1e7) * M_PER_DEG
    assert behind_m == pytest.approx(3.0, abs=0.02)


@pytest.mark.parametrize("value", [57.6742, -33.9000001, 11.8385, -18.5, 0.0, 179.9999999])
def test_the_sentences_carry_exactly_the_fix(value):
    e7 = nmea_angle_e7(value)
    assert abs(e7 - round(value * 1e7)) <= 1
    rmc = fix_sentences(e7, e7 if abs(value) <= 90 else 0, 1234, 45, 9, 10, FIX_OK, 0.0)[0]
    minutes = rmc.split(",")[5]
    degrees, rest = int(minutes[:3]), float(minutes[3:]) / 60
    assert round((degrees + rest) * 1e7) == abs(e7)


def quiet(**kw) -> SensorSettings:
    return SensorSettings(gps_sigma_m=0.0, gps_speed_sigma_mps=0.0, gps_lag_s=0.0, **kw)


def drive(board, seconds: float, events_of=lambda b: b.events):
    """A board on a boat at 5 m/s north for `seconds`: its data answers every 0.1 s."""
    out = []
    for k in range(round(seconds / 0.02)):
        t = k * 0.02
        north_m = 5.0 * t
        board.step(t, 57.0 + north_m / M_PER_DEG, 11.0, 5.0, 0.0, at_rest(0.0))
        if k % 5 == 0:
            answer = board.handle(t, b"RR_getData")
            if isinstance(board, FirmwareBoard):  # the SITL: one answer, in the same pass
                (answer,) = answer
            out.append(answer)
    return out


def test_dropouts_glitches_and_corrupt_sentences_in_the_python_board():
    events = {"dropout": GpsEvent("dropout", 2.0, 3.0),
              "glitch": GpsEvent("glitch", 2.0, 3.0, (30.0, 0.0)),
              "corrupt": GpsEvent("corrupt", 2.0, 2.5)}
    seen = {}
    for kind, e in events.items():
        b = RescuerunnerBoard(np.random.default_rng(1), quiet(), gps_events=[e])
        answers = drive(b, 5.0)
        lat = [int(a.split(b"/")[1].replace(b".", b"")) for a in answers]
        seen[kind] = (lat, [(ev[1], ev[0]) for ev in b.events], b.table.i)
    lat, ev, _ = seen["dropout"]
    assert lat[20] == lat[29]  # 2-3 s: the last fix held
    assert lat[31] > lat[29]
    assert ev == [("gps_no_fix", 2.0)]
    lat, ev, _ = seen["glitch"]
    assert (lat[25] - lat[19]) / 1e7 * M_PER_DEG == pytest.approx(30 + 3, abs=0.6)
    assert ev == []
    lat, ev, i = seen["corrupt"]
    assert ev == [("nmea_dropped", 2.0)]
    assert i[BoardInt.NMEA_DROPPED, 0] == 3 * 3  # three fixes, three sentences each


@needs_firmware
@pytest.mark.parametrize("kind", ["dropout", "corrupt"])
def test_the_sitl_firmware_reads_the_same_fixes_and_counts_the_same_bad_sentences(kind):
    """The same receiver into the Python board and the SITL firmware: the same data answers
    (but the IMU heading, tests/test_compass.py), the same sentences dropped, the same
    events."""
    event = GpsEvent(kind, 2.0, 2.5)
    settings = SensorSettings(gps_lag_s=0.1)  # noisy, wandering: the fixes differ each time
    py = RescuerunnerBoard(np.random.default_rng(8), settings, gps_events=[event])
    rng = np.random.default_rng(8)
    gps = Sensors([rng], settings, {0: [event]})
    fw = FirmwareBoard("sitl", "rr", BoardSensors(gps, Imu([rng], settings.imu,
                                                           settings.field_ned_nt), 0))
    try:
        got = [[a.split(b"/")[:4] for a in drive(b, 4.0)] for b in (py, fw)]
        assert got[0] == got[1]
        assert len({tuple(a) for a in got[0]}) > 15  # the fixes moved
        dropped = 9 if kind == "corrupt" else 0
        assert int(fw.out["nmea_dropped"]) == dropped
        assert [e[:2] for e in py.events] == [e[:2] for e in fw.events] == [
            (2.0, "gps_no_fix" if kind == "dropout" else "nmea_dropped")]
    finally:
        fw.close()
