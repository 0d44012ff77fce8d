"""Exports of the compiled tree: ascii, dot, svg/png through Graphviz, mermaid, BT.CPP XML."""

from __future__ import annotations

import os
import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from mazebot.cli import main
from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.export import export
from mazebot.registry import default_registry

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"
LEAVES = ["OutOfMaze", "DriveUntil", "Stop", "DriveDistance", "SensorGreater", "Turn"]


@pytest.fixture(scope="module")
def tree():
    return compile_tree(HILL_CLIMB)


def test_ascii_shows_the_tree_with_its_subtrees_named(tree) -> None:
    text = export(tree, "ascii")
    assert isinstance(text, str)
    lines = text.splitlines()
    assert lines[0].endswith("HillClimb")
    assert any(line.strip().endswith("ClimbStep") for line in lines)
    indent = {
        line.strip().split()[-1]: len(line) - len(line.lstrip()) for line in lines if line.strip()
    }
    assert indent["DriveUntil"] > indent["ClimbStep"] > indent["HillClimb"]
    assert sum(line.strip().endswith(" Turn") for line in lines) == 2


def _dot_parts(text: str) -> tuple[str, str]:
    """The dot source split into the tree and the legend cluster."""
    tree_part, sep, legend = text.partition("subgraph cluster_legend {")
    assert sep, "no legend cluster"
    return tree_part, legend


def _labels(text: str) -> list[str]:
    return re.findall(r'label="((?:[^"\\]|\\.)*)"', text)


def test_dot_has_a_node_for_each_behaviour_and_an_edge_for_each_child(tree) -> None:
    text = export(tree, "dot")
    assert isinstance(text, str) and text.startswith("digraph")
    tree_part, _ = _dot_parts(text)
    behaviours = list(tree.root.iterate())
    assert tree_part.count(" -> ") == len(behaviours) - 1
    assert len(_labels(tree_part)) == len(behaviours)
    for leaf in LEAVES:
        assert leaf in tree_part


def test_dot_leaves_show_their_key_port_values(tree) -> None:
    labels = [label.split("\\n") for label in _labels(_dot_parts(export(tree, "dot"))[0])]
    by_first = {}
    for lines in labels:
        by_first.setdefault(lines[0], []).append(lines[1:])
    assert by_first["DriveUntil"] == [["sensor=front", "below_cm=10", "speed_cm_s=15"]]
    assert ["distance_cm=-5", "speed_cm_s=15"] in by_first["DriveDistance"]  # -$backoff_cm
    assert ["distance_cm=15", "speed_cm_s=15"] in by_first["DriveDistance"]  # $clear_cm
    assert sorted(by_first["Turn"]) == [
        ["angle_deg=-90", "speed_deg_s=90"],
        ["angle_deg=90", "speed_deg_s=90"],
    ]
    assert by_first["SensorGreater"] == [["sensor=left", "other=right"]]
    assert by_first["OutOfMaze"] == [["for_s=0.3"]]
    assert by_first["ClimbStep"] == [["Sequence"]]  # a subtree: its name, its root's type
    assert not any("timeout_s" in line for lines in labels for line in lines)  # at default


def test_dot_port_values_follow_parameters_and_the_blackboard(tmp_path) -> None:
    tree_file = tmp_path / "t.yaml"
    tree_file.write_text(
        "trees:\n"
        "  Main:\n"
        "    Sequence:\n"
        "      - SubTree: {id: Measure, name: measure_right, side: right, reading: {right_cm}}\n"
        "      - SensorBelow: {sensor: left, cm: {right_cm}}\n"
        "      - Repeat: {num_cycles: 3, child: {Timeout: {after_s: 2.5 s, child: Stop}}}\n"
        "  Measure:\n"
        '    ReadSensor: {sensor: "{side}", value: "{reading}"}\n'
    )
    labels = _labels(_dot_parts(export(compile_tree(tree_file), "dot"))[0])
    assert (
        "measure_right\\nSubTree Measure\\nReadSensor\\nsensor=right\\nvalue={right_cm}" in labels
    )
    assert "SensorBelow\\nsensor=left\\ncm={right_cm}" in labels
    assert "Repeat\\nnum_cycles=3" in labels and "Timeout\\nafter_s=2.5" in labels


def test_dot_uses_only_ascii_and_no_starred_names(tree) -> None:
    """py_trees' own drawing marks memory composites with a circled M that the default
    fonts draw as an empty box, and tells same-named nodes apart with a '*' suffix."""
    for path in (HILL_CLIMB, ROOT / "trees" / "hill_climb_backtrack.yaml"):
        text = export(compile_tree(path), "dot")
        assert isinstance(text, str)
        assert text.isascii(), sorted({c for c in text if not c.isascii()})
        assert "*" not in text


def test_dot_has_a_legend_of_every_category(tree) -> None:
    text = export(tree, "dot")
    _, legend = _dot_parts(text)
    assert 'label="legend"' in legend
    for category in ("action", "condition", "control", "decorator", "subtree"):
        assert re.search(rf'legend_{category} \[label="{category}\b', legend), category
    # each category is drawn in the tree as its legend entry shows it
    styles = dict(re.findall(r"legend_(\w+) \[label=\"[^\"]*\", fontsize=9, (.*)\];", legend))
    tree_part, _ = _dot_parts(text)
    assert re.search(
        r'n\d+ \[label="DriveUntil\\n[^"]*", ' + re.escape(styles["action"]), tree_part
    )
    assert re.search(
        r'n\d+ \[label="OutOfMaze\\n[^"]*", ' + re.escape(styles["condition"]), tree_part
    )
    assert re.search(
        r'n\d+ \[label="ClimbStep\\n[^"]*", ' + re.escape(styles["subtree"]), tree_part
    )


def test_mermaid_is_a_flowchart_with_one_edge_per_child(tree) -> None:
    text = export(tree, "mermaid")
    assert isinstance(text, str)
    lines = text.splitlines()
    assert lines[0] == "flowchart TD"
    assert sum("-->" in line for line in lines) == len(list(tree.root.iterate())) - 1
    assert any('"HillClimb<br/><i>Sequence</i>"' in line for line in lines)
    assert any('[["ReactiveFallback"]]' in line for line in lines)  # controls are framed
    assert any('{{"SensorGreater"}}' in line for line in lines)  # conditions are hexagons


def test_btcpp_xml_keeps_the_subtrees_and_models_the_leaves_from_their_ports(tree) -> None:
    text = export(tree, "btcpp-xml")
    root = ET.fromstring(text.split("?>", 1)[1])
    assert root.get("BTCPP_format") == "4" and root.get("main_tree_to_execute") == "HillClimb"
    trees = {bt.get("ID"): bt for bt in root.findall("BehaviorTree")}
    assert set(trees) == {"HillClimb", "ClimbStep", "ApproachWall", "TurnTowardLarger"}
    assert trees["HillClimb"].find(".//SubTree").get("ID") == "ClimbStep"  # type: ignore[union-attr]
    steps = [s.get("ID") for s in trees["ClimbStep"].iter("SubTree")]
    assert steps == ["ApproachWall", "TurnTowardLarger"]
    drive = trees["ApproachWall"].find(".//DriveDistance")
    assert drive is not None and drive.get("distance_cm") == "-5"  # -$backoff_cm, resolved
    turns = trees["TurnTowardLarger"].findall(".//Turn")
    assert [t.get("angle_deg") for t in turns] == ["90", "-90"]
    model = root.find("TreeNodesModel")
    assert model is not None
    modelled = {entry.get("ID"): entry for entry in model}
    assert set(modelled) == set(LEAVES)
    assert modelled["SensorGreater"].tag == "Condition" and modelled["Turn"].tag == "Action"
    registry = default_registry()
    for name, entry in modelled.items():
        declared = [p.name for p in registry.node_types[name].ports]
        assert [port.get("name") for port in entry] == declared


def test_svg_without_graphviz_names_the_missing_program(tree, monkeypatch) -> None:
    monkeypatch.setenv("PATH", "")
    with pytest.raises(MazebotError, match="needs Graphviz's 'dot' program"):
        export(tree, "svg")


def need_dot() -> None:
    """Skip without Graphviz's dot on a developer's machine; in CI (CI set) a missing dot
    is a failure, as .ci/run installs it."""
    if shutil.which("dot") is None:
        if os.environ.get("CI"):
            pytest.fail("Graphviz's dot is not installed, and CI must render svg and png")
        pytest.skip("Graphviz's dot is not installed here")


@pytest.mark.parametrize(("fmt", "magic"), [("svg", b"<svg"), ("png", b"\x89PNG")])
def test_svg_and_png_through_graphviz(tree, tmp_path, fmt, magic) -> None:
    need_dot()
    out = tmp_path / f"tree.{fmt}"
    assert main(["export", str(HILL_CLIMB), "--format", fmt, "-o", str(out)]) == 0
    data = out.read_bytes()
    assert magic in data[:400]
    if fmt == "svg":
        assert b"DriveUntil" in data and b"below_cm=10" in data and b"legend" in data
        assert b"*" not in data  # no starred names, as py_trees draws same-named nodes


def test_export_through_the_cli_to_stdout(capsys) -> None:
    assert main(["export", str(HILL_CLIMB), "-f", "mermaid", "--set", "turn_deg=45"]) == 0
    assert capsys.readouterr().out.startswith("flowchart TD")
    assert main(["export", str(HILL_CLIMB), "-f", "btcpp-xml", "--set", "turn_deg=45"]) == 0
    assert 'angle_deg="45"' in capsys.readouterr().out
