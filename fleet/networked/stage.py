"""The networked vessels' exchange as a stage of the world step (fleet.loop)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from fleet.loop import Part
from fleet.networked.exchange import Networked
from fleet.outputs.record import LinkRecorder


class ExchangeStage(Part):
    """At the world's new time: datagrams delivered at their delivery times (boards answer,
    the controller host listens), boards with a fix, an IMU read or a timer due sense and
    time out, the controller polls and steers; what the boards drive goes into the command
    for the next step. Its events and radio records go out as it steps."""

    name = "exchange"

    def __init__(self, networked: Networked, command: np.ndarray, ids: list[str],
                 emit: Callable[..., None], link_log: LinkRecorder):
        self.networked, self.command, self.ids = networked, command, ids
        self.emit, self.link_log = emit, link_log
        networked.actuate(command)  # the boards drive their vessels from the first step

    def step(self, t: float) -> None:
        net = self.networked
        net.exchange(t, self.command, self.link_log)
        for et, kind, i, fields in net.events:
            self.emit(et, kind, self.ids[i], **fields)
        net.events.clear()

    def metrics(self) -> dict:
        net = self.networked
        return {"vessels": {self.ids[i]: entry for i, entry in net.sensor_metrics().items()},
                "links": net.link_metrics(), "datagrams_truncated": net.net.truncated}

    def close(self) -> None:
        try:
            self.networked.close()
        finally:
            self.link_log.close()
