"""The plant as a stage of the world step (fleet.loop)."""

from __future__ import annotations

import numpy as np

from fleet.loop import Part
from fleet.sim.contact import Contact
from fleet.sim.world import World


class PlantStage(Part):
    """World.step(command): propulsion, hull dynamics, pose and hull contacts; the world's
    time moves on by dt."""

    name = "plant"

    def __init__(self, world: World, command: np.ndarray):
        self.world, self.command = world, command
        self.contacts: list[Contact] = []  # the last step's new hull contacts

    def step(self, t: float) -> None:
        self.contacts = self.world.step(self.command)
