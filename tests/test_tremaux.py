"""Trémaux's algorithm (trees/tremaux.yaml) and its passage marks: the nodes MarkPassage and
Marks on a hand-built map and pose, their ports checked when a tree loads, and the tree in
the simulator with the paper's robot at 30 cm cells on small generated mazes, perfect ones
to an exit and braided ones (loops) to the centre, never crossing a passage more than
twice, and on the dead-end and T-junction mazes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from marked_runs import (
    MAZES,
    NAMES,
    TREES,
    KeepMap,
    goal_outcome,
    keeping,
    keeping_registry,
    marks_problems,
    run_tree,
    write_mazes,
)
from mazebot.behaviours.passages import MarkPassage, Marks
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.cell_map import STEPS, CellMap, CellPose
from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.node import Leaf
from mazebot.registry import Registry
from mazebot.trace import TraceWriter
from mazebot.trace_maps import MapWriter

NORTH, WEST, SOUTH, EAST = 1, 2, 3, 0


def node(kind: type[Leaf], cell_map: CellMap, pose: CellPose, **values: Any) -> Leaf:
    """A node with its ports set and the map and pose handed to it, as the blackboard would."""
    made = kind("n", {"hand": "left", **values})
    made.map, made.pose = cell_map, pose  # type: ignore[attr-defined]
    return made


def empty_map() -> CellMap:
    return CellMap(5, 5, 30.0, 1.2, "exit")


# -- the marks on the map


@given(
    col=st.integers(0, 4),
    row=st.integers(0, 4),
    direction=st.integers(0, 3),
    times=st.integers(1, 4),
)
def test_a_passage_has_the_same_marks_seen_from_either_cell(
    col: int, row: int, direction: int, times: int
) -> None:
    cell_map = empty_map()
    for _ in range(times):
        cell_map.mark((col, row), direction)
    dx, dy = STEPS[direction]
    assert cell_map.marks_at((col + dx, row + dy), (direction + 2) % 4) == times
    assert cell_map.marks_at((col, row), direction) == times
    others = [d for d in range(4) if d != direction]
    assert [cell_map.marks_at((col, row), d) for d in others] == [0, 0, 0]


def test_marking_counts_as_a_change_of_the_map() -> None:
    cell_map = empty_map()
    before = cell_map.changes
    cell_map.mark((1, 1), NORTH)
    assert cell_map.changes == before + 1


def test_a_wall_seen_after_a_mark_in_the_same_tick_reaches_the_trace(tmp_path: Path) -> None:
    """The trace writes a map when its change count moved since the last record: a mark
    must move it on, never back to a count already written."""
    board = RunBlackboard(["map"])
    cell_map = empty_map()
    board.set("map", cell_map)
    writer = TraceWriter(tmp_path / "maps.jsonl")
    maps = MapWriter(board, writer)
    cell_map.visit((1, 1))
    cell_map.set_wall((1, 1), WEST, True)
    maps.write_changed(0.0)
    cell_map.mark((1, 1), NORTH)  # one tick: a mark, then a wall seen
    cell_map.set_wall((1, 1), EAST, True)
    maps.write_changed(0.05)
    board.close()
    writer.close()
    lines = (tmp_path / "maps.jsonl").read_text(encoding="utf-8").splitlines()
    last = json.loads(lines[-1])["map"]
    assert last["t"] == 0.05 and last["walls"] == [[0, 1, EAST], [1, 1, EAST]]  # west is 0,1 east


# -- MarkPassage and Marks


@pytest.mark.parametrize(
    ("side", "hand", "direction"),
    [
        ("back", "left", SOUTH),
        ("front", "left", NORTH),
        ("hand", "right", EAST),
        ("away", "right", WEST),
    ],
)
def test_mark_passage_marks_the_side_of_the_robot_it_names(
    side: str, hand: str, direction: int
) -> None:
    cell_map, pose = empty_map(), CellPose((2, 2), NORTH)
    marker = node(MarkPassage, cell_map, pose, side=side, hand=hand)
    assert marker.update() == Status.SUCCESS
    assert cell_map.marks_at((2, 2), direction) == 1
    assert marker.update() == Status.SUCCESS
    assert cell_map.marks == {next(iter(cell_map.marks)): 2}


def test_mark_passage_fails_on_a_wall_and_marks_nothing() -> None:
    cell_map, pose = empty_map(), CellPose((2, 2), NORTH)
    cell_map.set_wall((2, 2), WEST, True)
    marker = node(MarkPassage, cell_map, pose, side="left")
    assert marker.update() == Status.FAILURE
    assert cell_map.marks == {}
    assert "passage west of 2,2 is a wall" in marker.feedback_message


def test_mark_passage_says_which_passage_it_marked_and_its_marks() -> None:
    """What a run's reason shows of the node: the cell as COL,ROW, and the count."""
    cell_map, pose = empty_map(), CellPose((3, 1), NORTH)
    marker = node(MarkPassage, cell_map, pose, side="front")
    for count in (1, 2):
        assert marker.update() == Status.SUCCESS
        assert marker.feedback_message == f"passage north of 3,1 marked {count}"


@pytest.mark.parametrize(
    ("marks", "below", "ok"), [(0, 1, True), (1, 1, False), (1, 2, True), (2, 2, False)]
)
def test_marks_counts_the_passage_on_a_side(marks: int, below: int, ok: bool) -> None:
    """The passage east of (2, 2) is the robot's right when it faces north, its left when
    it faces south."""
    cell_map = empty_map()
    for _ in range(marks):
        cell_map.mark((3, 2), WEST)  # the same passage, from the cell east of it
    for heading, side in ((NORTH, "right"), (SOUTH, "left"), (EAST, "front"), (WEST, "back")):
        condition = node(Marks, cell_map, CellPose((2, 2), heading), side=side, below=below)
        assert (condition.update() == Status.SUCCESS) is ok, (heading, side)
        assert condition.feedback_message == f"passage east of 2,2 has {marks} marks"


# -- their ports, checked when the tree loads


@pytest.mark.parametrize(
    ("leaf", "said"),
    [
        ("Marks: {side: up}", "port 'side': expected one of front, left, right, back, hand, away"),
        ("Marks: {side: left, below: 0}", "port 'below': expected at least 1"),
        ("Marks: {side: left, below: 1.5}", "port 'below': expected a whole number"),
        ("Marks: {below: 1}", "'side'"),
        ("MarkPassage: {side: back, hand: both}", "port 'hand': expected one of left, right"),
        ("MarkPassage: {side: back, map: 3}", "port 'map': expected a blackboard entry"),
        ("Marks: {side: back, pose: north}", "port 'pose': expected a blackboard entry"),
    ],
)
def test_bad_ports_of_the_marking_nodes_are_load_time_errors(
    tmp_path: Path, leaf: str, said: str
) -> None:
    path = tmp_path / "marks.yaml"
    path.write_text(
        f"trees:\n  Main:\n    Sequence:\n      - StartMap\n      - {leaf}\n", encoding="utf-8"
    )
    with pytest.raises(MazebotError) as caught:
        compile_tree(path, {}, ("front", "left", "right"))
    assert said in str(caught.value) and "marks.yaml:5:" in str(caught.value), caught.value


# -- the tree in the simulator


@pytest.fixture(scope="module")
def mazes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    return write_mazes(tmp_path_factory.mktemp("tremaux_mazes"))


@pytest.fixture(scope="module")
def registry() -> Registry:
    return keeping_registry()


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("hand", ["left", "right"])
def test_tremaux_gets_out_of_small_mazes_crossing_no_passage_more_than_twice(
    mazes, registry, tmp_path, name: str, hand: str
) -> None:
    KeepMap.kept.clear()
    tree = keeping(tmp_path, "tremaux.yaml", "TremauxMove")
    outcome = run_tree(tree, mazes[name], registry, overrides={"hand": hand})
    assert (outcome.outcome, outcome.judged_by) == (goal_outcome(name), "referee"), outcome.reason
    assert outcome.details["faults"] == []
    (cell_map,) = KeepMap.kept
    assert cell_map.marks
    assert marks_problems(cell_map, mazes[name], outcome.details["path_cells"]) == []


@pytest.mark.parametrize("maze", ["dead_end.yaml", "t_junction.yaml", "paper.yaml"])
def test_tremaux_escapes_the_hill_climbers_mazes(maze: str) -> None:
    outcome = run_tree(TREES / "tremaux.yaml", MAZES / maze)
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason
