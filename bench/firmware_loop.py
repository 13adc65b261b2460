"""The Rescuerunner firmware's loop time on the AVR under simavr: cycles per loop() pass, with
the IMU stick read and fused every 20 ms, and with the stick off the bus (its reads fail at
the first address: what the IMU costs is the difference).

    python bench/firmware_loop.py [--seconds 5]

Needs `make firmware`. Prints one JSON line per case: loops per second and mean cycles per
loop at 16 MHz; then the cycles and milliseconds one IMU read-and-fuse pass takes and its
share of the 20 ms IMU period (from the two cases' loop rates). The heartbeat pin (PA6)
counts the loops.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from fleet.networked.firmware import FirmwareProcess, imu_line
from vessels.calibration import calibrate
from vessels.imu import Imu, ImuSettings, at_rest, imu_read
from vessels.sensors import FIX_OK, SensorSettings, fix_sentences

F_CPU = 16_000_000
IMU_PERIOD_S = 0.02


def run(seconds: float, stick_on: bool) -> dict:
    settings = SensorSettings()
    imu = Imu([np.random.default_rng(1)], ImuSettings(), settings.field_ned_nt)
    cal, _ = calibrate(imu, 0, 0.05)
    with FirmwareProcess("simavr", "rr", eeprom=cal.eeprom()) as fw:
        first = last = None
        steps = round(seconds / 0.02)
        for j in range(steps):
            t = 0.02 * j
            imu.refill()
            imu_read(imu.tables, 0, t, at_rest(0.7))
            lines = [imu_line(imu.counts(0)) if stick_on else "I off"]
            if j % 10 == 0:  # the GPS at 5 Hz
                lines += ["G " + s for s in fix_sentences(118385000, 576742000, 300, 40, 9,
                                                          10, FIX_OK, t)]
            out = fw.command([*lines, f"T {fw.clock_ms(t)}"])
            if j == steps // 5:  # past the start
                first = out
            last = out
    loops = int(last["loops"]) - int(first["loops"])
    cycles = int(last["cycles"]) - int(first["cycles"])
    return {"stick": "on the bus" if stick_on else "off the bus",
            "loops_per_s": round(loops / (cycles / F_CPU), 1),
            "cycles_per_loop": round(cycles / loops, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0)
    args = ap.parse_args()
    on, off = run(args.seconds, True), run(args.seconds, False)
    # The IMU's pass takes the share of the time that the loops it leaves out would have:
    # 1 - on / off (a lower bound: a failed read costs its address byte too).
    share = 1.0 - on["loops_per_s"] / off["loops_per_s"]
    for row in (on, off):
        print(json.dumps(row))
    print(json.dumps({"imu_pass_cycles": round(share * IMU_PERIOD_S * F_CPU),
                      "imu_pass_ms": round(1000 * share * IMU_PERIOD_S, 2),
                      "imu_share_of_period_pct": round(100 * share, 1)}))


if __name__ == "__main__":
    main()
