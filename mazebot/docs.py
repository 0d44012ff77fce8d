"""Everything generated from the node declarations: the `mazebot nodes` table, its JSON,
docs/nodes.md and the editor JSON Schema. One source, so they cannot drift apart."""

from __future__ import annotations

from typing import Any

from mazebot.ports import REQUIRED, Port
from mazebot.registry import NodeType, Registry

CATEGORY_ORDER = ("action", "condition", "control", "decorator", "subtree")


def _ordered(registry: Registry) -> list[NodeType]:
    return sorted(
        registry.node_types.values(), key=lambda t: (CATEGORY_ORDER.index(t.category), t.name)
    )


def _default(port: Port) -> str:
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


def port_json(port: Port) -> dict[str, Any]:
    return {
        "name": port.name,
        "direction": port.direction,
        "type": port.type_name,
        "default": None if port.default is REQUIRED else port.default,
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


if __name__ == "__main__":
    from pathlib import Path

    from mazebot.project import ROOT
    from mazebot.registry import default_registry

    Path(ROOT / "docs" / "nodes.md").write_text(
        nodes_markdown(default_registry()), encoding="utf-8"
    )
