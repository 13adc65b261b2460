"""The thesis's communication-range test (6.2.2.2) on the link model alone, over many laps.

    python bench/radio_calibration.py [--laps 40] [--seed 1]

A Rescuerunner drives a 240 m x 140 m rectangle centred on the router (on the ego boat) at
5.35 m/s; the controller sends three commands a second (426 a lap), as the thesis's GUI sent
setNav, each answered (for the response time) as RR_getData is. Prints one JSON line: mean
one-way loss of the commands and its 5-95 % range over laps, loss inside and beyond 120 m,
mean and p99 response time (command + answer), mean loss-burst length, loss by 10 m range bin.
Field figures to compare: 3.5 % loss (426 sent, 411 received), none below ~120 m, mean response
time 6.41 ms (notes/link-model.md). The note calibrated with 100-byte frames; --command-bytes
36 gives those (36 + 64 bytes of headers), 13 is a real "setNav025/050".
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from links.radio import RANGE_BIN_M, LinkParams, RadioLinks, link_generators, range_bin_label

SPEED = 5.35
REPLY_BYTES = 60  # Longitude/Latitude/Speed/HeadingAngle/HeadingAngleIMU
RATE_HZ = 3.0
HALF = np.array([120.0, 70.0])  # half sides of the rectangle, m


def lap_positions(n: int) -> np.ndarray:
    """n points equally spaced in time along the rectangle, starting mid-side."""
    w, h = 2 * HALF
    s = np.arange(n) * SPEED / RATE_HZ % (2 * (w + h))
    corners = np.array([[HALF[0], 0], [HALF[0], HALF[1]], [-HALF[0], HALF[1]],
                        [-HALF[0], -HALF[1]], [HALF[0], -HALF[1]], [HALF[0], 0]])
    seg = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    edges = np.concatenate([[0], np.cumsum(seg)])
    k = np.searchsorted(edges, s, side="right") - 1
    frac = (s - edges[k]) / seg[k]
    return corners[k] + frac[:, None] * (corners[k + 1] - corners[k])


def run(laps: int, seed: int, command_bytes: int = 36, params: LinkParams | None = None) -> dict:
    per_lap = round(4 * HALF.sum() / SPEED * RATE_HZ)
    pos = lap_positions(per_lap)
    dist = np.linalg.norm(pos, axis=1)
    gens = link_generators(np.random.SeedSequence(seed), laps)
    radio = RadioLinks([params or LinkParams()] * laps, gens)  # lap k is link k
    lost = np.zeros((laps, per_lap), bool)
    rtt = np.full((laps, per_lap), np.nan)
    links = np.arange(laps)
    for j in range(per_lap):
        t = j / RATE_HZ
        cmd = radio.transmit(links, t, dist[j], SPEED, command_bytes)
        ans = radio.transmit(links, t + cmd.latency_s.mean(), dist[j], SPEED, REPLY_BYTES)
        lost[:, j] = ~cmd.delivered
        ok = cmd.delivered & ans.delivered
        rtt[ok, j] = (cmd.latency_s + ans.latency_s)[ok] * 1000
    loss_lap = lost.mean(axis=1) * 100
    which = (dist // RANGE_BIN_M).astype(int)
    by_range = {range_bin_label(b): round(float(lost[:, which == b].mean() * 100), 2)
                for b in range(which.max() + 1) if (which == b).any()}
    runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], lost.ravel(), [0]]))))[::2]
    return {
        "laps": laps, "packets_per_lap": per_lap,
        "loss_pct_mean": round(float(loss_lap.mean()), 2),
        "loss_pct_5_95": [round(float(x), 2) for x in np.percentile(loss_lap, [5, 95])],
        "loss_pct_inside_120m": round(float(lost[:, dist <= 120].mean() * 100), 2),
        "loss_pct_beyond_120m": round(float(lost[:, dist > 120].mean() * 100), 2),
        "rtt_ms_mean": round(float(np.nanmean(rtt)), 2),
        "rtt_ms_p99": round(float(np.nanpercentile(rtt, 99)), 2),
        "mean_burst_packets": round(float(runs.mean()), 2) if runs.size else 0.0,
        "loss_pct_by_range": by_range,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--laps", type=int, default=40)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--command-bytes", type=int, default=36, help="UDP payload of a command")
    args = p.parse_args()
    print(json.dumps(run(args.laps, args.seed, args.command_bytes)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
