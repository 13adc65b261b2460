"""`fleet manoeuvre`: the IMO standard manoeuvres (MSC.137(76), MSC/Circ.1053), run on the world.

For each vessel type, one vessel in calm water, its helm and throttle set as the standards say:
  - turning circles, port and starboard, at 30, 60 and 100 % throttle: from a straight run
    at that throttle, full helm at the execute; advance and transfer at 90 deg of heading
    change, tactical diameter at 180 deg, and over the last full turn the steady diameter,
    speed, drift angle and yaw rate;
  - 10/10 and 20/20 zig-zags at the test speed (85 % throttle): helm 10 (20) deg to starboard,
    reversed each time the heading has changed 10 (20) deg; the first and second overshoot
    angles and the time to the first execute (the first reversal);
  - acceleration from rest at full throttle: times to 30 and 60 km/h and to 90 and 98 % of
    top speed;
  - coast-down from top speed with the throttle at idle: time and distance until the speed is
    within 10 % of the idle speed.
Writes DIR/manoeuvres.json, DIR/manoeuvres.md (the tables docs/vessels.md shows) and, per
type, DIR/turning_<type>.png and DIR/zigzag_<type>.png.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fleet.outputs.tables_doc import regenerate
from fleet.sim.world import World, actuation
from vessels.catalog import CATALOG, VesselType
from vessels.waterjet import Actuation

DT = 0.02  # s
APPROACH_S = 60.0  # straight run before a turn or zig-zag
TURN_S = 300.0  # long enough for the widest type to turn several steady circles
ZIGZAG_S = 90.0
ACCELERATION_S = 120.0
TURN_THROTTLES_PCT = (30.0, 60.0, 100.0)
ZIGZAG_THROTTLE_PCT = 85.0
ZIGZAGS_DEG = (10.0, 20.0)
KMH = 1 / 3.6
IDLE_MARGIN = 1.1  # coast-down ends within 10 % of the idle speed


@dataclass
class Trace:
    """What one manoeuvre recorded after each step."""

    t: np.ndarray
    eta: np.ndarray  # (steps, 3)
    nu: np.ndarray  # (steps, 3)
    helm_deg: np.ndarray  # the handlebar (nozzle servo) as it is


class _Run:
    """One vessel of type vt, stepped under a throttle and a helm target."""

    def __init__(self, vt: VesselType, start_speed: float):
        self.world = World([vt], np.array([[0.0, 0.0, 0.0, start_speed]]), DT)
        self.command = actuation(1, np.ones(1))
        self.rows: list[tuple] = []

    def step(self, throttle_pct: float, helm_deg: float) -> None:
        self.command[Actuation.THROTTLE_PCT] = throttle_pct
        self.command[Actuation.HELM_RAD] = math.radians(helm_deg)
        self.world.step(self.command)
        w = self.world
        self.rows.append((w.t, *w.eta[0], *w.nu[0], math.degrees(w.prop.handlebar[0])))

    def trace(self) -> Trace:
        a = np.array(self.rows)
        return Trace(a[:, 0], a[:, 1:4], a[:, 4:7], a[:, 7])


def _approach(vt: VesselType, throttle_pct: float) -> _Run:
    """A straight run at throttle_pct until steady; the trace starts after it."""
    run = _Run(vt, vt.idle_speed)
    for _ in range(round(APPROACH_S / DT)):
        run.step(throttle_pct, 0.0)
    run.rows.clear()
    return run


def _at_heading_change(trace: Trace, change_deg: float) -> int:
    """The first step whose heading has changed by change_deg (either way), or -1."""
    turned = np.degrees(np.abs(trace.eta[:, 2] - trace.eta[0, 2]))
    hits = np.flatnonzero(turned >= change_deg)
    return int(hits[0]) if hits.size else -1


def turning_circle(vt: VesselType, throttle_pct: float, side: int) -> tuple[dict, Trace]:
    """side +1 starboard, -1 port."""
    run = _approach(vt, throttle_pct)
    x0, y0, psi0 = run.world.eta[0]
    approach_speed = float(run.world.nu[0, 0])
    for _ in range(round(TURN_S / DT)):
        run.step(throttle_pct, side * vt.handlebar_max_deg)
    tr = run.trace()
    c, s = math.cos(psi0), math.sin(psi0)
    along = (tr.eta[:, 0] - x0) * c + (tr.eta[:, 1] - y0) * s  # along the approach course
    across = -(tr.eta[:, 0] - x0) * s + (tr.eta[:, 1] - y0) * c
    at90, at180 = _at_heading_change(tr, 90.0), _at_heading_change(tr, 180.0)
    # the last full turn: its steady figures
    last = np.flatnonzero(np.abs(tr.eta[:, 2] - tr.eta[-1, 2]) <= 2 * math.pi)
    circle = tr.eta[last]
    u, v, r = tr.nu[-1]
    return {
        "throttle_pct": throttle_pct,
        "side": "starboard" if side > 0 else "port",
        "approach_speed_mps": approach_speed,
        "advance_m": float(along[at90]) if at90 >= 0 else None,
        "transfer_m": float(abs(across[at90])) if at90 >= 0 else None,
        "tactical_diameter_m": float(abs(across[at180])) if at180 >= 0 else None,
        "steady_diameter_m": float(0.5 * (np.ptp(circle[:, 0]) + np.ptp(circle[:, 1]))),
        "steady_speed_mps": float(math.hypot(u, v)),
        "drift_angle_deg": float(math.degrees(math.atan2(-v, u)) * side),
        "yaw_rate_deg_s": float(math.degrees(abs(r))),
    }, Trace(tr.t, np.column_stack([along, across, tr.eta[:, 2]]), tr.nu, tr.helm_deg)


def zigzag(vt: VesselType, angle_deg: float) -> tuple[dict, Trace]:
    """The angle_deg/angle_deg zig-zag, first helm to starboard."""
    run = _approach(vt, ZIGZAG_THROTTLE_PCT)
    psi0 = run.world.eta[0, 2]
    side, executes = 1.0, []
    for _ in range(round(ZIGZAG_S / DT)):
        change = math.degrees(run.world.eta[0, 2] - psi0)
        if side * change >= angle_deg:
            side = -side
            executes.append(run.world.t)
        run.step(ZIGZAG_THROTTLE_PCT, side * angle_deg)
    tr = run.trace()
    change = np.degrees(tr.eta[:, 2] - psi0)

    def overshoot(k: int) -> float | None:
        """Beyond +-angle after the k-th execute, before the next."""
        if len(executes) <= k + 1:
            return None
        window = (tr.t > executes[k]) & (tr.t <= executes[k + 1])
        swing = change[window] if k % 2 == 0 else -change[window]  # still the old way
        return float(swing.max() - angle_deg)

    return {
        "angle_deg": angle_deg,
        "throttle_pct": ZIGZAG_THROTTLE_PCT,
        "approach_speed_mps": float(tr.nu[0, 0]),
        "first_overshoot_deg": overshoot(0),
        "second_overshoot_deg": overshoot(1),
        "time_to_first_execute_s": float(executes[0] - tr.t[0] + DT) if executes else None,
    }, Trace(tr.t - tr.t[0] + DT, tr.eta, tr.nu, tr.helm_deg)


def acceleration(vt: VesselType) -> dict:
    run = _Run(vt, 0.0)
    for _ in range(round(ACCELERATION_S / DT)):
        run.step(100.0, 0.0)
    tr = run.trace()

    def time_to(speed: float) -> float | None:
        hits = np.flatnonzero(tr.nu[:, 0] >= speed)
        return float(tr.t[hits[0]]) if hits.size else None

    return {"time_to_30_kmh_s": time_to(30 * KMH), "time_to_60_kmh_s": time_to(60 * KMH),
            "time_to_90_pct_top_s": time_to(0.9 * vt.top_speed),
            "time_to_98_pct_top_s": time_to(0.98 * vt.top_speed)}


def coast_down(vt: VesselType) -> dict:
    run = _Run(vt, vt.top_speed)
    x0 = run.world.eta[0, 0]
    while run.world.nu[0, 0] > IDLE_MARGIN * vt.idle_speed and run.world.t < ACCELERATION_S:
        run.step(0.0, 0.0)
    done = run.world.nu[0, 0] <= IDLE_MARGIN * vt.idle_speed
    return {"from_speed_mps": vt.top_speed, "to_speed_mps": IDLE_MARGIN * vt.idle_speed,
            "time_s": float(run.world.t) if done else None,
            "distance_m": float(run.world.eta[0, 0] - x0) if done else None}


def manoeuvres(vt: VesselType) -> tuple[dict, dict[str, Trace]]:
    """Every standard manoeuvre of one type: its results and the traces the pictures need."""
    turns, traces = [], {}
    for throttle in TURN_THROTTLES_PCT:
        for side in (1, -1):
            result, trace = turning_circle(vt, throttle, side)
            turns.append(result)
            if side > 0:
                traces[f"turn {throttle:.0f} %"] = trace
    zigzags = []
    for angle in ZIGZAGS_DEG:
        result, trace = zigzag(vt, angle)
        zigzags.append(result)
        traces[f"zigzag {angle:.0f}/{angle:.0f}"] = trace
    return {"vessel": vt.name, "length_m": vt.geometry.length, "top_speed_mps": vt.top_speed,
            "turning_circles": turns, "zigzags": zigzags, "acceleration": acceleration(vt),
            "coast_down": coast_down(vt)}, traces


def _f(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def markdown(results: list[dict]) -> str:
    """The tables docs/vessels.md shows."""
    lines = ["Turning circles (full helm from a straight run at the throttle; lengths in metres, "
             "L = boat lengths):", "",
             "| vessel | throttle | side | approach | advance | transfer | tactical diameter "
             "| steady diameter | steady speed | drift | yaw rate |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for res in results:
        length = res["length_m"]
        for c in res["turning_circles"]:
            tactical = c["tactical_diameter_m"]
            lines.append(
                f"| {res['vessel']} | {c['throttle_pct']:.0f} % | {c['side']} "
                f"| {_f(c['approach_speed_mps'])} m/s | {_f(c['advance_m'])} "
                f"| {_f(c['transfer_m'])} | {_f(tactical)}"
                f"{'' if tactical is None else f' ({tactical / length:.1f} L)'} "
                f"| {_f(c['steady_diameter_m'])} | {_f(c['steady_speed_mps'])} m/s "
                f"| {_f(c['drift_angle_deg'])} deg | {_f(c['yaw_rate_deg_s'])} deg/s |")
    lines += ["", f"Zig-zags at {ZIGZAG_THROTTLE_PCT:.0f} % throttle:", "",
              "| vessel | zig-zag | approach | first overshoot | second overshoot "
              "| time to first execute |", "|---|---|---|---|---|---|"]
    for res in results:
        for z in res["zigzags"]:
            lines.append(f"| {res['vessel']} | {z['angle_deg']:.0f}/{z['angle_deg']:.0f} "
                         f"| {_f(z['approach_speed_mps'])} m/s "
                         f"| {_f(z['first_overshoot_deg'])} deg "
                         f"| {_f(z['second_overshoot_deg'])} deg "
                         f"| {_f(z['time_to_first_execute_s'])} s |")
    lines += ["", "Acceleration from rest at full throttle, and coast-down from top speed with "
              f"the throttle at idle (to {IDLE_MARGIN:.1f} x idle speed):", "",
              "| vessel | to 30 km/h | to 60 km/h | to 90 % top | to 98 % top "
              "| coast-down time | coast-down distance |", "|---|---|---|---|---|---|---|"]
    for res in results:
        a, c = res["acceleration"], res["coast_down"]
        lines.append(f"| {res['vessel']} | {_f(a['time_to_30_kmh_s'])} s "
                     f"| {_f(a['time_to_60_kmh_s'])} s | {_f(a['time_to_90_pct_top_s'])} s "
                     f"| {_f(a['time_to_98_pct_top_s'])} s | {_f(c['time_s'])} s "
                     f"| {_f(c['distance_m'], 0)} m |")
    return "\n".join(lines) + "\n"


def _pictures(out: Path, res: dict, traces: dict[str, Trace]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    name = res["vessel"]
    fig, ax = plt.subplots(figsize=(7, 7))
    for (label, tr), c in zip(((k, v) for k, v in traces.items() if k.startswith("turn")),
                              res["turning_circles"][::2], strict=True):
        line, = ax.plot(tr.eta[:, 1], tr.eta[:, 0], label=f"{label}: tactical diameter "
                        f"{_f(c['tactical_diameter_m'])} m")
        if c["advance_m"] is not None:
            ax.plot([0, c["transfer_m"]], [c["advance_m"]] * 2, ":", color=line.get_color())
            ax.plot([c["transfer_m"]] * 2, [0, c["advance_m"]], ":", color=line.get_color())
            ax.annotate(f"advance {c['advance_m']:.0f} m, transfer {c['transfer_m']:.0f} m",
                        (c["transfer_m"], c["advance_m"]), fontsize=7, color=line.get_color())
        at180 = _at_heading_change(tr, 180.0)
        if at180 >= 0:
            ax.plot([abs(tr.eta[at180, 1])], [tr.eta[at180, 0]], "o", color=line.get_color())
    ax.plot([0], [0], "k^", label="execute (full starboard helm)")
    ax.set_aspect("equal")
    ax.set_xlabel("transfer: across the approach course [m]")
    ax.set_ylabel("advance: along the approach course [m]")
    ax.set_title(f"{name}: turning circles to starboard (dotted: advance and transfer at "
                 "90 deg, dot: tactical diameter at 180 deg)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.savefig(out / f"turning_{name}.png", dpi=110, bbox_inches="tight")
    plt.close(fig)

    zigs = [(k, v) for k, v in traces.items() if k.startswith("zigzag")]
    fig, axes = plt.subplots(len(zigs), 1, figsize=(9, 3.2 * len(zigs)), sharex=True)
    for ax, (label, tr) in zip(np.atleast_1d(axes), zigs, strict=True):
        ax.plot(tr.t, np.degrees(tr.eta[:, 2] - tr.eta[0, 2]), label="heading change [deg]")
        ax.plot(tr.t, tr.helm_deg, label="handlebar [deg]")
        ax.set_title(f"{name}: {label} zig-zag at {ZIGZAG_THROTTLE_PCT:.0f} % throttle",
                     fontsize=9)
        ax.set_ylabel("deg")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    np.atleast_1d(axes)[-1].set_xlabel("time since the first helm [s]")
    fig.savefig(out / f"zigzag_{name}.png", dpi=110, bbox_inches="tight")
    plt.close(fig)


def run_manoeuvres(out: Path, names: list[str] | None = None) -> list[dict]:
    """Run the standard manoeuvres of the named types (all in the catalog by default) and
    write their results and pictures into out."""
    out.mkdir(parents=True, exist_ok=True)
    results = []
    for name in names or sorted(CATALOG):
        res, traces = manoeuvres(CATALOG[name])
        _pictures(out, res, traces)
        results.append(res)
    (out / "manoeuvres.json").write_text(json.dumps(results, indent=2) + "\n")
    (out / "manoeuvres.md").write_text(markdown(results))
    return results


DOC_BEGIN = "<!-- fleet manoeuvre: begin (python -m fleet.apps.manoeuvre docs/vessels.md) -->"
DOC_END = "<!-- fleet manoeuvre: end -->"


if __name__ == "__main__":  # make docs: the tables of docs/vessels.md
    import sys

    regenerate(Path(sys.argv[1]), lambda tmp: markdown(run_manoeuvres(tmp)), DOC_BEGIN,
               DOC_END)
