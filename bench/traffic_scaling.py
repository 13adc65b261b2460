"""SUMO's ships and ours: the committed Gothenburg net busy with ferries, feeders and leisure
boats (flows scaled so that about SHIPS are under way once SUMO has warmed up), and OURS
Rescuerunners crossing the fairway back and forth with the COLREGs helm on; every vessel's
AIS encoded (as ais.nmea would have it), encounters detected and judged, the ships mirrored
as kinematic hulls.

    python bench/traffic_scaling.py [--ours 100] [--seconds 300] [--scale 1.0]

Prints one JSON line: vessels (ours, the ships' slots), ships (mean and peak under way while
timed), realtime_factor, wall_s, startup_s (the kernels, outside the timing), warmup_s (SUMO's
warm-up, outside the timing), peak_rss_mb, and what happened: AIS messages, encounters
judged, avoidance starts, near misses, contacts.
"""

from __future__ import annotations

import argparse
import json
import resource
import time
from pathlib import Path

import numpy as np
from colregs_scaling import avoidance_starts, timed  # beside this script

ROOT = Path(__file__).resolve().parent.parent
NET = ROOT / "scenarios" / "nets" / "gothenburg.net.xml"
# (class, from, to, per hour) at scale 1: about 500 ships under way after the warm-up
FLOWS = [
    ("leisure", "in_sea_vinga", "out_galtero_langedrag", 250),
    ("leisure", "in_langedrag_galtero", "out_vinga_sea", 250),
    ("leisure", "in_langedrag_alvsborg", "in_bridge_masthugget", 100),
    ("leisure", "out_masthugget_bridge", "out_alvsborg_langedrag", 100),
    ("cargo", "in_sea_vinga", "in_skandia_turn_skandia", 60),
    ("cargo", "out_skandia_skandia_turn", "out_vinga_sea", 60),
    ("ferry", "in_sea_vinga", "in_bridge_masthugget", 40),
    ("ferry", "out_masthugget_bridge", "out_vinga_sea", 40),
]
# the fairway's line (its nodes rivo, dana, skandia_turn) east and north of the origin, m
FAIRWAY_EN = ((-6467.0, -2291.0, -208.0), (-1134.0, 867.0, 1535.0))
WARMUP_S = 3000.0  # longer than the longest trip (a feeder from the sea to Skandia)
SLOTS = 700


def scenario(ours: int, seconds: float, scale: float, seed: int = 1) -> dict:
    """Our Rescuerunners in a row along the fairway from Rivö fjord to Skandia, each from
    600 m south of it to 600 m north and back."""
    vessels = []
    for k in range(ours):
        y = -6000.0 + 5500.0 * k / max(ours - 1, 1)
        x = float(np.interp(y, *FAIRWAY_EN)) - 600.0
        vessels.append({
            "id": f"rr{k:03d}", "type": "rescuerunner",
            "start": {"x": x, "y": y, "speed_mps": 5.0, "heading_deg": 0.0},
            "route": {"waypoints": [[x + 1200.0, y], [x, y + 50.0]]},
            "autopilot": {"v_max_mps": 5.0, "missed_factor_k": None,
                          "avoidance": {"enabled": True}}})
    return {"name": "traffic-bench", "seed": seed, "duration": seconds, "dt": 0.02,
            "vessels": vessels, "outputs": {"plots": False, "track_interval_s": 1.0},
            "traffic": {"net": str(NET), "warmup_s": WARMUP_S, "max_ships": SLOTS,
                        "flows": [{"class": c, "from": a, "to": b, "per_hour": r * scale}
                                  for c, a, b, r in FLOWS]}}


def measure(ours: int, seconds: float, scale: float) -> dict:
    from fleet.apps.run import Run
    from fleet.config.scenario import Scenario
    from fleet.loop import Callback

    start = time.perf_counter()
    Run(Scenario.model_validate({**scenario(2, 0.2, 1.0), "traffic": None}), None).execute(0.2)
    startup = time.perf_counter() - start
    sc = Scenario.model_validate(scenario(ours, seconds, scale))
    start = time.perf_counter()
    run = Run(sc, None)
    warmup = time.perf_counter() - start
    run.ais_sinks.append(lambda sentence: None)  # encoded, as for ais.nmea, and dropped
    under_way = []
    run.loop.add_after("traffic", Callback(lambda t: under_way.append(len(run.traffic.slot_of))))
    avoiding = avoidance_starts(run)
    m, wall = timed(run, sc.duration)
    per = m["vessels"].values()
    return {
        "vessels": run.world.n, "slots": SLOTS, "ships_mean": round(float(np.mean(under_way))),
        "ships_peak": m["traffic"]["ships_peak"], "seconds": seconds,
        "realtime_factor": round(seconds / wall, 1), "wall_s": round(wall, 2),
        "startup_s": round(startup, 2), "warmup_s": round(warmup, 2),
        "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
        "ais_messages": m["ais_messages"], "avoidance_starts": avoiding(),
        "judged_ours": sum(v["colregs_encounters"] for v in per),
        "judged_passed_ours": sum(v["colregs_passed"] for v in per),
        "near_misses_ours": sum(v["near_misses"] for v in per),
        "contacts_ours": sum(v["contacts"] for v in per),
        "unmirrored": m["traffic"]["traffic_unmirrored"],
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ours", type=int, default=100)
    p.add_argument("--seconds", type=float, default=300.0)
    p.add_argument("--scale", type=float, default=1.0, help="the flows' rates times this")
    a = p.parse_args()
    print(json.dumps(measure(a.ours, a.seconds, a.scale)), flush=True)


if __name__ == "__main__":
    main()
