"""The traffic's parts as stages of the world step (fleet.loop): SUMO's ships, the closest
approaches, the judge, the AIS transponders and the COLREGs helms.

Each takes at construction what it reads and where its events go (`emit(t, kind, vessel,
**fields)`, the run's events.jsonl) and `names`: every row's vessel, ours and then the
traffic slots' ships (the traffic stage names a slot when a ship takes it).
"""

from __future__ import annotations

from collections.abc import Callable

from fleet.loop import Part
from fleet.sim.world import World
from fleet.traffic.ais import AisLog, AisTransmitters
from fleet.traffic.encounters import Encounters
from fleet.traffic.helm import ColregsHelm
from fleet.traffic.judge import ColregsEvaluation, Judged
from fleet.traffic.ships import ShipTraffic
from vessels.catalog import pointed_outline

Emit = Callable[..., None]


class TrafficStage(Part):
    """SUMO's ships at the world's time, into its kinematic rows (SUMO stepped as far as that
    takes); the slots taken and freed since the last step into the hulls, the transponders
    and the names."""

    name = "traffic"

    def __init__(self, ships: ShipTraffic, world: World, ais: AisTransmitters,
                 names: list[str]):
        self.ships, self.world, self.ais, self.names = ships, world, ais, names
        self.step(world.t)  # in their slots from t = 0

    def step(self, t: float) -> None:
        w, n, ships = self.world, self.world.n, self.ships
        ships.advance(t, w.eta)
        w.set_kinematic(ships.eta, ships.nu, ships.world_vel)
        taken, freed = ships.taken()
        for s in freed:  # its name stays, for the last reports of its encounters
            self.ais.release(n + s)
        for s in taken:
            ship = ships.ships[s]
            self.names[n + s] = ship.name
            w.set_outline(n + s, pointed_outline(ship.length, ship.beam))
            self.ais.assign(n + s, t, ship.name, ship.mmsi, ship.length, ship.beam,
                            ship.draught, ship.ais_ship_type)

    def present(self) -> tuple[list[int], list[str]]:
        """The world's rows that hold a ship now, and their ships' classes."""
        slots = [s for s, ship in enumerate(self.ships.ships) if ship is not None]
        return ([self.world.n + s for s in slots],
                [self.ships.ships[s].ship_class for s in slots])

    def metrics(self) -> dict:
        return {"traffic": self.ships.metrics()}

    def close(self) -> None:
        self.ships.close()


class EncountersStage(Part):
    """Each closest point of approach within the encounter range, by its rank."""

    name = "encounters"

    def __init__(self, encounters: Encounters, world: World, names: list[str], emit: Emit):
        self.encounters, self.world, self.names, self.emit = encounters, world, names, emit

    def step(self, t: float) -> None:
        w, names = self.world, self.names
        for e in self.encounters.step(t, w.eta_all, w.world_vel_all):
            self.emit(t, e.kind, names[e.a], other=names[e.b], cpa_m=round(e.cpa_m, 3),
                      cpa_t=round(e.t, 3), x=round(e.mid_ne[0], 2), y=round(e.mid_ne[1], 2),
                      bearing_deg=round(e.bearing_ab_deg, 1),
                      other_bearing_deg=round(e.bearing_ba_deg, 1))

    def metrics(self) -> dict:
        return {"vessels": {self.names[i]: self.encounters.metrics(i)
                            for i in range(self.world.n)}}


class JudgeStage(Part):
    """Every encounter between vessels of different convoys judged against the rules of the
    road; those still open at the end judged as they stand."""

    name = "judge"

    def __init__(self, judge: ColregsEvaluation, world: World, names: list[str], emit: Emit):
        self.judge, self.world, self.names, self.emit = judge, world, names, emit

    def step(self, t: float) -> None:
        w = self.world
        self._emit(t, self.judge.step(t, w.eta_all, w.world_vel_all))

    def close(self) -> None:
        self._emit(self.world.t, self.judge.finish())

    def _emit(self, t: float, judged: list[Judged]) -> None:
        for j in judged:
            self.emit(t, "colregs", self.names[j.vessel], other=self.names[j.other],
                      situation=j.situation, rule=j.rule, cpa_m=round(j.cpa_m, 3),
                      cpa_t=round(j.cpa_t, 3), safety=round(j.safety, 3),
                      score=round(j.score, 3), delay_penalty=round(j.delay_penalty, 3),
                      apparent_penalty=round(j.apparent_penalty, 3),
                      port_turn=j.port_turn, crossed_ahead=j.crossed_ahead,
                      stand_on_penalty=round(j.stand_on_penalty, 3),
                      action_s=None if j.action_s is None else round(j.action_s, 2),
                      passed=j.passed)

    def metrics(self) -> dict:
        return {"vessels": {self.names[i]: self.judge.metrics(i) for i in range(self.world.n)}}


class AisStage(Part):
    """Every transponder's reports that are due: encoded for the sinks (ais.nmea, fleet
    serve's UDP), and kept as the AIS picture the helms steer on; not stepped at all when
    neither listens."""

    name = "ais"

    def __init__(self, ais: AisTransmitters, world: World, sinks: list[Callable[[str], None]],
                 log: AisLog | None, pictured: bool):
        """sinks: where the sentences go (the caller may add to the list later); log: the
        run's ais.nmea, closed with the stage; pictured: a helm reads the picture."""
        self.ais, self.world, self.sinks, self.log, self.pictured = (ais, world, sinks, log,
                                                                     pictured)

    def step(self, t: float) -> None:
        if self.sinks or self.pictured:
            w = self.world
            self.ais.step(t, w.eta_all, w.world_vel_all, w.nu_all[:, 2],
                          encode=bool(self.sinks))

    def metrics(self) -> dict:
        return {"ais_messages": self.ais.messages}

    def close(self) -> None:
        if self.log is not None:
            self.log.close()


class HelmStage(Part):
    """The COLREGs helms, each on what its autopilot knows of its own vessels, decide on the
    AIS picture when due: the course offsets and speed shares the autopilot applies from the
    next step."""

    name = "helm"

    def __init__(self, helms: list[tuple[ColregsHelm, Callable[[], tuple]]],
                 ais: AisTransmitters, names: list[str], emit: Emit):
        """helms: each with own() -> its vessels' pose, NED velocity and which it does not
        steer."""
        self.helms, self.ais, self.names, self.emit = helms, ais, names, emit

    def step(self, t: float) -> None:
        for helm, own in self.helms:
            if helm.due(t):
                for e in helm.step(t, *own(), self.ais.picture(t)):
                    self.emit(t, "avoidance", self.names[e.vessel], state=e.state,
                              offset_deg=e.offset_deg, speed_share=e.speed_share,
                              targets=[self.names[j] for j in e.targets],
                              situations=e.situations)
