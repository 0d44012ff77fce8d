"""The flood of flood fill: each cell's distance in cells to a set of target cells over the
walls a map knows, and what the micromouse tests with it.

A flood is a breadth-first search from the targets. With `unknown_open` a wall the robot has
not seen counts as open (the optimistic flood it explores by); without, as a wall (the flood
of the paths it knows, that a speed run follows). A known wall is never crossed either way.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from typing import ClassVar

from mazebot.cell_map import STEPS, CellMap
from mazebot.maze_grid import Cell


@dataclass(frozen=True)
class Distances:
    """A flood: the distance of every cell that reaches a target (absent: none reaches)."""

    port_type: ClassVar[str] = "distances"
    cells: dict[Cell, int]
    targets: frozenset[Cell]
    unknown_open: bool

    def of(self, cell: Cell) -> int | None:
        """The cell's distance to the nearest target in cells, or None if it reaches none."""
        return self.cells.get(cell)


def passable(maze_map: CellMap, cell: Cell, direction: int, unknown_open: bool) -> bool:
    """Whether the flood may step from `cell` toward `direction`: inside the maze, and open
    (or, with `unknown_open`, not known to be a wall)."""
    dx, dy = STEPS[direction]
    if not maze_map.inside((cell[0] + dx, cell[1] + dy)):
        return False
    wall = maze_map.wall(cell, direction)
    return wall is False or (unknown_open and wall is None)


def flood(maze_map: CellMap, targets: Iterable[Cell], unknown_open: bool = True) -> Distances:
    """Every cell's distance in cells to the nearest of `targets` over the map's walls.

    It reads the walls as CellMap keeps them, each under the east or north side of its
    cell (CellMap.wall without a call a step: a flood runs at every cell of a run)."""
    cols, rows, walls = maze_map.cols, maze_map.rows, maze_map.walls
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
    return Distances(cells, goal, unknown_open)


def proven(maze_map: CellMap, start: Cell, goal: Iterable[Cell]) -> bool:
    """Whether the shortest path the map knows from `start` to the goal is the shortest
    there is: the flood over the known openings reaches the start as soon as the flood with
    every unknown wall open does (no unknown wall could make a shorter path)."""
    goal = frozenset(goal)
    known = flood(maze_map, goal, unknown_open=False).of(start)
    return known is not None and known == flood(maze_map, goal, unknown_open=True).of(start)
