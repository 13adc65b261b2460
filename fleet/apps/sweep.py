"""`fleet sweep`: a grid of scenario overrides times K seeds, run on Dask distributed.

    fleet sweep SCENARIO --set PATH=V1,V2,... [--set ...] [--repeats K] [--out DIR]
                [--scheduler ADDRESS] [--workers N]

PATH is a dotted path into the scenario file; a vessel can be named by its id
(`vessels.rr1.autopilot.r_a_m=5,8,15`, `links.radio.drop_pct=0,20,40`). Values are read as
YAML scalars. Run k of a grid point has seed = the scenario's seed + k. Every grid point is
validated before any run starts (an override the schema rejects is a SweepError naming its
`--set`); each run is run in memory on a worker; a run that fails (blow-up, worker lost) is a
row with status `failed` and its error, and the sweep goes on. results.parquet is rewritten as
each run finishes, so Ctrl-C at any moment keeps what has finished (the rest `cancelled`).
Outputs: DIR/results.parquet (one row per run: the overrides, seed, status, error and every
metric, flattened as `vessels.ID.NAME`, `links.ID.NAME` and `links.ID.loss_pct_by_range.BIN`)
and DIR/plots/ (each key metric against each override, or its distribution over seeds when
nothing is overridden).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import logging
import os
import signal
import warnings
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import yaml

from links.compiled import cap_threads

KEY_METRICS = ("mean_follow_distance_m", "mean_cross_track_m", "waypoints_missed", "loss_pct",
               "rtt_mean_ms", "station_held")  # station_held's mean: the fraction held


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
    row |= {f"traffic.{k}": v for k, v in metrics.get("traffic", {}).items()}
    return row


def overridden(text: str, overrides: dict, filename: str, seed: int | None = None):
    """The scenario of YAML text with overrides (path -> value) applied, and the seed."""
    from fleet.config.scenario import parse_scenario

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
    from fleet.apps.run import run_scenario
    from fleet.config.scenario import ScenarioError

    cap_threads(1)
    row = _row(overrides, seed)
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


def check_grid(text: str, overrides: list[Override], filename: str) -> None:
    """Every grid point's scenario as the schema takes it, before any run: a SweepError
    naming the --set arguments of the first point it rejects."""
    from fleet.config.scenario import ScenarioError

    for point in grid(overrides, 1, 0):
        try:
            overridden(text, point[0], filename)
        except (ScenarioError, SweepError) as exc:
            sets = " ".join(f"--set {p}={v}" for p, v in point[0].items())
            problems = exc.problems if isinstance(exc, ScenarioError) else [str(exc)]
            raise SweepError(f"{sets}: {'; '.join(problems)}") from None


def _row(overrides: dict, seed: int) -> dict:
    """A results row's head: the run's overrides as `set.PATH` and its seed."""
    return {**{f"set.{p}": v for p, v in overrides.items()}, "seed": seed}


def _unfinished(ov: dict, seed: int, status: str, error: str) -> dict:
    return _row(ov, seed) | {"status": status, "error": error}


def _identity(text: str, overrides: list[Override], repeats: int) -> dict:
    """What makes a sweep the same sweep (sweep.json): its scenario, grid and repeats."""
    return {"scenario_sha256": hashlib.sha256(text.encode()).hexdigest(),
            "set": [[o.path, [repr(v) for v in o.values]] for o in overrides],
            "repeats": repeats}


def _key(row: dict, paths: list[str]) -> tuple:
    return (*(repr(row.get(f"set.{p}")) for p in paths), row.get("seed"))


def _finished(out_dir: Path, identity: dict, paths: list[str]) -> dict[tuple, dict]:
    """The completed runs of the sweep in out_dir, by grid point and seed (--resume); a
    folder of another sweep is a SweepError."""
    import pyarrow.parquet as pq

    try:
        stored = json.loads((out_dir / "sweep.json").read_text(encoding="utf-8"))
        with open(out_dir / "results.parquet", "rb") as f:
            rows = pq.read_table(f).to_pylist()
    except (OSError, ValueError) as exc:
        raise SweepError(f"--resume: {out_dir} holds no sweep to resume ({exc})") from None
    if stored != identity:
        raise SweepError(f"--resume: {out_dir} holds another sweep (its scenario, --set or "
                         "--repeats differ): give a new --out")
    return {_key(r, paths): r for r in rows if r.get("status") == "completed"}


def run_sweep(scenario_path: Path, overrides: list[Override], repeats: int, out_dir: Path,
              scheduler: str | None = None, workers: int = 2, progress: bool = True,
              resume: bool = False) -> list:
    """The sweep's rows in grid order. results.parquet holds every finished run from the
    moment it finishes (rewritten whole, atomically), so an interrupt at any moment keeps
    them; the last write adds the runs that never finished as `cancelled`. resume: the
    completed runs of out_dir's results.parquet are kept, the others run."""
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    from fleet.config.scenario import files_resolved, load_scenario

    base = load_scenario(scenario_path)  # a bad base scenario fails here, before any run
    # its files (traffic.net, coastline) as loaded, absolute: the workers, wherever they
    # run, must find them
    text = yaml.safe_dump(files_resolved(yaml.safe_load(scenario_path.read_text(
        encoding="utf-8")), base))
    check_grid(text, overrides, scenario_path.name)
    jobs = grid(overrides, repeats, base.seed)
    identity = _identity(text, overrides, repeats)
    paths = [o.path for o in overrides]
    done = _finished(out_dir, identity, paths) if resume else {}
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "sweep.json").write_text(json.dumps(identity, indent=2) + "\n",
                                        encoding="utf-8")
    results = out_dir / "results.parquet"
    # in grid order, whatever order they finish in; a resumed sweep's completed runs kept
    rows: list[dict] = [done.get(_key(_row(ov, seed), paths), {}) for ov, seed in jobs]
    interrupted = submitted = False
    with _dask_quiet():
        cluster = None
        if not scheduler:
            with _sigint_ignored():  # the workers ignore Ctrl-C: fleet stops them itself
                cluster = LocalCluster(
                    n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                    dashboard_address=None, silence_logs=logging.CRITICAL)
        try:
            try:
                client = Client(scheduler or cluster, timeout=f"{SCHEDULER_TIMEOUT_S}s")
            except OSError:
                raise SweepError(f"--scheduler {scheduler}: no Dask scheduler answered "
                                 f"there within {SCHEDULER_TIMEOUT_S} s") from None
            with client:
                try:
                    client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
                except TimeoutError:
                    raise SweepError(f"--scheduler {scheduler}: no worker joined it within "
                                     f"{WORKERS_TIMEOUT_S} s (start some with `dask worker "
                                     f"{scheduler}`)") from None
                futures = {client.submit(run_one, text, ov, seed, pure=False): k
                           for k, (ov, seed) in enumerate(jobs) if not rows[k]}
                submitted = True
                for fut in tqdm(as_completed(futures), total=len(futures),
                                disable=not progress, desc=f"sweep {base.name}", unit="run"):
                    k = futures[fut]
                    try:
                        rows[k] = fut.result()
                    except Exception as exc:  # the worker itself died
                        ov, seed = jobs[k]
                        rows[k] = _unfinished(ov, seed, "failed", f"{type(exc).__name__}: {exc}")
                    write_results(results, [r for r in rows if r])
        except KeyboardInterrupt:  # keep what has finished; the rest is marked cancelled
            interrupted = True
        finally:
            rows = [r or _unfinished(*jobs[k], "cancelled", "the sweep was interrupted")
                    for k, r in enumerate(rows)]
            if submitted:  # before the cluster's close, which may be slow
                write_results(results, rows)
            if cluster is not None:
                cluster.close()
    from fleet.outputs.plots import plot_sweep  # matplotlib only once the runs are done

    plot_sweep(out_dir, rows, [o.path for o in overrides], KEY_METRICS)
    if interrupted:
        raise KeyboardInterrupt
    return rows


SCHEDULER_TIMEOUT_S = 5
WORKERS_TIMEOUT_S = 30


@contextmanager
def _dask_quiet():
    """The console shows fleet's words only: Dask's own logging (an interrupted sweep's
    cancelled tasks, a worker's start) is turned off for the sweep."""
    loggers = [logging.getLogger(name) for name in ("distributed", "tornado", "asyncio")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        for lg, level in zip(loggers, levels, strict=True):
            lg.setLevel(level)


@contextmanager
def _sigint_ignored():
    """SIGINT ignored while worker processes start, which inherit that (Python leaves an
    ignored SIGINT ignored): a Ctrl-C at the terminal, which reaches the whole process group,
    then interrupts fleet alone, not each worker with a traceback of its own."""
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def write_results(path: Path, rows: list[dict]) -> None:
    """rows as a Parquet file at path, replacing it whole (a reader never sees half)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = {c: [r.get(c) for r in rows] for c in columns}
    for c, values in table.items():  # mixed types in a column (YAML values): keep as text
        kinds = {type(v) for v in values if v is not None}
        if len(kinds) > 1 and not kinds <= {int, float}:
            table[c] = [None if v is None else str(v) for v in values]
    partial = path.with_name(path.name + ".partial")
    pq.write_table(pa.table(table), partial)
    os.replace(partial, path)
