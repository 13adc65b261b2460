"""The simulator's side of the MAVLink vehicles (links.mavlink): what a GCS's intent does to
an autopilot row, and the two kinds of vehicle `fleet serve` exposes.

- `RowNavigator`: one vessel's row in one or more autopilots (fleet.autopilot.retask),
  geodetic at the edge; it is the links.vehicle.Navigator of both kinds of vehicle and holds
  the parameter mapping of docs/mavlink.md (WP_RADIUS -> r_a, ...).
- `ControllerLink`: links.bridge's BoatLink on the controller host (fleet.networked.controller): a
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
from fleet.autopilot.stage import AutopilotStage
from fleet.autopilot.tables import ApMode, ApParam
from fleet.autopilot.waypoints import cross_track
from fleet.networked.controller import Controlled, Controller
from fleet.sim.geo import Origin
from fleet.sim.world import World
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


LOIT_RADIUS_M = 2.0  # ArduPilot Rover's default
FENCE_DEFAULTS = {"FENCE_ENABLE": 0, "FENCE_TYPE": 6, "FENCE_ACTION": 1, "FENCE_RADIUS": 300.0,
                  "FENCE_MARGIN": 2.0, "RALLY_LIMIT_KM": 0.3, "RALLY_INCL_HOME": 1}  # Rover's
# Parameters that only the endpoint or the bridge read: stored, nothing to change here.
_STORED = {"SYSID_MYGCS", "CRUISE_SPEED", "LOIT_RADIUS", "ACRO_TURN_RATE", "SRTL_ACCURACY",
           "SRTL_POINTS", "FS_ACTION", "FS_TIMEOUT",
           "FS_GCS_ENABLE", "FOLL_ENABLE", "FOLL_SYSID", "FOLL_DIST_MAX", "FOLL_OFS_X",
           "FOLL_OFS_Y", "FOLL_OFS_TYPE", *FENCE_DEFAULTS}


class RowNavigator:
    """Retasks a vessel's rows; the first row is the one the GCS is told about."""

    def __init__(self, rows: list[Row], origin: Origin, reference: tuple[float, float],
                 foll_sysid: int = 0, follow: tuple[float, float] = (-25.0, 0.0)):
        """reference: the heading reference model's (omega, zeta) as configured;
        follow: FOLL_OFS_X, FOLL_OFS_Y of the scenario's follow-me (or a default)."""
        self.rows, self.origin = rows, origin
        self.reference = reference
        self.foll_sysid, self.foll_ofs = foll_sysid, follow
        r = rows[0]
        self.wp_radius = float(r.ap.params[ApParam.R_A_SET, r.i])  # WP_RADIUS
        # The route the rows steer through: its waypoint k is the queue's waypoint k - offset;
        # passed: how many of its waypoints have been reported passed.
        self.route_len = self.offset = self.passed = 0

    def _ned(self, lat: float, lon: float) -> tuple[float, float]:
        return self.origin.to_ned(lat, lon)

    def _radius(self, radius_m: float) -> None:
        for r in self.rows:
            r.ap.params[ApParam.R_A, r.i] = r.ap.params[ApParam.R_A_SET, r.i] = radius_m

    def _queue(self, ned: np.ndarray) -> None:
        for r in self.rows:
            retask.route(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1], ned)

    def _no_route(self) -> None:
        self.route_len = self.offset = self.passed = 0

    def hold(self) -> None:
        for r in self.rows:
            retask.hold(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1])
        self._no_route()

    def route(self, points: list[tuple[float, float]], radius_m: float) -> None:
        self._radius(radius_m)
        self._queue(np.array([self._ned(la, lo) for la, lo in points]).reshape(-1, 2))
        self.route_len, self.offset, self.passed = len(points), 0, 0

    def orbit(self, centre: tuple[float, float] | None, radius_m: float) -> None:
        """Circle centre (None: where the first row is) at radius_m."""
        cx, cy = self._ned(*(centre or self.here()))
        for r in self.rows:
            retask.orbit(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1], cx, cy, radius_m)
        self._no_route()

    def follow(self, sysid: int, ofs_x_m: float, ofs_y_m: float) -> bool:
        if any(sysid not in r.row_of_sysid or r.row_of_sysid[sysid] == r.i for r in self.rows):
            return False
        distance, angle = math.hypot(ofs_x_m, ofs_y_m), math.atan2(ofs_y_m, ofs_x_m)
        self._radius(self.wp_radius)
        for r in self.rows:
            retask.follow(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1], r.row_of_sysid[sysid],
                          distance, angle)
        self._no_route()
        return True

    def set_speed(self, speed_mps: float) -> None:
        """The speed profile's v_max; a route under way is queued again so its legs take it."""
        for r in self.rows:
            r.ap.params[ApParam.V_MAX, r.i] = speed_mps
            r.ap.params[ApParam.V_MIN, r.i] = min(r.ap.params[ApParam.V_MIN, r.i], speed_mps)
        r = self.rows[0]
        if r.ap.mode[r.i] == ApMode.ROUTE:
            active, count, cap = r.ap.active[r.i], r.ap.count[r.i], r.ap.points.shape[1]
            self._queue(np.array([r.ap.points[r.i, k % cap] for k in range(active, count)]))
            self.offset += active

    def course(self, heading_rad: float, speed_mps: float) -> None:
        """Hold a heading at a speed; already doing so: the new ones, the references on."""
        for r in self.rows:
            if r.ap.mode[r.i] == ApMode.COURSE:
                r.ap.params[ApParam.COURSE_HEADING, r.i] = heading_rad
                r.ap.params[ApParam.COURSE_SPEED, r.i] = speed_mps
            else:
                retask.course(r.ap, r.i, r.eta[r.i, 0], r.eta[r.i, 1], heading_rad, speed_mps)
        self._no_route()

    def heading_rad(self) -> float:
        r = self.rows[0]
        return float(r.eta[r.i, 2])

    def here(self) -> tuple[float, float]:
        r = self.rows[0]
        lat, lon = self.origin.to_geodetic(r.eta[r.i:r.i + 1, 0], r.eta[r.i:r.i + 1, 1])
        return float(lat[0]), float(lon[0])

    def set_param(self, name: str, value: float) -> bool:
        fields = {"WP_RADIUS": (ApParam.R_A, ApParam.R_A_SET),
                  "ATC_STR_RAT_P": (ApParam.KP_H0, ApParam.KP_H1),
                  "ATC_STR_RAT_I": (ApParam.KI_H0, ApParam.KI_H1),
                  "ATC_STR_RAT_D": (ApParam.KD_H0, ApParam.KD_H1),
                  "ATC_SPEED_P": (ApParam.KP_S0, ApParam.KP_S1),
                  "ATC_SPEED_I": (ApParam.KI_S0, ApParam.KI_S1),
                  "THS_VMIN": (ApParam.V_MIN,), "THS_SIGMA": (ApParam.SIGMA,)}
        if name in _STORED:
            return True
        if name == "WP_RADIUS":
            self.wp_radius = value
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
            "SYSID_MYGCS": 255, "FRAME_CLASS": 2, "WP_RADIUS": self.wp_radius,
            "LOIT_RADIUS": LOIT_RADIUS_M, "ACRO_TURN_RATE": 180.0, "SRTL_ACCURACY": 2.0,
            "SRTL_POINTS": 300, **FENCE_DEFAULTS,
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
        if active < count:
            cap = ap.points.shape[1]
            tx, ty = ap.points[i, active % cap]
            x, y = r.eta[i, 0], r.eta[i, 1]
            t.wp_dist_m = math.hypot(tx - x, ty - y)
            t.target_bearing_deg = math.degrees(math.atan2(ty - y, tx - x)) % 360.0
            t.xtrack_m = float(cross_track(i, x, y, ap.state, ap.ints, ap.points))

    def take_reached(self) -> list[int]:
        """The route's waypoints passed since the last call."""
        r = self.rows[0]
        passed = min(self.offset + r.ap.active[r.i], self.route_len) if self.route_len else 0
        out = list(range(self.passed, passed))
        self.passed = max(self.passed, passed)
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
    a GCS's sticks act on its column of the autopilot stage's actuator command."""

    def __init__(self, autopilot: AutopilotStage, i: int, nav: RowNavigator, origin: Origin,
                 home: tuple[float, float], params: dict[str, float], mode: Mode):
        super().__init__(nav, home, params, mode)
        self.autopilot, self.w, self.i, self.origin = autopilot, autopilot.world, i, origin

    def telemetry(self) -> Telemetry:
        w, i = self.w, self.i
        lat, lon = self.origin.to_geodetic(w.eta[i:i + 1, 0], w.eta[i:i + 1, 1])
        t = Telemetry(lat_deg=float(lat[0]), lon_deg=float(lon[0]),
                      vn_mps=float(w.world_vel[i, 0]), ve_mps=float(w.world_vel[i, 1]),
                      heading_deg=math.degrees(w.eta[i, 2]) % 360.0,
                      yaw_rate_rad_s=float(w.nu[i, 2]),
                      throttle_pct=float(self.autopilot.command[Actuation.THROTTLE_PCT, i]),
                      steering=float(w.prop.handlebar[i] / w.prop.params[JetParam.BAR_MAX, i]),
                      armed=bool(self.autopilot.command[Actuation.ENGINE, i]), mode=self.mode,
                      home=self.home)
        self.nav.fill(t)
        self._fill(t)
        return t

    def arm(self, armed: bool) -> Outcome:
        self.autopilot.command[Actuation.ENGINE, self.i] = float(armed)
        return Outcome(ACCEPTED)

    def _enter(self, mode: Mode) -> Outcome:
        self._sticks(mode in MANUAL_MODES)
        return Outcome(ACCEPTED)

    def _sticks(self, on: bool, steering: float = 0.0, throttle: float = 0.0) -> None:
        """Manual modes: the actuators from the sticks, past the autopilot."""
        i, command = self.i, self.autopilot.command
        self.autopilot.steer_from_outside(i, on)
        command[Actuation.HELM_RAD, i] = steering * self.w.prop.params[JetParam.BAR_MAX, i]
        command[Actuation.THROTTLE_PCT, i] = throttle * 100.0

    def _drive(self, steering: float, throttle: float) -> None:
        if self.mode in MANUAL_MODES:
            self._sticks(True, steering, max(0.0, throttle))
