"""Exports of the compiled tree: ascii, dot, svg/png through Graphviz, mermaid, BT.CPP XML."""

from __future__ import annotations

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


def test_dot_has_a_node_for_each_behaviour_and_an_edge_for_each_child(tree) -> None:
    text = export(tree, "dot")
    assert isinstance(text, str) and text.startswith("digraph")
    behaviours = list(tree.root.iterate())
    assert text.count(" -> ") == len(behaviours) - 1
    for leaf in LEAVES:
        assert leaf in text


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


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed here")
@pytest.mark.parametrize(("fmt", "magic"), [("svg", b"<svg"), ("png", b"\x89PNG")])
def test_svg_and_png_through_graphviz(tree, tmp_path, fmt, magic) -> None:
    out = tmp_path / f"tree.{fmt}"
    assert main(["export", str(HILL_CLIMB), "--format", fmt, "-o", str(out)]) == 0
    data = out.read_bytes()
    assert magic in data[:400]
    if fmt == "svg":
        assert b"DriveUntil" in data


def test_export_through_the_cli_to_stdout(capsys) -> None:
    assert main(["export", str(HILL_CLIMB), "-f", "mermaid", "--set", "turn_deg=45"]) == 0
    assert capsys.readouterr().out.startswith("flowchart TD")
    assert main(["export", str(HILL_CLIMB), "-f", "btcpp-xml", "--set", "turn_deg=45"]) == 0
    assert 'angle_deg="45"' in capsys.readouterr().out
