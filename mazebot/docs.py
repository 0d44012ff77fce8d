"""Everything generated from the node declarations: the `mazebot nodes` table, its JSON,
docs/nodes.md and the editor JSON Schema. One source, so they cannot drift apart."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mazebot.ports import REQUIRED, KeyRef, Port
from mazebot.registry import NodeType, Registry

CATEGORY_ORDER = ("action", "condition", "control", "decorator", "subtree")


def _ordered(registry: Registry) -> list[NodeType]:
    return sorted(
        registry.node_types.values(), key=lambda t: (CATEGORY_ORDER.index(t.category), t.name)
    )


def _default(port: Port) -> str:
    if isinstance(port.default, KeyRef):
        return f"{{{port.default.key}}}"
    if port.direction == "out":
        return "(output)"
    if port.default is REQUIRED:
        return "required"
    return (
        repr(port.default)
        if isinstance(port.default, str)
        else f"{port.default:g}"
        if isinstance(port.default, float)
        else str(port.default).lower()
        if isinstance(port.default, bool)
        else str(port.default)
    )


def _json_default(default: Any) -> Any:
    return f"{{{default.key}}}" if isinstance(default, KeyRef) else default


def port_json(port: Port) -> dict[str, Any]:
    return {
        "name": port.name,
        "direction": port.direction,
        "type": port.type_name,
        "default": None if port.default is REQUIRED else _json_default(port.default),
        "required": port.required,
        "unit": port.unit,
        "doc": port.doc,
        **({"choices": list(port.choices)} if port.choices else {}),
    }


def nodes_json(registry: Registry) -> list[dict[str, Any]]:
    return [
        {
            "name": t.name,
            "category": t.category,
            "doc": t.doc,
            "origin": t.origin,
            "ports": [port_json(p) for p in t.ports],
        }
        for t in _ordered(registry)
    ]


def nodes_table(registry: Registry) -> str:
    """A plain-text table, one block a node type."""
    lines: list[str] = []
    for t in _ordered(registry):
        lines.append(f"{t.name}  [{t.category}]  {t.doc}")
        for p in t.ports:
            unit = f" {p.unit}" if p.unit else ""
            lines.append(f"    {p.name:<16} {p.type_name + unit:<14} {_default(p):<10} {p.doc}")
    return "\n".join(lines) + "\n"


def nodes_markdown(registry: Registry) -> str:
    """docs/nodes.md: the node reference."""
    out = [
        "# Node reference",
        "",
        "Generated from the port declarations in code by `python -m mazebot.docs`; "
        "a test fails when this file is stale. `mazebot nodes` prints the same.",
        "",
    ]
    for category in CATEGORY_ORDER:
        types = [t for t in _ordered(registry) if t.category == category]
        if not types:
            continue
        out += [f"## {category.capitalize()} nodes", ""]
        for t in types:
            out += [f"### {t.name}", "", t.doc, ""]
            if t.ports:
                out += ["| port | dir | type | unit | default | doc |", "|---|---|---|---|---|---|"]
                for p in t.ports:
                    out.append(
                        f"| `{p.name}` | {p.direction} | {p.type_name} | {p.unit} | {_default(p)} | {p.doc} |"
                    )
                out.append("")
    return "\n".join(out).rstrip() + "\n"


_REFERENCE = {"type": "string", "pattern": r"^(-?\$[A-Za-z_]\w*|\{[A-Za-z_]\w*\})$"}
_BLACKBOARD = {"type": "object", "minProperties": 1, "maxProperties": 1}  # YAML's {key}


def _port_schema(port: Port) -> dict[str, Any]:
    described = {"description": f"{port.doc} [{port.unit}]" if port.unit else port.doc}
    if port.direction == "out" or port.entry:
        return {**described, "anyOf": [_REFERENCE, _BLACKBOARD]}
    if port.type in (int, float):
        typed: dict[str, Any] = {"type": "integer" if port.type is int else "number"}
        written = {"type": "string"} if port.unit else _REFERENCE  # "100 mm", $p, {key}
        return {**described, "anyOf": [typed, written, _BLACKBOARD]}
    typed = {"type": "boolean"} if port.type is bool else {"type": "string"}
    if port.choices:
        typed["enum"] = list(port.choices)
    return {**described, "anyOf": [typed, _REFERENCE, _BLACKBOARD]}


def _body_schema(node_type: NodeType) -> dict[str, Any]:
    """What may follow `Type:` in a tree file."""
    properties: dict[str, Any] = {"name": {"type": "string", "description": "display name"}}
    properties.update({p.name: _port_schema(p) for p in node_type.ports})
    required = [p.name for p in node_type.ports if p.default is REQUIRED]
    body: dict[str, Any] = {"type": "object", "properties": properties, "required": required}
    if node_type.category == "subtree":
        return body  # its other keys remap the subtree's blackboard entries
    body["additionalProperties"] = False
    short: dict[str, Any] | None = {"type": "null"}
    if node_type.category == "control":
        properties["children"] = short = {"type": "array", "items": {"$ref": "#/$defs/node"}}
        body["required"] = [*required, "children"]
    elif node_type.category == "decorator":
        properties["child"] = short = {"$ref": "#/$defs/node"}
        body["required"] = [*required, "child"]
    return {"anyOf": [body, short]} if not required else body


def tree_schema(registry: Registry) -> dict[str, Any]:
    """A JSON Schema of tree files, for editors: completion, port docs, checks as you type."""
    types = _ordered(registry)
    bare = [
        t.name
        for t in types
        if t.category in ("action", "condition")
        and not any(p.required or p.direction == "out" for p in t.ports)
    ]
    defs: dict[str, Any] = {
        "node": {"anyOf": [{"enum": bare}, *({"$ref": f"#/$defs/{t.name}"} for t in types)]}
    }
    for t in types:
        defs[t.name] = {
            "description": t.doc,
            "type": "object",
            "properties": {t.name: _body_schema(t)},
            "required": [t.name],
            "additionalProperties": False,
        }
    scalar = {"type": ["number", "string", "boolean"]}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "mazebot tree file",
        "description": "Generated from the node declarations by `python -m mazebot.docs`.",
        "type": "object",
        "properties": {
            "description": {"type": "string"},
            "include": {"type": "array", "items": {"type": "string"}},
            "params": {"type": "object", "additionalProperties": scalar},
            "main": {"type": "string"},
            "ends_own_run": {"type": "boolean"},
            "trees": {
                "type": "object",
                "additionalProperties": {"$ref": "#/$defs/node"},
                "minProperties": 1,
            },
            "blackboard": {"type": "object", "additionalProperties": scalar},
        },
        "required": ["trees"],
        "additionalProperties": False,
        "$defs": defs,
    }


def write_generated(root: Path) -> None:
    """Write docs/nodes.md and docs/tree.schema.json from the registry."""
    from mazebot.registry import default_registry

    registry = default_registry()
    (root / "docs" / "nodes.md").write_text(nodes_markdown(registry), encoding="utf-8")
    schema = json.dumps(tree_schema(registry), indent=2) + "\n"
    (root / "docs" / "tree.schema.json").write_text(schema, encoding="utf-8")


if __name__ == "__main__":
    write_generated(Path(__file__).resolve().parent.parent)  # the checkout's docs/
