"""The operator station under load: fleet serve with N vessels (bench/serve_scaling.py's fleet)
and --web, two pages on it: one that reads every frame, one that never reads.

    python bench/station_scaling.py [--vessels 200] [--seconds 20]

Per N one JSON line, without and with the station: the serve process's CPU (% of one core)
and real-time factor (counting the plots drawn at the end); with it, the states the reading
page got a second, the mean frame size, the simulated seconds its states spanned per wall
second, and the frames dropped for the page that does not read. Target (issue 16): 200
vessels at 5 states a second or more, the world in real time, a slow page costing frames and
not time.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from serve_scaling import cpu_s, scenario
from serving import Served, free_tcp_port
from websockets.sync.client import connect

WARMUP_S = 5.0


def measure(n: int, seconds: float, web: bool) -> dict:
    port = free_tcp_port()
    with tempfile.TemporaryDirectory() as tmp:
        served = Served(scenario(n), Path(tmp), n,
                        args=("--web", f"127.0.0.1:{port}") if web else ())
        out = {"vessels": n, "station": web}
        try:
            if web:
                url = f"ws://127.0.0.1:{port}/ws"
                with connect(url, max_size=None) as reader, connect(url, max_size=None):
                    time.sleep(WARMUP_S)
                    frames = []  # (arrival, simulated t, size)
                    cpu0, wall0 = cpu_s(served.proc.pid), time.monotonic()
                    while time.monotonic() - wall0 < seconds:
                        text = reader.recv(timeout=5)
                        if text.startswith('{"type": "state"'):
                            frames.append((time.monotonic(), json.loads(text)["t"], len(text)))
                    wall = time.monotonic() - wall0
                    cpu = cpu_s(served.proc.pid) - cpu0
                    # the second half: what queued up during the warm-up is read by then
                    late = [f for f in frames if f[0] >= wall0 + wall / 2]
                    span = late[-1][0] - late[0][0]
                    out |= {"states_per_s": round((len(late) - 1) / span, 2),
                            "frame_kb": round(sum(f[2] for f in late) / len(late) / 1024, 1),
                            # simulated seconds the page saw go by per wall second
                            "page_realtime_factor": round((late[-1][1] - late[0][1]) / span, 3)}
            else:
                time.sleep(WARMUP_S)
                cpu0, wall0 = cpu_s(served.proc.pid), time.monotonic()
                time.sleep(seconds)
                wall = time.monotonic() - wall0
                cpu = cpu_s(served.proc.pid) - cpu0
        finally:
            code, text = served.stop()
        out["cpu_pct"] = round(100 * cpu / wall, 1)
        out["realtime_factor"] = float(re.search(r"\(([\d.]+)x real time\)", text).group(1))
        if web:
            station = json.loads((Path(tmp) / "run" / "metrics.json").read_text())["station"]
            out["frames_dropped"] = station["frames_dropped"]
        out["exit_code"] = code
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--vessels", default="200")
    p.add_argument("--seconds", type=float, default=20.0)
    args = p.parse_args()
    for n in (int(x) for x in args.vessels.split(",")):
        for web in (False, True):
            print(json.dumps(measure(n, args.seconds, web)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
