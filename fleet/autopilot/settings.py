"""Autopilot settings of one vessel, as written in a scenario file (all optional)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class LoopTuning(BaseModel):
    """Pole placement and reference-model bandwidth of one loop (heading or speed)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    omega_b: float = Field(gt=0, description="closed-loop bandwidth, rad/s (Eq. 3.29)")
    zeta: float = Field(0.8, gt=0, le=1.0, description="relative damping ratio")
    reference_omega: float = Field(gt=0, description="reference model natural frequency, rad/s")
    reference_zeta: float = Field(1.0, gt=0, le=2.0, description="reference model damping ratio")


class AvoidanceSettings(BaseModel):
    """COLREGs-aware collision avoidance (fleet/traffic/helm.py): every interval_s the helm tries
    course offsets and speed shares against the AIS targets, each dead-reckoned from its last
    report, and takes the cheapest: no closer than safety_m, starboard in a head-on (rule 14)
    or as the give-way vessel of a crossing (15, 16), astern of the stand-on vessel, clear of
    what it overtakes (13), and course and speed kept as the stand-on vessel (17) until
    extremis_s before the closest approach."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    enabled: bool = Field(False, description="give way to traffic as the rules of the road say")
    active_m: float = Field(500.0, gt=0, description="targets within this range are weighed")
    apparent_deg: float = Field(
        30.0, ge=0, le=90, description="as the give-way vessel, alter course by at least "
        "this or halve the speed (rules 8 b and 16: large enough to be readily apparent)")
    safety_m: float = Field(25.0, gt=0, description="the passing distance kept (centre to "
                            "centre); a predicted pass closer than this costs")
    risk_m: float | None = Field(
        None, gt=0, description="a target whose predicted closest approach is within this "
        "makes an encounter whose rule is then kept to its end (default twice safety_m)")
    completed_m: float | None = Field(
        None, gt=0, description="past its closest approach and this far off, an encounter is "
        "over (default twice safety_m)")
    horizon_s: float = Field(60.0, gt=0, le=600, description="how far ahead the helm predicts")
    interval_s: float = Field(1.0, gt=0, le=10, description="how often the helm decides")
    course_offsets_deg: list[float] = Field(
        [-90.0, -75.0, -60.0, -45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0, 75.0, 90.0],
        min_length=1, description="the course offsets tried, from the guidance's course "
        "(positive to starboard)")
    speed_shares: list[float] = Field(
        [1.0, 0.5, 0.0], min_length=1, description="the shares of the guidance's speed tried")
    head_on_deg: float = Field(
        12.0, gt=0, lt=90, description="head-on: each within this of dead ahead of the other")
    overtaking_deg: float = Field(
        67.5, gt=0, lt=90, description="overtaking: coming up within this of dead astern "
        "(22.5 degrees abaft the beam, rule 13)")
    extremis_s: float = Field(
        15.0, ge=0, description="the stand-on vessel acts only when its closest approach is "
        "this near in time (rule 17 b)")

    @field_validator("speed_shares")
    @classmethod
    def _shares(cls, v: list[float]) -> list[float]:
        if any(not 0.0 <= s <= 1.0 for s in v):
            raise ValueError("speed_shares must lie between 0 and 1")
        return v

    @field_validator("course_offsets_deg")
    @classmethod
    def _offsets(cls, v: list[float]) -> list[float]:
        if any(abs(a) > 180.0 for a in v) or 0.0 not in v:
            raise ValueError("course_offsets_deg must lie within +-180 and hold 0")
        return v

    @model_validator(mode="after")
    def _ranges(self) -> AvoidanceSettings:
        if self.risk_range_m <= self.safety_m:
            raise ValueError(f"risk_m ({self.risk_range_m}) must exceed safety_m "
                             f"({self.safety_m})")
        return self

    @property
    def risk_range_m(self) -> float:
        return self.risk_m or 2.0 * self.safety_m

    @property
    def completed_range_m(self) -> float:
        return self.completed_m or 2.0 * self.safety_m


class AutopilotSettings(BaseModel):
    """The thesis's guidance and control knobs (chapter 3), per vessel."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    r_a_m: float = Field(8.0, gt=0, description="radius of acceptance, Eq. 3.2")
    switching: Literal["radius", "slip", "capture_line"] | None = Field(
        None, description="the radius rule alone, or with MOOS-IvP's slip radius or capture "
        "line added; default: radius on a route, capture_line when following")
    slip_radius_m: float | None = Field(
        None, gt=0, description="slip radius; default twice r_a_m (used with switching: slip)")
    missed_factor_k: float | None = Field(
        2.0, gt=0, description="k of Eq. 3.4; null disables the missed-waypoint timeout")
    v_max_mps: float = Field(5.0, gt=0, description="Eq. 3.12 upper speed")
    v_min_mps: float = Field(2.1, ge=0, description="Eq. 3.12 lower speed (the RR idles at 2.1)")
    sigma_rad: float = Field(1.0, gt=0, description="Eq. 3.12 width of the Gaussian")
    slow_off_course: bool = Field(
        True, description="apply Eq. 3.12 to the heading error as well as to the turn angle: "
        "off course, slow down (thesis 3.4); the thesis's simulations used the turn angle only")
    turn_throttle_pct: float = Field(
        15.0, ge=0, le=100, description="a water jet steers with thrust: with the heading off "
        "by 45 degrees or more keep at least this throttle (ramped in from 15 degrees); "
        "0 as in the thesis's simulations")
    sideslip_compensation: bool = Field(
        False, description="steer the course rather than the heading: the sideslip "
        "atan2(v, u) taken out of the heading error (the thesis's future work: keep the RR "
        "from sliding sideways)")
    state: Literal["true", "estimated"] = Field(
        "true", description="the ideal loop on the true state, or on what the vessel's own "
        "sensors tell it (fleet/sensors/sensed.py: GPS position and speed, compass heading, "
        "gyro yaw rate, sideslip from GPS course against heading); a networked vessel steers "
        "on its board's answers either way")
    max_handlebar_deg: float | None = Field(
        None, gt=0, description="steering saturation; default the vessel's mechanical stop")
    @field_validator("state", mode="before")
    @classmethod
    def _yaml_true(cls, v):
        return "true" if v is True else v  # `state: true` in YAML is a boolean

    heading: LoopTuning = Field(
        LoopTuning(omega_b=0.8, zeta=0.8, reference_omega=2.0), description="the heading loop's "
        "pole placement and reference model (Eqs. 3.26-3.32)")
    speed: LoopTuning = Field(
        LoopTuning(omega_b=0.4, zeta=1.0, reference_omega=0.5), description="the speed loop's, "
        "the same for surge")
    displacement_speed_mps: float = Field(
        3.0, gt=0, description="operating point of the displacement gain set")
    planing_speed_mps: float | None = Field(
        None, gt=0, description="operating point of the planing gain set; default the vessel "
        "type's planing speed. Gains are interpolated between the two operating points")
    avoidance: AvoidanceSettings = Field(
        AvoidanceSettings(), description="COLREGs-aware collision avoidance (off by default)")

    @model_validator(mode="after")
    def _speeds_ordered(self) -> AutopilotSettings:
        if self.v_min_mps > self.v_max_mps:
            raise ValueError(f"v_min_mps ({self.v_min_mps}) exceeds v_max_mps ({self.v_max_mps})")
        if self.planing_speed_mps is not None and \
                self.planing_speed_mps <= self.displacement_speed_mps:
            raise ValueError("planing_speed_mps must exceed displacement_speed_mps")
        return self


class LinkAwareSettings(BaseModel):
    """Link-aware station keeping: the station's distance from the leader moves between these
    as the controller's own count of unanswered polls says the link is bad or good."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    min_distance_m: float = Field(gt=0, description="the closest the station comes")
    max_distance_m: float | None = Field(
        None, gt=0, description="the farthest it opens out to (default: distance_m)")


class FollowSettings(BaseModel):
    """Follow-me: station at a distance and relative bearing from a leader, along its trail."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    leader: str = Field(description="id of the vessel to follow")
    distance_m: float = Field(20.0, ge=0, description="distance from the leader")
    angle_deg: float = Field(
        180.0, ge=-360, le=360,
        description="bearing of the station from the leader's bow, clockwise: 180 dead astern")
    breadcrumb_spacing_m: float | None = Field(
        5.0, gt=0, description="drop a breadcrumb each time the leader has moved this far")
    breadcrumb_interval_s: float | None = Field(
        None, gt=0, description="drop a breadcrumb at least this often")
    lookahead_m: float = Field(
        20.0, gt=0, description="caught up, steer to this far ahead of the station point")
    gap_gain: float = Field(
        0.2, ge=0, description="1/s: extra speed per metre the station is ahead of the follower")
    link_aware: LinkAwareSettings | None = Field(
        None, description="networked: the station closes in when the link degrades and opens "
        "out again while it is good (link-aware station keeping)")
    pursuit_distance_m: float | None = Field(
        None, gt=0, description="a networked follower farther than this from its station "
        "drops its breadcrumbs and makes for the station (default: twice distance_m, at "
        "least distance_m + 30)")

    @model_validator(mode="after")
    def _some_trigger(self) -> FollowSettings:
        if self.breadcrumb_spacing_m is None and self.breadcrumb_interval_s is None:
            raise ValueError("set breadcrumb_spacing_m or breadcrumb_interval_s (or both)")
        a = self.link_aware
        if a is not None and not a.min_distance_m <= self.distance_m <= self.max_distance_m:
            raise ValueError(f"link_aware: distance_m {self.distance_m} must lie between "
                             f"min_distance_m {a.min_distance_m} and max_distance_m "
                             f"{self.max_distance_m}")
        return self

    @property
    def max_distance_m(self) -> float:
        """Link-aware station keeping's farthest station (distance_m without it)."""
        a = self.link_aware
        return self.distance_m if a is None or a.max_distance_m is None else a.max_distance_m

    @property
    def min_distance_m(self) -> float:
        """Link-aware station keeping's closest station (distance_m without it)."""
        return self.distance_m if self.link_aware is None else self.link_aware.min_distance_m

    @property
    def pursuit_m(self) -> float:
        """A networked follower's pursuit distance (pursuit_distance_m or its default)."""
        return self.pursuit_distance_m or max(2.0 * self.distance_m, self.distance_m + 30.0)
