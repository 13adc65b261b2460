"""Where numba keeps its compiled kernels: a folder per version of the sources.

numba's on-disk cache checks only the file of the function it caches, not the files of the
functions it calls and inlines: after an edit to fleet/autopilot/follow.py, control_step in
autopilot.py would keep running the old code. Keying the cache folder on a hash of every
source file of the packages that compile kernels makes any edit a fresh cache.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

PACKAGES = ("vessels", "fleet", "links")


def configure_cache() -> None:
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    numba.config.CACHE_DIR = str(base / "fleet-numba" / digest.hexdigest()[:16])
