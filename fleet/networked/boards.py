"""The boats' Arduinos behind one seam, with two implementations that fleet.networked.exchange
runs alike:

- `ModelBoards`: the Python model of the firmware (vessels.onboard), every board a column of
  one table; their datagrams, fixes and timers are handled in compiled code.
- `FirmwareBoards`: the real firmware, a process per board (fleet.networked.firmware), on loopback
  UDP in lockstep with the world; their datagrams go to the processes one by one.

Either one, every world step (`exchange`; with the model, one compiled call): every datagram
due goes to the controller host or to its board (answers are sent at once; a board counts its
handlebar's IR pulses first, as the firmware's loop does), the boards with a fix, a timer or
a moving handlebar due step on their vessel's true pose and IR pulses (a Rescuerunner's IMU
stick is read every 20 ms, on what it sees of the hull), the controller host ticks, and what
the boards drive goes into the actuator command; `take_events` gives what they reported
(failsafes, sensor faults). What each board drives is a column of a vessels.onboard.BoardPin
table, as firmware/core/hardware.h drives it: relays, the potentiometer byte, the handlebar
motor. `wire` turns the pins into the world's actuator command, the same for both: the
engine runs with the ignition on and the starter off, the throttle is the potentiometer's
while its relay gives it the engine (the rider's, idle, otherwise), the motor turns the
handlebar while the pulley is engaged. Board k is network node 1 + k and rides on vessel
`vessels[k]`; `outputs[k]` is the command column it drives, or -1 for a board that drives
nothing (a polled leader's).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numba import njit, prange

from fleet.networked.controller import Controller, controller_receive, controller_tick
from fleet.networked.firmware import FirmwareBoard
from fleet.sim.geo import Origin, ned_to_geodetic
from fleet.sim.world import World
from links.compiled import hypot
from links.network import QueueInt, QueueTime, SimNetwork, net_pop, net_release, net_send
from vessels.compass import CompassState
from vessels.imu import Imu, Truth, imu_truth
from vessels.onboard import (
    ROLE_RR,
    BoardInt,
    BoardPin,
    Boards,
    board_handle,
    board_imu,
    board_imu_due,
    board_next_due,
    board_report,
    board_timers_and_gps,
)
from vessels.sensors import BoardSensors, GpsEvent, Sensors, SensorSettings
from vessels.waterjet import Actuation, pot_byte_to_throttle_pct


class BoardSet(Protocol):
    pins: np.ndarray  # BoardPin, one column per board
    outputs: np.ndarray  # per board: the command column it drives, -1: none

    def exchange(self, t: float, net: SimNetwork, controller: Controller, world: World,
                 command: np.ndarray) -> None:
        """The step's deliveries (to the boards and the controller host), the boards' steps,
        the controller's tick, and the pins into command."""
    def take_events(self) -> list[tuple[float, str, int, dict]]: ...  # (t, type, board, fields)
    def readings(self, origin: Origin) -> np.ndarray:
        """Per board, as it would answer now: the IMU's heading and the GPS course (deg), its
        last fix north and east of origin (m); (4, boards), NaN where it has none or does
        not say."""
    def close(self) -> None: ...


@njit(cache=True)
def wire(pins, outputs, command):
    """Every driving board's pins into its vessel's column of the actuator command (see the
    module's docstring)."""
    for k in range(outputs.size):
        i = outputs[k]
        if i < 0:
            continue
        command[Actuation.ENGINE, i] = float(pins[BoardPin.IGNITION, k]
                                             and not pins[BoardPin.STARTER, k])
        command[Actuation.THROTTLE_PCT, i] = (pot_byte_to_throttle_pct(pins[BoardPin.POT, k])
                                              if pins[BoardPin.THROTTLE_AUTO, k] else 0.0)
        command[Actuation.MOTOR, i] = (float(pins[BoardPin.MOTOR, k])
                                       if pins[BoardPin.STEERING_AUTO, k] else 0.0)
        command[Actuation.MOTOR_STOP, i] = pins[BoardPin.MOTOR_STOP, k]


def _readings(origin: Origin, imu_deg, course_deg, lat_e7, lon_e7) -> np.ndarray:
    """BoardSet.readings's rows; a board that has had no fix (0, 0) has no position."""
    north, east = origin.to_ned_many(lat_e7 / 1e7, lon_e7 / 1e7)
    none = (lat_e7 == 0) & (lon_e7 == 0)
    return np.array([imu_deg, course_deg, np.where(none, np.nan, north),
                     np.where(none, np.nan, east)], dtype=np.float64)


# -- the model ------------------------------------------------------------------------------
@njit(cache=True, inline="always")
def _deliver(t, net, radio, bt, ctl, vessels, ir_pulses, due_t):
    """Handle every datagram due by t at its delivery time, answers sent then (a request and
    its answer can both arrive within one world step: the field's 6 ms round trip)."""
    qt, qi, qp = net.q_time, net.q_int, net.q_payload
    while True:
        slot = net_pop(net, t)
        if slot < 0:
            return
        src, dst, n = qi[slot, QueueInt.SRC], qi[slot, QueueInt.DST], qi[slot, QueueInt.LENGTH]
        at = qt[slot, QueueTime.DELIVER_T]
        if dst == 0:
            controller_receive(ctl, at, src, qp[slot], n)
        else:
            k = dst - 1
            m = board_handle(bt, k, at, qp[slot], n, int(ir_pulses[vessels[k]]))
            due_t[k] = board_next_due(bt, k, at)
            if m >= 0:
                net_send(net, radio, at, dst, src, bt.reply, m)
        net_release(net, slot)


@njit(cache=True, inline="always")
def _step(t, bt, vessels, sticks, motion, ir_pulses, plane, due_t):
    """Every board with something due by t, on its vessel's true state and IR pulses;
    events recorded in board order."""
    n = bt.i.shape[1]
    fired = np.full(n, np.nan)
    dropped = np.full(n, -1)
    gps = np.full(n, -1)
    eta, world_vel = motion.eta, motion.world_vel
    for k in range(n):  # board_step in its parts: first the fixes and timers due ...
        if due_t[k] > t + 1e-9:
            continue
        i = vessels[k]
        lat, lon = ned_to_geodetic(plane, eta[i, 0], eta[i, 1])
        cog = math.atan2(world_vel[i, 1], world_vel[i, 0])
        sog = hypot(world_vel[i, 0], world_vel[i, 1])
        fired[k], gps[k] = board_timers_and_gps(bt, k, t, lat, lon, sog, cog, int(ir_pulses[i]))
        due_t[k] = board_next_due(bt, k, t)
    # ... then the IMU sticks, read far more often
    _read_sticks(t, bt.imu, bt.cal, bt.compass, bt.i, vessels, motion, sticks, dropped)
    for k in range(n):
        board_report(bt, t, k, fired[k], dropped[k], gps[k])


@njit(cache=True, parallel=True)
def _read_sticks(t, imu, cal, compass, bi, vessels, motion, sticks, dropped):
    """The IMU sticks of boards sticks (the Rescuerunners') read and fused when due, on
    their vessels' truth; dropped[k] as board_imu answers. A board's read touches only its
    own rows, so the boards are shared among the threads (the sticks' cost is most of the
    boards' step; numba's parallel loops take no nested tables, hence the tables one by
    one)."""
    truth = np.zeros((sticks.size, 9))  # a vessels.imu.Truth row per board
    for j in prange(sticks.size):
        k = sticks[j]
        if board_imu_due(imu, bi, k, t):
            imu_truth(motion.eta, motion.nu, motion.nu_dot, motion.vert, motion.heave_acc,
                      vessels[k], truth[j])
            dropped[k] = board_imu(imu, cal, compass, bi, k, t, truth[j])


@njit(cache=True)
def _exchange(t, net, radio, bt, ctl, ap, vessels, sticks, outputs, motion, ir_pulses, plane,
              due_t, command):
    """The model's whole exchange of a step in one compiled call (the tables are handed to
    compiled code once a step)."""
    _deliver(t, net, radio, bt, ctl, vessels, ir_pulses, due_t)
    _step(t, bt, vessels, sticks, motion, ir_pulses, plane, due_t)
    controller_tick(ctl, ap, net, radio, t)
    wire(bt.pins, outputs, command)


class ModelBoards:
    """The Python model: every board a column of one vessels.onboard.Boards table."""

    def __init__(self, roles: list[int], *, vessels: np.ndarray, outputs: np.ndarray,
                 rngs: list[np.random.Generator], sensors: SensorSettings,
                 failsafe_timeout_s: float, origin: Origin, radio,
                 imu_faults: dict[int, list[tuple[int, float, float]]] | None = None,
                 gps_events: dict[int, list[GpsEvent]] | None = None):
        self.table = Boards(roles, rngs, sensors, failsafe_timeout_s, imu_faults, gps_events)
        self.pins = self.table.pins
        self.vessels, self.outputs, self.origin, self.radio = vessels, outputs, origin, radio
        self.due_t = np.zeros(len(roles))  # each board's next fix, timer or motor step
        self.sticks = np.flatnonzero(np.asarray(roles) == ROLE_RR)  # the boards with a stick

    def exchange(self, t: float, net: SimNetwork, controller: Controller, world: World,
                 command: np.ndarray) -> None:
        self.table.refill()
        _exchange(t, net.tables, self.radio.tables, self.table.tables, controller.tables,
                  controller.autopilot.tables, self.vessels, self.sticks, self.outputs,
                  world.motion, world.prop.ir_pulses, self.origin.plane, self.due_t, command)

    def take_events(self) -> list[tuple[float, str, int, dict]]:
        return self.table.take_events()

    def readings(self, origin: Origin) -> np.ndarray:
        i = self.table.i
        imu = np.where(self.table.compass[:, CompassState.HEADING_DEG] >= 0,
                       i[BoardInt.IMU_DEG], np.nan)
        return _readings(origin, np.where(i[BoardInt.ROLE] == ROLE_RR, imu, np.nan),
                         i[BoardInt.COURSE_DEG], i[BoardInt.LAT_E7], i[BoardInt.LON_E7])

    def close(self) -> None:
        pass


# -- the firmware -----------------------------------------------------------------------------
ANSWER_WINDOW_S = 0.1  # far longer than the AVR takes to answer (UART frame + a loop pass)


class FirmwareBoards:
    """The real firmware: a process per board, driven through
    fleet.networked.firmware.FirmwareBoard."""

    def __init__(self, kind: str, roles: list[str], *, vessels: np.ndarray, outputs: np.ndarray,
                 rngs: list[np.random.Generator], sensors: SensorSettings,
                 failsafe_timeout_s: float, origin: Origin, radio,
                 imu_faults: dict[int, list[tuple[int, float, float]]] | None = None,
                 gps_events: dict[int, list[GpsEvent]] | None = None, calibrations=None):
        """calibrations(imu): the boards' constants by board, fitted on the boards' sticks
        (a vessels.imu.Imu of them all, as the model's boards have); none: uncalibrated."""
        self.vessels, self.outputs, self.origin, self.radio = vessels, outputs, origin, radio
        self.boards: list[FirmwareBoard] = []
        events = gps_events or {}
        gps = [Sensors([rng], sensors, {0: events.get(k, [])}) for k, rng in enumerate(rngs)]
        imu = Imu(list(rngs), sensors.imu, sensors.field_ned_nt, imu_faults)
        cals = calibrations(imu) if calibrations is not None else {}
        try:
            for k, role in enumerate(roles):
                sensed = BoardSensors(gps[k], imu, k, stick=role == "rr")
                self.boards.append(FirmwareBoard(kind, role, sensed, failsafe_timeout_s,
                                                 cals.get(k)))
        except BaseException:
            self.close()
            raise
        self.pins = BoardPin.zeros(len(roles), dtype=np.int64)
        self.due_t = np.zeros(len(roles))
        # An AVR board handed a datagram steps every world step until it answers (or for
        # ANSWER_WINDOW_S), and answers its last sender.
        self.awaiting_until = np.full(len(roles), -np.inf)
        self.asker = np.zeros(len(roles), dtype=np.int64)
        self.events: list[tuple[float, str, int, dict]] = []

    def exchange(self, t: float, net: SimNetwork, controller: Controller, world: World,
                 command: np.ndarray) -> None:
        self._deliver(t, net, controller.tables, world.prop.ir_pulses)
        self._step(t, net, world.motion, world.prop.ir_pulses)
        controller_tick(controller.tables, controller.autopilot.tables, net.tables,
                        self.radio.tables, t)
        wire(self.pins, self.outputs, command)

    def _deliver(self, t: float, net: SimNetwork, controller_tables,
                 ir_pulses: np.ndarray) -> None:
        """Each datagram due, at its delivery time; what a board answers goes back at once
        (the SITL), or from the step in which the board has run far enough to (the AVR)."""
        tables = net.tables
        while (slot := net_pop(tables, t)) >= 0:
            src, dst, n = tables.q_int[slot, QueueInt.SRC:].tolist()
            at = float(tables.q_time[slot, QueueTime.DELIVER_T])
            payload = tables.q_payload[slot]
            if dst == 0:
                controller_receive(controller_tables, at, src, payload, n)
                net_release(tables, slot)
                continue
            k = dst - 1
            answers = self.boards[k].handle(at, payload[:n].tobytes(),
                                            int(ir_pulses[self.vessels[k]]))
            net_release(tables, slot)
            self._read_pins(k)
            self.asker[k] = src
            self._send(net, at, k, answers)
            if not answers and not self.boards[k].answers_at_once:
                self.awaiting_until[k] = at + ANSWER_WINDOW_S
            self.due_t[k] = self.boards[k].next_due_t()

    def _send(self, net: SimNetwork, t: float, k: int, answers: list[bytes]) -> None:
        for a in answers:
            net_send(net.tables, self.radio.tables, t, k + 1, int(self.asker[k]),
                     np.frombuffer(a, dtype=np.uint8), len(a))

    def _step(self, t: float, net: SimNetwork, motion, ir_pulses: np.ndarray) -> None:
        eta, world_vel = motion.eta, motion.world_vel
        truth = np.zeros(len(Truth))
        due = np.flatnonzero((self.due_t <= t + 1e-9) | (self.awaiting_until >= t))
        idx = self.vessels[due]
        lat, lon = self.origin.to_geodetic(eta[idx, 0], eta[idx, 1])
        cog = np.arctan2(world_vel[idx, 1], world_vel[idx, 0])
        sog = np.hypot(world_vel[idx, 0], world_vel[idx, 1])
        for j, (k, i) in enumerate(zip(due.tolist(), idx.tolist(), strict=True)):
            b = self.boards[k]
            imu_truth(eta, motion.nu, motion.nu_dot, motion.vert, motion.heave_acc, i, truth)
            answers = b.step(t, float(lat[j]), float(lon[j]), float(sog[j]), float(cog[j]),
                             truth, int(ir_pulses[i]))
            self._read_pins(k)
            self._send(net, t, k, answers)
            if answers:
                self.awaiting_until[k] = -np.inf
            self.due_t[k] = b.next_due_t()
            self.events += [(et, kind, k, f) for et, kind, f in b.events]
            b.events.clear()

    def _read_pins(self, k: int) -> None:
        self.pins[:, k] = [self.boards[k].pins[p.name.lower()] for p in BoardPin]

    def take_events(self) -> list[tuple[float, str, int, dict]]:
        out, self.events = self.events, []
        return out

    def readings(self, origin: Origin) -> np.ndarray:
        """The SITL's outputs say its heading; the AVR's pins do not (NaN). The fixes are
        the ones the firmware was sent."""
        imu = [float(b.out.get("heading_deg", -1)) for b in self.boards]
        fixes = [b.sensors.fix for b in self.boards]
        return _readings(origin, np.array([h if h >= 0 else np.nan for h in imu]),
                         np.array([f.heading_deg for f in fixes]),  # the GPS course
                         np.array([f.lat_e7 for f in fixes]), np.array([f.lon_e7 for f in fixes]))

    def close(self) -> None:
        for b in self.boards:
            b.close()
