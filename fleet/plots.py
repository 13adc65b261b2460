"""Pictures of a run, like the thesis's: the track with waypoints and their acceptance circles
(Fig. 6.1) and speed against time with v_max and v_min (Fig. 6.2)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pyarrow.parquet as pq

from fleet.scenario import Scenario, route_ned

MAX_TRACKS_DRAWN = 400  # beyond this the overview draws a sample of the fleet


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


def plot_track(ax, tr: dict, label: str, route: np.ndarray | None, r_a: float) -> None:
    # NED: north up (x), east right (y).
    line, = ax.plot(tr["y"], tr["x"], lw=1.2, label=label)
    if route is not None:
        ax.plot(route[:, 1], route[:, 0], "o--", ms=3, lw=0.6, color=line.get_color(), alpha=0.6)
        for k, (x, y) in enumerate(route):
            ax.add_patch(plt.Circle((y, x), r_a, fill=False, lw=0.6, color=line.get_color(),
                                    alpha=0.7))
            ax.annotate(str(k), (y, x), fontsize=6, ha="center", va="center")


def plot_speed(ax, tr: dict, v_min: float, v_max: float, title: str) -> None:
    ax.plot(tr["t"], tr["sog"], lw=1.0, label="speed over ground")
    ax.plot(tr["t"], tr["desired_speed"], lw=0.8, ls=":", label="desired (Eq. 3.12)")
    ax.axhline(v_max, color="r", lw=0.8, ls="--", label="v_max")
    ax.axhline(v_min, color="g", lw=0.8, ls="--", label="v_min")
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
    drawn = list(tracks)[:: max(1, len(tracks) // MAX_TRACKS_DRAWN)]
    for vid in drawn:
        v = vessels[vid]
        plot_track(ax, tracks[vid], vid, route_ned(v, origin), v.autopilot.r_a_m)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(f"{sc.name}: tracks, waypoints and acceptance circles", fontsize=10)
    if len(drawn) <= 12:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    written.append(plots / "tracks.png")
    fig.savefig(written[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)

    if (out_dir / "links.parquet").exists():
        written.append(plot_links(out_dir / "links.parquet", plots / "links.png", sc.name))

    for vid in list(tracks)[: sc.outputs.plot_vessels_max]:
        ap = vessels[vid].autopilot
        fig, ax = plt.subplots(figsize=(8, 3.5))
        plot_speed(ax, tracks[vid], ap.v_min_mps, ap.v_max_mps, f"{sc.name}: {vid}")
        written.append(plots / f"speed-{vid}.png")
        fig.savefig(written[-1], dpi=110, bbox_inches="tight")
        plt.close(fig)
        tr = tracks[vid]
        if np.isfinite(tr["heading_imu"]).any() or np.isfinite(tr["course_gps"]).any():
            written.append(plot_headings(tr, plots / f"heading-{vid}.png", f"{sc.name}: {vid}"))
    return written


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
        bins = np.arange(0, d.max() + 10, 10)
        which = np.digitize(d, bins) - 1
        loss = [100 * (1 - ok[which == b].mean()) if (which == b).any() else 0.0
                for b in range(len(bins))]
        a2.bar(bins + 5, loss, width=9)
    a2.set_xlabel("distance to the router [m]")
    a2.set_ylabel("loss [%]")
    a2.grid(alpha=0.3)
    fig.savefig(out, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return out
