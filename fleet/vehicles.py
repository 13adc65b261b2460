"""The simulator's side of the MAVLink vehicles (links.mavlink): what a GCS's intent does to
an autopilot row, and the two kinds of vehicle `fleet serve` exposes.

- `RowNavigator`: one vessel's row in one or more autopilots (fleet.autopilot.retask),
  geodetic at the edge; it is the links.vehicle.Navigator of both kinds of vehicle and holds
  the parameter mapping of docs/mavlink.md (WP_RADIUS -> r_a, ...).
- `ControllerLink`: links.bridge's BoatLink on the controller host (fleet.controller): a
  networked Rescuerunner is a `links.bridge.Bridge` over one of these.
- `DirectVehicle`: a vessel steered on its true state by the world's own autopilot (a crewed
  lead boat following its route, or told where to go): no Arduino link in between.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fleet.autopilot import retask
from fleet.autopilot.autopilot import Autopilot
from fleet.autopilot.reference_model import coefficients
from fleet.autopilot.tables import ApMode, ApParam
from fleet.autopilot.waypoints import cross_track
from fleet.controller import Controlled, Controller
from fleet.geo import Origin
from fleet.loop import Loop
from fleet.world import World
from links.arduino import BoatData, Op
from links.commands import ACCEPTED, Outcome
from links.mavlink import MANUAL_MODES, Mode, Telemetry
from links.vehicle import NavigatedVehicle
from vessels.waterjet import Actuation, JetParam


@dataclass
class Row:
    """A vessel's row in one autopilot, the poses that autopilot steers on, and how sysids
    map to its rows (for FOLLOW)."""

    ap: Autopilot
    i: int
    eta: np.ndarray
    row_of_sysid: dict[int, int]


# Parameters that only the endpoint or the bridge read: stored, nothing to change here.
_STORED = {"SYSID_MYGCS", "CRUISE_SPEED", "FS_ACTION", "FS_TIMEOUT", "FS_GCS_ENABLE",
           "FOLL_ENABLE", "FOLL_SYSID", "FOLL_DIST_MAX", "FOLL_OFS_X", "FOLL_OFS_Y",
           "FOLL_OFS_TYPE"}


class RowNavigator:
    """Retasks a vessel's rows; the first row is the one the GCS is told about."""

    def __init__(self, rows: list[Row], origin: Origin, reference: tuple[float, float],
                 foll_sysid: int = 0, follow: tuple[float, float] = (-25.0, 0.0),
                 route_len: int = 0):
        """reference: the heading reference model's (omega, zeta) as configured;
        follow: FOLL_OFS_X, FOLL_OFS_Y of the scenario's follow-me (or a default);
        route_len: the waypoints of the route the rows were given at the start."""
        self.rows, self.origin = rows, origin
        self.reference = reference
        self.foll_sysid, self.foll_ofs = foll_sysid, follow
        # The mission waypoints the rows steer through: the first is mission waypoint
        # `first_index`; -1: what the rows do is not the mission (hold, go-to, follow).
        self.first_index = 0 if route_len else -1
        self.route_len = route_len
        self.last_active = 0

    def _ned(self, lat: float, lon: float) -> tuple[float, float]:
        return self.origin.to_ned(lat, lon)

    def _steer_through(self, points: list[tuple[float, float]], speeds: list[float],
                       first_index: int) -> None:
        ned = np.array([self._ned(la, lo) for la, lo in points]).reshape(-1, 2)
        self._steer_through_ned(ned, speeds, first_index)

    def _steer_through_ned(self, ned: np.ndarray, speeds: list[float],
                           first_index: int) -> None:
        for r in self.rows:
            retask.route(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1], ned)
            cap = r.ap.points.shape[1]
            for k, v in enumerate(speeds):  # a mission's DO_CHANGE_SPEED caps its legs
                if math.isfinite(v):
                    r.ap.leg_speed[r.i, k % cap] = min(r.ap.leg_speed[r.i, k % cap], v)
        self.first_index, self.route_len, self.last_active = first_index, len(ned), 0

    def hold(self) -> None:
        for r in self.rows:
            retask.hold(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1])
        self.first_index, self.route_len, self.last_active = -1, 0, 0

    def route(self, points: list[tuple[float, float]], speeds: list[float],
              first_index: int = 0) -> None:
        """The mission's waypoints from waypoint first_index on."""
        self._steer_through(points[first_index:], speeds[first_index:], first_index)

    def goto(self, lat_deg: float, lon_deg: float) -> None:
        self._steer_through([(lat_deg, lon_deg)], [math.nan], -1)

    def follow(self, sysid: int, ofs_x_m: float, ofs_y_m: float) -> bool:
        if any(sysid not in r.row_of_sysid or r.row_of_sysid[sysid] == r.i for r in self.rows):
            return False
        distance, angle = math.hypot(ofs_x_m, ofs_y_m), math.atan2(ofs_y_m, ofs_x_m)
        for r in self.rows:
                retask.follow(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1], r.row_of_sysid[sysid],
                          distance, angle)
        self.first_index, self.route_len, self.last_active = -1, 0, 0
        return True

    def set_speed(self, speed_mps: float) -> None:
        """The speed profile's v_max; a route under way is resumed so its legs take it."""
        for r in self.rows:
            r.ap.params[ApParam.V_MAX, r.i] = speed_mps
            r.ap.params[ApParam.V_MIN, r.i] = min(r.ap.params[ApParam.V_MIN, r.i], speed_mps)
        r = self.rows[0]
        if r.ap.mode[r.i] == ApMode.ROUTE:
            active, count, cap = r.ap.active[r.i], r.ap.count[r.i], r.ap.points.shape[1]
            ahead = np.array([r.ap.points[r.i, k % cap] for k in range(active, count)])
            first = self.first_index + active if self.first_index >= 0 else -1
            self._steer_through_ned(ahead, [math.nan] * len(ahead), first)

    def set_param(self, name: str, value: float) -> bool:
        fields = {"WP_RADIUS": (ApParam.R_A,),
                  "ATC_STR_RAT_P": (ApParam.KP_H0, ApParam.KP_H1),
                  "ATC_STR_RAT_I": (ApParam.KI_H0, ApParam.KI_H1),
                  "ATC_STR_RAT_D": (ApParam.KD_H0, ApParam.KD_H1),
                  "ATC_SPEED_P": (ApParam.KP_S0, ApParam.KP_S1),
                  "ATC_SPEED_I": (ApParam.KI_S0, ApParam.KI_S1),
                  "THS_VMIN": (ApParam.V_MIN,), "THS_SIGMA": (ApParam.SIGMA,)}
        if name in _STORED:
            return True
        if name == "WP_SPEED":
            self.set_speed(value)
            return True
        if name == "THS_MISSED_K":
            value = value or math.inf
            fields = {name: (ApParam.MISSED_K,)}
        if name in ("THS_REF_OMEGA", "THS_REF_ZETA"):
            omega, zeta = self.reference
            self.reference = (value, zeta) if name == "THS_REF_OMEGA" else (omega, value)
            a = coefficients(*self.reference)
            for r in self.rows:
                r.ap.params[[ApParam.HEAD_A1, ApParam.HEAD_A2, ApParam.HEAD_A3], r.i] = a
            return True
        if name not in fields:
            return False
        for r in self.rows:
            for f in fields[name]:
                r.ap.params[f, r.i] = value
        return True

    def params(self) -> dict[str, float]:
        r = self.rows[0]
        p = r.ap.params[:, r.i]
        missed = p[ApParam.MISSED_K]
        return {
            "SYSID_MYGCS": 255, "FRAME_CLASS": 2, "WP_RADIUS": p[ApParam.R_A],
            "WP_SPEED": p[ApParam.V_MAX], "CRUISE_SPEED": p[ApParam.V_MAX], "FS_ACTION": 2,
            "FS_TIMEOUT": 5.0, "FS_GCS_ENABLE": 0, "FOLL_ENABLE": 1,
            "FOLL_SYSID": self.foll_sysid, "FOLL_DIST_MAX": 500.0,
            "FOLL_OFS_X": self.foll_ofs[0], "FOLL_OFS_Y": self.foll_ofs[1], "FOLL_OFS_TYPE": 1,
            "ATC_STR_RAT_P": p[ApParam.KP_H0], "ATC_STR_RAT_I": p[ApParam.KI_H0],
            "ATC_STR_RAT_D": p[ApParam.KD_H0], "ATC_SPEED_P": p[ApParam.KP_S0],
            "ATC_SPEED_I": p[ApParam.KI_S0],
            "THS_VMIN": p[ApParam.V_MIN], "THS_SIGMA": p[ApParam.SIGMA],
            "THS_MISSED_K": missed if math.isfinite(missed) else 0.0,
            "THS_REF_OMEGA": self.reference[0], "THS_REF_ZETA": self.reference[1],
        }

    def fill(self, t: Telemetry) -> None:
        r = self.rows[0]
        ap, i = r.ap, r.i
        active, count = ap.active[i], ap.count[i]
        if self.first_index >= 0:
            t.mission_index = self.first_index + min(active, self.route_len)
        if active < count:
            cap = ap.points.shape[1]
            tx, ty = ap.points[i, active % cap]
            x, y = r.eta[i, 0], r.eta[i, 1]
            t.wp_dist_m = math.hypot(tx - x, ty - y)
            t.target_bearing_deg = math.degrees(math.atan2(ty - y, tx - x)) % 360.0
            t.xtrack_m = float(cross_track(i, x, y, ap.state, ap.ints, ap.points))

    def take_reached(self) -> list[int]:
        """Mission waypoints passed since the last call."""
        r = self.rows[0]
        active = min(r.ap.active[r.i], self.route_len)
        out = []
        if self.first_index >= 0:
            out = [self.first_index + k for k in range(self.last_active, active)]
        self.last_active = active
        return out


class ControllerLink:
    """links.bridge.BoatLink for one networked boat on the controller host."""

    def __init__(self, controller: Controller, boat: Controlled, radio, world: World):
        """radio() gives (rssi dBm, noise dBm, lost, sent) of the boat's link, or None."""
        self.controller, self.boat, self._radio, self.world = controller, boat, radio, world

    def command(self, op: Op) -> Outcome:
        outcome = Outcome()
        self.controller.command(self.boat, op, outcome)
        return outcome

    def steer(self, kind: str, sticks: tuple[float, float] = (0.0, 0.0)) -> None:
        self.boat.steer, self.boat.sticks = kind, sticks

    def data(self) -> tuple[BoatData | None, float]:
        return self.boat.data, self.boat.data_t

    def radio(self):
        return self._radio()

    def now(self) -> float:
        return self.world.t


class DirectVehicle(NavigatedVehicle):
    """links.mavlink.Vehicle for a vessel on the world's autopilot and true state; arming and
    a GCS's sticks act on its column of the loop's actuator command."""

    def __init__(self, loop: Loop, i: int, nav: RowNavigator, origin: Origin,
                 home: tuple[float, float], params: dict[str, float], mode: Mode):
        super().__init__(nav, home, params, mode)
        self.loop, self.w, self.i, self.origin = loop, loop.world, i, origin

    def telemetry(self) -> Telemetry:
        w, i = self.w, self.i
        lat, lon = self.origin.to_geodetic(w.eta[i:i + 1, 0], w.eta[i:i + 1, 1])
        t = Telemetry(lat_deg=float(lat[0]), lon_deg=float(lon[0]),
                      vn_mps=float(w.world_vel[i, 0]), ve_mps=float(w.world_vel[i, 1]),
                      heading_deg=math.degrees(w.eta[i, 2]) % 360.0,
                      yaw_rate_rad_s=float(w.nu[i, 2]),
                      throttle_pct=float(self.loop.command[Actuation.THROTTLE_PCT, i]),
                      steering=float(w.prop.handlebar[i] / w.prop.params[JetParam.BAR_MAX, i]),
                      armed=bool(self.loop.command[Actuation.ENGINE, i]), mode=self.mode,
                      home=self.home)
        self.nav.fill(t)
        return t

    def arm(self, armed: bool) -> Outcome:
        self.loop.command[Actuation.ENGINE, self.i] = float(armed)
        return Outcome(ACCEPTED)

    def _enter(self, mode: Mode) -> Outcome:
        self._sticks(mode in MANUAL_MODES)
        return Outcome(ACCEPTED)

    def _sticks(self, on: bool, steering: float = 0.0, throttle: float = 0.0) -> None:
        """Manual modes: the actuators from the sticks, past the autopilot."""
        i, command = self.i, self.loop.command
        self.loop.steer_from_outside(i, on)
        command[Actuation.HELM_RAD, i] = steering * self.w.prop.params[JetParam.BAR_MAX, i]
        command[Actuation.THROTTLE_PCT, i] = throttle * 100.0

    def sticks(self, steering: float, throttle: float) -> None:
        if self.mode in MANUAL_MODES:
            self._sticks(True, steering, throttle)
