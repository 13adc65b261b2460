"""One step of the world, as the block diagram of docs/architecture.md, in the order it runs.

    1. autopilot  the ideal loop (fleet.autopilot) on the true state (the sensed vessels' own
                  estimate of theirs, fleet.sensed): the leaders' breadcrumbs, then guidance
                  and control of every vessel it steers, into the command
    2. plant      World.step(command): propulsion, hull dynamics, pose and hull contacts
    3. exchange   at the world's new time: datagrams delivered, boards sense and time out,
                  the controller host polls and steers (NetworkedLoop.exchange)
    4. boards     what the networked vessels' boards drive into their columns of the command,
                  for the next step (fleet.boards.wire, at the exchange's end)

The command (a vessels.waterjet.Actuation table, one column per vessel) is the only thing
that crosses from the autopilot and the boards into the world. `external` marks the vessels
whose command comes from outside the world's autopilot (a board, a GCS's sticks): the
autopilot still judges their waypoints on the true state, but does not steer them.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from fleet.autopilot.autopilot import Autopilot, autopilot_step
from fleet.contact import Contact
from fleet.world import World, actuation


class StepOutcome(NamedTuple):
    """What one step reported: the autopilot's events (the first `dropped` of them made by
    the breadcrumbs at `t_start`, the others by the step ending at the world's time) and the
    new hull contacts."""

    t_start: float
    dropped: int
    events: int
    contacts: list[Contact]


class Loop:
    def __init__(self, world: World, autopilot: Autopilot, engine_on: np.ndarray,
                 networked=None, link_log=None, sensed=None):
        """networked: a fleet.networked.NetworkedLoop or None; link_log receives its radio
        records (fleet.record.LinkRecorder); sensed: a fleet.sensed.SensedState or None."""
        self.world, self.autopilot, self.networked, self.link_log = (world, autopilot,
                                                                     networked, link_log)
        self.sensed = sensed
        self.command = actuation(world.n, engine_on)
        self._autopilot_tables = autopilot.tables
        self.external = np.zeros(world.n, dtype=np.bool_)
        if networked is not None:
            self.external[networked.networked] = True
            networked.actuate(self.command)

    def step(self) -> StepOutcome:
        w, command = self.world, self.command
        t = w.t
        eta, nu = w.eta, w.nu
        if self.sensed is not None:
            self.sensed.update(t)
            eta, nu = self.sensed.eta, self.sensed.nu
        dropped, events = autopilot_step(*self._autopilot_tables, t, eta, nu, w.dt,
                                         command, self.external)
        contacts = w.step(command)
        if self.networked is not None:  # and what the boards drive, for the next step
            self.networked.exchange(w.t, self.command, self.link_log)
        return StepOutcome(t, dropped, events, contacts)

    def steer_from_outside(self, i: int, on: bool) -> None:
        """Vessel i's command comes from outside the autopilot (on) or back from it."""
        self.external[i] = on
