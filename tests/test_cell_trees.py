"""The cell-by-cell trees in the simulator: trees/wall_follower.yaml (either hand) and
trees/pledge.yaml escape small generated mazes with the paper's robot at 30 cm cells, the
run's maze filling their maze parameters (a --set wins); round an island the wall
follower gives up where Pledge's turn counter takes it out; and the map the robot builds
holds the maze's walls.
"""

from __future__ import annotations

import copy
import textwrap
from pathlib import Path
from typing import Any, ClassVar

import pytest
from maze_files import generated_file
from py_trees.common import Status

from mazebot.cell_map import STEPS, CellMap, CellPose
from mazebot.maze import Maze, load_maze
from mazebot.maze_params import MAZE_PARAMS, maze_params
from mazebot.node import Leaf
from mazebot.node_type import NodeType
from mazebot.outcome import Outcome
from mazebot.ports import Entry
from mazebot.registry import Registry, discover
from mazebot.session import run
from mazebot.settings import RunSettings
from mazebot.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent
TREES = ROOT / "trees"
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")

# Small perfect mazes (no loops: every wall joins the outer wall), an exit in the north
# wall of the north-east cell, the start in the south-west one facing north.
GENERATED = [(5, 5, "backtracker", 1), (6, 6, "prims", 2), (6, 5, "kruskal", 3)]
CELL_TREES = [
    ("wall_follower.yaml", "left"),
    ("wall_follower.yaml", "right"),
    ("pledge.yaml", "right"),
    ("pledge.yaml", "left"),
]

# A ring road round an island (a block of walls that does not touch the outer wall), the
# exit in the north wall of the north-east corner. The robot starts on the south side of
# the ring facing east: the island on its left.
ISLAND = """\
name: island
cell_cm: 30
wall_thickness_cm: 1.2
start: {cell: [2, 0], heading: east}
goal: exit
map: |
  o---o---o---o---o   o
  |                   |
  o   o---o---o---o   o
  |   |           |   |
  o   o   o   o   o   o
  |   |           |   |
  o   o   o   o   o   o
  |   |           |   |
  o   o---o---o---o   o
  |                   |
  o---o---o---o---o---o
"""


@pytest.fixture(scope="module")
def mazes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("cell_mazes")
    files = {}
    for cols, rows, algorithm, seed in GENERATED:
        name = f"{algorithm}_{cols}x{rows}_{seed}"
        files[name] = generated_file(folder, name, (cols, rows), algorithm, goal="exit", seed=seed)
    files["island"] = folder / "island.yaml"
    files["island"].write_text(ISLAND, encoding="utf-8")
    return files


def run_tree(
    tree: str | Path, maze: Path, registry: Registry | None = None, **options: Any
) -> Outcome:
    """One run of `mazebot run TREE --maze MAZE` with the paper's robot, in this process."""
    settings = RunSettings(tree=str(tree), maze=str(maze), robot=ROBOT, **options)
    return run(settings, registry=registry)


@pytest.mark.parametrize(("tree", "hand"), CELL_TREES)
@pytest.mark.parametrize("maze", [f"{a}_{c}x{r}_{s}" for c, r, a, s in GENERATED])
def test_the_cell_trees_escape_small_perfect_mazes(mazes, tree: str, hand: str, maze: str) -> None:
    outcome = run_tree(TREES / tree, mazes[maze], overrides={"hand": hand})
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason
    assert outcome.details["faults"] == []
    assert outcome.turns >= load_maze(mazes[maze]).route_turns


def test_the_hand_decides_the_way_round(mazes) -> None:
    """The same maze, the other hand: another path (another number of turns or distance)."""
    maze = mazes["backtracker_5x5_1"]
    left = run_tree(TREES / "wall_follower.yaml", maze, overrides={"hand": "left"})
    right = run_tree(TREES / "wall_follower.yaml", maze, overrides={"hand": "right"})
    assert (left.turns, round(left.distance_cm)) != (right.turns, round(right.distance_cm))


def test_the_runs_maze_fills_the_trees_maze_parameters(mazes, tmp_path) -> None:
    maze_file = mazes["island"]
    trace = tmp_path / "trace.jsonl"
    run_tree(TREES / "pledge.yaml", maze_file, trace=str(trace))
    header, _, _ = read_trace(trace)
    from_maze = maze_params(load_maze(maze_file))
    assert from_maze["start_cell"] == "2,0" and from_maze["start_heading"] == "east"
    assert {name: header["params"][name] for name in MAZE_PARAMS} == from_maze
    assert header["overrides"] == {}


def test_a_set_overrides_the_mazes_parameter(mazes, tmp_path) -> None:
    """--set goal=0,0 (the start cell) against the maze's exit: the tree believes it has
    arrived before it moves, and stops; the referee calls that a false exit."""
    trace = tmp_path / "trace.jsonl"
    outcome = run_tree(
        TREES / "wall_follower.yaml",
        mazes["backtracker_5x5_1"],
        overrides={"goal": "0,0"},
        trace=str(trace),
    )
    header, _, _ = read_trace(trace)
    assert header["params"]["goal"] == "0,0"
    assert header["params"]["maze_size"] == "5x5"  # the others still from the maze
    assert outcome.outcome == "false_exit"
    assert outcome.distance_cm == 0.0


def test_round_an_island_the_wall_follower_gives_up(mazes) -> None:
    """Left hand on the island: it goes round it, comes into its second cell again with
    the same heading, and the tree fails (its Visited same-heading check) rather than
    going round for ever."""
    outcome = run_tree(TREES / "wall_follower.yaml", mazes["island"], overrides={"hand": "left"})
    assert (outcome.outcome, outcome.judged_by) == ("failed", "tree"), outcome.reason
    assert "the tree failed at Visited: cell 3,0 entered heading east 2 times" in outcome.reason
    assert outcome.turns == 4  # once round: four lefts
    assert outcome.details["faults"] == []
    x_cm, y_cm = outcome.details["x_cm"], outcome.details["y_cm"]
    assert load_maze(mazes["island"]).cell_of(x_cm, y_cm) == (3, 0)  # where it first came in


@pytest.mark.parametrize("hand", ["left", "right"])
def test_pledge_escapes_the_island_with_either_hand(mazes, hand: str) -> None:
    """With the left hand too, where the wall follower went round: its turn counter takes
    it off the island's wall."""
    outcome = run_tree(TREES / "pledge.yaml", mazes["island"], overrides={"hand": hand})
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee"), outcome.reason


def test_the_wall_follower_escapes_the_island_with_the_hand_on_the_outer_wall(mazes) -> None:
    outcome = run_tree(TREES / "wall_follower.yaml", mazes["island"], overrides={"hand": "right"})
    assert outcome.outcome == "escaped", outcome.reason


# -- the map the robot builds


class KeepMap(Leaf):
    """Keep a copy of the map and the pose each time it ticks, with the simulator's true
    pose (a test node)."""

    category = "condition"
    ports = (Entry("map", CellMap, "the map"), Entry("pose", CellPose, "the pose"))
    kept: ClassVar[list[tuple[CellMap, CellPose, tuple[float, float, float]]]] = []
    map: CellMap
    pose: CellPose

    def update(self) -> Status:
        truth = self.ctx.robot.pose()
        assert truth is not None
        KeepMap.kept.append((copy.deepcopy(self.map), copy.deepcopy(self.pose), truth))
        return Status.SUCCESS


@pytest.fixture(scope="module")
def registry() -> Registry:
    found = discover()
    found.add(NodeType.leaf(KeepMap, origin="tests:KeepMap"))
    return found


def truly_open(maze: Maze, cell: tuple[int, int], direction: int) -> bool:
    """Whether the maze has a passage (or its exit) on one side of a cell."""
    step = STEPS[direction]
    beyond = (cell[0] + step[0], cell[1] + step[1])
    inside = [c for c in (cell, beyond) if 0 <= c[0] < maze.cols and 0 <= c[1] < maze.rows]
    if len(inside) == 2:
        return beyond in maze.open_neighbours(*cell)
    if not inside:
        return False
    # the outer wall: open at the exit, north of the north-east cell
    edge = (inside[0], direction if inside[0] == cell else (direction + 2) % 4)
    return edge == ((maze.cols - 1, maze.rows - 1), 1)


@pytest.mark.parametrize("maze", [f"{a}_{c}x{r}_{s}" for c, r, a, s in GENERATED])
def test_every_wall_in_the_robots_map_is_the_mazes(mazes, registry, tmp_path, maze: str) -> None:
    """The wall follower's own subtrees, with a node that keeps the map before each move:
    what SenseWalls wrote and the pose it wrote it at are right, wall by wall, and the
    pose is the cell the robot is in."""
    tree = tmp_path / "mapping.yaml"
    tree.write_text(
        textwrap.dedent(
            f"""\
            include: [{TREES / "lib" / "wall_following.yaml"}]
            params:
              hand: left
              move: KeepThenFollow
            main: Main
            trees:
              Main:
                Sequence:
                  - SubTree: {{id: StartCells, _autoremap: true}}
                  - SubTree: {{id: Cells, _autoremap: true}}
              KeepThenFollow:
                Sequence:
                  - KeepMap
                  - SubTree: {{id: HandRule, _autoremap: true}}
            """
        ),
        encoding="utf-8",
    )
    KeepMap.kept.clear()
    outcome = run_tree(tree, mazes[maze], registry=registry)
    assert outcome.outcome == "escaped", outcome.reason
    the_maze = load_maze(mazes[maze])
    maze_map, _, _ = KeepMap.kept[-1]
    assert len(KeepMap.kept) >= len(the_maze.route())  # a map before every move
    assert len(maze_map.walls) > 2 * len(the_maze.route())
    wrong = [
        (cell, direction, wall)
        for (cell, direction), wall in maze_map.walls.items()
        if wall == truly_open(the_maze, cell, direction)
    ]
    assert wrong == []
    assert set(maze_map.visits) <= set(the_maze.reachable_cells())
    # before each move the pose is where the robot truly is, and which way it faces
    for _, pose, (x_cm, y_cm, heading_deg) in KeepMap.kept:
        assert the_maze.cell_of(x_cm, y_cm) == pose.cell
        assert round(heading_deg / 90) % 4 == pose.heading
