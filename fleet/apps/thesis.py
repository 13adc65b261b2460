"""`fleet thesis`: the twelve simulation tests of thesis Table 6.1, a table and a report.

Runs scenarios/thesis/test01..12.yaml (with --set overrides applied to each), writes
DIR/table.csv, one track and one speed picture per test, and DIR/report.md setting the table
beside what the thesis found (section 6.1).
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

from fleet.apps.run import run_scenario
from fleet.apps.sweep import overridden
from fleet.config.scenario import load_scenario

THESIS_DIR = Path(__file__).resolve().parents[2] / "scenarios" / "thesis"
COLUMNS = ("test", "path", "v_max", "r_a", "waypoints", "reached", "missed",
           "max_cross_track_m", "mean_speed_mps")

# What section 6.1 reports per test: missed waypoints, in words where it gives no number.
THESIS_FINDINGS = {
    1: "misses one waypoint (WP 5) where the path turns quickly",
    2: "several waypoints missed; speed stays near v_max",
    3: "follows the path well",
    4: "misses four waypoints, then stabilises",
    5: "follows the path almost perfectly",
    6: "first run at v_max 10 without a missed waypoint",
    7: "follows the path; deep speed dips at the sharp turns",
    8: "the path becomes too sharp; loses the last waypoints",
    9: "follows the path in a satisfactory way",
    10: "reaches the first two, loses track, re-establishes at the seventh",
    11: "follows the path in a satisfactory way",
    12: "follows the first three, loses the path, re-establishes at the sixth",
}


@dataclass
class Row:
    test: int
    path: str
    v_max: float
    r_a: float
    waypoints: int
    reached: int
    missed: int
    max_cross_track_m: float
    mean_speed_mps: float


def thesis_scenarios() -> list[Path]:
    return sorted(THESIS_DIR.glob("test[0-9][0-9].yaml"))


def run_thesis(out_dir: Path, progress: bool = False,
               overrides: dict | None = None) -> list[Row]:
    """overrides: scenario path -> value, applied to every test (fleet thesis --set)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for path in thesis_scenarios():
        sc = load_scenario(path)
        if overrides:
            sc = overridden(path.read_text(encoding="utf-8"), overrides, str(path))
        test = int(re.search(r"(\d+)", path.stem).group(1))
        result = run_scenario(sc, out_dir / path.stem, progress=progress)
        m = result.metrics["vessels"]["rr"]
        ap = sc.vessels[0].autopilot
        rows.append(Row(test, "circular" if test <= 6 else "zigzag", ap.v_max_mps, ap.r_a_m,
                        m["waypoints_total"], m["waypoints_reached"], m["waypoints_missed"],
                        round(m["max_cross_track_m"], 2), round(m["mean_speed_mps"], 2)))
    with (out_dir / "table.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(COLUMNS)
        for r in rows:
            writer.writerow([getattr(r, c) for c in COLUMNS])
    (out_dir / "report.md").write_text(report(rows), encoding="utf-8")
    return rows


def _missed(rows: list[Row], **where) -> int:
    return sum(r.missed for r in rows if all(getattr(r, k) == v for k, v in where.items()))


def report(rows: list[Row]) -> str:
    lines = [
        "# Thesis Table 6.1, reproduced",
        "",
        "A Rescuerunner follows a predefined route (circular or zigzag) with v_min = 2.1 m/s.",
        "Each test folder holds the run (tracks, events, metrics, plots/tracks.png and",
        "plots/speed-rr.png, the counterparts of the thesis's Figs. 6.1-6.24).",
        "",
        "| test | path | v_max | r_a | waypoints | reached | missed | max XTE m | mean speed |"
        " thesis (section 6.1) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(f"| {r.test} | {r.path} | {r.v_max:g} | {r.r_a:g} | {r.waypoints} | "
                     f"{r.reached} | {r.missed} | {r.max_cross_track_m:.1f} | "
                     f"{r.mean_speed_mps:.2f} | {THESIS_FINDINGS.get(r.test, '')} |")
    slow, fast = _missed(rows, v_max=5.0), _missed(rows, v_max=10.0)
    by_ra = {ra: _missed(rows, r_a=ra) for ra in sorted({r.r_a for r in rows})}
    ra_misses = list(by_ra.values())
    circ, zig = _missed(rows, path="circular"), _missed(rows, path="zigzag")
    checks = [
        (fast > slow, f"more misses at v_max 10 ({fast}) than at v_max 5 ({slow})"),
        (all(a >= b for a, b in pairwise(ra_misses)),
         "misses fall as r_a grows: " + ", ".join(f"r_a {k:g}: {v}" for k, v in by_ra.items())),
        (circ < zig, f"the circular path is easier than the zigzag ({circ} vs {zig} misses)"),
    ]
    lines += ["", "## The thesis's findings, checked", ""]
    lines += [f"- {'agrees' if ok else 'DISAGREES'}: {text}" for ok, text in checks]
    lines += ["", "The thesis (7.1): the system follows the path when r_a and v_max suit each",
              "other; at high speed r_a must be set more generously.", ""]
    return "\n".join(lines)
