"""`fleet sweep`: a grid of scenario overrides times K seeds, run on Dask distributed.

    fleet sweep SCENARIO --set PATH=V1,V2,... [--set ...] [--repeats K] [--out DIR]
                [--scheduler ADDRESS] [--workers N]

PATH is a dotted path into the scenario file; a vessel can be named by its id
(`vessels.rr1.autopilot.r_a_m=5,8,15`, `links.radio.drop_pct=0,20,40`). Values are read as
YAML scalars. Run k of a grid point has seed = the scenario's seed + k. Every run is validated
and run in memory on a worker; a run that fails (bad override, blow-up, worker lost) is a row
with status `failed` and its error, and the sweep goes on; Ctrl-C writes what has finished
(the rest `cancelled`). Outputs: DIR/results.parquet (one
row per run: the overrides, seed, status, error and every metric, flattened as
`vessels.ID.NAME`, `links.ID.NAME` and `links.ID.loss_pct_by_range.BIN`) and DIR/plots/
(each key metric against each override, or its distribution over seeds when nothing is
overridden).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from links.compiled import cap_threads

KEY_METRICS = ("mean_follow_distance_m", "mean_cross_track_m", "waypoints_missed", "loss_pct",
               "rtt_mean_ms")


class SweepError(ValueError):
    """A --set that cannot be understood: the message says which and why."""


@dataclass(frozen=True)
class Override:
    path: str
    values: tuple


def parse_set(text: str) -> Override:
    if "=" not in text:
        raise SweepError(f"--set {text!r}: expected PATH=V1,V2,...")
    path, _, values = text.partition("=")
    if not path or any(not part for part in path.split(".")):
        raise SweepError(f"--set {text!r}: empty path component")
    parsed = tuple(yaml.safe_load(v) for v in values.split(",") if v != "")
    if not parsed:
        raise SweepError(f"--set {text!r}: no values")
    return Override(path, parsed)


def apply(doc: dict, path: str, value) -> None:
    """Set doc[path] = value; list items by index or, for vessels, by id."""
    parts = path.split(".")
    node = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            match = next((k for k, item in enumerate(node)
                          if isinstance(item, dict) and item.get("id") == part), None)
            if match is None and part.isdigit() and int(part) < len(node):
                match = int(part)
            if match is None:
                raise SweepError(f"{path}: no list item {part!r}")
            if last:
                node[match] = value
                return
            node = node[match]
        elif isinstance(node, dict):
            if last:
                node[part] = value
                return
            node = node.setdefault(part, {})
        else:
            raise SweepError(f"{path}: {'.'.join(parts[:i])} is not a mapping or a list")


def flatten(metrics: dict) -> dict:
    row = {}
    for vid, m in metrics.get("vessels", {}).items():
        row |= {f"vessels.{vid}.{k}": v for k, v in m.items()}
    for link in metrics.get("links", []):
        name = link["link"]
        row |= {f"links.{name}.{k}": v for k, v in link.items()
                if k not in ("link", "loss_pct_by_range")}
        row |= {f"links.{name}.loss_pct_by_range.{b}": v
                for b, v in link.get("loss_pct_by_range", {}).items()}
    return row


def overridden(text: str, overrides: dict, filename: str, seed: int | None = None):
    """The scenario of YAML text with overrides (path -> value) applied, and the seed."""
    from fleet.scenario import parse_scenario

    doc = yaml.safe_load(text)
    for path, value in overrides.items():
        apply(doc, path, value)
    if seed is not None:
        doc["seed"] = seed
    return parse_scenario(yaml.safe_dump(doc), filename)


def run_one(text: str, overrides: dict, seed: int) -> dict:
    """One run on a worker: returns its results row, never raises. The sweep's parallelism
    is its runs: each keeps to one thread (numba's kernels would otherwise take every core
    in every worker)."""
    from fleet.run import run_scenario
    from fleet.scenario import ScenarioError

    cap_threads(1)
    row = {**{f"set.{k}": v for k, v in overrides.items()}, "seed": seed}
    try:
        result = run_scenario(overridden(text, overrides, "<sweep>", seed), None)
    except (ScenarioError, SweepError) as exc:
        return row | {"status": "failed", "error": str(exc)}
    except Exception as exc:  # a bug in one run must not end the sweep; it is reported
        return row | {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    return row | {"status": result.status, "error": result.error} | flatten(result.metrics)


def grid(overrides: list[Override], repeats: int, base_seed: int) -> list[tuple[dict, int]]:
    points = itertools.product(*(o.values for o in overrides)) if overrides else [()]
    return [({o.path: v for o, v in zip(overrides, point, strict=True)}, base_seed + k)
            for point in points for k in range(repeats)]


def run_sweep(scenario_path: Path, overrides: list[Override], repeats: int, out_dir: Path,
              scheduler: str | None = None, workers: int = 2, progress: bool = True) -> list:
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from fleet.scenario import load_scenario

    base = load_scenario(scenario_path)  # a bad base scenario fails here, before any run
    text = scenario_path.read_text(encoding="utf-8")
    jobs = grid(overrides, repeats, base.seed)
    out_dir.mkdir(parents=True, exist_ok=True)
    cluster = None if scheduler else LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
        dashboard_address=None)
    rows: list[dict] = [{} for _ in jobs]  # in grid order, whatever order they finish in
    interrupted = False
    try:
        with Client(scheduler or cluster) as client:
            futures = {client.submit(run_one, text, ov, seed, pure=False): k
                       for k, (ov, seed) in enumerate(jobs)}
            for fut in tqdm(as_completed(futures), total=len(futures), disable=not progress,
                            desc=f"sweep {base.name}", unit="run"):
                k = futures[fut]
                try:
                    rows[k] = fut.result()
                except Exception as exc:  # the worker itself died
                    ov, seed = jobs[k]
                    rows[k] = {**{f"set.{p}": v for p, v in ov.items()}, "seed": seed,
                               "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
    except KeyboardInterrupt:  # keep what has finished; the rest is marked cancelled
        interrupted = True
    finally:
        if cluster is not None:
            cluster.close()
    for k, (ov, seed) in enumerate(jobs):
        if not rows[k]:
            rows[k] = {**{f"set.{p}": v for p, v in ov.items()}, "seed": seed,
                       "status": "cancelled", "error": "the sweep was interrupted"}
    write_results(out_dir / "results.parquet", rows)
    plot_sweep(out_dir, rows, [o.path for o in overrides])
    if interrupted:
        raise KeyboardInterrupt
    return rows


def write_results(path: Path, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = {c: [r.get(c) for r in rows] for c in columns}
    for c, values in table.items():  # mixed types in a column (YAML values): keep as text
        kinds = {type(v) for v in values if v is not None}
        if len(kinds) > 1 and not kinds <= {int, float}:
            table[c] = [None if v is None else str(v) for v in values]
    pq.write_table(pa.table(table), path)


def plot_sweep(out_dir: Path, rows: list[dict], paths: list[str]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    plots = out_dir / "plots"
    plots.mkdir(exist_ok=True)
    ok = [r for r in rows if r.get("status") == "completed"]
    metrics = sorted({k for r in ok for k in r if k.split(".")[-1] in KEY_METRICS})
    for metric in metrics:
        if len({r.get(metric) for r in ok}) <= 1:
            continue  # the same in every run (a vessel without a route, say): nothing to see
        fig, ax = plt.subplots(figsize=(6, 3.5))
        values = [r[metric] for r in ok if isinstance(r.get(metric), int | float)]
        numeric_paths = [p for p in paths if all(isinstance(r.get(f"set.{p}"), int | float)
                                                 for r in ok)]
        if numeric_paths:
            p = numeric_paths[0]
            xs = sorted({r[f"set.{p}"] for r in ok})
            by_x = [[r[metric] for r in ok if r[f"set.{p}"] == x
                     and isinstance(r.get(metric), int | float)] for x in xs]
            means = [np.mean(v) if v else math.nan for v in by_x]
            stds = [np.std(v) if v else math.nan for v in by_x]
            ax.errorbar(xs, means, yerr=stds, marker="o", capsize=3)
            ax.set_xlabel(p)
        elif values:
            ax.hist(values, bins=min(20, max(5, len(values) // 2)))
            ax.axvline(float(np.mean(values)), color="r", ls="--",
                       label=f"mean {np.mean(values):.3g}")
            ax.legend(fontsize=8)
            ax.set_xlabel(metric)
        ax.set_title(metric, fontsize=9)
        ax.grid(alpha=0.3)
        fig.savefig(plots / f"{metric}.png", dpi=110, bbox_inches="tight")
        plt.close(fig)
