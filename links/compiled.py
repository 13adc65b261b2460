"""numba for the whole project: where it keeps its compiled kernels, how many threads they use.

Cache: numba's on-disk cache checks only the file of the function it caches, not the files of the
functions it calls and inlines: after an edit to fleet/autopilot/follow.py, control_step in
autopilot.py would keep running the old code. Keying the cache folder on a hash of every
source file of the packages that compile kernels makes any edit a fresh cache.

Threads: the per-vessel kernels (autopilot, physics, metrics) share the vessels among numba's
threads; starting a parallel region costs about 10 us, more than a small fleet's whole step,
so a fleet below PARALLEL_MIN_VESSELS steps on one thread. A sweep runs its runs in parallel
and caps every run at one thread (`cap_threads`).

Leaves: numba counts a reference, atomically, to every array a compiled function is handed or
binds, at every call; for a helper run per datagram or per board that costs more than its work
(an enqueue: 103 ns, 48 without). `leaf` compiles such a helper without the runtime's
reference counting: it must neither allocate nor keep an array (numba refuses to compile one
that does), and its callers hold the arrays it is handed.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

PACKAGES = ("vessels", "fleet", "links")
PARALLEL_MIN_VESSELS = 256
_thread_cap: int | None = None


def leaf(fn):
    """Compile fn (cached) without reference counting; see the module's docstring."""
    return numba.njit(cache=True, _nrt=False)(fn)


def configure_cache() -> None:
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    numba.config.CACHE_DIR = str(base / "fleet-numba" / digest.hexdigest()[:16])


def cap_threads(n: int) -> None:
    """At most n threads for every run in this process from now on."""
    global _thread_cap
    _thread_cap = n
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def use_threads_for(vessels: int) -> None:
    """The threads a world of this many vessels steps on (numba's setting is per thread)."""
    n = numba.config.NUMBA_NUM_THREADS if vessels >= PARALLEL_MIN_VESSELS else 1
    numba.set_num_threads(min(n, _thread_cap or n))
