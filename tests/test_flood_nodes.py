"""Flood fill's nodes on a hand-built map: Flood, Downhill, AtTarget, PathProven and
DownhillCells in small trees on the scripted mock, through the Runner; and their ports
checked when the tree loads (a bad target, side or entry), with where the mistake is.
Toward an exit (`target: exit`) the ways out of the maze are downhill and out is the target.

A test node, `Seen`, writes the walls of its class attribute into the map, as SenseWalls
would have; `KeepCount` keeps the count DownhillCells wrote.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from types import SimpleNamespace
from typing import ClassVar

import pytest
from mazebot.backends.mock import MockRobot, parse_scenario
from mazebot.behaviours import flood as flood_nodes
from mazebot.behaviours.flood import Flood, PathProven
from py_trees.common import Status

from mazebot import flood as flood_module
from mazebot.cell_map import CellMap, CellPose
from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.flood import Distances
from mazebot.kinematics import Kinematics
from mazebot.node import Leaf
from mazebot.node_type import NodeType
from mazebot.outcome import Outcome
from mazebot.ports import Entry, In
from mazebot.profile import RobotProfile
from mazebot.registry import Registry, discover
from mazebot.runner import Runner
from mazebot.source import load_text

EAST, NORTH, WEST, SOUTH = 0, 1, 2, 3


class Seen(Leaf):
    """Write `walls` ((col, row), direction, wall) into the map (a test node)."""

    ports = (Entry("map", CellMap, "the map"),)
    walls: ClassVar[list[tuple[tuple[int, int], int, bool]]] = []
    map: CellMap

    def update(self) -> Status:
        for cell, direction, wall in Seen.walls:
            self.map.set_wall(cell, direction, wall)
        return Status.SUCCESS


class SeenInTurn(Leaf):
    """Write the next walls of `batches` into the map, one batch a tick (a test node)."""

    ports = (Entry("map", CellMap, "the map"),)
    batches: ClassVar[list[list[tuple[tuple[int, int], int, bool]]]] = []
    map: CellMap

    def update(self) -> Status:
        for cell, direction, wall in SeenInTurn.batches.pop(0):
            self.map.set_wall(cell, direction, wall)
        return Status.SUCCESS


class StepOut(Leaf):
    """Move the pose one cell west, out of the maze from the west column (a test node)."""

    ports = (Entry("pose", CellPose, "the pose"),)
    pose: CellPose

    def update(self) -> Status:
        self.pose.cell = (self.pose.cell[0] - 1, self.pose.cell[1])
        return Status.SUCCESS


class KeepDistances(Leaf):
    """Keep the distances object the flood wrote (a test node)."""

    category = "condition"
    ports = (Entry("distances", Distances, "the flood"),)
    kept: ClassVar[list[Distances]] = []
    distances: Distances

    def update(self) -> Status:
        KeepDistances.kept.append(self.distances)
        return Status.SUCCESS


class KeepCount(Leaf):
    """Keep the integer of its `count` port (a test node)."""

    category = "condition"
    ports = (In("count", int, 0, doc="the count"),)
    kept: ClassVar[list[int]] = []
    count: int

    def update(self) -> Status:
        KeepCount.kept.append(self.count)
        return Status.SUCCESS


@pytest.fixture(scope="module")
def registry() -> Registry:
    found = discover()
    for node in (Seen, SeenInTurn, StepOut, KeepDistances, KeepCount):
        found.add(NodeType.leaf(node, origin=f"tests:{node.__name__}"))
    return found


@pytest.fixture(autouse=True)
def clean() -> None:
    Seen.walls = []
    KeepCount.kept.clear()
    KeepDistances.kept.clear()


def tree(*steps: str, start: str = "0,0", heading: str = "north") -> str:
    """Start a map of 3 x 3 cells of 30 cm at `start`, write the walls of Seen, then `steps`."""
    start_map = f'StartMap: {{size: 3x3, cell_cm: 30, start: "{start}", heading: {heading}}}'
    body = "".join(f"      - {step}\n" for step in (start_map, "Seen", *steps))
    return f"trees:\n  Main:\n    Sequence:\n{body}"


@pytest.fixture
def run_tree(tmp_path: Path, paper_robot: RobotProfile, registry: Registry):
    def run(text: str) -> Outcome:
        path = tmp_path / "flood.yaml"
        path.write_text(text, encoding="utf-8")
        compiled = compile_tree(path, {}, paper_robot.sensor_names, registry)
        scenario = "segments:\n  - sensors: {front: 255, left: 255, right: 255}\n"
        script = parse_scenario(load_text(scenario, "<s>"), "<s>", paper_robot.sensor_names)
        robot = MockRobot(paper_robot, script)
        kinematics = Kinematics.of(paper_robot)
        runner = Runner(compiled, robot, kinematics, time_limit_s=60.0, mounts=paper_robot.sensors)
        return runner.run()

    return run


def succeeds(run_tree, *steps: str, **where: str) -> bool:
    outcome = run_tree(tree(*steps, **where))
    assert outcome.judged_by == "tree", outcome
    return outcome.outcome == "escaped"


def box(opened: list[tuple[tuple[int, int], int]]) -> list[tuple[tuple[int, int], int, bool]]:
    """Every inner wall of the 3 x 3 maze known: open where `opened` says, else a wall."""
    walls = []
    for col in range(3):
        for row in range(3):
            for direction in (EAST, NORTH):
                if (col, row)[direction] < 2:  # an inner wall
                    walls.append(((col, row), direction, ((col, row), direction) not in opened))
    return walls


# A path along the west side, then the north: (0,0) (0,1) (0,2) (1,2) (2,2).
WEST_AND_NORTH = [((0, 0), NORTH), ((0, 1), NORTH), ((0, 2), EAST), ((1, 2), EAST)]


@pytest.mark.parametrize(
    ("side", "downhill"), [("front", True), ("right", True), ("left", False), ("back", False)]
)
def test_on_an_unseen_map_both_ways_into_the_maze_are_downhill(run_tree, side, downhill) -> None:
    steps = ('Flood: {target: "2,2"}', f"Downhill: {{side: {side}}}")
    assert succeeds(run_tree, *steps) is downhill  # left and back: the outer wall


def test_a_known_wall_is_not_downhill_and_the_other_way_is(run_tree) -> None:
    Seen.walls = [((0, 0), NORTH, True)]
    assert not succeeds(run_tree, 'Flood: {target: "2,2"}', "Downhill: {side: front}")
    assert succeeds(run_tree, 'Flood: {target: "2,2"}', "Downhill: {side: right}")


def test_the_known_flood_counts_an_unseen_wall_a_wall(run_tree) -> None:
    Seen.walls = [((0, 0), EAST, False)]  # east seen open, north not seen
    known = 'Flood: {target: "2,2", unknown: wall}'
    assert not succeeds(run_tree, known, "Downhill: {side: right}")  # no known way on from (1,0)
    Seen.walls = box(WEST_AND_NORTH)
    assert succeeds(run_tree, known, "Downhill: {side: front}")
    assert not succeeds(run_tree, known, "Downhill: {side: right}")  # a wall


def test_downhill_follows_the_flood_round_a_wall(run_tree) -> None:
    """From (0,1) heading east, its east wall known: the way is north, the robot's left."""
    Seen.walls = [((0, 1), EAST, True), ((0, 2), EAST, False)]
    steps = ('Flood: {target: "2,1"}',)
    assert succeeds(run_tree, *steps, "Downhill: {side: left}", start="0,1", heading="east")
    assert not succeeds(run_tree, *steps, "Downhill: {side: front}", start="0,1", heading="east")


@pytest.mark.parametrize(("target", "there"), [("0,0", True), ("1,0 0,0", True), ("2,2", False)])
def test_at_target_is_the_robots_cell_among_the_floods_targets(run_tree, target, there) -> None:
    assert succeeds(run_tree, f'Flood: {{target: "{target}"}}', "AtTarget") is there


def test_no_side_is_downhill_in_the_target(run_tree) -> None:
    for side in ("front", "right"):
        assert not succeeds(run_tree, 'Flood: {target: "0,0"}', f"Downhill: {{side: {side}}}")


@pytest.mark.parametrize(
    ("side", "downhill"), [("left", True), ("back", True), ("front", False), ("right", False)]
)
def test_toward_an_exit_an_unseen_outer_side_is_downhill_out_of_the_maze(
    run_tree, side, downhill
) -> None:
    """In the south-west corner heading north, west and south lead out (0 beyond them); the
    cells ahead and to the right are as near a way out as the corner."""
    assert succeeds(run_tree, "Flood: {target: exit}", f"Downhill: {{side: {side}}}") is downhill


def test_toward_an_exit_a_known_outer_wall_is_no_way_out(run_tree) -> None:
    Seen.walls = [((0, 0), WEST, True), ((0, 0), SOUTH, True)]
    for side, downhill in (("left", False), ("back", False), ("front", True), ("right", True)):
        steps = ("Flood: {target: exit}", f"Downhill: {{side: {side}}}")
        assert succeeds(run_tree, *steps) is downhill, side


def test_downhill_seen_wants_the_side_seen_open(run_tree) -> None:
    steps = ("Flood: {target: exit}", "Downhill: {side: back, seen: true}")
    assert not succeeds(run_tree, *steps)  # behind the start: downhill, but not seen
    Seen.walls = [((0, 0), SOUTH, False)]
    assert succeeds(run_tree, *steps)


def test_at_target_toward_an_exit_is_out_of_the_maze(run_tree) -> None:
    assert not succeeds(run_tree, "Flood: {target: exit}", "AtTarget")
    assert succeeds(run_tree, "Flood: {target: exit}", "StepOut", "AtTarget")
    known = "Flood: {target: exit, unknown: wall}"  # no way out known, yet out is out
    assert succeeds(run_tree, known, "StepOut", "AtTarget")
    assert not succeeds(run_tree, 'Flood: {target: "0,0"}', "StepOut", "AtTarget")


def test_a_path_out_is_proven_when_no_unseen_side_could_be_nearer(run_tree) -> None:
    proven = "PathProven: {start: '1,1', goal: exit}"
    assert not succeeds(run_tree, proven)  # nothing seen: no way out known
    Seen.walls = [((1, 1), EAST, False), ((2, 1), EAST, False)]  # east, out: 2 cells
    assert succeeds(run_tree, proven)  # the middle cell is 2 from every side
    assert not succeeds(run_tree, "PathProven: {start: '0,1', goal: exit}")  # no known way from it


def test_the_path_is_proven_when_the_known_one_is_as_short_as_any_could_be(run_tree) -> None:
    proven = 'PathProven: {start: "0,0", goal: "2,2"}'
    assert not succeeds(run_tree, proven)  # nothing seen: no path known
    Seen.walls = box(WEST_AND_NORTH)  # every wall known: the one path is the shortest
    assert succeeds(run_tree, proven)
    Seen.walls = [(c, d, False) for c, d in WEST_AND_NORTH]  # a 4-cell path, the rest unseen
    assert succeeds(run_tree, proven)  # no path can be shorter than 4 cells
    Seen.walls = [(c, d, False) for c, d in WEST_AND_NORTH[:2]] + [((0, 2), EAST, True)]
    assert not succeeds(run_tree, proven)  # blocked at the top: no path known


def test_downhill_cells_counts_the_straight_stretch(run_tree) -> None:
    Seen.walls = box(WEST_AND_NORTH)
    steps = (
        'Flood: {target: "2,2", unknown: wall}',
        'DownhillCells: {cells: "{run}"}',
        'KeepCount: {count: "{run}"}',
    )
    assert succeeds(run_tree, *steps)  # north along the west side: two cells, then a corner
    assert succeeds(run_tree, *steps, start="0,2", heading="east")  # east along the north: two
    assert not succeeds(run_tree, *steps, start="0,2", heading="south")  # back: uphill
    assert KeepCount.kept == [2, 2]


def test_one_flood_node_floods_again_only_when_a_wall_is_seen(run_tree) -> None:
    """One Flood ticked four times: an opening seen keeps the flood that counts unknown walls
    open (it is the same), a wall seen makes a new one; and so does an opening turned wall."""
    SeenInTurn.batches = [
        [],
        [((0, 0), EAST, False)],  # an opening: nothing changes for the optimistic flood
        [((0, 0), NORTH, True)],  # a wall: flood again
        [((0, 0), EAST, True)],  # the opening was a wall after all: flood again
    ]
    body = "Sequence: [SeenInTurn, {Flood: {target: '0,2'}}, KeepDistances]"
    assert succeeds(run_tree, f"Repeat: {{num_cycles: 4, child: {{{body}}}}}")
    first, same, walled, both = KeepDistances.kept
    assert same is first and walled is not first and both is not walled
    assert (first.of((0, 0)), walled.of((0, 0)), both.of((0, 0))) == (2, 4, None)


# -- load-time errors


def problems(text: str, tmp_path: Path, registry: Registry, paper_robot: RobotProfile) -> str:
    path = tmp_path / "bad.yaml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    with pytest.raises(MazebotError) as caught:
        compile_tree(path, {}, paper_robot.sensor_names, registry)
    return str(caught.value)


@pytest.mark.parametrize(
    ("step", "where", "message"),
    [
        ("Flood: {target: ''}", "4:25", "port 'target': expected exit, centre or cells"),
        ("Flood: {target: '1;2'}", "4:25", "port 'target': expected a cell as COL,ROW"),
        ("Flood: {unknown: maybe}", "4:26", "port 'unknown': expected one of open, wall"),
        ("Downhill: {side: hand}", "4:26", "port 'side': expected one of front, left, right"),
        ("PathProven: {start: here}", "4:29", "port 'start': expected a cell as COL,ROW"),
        ("DownhillCells: {cells: 3}", "4:32", "output port 'cells' must name a blackboard entry"),
        ("Flood: {distances: 5}", "4:28", "output port 'distances' must name a blackboard"),
    ],
)
def test_bad_ports_are_rejected_when_the_tree_loads_with_where(
    tmp_path, registry, paper_robot, step, where, message
) -> None:
    text = f"trees:\n  Main:\n    Sequence:\n      - {step}\n"
    found = problems(text, tmp_path, registry, paper_robot)
    assert f"bad.yaml:{where}" in found and message in found, found


def test_a_condition_read_before_any_flood_is_a_load_time_error(
    tmp_path, registry, paper_robot
) -> None:
    text = "trees:\n  Main:\n    Sequence:\n      - StartMap\n      - Downhill: {side: front}\n"
    found = problems(text, tmp_path, registry, paper_robot)
    assert "bad.yaml:5:" in found
    assert "blackboard entry 'distances' is read before any node writes it" in found


def test_a_map_given_where_distances_are_read_is_a_load_time_error(
    tmp_path, registry, paper_robot
) -> None:
    text = (
        "trees:\n  Main:\n    Sequence:\n      - StartMap\n      - AtTarget: {distances: '{map}'}\n"
    )
    found = problems(text, tmp_path, registry, paper_robot)
    assert "port 'distances' takes a distances, but 'map' holds a map" in found


def test_ends_own_run_must_be_true_or_false(tmp_path, registry, paper_robot) -> None:
    text = "ends_own_run: yes please\ntrees:\n  Main: StartMap\n"
    found = problems(text, tmp_path, registry, paper_robot)
    assert "bad.yaml:1:15: 'ends_own_run' must be true or false" in found, found


# -- the nodes on their own: a target outside the maze, the reasons, when PathProven works again


def lone(kind: type[Leaf], cell_map: CellMap, **values: object) -> Leaf:
    """A node with its ports set and the map handed to it, as the blackboard would, and a
    blackboard that takes what it writes."""
    made = kind(kind.__name__, values)
    made.map = cell_map  # type: ignore[attr-defined]
    made.ctx = SimpleNamespace(blackboard=SimpleNamespace(set=lambda key, value: None))
    return made


def small_map() -> CellMap:
    return CellMap(3, 3, 30.0, 1.2, "centre")


@pytest.mark.parametrize(("kind", "port"), [("Flood", "target"), ("PathProven", "goal")])
def test_a_target_cell_outside_the_maze_is_an_error_naming_the_node(kind, port) -> None:
    """Only the map knows the maze's size, so the check waits for it: 3,0 is outside 3x3."""
    made = lone(Flood if kind == "Flood" else PathProven, small_map(), **{port: "1,1 3,0"})
    with pytest.raises(MazebotError) as caught:
        made.update()
    assert str(caught.value) == f"{kind}: port '{port}': goal cell 3,0 is outside 3x3"


def test_flood_says_how_many_cells_reach_the_target() -> None:
    walled = small_map()
    walled.set_wall((0, 0), EAST, True)
    walled.set_wall((0, 0), NORTH, True)  # the corner cut off from the rest
    made = lone(Flood, walled, target="2,2")
    assert made.update() == Status.SUCCESS
    assert made.feedback_message == "8 cells reach the target"


def test_path_proven_works_the_path_out_again_only_when_the_map_changes(monkeypatch) -> None:
    """Ticked reactively, it looks again only at a changed map (or another one)."""
    calls: list[bool] = []

    def counted(*args: object) -> bool:
        calls.append(flood_module.proven(*args))
        return calls[-1]

    monkeypatch.setattr(flood_nodes, "proven", counted)
    cell_map = small_map()
    made = lone(PathProven, cell_map, start="0,0", goal="0,1")
    assert [made.update() for _ in range(3)] == [Status.FAILURE] * 3
    assert calls == [False]
    cell_map.set_wall((0, 0), NORTH, False)  # the one-cell path seen open
    assert [made.update() for _ in range(3)] == [Status.SUCCESS] * 3
    assert calls == [False, True]
    made.map = small_map()  # another map, as it was at first
    assert made.update() == Status.FAILURE
    assert calls == [False, True, False]


def test_downhill_cells_counts_no_more_than_most_and_says_how_many(run_tree) -> None:
    Seen.walls = box(WEST_AND_NORTH)
    steps = (
        'Flood: {target: "2,2", unknown: wall}',
        'DownhillCells: {most: 1, cells: "{run}"}',
        'KeepCount: {count: "{run}"}',
    )
    assert succeeds(run_tree, *steps)  # two cells north downhill, one counted
    assert KeepCount.kept == [1]
    outcome = run_tree(tree(*steps, start="0,2", heading="south"))  # back: uphill
    assert "at DownhillCells: 0 cells straight ahead" in outcome.reason, outcome.reason
