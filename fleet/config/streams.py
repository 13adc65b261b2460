"""The run's deterministic random streams, spawned from its seed."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Streams(NamedTuple):
    """One stream per part of the run that draws: a child's draws do not depend on how many
    are spawned, so a stream added at the end changes no other."""

    boards: np.random.SeedSequence  # each board's GPS and IMU stick (fleet.networked)
    links: np.random.SeedSequence  # the radio links (links.radio)
    sensed: np.random.SeedSequence  # the sensed ideal-loop vessels (fleet.sensors.sensed)
    marine: np.random.SeedSequence  # the marine instruments (fleet.marine.instruments)


def run_streams(seed: int) -> Streams:
    return Streams(*np.random.SeedSequence(seed).spawn(len(Streams._fields)))
