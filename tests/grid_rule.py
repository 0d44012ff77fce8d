"""The wall follower's and Pledge's rules on a maze's grid: what `trees/wall_follower.yaml`
and `trees/pledge.yaml` should do.

The answer the physics is checked against. It knows the maze's walls (the trees find them)
and moves from cell to cell with the trees' choices. The wall follower, at each cell: the
hand's side if it is open, else straight on, else the other side, else back. It stops when
it is in a goal cell (or, for an exit maze, has left the maze through the exit) or when it
comes into a cell with a heading it came into it with before (the tree's `Visited:
{same_heading: true, times: 2}`; the start is no arrival): from there it would go round
for ever. Pledge counts its quarter turns (left +1, right -1; back is 2 the way away from
the hand, as TurnTo turns it): while the count is 0, straight on, else the side away from
the hand, else back; otherwise the wall follower's choice. The tree has no repeat test;
here it stops when it comes into a cell with a heading and a count it had before.

Directions are mazebot.cell_map's: quarter turns counter-clockwise from east (0 east,
1 north, 2 west, 3 south); cells are (col, row) from the south-west corner.
"""

from __future__ import annotations

from dataclasses import dataclass

from mazebot.cell_map import STEPS
from mazebot.maze import Maze
from mazebot.maze_grid import Cell

HAND = {"left": 1, "right": -1}
"""The hand's side as quarter turns from the heading."""

GOAL, REPEAT, BOXED = "goal", "repeat", "boxed"
"""Why a grid run ended: a goal cell (or out through the exit), a repeated arrival, or a
start cell walled on every side."""


@dataclass(frozen=True)
class GridRun:
    """The cells a grid run entered (the start first; out of an exit, the cell outside it),
    how many times it turned on the way (a turn back is one, as the tree's TurnTo counts
    it), and why it ended."""

    cells: tuple[Cell, ...]
    turns: int
    end: str

    @property
    def reached(self) -> bool:
        return self.end == GOAL

    @property
    def moves(self) -> int:
        return len(self.cells) - 1


def start_pose(maze: Maze) -> tuple[Cell, int]:
    """The start cell and heading, as the tree's parameters get them (mazebot.maze_params)."""
    cell = maze.cell_of(maze.start.x_cm, maze.start.y_cm)
    assert cell is not None, f"{maze.name}: the start is outside the grid"
    return cell, round(maze.start.heading_deg / 90) % 4


def exit_sides(maze: Maze) -> frozenset[tuple[Cell, int]]:
    """(cell, direction) of each opening in the outer wall: each one-cell piece of an exit."""
    c = maze.cell_cm
    sides = set()
    for gap in maze.exits:
        x1, x2 = sorted((gap.x1 / c, gap.x2 / c))
        y1, y2 = sorted((gap.y1 / c, gap.y2 / c))
        if round(y1) == round(y2):  # along a row of posts: the south or north wall
            row, direction = (0, 3) if round(y1) == 0 else (maze.rows - 1, 1)
            sides |= {((col, row), direction) for col in range(round(x1), round(x2))}
        else:  # the west or east wall
            col, direction = (0, 2) if round(x1) == 0 else (maze.cols - 1, 0)
            sides |= {((col, row), direction) for row in range(round(y1), round(y2))}
    return frozenset(sides)


def follow_wall(maze: Maze, hand: str = "left") -> GridRun:
    """Follow the wall with `hand` from the maze's start until the goal or a repeat."""
    return _walk(maze, hand, pledge=False)


def pledge(maze: Maze, hand: str = "right") -> GridRun:
    """Pledge with `hand` from the maze's start until the goal or a repeat of its state."""
    return _walk(maze, hand, pledge=True)


def _walk(maze: Maze, hand: str, pledge: bool) -> GridRun:
    turn = HAND[hand]
    back = -2 * turn  # TurnTo turns back away from the hand
    gaps = exit_sides(maze)
    cell, heading = start_pose(maze)
    cells = [cell]
    turns = count = 0
    seen: set[tuple[Cell, int, int]] = set()
    limit = 64 * maze.cols * maze.rows  # Pledge's count may grow; a bound on the walk
    while len(cells) <= limit:
        if cell in maze.goal_cells:
            return GridRun(tuple(cells), turns, GOAL)
        neighbours = maze.open_neighbours(*cell)
        choices = (0, -turn, back) if pledge and count == 0 else (turn, 0, -turn, back)
        for quarters in choices:  # in the order of the tree's Fallbacks
            direction = (heading + quarters) % 4
            step = STEPS[direction]
            ahead = cell[0] + step[0], cell[1] + step[1]
            if ahead in neighbours or (cell, direction) in gaps:
                break
        else:
            return GridRun(tuple(cells), turns, BOXED)
        turns += quarters != 0
        count += quarters
        cell, heading = ahead, direction
        cells.append(cell)
        if not (0 <= cell[0] < maze.cols and 0 <= cell[1] < maze.rows):
            return GridRun(tuple(cells), turns, GOAL)  # out through the exit
        state = (cell, heading, count if pledge else 0)
        if state in seen and cell not in maze.goal_cells:
            return GridRun(tuple(cells), turns, REPEAT)
        seen.add(state)
    raise AssertionError(f"{maze.name}: {limit} moves without a repeat")
