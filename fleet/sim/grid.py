"""Who is near whom, compiled, in time linear in the fleet whatever its formation (hull
contacts, encounters): a uniform grid of square cells as wide as the distance asked about
(a hair wider, CELL_SLACK, so that a pair whose range rounds to exactly that distance is never
two cells apart).

The cells are bucketed by a hash of their indices (a counting sort into a table twice the
fleet's size), so that the grid needs no bounds. A pair of vessels in neighbouring cells is
found once by testing each vessel's own cell and the four of HALF_NEIGHBOURS that follow it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

HALF_NEIGHBOURS = ((0, 0), (1, -1), (1, 0), (1, 1), (0, 1))
CELL_SLACK = 1e-9  # relative; far above the rounding of coordinates / cell out to 1e6 cells


@njit(cache=True, inline="always")
def _cell_key(cx, cy, mask):
    return ((cx * 73856093) ^ (cy * 19349663)) & mask


@njit(cache=True)
def _buckets(eta, cell):
    """(cx, cy, start, bucket, mask): each vessel's cell indices, and the vessels of hash key
    k as bucket[start[k]:start[k + 1]] (cells of side cell, metres)."""
    n = eta.shape[0]
    size = 1
    while size < 2 * n:
        size *= 2
    mask = size - 1
    cx, cy = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    start = np.zeros(size + 1, dtype=np.int64)
    for i in range(n):
        cx[i], cy[i] = math.floor(eta[i, 0] / cell), math.floor(eta[i, 1] / cell)
        start[_cell_key(cx[i], cy[i], mask) + 1] += 1
    for k in range(size):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    bucket = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = _cell_key(cx[i], cy[i], mask)
        bucket[fill[k]] = i
        fill[k] += 1
    return cx, cy, start, bucket, mask


@njit(cache=True)
def near_pairs(eta, within):
    """Keys i * n + j (i < j, sorted) of the pairs of vessels within `within` (m) of each
    other."""
    n = eta.shape[0]
    cx, cy, start, bucket, mask = _buckets(eta, within * (1.0 + CELL_SLACK))
    keys = np.empty(16, dtype=np.int64)
    count = 0
    for i in range(n):
        for dx, dy in HALF_NEIGHBOURS:
            ox, oy = cx[i] + dx, cy[i] + dy
            k = _cell_key(ox, oy, mask)
            for b in range(start[k], start[k + 1]):
                j = bucket[b]
                if cx[j] != ox or cy[j] != oy or (dx == 0 and dy == 0 and j <= i):
                    continue
                if math.hypot(eta[j, 0] - eta[i, 0], eta[j, 1] - eta[i, 1]) > within:
                    continue
                if count == keys.size:
                    keys = np.concatenate((keys, np.empty(keys.size, dtype=np.int64)))
                keys[count] = min(i, j) * n + max(i, j)
                count += 1
    return np.sort(keys[:count])


@njit(cache=True)
def fastest(world_vel):
    """The largest speed (m/s) in world_vel: how fast any gap can close is twice it."""
    top = 0.0
    for i in range(world_vel.shape[0]):
        top = max(top, world_vel[i, 0] * world_vel[i, 0] + world_vel[i, 1] * world_vel[i, 1])
    return math.sqrt(top)
