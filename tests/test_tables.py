"""The tables are declared once (links.table): docs/tables.md is derived from the declarations,
and each declaration gives its fields in row order, each with a unit and a meaning."""

from conftest import ROOT

from fleet.tables_doc import render
from links.arduino import REASONS
from links.table import declared_tables
from vessels.onboard import BoardReject


def test_docs_tables_md_is_the_rendering_of_the_declarations():
    assert (ROOT / "docs" / "tables.md").read_text() == render(), \
        "docs/tables.md is stale: python -m fleet.tables_doc > docs/tables.md"


def test_every_table_declares_its_rows_in_order_with_units_and_meanings():
    render()  # every module imported
    tables = declared_tables()
    assert len(tables) >= 25
    for t in tables:
        assert [f.value for f in t] == list(range(len(t))), t
        assert all(f.unit and f.meaning for f in t), t
        assert t.zeros(3).shape == (len(t), 3)


def test_a_boards_rejects_are_counted_by_the_codecs_reasons_in_order():
    assert [f.name.lower() for f in BoardReject] == list(REASONS)
