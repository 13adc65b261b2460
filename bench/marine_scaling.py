"""The marine network's cost: N vessels publishing every PGN (NMEA 2000, with its gateway) and
every sentence (NMEA 0183, each vessel on its own port), served in real time and run in batch.

    python bench/marine_scaling.py [--vessels 100] [--seconds 20] [--batch-seconds 120]

One JSON line per N: cpu_pct of one core used by `fleet serve` without and with the marine
network (the same fleet as bench/serve_scaling.py), the frames and sentences it sent a second,
and the batch path: `fleet run`'s wall time (the quickest of three, building the run included)
without and with the bus logged to can.log.
Targets (issue 15): the serve loop with it all under 30 % of a core at 100 vessels; the bus's
log under 20 % of a batch run's time.
"""

from __future__ import annotations

import argparse
import json
import math
import socket
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from serve_scaling import WARMUP_S, cpu_s, scenario
from serving import Served, free_tcp_base

from fleet.apps.run import Run
from fleet.config.scenario import parse_scenario


def marine(n: int, gateway_port: int, port: int) -> str:
    return (f"nmea2000: {{gateway: '127.0.0.1:{gateway_port}'}}\n"
            f"nmea0183: {{address: '127.0.0.1:{port}'}}\n")


def served_cpu(text: str, n: int, seconds: float) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        s = Served(text, Path(tmp), n)
        try:
            time.sleep(WARMUP_S)
            c0, w0 = cpu_s(s.proc.pid), time.monotonic()
            time.sleep(seconds)
            c1, w1 = cpu_s(s.proc.pid), time.monotonic()
        finally:
            s.stop()
        m = s.metrics()
        return 100.0 * (c1 - c0) / (w1 - w0), m


def batch_s(text: str, seconds: float, repeats: int = 3) -> float:
    """The quickest of a few runs (building the run included, as `fleet run` does it)."""
    sc = parse_scenario(text)
    best = math.inf
    with tempfile.TemporaryDirectory() as tmp:
        Run(sc, Path(tmp) / "warm").execute(2.0)  # compiled kernels loaded
        for k in range(repeats):
            t0 = time.perf_counter()
            Run(sc, Path(tmp) / f"run{k}").execute(seconds)
            best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vessels", default="100")
    ap.add_argument("--seconds", type=float, default=20.0, help="served, per measurement")
    ap.add_argument("--batch-seconds", type=float, default=120.0, help="simulated, per run")
    args = ap.parse_args()
    for n in [int(x) for x in args.vessels.split(",")]:
        base = scenario(n)
        port = free_tcp_base(n, step=1)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as g:
            g.bind(("127.0.0.1", 0))
            gateway = g.getsockname()[1]
            plain, _ = served_cpu(base, n, args.seconds)
            with_marine, m = served_cpu(base + marine(n, gateway, port), n, args.seconds)
        duration = m["duration_s"]
        no_log = batch_s(base, args.batch_seconds)
        logged = batch_s(base + "nmea2000: {log: true}\n", args.batch_seconds)
        print(json.dumps({
            "vessels": n, "serve_cpu_pct_without": round(plain, 1),
            "serve_cpu_pct_with_marine": round(with_marine, 1),
            "can_frames_per_s": round(m["nmea2000"]["frames_sent"] / duration),
            "nmea0183_sentences_per_s": round(m["nmea0183"]["sentences_sent"] / duration),
            "batch_s_without": round(no_log, 2), "batch_s_with_can_log": round(logged, 2),
            "batch_log_share_pct": round(100.0 * (logged - no_log) / logged, 1)}), flush=True)


if __name__ == "__main__":
    main()
