"""Episodes: what a sensor is asked to do for a while (a GPS dropout, a stuck gyro), a few per
board, as a (boards, MAX_EPISODES, 5) table of rows (kind, from s, to s, a, b); kind -1 is an
empty slot, a and b are the kind's own figures (a GPS glitch's offset north and east)."""

from __future__ import annotations

import numpy as np

from links.compiled import leaf

MAX_EPISODES = 8  # per board
KIND, FROM, TO, A, B = range(5)


def episodes(n: int, given: dict[int, list[tuple]]) -> np.ndarray:
    """The table for n boards: given maps a board to its (kind, from, to[, a, b]) rows."""
    table = np.zeros((n, MAX_EPISODES, 5))
    table[:, :, KIND] = -1
    for k, rows in given.items():
        if len(rows) > MAX_EPISODES:
            raise ValueError(f"board {k}: {len(rows)} episodes, at most {MAX_EPISODES}")
        for j, row in enumerate(rows):
            table[k, j, :len(row)] = row
    return table


@leaf
def episode_at(table, k, t):
    """Board k's first episode going on at t (its slot), or -1."""
    for j in range(table.shape[1]):
        if table[k, j, KIND] >= 0 and table[k, j, FROM] <= t < table[k, j, TO]:
            return j
    return -1
