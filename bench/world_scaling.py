"""World throughput: leader-follower pairs with the full autopilot, contacts and recording.

    python bench/world_scaling.py [--vessels 1,2,10,100,1000,5000] [--steps K] [--long 10]
                                  [--sea]

Each N runs in its own process (so peak memory is its own) and prints one JSON line:
vessels, steps, vessel_steps_per_s, realtime_factor, peak_rss_mb, wall_s, and startup_s (the
one-off loading or compiling of the kernels, outside the timing). N = 1 is a single
Rescuerunner on a route; otherwise N/2 ego boats each with a Rescuerunner in follow-me.
With --long F, the largest N below 5000 is also run F times longer, between two short runs of
the same N, and the line for it adds slowdown_pct: throughput lost against the mean of the two
short runs (bracketing cancels the drift of a busy or warming machine, ~10 % over a minute here).
With --sea every vessel is 6-DOF in waves (H_s 1 m, T_p 5 s, 32 components) and a gusty wind
(8 m/s, 64 components), and each line says "sea": true.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time

import yaml

PAIR = [
    {"id": "eb", "type": "egoboat", "start": {"speed_mps": 5},
     "route": {"waypoints": [[150, 0], [150, 150], [0, 150], [0, 0]] * 20},
     "autopilot": {"r_a_m": 15, "v_max_mps": 5, "v_min_mps": 3, "sigma_rad": 1.5}},
    {"id": "rr", "type": "rescuerunner", "start": {"x": -25, "speed_mps": 5},
     "follow": {"leader": "eb", "distance_m": 25, "angle_deg": 180},
     "autopilot": {"r_a_m": 10, "v_max_mps": 10}},
]


SEA = {"waves": {"significant_height_m": 1.0, "peak_period_s": 5.0, "direction_deg": 200},
       "wind": {"speed_mps": 8.0, "direction_deg": 230}}


def scenario_text(n: int, steps: int, sea: bool = False) -> str:
    sc = {"name": f"bench-{n}", "duration": steps * 0.02, "dt": 0.02,
          "outputs": {"track_interval_s": 1.0, "plots": False}}
    pair = [{**v, "dynamics": "6dof"} for v in PAIR] if sea else PAIR
    if sea:
        sc["environment"] = SEA
    if n == 1:
        sc["vessels"] = [{**pair[0], "id": "rr", "type": "rescuerunner"}]
    else:
        sc["groups"] = [{"count": n // 2, "id_prefix": "p", "spacing_m": 400, "columns": 50,
                         "vessels": pair}]
    return yaml.safe_dump(sc)


def measure(n: int, steps: int, sea: bool) -> dict:
    from fleet.apps.run import Run
    from fleet.config.scenario import parse_scenario

    # Load (or compile) the compiled kernels once, outside the timing: a one-off per process.
    start = time.perf_counter()
    Run(parse_scenario(scenario_text(2, 10, sea)), None).execute(0.2)
    startup = time.perf_counter() - start
    sc = parse_scenario(scenario_text(n, steps, sea))
    run = Run(sc, None)  # tracks sampled, events and metrics kept, nothing written to disk
    start = time.perf_counter()
    result = run.execute(sc.duration)
    wall = time.perf_counter() - start
    assert result.status == "completed", result.error
    vessels = run.world.n
    return {
        "vessels": vessels,
        "steps": result.steps,
        "vessel_steps_per_s": round(vessels * result.steps / wall),
        "realtime_factor": round(result.steps * sc.dt / wall, 1),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "wall_s": round(wall, 2),
        "startup_s": round(startup, 2),
    } | ({"sea": True} if sea else {})


def _child(n: int, steps: int, sea: bool) -> dict:
    out = subprocess.run([sys.executable, __file__, "--one", str(n), "--steps", str(steps)]
                         + (["--sea"] if sea else []), capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vessels", default="1,2,10,100,1000,5000")
    p.add_argument("--steps", type=int, default=3000, help="steps per run (60 s at dt 0.02)")
    p.add_argument("--long", type=int, default=10, help="factor of the long run (0: none)")
    p.add_argument("--sea", action="store_true", help="6-DOF vessels in waves and wind")
    p.add_argument("--one", type=int, help=argparse.SUPPRESS)  # child process: one N
    args = p.parse_args()
    if args.one:
        print(json.dumps(measure(args.one, args.steps, args.sea)))
        return 0
    sizes = [int(x) for x in args.vessels.split(",")]
    for n in sizes:
        print(json.dumps(_child(n, args.steps, args.sea)), flush=True)
    if args.long:
        n = max([s for s in sizes if s < 5000] or sizes)
        short1, long, short2 = (_child(n, args.steps * f, args.sea) for f in (1, args.long, 1))
        base = (short1["vessel_steps_per_s"] + short2["vessel_steps_per_s"]) / 2
        long["slowdown_pct"] = round(100 * (1 - long["vessel_steps_per_s"] / base), 1)
        print(json.dumps(long), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
