"""Background ship traffic: SUMO (libsumo, in this process) moves the ships along the net's
waterways; the world mirrors each one as a kinematic hull in a traffic slot.

- SUMO steps at `traffic.step_s` and runs one of its steps ahead of the world: between two
  SUMO states the world moves each ship on the straight line from one to the next (so its
  pose is continuous and its velocity is the one that moves it), and turns it likewise.
- A ship takes a free slot (a row of the world's kinematic rows, fleet.sim.world) when SUMO
  inserts it and gives it back one SUMO step after SUMO removes it (arrived); a free slot is
  parked far away (PARK_M), where nothing meets it. Slots are taken least recently freed
  first, so a slot's last ship is long gone when the next takes it.
- SUMO's x, y are the net's UTM metres less its offset; they map to the scenario's NED by an
  affine fit to `simulation.convertGeo` over the net (FIT_TOLERANCE_M), headings with it.
- `see_fleet`: each of our vessels is a ghost vehicle in SUMO, moved to where it is at every
  SUMO step (`moveToXY`, free placement), so that SUMO's ships slow behind it in a lane. SUMO
  is never asked about a ghost (a ghost off the lanes has no road: libsumo crashes reading it).
- One libsumo simulation per process: a second `start` would silently replace the first.
"""

from __future__ import annotations

import math
import os
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fleet.config.traffic import TRAFFIC_MMSI_BLOCK, Traffic
from fleet.sim.geo import Origin
from fleet.traffic.routes import GHOST_PREFIX, GHOST_ROUTE, write_routes

PARK_M = 1.0e8  # a free slot waits this far north ...
PARK_SPACING_M = 1.0e5  # ... and this far east of the last: beyond every watch range
FIT_TOLERANCE_M = 1.0  # the net's plane may stray this far from the scenario's NED
# SUMO changes lanes in one step by default: a ship would leap a fairway lane's width (60 m)
# sideways. Over this time it moves across as a ship would.
LANE_CHANGE_S = 30.0


class TrafficError(RuntimeError):
    """SUMO would not start, or one already runs in this process."""


_live: list[ShipTraffic] = []  # the simulation this process runs (at most one)


def refuse_a_second() -> None:
    """TrafficError if this process already runs a SUMO simulation."""
    if _live:
        raise TrafficError("one SUMO simulation per process, and this one already runs "
                           "one: run each traffic scenario in a process of its own (fleet "
                           "sweep does)")


def _libsumo():
    # libsumo warns on import, on stdout, that its arrow build differs from pyarrow's: the
    # warning concerns its Parquet outputs, which fleet does not use
    quiet = os.environ.get("LIBSUMO_AS_TRACI")
    os.environ["LIBSUMO_AS_TRACI"] = "quiet"
    try:
        import libsumo
    finally:
        if quiet is None:
            os.environ.pop("LIBSUMO_AS_TRACI")
    return libsumo


@dataclass
class Ship:
    """A slot's ship: as SUMO names it, its class (SUMO vehicle type), size and AIS data."""

    name: str
    ship_class: str
    length: float  # m
    beam: float  # m
    mmsi: int
    draught: float  # m, 0: not known (a route file's own vehicle type)
    ais_ship_type: int  # 0: not known


class ShipTraffic:
    """The SUMO simulation of a scenario's traffic and its ships' slots."""

    def __init__(self, cfg: Traffic, *, seed: int, duration_s: float, origin: Origin,
                 slots: int, work_dir: Path, ghosts: dict[str, tuple[float, float]],
                 fleet_eta: np.ndarray):
        """slots: how many ships the world mirrors at once; work_dir: where the route file
        of the departures goes (traffic.rou.xml); ghosts: our vessels' ids -> length, beam
        (see_fleet: all of them; else none), at fleet_eta (their poses at t = 0)."""
        refuse_a_second()
        self.cfg, self.dt = cfg, cfg.step_s
        seed = cfg.seed if cfg.seed is not None else seed
        routes = work_dir / "traffic.rou.xml"
        self.departures = write_routes(cfg, seed, duration_s, routes, ghosts)
        files = [str(routes)] + ([cfg.routes] if cfg.routes else [])
        self.traci = traci = _libsumo()
        try:
            traci.start(["sumo", "-n", cfg.net, "-r", ",".join(files), "--step-length",
                         str(self.dt), "--seed", str(seed % 2**31), "--no-step-log",
                         "--no-warnings", "--time-to-teleport", "-1", "--collision.action",
                         "none", "--duration-log.disable", "--lanechange.duration",
                         str(LANE_CHANGE_S)])
        except Exception as exc:  # libsumo's TraCIException and FatalTraCIError
            raise TrafficError(f"SUMO would not start on {cfg.net}: {exc}") from None
        _live.append(self)
        self.ghosts = [GHOST_PREFIX + g for g in ghosts]
        self._fit(origin)
        self.ships: list[Ship | None] = [None] * slots
        self.slot_of: dict[str, int] = {}
        self.free = deque(range(slots))
        self.leaving: list[int] = []  # gone from SUMO: free at the next SUMO step
        self.unmirrored: set[str] = set()  # ships that found every slot taken
        self.seen: set[str] = set()
        self.arrived = 0
        self.peak = 0
        self.numbered = 0  # ships given an MMSI
        park = np.column_stack((np.full(slots, PARK_M), PARK_SPACING_M * np.arange(slots)))
        self.park = park
        self.p_prev, self.p_next = park.copy(), park.copy()  # NED m at t_prev, t_prev + dt
        self.psi_prev, self.psi_next = np.zeros(slots), np.zeros(slots)
        self.speed = np.zeros(slots)
        # the slots' state at the last advance, for the world's kinematic rows
        self.eta, self.nu, self.world_vel = np.zeros((slots, 3)), np.zeros((slots, 3)), \
            np.zeros((slots, 2))
        self.t_prev = -self.dt
        self.new: list[int] = []  # slots taken since the last `advance`
        self.freed: list[int] = []  # slots given back since then
        while traci.simulation.getTime() < cfg.warmup_s - 1e-9:
            self._step()
        for g in self.ghosts:  # after the warm-up: a ghost left alone runs its route out
            traci.vehicle.add(g, GHOST_ROUTE, typeID=g, depart="now")
        self._shift(fleet_eta)

    def _fit(self, origin: Origin) -> None:
        """The affine map from SUMO's x, y to NED, fitted to convertGeo over the net."""
        sim = self.traci.simulation
        (x0, y0), (x1, y1) = sim.getNetBoundary()
        gx, gy = np.meshgrid(np.linspace(x0, x1, 5), np.linspace(y0, y1, 5))
        xy = np.column_stack((gx.ravel(), gy.ravel()))
        lonlat = np.array([sim.convertGeo(float(x), float(y)) for x, y in xy])
        ned = np.column_stack(origin.to_ned_many(lonlat[:, 1], lonlat[:, 0]))
        design = np.column_stack((xy, np.ones(len(xy))))
        coef = np.linalg.lstsq(design, ned, rcond=None)[0]
        self.fit_error_m = float(np.abs(design @ coef - ned).max())
        if self.fit_error_m > FIT_TOLERANCE_M:
            self.close()
            raise TrafficError(f"{self.cfg.net} spans too much of the Earth for one plane: "
                               f"{self.fit_error_m:.1f} m off the scenario's NED")
        self.to_ned, self.offset = coef[:2].T, coef[2]  # ned = to_ned @ xy + offset
        self.to_sumo = np.linalg.inv(self.to_ned)

    def _step(self) -> None:
        try:
            self.traci.simulationStep()
        except Exception as exc:  # libsumo's: a vehicle it cannot insert, a broken route
            raise TrafficError(f"SUMO at {self.traci.simulation.getTime():.1f} s (its "
                               f"clock): {exc}") from None

    def _read(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """Every ship SUMO has now: ids, NED positions, headings (rad), speeds (m/s)."""
        v = self.traci.vehicle
        ids = [i for i in v.getIDList() if not i.startswith(GHOST_PREFIX)]
        xy = np.array([v.getPosition(i) for i in ids], dtype=np.float64).reshape(-1, 2)
        angle = np.radians([v.getAngle(i) for i in ids])  # from the grid's north, clockwise
        speed = np.array([v.getSpeed(i) for i in ids], dtype=np.float64)
        ned = xy @ self.to_ned.T + self.offset
        bow = np.column_stack((np.sin(angle), np.cos(angle))) @ self.to_ned.T
        return ids, ned, np.arctan2(bow[:, 1], bow[:, 0]), speed

    def _shift(self, fleet_eta: np.ndarray) -> None:
        """One SUMO step: the next state becomes the previous; ghosts moved first."""
        v = self.traci.vehicle
        if self.ghosts:
            xy = (fleet_eta[:, :2] - self.offset) @ self.to_sumo.T
            bow = np.column_stack((np.cos(fleet_eta[:, 2]), np.sin(fleet_eta[:, 2]))) \
                @ self.to_sumo.T
            angle = np.degrees(np.arctan2(bow[:, 0], bow[:, 1]))
            for k, g in enumerate(self.ghosts):
                v.moveToXY(g, "", -1, float(xy[k, 0]), float(xy[k, 1]), float(angle[k]),
                           keepRoute=2)
        for s in self.leaving:
            self.ships[s] = None
            self.p_next[s], self.psi_next[s], self.speed[s] = self.park[s], 0.0, 0.0
            self.freed.append(s)
        self.p_prev[:], self.psi_prev[:] = self.p_next, self.psi_next
        self.t_prev += self.dt
        self._step()
        ids, ned, psi, speed = self._read()
        present = set()
        self.seen.update(ids)
        for k, name in enumerate(ids):
            s = self.slot_of.get(name)
            if s is None:
                if not self.free:
                    self.unmirrored.add(name)
                    continue
                s = self.free.popleft()
                self.slot_of[name] = s
                self.ships[s] = self._ship(name)
                self.new.append(s)
                # it comes from where its speed would have brought it from
                self.p_prev[s] = ned[k] - self.dt * speed[k] * np.array(
                    [math.cos(psi[k]), math.sin(psi[k])])
                self.psi_prev[s] = psi[k]
            present.add(s)
            self.p_next[s], self.psi_next[s], self.speed[s] = ned[k], psi[k], speed[k]
        # free from now (not for a ship of this step: the events of the one that left, which
        # the run logs after this step, name it by its slot)
        self.free.extend(self.leaving)
        self.leaving = []
        for name, s in list(self.slot_of.items()):
            if s not in present:  # arrived: it goes on at its speed until the next step
                del self.slot_of[name]
                self.arrived += 1
                self.leaving.append(s)
                self.p_next[s] = self.p_prev[s] + self.dt * self.speed[s] * np.array(
                    [math.cos(self.psi_prev[s]), math.sin(self.psi_prev[s])])
        self.peak = max(self.peak, len(self.slot_of))

    def _ship(self, name: str) -> Ship:
        v = self.traci.vehicle
        kind = v.getTypeID(name)
        c = self.cfg.classes.get(kind)
        mmsi = self.cfg.mmsi_first + self.numbered % TRAFFIC_MMSI_BLOCK
        self.numbered += 1
        return Ship(name, kind, v.getLength(name), v.getWidth(name), mmsi,
                    c.draught_m if c else 0.0, c.ais_ship_type if c else 0)

    def advance(self, t: float, fleet_eta: np.ndarray) -> None:
        """The slots' poses and velocities (eta, nu, world_vel) at world time t, SUMO
        stepped as far as that takes; fleet_eta: our vessels' poses, for the ghosts."""
        while t >= self.t_prev + self.dt - 1e-9:
            self._shift(fleet_eta)
        eta, nu, world_vel = self.eta, self.nu, self.world_vel
        share = (t - self.t_prev) / self.dt
        vel = (self.p_next - self.p_prev) / self.dt
        turn = np.angle(np.exp(1j * (self.psi_next - self.psi_prev)))
        eta[:, :2] = self.p_prev + share * (self.p_next - self.p_prev)
        eta[:, 2] = self.psi_prev + share * turn
        world_vel[:] = vel
        c, s = np.cos(eta[:, 2]), np.sin(eta[:, 2])
        nu[:, 0] = vel[:, 0] * c + vel[:, 1] * s
        nu[:, 1] = -vel[:, 0] * s + vel[:, 1] * c
        nu[:, 2] = turn / self.dt

    def taken(self) -> tuple[list[int], list[int]]:
        """(slots taken, slots freed) since the last call."""
        out = (self.new, self.freed)
        self.new, self.freed = [], []
        return out

    def metrics(self) -> dict:
        return {"ships_scheduled": self.departures, "ships_seen": len(self.seen),
                "ships_arrived": self.arrived,
                "ships_peak": self.peak, "traffic_unmirrored": len(self.unmirrored),
                "plane_fit_error_m": round(self.fit_error_m, 3)}

    def close(self) -> None:
        if self in _live:
            _live.remove(self)
        try:
            self.traci.close()
        except Exception:  # already closed: nothing to release
            pass
