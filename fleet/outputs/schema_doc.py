"""docs/scenarios.md's reference, generated from the scenario's JSON Schema (pydantic's
`model_json_schema()`): one table per section, each field with its type, default, limits and
meaning, as the schema declares them once (the model's Field).

    python -m fleet.outputs.schema_doc docs/scenarios.md      (make docs; a test keeps it current)
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from fleet.config.scenario import Scenario
from fleet.outputs.tables_doc import splice

BEGIN = "<!-- the reference: begin (python -m fleet.outputs.schema_doc docs/scenarios.md) -->"
END = "<!-- the reference: end -->"
LIMITS = (("minimum", ">= {}"), ("exclusiveMinimum", "> {}"), ("maximum", "<= {}"),
          ("exclusiveMaximum", "< {}"), ("minLength", "length >= {}"),
          ("maxLength", "length <= {}"), ("minItems", ">= {} items"),
          ("maxItems", "<= {} items"), ("pattern", "`{}`"))


def scenario_schema() -> dict:
    """The JSON Schema of a scenario file (`fleet schema` writes it)."""
    schema = Scenario.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "fleet scenario"
    return schema


def _ref(prop: dict) -> str | None:
    return prop["$ref"].rsplit("/", 1)[1] if "$ref" in prop else None


def _type(prop: dict) -> str:
    if (name := _ref(prop)) is not None:
        return f"[{name}](#{name.lower()})"
    if "anyOf" in prop:
        return " or ".join(_type(p) for p in prop["anyOf"])
    if "enum" in prop:
        return " \\| ".join(f"`{json.dumps(v)}`" for v in prop["enum"])
    if "const" in prop:
        return f"`{json.dumps(prop['const'])}`"
    kind = prop.get("type")
    if kind == "array":
        if "prefixItems" in prop:
            return "[" + ", ".join(_type(p) for p in prop["prefixItems"]) + "]"
        return f"list of {_type(prop.get('items', {}))}"
    if kind == "object":
        return f"map of {_type(prop.get('additionalProperties', {}))}"
    if kind == "null":
        return "null"
    return prop.get("format", kind or "any")


def _default(prop: dict, required: bool) -> str:
    if required:
        return "required"
    if "default" not in prop:
        return ""
    d = prop["default"]
    if isinstance(d, dict):
        return "its defaults" if d else "{}"
    text = json.dumps(d)
    return f"`{text}`" if len(text) <= 40 else "(see the type)"


def _limits(prop: dict) -> str:
    found = [fmt.format(prop[k]) for k, fmt in LIMITS if k in prop]
    for p in prop.get("anyOf", []):
        found += [fmt.format(p[k]) for k, fmt in LIMITS if k in p]
    return ", ".join(found)


def _models_in_order(schema: dict) -> list[tuple[str, str]]:
    """Every section's model, with where it first appears (a field path), root first."""
    defs = schema["$defs"]
    out, seen, todo = [], set(), [("Scenario", "(top level)", schema)]
    while todo:
        name, where, model = todo.pop(0)
        if name in seen:
            continue
        seen.add(name)
        out.append((name, where))
        for field, prop in model.get("properties", {}).items():
            path = field if where == "(top level)" else f"{where}.{field}"
            stack = [prop]
            while stack:
                p = stack.pop()
                if (ref := _ref(p)) is not None:
                    todo.append((ref, path, defs[ref]))
                stack += p.get("anyOf", [])
                for key in ("items", "additionalProperties"):
                    if isinstance(p.get(key), dict):
                        stack.append(p[key])
                stack += p.get("prefixItems", [])
    return out


def render() -> str:
    schema = scenario_schema()
    defs = {**schema["$defs"], "Scenario": schema}
    parts = []
    for name, where in _models_in_order(schema):
        model = defs[name]
        required = set(model.get("required", []))
        doc = " ".join(model.get("description", "").split()) if name != "Scenario" else \
            "The whole file."
        parts.append(f"### {name}\n\n`{where}`: {doc}\n")
        rows = ["| field | type | default | limits | meaning |", "|---|---|---|---|---|"]
        for field, prop in model.get("properties", {}).items():
            meaning = " ".join(prop.get("description", "").split()).replace("|", "\\|")
            rows.append(f"| `{field}` | {_type(prop)} | {_default(prop, field in required)} "
                        f"| {_limits(prop)} | {meaning} |")
        parts.append("\n".join(rows) + "\n")
    return "\n".join(parts)


def regenerate(doc: Path) -> None:
    doc.write_text(splice(doc.read_text(), render(), BEGIN, END))


if __name__ == "__main__":
    regenerate(Path(sys.argv[1]))
