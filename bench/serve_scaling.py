"""fleet serve under load: N vessels (half ego boats on routes, half networked Rescuerunners
following them over the simulated Wi-Fi) served in real time, a GCS on the default streams.

    python bench/serve_scaling.py [--vessels 10,50,100] [--seconds 20]

Per N one JSON line: vessels, wall_s, realtime_factor (simulated over wall seconds), cpu_pct
of one core used by the fleet serve process, stream rates achieved over requested (the worst
vessel and message, and the median), and the round trip of PARAM_REQUEST_READ -> PARAM_VALUE
(mean and 95th percentile ms). Target (issue 5): 50 vessels in real time on one core with
every stream at its requested rate.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from serving import RawGcs, Served

from links.mavlink import DEFAULT_RATES_HZ

TICKS = os.sysconf("SC_CLK_TCK")
WARMUP_S = 5.0


def scenario(n: int) -> str:
    pairs = max(1, n // 2)
    lines = ["name: serve-bench", "duration: 36000", "vessels:"]
    for k in range(pairs):
        x = 1000 * (k // 10)
        y = 1000 * (k % 10)
        lines += [f"  - id: eb{k}", "    type: egoboat",
                  f"    start: {{x: {x}, y: {y}, speed_mps: 3}}",
                  f"    route: {{waypoints: [[{x + 200}, {y}], [{x + 200}, {y + 200}], "
                  f"[{x}, {y + 200}], [{x}, {y}]]}}",
                  "    autopilot: {r_a_m: 15, v_max_mps: 4, v_min_mps: 3, sigma_rad: 1.5}",
                  f"  - id: rr{k}", "    type: rescuerunner", "    control_loop: networked",
                  f"    start: {{x: {x - 25}, y: {y}}}",
                  f"    follow: {{leader: eb{k}, distance_m: 25, angle_deg: 180}}",
                  "    autopilot: {r_a_m: 15, v_max_mps: 10}"]
    return "\n".join(lines) + "\n"


def cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS  # utime + stime


def measure(n: int, seconds: float) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        served = Served(scenario(n), Path(tmp), n)
        gcs = RawGcs(served.gcs_port)
        try:
            gcs.find(n, 30)
            gcs.receive(WARMUP_S)
            gcs.sock.settimeout(0.01)
            counts: Counter = Counter()
            rtt_ms, asked = [], {}
            cpu0, wall0 = cpu_s(served.proc.pid), time.monotonic()
            next_ask = wall0
            while (now := time.monotonic()) - wall0 < seconds:
                if now >= next_ask:  # one request to every vessel per second
                    next_ask += 1.0
                    for sysid, addr in gcs.where.items():
                        gcs.send(gcs.mav.param_request_read_encode(sysid, 1, b"WP_RADIUS", -1),
                                 addr)
                        asked[sysid] = time.monotonic()
                try:
                    data = gcs.sock.recv(65536)
                except TimeoutError:
                    continue
                got_t = time.monotonic()
                for m in gcs.parser.parse_buffer(data) or []:
                    counts[(m.get_srcSystem(), m.get_msgId())] += 1
                    if m.get_type() == "PARAM_VALUE" and m.get_srcSystem() in asked:
                        rtt_ms.append(1000 * (got_t - asked.pop(m.get_srcSystem())))
            wall = time.monotonic() - wall0
            cpu = cpu_s(served.proc.pid) - cpu0
        finally:
            gcs.close()
            code, out = served.stop()
    ratios = []
    for msg_id, hz in DEFAULT_RATES_HZ.items():
        if hz <= 0 or msg_id == 109:  # RADIO_STATUS: only the networked half sends it
            continue
        for sysid in range(1, n + 1):
            ratios.append(counts[(sysid, msg_id)] / (hz * wall))
    realtime = float(re.search(r"\(([\d.]+)x real time\)", out).group(1))
    rtt_ms.sort()
    return {"vessels": n, "wall_s": round(wall, 1),
            "realtime_factor": realtime,
            "cpu_pct": round(100 * cpu / wall, 1),
            "stream_rate_worst": round(min(ratios), 3),
            "stream_rate_median": round(statistics.median(ratios), 3),
            "rtt_mean_ms": round(statistics.fmean(rtt_ms), 2) if rtt_ms else None,
            "rtt_p95_ms": round(rtt_ms[int(0.95 * (len(rtt_ms) - 1))], 2) if rtt_ms else None,
            "exit_code": code}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vessels", default="10,50,100")
    p.add_argument("--seconds", type=float, default=20.0)
    args = p.parse_args()
    for n in (int(x) for x in args.vessels.split(",")):
        print(json.dumps(measure(n, args.seconds)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
