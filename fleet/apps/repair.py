"""`fleet repair RUN_DIR`: what a killed run left (SIGKILL, a power cut, a full disk) made a
readable run folder: every Parquet output written from its stream (each whole row group; the
one a kill cut off is lost), the events' cut last line dropped, and metrics.json, which a
killed run never wrote, marked `killed` (docs/outputs.md)."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from fleet.outputs.record import STREAM_SUFFIX, finish_stream


def needs_repair(run_dir: Path) -> bool:
    return any(run_dir.glob("*" + STREAM_SUFFIX))


def repair(run_dir: Path) -> list[str]:
    """Repairs run_dir; what it did, a line each (none: nothing was wrong)."""
    done, last_t = [], None
    for stream in sorted(run_dir.glob("*" + STREAM_SUFFIX)):
        path = stream.with_name(stream.name.removesuffix(STREAM_SUFFIX))
        rows, t = finish_stream(stream, path)
        if path.name == "tracks.parquet":
            last_t = t
        done.append(f"{path.name}: {rows} rows kept" + (f", to t = {t:g} s" if t else ""))
    events = run_dir / "events.jsonl"
    if events.exists():
        data = events.read_bytes()
        if data and not data.endswith(b"\n"):
            events.write_bytes(data[:data.rfind(b"\n") + 1])
            done.append("events.jsonl: its cut last line dropped")
    metrics = run_dir / "metrics.json"
    if not metrics.exists():  # a run writes it as it ends: this one never ended
        sc = _scenario(run_dir)
        kept = f" (kept to t = {last_t:g} s)" if last_t is not None else ""
        metrics.write_text(json.dumps({
            "scenario": sc.get("name"), "seed": sc.get("seed"), "status": "killed",
            "error": f"the run was killed before it ended{kept}; fleet repair made its folder "
                     "readable", "duration_s": last_t}, indent=2) + "\n", encoding="utf-8")
        done.append("metrics.json: written, status killed")
    return done


def _scenario(run_dir: Path) -> dict:
    try:
        doc = yaml.safe_load((run_dir / "scenario.yaml").read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError):
        return {}
    return doc if isinstance(doc, dict) else {}
