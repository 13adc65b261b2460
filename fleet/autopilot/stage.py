"""The autopilot as a stage of the world step (fleet.loop)."""

from __future__ import annotations

import numpy as np

from fleet.autopilot.autopilot import Autopilot
from fleet.loop import Part
from fleet.sim.world import World, actuation


class AutopilotStage(Part):
    """The ideal loop on the state it sees (the true state; the sensed vessels' own
    estimate of theirs): the leaders' breadcrumbs, then guidance and control of every vessel
    it steers, into the command.

    It owns the command (a vessels.waterjet.Actuation table, one column per vessel: the only
    thing that crosses into the world) and `external`, the vessels whose command comes from
    outside it (a board, a GCS's sticks): it still judges their waypoints on the true state,
    but does not steer them."""

    name = "autopilot"

    def __init__(self, autopilot: Autopilot, world: World, engine_on: np.ndarray,
                 seen: tuple[np.ndarray, np.ndarray] | None = None):
        """seen: the pose and velocity arrays it steers on (None: the world's own)."""
        self.autopilot, self.world = autopilot, world
        self.command = actuation(world.n, engine_on)
        self.external = np.zeros(world.n, dtype=np.bool_)
        self.eta_seen, self.nu_seen = seen if seen is not None else (world.eta, world.nu)
        # what the last step reported: its start, and its events in the autopilot's buffer
        # (the first `dropped` made by the breadcrumbs at t_start, the rest as it ends)
        self.t_start, self.dropped, self.events = 0.0, 0, 0

    def step(self, t: float) -> None:
        self.t_start = t
        self.dropped, self.events = self.autopilot.step(t, self.eta_seen, self.nu_seen,
                                                        self.world.dt, self.command,
                                                        self.external)

    def steer_from_outside(self, i: int, on: bool) -> None:
        """Vessel i's command comes from outside the autopilot (on) or back from it."""
        self.external[i] = on
