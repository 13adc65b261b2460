"""`fleet serve --web`: the operator station, the thesis GUI (chapter 5, appendix C) in a page.

Every page gets a "hello" (the run and its vessels) and then, at STATE_HZ of the wall clock, a
"state": each vessel's true pose (and each traffic ship's), the waypoints ahead on the row that
steers it with their radius of acceptance, a follower's station, a networked boat's link to its
router with the share of datagrams lost on it lately, its failsafe, the contacts since the last
state, and per networked Rescuerunner the panel: its mode, the age of its last answer, its
link's loss and every page's recent commands with their results. A page's commands act as the
MATLAB GUI's did, through the controller host over the simulated Wi-Fi (links.bridge.Bridge):
the buttons queue the Arduino commands (resent until their ACK), and the modes are the bridge's
(Manual: setNav from the page's sticks each period; Semi manual: a heading at a speed; Follow
me: a station at a distance and angle). A command not acknowledged within ACK_TIMEOUT_S of
simulated time is shown lost (and "done (late)" if its ACK still comes); the last command wins,
and every page sees who sent which. docs/station.md has the messages.
"""

from __future__ import annotations

import json
import math
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from fleet.autopilot.tables import ApInt, ApMode, ApParam
from fleet.sim.coastline import land_rings
from fleet.station.web import Pace, Page, WebServer
from links.arduino import STEERING_LIMIT_DEG, Op
from links.bridge import AllOf
from links.commands import ACCEPTED, Outcome
from links.mavlink import Mode
from vessels.catalog import CATALOG

STATE_HZ = 5.0  # state messages a second, on the wall clock
ACK_TIMEOUT_S = 5.0  # simulated seconds before an unacknowledged command is shown lost
COMMANDS_SHOWN = 8  # per boat, the most recent
LOSS_WINDOW_S = 5.0  # the link's loss shown: over about this much simulated time
WAYPOINTS_SHOWN = 30  # per vessel, the next ones
BUTTONS = {"connect": (Op.RR_CONNECT,), "start": (Op.RR_START,), "stop": (Op.RR_STOP,),
           "init": (Op.RR_INIT,), "relay_auto": (Op.RR_MAN2AUT, Op.RR_RELAY_AUT),
           "relay_manual": (Op.RR_RELAY_MAN, Op.RR_AUT2MAN)}
STATION_MODES = {Mode.STEERING: "manual", Mode.GUIDED: "semi_manual", Mode.FOLLOW: "follow_me"}


@dataclass
class Command:
    """A page's command to a boat and what became of it."""

    t: float
    by: str
    what: str
    outcome: Outcome
    answered_t: float | None = None  # when its result was first seen

    def result(self, now: float) -> str:
        r = self.outcome.result
        if r is None:
            return "lost" if now - self.t > ACK_TIMEOUT_S else "sent"
        if self.answered_t is None:
            self.answered_t = now
        if r != ACCEPTED:
            return "failed"
        return "done (late)" if self.answered_t - self.t > ACK_TIMEOUT_S else "done"


def number(message: dict, key: str, low: float, high: float) -> float | None:
    """message[key] if it is a finite number in [low, high], else None."""
    v = message.get(key)
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return None
    return float(v) if low <= v <= high else None


def waypoints_ahead(row) -> np.ndarray:
    """The next WAYPOINTS_SHOWN waypoints of an autopilot row (fleet.apps.vehicles.Row), (K, 2)
    NED."""
    ap, k = row.ap, row.i
    active, count = int(ap.ints[ApInt.ACTIVE, k]), int(ap.ints[ApInt.COUNT, k])
    cap = ap.points.shape[1]
    return ap.points[k, [j % cap for j in range(active, min(count, active + WAYPOINTS_SHOWN))]]


def vessel_list(vessels, controls: set[int]) -> list[dict]:
    """The hello's vessels: id, type, hull size, and whether the page drives it."""
    out = []
    for i, v in enumerate(vessels):
        g = CATALOG[v.type].geometry
        entry = {"id": v.id, "type": v.type, "length_m": g.length, "beam_m": g.beam,
                 "controls": i in controls}
        if v.follow is not None:
            entry |= {"follow_distance_m": v.follow.distance_m,
                      "follow_angle_deg": v.follow.angle_deg}
        out.append(entry)
    return out


def ship_entry(name: str, ship_class: str, x: float, y: float, psi: float, sog: float,
               length: float, beam: float) -> dict:
    """A traffic ship in a state message (drawn grey, of its size)."""
    return {"id": name, "class": ship_class, "x": round(x, 1), "y": round(y, 1),
            "psi": round(psi, 3), "sog": round(sog, 1), "length_m": length, "beam_m": beam}


class Station:
    def __init__(self, server, address: tuple[str, int]):
        """server: the fleet.apps.serve.Server whose world and vehicles the pages see and drive."""
        self.srv, self.run = server, server.run
        self.world, self.ids = self.run.world, self.run.ids
        net = self.run.networked
        self.boats = {i: server.endpoints[i].vehicle for i in (net.controlled_of if net else ())}
        self.commands = {i: deque(maxlen=COMMANDS_SHOWN) for i in self.boats}
        self.loss_history = {i: deque() for i in self.boats}  # (t, lost, sent) of its link
        self.link_loss: dict[int, float] = {}  # over the window, as last shown
        self.contacts_seen = self.run.metrics.contacts.copy()
        self.hello = json.dumps({
            "type": "hello", "mode": "live", "scenario": server.sc.name,
            "vessels": vessel_list(self.run.vessels, set(self.boats)),
            "land": land_rings(server.sc)})
        self.web = WebServer(address, self._open, self._message)
        self.pace = Pace(STATE_HZ)

    # -- the loop's side ----------------------------------------------------------------------
    def poll(self, t: float) -> None:
        """Between steps: the pages' messages, and a state when one is due."""
        self.web.poll(0.0)
        if not self.pace.due(time.monotonic()):
            return
        state = self._state(t)  # every time: the loss windows and contacts move on
        if self.web.open_pages:
            self.web.broadcast(json.dumps(state))

    def metrics(self) -> dict:
        w = self.web
        return {"pages": w.opened, "messages_dropped": w.messages_dropped,
                "frames_dropped": w.frames_dropped}

    def close(self) -> None:
        self.web.close()

    # -- pages --------------------------------------------------------------------------------
    def _open(self, page: Page) -> None:
        self.web.send(page, self.hello)

    def _message(self, page: Page, m: dict) -> bool:
        """A page's message; False: not understood (counted as dropped)."""
        vid = m.get("vessel")
        i = self.ids.index(vid) if isinstance(vid, str) and vid in self.ids else -1
        if i not in self.boats:
            return False
        boat, kind = self.boats[i], m["type"]
        if kind == "command" and m.get("command") in BUTTONS:
            what = m["command"]
            outcome = AllOf([boat.link.command(op) for op in BUTTONS[what]])
        elif kind == "sticks":
            sticks = self._sticks(m)
            if sticks is None:
                return False
            boat.sticks(*sticks)
            return True
        elif kind == "mode":
            done = self._mode(i, m)
            if done is None:
                return False
            what, outcome = done
        else:
            return False
        self.commands[i].append(Command(self.world.t, page.name, what, outcome))
        self.run.events.emit(self.world.t, "station_command", vid, by=page.name, command=what)
        return True

    @staticmethod
    def _sticks(m: dict) -> tuple[float, float] | None:
        """The bridge's sticks (steering -1..1, throttle 0..1) from handlebar deg and %."""
        bar = number(m, "handlebar_deg", -STEERING_LIMIT_DEG, STEERING_LIMIT_DEG)
        pct = number(m, "throttle_pct", 0.0, 100.0)
        if bar is None or pct is None:
            return None
        return bar / STEERING_LIMIT_DEG, pct / 100.0

    def _mode(self, i: int, m: dict) -> tuple[str, Outcome] | None:
        boat, mode = self.boats[i], m.get("mode")
        if mode == "manual":
            sticks = self._sticks(m) or (0.0, 0.0)
            outcome = boat.set_mode(Mode.STEERING)
            boat.sticks(*sticks)
            return "manual", outcome
        if mode == "semi_manual":
            heading = number(m, "heading_deg", -360.0, 360.0)
            speed = number(m, "speed_mps", 0.0, 30.0)
            if heading is None or speed is None:
                return None
            outcome = boat.set_mode(Mode.GUIDED)
            boat.nav.course(math.radians(heading), speed)
            return f"semi manual {heading:g} deg {speed:g} m/s", outcome
        if mode == "follow_me":
            distance = number(m, "distance_m", 1.0, 1000.0)
            angle = number(m, "angle_deg", -360.0, 360.0)
            lead = self._leader_sysid(i)
            if distance is None or angle is None or lead is None:
                return None
            a = math.radians(angle)
            boat.p["FOLL_SYSID"] = lead
            boat.p["FOLL_OFS_X"] = distance * math.cos(a)
            boat.p["FOLL_OFS_Y"] = distance * math.sin(a)
            return f"follow me {distance:g} m {angle:g} deg", boat.set_mode(Mode.FOLLOW)
        return None

    def _leader_sysid(self, i: int) -> int | None:
        """Whom Follow me follows: the vessel's own leader, else the first ego boat."""
        vessels = self.run.vessels
        if vessels[i].follow is not None:
            return self.srv.sysids[self.ids.index(vessels[i].follow.leader)]
        for k, v in enumerate(vessels):
            if v.type == "egoboat":
                return self.srv.sysids[k]
        return None

    # -- the state ----------------------------------------------------------------------------
    def _state(self, t: float) -> dict:
        w = self.world
        vessels = [{"id": vid, "x": round(float(w.eta[i, 0]), 2),
                    "y": round(float(w.eta[i, 1]), 2), "psi": round(float(w.eta[i, 2]), 4),
                    "sog": round(float(w.sog[i]), 2), "failsafe": False} | self._route(i)
                   for i, vid in enumerate(self.ids)]
        net = self.run.networked
        for i, boat in self.boats.items():
            data, _ = boat.link.data()
            vessels[i]["failsafe"] = data is not None and "F" in (data.status or "")
            k = net.link_of.get(i)
            if k is not None:
                self.link_loss[i] = self._loss(i, k, t)
                vessels[i]["link"] = {"to": self.ids[int(net.link_router[k])],
                                      "loss": round(self.link_loss[i], 3)}
        contacts = self.run.metrics.contacts
        hit = [[round(float(w.eta[i, 0]), 1), round(float(w.eta[i, 1]), 1)]
               for i in (contacts > self.contacts_seen).nonzero()[0]]
        self.contacts_seen = contacts.copy()
        return {"type": "state", "t": round(t, 2), "vessels": vessels, "ships": self._ships(),
                "contacts": hit, "panels": [self._panel(i, t) for i in self.boats]}

    def _ships(self) -> list[dict]:
        traffic, w = self.run.traffic, self.world
        if traffic is None:
            return []
        out = []
        for s, ship in enumerate(traffic.ships):
            if ship is not None:
                x, y, psi = w.eta_all[w.n + s].tolist()
                u, v, _ = w.nu_all[w.n + s].tolist()
                out.append(ship_entry(ship.name, ship.ship_class, x, y, psi, math.hypot(u, v),
                                      ship.length, ship.beam))
        return out

    def _route(self, i: int) -> dict:
        """The waypoints ahead on the row that steers vessel i, and its follow station."""
        row = self.srv.endpoints[i].vehicle.nav.rows[0]
        ap, k = row.ap, row.i
        out = {"wps": waypoints_ahead(row).round(1).tolist(),
               "ra": round(float(ap.params[ApParam.R_A, k]), 1)}
        lead = int(ap.ints[ApInt.LEADER, k])
        if lead >= 0 and ap.ints[ApInt.MODE, k] == ApMode.FOLLOW:
            bearing = row.eta[lead, 2] + ap.params[ApParam.FOLLOW_ANGLE, k]
            d = ap.params[ApParam.FOLLOW_DISTANCE, k]
            out["station"] = [round(float(row.eta[lead, 0] + d * math.cos(bearing)), 1),
                              round(float(row.eta[lead, 1] + d * math.sin(bearing)), 1)]
        return out

    def _loss(self, i: int, k: int, t: float) -> float:
        """The share of link k's datagrams lost over about the last LOSS_WINDOW_S."""
        c = self.run.networked.net.counters_of(k)
        history = self.loss_history[i]
        history.append((t, c.lost, c.sent))
        while len(history) > 2 and t - history[1][0] >= LOSS_WINDOW_S:
            history.popleft()
        _, lost0, sent0 = history[0]
        return (c.lost - lost0) / (c.sent - sent0) if c.sent > sent0 else 0.0

    def _panel(self, i: int, t: float) -> dict:
        boat = self.boats[i]
        data, data_t = boat.link.data()
        return {"id": self.ids[i], "mode": STATION_MODES.get(boat.mode, boat.mode.name.lower()),
                "state_age_s": round(t - data_t, 2) if math.isfinite(data_t) else None,
                "loss_pct": round(100.0 * self.link_loss.get(i, 0.0), 1),
                "failsafe": data is not None and "F" in (data.status or ""),
                "commands": [{"t": round(c.t, 1), "by": c.by, "what": c.what,
                              "result": c.result(t)} for c in self.commands[i]]}
