"""Two node libraries may not define the same node type: a tree naming it would run
whichever loaded last. The registry refuses, naming both (mazebot/registry.py)."""

from __future__ import annotations

from importlib.metadata import EntryPoint

import pytest
from test_registry import install_plugin

from mazebot.errors import MazebotError
from mazebot.registry import discover

BEEP = '''
from py_trees.common import Status
from mazebot.node import Leaf


class {name}(Leaf):
    """Succeed at once."""

    def update(self):
        return Status.SUCCESS


NODES = [{name}]
'''


def test_two_plugins_with_the_same_node_type_are_refused(tmp_path, monkeypatch) -> None:
    install_plugin(tmp_path, monkeypatch, BEEP.format(name="Beep"), "beep_one")
    install_plugin(tmp_path, monkeypatch, BEEP.format(name="Beep"), "beep_two")
    with pytest.raises(MazebotError) as caught:
        discover()
    assert str(caught.value) == (
        "node type 'Beep' is registered twice: by mazebot.behaviours:beep_one "
        "and by mazebot.behaviours:beep_two"
    )


@pytest.mark.parametrize(
    ("name", "first"), [("Stop", "mazebot.behaviours:core"), ("Sequence", "mazebot")]
)
def test_a_plugin_may_not_redefine_mazebots_own_node_types(
    tmp_path, monkeypatch, name, first
) -> None:
    package = f"zz_{name.lower()}"  # its own name: an imported module stays in sys.modules
    install_plugin(tmp_path, monkeypatch, BEEP.format(name=name), package)
    expected = (
        f"node type '{name}' is registered twice: by {first} and by mazebot.behaviours:{package}"
    )
    with pytest.raises(MazebotError) as caught:
        discover()
    assert str(caught.value) == expected


def test_plugins_with_different_node_types_load_side_by_side(tmp_path, monkeypatch) -> None:
    install_plugin(tmp_path, monkeypatch, BEEP.format(name="Beep"), "beep_one")
    install_plugin(tmp_path, monkeypatch, BEEP.format(name="Boop"), "boop")
    registry = discover()
    assert registry.get("Beep").origin == "mazebot.behaviours:beep_one"  # type: ignore[union-attr]
    assert registry.get("Boop").origin == "mazebot.behaviours:boop"  # type: ignore[union-attr]


def test_the_same_plugin_found_twice_is_no_conflict() -> None:
    # e.g. an editable install and a copy of the same package: one origin, the same nodes
    again = EntryPoint("core", "mazebot.behaviours:NODES", "mazebot.behaviours")
    registry = discover(extra=[again])
    assert registry.get("DriveUntil").origin == "mazebot.behaviours:core"  # type: ignore[union-attr]
