"""firmware/core/config.h is the one source of the boards' constants: links.board_config
mirrors every one of them under the same name, and every Python constant is in config.h."""

import re

from conftest import ROOT

from links import board_config

CONST = re.compile(r"const\s+\w+\s+(\w+)\s*=\s*(.+?);", re.S)


def config_h() -> dict[str, int]:
    """config.h's constants, its integer expressions evaluated as C does."""
    text = re.sub(r"//[^\n]*", "", (ROOT / "firmware" / "core" / "config.h").read_text())
    values: dict[str, int] = {}
    for name, expr in CONST.findall(text):
        expr = re.sub(r"\(u?int\d+_t\)", "", expr)  # casts
        expr = re.sub(r"\b(\d+)[uUlL]+\b", r"\1", expr)  # 2L, 10u
        expr = expr.replace("/", "//")  # integer division, as in C for these operands
        values[name] = eval(expr, {}, dict(values))  # names defined above it only
    return values


def test_every_constant_of_config_h_is_mirrored_with_its_value():
    c = config_h()
    assert len(c) >= 15
    python = {k: v for k, v in vars(board_config).items() if k.isupper()}
    assert python == c

