"""Declared tables: the field-major state that the compiled kernels walk, declared once.

Vessel, board, link and controller state lives in numpy tables, `table[FIELD, column]`, one
column per vessel (or board, link, boat), so that a field is one contiguous row. Each table's
fields are declared once, as the members of a `Fields` subclass, each with its unit and one
line of meaning:

    class LinkState(Fields):
        LAST_T = "s", "when the link last carried a datagram"
        SHADOW_DB = "dB", "slow shadowing, AR(1)"

A member is its field's row index (an IntEnum, which numba compiles to a constant), so kernels
read `s[LinkState.SHADOW_DB, k]`; `len(LinkState)` is the field count, `LinkState.zeros(n)`
the table, and `LinkState.markdown()` the table's rows in docs/tables.md. Names are namespaced
by their table: a board's THROTTLE_PCT and an actuator command's cannot be mixed up.
The few tables laid out record-major (a row per datagram; a row per board for the IMU's,
which a kernel reads a hundred fields of at a time) declare their columns the same way.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class Fields(IntEnum):
    """The fields of one table, in row order; see the module's docstring."""

    def __new__(cls, unit: str, meaning: str):
        index = len(cls.__members__)
        member = int.__new__(cls, index)
        member._value_ = index
        member.unit = unit
        member.meaning = meaning
        return member

    @classmethod
    def zeros(cls, n: int, dtype=np.float64) -> np.ndarray:
        """A (fields, n) table of zeros."""
        return np.zeros((len(cls), n), dtype=dtype)

    @classmethod
    def records(cls, n: int, dtype=np.float64) -> np.ndarray:
        """An (n, fields) table of zeros, record-major: `table[k, FIELD]`, for state that
        compiled code reads one record at a time, many fields of it (the IMU's)."""
        return np.zeros((n, len(cls)), dtype=dtype)

    @classmethod
    def markdown(cls) -> str:
        """The table's fields as Markdown rows: index, name, unit, meaning."""
        rows = [f"### `{cls.__module__}.{cls.__name__}`", "", " ".join(cls.__doc__.split()), "",
                "| row | field | unit | meaning |", "|---|---|---|---|"]
        rows += [f"| {f.value} | `{f.name}` | {f.unit or '-'} | {f.meaning} |" for f in cls]
        return "\n".join(rows) + "\n"


def declared_tables() -> list[type[Fields]]:
    """Every Fields subclass of the modules imported so far, by module and name."""
    out, todo = [], list(Fields.__subclasses__())
    while todo:
        cls = todo.pop()
        out.append(cls)
        todo += cls.__subclasses__()
    return sorted(out, key=lambda c: (c.__module__, c.__name__))
