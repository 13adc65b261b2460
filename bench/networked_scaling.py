"""Networked throughput: N ego-boat / Rescuerunner pairs, every Rescuerunner steered over its
own Wi-Fi link by the controller (boards, radio, network, controller), with recording.

    python bench/networked_scaling.py [--pairs 1,10,100,1000] [--steps K]

Each N runs in its own process and prints one JSON line as bench/world_scaling.py does:
vessels, pairs, steps, vessel_steps_per_s, realtime_factor, peak_rss_mb, wall_s, startup_s.
Target (issue 3): at least 20x real time at 1000 pairs on this machine.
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
    {"id": "eb", "type": "egoboat", "start": {"speed_mps": 4},
     "route": {"waypoints": [[150, 0], [150, 150], [0, 150], [0, 0]] * 20},
     "autopilot": {"r_a_m": 15, "v_max_mps": 5, "v_min_mps": 3, "sigma_rad": 1.5}},
    {"id": "rr", "type": "rescuerunner", "control_loop": "networked", "start": {"x": -25},
     "follow": {"leader": "eb", "distance_m": 25, "angle_deg": 180},
     "autopilot": {"r_a_m": 10, "v_max_mps": 10}},
]


def scenario_text(pairs: int, steps: int) -> str:
    return yaml.safe_dump({
        "name": f"netbench-{pairs}", "duration": steps * 0.02, "dt": 0.02,
        "outputs": {"track_interval_s": 1.0, "plots": False},
        "groups": [{"count": pairs, "id_prefix": "p", "spacing_m": 400, "columns": 50,
                    "vessels": PAIR}],
    })


def measure(pairs: int, steps: int) -> dict:
    from fleet.apps.run import Run
    from fleet.config.scenario import parse_scenario

    start = time.perf_counter()
    Run(parse_scenario(scenario_text(1, 10)), None).execute(0.2)  # load the kernels
    startup = time.perf_counter() - start
    sc = parse_scenario(scenario_text(pairs, steps))
    run = Run(sc, None)
    start = time.perf_counter()
    result = run.execute(sc.duration)
    wall = time.perf_counter() - start
    assert result.status == "completed", result.error
    return {"vessels": run.world.n, "pairs": pairs, "steps": result.steps,
            "vessel_steps_per_s": round(run.world.n * result.steps / wall),
            "realtime_factor": round(result.steps * sc.dt / wall, 2),
            "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
            "wall_s": round(wall, 2), "startup_s": round(startup, 2)}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pairs", default="1,10,100,1000")
    p.add_argument("--steps", type=int, default=1500, help="steps per run (30 s at dt 0.02)")
    p.add_argument("--one", type=int, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(measure(args.one, args.steps)))
        return 0
    for n in (int(x) for x in args.pairs.split(",")):
        out = subprocess.run([sys.executable, __file__, "--one", str(n), "--steps",
                              str(args.steps)], capture_output=True, text=True, check=True)
        print(out.stdout.strip(), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
