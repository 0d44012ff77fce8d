"""The flood of flood fill: each cell's distance in cells to a set of target cells over the
walls a map knows, and what the micromouse tests with it.

A flood is a breadth-first search from the targets. With `unknown_open` a wall the robot has
not seen counts as open (the optimistic flood it explores by); without, as a wall (the flood
of the paths it knows, that a speed run follows). A known wall is never crossed either way.

Toward an exit (`EXIT`: the robot does not know where the gap is) the flood starts outside:
the cell beyond every boundary side that may be open is a target at distance 0, so each
cell's distance is how far it is from leaving the maze.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import ClassVar

from mazebot.cell_map import EXIT, STEPS, CellMap
from mazebot.maze_grid import Cell


@dataclass(frozen=True)
class Distances:
    """A flood: the distance of every cell that reaches a target (absent: none reaches)."""

    port_type: ClassVar[str] = "distances"
    cells: dict[Cell, int]
    targets: frozenset[Cell]
    unknown_open: bool
    exit_of: tuple[int, int] | None = None  # toward an exit: the maze's size (cols, rows)

    @property
    def leaves(self) -> bool:
        """A flood toward an exit: its targets are outside the maze."""
        return self.exit_of is not None

    def of(self, cell: Cell) -> int | None:
        """The cell's distance to the nearest target in cells, or None if it reaches none."""
        return self.cells.get(cell)

    def reached(self, cell: Cell) -> bool:
        """Whether a cell is where the flood leads: a target, or out of the maze for an exit."""
        if self.exit_of is None:
            return cell in self.targets
        return not (0 <= cell[0] < self.exit_of[0] and 0 <= cell[1] < self.exit_of[1])


def passable(
    maze_map: CellMap, cell: Cell, direction: int, unknown_open: bool, leave: bool = False
) -> bool:
    """Whether the flood may step from `cell` toward `direction`: inside the maze (or, with
    `leave`, out of it), and open (or, with `unknown_open`, not known to be a wall)."""
    dx, dy = STEPS[direction]
    if not (leave or maze_map.inside((cell[0] + dx, cell[1] + dy))):
        return False
    wall = maze_map.wall(cell, direction)
    return wall is False or (unknown_open and wall is None)


def ways_out(maze_map: CellMap, unknown_open: bool) -> frozenset[Cell]:
    """The cells just outside the maze beyond every boundary side that is open (or, with
    `unknown_open`, not known to be a wall): an exit flood's targets."""
    cols, rows = maze_map.cols, maze_map.rows
    sides = [((col, 0), 3) for col in range(cols)] + [((col, rows - 1), 1) for col in range(cols)]
    sides += [((0, row), 2) for row in range(rows)] + [((cols - 1, row), 0) for row in range(rows)]
    return frozenset(
        (cell[0] + STEPS[direction][0], cell[1] + STEPS[direction][1])
        for cell, direction in sides
        if passable(maze_map, cell, direction, unknown_open, leave=True)
    )


def flood(maze_map: CellMap, targets: Iterable[Cell] | str, unknown_open: bool = True) -> Distances:
    """Every cell's distance in cells to the nearest of `targets` over the map's walls;
    `targets` EXIT floods from the ways out (ways_out), each 0 beyond its boundary side.

    It reads the walls as CellMap keeps them, each under the east or north side of its
    cell (CellMap.wall without a call a step: a flood runs at every cell of a run)."""
    cols, rows, walls = maze_map.cols, maze_map.rows, maze_map.walls
    leaves = targets == EXIT
    if isinstance(targets, str):
        goal = ways_out(maze_map, unknown_open) if leaves else frozenset()
    else:
        goal = frozenset(t for t in targets if maze_map.inside(t))
    cells = dict.fromkeys(goal, 0)
    queue = deque(goal)
    while queue:
        cell = queue.popleft()
        col, row = cell
        step = cells[cell] + 1
        for near, edge in (
            ((col + 1, row), (cell, 0)),
            ((col, row + 1), (cell, 1)),
            ((col - 1, row), ((col - 1, row), 0)),
            ((col, row - 1), ((col, row - 1), 1)),
        ):
            if near in cells or not (0 <= near[0] < cols and 0 <= near[1] < rows):
                continue
            wall = walls.get(edge)
            if wall is False or (unknown_open and wall is None):
                cells[near] = step
                queue.append(near)
    return Distances(cells, goal, unknown_open, (cols, rows) if leaves else None)


def proven(maze_map: CellMap, start: Cell, goal: Iterable[Cell] | str) -> bool:
    """Whether the shortest path the map knows from `start` to the goal (cells, or EXIT) is
    the shortest there is: the flood over the known openings reaches the start as soon as
    the flood with every unknown wall open does (no unknown wall could make a shorter path)."""
    goal = goal if isinstance(goal, str) else frozenset(goal)
    known = flood(maze_map, goal, unknown_open=False).of(start)
    return known is not None and known == flood(maze_map, goal, unknown_open=True).of(start)
