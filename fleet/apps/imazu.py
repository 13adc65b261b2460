"""`fleet colregs`: Imazu's 22 encounter cases (Imazu 1987, as Sawada et al. 2021 detail
them), each run on the world with the own vessel's COLREGs helm on and off, judged as every
run judges its encounters (fleet.traffic.judge).

The own vessel heads 000; one to three target vessels (cases 1-4 one, 5-11 two, 12-22 three)
hold their courses and speeds (their helms are off, as Imazu's targets do not act), and every
vessel would be at the meeting point after MEETING_S if nobody acted. The targets are of the
own vessel's type at its speed; the one that is overtaken (cases 3, 7, 15, 17, 20, 22) makes
half of it. Cases 5 and 8, and 15 and 22, have the same geometry in the published
implementation read (MarWaltz/TUD_RL, MMG_Imazu.py); they are kept as published.

A case passes when the own vessel comes no nearer any target than the near-miss range and
every encounter judged of it passes. Writes DIR/colregs.json, DIR/colregs.md (the table
docs/traffic.md shows), DIR/case_NN.png (the tracks, helm off and on) and every run's folder
under DIR/runs/.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from fleet.apps.run import Run
from fleet.config.scenario import Scenario

# Each case: the targets' (heading deg, overtaken: half speed)
CASES: dict[int, tuple[tuple[float, bool], ...]] = {
    1: ((180, False),),
    2: ((270, False),),
    3: ((0, True),),
    4: ((45, False),),
    5: ((180, False), (270, False)),
    6: ((350, False), (315, False)),
    7: ((0, True), (315, False)),
    8: ((180, False), (270, False)),
    9: ((330, False), (270, False)),
    10: ((270, False), (15, False)),
    11: ((90, False), (330, False)),
    12: ((180, False), (315, False), (350, False)),
    13: ((180, False), (10, False), (45, False)),
    14: ((350, False), (315, False), (270, False)),
    15: ((0, True), (315, False), (270, False)),
    16: ((45, False), (90, False), (270, False)),
    17: ((0, True), (10, False), (315, False)),
    18: ((225, False), (345, False), (330, False)),
    19: ((15, False), (345, False), (225, False)),
    20: ((0, True), (345, False), (270, False)),
    21: ((345, False), (15, False), (270, False)),
    22: ((0, True), (315, False), (270, False)),
}
MEETING_S = 60.0  # s from the start to the meeting point, for every vessel
SPEED_MPS = 5.0
OVERTAKEN_SHARE = 0.5
OWN_ID = "own"
DT = 0.02
TARGET_GROUP = {"contact_group": "targets"}  # Imazu's targets do not meet each other
TRACK_INTERVAL_S = 0.1  # the minimum distance is taken from the tracks


def _leg(heading_deg: float, speed: float) -> tuple[list[float], list[float]]:
    """Start and end of a vessel's straight leg through the meeting point (0, 0)."""
    h = math.radians(heading_deg)
    d = speed * MEETING_S
    return ([-d * math.cos(h), -d * math.sin(h)], [d * math.cos(h), d * math.sin(h)])


def _vessel(vid: str, vtype: str, heading_deg: float, speed: float, avoid: bool) -> dict:
    start, end = _leg(heading_deg, speed)
    return {"id": vid, "type": vtype, **({} if vid == OWN_ID else TARGET_GROUP),
            "start": {"x": start[0], "y": start[1], "heading_deg": heading_deg,
                      "speed_mps": speed, "engine_running": True},
            "route": {"waypoints": [end]},
            "autopilot": {"v_max_mps": speed, "v_min_mps": min(speed, 2.1), "r_a_m": 10.0,
                          "missed_factor_k": None, "avoidance": {"enabled": avoid}}}


def case_name(case: int, avoidance: bool) -> str:
    return f"imazu{case:02d}_{'on' if avoidance else 'off'}"


def case_scenario(case: int, vessel_type: str, avoidance: bool, seed: int = 1) -> Scenario:
    """Imazu case `case` with the own vessel of vessel_type, its COLREGs helm on or off."""
    vessels = [_vessel(OWN_ID, vessel_type, 0.0, SPEED_MPS, avoidance)]
    for k, (heading, overtaken) in enumerate(CASES[case], start=1):
        speed = SPEED_MPS * (OVERTAKEN_SHARE if overtaken else 1.0)
        vessels.append(_vessel(f"target{k}", vessel_type, heading, speed, False))
    return Scenario.model_validate({
        "name": case_name(case, avoidance),
        "description": f"Imazu case {case}, {len(CASES[case])} target(s), avoidance "
                       f"{'on' if avoidance else 'off'}",
        "seed": seed, "duration": 2.0 * MEETING_S + 20.0, "dt": DT,
        "origin": {"lat": 57.6742, "lon": 11.8385}, "vessels": vessels,
        "outputs": {"plots": False, "track_interval_s": TRACK_INTERVAL_S},
    })


def _tracks(path: Path) -> dict[str, np.ndarray]:
    """Each vessel's (samples, 3) t, north, east from a run's tracks.parquet."""
    with path.open("rb") as f:
        table = pq.read_table(f, columns=["vessel", "t", "x", "y"]).to_pydict()
    vessel = np.array(table["vessel"])
    txy = np.column_stack([table["t"], table["x"], table["y"]])
    return {v: txy[vessel == v] for v in dict.fromkeys(table["vessel"])}


def run_case(case: int, vessel_type: str, avoidance: bool, runs: Path) -> dict:
    """One case run into runs/NAME: the own vessel's distances, encounters and verdict."""
    sc = case_scenario(case, vessel_type, avoidance)
    folder = runs / sc.name
    result = Run(sc, folder).execute(sc.duration)
    tracks = _tracks(folder / "tracks.parquet")
    own = tracks[OWN_ID]
    with (folder / "events.jsonl").open(encoding="utf-8") as f:
        judged = [e for line in f if (e := json.loads(line))["type"] == "colregs"
                  and e["vessel"] == OWN_ID]
    targets = []
    for k in range(1, len(CASES[case]) + 1):
        tid = f"target{k}"
        gap = np.hypot(*(tracks[tid][:, 1:] - own[:, 1:]).T)
        mine = [e for e in judged if e["other"] == tid]
        targets.append({
            "id": tid, "heading_deg": CASES[case][k - 1][0],
            "min_distance_m": round(float(gap.min()), 2),
            "encounters": [{key: e[key] for key in ("situation", "rule", "cpa_m", "safety",
                                                    "score", "passed")} for e in mine]})
    near_miss = sc.encounters.near_miss_m
    passed = (result.status == "completed"
              and all(t["min_distance_m"] > near_miss for t in targets)
              and all(e["passed"] for t in targets for e in t["encounters"]))
    return {"case": case, "avoidance": avoidance, "status": result.status,
            "min_distance_m": min(t["min_distance_m"] for t in targets),
            "targets": targets, "passed": passed}


def _cell(t: dict) -> tuple[str, str, str]:
    """A target's CPA, situation and score in the table (the least of its encounters)."""
    if not t["encounters"]:
        return "-", "not judged", "-"
    worst = min(t["encounters"], key=lambda e: e["score"])
    cpa_m = min(e["cpa_m"] for e in t["encounters"])
    extra = f" (+{len(t['encounters']) - 1})" if len(t["encounters"]) > 1 else ""
    return (f"{cpa_m:.1f}", f"{worst['situation'].replace('_', ' ')} ({worst['rule']}){extra}",
            f"{worst['score']:.2f}")


def markdown(results: list[dict], vessel_type: str) -> str:
    """The table docs/traffic.md shows: a row per case and helm setting."""
    lines = [f"Own vessel and targets: {vessel_type} at {SPEED_MPS:g} m/s (the overtaken one at "
             f"{OVERTAKEN_SHARE * SPEED_MPS:g} m/s), all at the meeting point after "
             f"{MEETING_S:g} s if nobody acts. Per target: its heading, the least distance "
             "(tracks, 0.1 s), the CPA, situation (rule) and rule score of its encounters "
             "(the worst; +N: N more encounters); `-`, not judged: the target never made a risk "
             "of collision, or its encounter was not past its closest approach when the run "
             "ended.", "",
             "| case | helm | min distance | target headings | CPA (m) | situations | scores "
             "| passed |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        cells = [_cell(t) for t in r["targets"]]
        headings = " / ".join(f"{t['heading_deg']:03.0f}" for t in r["targets"])
        lines.append(
            f"| {r['case']} | {'on' if r['avoidance'] else 'off'} | {r['min_distance_m']:.1f} m "
            f"| {headings} "
            f"| {' / '.join(c[0] for c in cells)} | {' / '.join(c[1] for c in cells)} "
            f"| {' / '.join(c[2] for c in cells)} | {'yes' if r['passed'] else 'no'} |")
    on = [r for r in results if r["avoidance"]]
    off = [r for r in results if not r["avoidance"]]
    lines += ["", f"Passed: {sum(r['passed'] for r in on)} of {len(on)} with the helm on, "
              f"{sum(r['passed'] for r in off)} of {len(off)} with it off."]
    return "\n".join(lines) + "\n"


def _picture(out: Path, case: int, runs: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5), sharex=True, sharey=True)
    for ax, avoidance in zip(axes, (False, True), strict=True):
        name = case_name(case, avoidance)
        for vid, txy in _tracks(runs / name / "tracks.parquet").items():
            line, = ax.plot(txy[:, 2], txy[:, 1], lw=1.4 if vid == OWN_ID else 1.0, label=vid)
            ax.plot(txy[0, 2], txy[0, 1], "^", color=line.get_color(), ms=5)
            marks = txy[::round(20.0 / TRACK_INTERVAL_S)]  # where each was every 20 s
            ax.plot(marks[:, 2], marks[:, 1], ".", color=line.get_color(), ms=5)
        ax.plot([0], [0], "k+", ms=10)
        ax.set_title(f"Imazu case {case}: helm {'on' if avoidance else 'off'}", fontsize=10)
        ax.set_xlabel("east [m]")
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("north [m]")
    axes[1].legend(fontsize=8, loc="lower right")
    path = out / f"case_{case:02d}.png"
    fig.suptitle("start ^, a dot every 20 s, + the meeting point", fontsize=8)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def run_colregs(out: Path, vessel_type: str = "rescuerunner",
                cases: list[int] | None = None) -> list[dict]:
    """Run the cases (all 22 by default) with the helm off and on; write the results, the
    table and the pictures into out."""
    out.mkdir(parents=True, exist_ok=True)
    runs = out / "runs"
    results = []
    for case in cases or list(CASES):
        results += [run_case(case, vessel_type, avoidance, runs) for avoidance in (False, True)]
        _picture(out, case, runs)
    (out / "colregs.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    (out / "colregs.md").write_text(markdown(results, vessel_type), encoding="utf-8")
    return results


DOC_BEGIN = "<!-- fleet colregs: begin (python -m fleet.apps.imazu docs/traffic.md) -->"
DOC_END = "<!-- fleet colregs: end -->"


if __name__ == "__main__":  # make docs: the table of docs/traffic.md
    import sys

    from fleet.outputs.tables_doc import regenerate

    regenerate(Path(sys.argv[1]), lambda tmp: markdown(run_colregs(tmp), "rescuerunner"),
               DOC_BEGIN, DOC_END)
