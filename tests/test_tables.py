"""The tables are declared once (links.table): docs/tables.md is derived from the declarations,
and each declaration gives its fields in row order, each with a unit and a meaning."""

from conftest import ROOT

from fleet.outputs.tables_doc import render
from links.arduino import REASONS
from links.table import declared_tables
from vessels.onboard import BoardReject


def test_docs_tables_md_is_the_rendering_of_the_declarations():
    assert (ROOT / "docs" / "tables.md").read_text() == render(), \
        "docs/tables.md is stale: python -m fleet.outputs.tables_doc > docs/tables.md"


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


def test_docs_architecture_md_draws_the_step_from_the_pipeline():
    from fleet.outputs.pipeline_doc import BEGIN, END
    from fleet.outputs.pipeline_doc import render as render_step

    doc = (ROOT / "docs" / "architecture.md").read_text()
    assert doc.split(BEGIN, 1)[1].split(END, 1)[0] == "\n" + render_step(), \
        "docs/architecture.md is stale: python -m fleet.outputs.pipeline_doc docs/architecture.md"


def test_a_runs_stages_run_in_the_pipelines_order_and_each_stage_is_declared_once():
    from conftest import scenario

    from fleet.apps.run import Run
    from fleet.loop import ORDER
    from fleet.outputs.pipeline_doc import SERVING, stage_classes

    run = Run(scenario((ROOT / "scenarios" / "loss_study.yaml").read_text()), None)
    names = run.loop.names
    assert names == sorted(names, key=ORDER.index)
    assert {"autopilot", "plant", "exchange", "tracks"} <= set(names)
    run.loop.close()
    declared = stage_classes()
    assert all(len(declared[n]) == 1 for n in ORDER if n not in SERVING[:-1]), declared
