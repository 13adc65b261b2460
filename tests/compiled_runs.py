"""Running a scenario under another compilation setting, in a process of its own (numba reads
its settings once, at import), and comparing run folders byte for byte."""

import os
import subprocess
import sys
from pathlib import Path

from conftest import ROOT, digest

from fleet.config.scenario import dump_scenario, load_scenario

OUTPUTS = ("tracks.parquet", "events.jsonl", "metrics.json", "links.parquet", "can.log")
SWITCHES = ("NUMBA_DISABLE_JIT", "NUMBA_BOUNDSCHECK", "FLEET_NUMBA_NRT")


def without_plots(shipped: str, folder: Path) -> Path:
    """A copy of a shipped scenario (scenarios/...) that draws no pictures."""
    sc = load_scenario(ROOT / "scenarios" / shipped)
    sc = sc.model_copy(update={"outputs": sc.outputs.model_copy(update={"plots": False})})
    path = folder / Path(shipped).name
    path.write_text(dump_scenario(sc), encoding="utf-8")
    return path


def run_in_process(scenario: Path, out: Path, duration: float, **env: str) -> None:
    """`fleet run` of scenario into out, with exactly the switches given in env."""
    environ = {k: v for k, v in os.environ.items() if k not in SWITCHES} | env
    done = subprocess.run([sys.executable, "-m", "fleet", "run", str(scenario), "--out",
                           str(out), "--duration", str(duration), "--quiet"],
                          cwd=ROOT, env=environ, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]


def assert_same_outputs(a: Path, b: Path) -> None:
    compared = 0
    for name in OUTPUTS:
        assert (a / name).exists() == (b / name).exists(), name
        if (a / name).exists():
            assert digest(a / name) == digest(b / name), name
            compared += 1
    assert compared >= 3
