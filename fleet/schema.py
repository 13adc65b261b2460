"""The building blocks of the scenario's schema that every subsystem's section uses: a strict
model (unknown keys and NaN refused), a HOST:PORT on loopback, and the limits of what a
scenario and the files it names may be (docs/scenarios.md, "Limits")."""

from __future__ import annotations

import socket
from pathlib import Path
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def loopback_address(text: str) -> tuple[str, int]:
    """HOST:PORT as a socket's peer: the host by its IPv4 address, which must be on loopback
    (a name such as localhost is resolved), so that replies from it match; ValueError else."""
    host, port = text.rsplit(":", 1)
    if not 0 < int(port) < 65536:
        raise ValueError(f"port out of range: {text!r}")
    try:
        address = socket.gethostbyname(host)
    except OSError:
        raise ValueError(f"no such host: {host!r}") from None
    if not address.startswith("127."):
        raise ValueError(f"{host!r} is {address}, not on loopback (127.x.x.x)")
    return address, int(port)


def _on_loopback(v: str) -> str:
    loopback_address(v)
    return v


# HOST:PORT with a host on loopback (127.x.x.x, or a name such as localhost that resolves to it)
LoopbackHostPort = Annotated[str, Field(pattern=r"^[A-Za-z0-9.-]+:\d{1,5}$"),
                             AfterValidator(_on_loopback)]


MAX_SCENARIO_BYTES = 4 << 20  # a scenario file
MAX_NAMED_FILE_BYTES = 64 << 20  # a file it names: coastline, SUMO net, route file
MAX_DEPTH = 32  # levels of YAML nesting
MAX_VESSELS = 25_000  # with every group expanded
MAX_WAYPOINTS = 10_000  # in one route
MAX_SEED = 2**64 - 1


class TooLarge(ValueError):
    """A file past its limit, refused before it was read whole."""


def read_limited(path: Path, limit: int = MAX_NAMED_FILE_BYTES) -> bytes:
    """path's bytes, at most limit of them: a larger file, or one that never ends (a device,
    a pipe), is TooLarge after limit + 1 bytes, not read whole."""
    with path.open("rb") as f:
        data = f.read(limit + 1)
    if len(data) > limit:
        raise TooLarge(f"larger than {limit >> 20} MiB, the limit (docs/scenarios.md)")
    return data
