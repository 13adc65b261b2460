"""The thesis's sensor chain (chapter 4): the IMU stick's registers, the calibration and the
fusion into a tilt-compensated heading, in the Python boards and the real firmware alike,
and on a boat in waves stepped by the world."""

import datetime
import json
import math
import struct

import numpy as np
import pytest
from conftest import ROOT, needs_firmware

from fleet.config.sea import Environment, Waves, Wind
from fleet.networked.firmware import FirmwareProcess
from fleet.sim.environment import build_sea
from fleet.sim.world import World
from vessels.calibration import calibrate, mag_fit_thesis, true_constants
from vessels.catalog import CATALOG
from vessels.compass import Calibration, CompassState, compass_tables, compass_update
from vessels.imu import (
    FAULT_STUCK_GYRO,
    FAULT_UNREAD,
    Imu,
    ImuSettings,
    ImuState,
    Truth,
    declination_rad,
    earth_field,
    imu_read,
    imu_truth,
)
from vessels.sensors import FIX_OK, fix_sentences, nmea_speed_cms
from vessels.waterjet import Actuation

VECTORS = json.loads((ROOT / "tests" / "vectors" / "imu_fusion.json").read_text())
GOTHENBURG = earth_field(57.6742, 11.8385, datetime.date(2015, 6, 1))


def counts_table(sample) -> np.ndarray:
    """One sample's counts as a (1, 9) table (NaN: the stick did not answer)."""
    c = sample["counts"]
    return np.full((1, 9), np.nan) if c is None else np.array(c, dtype=float)[None, :]


def python_headings() -> list[int]:
    cal = Calibration(*_from_eeprom(VECTORS["eeprom_hex"]))
    cals, st = compass_tables([cal])
    out = []
    for s in VECTORS["samples"]:
        compass_update(cals, st, 0, s["t_ms"], counts_table(s), 0, VECTORS["speed_mps"])
        out.append(int(st[0, CompassState.HEADING_DEG]))
    return out


def _from_eeprom(hex_text: str):
    """The Calibration fields back from the EEPROM block (what the firmware reads)."""
    v = struct.unpack("<20f", bytes.fromhex(hex_text)[4:-1])
    return tuple(v[0:3]), tuple(v[3:6]), tuple(v[6:9]), tuple(v[9:18]), v[18], bool(v[19])


def firmware_headings(kind: str, every: int) -> dict[int, int]:
    """The heading the firmware answers in RR_getData, sent with every `every`-th sample
    (the SITL answers after that sample; the AVR, running free within the clock step, after
    it or before it)."""
    out = {}
    with FirmwareProcess(kind, "rr", eeprom=bytes.fromhex(VECTORS["eeprom_hex"])) as fw:
        lines = ["G " + s for s in fix_sentences(118385000, 576742000, nmea_speed_cms(
            VECTORS["speed_mps"]), 45, 9, 10, FIX_OK, 0.0)]  # the GPS speed it compensates with
        for j, s in enumerate(VECTORS["samples"]):
            c = s["counts"]
            line = "I off" if c is None else "I " + " ".join(map(str, c))
            if j == 0:  # the AVR reads in the first half of each step: sample 0 before 0
                fw.command([*lines, line, "T 190"])
            clock = fw.clock_ms(s["t_ms"] / 1000.0)
            if j % every == every - 1:
                fw.send(b"RR_getData")
            fw.command([line, f"T {clock}"])
            if j % every == every - 1:
                reply = fw.replies()
                out[j] = int(reply[-1].split(b"/")[4])
    return out


def test_the_python_fusion_gives_the_vectors_headings_and_drops_the_bad_samples():
    headings = python_headings()
    assert headings == [s["heading_deg"] for s in VECTORS["samples"]]
    assert VECTORS["dropped"] == {"unread": 15, "saturated": 10, "stuck_gyro": 26}
    assert len(set(headings)) > 60  # the stream turns the boat through a wide arc


@needs_firmware
def test_the_sitl_firmware_gives_the_same_headings_for_the_same_register_stream():
    got = firmware_headings("sitl", 1)
    assert got == {j: s["heading_deg"] for j, s in enumerate(VECTORS["samples"])}


@needs_firmware
def test_the_avr_image_under_simavr_gives_the_same_headings():
    """Queried with every 50th sample: the AVR reads its stick on its own clock within the
    simulator's step, so its answer is the heading after that sample or after the one
    before."""
    got = firmware_headings("simavr", 50)
    h = [s["heading_deg"] for s in VECTORS["samples"]]
    assert len(got) == 12
    assert all(got[j] in (h[j - 1], h[j]) for j in got), (got, {j: h[j - 1:j + 1] for j in got})


def test_the_calibration_finds_the_boats_iron_and_offsets():
    imu = Imu([np.random.default_rng(7)], ImuSettings(), GOTHENBURG)
    truth = true_constants(imu, 0)
    cal, raw = calibrate(imu, 0, declination_rad(GOTHENBURG))
    assert np.allclose(cal.mag_hard_iron_counts, truth["hard_iron"], atol=3.0)
    # W undoes the soft iron: W S is a multiple of the identity
    ws = np.array(cal.mag_soft_iron).reshape(3, 3) @ truth["soft_iron"]
    assert np.allclose(ws / ws[0, 0], np.eye(3), atol=0.01)
    assert np.allclose(cal.gyro_offset_counts, truth["gyro_bias"], atol=1.0)
    assert imu.tables.s[0, ImuState.NEXT_MS] == -1  # the board's own stick was not touched
    b, _ = mag_fit_thesis(raw["mag"])  # the thesis's min/max fit finds the centre too
    assert np.allclose(b, truth["hard_iron"], atol=15.0)


def _wave_run(calibrated: bool, seconds: float = 60.0) -> np.ndarray:
    """A Rescuerunner (6-DOF) at 60 % throttle, helm centred, in a 1 m beam sea, its stick
    read and fused every 20 ms: the heading error (deg) after the first 10 s."""
    vt = CATALOG["rescuerunner"]
    env = Environment(waves=Waves(significant_height_m=1.0, peak_period_s=5.0,
                                  direction_deg=90.0), wind=Wind(speed_mps=6.0))
    world = World([vt], np.array([[0.0, 0.0, 0.0, 10.0]]), 0.02, sea=build_sea(env, 3),
                  six_dof=np.array([True]))
    command = Actuation.zeros(1)
    command[Actuation.ENGINE] = 1.0
    command[Actuation.THROTTLE_PCT] = 60.0
    command[Actuation.MOTOR_STOP] = -1.0
    imu = Imu([np.random.default_rng(11)], ImuSettings(), GOTHENBURG)
    cal = calibrate(imu, 0, declination_rad(GOTHENBURG))[0] if calibrated else Calibration()
    cals, st = compass_tables([cal])
    truth = np.zeros(len(Truth))
    errors, rolls = [], []
    while world.t < seconds:
        world.step(command)
        imu.refill()
        imu_truth(world.eta, world.nu, world.nu_dot, world.vert, world.heave_acc, 0, truth)
        if imu_read(imu.tables, 0, world.t, truth):
            compass_update(cals, st, 0, imu.tables.s[0, ImuState.SAMPLE_MS], imu.tables.s,
                           ImuState.AX, float(world.sog[0]))
        if world.t > 10.0:
            e = st[0, CompassState.PSI] - world.eta[0, 2]
            errors.append(math.degrees((e + math.pi) % (2 * math.pi) - math.pi))
            rolls.append(math.degrees(world.vert[0, 1]))
    assert np.std(rolls) > 2.0  # the sea rolls the boat: tilt compensation has work to do
    return np.array(errors)


def test_a_calibrated_rescuerunner_in_waves_holds_its_heading_and_an_uncalibrated_does_not():
    good = _wave_run(calibrated=True)
    bad = _wave_run(calibrated=False)
    assert np.sqrt(np.mean(good**2)) < 3.0
    assert np.sqrt(np.mean(bad**2)) > 3.0


def test_faults_are_counted_and_dropped_and_a_stuck_gyro_only_loses_its_rates():
    imu = Imu([np.random.default_rng(5)], ImuSettings(), GOTHENBURG,
              {0: [(FAULT_STUCK_GYRO, 1.0, 3.0), (FAULT_UNREAD, 4.0, 4.5)]})
    cals, st = compass_tables([Calibration()])
    truth = np.zeros(len(Truth))
    truth[Truth.FZ] = -9.80665
    reasons = []
    for j in range(250):
        t = 0.02 * j
        imu.refill()
        imu_read(imu.tables, 0, t, truth)
        reasons.append(compass_update(cals, st, 0, imu.tables.s[0, ImuState.SAMPLE_MS],
                                      imu.tables.s, ImuState.AX, 0.0))
        assert 0 <= st[0, CompassState.HEADING_DEG] < 360
    # stuck for samples 50..149 (1 s to 3 s) at the value of sample 49: the 50th repeat
    # (sample 99) on is dropped
    assert reasons.count(2) == 51
    assert reasons.count(0) == 25  # the silent stick, 4 s to 4.5 s
    assert st[0, CompassState.DROPPED_STUCK_GYRO] == 51
    assert reasons[150] == -1  # taken again as soon as the gyro moves


def test_implausible_constants_are_refused_as_the_firmware_refuses_them():
    with pytest.raises(ValueError, match="out of range"):
        Calibration(mag_soft_iron=(1e30, 0, 0, 0, 1, 0, 0, 0, 1))
    with pytest.raises(ValueError, match="out of range"):
        Calibration(declination_rad=float("nan"))


@pytest.mark.parametrize("date, declination", [("2015-06-01", 3.1), ("2026-12-17", 5.3)])
def test_the_world_magnetic_model_gives_gothenburgs_declination(date, declination):
    f = earth_field(57.6742, 11.8385, datetime.date.fromisoformat(date))
    assert math.degrees(declination_rad(f)) == pytest.approx(declination, abs=0.2)
    inclination = math.degrees(math.atan2(f[2], math.hypot(f[0], f[1])))
    assert inclination == pytest.approx(71.5, abs=0.5)


def test_the_accelerometers_specific_force_is_the_worlds_acceleration_less_gravity():
    """Stepped on the world in a full-throttle turn, against an independent reference: the
    NED acceleration differenced from the world's own velocity, turned into the body frame
    (and gravity, the whole of it on z for a 3-DOF hull)."""
    vt = CATALOG["rescuerunner"]
    world = World([vt], np.array([[0.0, 0.0, 0.0, 4.0]]), 0.02)
    command = Actuation.zeros(1)
    command[Actuation.ENGINE] = 1.0
    command[Actuation.THROTTLE_PCT] = 100.0
    command[Actuation.HELM_RAD] = math.radians(20.0)
    command[Actuation.MOTOR] = np.nan
    command[Actuation.MOTOR_STOP] = -1.0
    vel, psi, force = [], [], []
    truth = np.zeros(len(Truth))
    for _ in range(400):  # 8 s: accelerating into the turn, then turning hard
        world.step(command)
        imu_truth(world.eta, world.nu, world.nu_dot, world.vert, world.heave_acc, 0, truth)
        vel.append(world.world_vel[0].copy())
        psi.append(world.eta[0, 2])
        force.append(truth[:3].copy())
    vel, psi, force = np.array(vel), np.array(psi), np.array(force)
    a_ned = (vel[2:] - vel[:-2]) / (2 * 0.02)  # central differences, at samples 1..n-2
    c, s = np.cos(psi[1:-1]), np.sin(psi[1:-1])
    a_body = np.column_stack([c * a_ned[:, 0] + s * a_ned[:, 1],
                              -s * a_ned[:, 0] + c * a_ned[:, 1]])
    got = force[1:-1]
    assert np.abs(a_body).max() > 3.0  # the turn pulls more than 0.3 g sideways
    assert np.allclose(got[:, :2], a_body, atol=0.05 * np.abs(a_body).max())
    assert np.allclose(got[:, 2], -9.80665)
