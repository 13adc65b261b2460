"""The boards' sensors as the scenario sets them: GPS and IMU settings with the Earth's field
on the day, and the Rescuerunners' IMU calibrations (the boards, the sensed vessels and the
marine instruments share them)."""

from __future__ import annotations

import json
from pathlib import Path

from fleet.config.scenario import Scenario, ScenarioError, VesselConfig
from vessels.calibration import fitted
from vessels.compass import Calibration
from vessels.imu import Imu, ImuSettings, declination_rad, earth_field
from vessels.sensors import SensorSettings


def sensor_settings(sc: Scenario) -> SensorSettings:
    """The boards' GPS and IMU settings, with the Earth's field at the origin on the day."""
    o = sc.links.onboard
    i = o.imu
    imu = ImuSettings(i.acc_offset_g, i.acc_scale_error, i.acc_noise_g, i.gyro_offset_dps,
                      i.gyro_noise_dps, i.gyro_bias_walk_dps, i.mag_hard_iron_counts,
                      i.mag_soft_iron, i.mag_noise_counts)
    return SensorSettings(gps_rate_hz=o.gps_rate_hz, gps_sigma_m=o.gps_sigma_m,
                          gps_speed_sigma_mps=o.gps_speed_sigma_mps,
                          gps_correlation_s=o.gps_correlation_s, gps_lag_s=o.gps_lag_s,
                          gps_hdop=o.gps_hdop, gps_satellites=o.gps_satellites, imu=imu,
                          field_ned_nt=earth_field(sc.origin.lat, sc.origin.lon, sc.date))


def calibrations(sc: Scenario, vessels: list[VesselConfig], boarded: list[int], imu: Imu,
                 field_ned_nt) -> dict[int, Calibration]:
    """Each Rescuerunner board's constants, as links.onboard.imu.calibration says (boards
    not named in a calibration file stay uncalibrated)."""
    how = sc.links.onboard.imu.calibration
    rr = [k for k, i in enumerate(boarded) if vessels[i].type == "rescuerunner"]
    if how == "none":
        return {}
    if how in ("procedure", "thesis"):
        method = "ellipsoid" if how == "procedure" else "thesis"
        return fitted(imu, rr, method, declination_rad(field_ned_nt), sc.seed)
    try:
        saved = json.loads(Path(how).read_text(encoding="utf-8"))["vessels"]
        return {k: Calibration.from_json(saved[vessels[boarded[k]].id]) for k in rr
                if vessels[boarded[k]].id in saved}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ScenarioError([f"links.onboard.imu.calibration: cannot read {how}: {exc}"]) \
            from None
