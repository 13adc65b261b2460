"""Writes imu_fusion.json: a register stream of the IMU stick (vessels.imu's chip model on a
boat that turns, rolls and pitches, with a stuck gyro, a silent stick and a saturated
accelerometer on the way, and a steady end) with the calibration in the board's EEPROM and
the heading after every sample as vessels.compass computes it. The conformance suite feeds
the stream to the Python boards, the SITL process and the AVR image under simavr.

    python tests/vectors/imu_fusion.py
"""

import datetime
import json
import math
from pathlib import Path

import numpy as np

from vessels.calibration import calibrate
from vessels.compass import CompassState, compass_tables, compass_update
from vessels.imu import (
    FAULT_SATURATED,
    FAULT_STUCK_GYRO,
    FAULT_UNREAD,
    RAW,
    G,
    Imu,
    ImuSettings,
    ImuState,
    Truth,
    declination_rad,
    earth_field,
    imu_read,
)

SAMPLES = 600  # 12 s at 50 Hz
SPEED_MPS = 8.0  # the GPS speed the board has (centripetal compensation)


def motion(t: float) -> np.ndarray:
    truth = np.zeros(len(Truth))
    steady = t > 10.0
    r = 0.0 if steady else 0.4 * math.sin(0.5 * t)
    phi = 0.0 if steady else 0.25 * math.sin(1.1 * t)
    theta = 0.0 if steady else 0.08 * math.sin(0.9 * t)
    psi = 1.0 - 0.8 * math.cos(0.5 * min(t, 10.0))
    truth[Truth.FX] = G * math.sin(theta)
    truth[Truth.FY] = SPEED_MPS * r - G * math.sin(phi) * math.cos(theta)
    truth[Truth.FZ] = -G * math.cos(phi) * math.cos(theta)
    truth[Truth.R] = r
    truth[Truth.PHI], truth[Truth.THETA], truth[Truth.PSI] = phi, theta, psi
    return truth


def main() -> None:
    field = earth_field(57.6742, 11.8385, datetime.date(2015, 6, 1))
    faults = {0: [(FAULT_STUCK_GYRO, 3.0, 4.5), (FAULT_UNREAD, 6.0, 6.3),
                  (FAULT_SATURATED, 7.0, 7.2)]}
    imu = Imu([np.random.default_rng(2015)], ImuSettings(), field, faults)
    cal, _ = calibrate(imu, 0, declination_rad(field))
    cals, state = compass_tables([cal])
    samples = []
    for j in range(SAMPLES):
        t = j * 0.02
        imu.refill()
        imu_read(imu.tables, 0, t, motion(t))
        compass_update(cals, state, 0, imu.tables.s[0, ImuState.SAMPLE_MS], imu.tables.s,
                       ImuState.AX, SPEED_MPS)
        counts = imu.tables.s[0, RAW]
        samples.append({"t_ms": round(1000 * t),
                        "counts": None if np.isnan(counts).any() else counts.astype(int).tolist(),
                        "heading_deg": int(state[0, CompassState.HEADING_DEG])})
    dropped = state[0, CompassState.DROPPED_UNREAD:CompassState.DROPPED_STUCK_GYRO + 1]
    out = {"speed_mps": SPEED_MPS, "eeprom_hex": cal.eeprom().hex(),
           "dropped": dict(zip(("unread", "saturated", "stuck_gyro"), dropped.astype(int).tolist(),
                               strict=True)),
           "samples": samples}
    Path(__file__).with_suffix(".json").write_text(json.dumps(out) + "\n")


if __name__ == "__main__":
    main()
