"""Input a marine output drops, counted by reason."""

from __future__ import annotations

import math


class Drops:
    """Input dropped by a marine output, counted by reason; an event (`kind`, with the count
    since the last one and the last reason) at most once a second, so a flood of garbage
    cannot flood events.jsonl."""

    def __init__(self, emit, kind: str, vessel: int):
        self.emit, self.kind, self.vessel = emit, kind, vessel
        self.by_reason: dict[str, int] = {}
        self.reported_t, self.unreported = -math.inf, 0

    def count(self, t: float, reason: str) -> None:
        self.by_reason[reason] = self.by_reason.get(reason, 0) + 1
        self.unreported += 1
        if t - self.reported_t >= 1.0:
            self.emit(t, self.kind, self.vessel, count=self.unreported, reason=reason)
            self.reported_t, self.unreported = t, 0

    @property
    def total(self) -> int:
        return sum(self.by_reason.values())
