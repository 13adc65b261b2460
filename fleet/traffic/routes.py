"""The traffic's departures, drawn from its seed as Poisson streams per flow and written as
SUMO's route file (with a vehicle type and a route for each ghost of our vessels)."""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from fleet.config.sumo_net import read_net, route
from fleet.config.traffic import ShipClass, Traffic

SEED_STREAM = 0x5EA_7AFF  # the departures' random stream, apart from the world's others
GHOST_PREFIX = "fleet:"  # our vessels' ids in SUMO (traffic.see_fleet)
GHOST_ROUTE = "fleet_ghost"


def _vtype(name: str, c: ShipClass) -> str:
    return (f'    <vType id={quoteattr(name)} vClass="ship" guiShape="ship" '
            f'length="{c.length_m}" width="{c.beam_m}" maxSpeed="{c.speed_mps}" '
            f'speedDev="{c.speed_dev}" minGap="{c.min_gap_m}" accel="{c.accel_mps2}" '
            f'decel="{c.decel_mps2}" emergencyDecel="{2.0 * c.decel_mps2}" sigma="0"/>\n')


def write_routes(traffic: Traffic, seed: int, duration_s: float, path: Path,
                 ghosts: dict[str, tuple[float, float]]) -> int:
    """The flows' departures as a SUMO route file, sorted by time (SUMO's clock starts
    warmup_s before the run's), with a vehicle type (length, beam) for each ghost of ours
    (fleet.traffic.ships) and a route to insert them on; returns how many ships depart."""
    net = read_net(Path(traffic.net))
    departures = []
    for k, f in enumerate(traffic.flows):
        rng = np.random.default_rng((seed, SEED_STREAM, k))
        t = (f.begin_s if f.begin_s is not None else -traffic.warmup_s) + traffic.warmup_s
        end = (f.end_s if f.end_s is not None else duration_s) + traffic.warmup_s
        count = 0
        while True:
            t += rng.exponential(3600.0 / f.per_hour)
            if t >= end:
                break
            departures.append((round(t, 3), k, f"{f.ship_class}.{k}.{count}"))
            count += 1
    departures.sort()
    used = sorted({f.ship_class for f in traffic.flows})
    with path.open("w", encoding="utf-8") as out:
        out.write('<?xml version="1.0" encoding="UTF-8"?>\n<!-- fleet: the traffic\'s '
                  f'departures for seed {seed} (SUMO time) -->\n<routes>\n')
        for name in used:
            out.write(_vtype(name, traffic.classes[name]))
        for name, (length, beam) in ghosts.items():
            out.write(f'    <vType id={quoteattr(GHOST_PREFIX + name)} vClass="ship" '
                      f'length="{length}" width="{beam}" minGap="1"/>\n')
        out.write(f'    <route id="{GHOST_ROUTE}" edges="{min(net.ship_edges)}"/>\n')
        for k, f in enumerate(traffic.flows):
            edges = " ".join(route(net, f.from_edge, f.to_edge))
            out.write(f'    <route id="flow{k}" edges="{edges}"/>\n')
        for t, k, vid in departures:
            out.write(f'    <vehicle id="{vid}" type="{traffic.flows[k].ship_class}" '
                      f'route="flow{k}" depart="{t:.3f}" departLane="best" '
                      'departSpeed="max"/>\n')
        out.write("</routes>\n")
    return len(departures)
