"""The boards' real firmware in the loop: the host SITL process (build/firmware/host/sitl) or
the AVR image under simavr (build/firmware/host/simavr_bridge), driven step by step through
their sim socket (docs/firmware.md), in place of vessels/onboard.py.

`FirmwareProcess` starts one, on free 127.0.0.1 ports, and stops it. `FirmwareBoard` gives a
FirmwareProcess the interface of vessels.onboard's boards (handle, step, next_due_t and the
pins), so fleet.networked.boards can run either: the simulator feeds it NMEA sentences made from the
boat's GPS (vessels.sensors, as the Python boards' fixes), its IMU stick's register values
(vessels.imu, "I" lines that the process's I2C chips answer with), the handlebar's IR
pulses, and its calibration as an EEPROM image; it reads back what hardware.h drives:
relays, the potentiometer byte and the handlebar motor's direction (the BoardPin fields).
"""

from __future__ import annotations

import os
import re
import select
import socket
import subprocess
import time
from pathlib import Path

import numpy as np

from links.board_config import FAILSAFE_MS, IMU_PERIOD_MS
from vessels.compass import DROP_REASONS, Calibration
from vessels.onboard import motor_stop_pulses
from vessels.sensors import FIX_NONE, FIX_OK, BoardSensors

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build" / "firmware"
SITL = BUILD / "host" / "sitl"
SIMAVR_BRIDGE = BUILD / "host" / "simavr_bridge"
AVR_IMAGES = {"rr": BUILD / "avr" / "rescuerunner.elf", "eb": BUILD / "avr" / "egoboat.elf"}
BOOT_MS = 200  # the firmware's clock at t = 0: the AVR's setup() has run by then
START_TIMEOUT_S = 10.0
ANSWER_TIMEOUT_S = 30.0  # simavr runs the Mega at about real time: a long T takes a while
_PORTS = re.compile(rb"protocol 127\.0\.0\.1:(\d+), sim 127\.0\.0\.1:(\d+)")


class FirmwareError(RuntimeError):
    pass


def executable(kind: str, role: str, failsafe_ms: int = FAILSAFE_MS,
               eeprom: bytes = b"") -> list[str]:
    """The command line of one firmware process of `kind` ("sitl" or "simavr") and `role`,
    its EEPROM starting with `eeprom`."""
    if kind == "sitl":
        need = SITL
        cmd = [str(SITL), "--role", role, "--port", "0", "--clock", "sim", "--failsafe-ms",
               str(failsafe_ms)]
    elif kind == "simavr":
        if failsafe_ms != FAILSAFE_MS:  # built into the AVR image
            raise FirmwareError(f"the AVR image's failsafe is {FAILSAFE_MS} ms, built in "
                                f"(config.h): use it, or firmware sitl for {failsafe_ms} ms")
        need = AVR_IMAGES[role]
        cmd = [str(SIMAVR_BRIDGE), str(need), "--port", "0"]
    else:
        raise FirmwareError(f"unknown firmware {kind!r}: sitl or simavr")
    if not need.exists() or not Path(cmd[0]).exists():
        raise FirmwareError(f"{need} is not built: run `make firmware`")
    return cmd + (["--eeprom", eeprom.hex()] if eeprom else [])


class FirmwareProcess:
    """One firmware process on 127.0.0.1; a context manager that always stops it."""

    def __init__(self, kind: str, role: str, failsafe_ms: int = FAILSAFE_MS,
                 eeprom: bytes = b""):
        self.kind, self.role = kind, role
        self.proc = subprocess.Popen(executable(kind, role, failsafe_ms, eeprom),
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        try:
            self.port, self.sim_port = self._ports()
            self.sim = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sim.bind(("127.0.0.1", 0))
            self.sim.settimeout(ANSWER_TIMEOUT_S)
            self.link = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # the protocol side
            self.link.bind(("127.0.0.1", 0))
            # setup() has run, the UARTs listen, and the stick was read (nothing converted
            # yet: dropped) one IMU period before t = 0, so that its reads fall at t = 0,
            # 0.02 s, ... as the Python boards' do
            self.boot = self.command([f"T {BOOT_MS - IMU_PERIOD_MS}"])  # its outputs then
        except BaseException:
            self.close()
            raise

    def _ports(self) -> tuple[int, int]:
        """The ports the process bound, from its start-up line (simavr prints lines first)."""
        fd, seen = self.proc.stdout.fileno(), b""
        deadline = time.monotonic() + START_TIMEOUT_S
        while (left := deadline - time.monotonic()) > 0 and select.select([fd], [], [], left)[0]:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            seen += chunk
            if m := _PORTS.search(seen):
                return int(m.group(1)), int(m.group(2))
        raise FirmwareError(f"{self.kind} {self.role} did not start")

    @staticmethod
    def clock_ms(t: float) -> int:
        """The firmware's millis() at simulated time t."""
        return BOOT_MS + round(1000 * t)

    def command(self, lines: list[str]) -> dict[str, str] | None:
        """Send sim lines (G, I, P, T, O); with a T or O, the outputs it answers."""
        self.sim.sendto(("\n".join(lines) + "\n").encode("ascii"), ("127.0.0.1", self.sim_port))
        if not any(line[0] in "TO" for line in lines):
            return None
        try:
            answer = self.sim.recv(2048).decode("ascii")
        except TimeoutError as e:
            raise FirmwareError(f"{self.kind} {self.role} did not answer") from e
        return dict(kv.split("=", 1) for kv in answer.split())

    def send(self, datagram: bytes) -> None:
        self.link.sendto(datagram, ("127.0.0.1", self.port))

    def replies(self) -> list[bytes]:
        """Datagrams the firmware has answered so far."""
        out = []
        while select.select([self.link], [], [], 0)[0]:
            out.append(self.link.recv(2048))
        return out

    def close(self) -> None:
        for s in ("sim", "link"):
            if hasattr(self, s):
                getattr(self, s).close()
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc.stdout.close()

    def __enter__(self) -> FirmwareProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def imu_line(counts: np.ndarray) -> str:
    """The "I" sim line of a sample's nine counts, or of a stick off the bus (NaN)."""
    if not np.all(np.isfinite(counts)):
        return "I off"
    return "I " + " ".join(str(int(c)) for c in counts)


class FirmwareBoard:
    """A firmware process with the interface of vessels.onboard's boards: handle, step,
    next_due_t, pins and events."""

    TICK_S = 0.05  # the firmware's loop() runs at least this often in simulated time

    def __init__(self, kind: str, role: str, sensors: BoardSensors,
                 failsafe_timeout_s: float = FAILSAFE_MS / 1000.0,
                 calibration: Calibration | None = None):
        """calibration: what its EEPROM holds (none: erased, an uncalibrated stick)."""
        self.role = role
        self.answers_at_once = kind == "sitl"  # in the pass of its T; the AVR runs on first
        eeprom = calibration.eeprom() if calibration is not None and role == "rr" else b""
        self.fw = FirmwareProcess(kind, role, round(1000 * failsafe_timeout_s), eeprom)
        self.sensors = sensors
        self.out: dict[str, str] = self.fw.boot
        self.events: list[tuple[float, str, dict]] = []
        self.pulses_fed = 0
        self.next_tick_t = 0.0
        self.dropping: str | None = None  # the reason of the run of dropped IMU samples
        self.gps_status = FIX_OK

    def step(self, t, lat_deg, lon_deg, sog_mps, cog_rad, truth: np.ndarray,
             ir_pulses: int = 0) -> list[bytes]:
        """Advance to t: the sentences of a new fix, the stick's registers when it is read,
        the handlebar's IR pulses since the last step (ir_pulses counts them since
        power-up), the clock. Returns the answers the firmware sent on the way (the AVR's to
        a datagram it had not finished with at its handle)."""
        lines = []
        fix, sample = self.sensors.step(t, lat_deg, lon_deg, sog_mps, cog_rad, truth)
        if fix:
            lines += ["G " + s for s in self.sensors.sentences(t)]
            status = self.sensors.status
            if status != FIX_OK and status != self.gps_status:  # the first of a run
                self.events.append((t, "gps_no_fix" if status == FIX_NONE else
                                    "nmea_dropped", {}))
            self.gps_status = status
        if sample and self.role == "rr":
            lines.append(imu_line(self.sensors.counts))
        lines += [*self._pulses(ir_pulses), f"T {self.fw.clock_ms(t)}"]
        self._outputs(t, self.fw.command(lines))
        self.next_tick_t = t + self.TICK_S
        return self.fw.replies()

    def _outputs(self, t: float, out: dict[str, str]) -> None:
        was, self.out = self.out, out
        if ("F" in out.get("status", "-")) != ("F" in was.get("status", "-")):
            self.events.append((t, "failsafe", {"state": "active" if "F" in out["status"]
                                                else "cleared"}))
        rose = [r for r in DROP_REASONS
                if int(out.get(f"imu_dropped_{r}", 0)) > int(was.get(f"imu_dropped_{r}", 0))]
        dropping = rose[0] if rose else None  # the SITL's counters: a run, at its first
        if dropping is not None and dropping != self.dropping:
            self.events.append((t, "imu_dropped", {"reason": dropping}))
        self.dropping = dropping

    def _pulses(self, ir_pulses: int | None) -> list[str]:
        """The sim line of the IR pulses since the last (ir_pulses counts since power-up)."""
        if ir_pulses is None or ir_pulses == self.pulses_fed:
            return []
        fresh, self.pulses_fed = ir_pulses - self.pulses_fed, ir_pulses
        return [f"P {fresh}"]

    def handle(self, t: float, datagram: bytes, ir_pulses: int | None = None) -> list[bytes]:
        """A datagram arriving at t, and the answers the firmware has sent by then; the
        pulses are counted before it is read, as the firmware's loop counts them first. The
        SITL answers in the pass at t; the AVR image has to run on first (its UART and its
        loop take real cycles), so its answer comes out of a later step."""
        self.fw.send(datagram)
        self._outputs(t, self.fw.command([*self._pulses(ir_pulses),
                                          f"T {self.fw.clock_ms(t)}"]))
        return self.fw.replies()

    def next_due_t(self) -> float:
        return min(self.sensors.next_due_t, self.next_tick_t)

    @property
    def pins(self) -> dict[str, int]:
        """What the board drives (vessels.onboard.BoardPin's fields, lower case)."""
        o = self.out
        motor = int(o.get("motor", 0))
        stop = -1  # the AVR's pins show no counted angle: its motor runs the step
        if "handlebar_mdeg" in o:  # the SITL's do
            stop = int(motor_stop_pulses(motor, int(o["init"]), int(o["target_deg"]),
                                         int(o["handlebar_mdeg"])))
        return {"ignition": int(o.get("ignition", 0)), "starter": int(o.get("starter", 0)),
                "throttle_auto": int(o.get("throttle_auto", 0)),
                "steering_auto": int(o.get("steering_auto", 0)), "pot": int(o.get("pot", 0)),
                "motor": motor, "motor_stop": stop}

    def close(self) -> None:
        self.fw.close()
