"""What a run leaves behind: tracks (Parquet), events (JSON lines) and metrics.

Tracks are sampled every `track_interval_s` into preallocated chunks; a full chunk is written
out as one Parquet row group, so memory and per-step cost stay flat however long the run.
Events are written as they happen. Both are flushed when a run ends, however it ends.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from fleet.geo import Origin

TRACK_FIELDS = ("x", "y", "psi", "u", "v", "r", "sog", "throttle", "steering",
                "active_waypoint", "desired_speed")
CHUNK_SAMPLES = 256


class TrackRecorder:
    """Samples (time, vessel) rows; writes tracks.parquet if given a path."""

    def __init__(self, ids: list[str], origin: Origin, path: Path | None):
        self.ids = ids
        self.n = len(ids)
        self.origin = origin
        self.path = path
        self.buf = {f: np.zeros((CHUNK_SAMPLES, self.n)) for f in TRACK_FIELDS}
        self.times = np.zeros(CHUNK_SAMPLES)
        self.fill = 0
        self.samples = 0
        self._writer: pq.ParquetWriter | None = None
        self._vessel_col = pa.DictionaryArray.from_arrays(
            pa.array(np.tile(np.arange(self.n, dtype=np.int32), CHUNK_SAMPLES)),
            pa.array(ids, type=pa.string()))

    def sample(self, t: float, values: dict[str, np.ndarray]) -> None:
        k = self.fill
        self.times[k] = t
        for f in TRACK_FIELDS:
            self.buf[f][k] = values[f]
        self.fill += 1
        self.samples += 1
        if self.fill == CHUNK_SAMPLES:
            self._flush()

    def _flush(self) -> None:
        k, self.fill = self.fill, 0
        if self.path is None or k == 0:
            return
        x = self.buf["x"][:k].reshape(-1)
        y = self.buf["y"][:k].reshape(-1)
        lat, lon = self.origin.to_geodetic(x, y)
        cols = {
            "t": pa.array(np.repeat(self.times[:k], self.n)),
            "vessel": self._vessel_col.slice(0, k * self.n),
        }
        for f in TRACK_FIELDS:
            col = self.buf[f][:k].reshape(-1)
            cols[f] = pa.array(col.astype(np.int32) if f == "active_waypoint" else col)
            if f == "y":
                cols["lat"], cols["lon"] = pa.array(lat), pa.array(lon)
        table = pa.table(cols)
        if self._writer is None:
            self._writer = pq.ParquetWriter(self.path, table.schema, compression="zstd")
        self._writer.write_table(table)

    def close(self) -> None:
        self._flush()
        if self._writer is not None:
            self._writer.close()
            self._writer = None


class EventLog:
    """events.jsonl: one JSON object per line with at least t (s), type and vessel."""

    def __init__(self, path: Path | None):
        self._file: IO[str] | None = path.open("w", encoding="utf-8") if path else None
        self.counts: dict[str, int] = {}

    def emit(self, t: float, kind: str, vessel: str, **fields) -> None:
        self.counts[kind] = self.counts.get(kind, 0) + 1
        if self._file is not None:
            record = {"t": round(t, 6), "type": kind, "vessel": vessel, **fields}
            self._file.write(json.dumps(record, separators=(",", ":")) + "\n")

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


class Metrics:
    """Per-vessel accumulators; summary() gives the metrics.json entries."""

    def __init__(self, ids: list[str], followers: np.ndarray, leaders: np.ndarray):
        n = len(ids)
        self.ids = ids
        self.followers, self.leaders = followers, leaders
        self.steps = 0
        self.xte_sum = np.zeros(n)
        self.xte_max = np.zeros(n)
        self.xte_steps = np.zeros(n, dtype=np.int64)
        self.speed_sum = np.zeros(n)
        self.follow_sum = np.zeros(followers.size)
        self.reached = np.zeros(n, dtype=np.int64)
        self.missed = np.zeros(n, dtype=np.int64)
        self.contacts = np.zeros(n, dtype=np.int64)

    def update(self, pos: np.ndarray, sog: np.ndarray, xte: np.ndarray,
               has_target: np.ndarray) -> None:
        self.steps += 1
        self.speed_sum += sog
        self.xte_sum += xte
        self.xte_steps += has_target
        np.maximum(self.xte_max, xte, out=self.xte_max)
        if self.followers.size:
            d = pos[self.followers] - pos[self.leaders]
            self.follow_sum += np.hypot(d[:, 0], d[:, 1])

    def summary(self, waypoints_total: np.ndarray) -> dict[str, dict]:
        out = {}
        steps = max(self.steps, 1)
        follow_mean = dict(zip(self.followers.tolist(), (self.follow_sum / steps).tolist(),
                               strict=True))
        for i, vid in enumerate(self.ids):
            entry = {
                "waypoints_total": int(waypoints_total[i]),
                "waypoints_reached": int(self.reached[i]),
                "waypoints_missed": int(self.missed[i]),
                "max_cross_track_m": float(self.xte_max[i]),
                "mean_cross_track_m": float(self.xte_sum[i] / max(self.xte_steps[i], 1)),
                "mean_speed_mps": float(self.speed_sum[i] / steps),
                "contacts": int(self.contacts[i]),
            }
            if i in follow_mean:
                entry["mean_follow_distance_m"] = float(follow_mean[i])
            out[vid] = entry
        return out
