"""The registry: node types from entry points, the project's own and a plugin's alike;
`mazebot nodes` and docs/nodes.md come from the same declarations."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import pytest

from mazebot.cli import main
from mazebot.compiler import compile_tree
from mazebot.docs import nodes_json, nodes_markdown, tree_schema
from mazebot.errors import MazebotError
from mazebot.registry import default_registry, discover

ROOT = Path(__file__).resolve().parent.parent

PLUGIN = '''
"""A third-party node library, as another package would ship it."""
from py_trees.common import Status
from mazebot.node import Leaf
from mazebot.ports import In


class CountTicks(Leaf):
    """Succeed on the n-th tick."""

    category = "condition"
    ports = (In("n", int, 3, doc="ticks before success"),)

    def initialise(self):
        super().initialise()
        self.seen = 0

    def update(self):
        self.seen += 1
        return Status.SUCCESS if self.seen >= self.n else Status.RUNNING


NODES = [CountTicks]
'''


def install_plugin(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, source: str, name: str = "tickplugin"
) -> None:
    """A package with an entry point in mazebot.behaviours, found on sys.path, installed by nobody."""
    (tmp_path / name).mkdir()
    (tmp_path / name / "__init__.py").write_text(textwrap.dedent(source))
    dist = tmp_path / f"{name}-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(f"[mazebot.behaviours]\n{name} = {name}:NODES\n")
    monkeypatch.syspath_prepend(str(tmp_path))


def test_a_plugin_node_is_registered_through_its_entry_point_and_runs_in_a_tree(
    tmp_path, monkeypatch, make_mock, run_tree, paper_robot
) -> None:
    install_plugin(tmp_path, monkeypatch, PLUGIN)
    registry = discover()
    node_type = registry.get("CountTicks")
    assert node_type is not None
    assert node_type.origin == "mazebot.behaviours:tickplugin"
    assert [p.name for p in node_type.ports] == ["n"]
    tree_file = tmp_path / "t.yaml"
    tree_file.write_text("trees:\n  Main:\n    CountTicks: {n: 4}\n")
    tree = compile_tree(tree_file, sensors=paper_robot.sensor_names, registry=registry)
    outcome = run_tree(tree, make_mock("segments:\n  - sensors: {}\n"))
    assert (outcome.outcome, outcome.ticks) == ("escaped", 4)
    with pytest.raises(MazebotError, match="unknown port of CountTicks 'm'"):
        tree_file.write_text("trees:\n  Main:\n    CountTicks: {m: 4}\n")
        compile_tree(tree_file, registry=registry)


def test_a_broken_plugin_is_named_in_the_error(tmp_path, monkeypatch) -> None:
    install_plugin(tmp_path, monkeypatch, "raise ImportError('needs numpy 9')\n", "brokenplugin")
    with pytest.raises(
        MazebotError, match=r"cannot load node plugin mazebot.behaviours:brokenplugin.*numpy 9"
    ):
        discover()


def test_the_projects_own_nodes_and_backends_come_through_entry_points() -> None:
    registry = default_registry()
    assert registry.get("DriveUntil").origin == "mazebot.behaviours:core"  # type: ignore[union-attr]
    assert {"mock"} <= set(registry.backends)


def test_docs_nodes_md_is_generated_from_the_declarations() -> None:
    expected = nodes_markdown(default_registry())
    actual = (ROOT / "docs" / "nodes.md").read_text(encoding="utf-8")
    assert actual == expected, "docs/nodes.md is stale: run `python -m mazebot.docs`"


def test_mazebot_nodes_lists_every_node_with_its_ports(capsys) -> None:
    assert main(["nodes"]) == 0
    table = capsys.readouterr().out
    for node_type in default_registry().node_types.values():
        assert f"{node_type.name}  [{node_type.category}]" in table
        for port in node_type.ports:
            assert f"    {port.name} " in table


def test_mazebot_nodes_json_matches_the_declarations(capsys) -> None:
    assert main(["nodes", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert listed == json.loads(json.dumps(nodes_json(default_registry())))
    drive = next(n for n in listed if n["name"] == "DriveUntil")
    below = next(p for p in drive["ports"] if p["name"] == "below_cm")
    assert below == {
        "name": "below_cm",
        "direction": "in",
        "type": "number",
        "default": None,
        "required": True,
        "unit": "cm",
        "doc": "succeed when the sensor reads less than this",
    }


def test_the_editor_schema_is_generated_and_accepts_the_shipped_trees(capsys) -> None:
    import jsonschema
    import yaml

    schema = tree_schema(default_registry())
    assert json.loads((ROOT / "docs" / "tree.schema.json").read_text()) == schema, (
        "docs/tree.schema.json is stale: run `python -m mazebot.docs`"
    )
    assert main(["nodes", "--schema"]) == 0
    assert json.loads(capsys.readouterr().out) == schema
    validator = jsonschema.Draft202012Validator(schema)
    for tree in sorted((ROOT / "trees").glob("*.yaml")):
        assert not list(validator.iter_errors(yaml.safe_load(tree.read_text()))), tree
    for wrong in (
        "trees:\n  M:\n    DriveUntil: {below: 3}\n",  # unknown port
        "trees:\n  M:\n    DriveUntil: {sensor: front}\n",  # missing below_cm
        "trees:\n  M:\n    Turnn: {angle_deg: 90}\n",  # unknown node type
        "trees:\n  M:\n    Inverter: {child: Stop, num_cycles: 2}\n",  # a port it does not have
    ):
        assert list(validator.iter_errors(yaml.safe_load(wrong))), wrong
