"""What the tests of the trees that mark passages share (tests/test_tremaux.py,
tests/test_backtrack.py): small generated mazes at 30 cm cells, runs with the paper's
robot, and a test node that hands a test the run's map, marks and all.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Any, ClassVar

from maze_files import generated_file
from py_trees.common import Status

from mazebot.cell_map import STEPS, CellMap
from mazebot.maze import load_maze
from mazebot.node import Leaf
from mazebot.node_type import NodeType
from mazebot.outcome import Outcome
from mazebot.ports import Entry
from mazebot.registry import Registry, discover
from mazebot.session import run
from mazebot.settings import RunSettings

ROOT = Path(__file__).resolve().parent.parent
TREES = ROOT / "trees"
MAZES = ROOT / "mazes"
ROBOT = str(ROOT / "robots" / "ev3_paper.yaml")
NORTH = 1

# (cols, rows, algorithm, braid %, goal, seed): perfect mazes to the exit in the north wall
# of the north-east cell, and braided ones (loops) to the centre room.
GENERATED = [
    (5, 5, "backtracker", 0, "exit", 1),
    (6, 6, "prims", 0, "exit", 2),
    (6, 6, "backtracker", 30, "centre", 1),
    (6, 6, "kruskal", 30, "centre", 3),
]
NAMES = [f"{a}_{c}x{r}_braid{b}_{g}_{s}" for c, r, a, b, g, s in GENERATED]


def write_mazes(folder: Path) -> dict[str, Path]:
    """The GENERATED mazes as YAML files of 30 cm cells, by name."""
    files = {}
    for name, (cols, rows, algorithm, braid, goal, seed) in zip(NAMES, GENERATED, strict=True):
        size = (cols, rows)
        files[name] = generated_file(
            folder, name, size, algorithm, goal=goal, seed=seed, braid_pct=braid
        )
    return files


def goal_outcome(name: str) -> str:
    """What the referee says when a run gets out of the GENERATED maze `name`."""
    return "escaped" if "_exit_" in name else "reached_goal"


class KeepMap(Leaf):
    """Hold on to the run's map (the object itself: at the end of the run it has every
    mark; a test node)."""

    category = "condition"
    ports = (Entry("map", CellMap, "the map"),)
    kept: ClassVar[list[CellMap]] = []
    map: CellMap

    def update(self) -> Status:
        KeepMap.kept[:] = [self.map]
        return Status.SUCCESS


def keeping_registry() -> Registry:
    found = discover()
    found.add(NodeType.leaf(KeepMap, origin="tests:KeepMap"))
    return found


def run_tree(tree: Path, maze: Path, registry: Registry | None = None, **options: Any) -> Outcome:
    """One run of `mazebot run TREE --maze MAZE` with the paper's robot, in this process."""
    settings = RunSettings(tree=str(tree), maze=str(maze), robot=ROBOT, **options)
    return run(settings, registry=registry)


def keeping(folder: Path, tree: str, move: str) -> Path:
    """trees/`tree` with its move subtree `move` run after a KeepMap."""
    path = folder / f"keeping_{tree}"
    path.write_text(
        textwrap.dedent(
            f"""\
            include: [{TREES / tree}]
            params:
              move: KeepThenMove
            main: Main
            trees:
              Main:
                Sequence:
                  - SubTree: {{id: StartCells, _autoremap: true}}
                  - SubTree: {{id: MarkedCells, _autoremap: true}}
              KeepThenMove:
                Sequence:
                  - KeepMap
                  - SubTree: {{id: {move}, _autoremap: true}}
            """
        ),
        encoding="utf-8",
    )
    return path


def true_passage(maze_file: Path, cell: tuple[int, int], direction: int) -> bool:
    """Whether the maze has an opening on one side of a cell (its exit included)."""
    maze = load_maze(maze_file)
    beyond = (cell[0] + STEPS[direction][0], cell[1] + STEPS[direction][1])
    inside = [c for c in (cell, beyond) if 0 <= c[0] < maze.cols and 0 <= c[1] < maze.rows]
    if len(inside) == 2:
        return beyond in maze.open_neighbours(*cell)
    return (cell, direction) == ((maze.cols - 1, maze.rows - 1), NORTH)


def marks_problems(cell_map: CellMap, maze_file: Path, path_cells: int) -> list[str]:
    """What is wrong with the marks a run left: a passage crossed more than twice, a mark
    on a wall, or marks that do not add up to the crossings of the run's path."""
    wrong = [f"{c} {d} marked {n} times" for (c, d), n in cell_map.marks.items() if n > 2]
    wrong += [f"{c} {d} is a wall" for c, d in cell_map.marks if not true_passage(maze_file, c, d)]
    if sum(cell_map.marks.values()) != path_cells:
        wrong.append(f"{sum(cell_map.marks.values())} marks for {path_cells} crossings")
    return wrong
