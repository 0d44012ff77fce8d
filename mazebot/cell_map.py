"""What a cell-by-cell robot believes: its pose (cell, heading) and its map of the maze.

Both live on the run's blackboard (the entries `pose` and `map` unless a tree names others),
made by the `StartMap` node and read and updated only by nodes. Cells are (col, row) from the
south-west corner, as in mazebot.maze; a direction is a number of quarter turns
counter-clockwise from east: 0 east, 1 north, 2 west, 3 south.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from mazebot.maze import centre_cells
from mazebot.maze_grid import Cell

DIRECTIONS = ("east", "north", "west", "south")
STEPS: tuple[Cell, ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))
SIDES = {"front": 0, "left": 1, "back": 2, "right": 3}
"""A side of the robot as quarter turns counter-clockwise from its heading."""
SIDE_CHOICES = ("front", "left", "right", "back", "hand", "away")
"""What a node's `side` port takes: `hand` is the side of its `hand` port, `away` the other."""
ARROWS = ">^<v"
EXIT = "exit"


def robot_side(side: str, hand: str) -> str:
    """`hand` and `away` as the robot's left or right; the other sides as they are."""
    if side == "hand":
        return hand
    if side == "away":
        return "right" if hand == "left" else "left"
    return side


def parse_size(text: str) -> tuple[int, int]:
    """'16x16' -> (16, 16); ValueError says what is wrong."""
    cols, x, rows = text.strip().lower().partition("x")
    if not (x and cols.strip().isdigit() and rows.strip().isdigit()):
        raise ValueError(f"expected COLSxROWS such as 16x16, got {text!r}")
    size = int(cols), int(rows)
    if not all(1 <= n <= 256 for n in size):
        raise ValueError(f"expected 1 to 256 columns and rows, got {text!r}")
    return size


def parse_cell(text: str) -> Cell:
    """'3,4' -> (3, 4): column, row from the south-west corner."""
    col, comma, row = text.strip().partition(",")
    if not (comma and col.strip().isdigit() and row.strip().isdigit()):
        raise ValueError(f"expected a cell as COL,ROW such as 0,0, got {text!r}")
    return int(col), int(row)


def parse_goal(text: str, size: tuple[int, int] | None = None) -> str | frozenset[Cell]:
    """'exit', 'centre' (the centre cells of `size`) or cells 'COL,ROW COL,ROW ...'."""
    word = text.strip().lower()
    if word == EXIT:
        return EXIT
    if word in ("centre", "center"):
        return centre_cells(*size) if size else frozenset()
    cells = [parse_cell(part) for part in word.split()]
    if not cells:
        raise ValueError(f"expected exit, centre or cells such as '7,7 7,8', got {text!r}")
    if size and (outside := [c for c in cells if not (c[0] < size[0] and c[1] < size[1])]):
        raise ValueError(
            f"goal cell {outside[0][0]},{outside[0][1]} is outside {size[0]}x{size[1]}"
        )
    return frozenset(cells)


def check_goal(text: str) -> None:
    """What a `goal` port accepts, checked when the tree loads."""
    parse_goal(text)


@dataclass
class CellPose:
    """Where the robot believes it is: a cell, a heading, its net quarter turns since the
    start (left +1, right -1; Pledge's turn counter), and how far its true heading is
    believed to be off the grid's (degrees, counter-clockwise), which the walls tell."""

    port_type: ClassVar[str] = "pose"
    cell: Cell
    heading: int
    turns: int = 0
    offset_deg: float = 0.0

    def direction(self, side: str) -> int:
        """The compass direction of one of the robot's sides."""
        return (self.heading + SIDES[side]) % 4

    def next_cell(self, side: str = "front", cells: int = 1) -> Cell:
        dx, dy = STEPS[self.direction(side)]
        return self.cell[0] + dx * cells, self.cell[1] + dy * cells

    def turn(self, quarters: int) -> None:
        self.heading = (self.heading + quarters) % 4
        self.turns += quarters

    def record(self) -> list[int]:
        return [self.cell[0], self.cell[1], self.heading, self.turns]


@dataclass
class CellMap:
    """The walls the robot has seen (True: a wall, False: open; unknown: absent), the cells
    it has entered and how often, and its passage marks. Knows the maze's size, cell and
    goal, as a contest robot does, but none of its walls."""

    port_type: ClassVar[str] = "map"
    cols: int
    rows: int
    cell_cm: float
    wall_cm: float
    goal: str | frozenset[Cell]
    walls: dict[tuple[Cell, int], bool] = field(default_factory=dict)
    visits: dict[Cell, int] = field(default_factory=dict)
    arrivals: dict[tuple[Cell, int], int] = field(default_factory=dict)
    marks: dict[tuple[Cell, int], int] = field(default_factory=dict)
    changes: int = 0  # counts every change, so a trace writes the map only when it changed

    def inside(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.cols and 0 <= cell[1] < self.rows

    def wall(self, cell: Cell, direction: int) -> bool | None:
        """Whether there is a wall on one side of a cell: None while unknown."""
        return self.walls.get(_edge(cell, direction))

    def set_wall(self, cell: Cell, direction: int, present: bool) -> None:
        """Note a wall (or an opening) on one side of a cell, seen from either cell."""
        edge = _edge(cell, direction)
        if self.walls.get(edge) != present:
            self.walls[edge] = present
            self.changes += 1

    def sight(self, cell: Cell, direction: int, cells: int = 3) -> tuple[float, bool] | None:
        """What the map says a sensor at the centre of `cell` looking along `direction`
        should read: the distance (cm) to the first known wall (True), or to the first side
        not known, or `cells` sides on (False: a reading at least that far); None when the
        cell's own side that way is not known. A wall beyond the cell is known only down a
        corridor, walls known on both sides of every cell crossed: where a side is open,
        the end of the wall beyond it faces the sensor, a few degrees off its line."""
        crossed, beside = 0, ((direction + 1) % 4, (direction + 3) % 4)
        while (known := self.wall(cell, direction)) is False and crossed < cells:
            crossed += 1
            cell = cell[0] + STEPS[direction][0], cell[1] + STEPS[direction][1]
            if not all(self.wall(cell, side) for side in beside):
                return (crossed - 0.5) * self.cell_cm + self.wall_cm / 2, False
        if known is None and crossed == 0:
            return None
        return (crossed + 0.5) * self.cell_cm - self.wall_cm / 2, known is True

    def at_goal(self, cell: Cell) -> bool:
        """In a goal cell, or (an exit goal) outside the maze."""
        return not self.inside(cell) if self.goal == EXIT else cell in self.goal

    def visit(self, cell: Cell) -> None:
        """The robot is in a cell (the start cell, or one it came into)."""
        self.visits[cell] = self.visits.get(cell, 0) + 1
        self.changes += 1

    def arrive(self, pose: CellPose) -> None:
        """The robot has come into a cell with a heading."""
        self.visit(pose.cell)
        key = (pose.cell, pose.heading)
        self.arrivals[key] = self.arrivals.get(key, 0) + 1

    def marks_at(self, cell: Cell, direction: int) -> int:
        """How many times the passage on one side of a cell has been marked (Trémaux)."""
        return self.marks.get(_edge(cell, direction), 0)

    def mark(self, cell: Cell, direction: int) -> int:
        """Mark the passage on one side of a cell once more, seen from either cell; its
        marks now."""
        edge = _edge(cell, direction)
        self.marks[edge] = self.marks.get(edge, 0) + 1
        self.changes += 1
        return self.marks[edge]

    def record(self, pose: CellPose | None) -> dict[str, Any]:
        """The map as a trace record: known walls and openings as [col, row, direction]."""
        return {
            "size": [self.cols, self.rows],
            "cell_cm": self.cell_cm,
            "walls": sorted([*c, d] for (c, d), wall in self.walls.items() if wall),
            "open": sorted([*c, d] for (c, d), wall in self.walls.items() if not wall),
            "visits": sorted([*c, n] for c, n in self.visits.items()),
            **({"pose": pose.record()} if pose else {}),
        }


def _edge(cell: Cell, direction: int) -> tuple[Cell, int]:
    """One key per wall: a west or south side is its neighbour's east or north side."""
    if direction >= 2:
        dx, dy = STEPS[direction]
        return (cell[0] + dx, cell[1] + dy), direction - 2
    return cell, direction
