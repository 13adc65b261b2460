"""What a run leaves behind: tracks (Parquet), events (JSON lines) and metrics.

Tracks are sampled every `track_interval_s` into preallocated chunks; a full chunk is written
out as one Parquet row group, so memory and per-step cost stay flat however long the run.
Events are written as they happen. Both are flushed when a run ends, however it ends.
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from numba import njit, prange

from fleet.autopilot.tables import ApInt
from fleet.autopilot.waypoints import cross_track
from fleet.sim.geo import Origin
from links.compiled import hypot
from links.network import LogField
from links.table import Fields

TRACK_FIELDS = ("x", "y", "psi", "u", "v", "r", "sog", "throttle", "steering",
                "active_waypoint", "desired_speed", "z", "phi", "theta", "wave_elevation",
                "heading_imu", "course_gps")
CHUNK_SAMPLES = 256
SHIP_EMPTY = {"active_waypoint": -1.0}  # a ship's fields we do not know: NaN but these


STREAM_SUFFIX = ".stream"  # a Parquet output's row groups while the run writes them


def reason(exc: OSError) -> str:
    """What went wrong, as the system says it ("No space left on device"), also when pyarrow
    wrapped it ("... Detail: [errno 28] ...")."""
    code = exc.errno
    if code is None and (found := re.search(r"\[errno (\d+)\]", str(exc))):
        code = int(found.group(1))
    return os.strerror(code) if code else str(exc)


class WriteError(OSError):
    """An output the run could not write (a full disk, most often), named."""

    def __init__(self, name: str, exc: OSError):
        super().__init__(exc.errno, f"{reason(exc)} while writing {name}")
        self.name = name

    def __str__(self) -> str:
        return self.strerror


class RowGroupWriter:
    """A Parquet file written one row group at a time that a killed run still leaves
    readable: the row groups go first into an Arrow IPC stream beside it (PATH.stream), each
    on disk as it is written; close() writes them into PATH and removes the stream. What a
    run killed before close() leaves, finish_stream (fleet repair) turns into PATH."""

    def __init__(self, path: Path):
        self.path = path
        self.stream_path = path.with_name(path.name + STREAM_SUFFIX)
        self._sink: pa.NativeFile | None = None
        self._writer: pa.ipc.RecordBatchStreamWriter | None = None

    def write(self, table: pa.Table) -> None:
        try:
            if self._writer is None:
                self._sink = pa.OSFile(str(self.stream_path), "wb")
                self._writer = pa.ipc.new_stream(self._sink, table.schema)
            self._writer.write_table(table)
            os.fsync(self._sink.fileno())  # on disk, not only in this process: a kill loses none
        except OSError as exc:
            raise WriteError(self.path.name, exc) from None

    @property
    def opened(self) -> bool:
        return self._writer is not None

    def close(self) -> None:
        """PATH written from the stream; a disk too full for it keeps the stream (fleet repair
        writes PATH from it once there is room)."""
        if self._writer is not None:
            writer, sink, self._writer, self._sink = self._writer, self._sink, None, None
            try:
                writer.close()
                sink.close()
                finish_stream(self.stream_path, self.path)
            except OSError as exc:
                self.path.unlink(missing_ok=True)
                raise WriteError(self.path.name, exc) from None


def finish_stream(stream: Path, path: Path) -> tuple[int, float | None]:
    """The row groups of a RowGroupWriter's stream as the Parquet file path (those of a
    stream cut short by a kill: every whole one), the stream removed; (rows, the last t)."""
    rows, last_t, writer = 0, None, None
    with pa.OSFile(str(stream)) as source:
        try:
            for batch in pa.ipc.open_stream(source):
                table = pa.Table.from_batches([batch])
                if writer is None:
                    writer = pq.ParquetWriter(path, table.schema, compression="zstd")
                writer.write_table(table)
                rows += table.num_rows
                if table.num_rows and "t" in table.column_names:
                    last_t = float(table["t"][-1].as_py())
        except (OSError, pa.ArrowInvalid):  # the batch a kill cut off, or a stream with none
            pass
    if writer is not None:
        writer.close()
    stream.unlink()
    return rows, last_t


class TrackRecorder:
    """Samples (time, vessel) rows of our vessels, and of the traffic's ships present at each
    sample (`sample_ships`: their pose and velocity, the other fields empty); writes
    tracks.parquet if given a path. Every row says its vessel's class: our vessels' type, a
    ship's class."""

    def __init__(self, ids: list[str], classes: list[str], origin: Origin, path: Path | None):
        self.ids, self.classes = ids, classes
        self.n = len(ids)
        self.origin = origin
        self.buf = {f: np.zeros((CHUNK_SAMPLES, self.n)) for f in TRACK_FIELDS}
        self.times = np.zeros(CHUNK_SAMPLES)
        self.fill = 0
        self.ships: list[tuple[float, list[str], list[str], dict[str, np.ndarray]]] = []
        self._file = RowGroupWriter(path) if path is not None else None

    def sample(self, t: float, values: dict[str, np.ndarray]) -> None:
        k = self.fill
        self.times[k] = t
        for f in TRACK_FIELDS:
            self.buf[f][k] = values[f]
        self.fill += 1
        if self.fill == CHUNK_SAMPLES:
            self._flush()

    def sample_ships(self, t: float, names: list[str], classes: list[str],
                     values: dict[str, np.ndarray]) -> None:
        """The ships' rows of the sample at t (call it before `sample` of the same t)."""
        if self._file is not None and names:
            self.ships.append((t, names, classes, values))

    def _flush(self) -> None:
        k, self.fill = self.fill, 0
        ships, self.ships = self.ships, []
        if self._file is None or k == 0:
            return
        t = np.concatenate([np.repeat(self.times[:k], self.n)]
                           + [np.full(len(names), st) for st, names, _, _ in ships])
        ship_names = [x for _, names, _, _ in ships for x in names]
        ship_classes = [x for _, _, classes, _ in ships for x in classes]
        vessel_dict = list(dict.fromkeys([*self.ids, *ship_names]))
        class_dict = list(dict.fromkeys([*self.classes, *ship_classes]))
        at = {v: i for i, v in enumerate(vessel_dict)}
        cat = {c: i for i, c in enumerate(class_dict)}
        ours = np.tile(np.arange(self.n, dtype=np.int32), k)
        vessel = np.concatenate((ours, np.array([at[x] for x in ship_names], dtype=np.int32)))
        kind = np.concatenate((np.tile(np.array([cat[c] for c in self.classes], dtype=np.int32),
                                       k), np.array([cat[c] for c in ship_classes],
                                                    dtype=np.int32)))
        cols = {"t": pa.array(t),
                "vessel": pa.DictionaryArray.from_arrays(vessel, pa.array(vessel_dict,
                                                                          type=pa.string())),
                "class": pa.DictionaryArray.from_arrays(kind, pa.array(class_dict,
                                                                       type=pa.string()))}
        for f in TRACK_FIELDS:
            col = np.concatenate([self.buf[f][:k].reshape(-1)]
                                 + [v.get(f, np.full(len(names), SHIP_EMPTY.get(f, np.nan)))
                                    for _, names, _, v in ships])
            cols[f] = pa.array(col.astype(np.int32) if f == "active_waypoint" else col)
            if f == "y":
                lat, lon = self.origin.to_geodetic(cols["x"].to_numpy(), col)
                cols["lat"], cols["lon"] = pa.array(lat), pa.array(lon)
        self._file.write(pa.table(cols))

    def close(self) -> None:
        self._flush()
        if self._file is not None:
            self._file.close()


class LinkRecorder:
    """links.parquet: one row per Wi-Fi datagram (the LOG_* columns of links.network's
    records), written in row groups as they fill, so a long networked run keeps no history
    in memory."""

    CHUNK = 65_536

    def __init__(self, path: Path | None, link_names: list[str]):
        self.names = np.array(link_names, dtype=object)
        self.chunks: list[np.ndarray] = []
        self.rows = 0
        self._file = RowGroupWriter(path) if path is not None else None

    def extend(self, records: np.ndarray) -> None:
        if self._file is not None:
            self.chunks.append(records)
            self.rows += len(records)
            if self.rows >= self.CHUNK:
                self._flush()

    def _flush(self) -> None:
        chunks, self.chunks, self.rows = self.chunks, [], 0
        if self._file is None or (not chunks and self._file.opened):
            return  # an empty run still gets a file with the schema
        r = np.concatenate(chunks) if chunks else np.zeros((0, len(LogField)))
        self._file.write(pa.table({
            "t": pa.array(r[:, LogField.T], pa.float64()),
            "link": pa.array(self.names[r[:, LogField.LINK].astype(np.int64)], pa.string()),
            "distance_m": pa.array(r[:, LogField.DISTANCE], pa.float64()),
            "rssi_dbm": pa.array(r[:, LogField.RSSI], pa.float64()),
            "snr_db": pa.array(r[:, LogField.SNR], pa.float64()),
            "delivered": pa.array(r[:, LogField.DELIVERED] != 0, pa.bool_()),
            "latency_ms": pa.array(r[:, LogField.LATENCY] * 1000, pa.float64()),
            "attempts": pa.array(r[:, LogField.ATTEMPTS].astype(np.int32), pa.int32())}))

    def close(self) -> None:
        self._flush()
        if self._file is not None:
            self._file.close()


class EventLog:
    """events.jsonl: one JSON object per line with at least t (s), type and vessel."""

    FLUSH_S = 1.0  # wall seconds: what a kill can lose of the events

    def __init__(self, path: Path | None):
        self._file: IO[str] | None = path.open("w", encoding="utf-8") if path else None
        self._flushed = time.monotonic()
        self.counts: dict[str, int] = {}
        self.watchers: list[Callable[[float, str, str, dict], None]] = []

    def watch(self, watcher: Callable[[float, str, str, dict], None]) -> None:
        """watcher(t, kind, vessel, fields) for every event from now on (benches count)."""
        self.watchers.append(watcher)

    def emit(self, t: float, kind: str, vessel: str, **fields) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        for watcher in self.watchers:
            watcher(t, kind, vessel, fields)
        if self._file is not None:
            record = {"t": round(t, 6), "type": kind, "vessel": vessel, **fields}
            try:
                self._file.write(json.dumps(record, separators=(",", ":")) + "\n")
            except OSError as exc:
                raise WriteError("events.jsonl", exc) from None

    def keep(self) -> None:
        """What was emitted to the disk, at most every FLUSH_S of the wall clock."""
        if self._file is not None and time.monotonic() - self._flushed > self.FLUSH_S:
            try:
                self._file.flush()
            except OSError as exc:
                raise WriteError("events.jsonl", exc) from None
            self._flushed = time.monotonic()

    def close(self) -> None:
        """Closed (what is buffered written, or given up when the disk is full)."""
        if self._file is not None:
            f, self._file = self._file, None
            try:
                f.close()
            except OSError as exc:
                raise WriteError("events.jsonl", exc) from None


class SensorErrors:
    """Per sensor-carrying vessel: what its sensors say against the truth, at every track
    sample where they say it (NaN: nothing now), for metrics.json: the IMU heading's and the
    GPS course's error against the true heading, the last GPS fix's distance from the true
    position."""

    NAMES = ("heading_error_imu_{}_deg", "heading_error_gps_course_{}_deg",
             "gps_position_error_{}_m")

    def __init__(self, n: int):
        self.sq = np.zeros((3, n))
        self.max = np.zeros((3, n))
        self.count = np.zeros((3, n))

    def add(self, readings: np.ndarray, true_heading_deg: np.ndarray, true_north: np.ndarray,
            true_east: np.ndarray) -> None:
        """readings (4, n): each vessel's IMU heading and GPS course (deg), its last fix
        north and east (m) now."""
        error = np.empty((3, readings.shape[1]))
        error[:2] = np.abs((readings[:2] - true_heading_deg + 180.0) % 360.0 - 180.0)
        error[2] = np.hypot(readings[2] - true_north, readings[3] - true_east)
        seen = np.isfinite(error)
        error = np.where(seen, error, 0.0)
        self.sq += error * error
        np.maximum(self.max, error, out=self.max)
        self.count += seen

    def metrics(self, k: int) -> dict[str, float]:
        """Vessel k's entries: each name's rms and max."""
        out = {}
        for s, name in enumerate(self.NAMES):
            n = self.count[s, k]
            if n:
                out[name.format("rms")] = round(float(np.sqrt(self.sq[s, k] / n)), 3)
                out[name.format("max")] = round(float(self.max[s, k]), 3)
        return out


class MetricSum(Fields):
    """Per-vessel accumulators of the metrics, one column per vessel."""

    SPEED_SUM = "m/s", "speed over ground, summed over steps"
    XTE_SUM = "m", "cross-track error, summed over the steps on a leg"
    XTE_MAX = "m", "largest cross-track error"
    XTE_STEPS = "-", "steps on a leg"
    FOLLOW_SUM = "m", "distance to the leader, summed over steps"
    SETTLED_SUM = "m", "distance to the leader, summed over the steps after the settling time"
    SETTLED_STEPS = "-", "steps after the settling time"
    RETURN_T = "s", "when the link came back from an outage not yet recovered from (NaN: none)"
    RECOVERY_MAX = "s", "the longest time back to the station after an outage (NaN: none yet)"
    UNRECOVERED = "0/1", "the station was not regained after an outage (so far)"


@njit(cache=True, inline="always")
def _in_band(d, lo, hi, tolerance):
    return (1.0 - tolerance) * lo <= d <= (1.0 + tolerance) * hi


@njit(cache=True, parallel=True)
def _accumulate(m, t, settle_s, band, tolerance, eta, nu, ap_s, ap_i, points):
    for i in prange(eta.shape[0]):  # each vessel's sums on their own: shared among threads
        m[MetricSum.SPEED_SUM, i] += hypot(nu[i, 0], nu[i, 1])
        if ap_i[ApInt.ACTIVE, i] < ap_i[ApInt.COUNT, i]:
            xte = cross_track(i, eta[i, 0], eta[i, 1], ap_s, ap_i, points)
            m[MetricSum.XTE_SUM, i] += xte
            m[MetricSum.XTE_MAX, i] = max(m[MetricSum.XTE_MAX, i], xte)
            m[MetricSum.XTE_STEPS, i] += 1.0
        lead = ap_i[ApInt.LEADER, i]
        if lead >= 0:
            d = hypot(eta[i, 0] - eta[lead, 0], eta[i, 1] - eta[lead, 1])
            m[MetricSum.FOLLOW_SUM, i] += d
            if t >= settle_s:
                m[MetricSum.SETTLED_SUM, i] += d
                m[MetricSum.SETTLED_STEPS, i] += 1.0
            back = m[MetricSum.RETURN_T, i]
            if t >= back and _in_band(d, band[0, i], band[1, i], tolerance):
                took, longest = t - back, m[MetricSum.RECOVERY_MAX, i]
                m[MetricSum.RECOVERY_MAX, i] = took if math.isnan(longest) else max(longest, took)
                m[MetricSum.RETURN_T, i] = np.nan


class Metrics:
    """Per-vessel accumulators, updated every step; summary() gives the metrics.json entries.

    A follower's station-keeping is judged on its distance to the leader against its station
    band (stations: per follower, the closest and farthest station distance; one distance
    unless link-aware): held when the mean after settle_s is within tolerance (a fraction) of
    the band, and recovered from an outage of its link (outage_ends: per vessel, the ends of
    its link's outages) when the distance is first back within tolerance after the outage's
    end."""

    def __init__(self, ids: list[str], stations: dict[int, tuple[float, float]],
                 settle_s: float = 60.0, tolerance: float = 0.2,
                 outage_ends: dict[int, list[float]] | None = None):
        n = len(ids)
        self.ids = ids
        self.steps = 0
        self.settle_s, self.tolerance = settle_s, tolerance
        self.table = MetricSum.zeros(n)
        self.table[[MetricSum.RETURN_T, MetricSum.RECOVERY_MAX]] = np.nan
        self.outage_ends = sorted((end, i) for i, ends in (outage_ends or {}).items()
                                  for end in ends)
        self.had_outage = {i for _, i in self.outage_ends}
        self.band = np.zeros((2, n))
        for i, band in stations.items():
            self.band[:, i] = band
        self.reached = np.zeros(n, dtype=np.int64)
        self.missed = np.zeros(n, dtype=np.int64)
        self.contacts = np.zeros(n, dtype=np.int64)

    def update(self, t: float, eta: np.ndarray, nu: np.ndarray, autopilot) -> None:
        self.steps += 1
        while self.outage_ends and t >= self.outage_ends[0][0]:
            end, i = self.outage_ends.pop(0)
            m = self.table
            if not math.isnan(m[MetricSum.RETURN_T, i]):  # the outage before: not regained
                m[MetricSum.UNRECOVERED, i] = 1.0
            m[MetricSum.RETURN_T, i] = end
        _accumulate(self.table, t, self.settle_s, self.band, self.tolerance, eta, nu,
                    autopilot.state, autopilot.ints, autopilot.points)

    def summary(self, waypoints_total: np.ndarray, followers: np.ndarray) -> dict[str, dict]:
        out = {}
        steps = max(self.steps, 1)
        m = self.table
        is_follower = set(followers.tolist())
        for i, vid in enumerate(self.ids):
            entry = {
                "waypoints_total": int(waypoints_total[i]),
                "waypoints_reached": int(self.reached[i]),
                "waypoints_missed": int(self.missed[i]),
                "max_cross_track_m": float(m[MetricSum.XTE_MAX, i]),
                "mean_cross_track_m": float(m[MetricSum.XTE_SUM, i] / max(m[MetricSum.XTE_STEPS,
                                                                            i], 1.0)),
                "mean_speed_mps": float(m[MetricSum.SPEED_SUM, i] / steps),
                "contacts": int(self.contacts[i]),
            }
            if i in is_follower:
                entry.update(self._station(i, steps))
            out[vid] = entry
        return out

    def _station(self, i: int, steps: int) -> dict[str, float | None]:
        m = self.table
        entry: dict[str, float | None] = {
            "mean_follow_distance_m": float(m[MetricSum.FOLLOW_SUM, i] / steps)}
        settled = m[MetricSum.SETTLED_STEPS, i]
        if settled:
            mean = float(m[MetricSum.SETTLED_SUM, i] / settled)
            entry["mean_follow_distance_settled_m"] = mean
            entry["station_held"] = float(_in_band(mean, *self.band[:, i], self.tolerance))
        if i in self.had_outage:
            unrecovered = m[MetricSum.UNRECOVERED, i] or not math.isnan(m[MetricSum.RETURN_T, i])
            entry["station_recovery_s"] = (None if unrecovered
                                           else float(m[MetricSum.RECOVERY_MAX, i]))
        return entry
