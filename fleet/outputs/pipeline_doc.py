"""docs/architecture.md's drawing of one world step, from fleet.loop.PIPELINE and the stages'
own classes (every stage class of the three packages, found by its name).

    python -m fleet.outputs.pipeline_doc docs/architecture.md      (make docs; a test keeps it
                                                                    current)
"""

from __future__ import annotations

import inspect
import sys
from pathlib import Path

from fleet.loop import PIPELINE, Part
from fleet.outputs.tables_doc import import_all, splice

BEGIN = "<!-- the step: begin (python -m fleet.outputs.pipeline_doc docs/architecture.md) -->"
END = "<!-- the step: end -->"
SERVING = ("mavlink", "nmea0183-in", "station", "foxglove", "pace")  # fleet serve's own


def stage_classes() -> dict[str, list[type]]:
    """The classes that declare each stage name (a Part subclass with a name of PIPELINE's;
    fleet.loop.Callback's stages are named where they are added)."""
    import_all()
    found: dict[str, list[type]] = {}
    todo = list(Part.__subclasses__())
    while todo:
        cls = todo.pop()
        todo += cls.__subclasses__()
        if cls.name:
            found.setdefault(cls.name, []).append(cls)
    return found


def _where(cls: type) -> str:
    return f"`{inspect.getmodule(cls).__name__}.{cls.__qualname__}`"


def render() -> str:
    classes = stage_classes()
    names = [name for name, _ in PIPELINE]
    run = [n for n in names if n not in SERVING]
    flow = ("```\nstep(t):  " + " -> ".join(run[:3]) + "  (the world's time is t + dt from here)\n"
            "          -> " + " -> ".join(run[3:]) + "\nfleet serve, after them:  "
            + " -> ".join(SERVING) + "\n```\n")
    rows = ["| # | stage | what it does | where |", "|---|---|---|---|"]
    for k, (name, what) in enumerate(PIPELINE, 1):
        where = ", ".join(sorted(_where(c) for c in classes.get(name, []))) \
            or "a `fleet.loop.Callback`, added by fleet/apps/serve.py"
        rows.append(f"| {k} | {name} | {what} | {where} |")
    return flow + "\n" + "\n".join(rows) + "\n"


def regenerate(doc: Path) -> None:
    doc.write_text(splice(doc.read_text(), render(), BEGIN, END))


if __name__ == "__main__":
    regenerate(Path(sys.argv[1]))
