"""Traffic with the rules of the road: SHIPS vessels crossing a square of sea on straight
routes (ego boats, class A AIS, no helm) and OURS Rescuerunners (class B) crossing it with
the COLREGs helm on; every vessel's AIS encoded (as ais.nmea would have it), the encounters
detected and every encounter judged.

    python bench/colregs_scaling.py [--ships 500] [--ours 100] [--seconds 300] [--side-m 4000]

Prints one JSON line: vessels, helm vessels, realtime_factor, wall_s, startup_s (loading or
compiling the kernels, outside the timing), peak_rss_mb, and what happened: AIS messages,
avoidance starts, encounters judged and passed, near misses and collisions.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from collections.abc import Callable

import numpy as np

SPEED_MPS = 5.0


def scenario(ships: int, ours: int, seconds: float, side_m: float, seed: int = 1) -> dict:
    """Every vessel from a random point on the square's edge to a random point on another."""
    rng = np.random.default_rng(seed)

    def edge_point() -> tuple[float, float]:
        s, along = rng.integers(4), rng.uniform(0.0, side_m)
        return [(0.0, along), (side_m, along), (along, 0.0), (along, side_m)][s]

    vessels = []
    for k in range(ships + ours):
        (x0, y0), (x1, y1) = edge_point(), edge_point()
        while np.hypot(x1 - x0, y1 - y0) < side_m / 2:
            (x1, y1) = edge_point()
        mine = k >= ships
        vessels.append({
            "id": f"{'rr' if mine else 'ship'}{k:04d}",
            "type": "rescuerunner" if mine else "egoboat",
            "start": {"x": x0, "y": y0, "speed_mps": SPEED_MPS, "engine_running": True,
                      "heading_deg": float(np.degrees(np.arctan2(y1 - y0, x1 - x0)))},
            "route": {"waypoints": [[x1, y1]]},
            "autopilot": {"v_max_mps": SPEED_MPS, "missed_factor_k": None,
                          "avoidance": {"enabled": mine}}})
    return {"name": "colregs-bench", "duration": seconds, "dt": 0.02, "vessels": vessels,
            "outputs": {"plots": False, "track_interval_s": 1.0}}


def avoidance_starts(run) -> Callable[[], int]:
    """How many times a helm of the run has begun to give way, so far (its avoidance events
    counted as the run logs them)."""
    starts = 0

    def count(t, kind, vessel, fields):
        nonlocal starts
        starts += kind == "avoidance" and fields["state"] == "start"

    run.events.watch(count)
    return lambda: starts


def timed(run, seconds: float) -> tuple[dict, float]:
    """The run's metrics after `seconds` of it, and the wall time that took (s); it must
    complete."""
    start = time.perf_counter()
    result = run.execute(seconds)
    wall = time.perf_counter() - start
    assert result.status == "completed", result.error
    return result.metrics, wall


def measure(ships: int, ours: int, seconds: float, side_m: float) -> dict:
    from fleet.apps.run import Run
    from fleet.config.scenario import Scenario

    start = time.perf_counter()
    Run(Scenario.model_validate(scenario(3, 2, 0.2, 500.0)), None).execute(0.2)
    startup = time.perf_counter() - start
    sc = Scenario.model_validate(scenario(ships, ours, seconds, side_m))
    run = Run(sc, None)
    run.ais_sinks.append(lambda sentence: None)  # encoded, as for ais.nmea, and dropped
    avoiding = avoidance_starts(run)
    m, wall = timed(run, sc.duration)
    per = m["vessels"].values()
    return {
        "vessels": run.world.n, "helm_vessels": ours, "seconds": seconds,
        "realtime_factor": round(seconds / wall, 1), "wall_s": round(wall, 2),
        "startup_s": round(startup, 2),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "ais_messages": m["ais_messages"], "avoidance_starts": avoiding(),
        "encounters_judged": sum(v["colregs_encounters"] for v in per) // 2,
        "judged_passed_ours": sum(v["colregs_passed"] for k, v in m["vessels"].items()
                                  if k.startswith("rr")),
        "judged_ours": sum(v["colregs_encounters"] for k, v in m["vessels"].items()
                           if k.startswith("rr")),
        "near_misses": sum(v["near_misses"] for v in per) // 2,
        "collisions": sum(v["collisions"] for v in per) // 2,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ships", type=int, default=500)
    p.add_argument("--ours", type=int, default=100)
    p.add_argument("--seconds", type=float, default=300.0)
    p.add_argument("--side-m", type=float, default=4000.0)
    a = p.parse_args()
    print(json.dumps(measure(a.ships, a.ours, a.seconds, a.side_m)), flush=True)


if __name__ == "__main__":
    main()
