"""Exporting a compiled tree: ascii, dot, svg, png, mermaid and BehaviorTree.CPP v4 XML.

ascii is py_trees' own display of the compiled tree; dot is drawn here from the compiled
tree (shapes and colours by category, the leaves' port values, a legend, ASCII labels);
svg and png run Graphviz's `dot` on that; mermaid is drawn from the compiled tree too; the
XML is written from the tree file as checked, with its subtrees, for Groot2 and
BehaviorTree.CPP.
"""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour

from mazebot.compiler import CompiledTree
from mazebot.errors import MazebotError
from mazebot.ports import REQUIRED, KeyRef, Port
from mazebot.registry import SUBTREE, NodeType
from mazebot.treefile import Node


def export(tree: CompiledTree, fmt: str) -> str | bytes:
    """The tree drawn in `fmt`: text for ascii, dot, mermaid, btcpp-xml and svg; bytes for png."""
    if fmt == "ascii":
        return py_trees.display.ascii_tree(tree.root, show_status=False)
    if fmt == "dot":
        return dot_source(tree)
    if fmt in ("svg", "png"):
        return render(dot_source(tree), fmt)
    if fmt == "mermaid":
        return mermaid(tree)
    if fmt == "btcpp-xml":
        return btcpp_xml(tree)
    raise MazebotError(f"unknown export format '{fmt}'")


# How each category of node is drawn, in the picture and in its legend. Graphviz's own
# shapes and plain ASCII labels only: py_trees' drawing marks composites with glyphs
# (a circled M for memory) that the default fonts draw as empty boxes, and tells
# same-named nodes apart by appending '*' to their names.
_DOT_STYLES: dict[str, dict[str, str]] = {
    "action": {"shape": "box", "style": "rounded,filled", "fillcolor": "#c8e6c9"},
    "condition": {"shape": "ellipse", "style": "filled", "fillcolor": "#fff3b0"},
    "control": {"shape": "box", "style": "filled", "fillcolor": "#bbdefb"},
    "decorator": {"shape": "hexagon", "style": "filled", "fillcolor": "#e1bee7"},
    "subtree": {"shape": "folder", "style": "filled", "fillcolor": "#ffe0b2"},
}
_LEGEND = {
    "action": ["action", "DriveUntil, Turn, Stop ..."],
    "condition": ["condition", "OutOfMaze, SensorGreater ..."],
    "control": ["control", "Sequence, Fallback, Parallel ..."],
    "decorator": ["decorator", "Inverter, Repeat, Timeout ..."],
    "subtree": ["subtree: another tree", "of the file, in place;", "its name, its root's type"],
}
_LEGEND_NOTE = [
    "a name, then the type if it differs",
    "port=value: a port the tree sets",
    "(sensors always, defaults left out)",
    "{key}: a blackboard entry",
]
_FONT = "Helvetica"


def dot_source(tree: CompiledTree) -> str:
    """The compiled tree as a Graphviz graph: one node per behaviour, every subtree expanded
    in place, drawn by category with the leaves' port values, and a legend beside it."""
    nodes_by_path = _source_nodes(tree)
    lines = [
        "digraph tree {",
        "ordering=out;",
        f'graph [fontname="{_FONT}", nodesep=0.25, ranksep=0.35];',
        f'node [fontname="{_FONT}", fontsize=10, margin="0.12,0.04"];',
        f'edge [fontname="{_FONT}", arrowsize=0.6];',
    ]
    ids: dict[int, str] = {}

    def visit(node: Behaviour, is_root: bool) -> None:
        ids[id(node)] = f"n{len(ids)}"
        category, label = _dot_node(tree, node, nodes_by_path, is_root)
        lines.append(f"{ids[id(node)]} [label={_dot_string(label)}, {_dot_attrs(category)}];")
        for child in node.children:
            visit(child, False)
            lines.append(f"{ids[id(node)]} -> {ids[id(child)]};")

    visit(tree.root, True)
    lines += [
        "subgraph cluster_legend {",
        f'label="legend"; fontname="{_FONT}"; fontsize=10; style=dashed; color=gray50;',
    ]
    for category, text in _LEGEND.items():
        label = _dot_string(text)
        lines.append(f"legend_{category} [label={label}, fontsize=9, {_dot_attrs(category)}];")
    lines.append(f"legend_note [label={_dot_string(_LEGEND_NOTE)}, fontsize=9, shape=plaintext];")
    order = " -> ".join([*(f"legend_{category}" for category in _LEGEND), "legend_note"])
    lines += [f"{order} [style=invis];", "}", "}"]
    return "\n".join(lines) + "\n"


def _dot_node(
    tree: CompiledTree, node: Behaviour, nodes_by_path: dict[str, Node], is_root: bool
) -> tuple[str, list[str]]:
    """The category a behaviour is drawn as, and the lines of its label."""
    path = tree.paths.get(id(node), type(node).__name__)
    kind = path.rsplit("/", 1)[-1].split("[")[0]
    node_type = tree.node_types.get(kind)
    category = node_type.category if node_type else "action"
    tree_name = path.split("/", 1)[0]
    lines = [node.name]
    if path.count("/") == 1 and not is_root:  # the root of another tree, drawn in place
        if category in ("control", "decorator"):
            category = "subtree"
        if node.name != tree_name:
            lines.append(f"SubTree {tree_name}")
    if kind != node.name:
        lines.append(kind)
    if node_type is not None:
        source = nodes_by_path.get(path)
        values = _leaf_values(node, node_type) if category in ("action", "condition") else None
        if values is None:
            values = tree.values.get(id(source), {}) if source is not None else {}
        lines += _port_lines(node_type, values)
    return category, lines


def _source_nodes(tree: CompiledTree) -> dict[str, Node]:
    """Every node of the tree file by its path (a subtree's nodes once, however often used)."""
    found: dict[str, Node] = {}

    def walk(node: Node) -> None:
        found[node.path] = node
        for child in node.children:
            walk(child)

    for root in tree.source.trees.values():
        walk(root)
    return found


def _leaf_values(node: Behaviour, node_type: NodeType) -> dict[str, Any] | None:
    """A leaf's port values as this instance got them: literals, and blackboard entries
    with any subtree remapping applied."""
    reads = dict(getattr(node, "_reads", ()))
    writes = getattr(node, "_writes", None)
    if writes is None:
        return None
    values: dict[str, Any] = {}
    for port in node_type.ports:
        if port.direction == "out":
            values[port.name] = KeyRef(writes[port.name])
        elif port.name in reads:
            values[port.name] = KeyRef(reads[port.name])
        elif hasattr(node, port.name):
            values[port.name] = getattr(node, port.name)
    return values


def _port_lines(node_type: NodeType, values: dict[str, Any]) -> list[str]:
    """`port=value` for the ports a tree sets: a sensor always, the others when they are
    not at their default."""
    lines = []
    for port in node_type.ports:
        if port.name not in values or (node_type.name == SUBTREE and port.name == "id"):
            continue
        value = values[port.name]
        at_default = port.default is not REQUIRED and value == port.default
        if at_default and not port.sensor:
            continue
        lines.append(f"{port.name}={_xml_value('', port.name, value)[1]}")
    return lines


def _dot_attrs(category: str) -> str:
    return ", ".join(f'{key}="{value}"' for key, value in _DOT_STYLES[category].items())


def _dot_string(lines: list[str]) -> str:
    escaped = (line.replace("\\", "\\\\").replace('"', '\\"') for line in lines)
    return '"' + "\\n".join(escaped) + '"'


def render(dot_text: str, fmt: str) -> str | bytes:
    """Run Graphviz's `dot`; a clear error names the missing program."""
    program = shutil.which("dot")
    if program is None:
        raise MazebotError(
            f"exporting {fmt} needs Graphviz's 'dot' program, which is not installed "
            "(Debian/Ubuntu: apt-get install graphviz; macOS: brew install graphviz); "
            "'--format dot' writes the graph without it"
        )
    result = subprocess.run(
        [program, f"-T{fmt}"], input=dot_text.encode(), capture_output=True, check=False
    )
    if result.returncode != 0:
        raise MazebotError(f"dot failed: {result.stderr.decode(errors='replace').strip()}")
    return result.stdout.decode() if fmt == "svg" else result.stdout


_MERMAID_SHAPES = {"control": ("[[", "]]"), "decorator": ("[", "]"), "condition": ("{{", "}}")}


def mermaid(tree: CompiledTree) -> str:
    """A Mermaid flowchart, top to bottom: controls as framed boxes, conditions as hexagons,
    actions as rounded boxes, each labelled with its name and, if different, its type."""
    lines = ["flowchart TD"]
    ids: dict[int, str] = {}

    def visit(node: Behaviour) -> None:
        ids[id(node)] = f"n{len(ids)}"
        kind = tree.paths.get(id(node), type(node).__name__).rsplit("/", 1)[-1].split("[")[0]
        label = node.name if node.name == kind else f"{node.name}<br/><i>{kind}</i>"
        node_type = tree.node_types.get(kind)
        category = node_type.category if node_type else "action"
        shape = _MERMAID_SHAPES.get(category, ("(", ")"))
        lines.append(f'    {ids[id(node)]}{shape[0]}"{_escape(label)}"{shape[1]}')
        for child in node.children:
            visit(child)
            lines.append(f"    {ids[id(node)]} --> {ids[id(child)]}")

    visit(tree.root)
    return "\n".join(lines) + "\n"


def _escape(text: str) -> str:
    return text.replace('"', "#quot;")


_CATEGORY_TAGS = {
    "action": "Action",
    "condition": "Condition",
    "control": "Control",
    "decorator": "Decorator",
}
_XML_TYPES = {
    "number": "double",
    "integer": "int",
    "boolean": "bool",
    "string": "std::string",
    "sensor": "std::string",
    "map": "mazebot::CellMap",
    "pose": "mazebot::CellPose",
}


def btcpp_xml(tree: CompiledTree) -> str:
    """The tree file as BehaviorTree.CPP v4 XML, with a TreeNodesModel of the leaves it uses."""
    source = tree.source
    root = ET.Element("root", BTCPP_format="4", main_tree_to_execute=source.main)
    used: dict[str, NodeType] = {}
    for name, node in source.trees.items():
        element = ET.SubElement(root, "BehaviorTree", ID=name)
        _xml_node(element, node, tree, used)
    model = ET.SubElement(root, "TreeNodesModel")
    for name in sorted(used):
        node_type = used[name]
        entry = ET.SubElement(model, _CATEGORY_TAGS[node_type.category], ID=name)
        for port in node_type.ports:
            _xml_port(entry, port)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def _xml_node(
    parent: ET.Element, node: Node, tree: CompiledTree, used: dict[str, NodeType]
) -> None:
    values = tree.values[id(node)]
    attributes: dict[str, str] = {}
    if node.name:
        attributes["name"] = node.name
    if node.type == SUBTREE:
        attributes["ID"] = str(values["id"])
    node_type: NodeType = tree.node_types[node.type]
    if node_type.category in ("action", "condition"):
        used[node.type] = node_type
    for key, value in values.items():
        if key == "id" and node.type == SUBTREE:
            continue
        port = node_type.port(key)
        if port is not None and port.default is not REQUIRED and value == port.default:
            continue
        name, text = _xml_value(node.type, key, value)
        attributes[name] = text
    element = ET.SubElement(parent, node.type, attributes)
    for child in node.children:
        _xml_node(element, child, tree, used)


def _xml_value(node_type: str, key: str, value: Any) -> tuple[str, str]:
    if node_type == "Timeout" and key == "after_s":
        return "msec", str(round(float(value) * 1000))
    if isinstance(value, KeyRef):
        return key, "{" + value.key + "}"
    if isinstance(value, bool):
        return key, str(value).lower()
    if isinstance(value, float) and value.is_integer():
        return key, str(int(value))
    return key, str(value)


def _xml_port(entry: ET.Element, port: Port) -> None:
    tag = "output_port" if port.direction == "out" else "input_port"
    attributes = {"name": port.name, "type": _XML_TYPES[port.type_name]}
    if port.default is not REQUIRED:
        attributes["default"] = _xml_value("", port.name, port.default)[1]
    element = ET.SubElement(entry, tag, attributes)
    element.text = f"{port.doc} [{port.unit}]" if port.unit else port.doc
