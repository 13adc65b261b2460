"""The networked vessels' scenario sections: the network (links: radio, controller host, the
boats' Arduinos and their sensors) and a networked vessel's controller mode."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from fleet.schema import Strict
from links.board_config import FAILSAFE_MS
from links.radio import LinkParams


class ControllerMode(Strict):
    """The thesis GUI's modes (appendix C, 5.4) for one networked vessel."""

    mode: Literal["auto", "semi_manual", "manual"] = Field(
        "auto", description="auto: the vessel's route or Follow me; semi_manual: hold "
        "heading_deg at speed_mps; manual: the rider (relays and steering to manual)")
    heading_deg: float = Field(0.0, description="semi_manual: the heading held, degrees from north")
    speed_mps: float = Field(3.0, ge=0, description="semi_manual: the speed held")
    heading_source: Literal["imu", "gps", "switched"] = Field(
        "imu", description="the heading the controller steers on: the board's IMU "
        "(tilt-compensated compass), the GPS course, or switched: the IMU below "
        "heading_switch_mps and the GPS course above (thesis 7.2.2)")
    heading_switch_mps: float = Field(
        2.0, gt=0, description="switched: the GPS course above this speed, the IMU below")


class ControllerSettings(Strict):
    rate_hz: float = Field(3.0, gt=0, le=50, description="polls and setNav per second")
    reply_wait_s: float = Field(
        0.05, ge=0, description="after polling, wait this long for the answers, then steer")
    fix_age_s: float = Field(
        0.2, ge=0, le=5, description="how old an answer's GPS fix is when it arrives (the "
        "receiver's lag and half its fix interval); the estimates take it back that far")


class ImuFaultSpec(Strict):
    """A fault of one boat's IMU stick, for a while (the boards count and drop what it
    gives and log `imu_dropped`)."""

    vessel: str = Field(
        description="the boat whose stick fails (a networked vessel or a leader the controller "
        "polls)")
    kind: Literal["stuck_gyro", "unread", "saturated"] = Field(
        description="stuck_gyro: its registers repeat; unread: off the I2C bus; saturated: at "
        "full scale")
    at_s: float = Field(ge=0, description="from this run time")
    duration_s: float = Field(math.inf, gt=0, description="for this long (default: to the end)")


class ImuConfig(Strict):
    """The Rescuerunners' IMU sticks (vessels/imu.py): the chips' errors, 1 sigma per axis,
    drawn per boat from the run's seed, and how the boards are calibrated."""

    acc_offset_g: float = Field(
        0.02, ge=0, le=1, description="accelerometer offset, 1 sigma per axis")
    acc_scale_error: float = Field(
        0.02, ge=0, le=0.5, description="accelerometer scale error, a share")
    acc_noise_g: float = Field(0.01, ge=0, le=1, description="accelerometer noise, 1 sigma")
    gyro_offset_dps: float = Field(1.0, ge=0, le=100, description="gyro offset, 1 sigma per axis")
    gyro_noise_dps: float = Field(0.38, gt=0, le=50, description="a live gyro always shows "
                                  "noise: one whose registers repeat for 1 s is taken as stuck")
    gyro_bias_walk_dps: float = Field(0.01, ge=0, le=10, description="per sqrt(s)")
    mag_hard_iron_counts: float = Field(
        40.0, ge=0, le=1000, description="the boat's hard iron in magnetometer counts (1300 per "
        "gauss)")
    mag_soft_iron: float = Field(
        0.05, ge=0, le=0.5, description="the boat's soft iron, a share of the field")
    mag_noise_counts: float = Field(2.0, ge=0, le=100, description="magnetometer noise, 1 sigma")
    calibration: str = Field(
        "procedure", description="procedure: each boat's stick is calibrated as the thesis "
        "did it before the run (vessels/calibration.py, ellipsoid fit); thesis: the same with "
        "the thesis's min/max magnetometer fit; none: uncalibrated; or a calibration.json that "
        "`fleet calibrate` wrote (relative to the scenario file)")
    faults: list[ImuFaultSpec] = Field([], description="faults of the sticks, on request")


class GpsEventSpec(Strict):
    """What one boat's GPS receiver does for a while: loses its fix (dropout), jumps by
    offset_m north and east (glitch), or sends corrupt sentences (corrupt)."""

    vessel: str = Field(description="the boat whose receiver it is")
    kind: Literal["dropout", "glitch", "corrupt"] = Field(
        description="dropout: no fix; glitch: the position jumps by offset_m; corrupt: bad "
        "checksums and cut lines")
    at_s: float = Field(ge=0, description="from this run time")
    duration_s: float = Field(math.inf, gt=0, description="for this long (default: to the end)")
    offset_m: tuple[float, float] = Field((0.0, 0.0), description="glitch: [north, east] metres")


class OnboardSettings(Strict):
    failsafe_timeout_s: float = Field(
        FAILSAFE_MS / 1000.0, gt=0, description="automatic mode without setNav this long: "
        "idle and centre (1.5 s: four commands in a row lost at 3 Hz)")
    gps_rate_hz: float = Field(5.0, gt=0, le=50, description="the GPS shield's fixes a second")
    gps_sigma_m: float = Field(1.5, ge=0, description="horizontal error, 1 sigma per axis")
    gps_speed_sigma_mps: float = Field(0.05, ge=0, description="speed over ground error, 1 sigma")
    gps_correlation_s: float = Field(
        60.0, ge=0, le=3600, description="how long the horizontal error takes to wander off "
        "(first-order Gauss-Markov); 0: white")
    gps_lag_s: float = Field(0.1, ge=0, le=2, description="how late a fix reports the position")
    gps_hdop: float = Field(0.9, gt=0, le=99.9, description="what its GGA reports")
    gps_satellites: int = Field(10, ge=0, le=99, description="what its GGA reports")
    gps_events: list[GpsEventSpec] = Field([], description="what the receivers do, on request")
    imu: ImuConfig = Field(ImuConfig(), description="the Rescuerunners' IMU sticks")
    firmware: Literal["python", "sitl", "simavr"] = Field(
        "python", description="what runs the boards: the Python model (vessels/onboard.py), "
        "the real firmware as host processes, or its AVR image under simavr (make firmware)")


class Links(Strict):
    """The thesis's network: a router (and the controller host) on one vessel, Wi-Fi to the
    networked boats, Ethernet on the router's boat."""

    router: str | None = Field(
        None, description="vessel carrying the router for networked vessels that follow no "
        "ego boat; a Rescuerunner's router is otherwise the ego boat it follows; default the "
        "first egoboat")
    radio: LinkParams = Field(LinkParams(), description="every Wi-Fi link's radio (links/radio.py)")
    per_link: dict[str, LinkParams] = Field(
        {}, description="a vessel id's own Wi-Fi link parameters, replacing `radio`")
    controller: ControllerSettings = Field(
        ControllerSettings(), description="the controller host on the router's boat")
    onboard: OnboardSettings = Field(
        OnboardSettings(), description="the boats' Arduinos and their sensors")
