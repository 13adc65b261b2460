"""The traffic's scenario sections: SUMO's ships (traffic), AIS (ais), the closest approaches
reported (encounters) and how encounters are judged against the rules of the road (colregs)."""

from __future__ import annotations

from typing import Annotated

from pydantic import ConfigDict, Field, model_validator

from fleet.schema import LoopbackHostPort, Strict


class EncounterRanges(Strict):
    """Closest approaches between vessels reported as events (fleet.traffic.encounters), with
    MOOS-IvP uFldCollisionDetect's ranges (its defaults) between the vessels' centres."""

    encounter_m: float = Field(20.0, gt=0, description="a closest approach within this is an "
                               "`encounter` event")
    near_miss_m: float = Field(6.0, ge=0, description="... within this a `near_miss`")
    collision_m: float = Field(3.0, ge=0, description="... within this a `collision`")
    swing_m: float = Field(1.0, ge=0, description="a pair is past its closest approach when "
                           "its range has risen this far above it (uFldCollisionDetect's "
                           "swing range; 0 there: a follower wobbling at a steady 10 m "
                           "reported at every wobble)")
    interval_s: float = Field(0.1, gt=0, le=1.0, description="the pairs are looked at this "
                              "often (between looks: the relative motion's closest point)")

    @model_validator(mode="after")
    def _nested(self) -> EncounterRanges:
        if not self.collision_m <= self.near_miss_m <= self.encounter_m:
            raise ValueError("encounters: collision_m <= near_miss_m <= encounter_m, got "
                             f"{self.collision_m}, {self.near_miss_m}, {self.encounter_m}")
        return self


class ColregsScoring(Strict):
    """How every encounter between vessels of different convoys is judged against the rules
    of the road (fleet.traffic.judge), after Woerner et al. (2018): the safety of the closest
    approach from its range band, and the rule's own penalties (late or unapparent action, a
    turn to port, crossing ahead of the stand-on vessel, a stand-on vessel that does not
    hold on). The encounters' near_miss_m and collision_m bound the safety bands."""

    detect_m: float = Field(500.0, gt=0, description="pairs within this range are watched")
    risk_m: float = Field(40.0, gt=0, description="a watched pair whose closest approach at "
                          "their velocities lies within this makes an encounter")
    horizon_s: float = Field(120.0, gt=0, description="... within this time")
    risk_hold_s: float = Field(3.0, ge=0, description="a pair that has had an encounter "
                               "makes another only when its risk holds this long")
    safe_cpa_m: float = Field(20.0, gt=0, description="a closest approach this far or more "
                              "is fully safe; safety falls linearly to the near miss range")
    early_s: float = Field(30.0, gt=0, description="an action this long or more before the "
                           "closest approach is early (no delay penalty)")
    late_s: float = Field(10.0, ge=0, description="... this close to it or later: late (the "
                          "full penalty)")
    apparent_course_deg: float = Field(30.0, gt=0, description="a course change this large "
                                       "is apparent to the other vessel (rule 16: substantial)")
    apparent_speed_pct: float = Field(50.0, gt=0, description="... or a speed change this "
                                      "large")
    detectable_course_deg: float = Field(5.0, gt=0, description="the least course change "
                                         "that counts as a manoeuvre")
    detectable_speed_pct: float = Field(10.0, gt=0, description="... or speed change")
    head_on_deg: float = Field(12.0, gt=0, lt=90, description="head-on: each within this of "
                               "dead ahead of the other")
    overtaking_deg: float = Field(67.5, gt=0, lt=90, description="overtaking: coming up "
                                  "within this of dead astern")
    extremis_s: float = Field(15.0, ge=0, description="a stand-on vessel's changes before the "
                              "closest approach is this near count against it")
    pass_score: float = Field(0.5, ge=0, le=1, description="an encounter passes with a rule "
                              "score of this or more and no near miss")
    interval_s: float = Field(1.0, gt=0, le=5, description="the pairs are looked at this "
                              "often (between looks: the relative motion's closest point)")

    @model_validator(mode="after")
    def _ordered(self) -> ColregsScoring:
        if self.late_s >= self.early_s:
            raise ValueError(f"colregs: late_s ({self.late_s}) must be less than early_s "
                             f"({self.early_s})")
        if self.risk_m > self.detect_m:
            raise ValueError(f"colregs: risk_m ({self.risk_m}) exceeds detect_m "
                             f"({self.detect_m})")
        return self


class AisSettings(Strict):
    """AIS from every vessel (fleet.traffic.ais): a run writes ais.nmea; fleet serve also sends each
    sentence as a UDP datagram."""

    udp: LoopbackHostPort = Field("127.0.0.1:10110", description="fleet serve: where the "
                                  "!AIVDM sentences go (NMEA over UDP's usual port)")


TRAFFIC_MMSI_FIRST = 265_800_000  # traffic ships' block, below the one of our own vessels


class ShipClass(Strict):
    """A class of traffic ship: its SUMO vehicle type (vClass ship) and its AIS data."""

    length_m: float = Field(gt=0, le=500, description="length overall")
    beam_m: float = Field(gt=0, le=80, description="beam")
    speed_mps: float = Field(gt=0, le=25, description="its service speed (SUMO's maxSpeed); "
                             "a lane's limit caps it")
    speed_dev: float = Field(0.05, ge=0, le=0.5, description="spread of the ships' speeds "
                             "about it, a share (SUMO's speedDev)")
    min_gap_m: float = Field(gt=0, description="the gap it keeps to the ship ahead in its lane")
    accel_mps2: float = Field(gt=0, description="SUMO's accel")
    decel_mps2: float = Field(gt=0, description="SUMO's decel (its emergency decel is twice this)")
    draught_m: float = Field(gt=0, le=30, description="draught (AIS)")
    ais_ship_type: int = Field(ge=0, le=99, description="AIS type of ship and cargo")


DEFAULT_SHIP_CLASSES = {
    # a Kattegat ferry (Stena Danica: 155 m x 28 m, 19.5 kn)
    "ferry": ShipClass(length_m=170.0, beam_m=28.0, speed_mps=10.0, min_gap_m=150.0,
                       accel_mps2=0.05, decel_mps2=0.15, draught_m=6.5, ais_ship_type=60),
    # a container feeder
    "cargo": ShipClass(length_m=200.0, beam_m=30.0, speed_mps=7.5, min_gap_m=200.0,
                       accel_mps2=0.03, decel_mps2=0.1, draught_m=10.0, ais_ship_type=70),
    # a motor cruiser
    "leisure": ShipClass(length_m=10.0, beam_m=3.5, speed_mps=8.0, speed_dev=0.2,
                         min_gap_m=20.0, accel_mps2=0.5, decel_mps2=1.0, draught_m=1.0,
                         ais_ship_type=37),
}


ClassName = Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]+$")]


class ShipFlow(Strict):
    """Ships of one class from one edge of the net to another, departing as a Poisson stream
    (exponential gaps drawn from the traffic's seed)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, populate_by_name=True)

    ship_class: str = Field(alias="class", description="a key of traffic.classes")
    from_edge: str = Field(alias="from", description="the edge of the net it departs from")
    to_edge: str = Field(alias="to", description="the edge it arrives on")
    per_hour: float = Field(gt=0, le=3600, description="mean departures an hour")
    begin_s: float | None = Field(None, description="first departure no earlier than this "
                                  "(run time; default: as the traffic starts, -warmup_s)")
    end_s: float | None = Field(None, description="no departure from this on (run time; "
                                "default: the run's end)")


class Traffic(Strict):
    """Background ship traffic from SUMO (fleet.traffic.ships): a net of waterways, ships that
    flow on it (and/or a SUMO route file), mirrored into the world as kinematic hulls."""

    net: str = Field(description="a SUMO .net.xml (netconvert-built, projected: x, y in "
                     "metres); relative to the scenario file")
    routes: str | None = Field(None, description="a SUMO route file of its own (vTypes of vClass "
                               "ship, departures sorted by time), beside the flows")
    flows: list[ShipFlow] = Field([], description="ships of a class from an edge to an edge")
    classes: dict[ClassName, ShipClass] = Field(
        default_factory=lambda: dict(DEFAULT_SHIP_CLASSES), description="ship classes by "
        "name (default: ferry, cargo and leisure)")
    step_s: float = Field(0.5, gt=0, le=5, description="SUMO's step; the world interpolates "
                          "the ships between its steps")
    seed: int | None = Field(None, ge=0, description="seed of the departures and of SUMO "
                             "(default: the scenario's)")
    warmup_s: float = Field(0.0, ge=0, le=24 * 3600, description="SUMO runs this long before "
                            "the world starts, so that the fairway is busy at t = 0")
    see_fleet: bool = Field(False, description="our vessels are ghost vehicles in SUMO, moved "
                            "every SUMO step, so that its ships slow down behind them")
    max_ships: int = Field(256, ge=1, le=5000, description="ships mirrored into the world at "
                           "once; more are counted (traffic_unmirrored) and not mirrored")
    mmsi_first: int = Field(TRAFFIC_MMSI_FIRST, ge=200_000_000, le=799_899_999,
                            description="the ships' MMSIs are numbered from here, in a block "
                            "of 100000 (then again from here)")

    @model_validator(mode="after")
    def _known_classes(self) -> Traffic:
        for k, f in enumerate(self.flows):
            if f.ship_class not in self.classes:
                raise ValueError(f"traffic.flows[{k}]: no ship class {f.ship_class!r} (known: "
                                 f"{', '.join(sorted(self.classes))})")
            if f.begin_s is not None and f.end_s is not None and f.end_s <= f.begin_s:
                raise ValueError(f"traffic.flows[{k}]: end_s must be after begin_s")
        return self


TRAFFIC_MMSI_BLOCK = 100_000
