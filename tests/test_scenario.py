"""Scenario files: errors name file, line and field; shipped scenarios validate."""

import subprocess
import sys
import time

import pytest
import yaml
from conftest import ROOT
from hypothesis import given, settings
from hypothesis import strategies as st

from fleet.config.scenario import ScenarioError, load_scenario, mavlink_sysids, parse_scenario

BAD = """\
name: bad
duration: 60
vessels:
  - id: eb
    type: egoboat
    route:
      waypoints: [[100, 0]]
  - id: rr
    type: rescuerunner
    autopilot:
      r_a_m: -1
      v_max_mps: 5
      colour: red
"""


def problems(text: str) -> list[str]:
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(text, "bad.yaml")
    return exc.value.problems


def test_errors_name_file_line_and_field():
    found = problems(BAD)
    assert "bad.yaml:11: vessels[1].autopilot.r_a_m: Input should be greater than 0" in found
    assert "bad.yaml:13: vessels[1].autopilot.colour: unknown field" in found


def test_unknown_type_lists_the_known_ones():
    (p,) = problems(BAD.replace("type: egoboat", "type: jetski").replace("r_a_m: -1", "r_a_m: 1")
                    .replace("      colour: red\n", ""))
    assert p.startswith("bad.yaml:5: vessels[0].type: unknown vessel type 'jetski'")
    assert "egoboat, rescuerunner" in p


def test_missing_required_field():
    (p,) = problems("name: x\nvessels: []\n")
    assert p == "bad.yaml:1: duration: required field is missing"


def test_cross_references_are_checked():
    text = BAD.replace("r_a_m: -1", "r_a_m: 1").replace("      colour: red\n", "") + \
        "    follow: {leader: nobody}\n"
    (p,) = problems(text.replace("    autopilot:\n      r_a_m: 1\n      v_max_mps: 5\n", "", 1))
    assert p.startswith("bad.yaml:") and "vessels[1].follow.leader: no vessel with id 'nobody'" in p


def test_route_and_follow_together_is_an_error():
    text = """name: x
duration: 5
vessels:
  - {id: a, type: egoboat, route: {waypoints: [[1, 1]]}}
  - id: b
    type: rescuerunner
    route: {waypoints: [[1, 1]]}
    follow: {leader: a}
"""
    (p,) = problems(text)
    assert p == "bad.yaml:8: vessels[1].follow: give a route or a follow target, not both"


def test_follow_cycles_and_duplicate_ids_are_errors():
    text = """name: x
duration: 5
vessels:
  - {id: a, type: rescuerunner, follow: {leader: b}}
  - {id: b, type: rescuerunner, follow: {leader: a}}
  - {id: b, type: egoboat}
"""
    found = problems(text)
    assert any("duplicate vessel id 'b'" in p for p in found)
    assert any("follow cycle" in p for p in found)


def test_mavlink_sysids_are_unique_and_fill_up_from_one():
    text = """name: x
duration: 5
vessels:
  - {id: a, type: rescuerunner, sysid: 2}
  - {id: b, type: rescuerunner}
  - {id: c, type: rescuerunner, sysid: 2}
"""
    assert any("sysid 2 is given to more than one vessel" in p for p in problems(text))
    ok = parse_scenario(text.replace("  - {id: c, type: rescuerunner, sysid: 2}\n", ""), "<t>")
    assert mavlink_sysids(ok.all_vessels()) == [2, 1]


def test_yaml_syntax_error_has_a_line():
    (p,) = problems("name: x\nduration: [1,\n")
    assert p.startswith("bad.yaml:3: yaml:")


def test_geodetic_waypoints_resolve_to_ned():
    sc = parse_scenario("""name: geo
duration: 5
origin: {lat: 57.0, lon: 11.0}
vessels:
  - id: a
    type: rescuerunner
    route: {waypoints: [{lat: 57.001, lon: 11.0}, {x: 5, y: 6}, [7, 8]]}
""")
    from fleet.config.scenario import route_ned

    r = route_ned(sc.vessels[0], sc.origin_frame())
    assert r[0, 0] == pytest.approx(111.4, abs=0.5) and abs(r[0, 1]) < 1e-6
    assert r[1].tolist() == [5, 6] and r[2].tolist() == [7, 8]


def test_groups_expand_with_prefixed_ids_and_local_leaders():
    sc = load_scenario(ROOT / "scenarios" / "large_fleet.yaml")
    vessels = sc.all_vessels()
    assert len(vessels) >= 400
    followers = [v for v in vessels if v.follow is not None]
    ids = {v.id for v in vessels}
    assert all(v.follow.leader in ids and v.follow.leader.split("-")[0] == v.id.split("-")[0]
               for v in followers)


def test_copies_of_a_geodetic_group_land_on_their_own_grid_cells():
    sc = parse_scenario("""name: geo-group
duration: 5
origin: {lat: 57.0, lon: 11.0}
groups:
  - count: 3
    id_prefix: g
    spacing_m: 400
    columns: 3
    vessels:
      - id: rr
        type: rescuerunner
        start: {lat: 57.0005, lon: 11.0}
        route: {waypoints: [{lat: 57.001, lon: 11.0}, [100, 0]]}
""")
    from fleet.config.scenario import route_ned, start_ned

    origin = sc.origin_frame()
    vessels = sc.all_vessels()
    starts = [start_ned(v.start, origin) for v in vessels]
    firsts = [route_ned(v, origin)[0] for v in vessels]
    for k in range(3):  # copy k is k columns east: 400 m a column
        assert starts[k][0] == pytest.approx(55.7, abs=0.5)
        assert starts[k][1] == pytest.approx(400.0 * k, abs=1e-4)  # a round trip through WGS84
        assert firsts[k][1] == pytest.approx(400.0 * k, abs=1e-4)
        assert vessels[k].start.lat is not None  # still geodetic, as written
        assert route_ned(vessels[k], origin)[1].tolist() == [100.0, 400.0 * k]


def test_a_start_with_both_x_y_and_lat_lon_is_refused():
    (p,) = problems("""name: both
duration: 5
vessels:
  - id: rr
    type: rescuerunner
    start: {x: 10, y: 0, lat: 57.0, lon: 11.0}
""")
    assert p.startswith("bad.yaml:6: vessels[0].start: ")
    assert "not both" in p


def test_every_shipped_scenario_validates():
    files = sorted((ROOT / "scenarios").rglob("*.yaml"))
    assert len(files) >= 14
    out = subprocess.run([sys.executable, "-m", "fleet", "validate", *map(str, files)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.count(": ok") == len(files)


def test_validate_exits_2_without_a_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD)
    out = subprocess.run([sys.executable, "-m", "fleet", "validate", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert f"{bad}:11: vessels[1].autopilot.r_a_m:" in out.stderr


SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
                    st.text(max_size=5))
FIELDS = st.sampled_from(["name", "duration", "dt", "vessels", "id", "type", "route",
                          "waypoints", "follow", "leader", "autopilot", "r_a_m", "start",
                          "groups", "count", "x", "y", "lat", "bogus"])
DOCUMENTS = st.recursive(SCALARS, lambda kids: st.one_of(
    st.lists(kids, max_size=4), st.dictionaries(FIELDS, kids, max_size=5)), max_leaves=25)


@settings(max_examples=300, deadline=None)
@given(DOCUMENTS)
def test_any_document_is_a_scenario_or_a_located_error(doc):
    """Whatever the YAML holds, the loader answers with a scenario or FILE:LINE: problems."""
    text = yaml.safe_dump(doc)
    try:
        parse_scenario(text, "f.yaml")
    except ScenarioError as exc:
        assert exc.problems
        assert all(p.startswith("f.yaml:") and p.count(": ") >= 2 for p in exc.problems)


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=200))
def test_any_text_is_a_scenario_or_a_located_error(text):
    try:
        parse_scenario(text, "f.yaml")
    except ScenarioError as exc:
        assert exc.problems
        assert all(p.startswith("f.yaml:") for p in exc.problems)


def test_networked_vessels_are_checked():
    found = problems("""name: x
duration: 5
vessels:
  - {id: eb, type: egoboat, control_loop: networked}
  - {id: rr, type: rescuerunner, controller: {mode: manual}}
  - id: rr2
    type: rescuerunner
    follow: {leader: eb, distance_m: 25, link_aware: {min_distance_m: 10}}
links: {router: nowhere, per_link: {ghost: {model: fixed}}}
""")
    assert any("vessels[2].follow.link_aware: follow.link_aware applies to networked "
               "followers only" in p for p in found)
    assert any("vessels[0].control_loop: only a rescuerunner" in p for p in found)
    assert any("vessels[1].controller: controller modes apply to networked" in p for p in found)
    assert any("links.router: no vessel with id 'nowhere'" in p for p in found)
    assert any("links.per_link.ghost: no vessel with id 'ghost'" in p for p in found)


def test_docs_scenarios_md_reference_is_the_rendering_of_the_schema():
    from fleet.outputs.schema_doc import BEGIN, END, render

    doc = (ROOT / "docs" / "scenarios.md").read_text()
    assert doc.split(BEGIN, 1)[1].split(END, 1)[0] == "\n" + render(), \
        "docs/scenarios.md is stale: python -m fleet.outputs.schema_doc docs/scenarios.md"


def test_the_docs_annotated_example_is_a_valid_scenario():
    doc = (ROOT / "docs" / "scenarios.md").read_text()
    example = doc.split("## At a glance", 1)[1].split("```yaml\n", 1)[1].split("```", 1)[0]
    sc = parse_scenario(example, "docs/scenarios.md")
    assert sc.schema_version == 1 and len(sc.all_vessels()) == 2 + 2 * 250


def test_every_field_of_the_schema_says_what_it_is():
    from fleet.outputs.schema_doc import scenario_schema

    schema = scenario_schema()
    sections = {**schema["$defs"], "Scenario": schema}
    bare = [f"{name}.{field}" for name, model in sections.items()
            for field, prop in model.get("properties", {}).items() if not prop.get("description")]
    assert not bare, f"fields without a description: {bare}"


def test_fleet_schema_checks_the_shipped_scenarios_as_an_editor_would(tmp_path):
    import json

    import jsonschema

    out = tmp_path / "scenario.schema.json"
    done = subprocess.run([sys.executable, "-m", "fleet", "schema", "--out", str(out)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    schema = json.loads(out.read_text())
    checker = jsonschema.Draft202012Validator(schema, format_checker=jsonschema.FormatChecker())
    for path in sorted((ROOT / "scenarios").rglob("*.yaml")):
        doc = yaml.safe_load(path.read_text())
        assert not list(checker.iter_errors(doc)), path
    bad = yaml.safe_load(BAD)
    errors = {tuple(e.absolute_path) for e in checker.iter_errors(bad)}
    assert ("vessels", 1, "autopilot", "r_a_m") in errors  # out of range
    assert ("vessels", 1, "autopilot") in errors  # colour: not a field


def test_a_later_schema_version_is_refused_with_its_line():
    [p] = problems("name: v\nduration: 5\nschema_version: 2\n")
    assert p.startswith("bad.yaml:3: schema_version: ")


def validate(*paths, timeout=60):
    return subprocess.run([sys.executable, "-m", "fleet", "validate", *map(str, paths)],
                          capture_output=True, text=True, timeout=timeout)


def test_input_past_its_limits_is_refused_at_its_line_before_it_is_read_whole(tmp_path):
    cases = {
        "dup.yaml": ("name: x\nduration: 240\nduration: 5\n",
                     ":3: yaml: 'duration' is given twice (first at line 2)"),
        "deep.yaml": ("name: x\nduration: 5\ndescription: " + "[" * 50_000 + "]" * 50_000
                      + "\n", ":1: yaml: nested deeper than 32 levels"),
        "nest.yaml": ("name: x\nduration: 5\ndescription: " + "[" * 40 + "]" * 40 + "\n",
                      ":3: yaml: nested deeper than 32 levels"),
        "seed.yaml": ("name: x\nduration: 5\nseed: " + "9" * 5000 + "\n",
                      ":3: yaml: an integer of 5000 digits"),
        "fleet.yaml": ("name: x\nduration: 5\ngroups:\n  - count: 30000\n    vessels: "
                       "[{id: a, type: rescuerunner}]\n", "more than 25000, the limit"),
        "route.yaml": ("name: x\nduration: 5\nvessels:\n  - id: a\n    type: rescuerunner\n"
                       "    route: {waypoints: [" + ", ".join(["[1, 2]"] * 10_001) + "]}\n",
                       ":6: yaml: waypoints: 10001, more than 10000, the limit"),
    }
    for name, (text, says) in cases.items():
        (tmp_path / name).write_text(text)
        start = time.monotonic()
        out = validate(tmp_path / name)
        assert out.returncode == 2 and "Traceback" not in out.stderr, (name, out.stderr)
        assert says in out.stderr, (name, out.stderr)
        assert time.monotonic() - start < 30, name
    endless = validate("/dev/zero")
    assert endless.returncode == 2 and "larger than 4 MiB" in endless.stderr
    (tmp_path / "land.yaml").write_text("name: x\nduration: 5\ncoastline: /dev/zero\n"
                                        "vessels: [{id: a, type: rescuerunner}]\n")
    land = validate(tmp_path / "land.yaml")
    assert land.returncode == 2 and ":3: coastline:" in land.stderr, land.stderr
