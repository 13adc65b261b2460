"""One conformance suite, three implementations of the boards: the Python model
(vessels/onboard.py), the host SITL process and the AVR image under simavr. Every shared
vector (tests/vectors/*.json) gives the same replies and the same state changes: relays,
potentiometer byte, handlebar motor, status flags and data answers; the handlebar target and
the rejected counters where the implementation exposes them. Each runs on its simulated
clock, with the handlebar its motor turns (tests/handlebar.py) feeding back IR pulses."""

import json
import math

import numpy as np
import pytest
from conftest import ROOT, needs_firmware
from handlebar import Handlebar

from fleet.networked.firmware import FirmwareProcess
from links.arduino import MAX_DATAGRAM
from vessels.imu import ImuSettings, at_rest
from vessels.onboard import EgoBoatBoard, RescuerunnerBoard
from vessels.sensors import FIX_OK, SensorSettings, fix_sentences, nmea_angle_e7, nmea_speed_cms

SEQUENCES = json.loads((ROOT / "tests" / "vectors" / "onboard_sequences.json").read_text())
PROTOCOL = json.loads((ROOT / "tests" / "vectors" / "arduino_protocol.json").read_text())
POS = SEQUENCES["position"]
# noise-free sensors, a stick without errors in a field without declination
QUIET = SensorSettings(gps_sigma_m=0.0, gps_speed_sigma_mps=0.0, imu=ImuSettings(*[0.0] * 9),
                       field_ned_nt=(16000.0, 0.0, 48000.0))
WINDOW_S = 0.01  # firmware: a request is sent at t and handled by t + WINDOW_S
TICK_S = 0.01  # every implementation and its handlebar advance in steps of this
SENSORS_S = 0.15  # the GPS sentence takes 80 ms at 9600 baud: t = 0 comes after it
PINS = ("ignition", "starter", "throttle_auto", "steering_auto", "pot", "motor")


def datagram(v) -> bytes:
    return bytes.fromhex(v["datagram_hex"]) if "datagram_hex" in v else v["datagram"].encode()


class Implementation:
    """One board on its simulated clock, with the handlebar its motor turns."""

    def __init__(self, role):
        self.role = role
        self.t = 0.0
        self.bar = Handlebar()

    def advance(self, t):
        while self.t + TICK_S < t - 1e-9:
            self._tick(self.t + TICK_S)
        self._tick(t)

    def _tick(self, t):
        pins = self.outputs()
        pulses = self.bar.advance(t - self.t, pins.get("motor", 0),
                                  bool(pins.get("steering_auto", 0)))
        self._step(t, pulses)
        self.t = t


class PythonModel(Implementation):
    exposes_rejected = True

    def __init__(self, role):
        super().__init__(role)
        rng = np.random.default_rng(0)  # unused: the sensors are noise-free
        self.b = (EgoBoatBoard(rng, QUIET) if role == "eb" else
                  RescuerunnerBoard(rng, QUIET, SEQUENCES["failsafe_timeout_s"]))

    def _step(self, t, pulses):
        self.b.step(t, POS["lat"], POS["lon"], POS["sog_mps"], math.radians(POS["cog_deg"]),
                    at_rest(math.radians(POS["psi_deg"])), pulses)

    def request(self, t, d):
        self.advance(t)
        return self.b.handle(t, d)

    def outputs(self):
        return {} if self.role == "eb" else {k: self.b.pins[k] for k in PINS}

    def target_deg(self):
        return self.b.handlebar_target_deg

    def rejected(self):
        return dict(self.b.rejected)

    def close(self):
        pass


class Firmware(Implementation):
    """A firmware process on its simulated clock."""

    def __init__(self, kind, role):
        super().__init__(role)
        self.fw = FirmwareProcess(kind, role)
        self.exposes_rejected = kind == "sitl"
        self.out = {}
        self.pulses_fed = 0
        fix = fix_sentences(nmea_angle_e7(POS["lon"]), nmea_angle_e7(POS["lat"]),
                            nmea_speed_cms(POS["sog_mps"]), round(POS["cog_deg"]) % 360, 9, 10,
                            FIX_OK, 0.0)
        self.fw.command([*("G " + s for s in fix), f"T {self.fw.clock_ms(SENSORS_S)}"])

    def _step(self, t, pulses):
        lines = [f"P {pulses - self.pulses_fed}", f"T {self.fw.clock_ms(t + SENSORS_S)}"]
        self.pulses_fed = pulses
        self.out = self.fw.command(lines)

    def request(self, t, d):
        self.advance(t)
        self.fw.send(d)
        self.advance(t + WINDOW_S)
        replies = self.fw.replies()
        assert len(replies) <= 1, replies
        return replies[0] if replies else None

    def outputs(self):
        if self.role == "eb" or not self.out:
            return {}
        return {k: int(self.out[k]) for k in PINS}

    def target_deg(self):
        """The SITL reports its target; the AVR's pins show only the motor."""
        if "target_deg" not in self.out or self.out.get("steering_auto") != "1":
            return None
        return float(self.out["target_deg"])

    def rejected(self):
        return {k.removeprefix("rejected_"): int(v) for k, v in self.out.items()
                if k.startswith("rejected_") and int(v)}

    def close(self):
        self.fw.close()


def run_sequence(impl, seq):
    """What an implementation answers and shows at every step of a sequence."""
    seen = []
    data_request = b"EB_getData" if seq["board"] == "eb" else b"RR_getData"
    for step in seq["steps"]:
        t = step["t"]
        request = step.get("request")
        if request is not None:
            reply = impl.request(t, request.encode("ascii"))
        else:
            reply = None
            impl.advance(t + WINDOW_S if isinstance(impl, Firmware) else t)
        data = impl.request(t + WINDOW_S, data_request)  # status flags and GPS, no side effect
        seen.append({"t": t, "reply": reply, "data": data, "outputs": impl.outputs(),
                     "target_deg": impl.target_deg() if seq["board"] == "rr" else None,
                     "rejected": impl.rejected() if impl.exposes_rejected else None})
    return seen


def without_heading(answer: bytes | None) -> list[bytes] | None:
    """An answer's fields (docs/protocol.md), a data line's less its IMU heading."""
    if answer is None:
        return None
    fields = answer.split(b"/")
    return fields[:4] + fields[5:] if len(fields) == 6 else fields


def make(kind, role):
    return PythonModel(role) if kind == "python" else Firmware(kind, role)


@needs_firmware
@pytest.mark.parametrize("seq", SEQUENCES["sequences"], ids=lambda s: s["name"])
def test_sequences_agree_across_python_sitl_and_avr(seq):
    results = {}
    for kind in ("python", "sitl", "simavr"):
        impl = make(kind, seq["board"])
        try:
            results[kind] = run_sequence(impl, seq)
        finally:
            impl.close()
    for want_step, py in zip(seq["steps"], results["python"], strict=True):
        want = want_step.get("reply")
        assert py["reply"] == (None if want is None else want.encode()), want_step
    for kind in ("sitl", "simavr"):
        for py, fw in zip(results["python"], results[kind], strict=True):
            # the answers but for a data line's IMU heading: the stick and its fusion have
            # vectors of their own (tests/test_compass.py); here no IMU feeds the firmware
            assert without_heading(fw["reply"]) == without_heading(py["reply"]), (kind, py["t"])
            assert without_heading(fw["data"]) == without_heading(py["data"]), (kind, py["t"])
            assert fw["outputs"] == py["outputs"], (kind, py["t"])
            if kind == "sitl" and py["target_deg"] is not None:
                assert fw["target_deg"] == py["target_deg"], (kind, py["t"])
            if fw["rejected"] is not None:
                assert fw["rejected"] == py["rejected"], (kind, py["t"])


@needs_firmware
@pytest.mark.parametrize("kind", ["python", "sitl", "simavr"])
@pytest.mark.parametrize("role", ["rr", "eb"])
def test_every_protocol_vector_is_answered_or_rejected_alike(kind, role):
    """Every datagram of the codec vectors at a fresh board: the same answer everywhere (a
    state-changing command its ACK, a rejected one nothing) and the same count of rejects."""
    impl = make(kind, role)
    try:
        answers = []
        for k, v in enumerate(PROTOCOL["parse"]):
            d = datagram(v)
            answers.append((d, impl.request(0.05 * k, d)))
        rejected = impl.rejected() if impl.exposes_rejected else None
    finally:
        impl.close()
    reference = PythonModel(role)
    expected = [(datagram(v), reference.request(0.05 * k, datagram(v)))
                for k, v in enumerate(PROTOCOL["parse"])]
    assert [without_heading(a) for _, a in answers] == [without_heading(a) for _, a in expected]
    if rejected is not None:
        assert rejected == reference.rejected()
    assert sum(reference.rejected().values()) >= sum(1 for v in PROTOCOL["parse"]
                                                     if "rejected" in v["expect"])
    assert all(len(d) <= MAX_DATAGRAM or a is None for d, a in answers)
