"""Shared helpers: build scenarios from YAML text, run them in memory or into a folder."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from fleet.apps.run import Run, run_scenario
from fleet.config.scenario import Scenario, parse_scenario
from fleet.networked.firmware import AVR_IMAGES, SIMAVR_BRIDGE, SITL

ROOT = Path(__file__).resolve().parent.parent

# `make test` builds the firmware first; a bare pytest without it skips, CI never does.
needs_firmware = pytest.mark.skipif(
    not os.environ.get("CI") and not (SITL.exists() and SIMAVR_BRIDGE.exists()
                                      and all(p.exists() for p in AVR_IMAGES.values())),
    reason="firmware not built: `make firmware` (make test does)")


def scenario(text: str) -> Scenario:
    return parse_scenario(text, "<test>")


def completed(result):
    """result, after checking that its run went the whole way (a blow-up passes no test)."""
    assert result.status == "completed", result.error
    return result


def run_in_memory(text: str, duration: float | None = None):
    return completed(run_scenario(scenario(text), None, duration=duration))


@pytest.fixture
def make_run():
    def _make(text: str) -> Run:
        return Run(scenario(text), None)

    return _make


@pytest.fixture
def root() -> Path:
    return ROOT


def digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def twice(sc: Scenario, folder: Path, duration: float, files: tuple[str, ...]) -> None:
    """Run sc twice into folder/a and folder/b; both must complete the whole duration, and
    every named output must match bit for bit."""
    for name in ("a", "b"):
        result = completed(run_scenario(sc, folder / name, duration=duration, plots=False))
        assert result.steps == round(duration / sc.dt)
    for f in files:
        assert digest(folder / "a" / f) == digest(folder / "b" / f), f


@pytest.fixture
def served(tmp_path):
    """start(scenario_text, vessels, **kw): `fleet serve` as a process (tests/serving.py's
    Served), stopped after the test."""
    from serving import Served  # the MAVLink tests' helpers; pymavlink only where needed

    running = []

    def start(text, vessels, **kw):
        s = Served(text, tmp_path, vessels, **kw)
        running.append(s)
        return s

    yield start
    for s in running:
        s.stop()
