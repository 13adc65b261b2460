"""Pictures of a run, like the thesis's: the track with waypoints and their acceptance circles
(Fig. 6.1), with each vessel's start, missed waypoints and contacts marked; speed against time
with v_max and v_min (Fig. 6.2); headings and link quality; and a sweep's metrics against its
overrides."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq
from matplotlib.lines import Line2D

from fleet.config.scenario import Scenario, VesselConfig, route_ned
from links.radio import RANGE_BIN_M

MAX_TRACKS_DRAWN = 400  # beyond this the overview draws a sample of the fleet
# Metric and field names end in their unit (docs/outputs.md); the longest suffix first.
UNIT_SUFFIXES = (("_mps", "m/s"), ("_pct", "%"), ("_ms", "ms"), ("_deg", "deg"),
                 ("_hz", "Hz"), ("_m", "m"), ("_s", "s"))
MARKS = {  # what tracks.png marks, as its legend shows them
    "start": {"marker": "^", "color": "k", "ms": 6},
    "missed waypoint": {"marker": "x", "color": "r", "ms": 8, "mew": 2},
    "contact": {"marker": "*", "color": "m", "ms": 12},
}


def _tracks(out_dir: Path) -> dict[str, dict[str, np.ndarray]]:
    path = out_dir / "tracks.parquet"
    if not path.exists():
        return {}
    columns = ("t", "x", "y", "sog", "desired_speed", "psi", "heading_imu", "course_gps")
    table = pq.read_table(path, columns=["vessel", *columns])
    vessel = table.column("vessel").combine_chunks()
    codes = vessel.indices.to_numpy()
    names = vessel.dictionary.to_pylist()
    cols = {c: table.column(c).to_numpy() for c in columns}
    order = np.argsort(codes, kind="stable")
    bounds = np.searchsorted(codes[order], np.arange(len(names) + 1))
    return {names[k]: {c: v[order[bounds[k]:bounds[k + 1]]] for c, v in cols.items()}
            for k in range(len(names)) if bounds[k + 1] > bounds[k]}


def _events(out_dir: Path, kinds: set[str]) -> list[dict]:
    path = out_dir / "events.jsonl"
    if not path.exists():
        return []
    with path.open(encoding="utf-8") as f:
        return [e for line in f if (e := json.loads(line))["type"] in kinds]


def _where(tr: dict, t: float) -> tuple[float, float]:
    """(east, north) of a vessel at time t, between its track's samples."""
    return float(np.interp(t, tr["t"], tr["y"])), float(np.interp(t, tr["t"], tr["x"]))


def plot_track(ax, tr: dict, label: str, route: np.ndarray | None, r_a: float) -> None:
    # NED: north up (x), east right (y).
    line, = ax.plot(tr["y"], tr["x"], lw=1.2, label=label)
    ax.plot(tr["y"][0], tr["x"][0], ls="none", **MARKS["start"])
    if route is not None:
        ax.plot(route[:, 1], route[:, 0], "o--", ms=3, lw=0.6, color=line.get_color(), alpha=0.6)
        for k, (x, y) in enumerate(route):
            ax.add_patch(plt.Circle((y, x), r_a, fill=False, lw=0.6, color=line.get_color(),
                                    alpha=0.7))
            ax.annotate(str(k), (y, x), fontsize=6, ha="center", va="center")


SHIPS_MARGIN_M = 300.0  # the traffic's ships are drawn this far around our vessels' tracks


def plot_ships(ax, ships: dict[str, dict]) -> None:
    """The traffic's ships as thin grey tracks, bow marked, where our vessels were: the view
    stays on ours (a ship's route may be tens of kilometres long)."""
    if not ships:
        return
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    for tr in ships.values():
        ax.plot(tr["y"], tr["x"], lw=0.8, color="0.55", zorder=0)
        ax.plot(tr["y"][-1], tr["x"][-1], marker=(3, 0, -math.degrees(tr["psi"][-1])),
                color="0.4", ms=5, ls="none", zorder=0)
    ax.plot([], [], lw=0.8, color="0.55", label=f"traffic ({len(ships)} ships)")
    ax.set_xlim(x0 - SHIPS_MARGIN_M, x1 + SHIPS_MARGIN_M)
    ax.set_ylim(y0 - SHIPS_MARGIN_M, y1 + SHIPS_MARGIN_M)


def speed_limits(v: VesselConfig) -> tuple[float, float] | None:
    """The autopilot's (v_min, v_max) for a vessel it drives on a route or behind a leader;
    None for one it holds (a still router, an idle boat)."""
    if v.route is None and v.follow is None:
        return None
    return v.autopilot.v_min_mps, v.autopilot.v_max_mps


def plot_speed(ax, tr: dict, limits: tuple[float, float] | None, title: str) -> None:
    """limits: the autopilot's (v_min, v_max), for a vessel it drives (None: one it holds)."""
    ax.plot(tr["t"], tr["sog"], lw=1.0, label="speed over ground")
    if limits is not None:
        ax.plot(tr["t"], tr["desired_speed"], lw=0.8, ls=":", label="desired (Eq. 3.12)")
        ax.axhline(limits[1], color="r", lw=0.8, ls="--", label="v_max")
        ax.axhline(limits[0], color="g", lw=0.8, ls="--", label="v_min")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)


def plot_run(out_dir: Path, sc: Scenario) -> list[Path]:
    tracks = _tracks(out_dir)
    if not tracks:
        return []
    plots = out_dir / "plots"
    plots.mkdir(exist_ok=True)
    origin = sc.origin_frame()
    vessels = {v.id: v for v in sc.all_vessels()}
    written = []

    fig, ax = plt.subplots(figsize=(8, 8))
    ours = [vid for vid in tracks if vid in vessels]
    drawn = ours[:: max(1, len(ours) // MAX_TRACKS_DRAWN)]
    routes = {vid: route_ned(vessels[vid], origin) for vid in drawn}
    for vid in drawn:
        plot_track(ax, tracks[vid], vid, routes[vid], vessels[vid].autopilot.r_a_m)
    plot_ships(ax, {vid: tr for vid, tr in tracks.items() if vid not in vessels})
    marked = mark_events(ax, _events(out_dir, {"waypoint_missed", "contact"}), tracks, routes)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(f"{sc.name}: tracks, waypoints and acceptance circles", fontsize=10)
    handles = ax.get_legend_handles_labels()[0] if len(drawn) <= 12 else []
    handles += [Line2D([], [], ls="none", label=m, **MARKS[m]) for m in MARKS
                if m == "start" or marked[m]]
    ax.legend(handles=handles, fontsize=7)
    ax.grid(alpha=0.3)
    written.append(plots / "tracks.png")
    fig.savefig(written[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)

    if (out_dir / "links.parquet").exists():
        written.append(plot_links(out_dir / "links.parquet", plots / "links.png", sc.name))

    for vid in ours[: sc.outputs.plot_vessels_max]:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        plot_speed(ax, tracks[vid], speed_limits(vessels[vid]), f"{sc.name}: {vid}")
        written.append(plots / f"speed-{vid}.png")
        fig.savefig(written[-1], dpi=110, bbox_inches="tight")
        plt.close(fig)
        tr = tracks[vid]
        if np.isfinite(tr["heading_imu"]).any() or np.isfinite(tr["course_gps"]).any():
            written.append(plot_headings(tr, plots / f"heading-{vid}.png", f"{sc.name}: {vid}"))
    return written


def mark_events(ax, events: list[dict], tracks: dict, routes: dict) -> dict[str, int]:
    """Each missed waypoint (on its route, else where the vessel was) and each contact
    (where the first vessel was, labelled with both and the time) on the track picture;
    returns how many of each were drawn."""
    drawn = {"missed waypoint": 0, "contact": 0}
    for e in events:
        tr = tracks.get(e["vessel"])
        if tr is None or e["vessel"] not in routes:
            continue  # a vessel this picture leaves out
        if e["type"] == "waypoint_missed":
            route = routes[e["vessel"]]
            east, north = (route[e["waypoint"], 1], route[e["waypoint"], 0]) \
                if route is not None and e["waypoint"] < len(route) else _where(tr, e["t"])
            ax.plot(east, north, ls="none", **MARKS["missed waypoint"])
            drawn["missed waypoint"] += 1
        else:
            east, north = _where(tr, e["t"])
            ax.plot(east, north, ls="none", **MARKS["contact"])
            ax.annotate(f"{e['vessel']}/{e['other']} t={e['t']:.1f} s", (east, north),
                        xytext=(6, 6), textcoords="offset points", fontsize=7, color="m")
            drawn["contact"] += 1
    return drawn


def axis_label(name: str) -> str:
    """A metric or scenario field by its dotted name, with its unit from the name's suffix:
    'vessels.rr.mean_follow_distance_m' -> 'vessels.rr: mean follow distance [m]'."""
    *owner, leaf = name.split(".")
    unit = ""  # no suffix: a count (waypoints_missed, contacts) or a plain number
    for suffix, u in UNIT_SUFFIXES:
        if leaf.endswith(suffix):
            leaf, unit = leaf[: -len(suffix)], f" [{u}]"
            break
    text = leaf.replace("_", " ") + unit
    return f"{'.'.join(owner)}: {text}" if owner else text


def plot_sweep(out_dir: Path, rows: list[dict], paths: list[str],
               key_metrics: tuple[str, ...]) -> None:
    """A sweep's plots/: each metric named in key_metrics (by its last part, for every vessel
    and link) against the first numeric override (the mean over the seeds of each value,
    with error bars of one standard deviation), or, with none, its distribution."""
    plots = out_dir / "plots"
    plots.mkdir(exist_ok=True)
    ok = [r for r in rows if r.get("status") == "completed"]
    metrics = sorted({k for r in ok for k in r if k.split(".")[-1] in key_metrics})
    numeric_paths = [p for p in paths if all(isinstance(r.get(f"set.{p}"), int | float)
                                             for r in ok)]
    for metric in metrics:
        if len({r.get(metric) for r in ok}) <= 1:
            continue  # the same in every run (a vessel without a route, say): nothing to see
        fig, ax = plt.subplots(figsize=(6, 3.5))
        draw_sweep_metric(ax, ok, metric, numeric_paths)
        fig.savefig(plots / f"{metric}.png", dpi=110, bbox_inches="tight")
        plt.close(fig)


def draw_sweep_metric(ax, ok: list[dict], metric: str, numeric_paths: list[str]) -> None:
    """One sweep picture on ax, from the completed rows ok."""
    values = [r[metric] for r in ok if isinstance(r.get(metric), int | float)]
    if numeric_paths:
        p = numeric_paths[0]
        xs = sorted({r[f"set.{p}"] for r in ok})
        by_x = [[r[metric] for r in ok if r[f"set.{p}"] == x
                 and isinstance(r.get(metric), int | float)] for x in xs]
        counts = sorted({len(v) for v in by_x})
        runs = f"{counts[0]} seeds" if len(counts) == 1 else \
            f"{counts[0]}-{counts[-1]} seeds"
        ax.errorbar(xs, [np.mean(v) if v else math.nan for v in by_x],
                    yerr=[np.std(v) if v else math.nan for v in by_x], marker="o",
                    capsize=3, label=f"mean ± 1 s.d. over {runs}")
        ax.set_xlabel(axis_label(p))
        ax.set_ylabel(axis_label(metric))
    else:
        ax.hist(values, bins=min(20, max(5, len(values) // 2)))
        ax.axvline(float(np.mean(values)), color="r", ls="--",
                   label=f"mean {np.mean(values):.3g} over {len(values)} seeds")
        ax.set_xlabel(axis_label(metric))
        ax.set_ylabel("runs")
    ax.legend(fontsize=8)
    ax.set_title(metric, fontsize=9)
    ax.grid(alpha=0.3)


def _wrapped(deg: np.ndarray) -> np.ndarray:
    return (deg + 180.0) % 360.0 - 180.0


def plot_headings(tr: dict, out: Path, title: str) -> Path:
    """A boat's IMU heading and GPS course against its true heading (thesis Fig. 6.33), and
    their errors below."""
    t, true = tr["t"], np.degrees(tr["psi"]) % 360.0
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.plot(t, true, "k.", ms=1.5, label="true heading")
    a1.plot(t, tr["heading_imu"], "r.", ms=1.5, label="IMU (tilt-compensated compass)")
    a1.plot(t, tr["course_gps"], "b.", ms=1.5, label="GPS course")
    a1.set_ylabel("deg from north")
    a1.set_ylim(0, 360)
    a1.set_title(f"{title}: heading from the boat's sensors", fontsize=10)
    a1.legend(fontsize=7, markerscale=6)
    a2.plot(t, _wrapped(tr["heading_imu"] - true), "r.", ms=1.5, label="IMU - true")
    a2.plot(t, _wrapped(tr["course_gps"] - true), "b.", ms=1.5, label="GPS course - true")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("error [deg]")
    a2.legend(fontsize=7, markerscale=6)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out


def plot_links(path: Path, out: Path, name: str) -> Path:
    """Link quality against range: SNR of every Wi-Fi datagram, lost ones marked, and the
    loss rate per 10 m."""
    t = pq.read_table(path, columns=["distance_m", "snr_db", "delivered"])
    d = t.column("distance_m").to_numpy()
    snr = t.column("snr_db").to_numpy()
    ok = t.column("delivered").to_numpy(zero_copy_only=False)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    a1.scatter(d[ok], snr[ok], s=3, alpha=0.4, label="delivered")
    a1.scatter(d[~ok], snr[~ok], s=8, color="r", label="lost")
    a1.set_ylabel("SNR of first attempt [dB]")
    a1.set_title(f"{name}: link quality against range", fontsize=10)
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    if d.size:
        bins = np.arange(0, d.max() + RANGE_BIN_M, RANGE_BIN_M)
        which = np.digitize(d, bins) - 1
        loss = [100 * (1 - ok[which == b].mean()) if (which == b).any() else 0.0
                for b in range(len(bins))]
        a2.bar(bins + RANGE_BIN_M / 2, loss, width=0.9 * RANGE_BIN_M)
    a2.set_xlabel("distance to the router [m]")
    a2.set_ylabel("loss [%]")
    a2.grid(alpha=0.3)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out
