"""Encounter detection's cost against the fleet's size (fleet.traffic.encounters).

    python bench/encounter_scaling.py [--vessels 100,1000,10000] [--steps 500]

N vessels at 5 m/s on random courses, spread at a constant density (one per 100 m x 100 m,
so that each has about as many neighbours whatever N), stepped 0.02 s at a time; one JSON
line per N: the time of one Encounters.step, per vessel, and the pairs watched. The target
(issue 14): linear in the number of vessels (a grid, not every pair): the time per vessel
stays flat as N grows. An all-pairs range test of the same fleet is timed beside it.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from fleet.traffic.encounters import Encounters

DT = 0.02
SPACING_M = 100.0


def fleet(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    side = SPACING_M * math.sqrt(n)
    eta = np.zeros((n, 3))
    eta[:, :2] = rng.uniform(0.0, side, (n, 2))
    eta[:, 2] = rng.uniform(-math.pi, math.pi, n)
    vel = 5.0 * np.column_stack((np.cos(eta[:, 2]), np.sin(eta[:, 2])))
    return eta, vel


def all_pairs_s(eta: np.ndarray, watch: float) -> float:
    """One all-pairs test (numpy, n^2 ranges), seconds."""
    t0 = time.perf_counter()
    d = np.hypot(eta[:, None, 0] - eta[None, :, 0], eta[:, None, 1] - eta[None, :, 1])
    int(np.count_nonzero(d <= watch))
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vessels", default="100,1000,10000")
    ap.add_argument("--steps", type=int, default=500)
    a = ap.parse_args()
    Encounters(10, 20.0, 6.0, 3.0, 1.0, DT).step(0.0, *fleet(10))  # the kernels loaded
    for n in (int(v) for v in a.vessels.split(",")):
        eta, vel = fleet(n)
        enc = Encounters(n, 20.0, 6.0, 3.0, 1.0, DT)
        enc.step(0.0, eta, vel)  # compiled before the clock starts
        watched = 0
        t0 = time.perf_counter()
        for k in range(1, a.steps + 1):
            eta[:, :2] += vel * DT
            enc.step(k * DT, eta, vel)
            watched += enc.keys.size
        step_s = (time.perf_counter() - t0) / a.steps
        line = {"vessels": n, "step_us": round(step_s * 1e6, 1),
                "us_per_vessel": round(step_s * 1e6 / n, 3),
                "pairs_watched": round(watched / a.steps, 1),
                "reported": int(enc.counts.sum() // 2)}
        if n <= 1000:
            line["all_pairs_step_us"] = round(all_pairs_s(eta, 30.0) * 1e6, 1)
        print(json.dumps(line), flush=True)


if __name__ == "__main__":
    main()
