"""The boats' Arduinos behind one seam, with two implementations that fleet.networked runs alike:

- `ModelBoards`: the Python model of the firmware (vessels.onboard), every board a column of
  one table; their datagrams, fixes and timers are handled in compiled code.
- `FirmwareBoards`: the real firmware, a process per board (fleet.firmware), on loopback
  UDP in lockstep with the world; their datagrams go to the processes one by one.

Either one, every world step: `deliver` hands every datagram due to the controller host or
to its board (answers are sent at once), `step` gives the boards with a fix or a timer due
their vessel's true pose, `actuate` writes what the boards drive into the world's actuator
command, and `take_events` gives what they reported (failsafes). Board k is network node
1 + k and rides on vessel `vessels[k]`; `outputs[k]` is the command column it drives, or -1
for a board that drives nothing (a polled leader's).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np
from numba import njit

from fleet.controller import controller_receive
from fleet.firmware import FirmwareBoard
from fleet.geo import Origin, ned_to_geodetic
from links.network import QueueInt, QueueTime, SimNetwork, net_pop, net_release, net_send
from vessels.onboard import (
    ENGINE_RUNNING,
    FAILSAFE_ACTIVE,
    BoardInt,
    Boards,
    SensorSettings,
    board_event,
    board_handle,
    board_handlebar_deg,
    board_next_due,
    board_step,
    board_throttle_pct,
)
from vessels.waterjet import Actuation, JetState


class BoardSet(Protocol):
    def deliver(self, t: float, net: SimNetwork, controller_tables) -> None: ...
    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray) -> None: ...
    def actuate(self, command: np.ndarray) -> None: ...
    def take_events(self) -> list[tuple[float, str, int, dict]]: ...  # (t, type, board, fields)
    def close(self) -> None: ...


# -- the model ------------------------------------------------------------------------------
@njit(cache=True)
def _deliver(t, net, radio, bt, ctl, due_t):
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
            m = board_handle(bt, k, at, qp[slot], n)
            due_t[k] = board_next_due(bt.f, bt.i, k)
            if m >= 0:
                net_send(net, radio, at, dst, src, bt.reply, m)
        net_release(net, slot)


@njit(cache=True)
def _step(t, bt, vessels, eta, world_vel, plane, due_t):
    """Every board with a fix or a timer due by t, on its vessel's true pose; failsafe
    events recorded in board order."""
    n = bt.i.shape[1]
    fired = np.full(n, np.nan)
    for k in range(n):
        if due_t[k] > t + 1e-9:
            continue
        i = vessels[k]
        lat, lon = ned_to_geodetic(plane, eta[i, 0], eta[i, 1])
        cog = math.atan2(world_vel[i, 1], world_vel[i, 0])
        sog = math.hypot(world_vel[i, 0], world_vel[i, 1])
        fired[k] = board_step(bt, k, t, lat, lon, sog, cog, eta[i, 2])
        due_t[k] = board_next_due(bt.f, bt.i, k)
    for k in range(n):
        if not math.isnan(fired[k]):
            board_event(bt, t, FAILSAFE_ACTIVE, k, fired[k])


@njit(cache=True)
def _actuate(bt, outputs, command):
    """What every board drives, into its vessel's column of the actuator command."""
    bf, bi = bt.f, bt.i
    for k in range(outputs.size):
        i = outputs[k]
        if i < 0:
            continue
        target = board_handlebar_deg(bf, bi, k)
        command[Actuation.HELM_RAD, i] = 0.0 if math.isnan(target) else math.radians(target)
        command[Actuation.MOTOR, i] = np.nan
        command[Actuation.THROTTLE_PCT, i] = board_throttle_pct(bi, k)
        command[Actuation.ENGINE, i] = 1.0 if bi[BoardInt.ENGINE, k] == ENGINE_RUNNING else 0.0


class ModelBoards:
    """The Python model: every board a column of one vessels.onboard.Boards table."""

    def __init__(self, roles: list[int], vessels: np.ndarray, outputs: np.ndarray,
                 rngs: list[np.random.Generator], sensors: SensorSettings,
                 failsafe_timeout_s: float, handlebar_max_deg: list[float],
                 handlebar_rate_deg_s: list[float], origin: Origin, radio):
        self.table = Boards(roles, rngs, sensors, failsafe_timeout_s, handlebar_max_deg,
                            handlebar_rate_deg_s)
        self.vessels, self.outputs, self.origin, self.radio = vessels, outputs, origin, radio
        self.due_t = np.zeros(len(roles))  # each board's next fix or timer

    def deliver(self, t: float, net: SimNetwork, controller_tables) -> None:
        self.table.refill()
        _deliver(t, net.tables, self.radio.tables, self.table.tables, controller_tables,
                 self.due_t)

    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray) -> None:
        _step(t, self.table.tables, self.vessels, eta, world_vel, self.origin.plane,
              self.due_t)

    def actuate(self, command: np.ndarray) -> None:
        _actuate(self.table.tables, self.outputs, command)

    def take_events(self) -> list[tuple[float, str, int, dict]]:
        return self.table.take_events()

    def close(self) -> None:
        pass


# -- the firmware -----------------------------------------------------------------------------
class FirmwareBoards:
    """The real firmware: a process per board, driven through fleet.firmware.FirmwareBoard."""

    def __init__(self, kind: str, roles: list[str], vessels: np.ndarray, outputs: np.ndarray,
                 rngs: list[np.random.Generator], sensors: SensorSettings,
                 failsafe_timeout_s: float, pulses, origin: Origin, radio):
        """pulses(i) gives vessel i's handlebar IR count (the world's motor model)."""
        self.vessels, self.outputs, self.origin, self.radio = vessels, outputs, origin, radio
        self.boards: list[FirmwareBoard] = []
        try:
            for role, i, rng in zip(roles, vessels.tolist(), rngs, strict=True):
                count = (lambda i=i: pulses(i)) if role == "rr" else None
                self.boards.append(FirmwareBoard(kind, role, rng, sensors, failsafe_timeout_s,
                                                 count))
        except BaseException:
            self.close()
            raise
        self.due_t = np.zeros(len(roles))
        self.events: list[tuple[float, str, int, dict]] = []

    def deliver(self, t: float, net: SimNetwork, controller_tables) -> None:
        """Each datagram due, at its delivery time: the processes answer at once."""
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
            reply = self.boards[k].handle(at, payload[:n].tobytes())
            net_release(tables, slot)
            self.due_t[k] = self.boards[k].next_due_t()
            if reply is not None:
                net_send(tables, self.radio.tables, at, dst, src,
                         np.frombuffer(reply, dtype=np.uint8), len(reply))

    def step(self, t: float, eta: np.ndarray, world_vel: np.ndarray) -> None:
        due = np.flatnonzero(self.due_t <= t + 1e-9)
        idx = self.vessels[due]
        lat, lon = self.origin.to_geodetic(eta[idx, 0], eta[idx, 1])
        cog = np.arctan2(world_vel[idx, 1], world_vel[idx, 0])
        sog = np.hypot(world_vel[idx, 0], world_vel[idx, 1])
        for j, (k, i) in enumerate(zip(due.tolist(), idx.tolist(), strict=True)):
            b = self.boards[k]
            b.step(t, float(lat[j]), float(lon[j]), float(sog[j]), float(cog[j]),
                   float(eta[i, 2]))
            self.due_t[k] = b.next_due_t()
            self.events += [(et, kind, k, f) for et, kind, f in b.events]
            b.events.clear()

    def actuate(self, command: np.ndarray) -> None:
        for k, b in enumerate(self.boards):
            i = self.outputs[k]
            if i < 0:
                continue
            target = b.handlebar_target_deg
            command[Actuation.HELM_RAD, i] = math.radians(target) if target is not None else 0.0
            command[Actuation.MOTOR, i] = b.motor_dir
            command[Actuation.THROTTLE_PCT, i] = b.throttle_pct
            command[Actuation.ENGINE, i] = float(b.engine_on)

    def take_events(self) -> list[tuple[float, str, int, dict]]:
        out, self.events = self.events, []
        return out

    def close(self) -> None:
        for b in self.boards:
            b.close()


def pulse_counter(prop_state: np.ndarray):
    """pulses(i): vessel i's handlebar IR count, read from the world's propulsion state."""
    return lambda i: float(prop_state[JetState.PULSE_COUNT, i])
