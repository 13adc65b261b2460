"""The building blocks of the scenario's schema that every subsystem's section uses: a strict
model (unknown keys and NaN refused) and a HOST:PORT on loopback."""

from __future__ import annotations

import socket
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
