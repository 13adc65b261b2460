"""A batch run: scenario in, run folder out (scenario.yaml, tracks.parquet, events.jsonl,
metrics.json, plots/)."""

from __future__ import annotations

import gc
import json
import math
import signal
import tempfile
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from fleet.autopilot.autopilot import Autopilot, VesselPlan
from fleet.autopilot.stage import AutopilotStage
from fleet.autopilot.tables import ApInt
from fleet.config.scenario import (
    Scenario,
    VesselConfig,
    dump_scenario,
    route_ned,
    start_ned,
    vessel_mmsis,
)
from fleet.config.sea import current_ned
from fleet.config.streams import run_streams
from fleet.loop import Loop
from fleet.marine import network as marine
from fleet.networked.exchange import Networked
from fleet.networked.firmware import FirmwareError
from fleet.networked.stage import ExchangeStage
from fleet.outputs.record import (
    EventLog,
    LinkRecorder,
    Metrics,
    TrackRecorder,
    WriteError,
    reason,
)
from fleet.outputs.stages import EventsStage, MetricsStage, TracksStage
from fleet.sensors.sensed import SensedState
from fleet.sim.environment import build_sea
from fleet.sim.geo import Origin
from fleet.sim.stage import PlantStage
from fleet.sim.world import BlowUp, World
from fleet.traffic.ais import AisLog, AisTransmitters
from fleet.traffic.encounters import Encounters
from fleet.traffic.helm import ColregsHelm, convoys
from fleet.traffic.judge import ColregsEvaluation
from fleet.traffic.ships import ShipTraffic, TrafficError, refuse_a_second
from fleet.traffic.stages import AisStage, EncountersStage, HelmStage, JudgeStage, TrafficStage
from vessels.catalog import CATALOG

# metrics.json's order: per vessel the accumulators' summary, the encounters, the judge and
# the sensors; then AIS, the links, the marine network and the traffic
REPORT_ORDER = ("metrics", "encounters", "judge", "ais", "sensing", "exchange", "marine",
                "traffic")


def vessel_plan(v: VesselConfig, origin: Origin, leader_index: int) -> VesselPlan:
    """What an autopilot is to do with vessel v: its route, Follow me behind the vessel at
    leader_index, a course (a networked vessel in semi-manual mode), or hold."""
    mode = v.controller.mode if v.controller else "auto"
    course = None
    if mode == "semi_manual":
        course = (math.radians(v.controller.heading_deg), v.controller.speed_mps)
    auto = mode == "auto"
    return VesselPlan(vtype=CATALOG[v.type], settings=v.autopilot,
                      route=route_ned(v, origin) if auto else None,
                      follow=v.follow if auto else None,
                      leader_index=leader_index if auto and v.follow else -1, course=course)


MISSION_CAPACITY = 256  # waypoints a served vessel's mission may hold


def build_world(sc: Scenario, vessels: list[VesselConfig] | None = None,
                mission_capacity: int = 1) -> tuple[World, Autopilot, np.ndarray]:
    """The world of the scenario's vessels (and its traffic's slots), their autopilot and
    which engines run at t = 0."""
    vessels = vessels if vessels is not None else sc.all_vessels()
    origin = sc.origin_frame()
    index = {v.id: i for i, v in enumerate(vessels)}
    types = [CATALOG[v.type] for v in vessels]
    start = np.array([(*start_ned(v.start, origin), math.radians(v.start.heading_deg),
                       v.start.speed_mps) for v in vessels], dtype=np.float64).reshape(-1, 4)
    plans = [vessel_plan(v, origin, index[v.follow.leader] if v.follow else -1)
             for v in vessels]
    engine_on = np.array([v.start.engine_running if v.start.engine_running is not None
                          else v.control_loop != "networked" for v in vessels], dtype=float)
    six_dof = np.array([(v.dynamics or CATALOG[v.type].dynamics) == "6dof" for v in vessels],
                       dtype=bool)
    names = sorted({v.contact_group for v in vessels if v.contact_group})
    groups = np.array([1 + names.index(v.contact_group) if v.contact_group else 0
                       for v in vessels], dtype=np.int64)
    world = World(types, start, sc.dt, current_ned=current_ned(sc.environment),
                  engine_on=engine_on, sea=build_sea(sc.environment, sc.seed), six_dof=six_dof,
                  contact_groups=groups,
                  kinematic=sc.traffic.max_ships if sc.traffic is not None else 0)
    return world, Autopilot(plans, world.eta, world.nu, mission_capacity), engine_on


@contextmanager
def interrupts_between_steps() -> Iterator[list[int]]:
    """SIGINT and SIGTERM noted (into the list given) while a run steps, for the loop to stop
    on between steps: numba compiles a kernel at its first call, inside a step, and an
    exception raised in its compiler leaves that kernel unusable (the run would end in a
    traceback, not with its outputs). Only where signals can be handled: in the main thread
    (a sweep's runs are in workers)."""
    pending: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield pending
        return
    signals = (signal.SIGINT, signal.SIGTERM)
    previous = [signal.signal(s, lambda signum, frame: pending.append(signum)) for s in signals]
    try:
        yield pending
    finally:
        for s, handler in zip(signals, previous, strict=True):
            signal.signal(s, handler)


def station_bands(vessels: list[VesselConfig]) -> dict[int, tuple[float, float]]:
    """Each follower's closest and farthest station distance: its set distance, or the band
    of its link-aware station keeping."""
    return {i: (v.follow.min_distance_m, v.follow.max_distance_m)
            for i, v in enumerate(vessels) if v.follow is not None}


def outage_ends(sc: Scenario, vessels: list[VesselConfig]) -> dict[int, list[float]]:
    """The ends of the scripted outages of each networked follower's link (links.radio's or
    its links.per_link entry's outages_s), for the station-recovery metric."""
    out = {}
    for i, v in enumerate(vessels):
        if v.control_loop == "networked" and v.follow is not None:
            windows = sc.links.per_link.get(v.id, sc.links.radio).outages_s
            if windows:
                out[i] = [end for _, end in windows]
    return out


@dataclass
class RunResult:
    out_dir: Path | None
    status: str  # "completed", "failed" (blow-up) or "interrupted" (Ctrl-C)
    error: str | None
    metrics: dict
    steps: int


class Run:
    """One scenario run; writes into out_dir when given (None: in memory only, for benches)."""

    def __init__(self, sc: Scenario, out_dir: Path | None, serving: bool = False):
        """serving: for fleet serve: queues that hold missions, every ego boat polled."""
        self.sc = sc
        if sc.traffic is not None:  # before anything starts
            refuse_a_second()
        self.vessels = sc.all_vessels()
        self.ids = [v.id for v in self.vessels]
        self.out_dir = out_dir
        capacity = MISSION_CAPACITY if serving else 1
        self.world, self.autopilot, self.engine_on = build_world(sc, self.vessels, capacity)
        self.networked = None  # built first: firmware that will not start leaves no folder
        if any(v.control_loop == "networked" for v in self.vessels):
            origin = sc.origin_frame()
            self.networked = Networked(sc, self.vessels, self.world,
                                       lambda v, lead: vessel_plan(v, origin, lead),
                                       capacity, poll_every_egoboat=serving)
        self.marine = None  # a bus that will not open, a port in use: no folder either
        if marine.wanted(sc, self.vessels, serving):
            self.marine = marine.Marine(sc, self.vessels, self.world, self._emit, serving)
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "scenario.yaml").write_text(dump_scenario(sc), encoding="utf-8")
        slots = self.world.eta_all.shape[0] - self.world.n
        self.names = [*self.ids, *[""] * slots]  # every row's vessel: ours, then the ships'
        self.events = EventLog(out_dir / "events.jsonl" if out_dir else None)
        # AIS goes to ais.nmea and whatever else fleet serve adds (none: not sent at all)
        self.ais_sinks: list[Callable[[str], None]] = []
        self.ais_log = AisLog(out_dir / "ais.nmea") if out_dir else None
        if self.ais_log is not None:
            self.ais_sinks.append(self.ais_log.write)
        self.ais = AisTransmitters(self.ids, self.world.types, vessel_mmsis(self.vessels),
                                   sc.origin_frame(), send=self._send_ais, slots=slots)
        o = sc.outputs
        self.metrics = Metrics(self.ids, station_bands(self.vessels), o.station_settle_s,
                               o.station_tolerance_pct / 100.0, outage_ends(sc, self.vessels))
        self.traffic = None
        try:
            self.loop = self._compose()
        except BaseException:
            for part in (self.networked, self.marine, self.traffic):
                if part is not None:
                    part.close()
            raise

    def _compose(self) -> Loop:
        """The whole data flow of a step: every stage the scenario needs, each connected to
        what it reads (fleet.loop.PIPELINE orders them)."""
        sc, w, out_dir = self.sc, self.world, self.out_dir
        n, slots = w.n, w.eta_all.shape[0] - w.n
        loop = Loop(lambda: w.t)
        headings, speed_asked = [], []
        seen = None
        sensed = [i for i, v in enumerate(self.vessels)
                  if v.control_loop == "ideal" and v.autopilot.state == "estimated"]
        if sensed:
            sensing = loop.add(SensedState(sc, self.vessels, w, sensed,
                                           run_streams(sc.seed).sensed))
            seen = sensing.eta, sensing.nu
            headings.append((sensing.rows, sensing.sample_sensors))
        autopilot = loop.add(AutopilotStage(self.autopilot, w, self.engine_on, seen))
        plant = loop.add(PlantStage(w, autopilot.command))
        loop.add(EventsStage(self.events, self.metrics, autopilot, plant, self.names))
        e = sc.encounters
        encounters = Encounters(n + slots, encounter_m=e.encounter_m, near_miss_m=e.near_miss_m,
                                collision_m=e.collision_m, swing_m=e.swing_m,
                                interval_s=e.interval_s)
        loop.add(EncountersStage(encounters, w, self.names, self.events.emit))
        # the ships are one convoy: the judge scores our vessels' conduct, not SUMO's
        leaders = (self.autopilot.ints[ApInt.LEADER].tolist() + [-1] + [n] * (slots - 1))
        leaders = leaders[:n + slots]
        loop.add(JudgeStage(ColregsEvaluation(leaders, sc.colregs, e.near_miss_m,
                                              e.collision_m), w, self.names, self.events.emit))
        if self.networked is not None:
            net = self.networked
            autopilot.external[net.steered] = True
            link_log = LinkRecorder(out_dir / "links.parquet" if out_dir else None,
                                    net.link_names)
            loop.add(ExchangeStage(net, autopilot.command, self.ids, self.events.emit,
                                   link_log))
            speed_asked.append((net.steered, lambda: net.desired_speed))
            headings.insert(0, (net.board_vessels, net.sample_sensors))
        loop.add(MetricsStage(self.metrics, w, self.autopilot))
        helms = self._helms(leaders, autopilot)
        loop.add(AisStage(self.ais, w, self.ais_sinks, self.ais_log, bool(helms)))
        if helms:
            loop.add(HelmStage(helms, self.ais, self.names, self.events.emit))
        if self.marine is not None:
            loop.add(self.marine)
            self.marine.open(out_dir)
        ships = None
        if sc.traffic is not None:
            traffic = loop.add(TrafficStage(self._start_traffic(), w, self.ais, self.names))
            ships = traffic.present
        tracks = TrackRecorder(self.ids, [v.type for v in self.vessels], sc.origin_frame(),
                               out_dir / "tracks.parquet" if out_dir else None)
        loop.add(TracksStage(tracks, w, self.autopilot, autopilot.command, self.names,
                             every=max(1, round(sc.outputs.track_interval_s / sc.dt)),
                             speed_asked=speed_asked, headings=headings, ships=ships))
        return loop

    def _start_traffic(self) -> ShipTraffic:
        """SUMO's ships for the world's slots (the route file goes into the run folder; a
        temporary one for a run without)."""
        sc, w, work = self.sc, self.world, self.out_dir
        if work is None:
            self._work = tempfile.TemporaryDirectory(prefix="fleet-traffic-")
            work = Path(self._work.name)
        ghosts = {v.id: (CATALOG[v.type].geometry.length, CATALOG[v.type].geometry.beam)
                  for v in self.vessels} if sc.traffic.see_fleet else {}
        self.traffic = ShipTraffic(sc.traffic, seed=sc.seed, duration_s=sc.duration,
                                   origin=sc.origin_frame(), slots=w.eta_all.shape[0] - w.n,
                                   work_dir=work, ghosts=ghosts, fleet_eta=w.eta)
        return self.traffic

    def _helms(self, leaders: list[int], autopilot: AutopilotStage,
               ) -> list[tuple[ColregsHelm, Callable[[], tuple]]]:
        """The COLREGs helms, each with what its autopilot knows of its own vessels (pose,
        NED velocity, which it does not steer): the world's autopilot for the vessels of
        the ideal loop, on the true state; the controller host's for the networked ones,
        on its estimates."""
        helmed = [i for i, v in enumerate(self.vessels) if v.autopilot.avoidance.enabled]
        if not helmed:
            return []
        convoy = convoys(leaders)
        ideal = {i: (i, self.vessels[i].autopilot.avoidance) for i in helmed
                 if self.vessels[i].control_loop == "ideal"}
        out = []
        if ideal:
            w = self.world
            helm = ColregsHelm(ideal, convoy, self.autopilot.state, self.autopilot.mode)
            out.append((helm, lambda: (w.eta, w.world_vel, autopilot.external)))
        networked = {self.networked.row_of[i]: (i, self.vessels[i].autopilot.avoidance)
                     for i in helmed if i not in ideal}
        if networked:
            ctl = self.networked.controller
            helm = ColregsHelm(networked, convoy, ctl.autopilot.state, ctl.autopilot.mode)
            out.append((helm, ctl.own_view))
        return out

    def _send_ais(self, sentence: str) -> None:
        for send in self.ais_sinks:
            send(sentence)

    def _emit(self, t: float, kind: str, i: int, **fields) -> None:
        self.events.emit(t, kind, self.ids[i], **fields)

    # -- the loop -----------------------------------------------------------------------------
    def execute(self, duration: float, progress: bool = False) -> RunResult:
        """Run for duration seconds (math.inf: until interrupted)."""
        w = self.world
        n_steps = round(duration / self.sc.dt) if math.isfinite(duration) else None
        self.loop.start()
        status, error = "completed", None
        bar = tqdm(total=n_steps, disable=not progress, unit="step", mininterval=0.5,
                   desc=self.sc.name)
        # The run's long-lived objects (scenario, world, compiled kernels) leave the
        # collector's view while it steps: its full collections would walk them again and
        # again for the few short-lived objects a step makes.
        gc.freeze()
        try:
            k = 0
            with interrupts_between_steps() as pending:
                while n_steps is None or k < n_steps:
                    k += 1
                    self.loop.step()
                    if pending:
                        raise KeyboardInterrupt
                    if k % 500 == 0:
                        bar.update(500)
            bar.update(k - bar.n)
        except BlowUp as exc:
            status = "failed"
            error = f"{exc.kind}: vessel {self.ids[exc.vessel]} at t={exc.t:.2f} s: {exc.what}"
            self.events.emit(exc.t, "blow_up" if exc.kind == "numerical blow-up" else "capsize",
                             self.ids[exc.vessel], detail=exc.what)
        except FirmwareError as exc:
            status, error = "failed", f"firmware at t={w.t:.2f} s: {exc}"
        except TrafficError as exc:
            status, error = "failed", f"traffic at t={w.t:.2f} s: {exc}"
        except KeyboardInterrupt:
            status, error = "interrupted", f"interrupted at t={w.t:.2f} s"
        except WriteError as exc:
            status, error = "failed", _kept(exc, w.t)
        finally:
            gc.unfreeze()
            bar.close()
            for close in (self.loop.close, self.events.close):  # each, whatever the other did
                try:
                    close()
                except WriteError as exc:
                    if status != "failed":
                        status, error = "failed", _kept(exc, w.t)
        metrics = {"scenario": self.sc.name, "seed": self.sc.seed, "status": status,
                   "error": error, "duration_s": w.t, "steps": w.steps,
                   **self.loop.metrics(REPORT_ORDER)}
        result = RunResult(self.out_dir, status, error, metrics, w.steps)
        write_metrics(result)
        return result


def _kept(exc: WriteError, t: float) -> str:
    return f"{exc}; what was written up to t = {t:.2f} s is kept (fleet repair finishes it)"


def write_metrics(result: RunResult) -> None:
    """result's metrics.json; a disk too full for it is said in the result's error."""
    if result.out_dir is None:
        return
    try:
        (result.out_dir / "metrics.json").write_text(json.dumps(result.metrics, indent=2)
                                                     + "\n", encoding="utf-8")
    except OSError as exc:
        (result.out_dir / "metrics.json").unlink(missing_ok=True)
        note = f"metrics.json not written: {reason(exc)}"
        result.status = "failed"
        result.error = f"{result.error}; {note}" if result.error else note


def run_scenario(sc: Scenario, out_dir: Path | None, duration: float | None = None,
                 progress: bool = False, plots: bool | None = None) -> RunResult:
    result = Run(sc, out_dir).execute(duration or sc.duration, progress=progress)
    return write_plots(sc, result, plots)


def write_plots(sc: Scenario, result: RunResult, plots: bool | None = None) -> RunResult:
    """A finished run's plots/ (plots: in place of the scenario's outputs.plots). A Ctrl-C or
    a full disk while they are drawn is the run's status (metrics.json says it): a run is
    never `completed` without its plots."""
    if result.out_dir is None or not (sc.outputs.plots if plots is None else plots):
        return result
    try:
        from fleet.outputs.plots import plot_run  # matplotlib only when pictures are wanted

        plot_run(result.out_dir, sc)
    except KeyboardInterrupt:
        _restatus(result, "interrupted", "interrupted while the plots were drawn")
    except OSError as exc:
        _restatus(result, "failed", f"plots not written: {reason(exc)}")
    return result


def _restatus(result: RunResult, status: str, why: str) -> None:
    if result.status == "completed":
        result.status, result.error = status, why
    else:
        result.error = f"{result.error}; {why}"
    result.metrics.update(status=result.status, error=result.error)
    write_metrics(result)
