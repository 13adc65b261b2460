"""A uniform grid of square cells over the vessels' positions, compiled: who is near whom in
time linear in the fleet, whatever its formation (hull contacts, encounters).

The cells are bucketed by a hash of their indices (a counting sort into a table twice the
fleet's size), so that the grid needs no bounds. A pair of vessels in neighbouring cells is
found once by testing each vessel's own cell and the four of HALF_NEIGHBOURS that follow it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

HALF_NEIGHBOURS = ((0, 0), (1, -1), (1, 0), (1, 1), (0, 1))


@njit(cache=True, inline="always")
def cell_key(cx, cy, mask):
    return ((cx * 73856093) ^ (cy * 19349663)) & mask


@njit(cache=True)
def buckets(eta, cell):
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
        start[cell_key(cx[i], cy[i], mask) + 1] += 1
    for k in range(size):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    bucket = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = cell_key(cx[i], cy[i], mask)
        bucket[fill[k]] = i
        fill[k] += 1
    return cx, cy, start, bucket, mask


@njit(cache=True)
def fastest(world_vel):
    """The largest speed (m/s) in world_vel: how fast any gap can close is twice it."""
    top = 0.0
    for i in range(world_vel.shape[0]):
        top = max(top, world_vel[i, 0] * world_vel[i, 0] + world_vel[i, 1] * world_vel[i, 1])
    return math.sqrt(top)
