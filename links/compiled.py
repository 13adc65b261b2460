"""numba for the whole project: where it keeps its compiled kernels, how many threads they use.

Cache: numba's on-disk cache checks only the file of the function it caches, not the files of the
functions it calls and inlines: after an edit to fleet/autopilot/follow.py, control_step in
autopilot.py would keep running the old code. Keying the cache folder on a hash of every
source file of the packages that compile kernels makes any edit a fresh cache.

Threads: the per-vessel kernels (autopilot, physics, metrics) share the vessels among numba's
threads; starting a parallel region costs about 10 us, more than a small fleet's whole step,
so a fleet below PARALLEL_MIN_VESSELS steps on one thread. A sweep runs its runs in parallel
and caps every run at one thread (`cap_threads`).

Reference counting, the one place this is explained: numba counts a reference, atomically,
to every array a compiled function is handed or binds to a name, at every call, and to every
array of a tuple handed on. For the per-vessel helpers of a loop that costs more than their
work, so they are inlined into their loops (`inline="always"`) and read tables through their
structure (`radio.p[LinkParam.FIELD, k]`) into scalars rather than binding the arrays. The
helpers run per datagram or per board (an enqueue: 103 ns, 48 without) are `leaf`s, compiled
without the runtime's reference counting: a leaf must neither allocate nor keep an array
(numba refuses to compile one that does), and its callers hold the arrays it is handed.
Leaves rely on numba's undocumented `_nrt=False` option; FLEET_NUMBA_NRT=1 in the environment
compiles them as plain `njit` functions instead (the same results, slower: a test holds the
two to identical outputs), which is the switch to use should a numba release drop it.

Same results compiled or not: integer powers are written as products (x ** 2 compiles to
x * x but is pow() in Python), and `hypot` here replaces math.hypot (CPython's own algorithm
differs from the compiled one in the last bit for about one pair in 200).

Checks: NUMBA_BOUNDSCHECK=1 compiles every kernel with bounds checks, NUMBA_DISABLE_JIT=1 runs
them as plain Python (the test command's two extra tiers); both key their own cache folder.
"""

from __future__ import annotations

import hashlib
import math
import os
from contextlib import contextmanager
from pathlib import Path

import numba

PACKAGES = ("vessels", "fleet", "links")
PARALLEL_MIN_VESSELS = 256
_thread_cap: int | None = None


LEAVES_COUNT_REFERENCES = os.environ.get("FLEET_NUMBA_NRT") == "1"


@numba.njit(cache=True, inline="always")
def hypot(x, y):
    """sqrt(x^2 + y^2), the same compiled and in plain Python (see the module's docstring)."""
    return math.sqrt(x * x + y * y)


def leaf(fn):
    """Compile fn (cached) without reference counting; see the module's docstring."""
    if LEAVES_COUNT_REFERENCES:
        return numba.njit(cache=True)(fn)
    return numba.njit(cache=True, _nrt=False)(fn)


def configure_cache() -> None:
    root = Path(__file__).resolve().parent.parent
    digest = hashlib.sha256()
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            digest.update(path.relative_to(root).as_posix().encode())
            digest.update(path.read_bytes())
    # Switches that change the compiled code: their kernels have a cache of their own.
    digest.update(f"{LEAVES_COUNT_REFERENCES} {numba.config.BOUNDSCHECK}".encode())
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    numba.config.CACHE_DIR = str(base / "fleet-numba" / digest.hexdigest()[:16])


def is_cached(kernel) -> bool:
    """Whether numba will load the compiled kernel (a cached njit function) from its cache
    rather than compile it: an index saved from this very source file (numba keys it on the
    file's folder and modification stamp, so a fresh clone compiles anew). True when
    nothing compiles (the reference tier), or when this numba keeps its cache otherwise
    (the index is numba's private API: better silent than wrong)."""
    if numba.config.DISABLE_JIT:
        return True
    try:
        return bool(kernel._cache._cache_file._load_index())
    except AttributeError:
        return True


def cap_threads(n: int) -> None:
    """At most n threads for every run in this process from now on."""
    global _thread_cap
    _thread_cap = n
    numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def use_threads_for(vessels: int) -> None:
    """The threads a world of this many vessels steps on (numba's setting is per thread)."""
    n = numba.config.NUMBA_NUM_THREADS if vessels >= PARALLEL_MIN_VESSELS else 1
    numba.set_num_threads(min(n, _thread_cap or n))


@contextmanager
def threads_kept():
    """Leaves numba's thread count as it found it: for a small world stepped on the side
    (the autopilot's identification runs), which would set it for its own size."""
    threads = numba.get_num_threads()
    try:
        yield
    finally:
        numba.set_num_threads(threads)
