"""`fleet thesis` reproduces the direction of the thesis's simulation results (Table 6.1)."""

import csv
import subprocess
import sys

from conftest import ROOT

from fleet.apps.thesis import COLUMNS


def test_fleet_thesis_reproduces_the_directions(tmp_path):
    res = subprocess.run([sys.executable, "-m", "fleet", "thesis", "--out", str(tmp_path),
                          "--quiet"], capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert res.returncode == 0, res.stderr
    with (tmp_path / "table.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == COLUMNS
    assert [int(r["test"]) for r in rows] == list(range(1, 13))
    missed = {int(r["test"]): int(r["missed"]) for r in rows}
    for r in rows:
        assert int(r["reached"]) + int(r["missed"]) <= int(r["waypoints"])

    def total(tests):
        return sum(missed[t] for t in tests)

    fast, slow = [2, 4, 6, 8, 10, 12], [1, 3, 5, 7, 9, 11]
    assert total(fast) > total(slow)  # more misses at v_max 10 than at 5
    for small, mid, large in ((1, 3, 5), (2, 4, 6), (7, 9, 11), (8, 10, 12)):
        assert missed[small] >= missed[mid] >= missed[large]  # larger r_a, fewer misses
    assert total(range(1, 7)) < total(range(7, 13))  # the circular path is easier
    report = (tmp_path / "report.md").read_text()
    assert "DISAGREES" not in report and report.count("agrees") == 3
    for k in range(1, 13):
        plots = tmp_path / f"test{k:02d}" / "plots"
        assert (plots / "tracks.png").exists() and (plots / "speed-rr.png").exists()
