"""Exporting a compiled tree: ascii, dot, svg, png, mermaid and BehaviorTree.CPP v4 XML.

ascii and dot come from py_trees' own display of the compiled tree; svg and png run
Graphviz's `dot` on that; mermaid is drawn from the compiled tree too; the XML is written
from the tree file as checked, with its subtrees, for Groot2 and BehaviorTree.CPP.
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
from mazebot.ports import REQUIRED, Port
from mazebot.registry import SUBTREE, NodeType
from mazebot.treefile import KeyRef, Node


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


def dot_source(tree: CompiledTree) -> str:
    graph = py_trees.display.dot_tree(tree.root, with_blackboard_variables=False)
    return str(graph.to_string())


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
    if port.direction == "in" and port.default is not REQUIRED:
        attributes["default"] = _xml_value("", port.name, port.default)[1]
    element = ET.SubElement(entry, tag, attributes)
    element.text = f"{port.doc} [{port.unit}]" if port.unit else port.doc
