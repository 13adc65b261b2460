"""Shared helpers: build scenarios from YAML text, run them in memory or into a folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from fleet.run import Run, run_scenario
from fleet.scenario import Scenario, parse_scenario

ROOT = Path(__file__).resolve().parent.parent


def scenario(text: str) -> Scenario:
    return parse_scenario(text, "<test>")


def run_in_memory(text: str, duration: float | None = None):
    sc = scenario(text)
    return run_scenario(sc, None, duration=duration)


@pytest.fixture
def make_run():
    def _make(text: str) -> Run:
        return Run(scenario(text), None)

    return _make


@pytest.fixture
def root() -> Path:
    return ROOT
