"""`fleet calibrate`: the thesis's calibration of the IMU stick (4.3), run on the sticks of a
scenario's Rescuerunner boards, as a run of that scenario will have them (the same seed,
the same boards), with its pictures.

Writes into the output folder:
- calibration.json: every board's constants by vessel id, the field and declination used (a
  scenario takes it with `links.onboard.imu.calibration: PATH`);
- ID.eep: each board's EEPROM block as Intel HEX (avrdude -U eeprom:w:ID.eep:i);
- calibration_ID.png: the counterparts of Figs. 4.3-4.6: the accelerometer on its faces raw
  and calibrated, the gyro's drift at rest integrated, the magnetometer's readings before
  and after (the ellipsoid and the sphere).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fleet.config.scenario import Scenario, ScenarioError
from fleet.networked.exchange import Topology, board_generators
from fleet.sensors.settings import sensor_settings
from vessels.calibration import calibrate
from vessels.compass import G_PER_COUNT, RAD_S_PER_COUNT, Calibration, intel_hex
from vessels.imu import declination_rad
from vessels.onboard import ROLE_EB, ROLE_RR, Boards


def calibrate_scenario(sc: Scenario, out: Path, vessel: str | None = None,
                       method: str = "ellipsoid") -> dict:
    """Calibrate the boards' sticks (or one vessel's) and write the folder; returns what
    calibration.json holds."""
    vessels = sc.all_vessels()
    top = Topology.of(vessels, sc.links, False)
    rr = {vessels[i].id: k for k, i in enumerate(top.boarded)
          if vessels[i].type == "rescuerunner"}
    if vessel is not None and vessel not in rr:
        known = ", ".join(sorted(rr)) or "none"
        raise ScenarioError([f"--vessel {vessel}: not a networked Rescuerunner of "
                             f"{sc.name} (those are: {known})"])
    if not rr:
        raise ScenarioError([f"{sc.name}: no networked Rescuerunner, so no board to calibrate"])
    settings = sensor_settings(sc)
    roles = [ROLE_RR if vessels[i].type == "rescuerunner" else ROLE_EB for i in top.boarded]
    # the boards as a run builds them (their generators draw in the same order)
    imu = Boards(roles, board_generators(sc, len(top.boarded)), settings).imu
    declination = declination_rad(settings.field_ned_nt)
    out.mkdir(parents=True, exist_ok=True)
    saved = {}
    for vid, k in rr.items():
        if vessel is not None and vid != vessel:
            continue
        cal, raw = calibrate(imu, k, declination, method, seed=[sc.seed, k])
        saved[vid] = cal.to_json()
        (out / f"{vid}.eep").write_text(intel_hex(cal.eeprom()))
        _picture(out / f"calibration_{vid}.png", vid, cal, raw)
    doc = {"scenario": sc.name, "seed": sc.seed, "date": sc.date.isoformat(),
           "field_ned_nt": list(settings.field_ned_nt),
           "declination_deg": math.degrees(declination), "method": method, "vessels": saved}
    (out / "calibration.json").write_text(json.dumps(doc, indent=2) + "\n")
    return doc


def _picture(path: Path, vid: str, cal: Calibration, raw: dict[str, np.ndarray]) -> None:
    fig, ax = plt.subplots(2, 2, figsize=(11, 9))
    faces = raw["faces"] * G_PER_COUNT
    labels = ["x down", "x up", "y down", "y up", "z down", "z up"]
    pos = np.arange(6)
    for a in range(3):
        ax[0, 0].plot(pos, faces[:, a], "ko", ms=4, label="raw" if a == 0 else None)
        ax[0, 0].plot(pos, faces[:, a] - cal.acc_offset_g[a], "r^", ms=4,
                      label="calibrated" if a == 0 else None)
    ax[0, 0].set_xticks(pos, labels)
    ax[0, 0].set_ylabel("g")
    ax[0, 0].set_title("Accelerometer on its faces (Fig. 4.3)")
    ax[0, 0].legend()
    t = np.arange(len(raw["gyro"])) * 0.02
    drift_raw = np.degrees(np.cumsum(raw["gyro"][:, 2]) * RAD_S_PER_COUNT * 0.02)
    drift_cal = np.degrees(np.cumsum(raw["gyro"][:, 2] - cal.gyro_offset_counts[2])
                           * RAD_S_PER_COUNT * 0.02)
    ax[0, 1].plot(t, drift_raw, "k", label="raw")
    ax[0, 1].plot(t, drift_cal, "r", label="offset removed")
    ax[0, 1].set_xlabel("s at rest")
    ax[0, 1].set_ylabel("integrated yaw, deg")
    ax[0, 1].set_title("Gyroscope drift at rest (Fig. 4.4)")
    ax[0, 1].legend()
    m = raw["mag"]
    w = np.array(cal.mag_soft_iron).reshape(3, 3)
    mc = (m - np.array(cal.mag_hard_iron_counts)) @ w.T
    for a, b, style in ((0, 1, "."), (1, 2, "."), (0, 2, ".")):
        ax[1, 0].plot(m[:, a], m[:, b], style, ms=2, label=f"{'xyz'[a]}-{'xyz'[b]}")
        ax[1, 1].plot(mc[:, a], mc[:, b], style, ms=2, label=f"{'xyz'[a]}-{'xyz'[b]}")
    ax[1, 0].set_title("Magnetometer before calibration (Fig. 4.5)")
    ax[1, 1].set_title("Magnetometer after calibration (Fig. 4.6)")
    for a in ax[1]:
        a.set_aspect("equal", "datalim")
        a.set_xlabel("counts")
        a.axhline(0, lw=0.5, color="grey")
        a.axvline(0, lw=0.5, color="grey")
        a.legend(markerscale=4)
    fig.suptitle(f"{vid}: the IMU stick's calibration ({cal.extra.get('method', '')} fit)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
