"""The ASCII wall grid of micromouse maze files, and geometry on a grid of posts.

Post (i, j) is the corner shared by cells (i - 1, j - 1) to (i, j); an edge is a straight run
of wall between two posts on one grid line; a unit edge joins two neighbouring posts.
Rows count from the south, while the text lists the north row first.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Set
from dataclasses import dataclass, field

from mazebot.errors import Mark, Problems

Cell = tuple[int, int]
Post = tuple[int, int]
Edge = tuple[Post, Post]

STEPS: dict[str, Cell] = {"east": (1, 0), "north": (0, 1), "west": (-1, 0), "south": (0, -1)}


def between(a: Cell, b: Cell) -> Edge:
    """The unit wall between two neighbouring cells."""
    if a[0] != b[0]:
        x = max(a[0], b[0])
        return (x, a[1]), (x, a[1] + 1)
    y = max(a[1], b[1])
    return (a[0], y), (a[0] + 1, y)


def inside(edge: Edge, cols: int, rows: int) -> Cell:
    """The grid cell on the inner side of a unit edge of the outer wall."""
    (x1, y1), (_, y2) = edge
    if y1 == y2:
        return x1, min(y1, rows - 1)
    return min(x1, cols - 1), y1


def neighbours(walls: Set[Edge], cols: int, rows: int, cell: Cell) -> list[tuple[str, Cell]]:
    """(direction, cell) of every neighbour reachable without crossing a wall."""
    found = []
    for direction, (dx, dy) in STEPS.items():
        other = cell[0] + dx, cell[1] + dy
        if 0 <= other[0] < cols and 0 <= other[1] < rows and between(cell, other) not in walls:
            found.append((direction, other))
    return found


def search(edges: Set[Edge], cols: int, rows: int, start: Cell) -> dict[Cell, Cell | None]:
    """Breadth-first search: every reachable cell and the cell it was reached from."""
    parents: dict[Cell, Cell | None] = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        for _, other in neighbours(edges, cols, rows, cell):
            if other not in parents:
                parents[other] = cell
                queue.append(other)
    return parents


def boundary(cols: int, rows: int) -> list[Edge]:
    """The unit edges of the outer wall."""
    across = [((i, j), (i + 1, j)) for j in (0, rows) for i in range(cols)]
    return across + [((i, j), (i, j + 1)) for i in (0, cols) for j in range(rows)]


def merge(edges: Iterable[Edge]) -> list[Edge]:
    """Join collinear unit edges that touch into longer edges."""
    merged: list[Edge] = []
    for a, b in sorted(edges, key=_along_lines):
        if merged and merged[-1][1] == a and _across(merged[-1]) == _across((a, b)):
            merged[-1] = merged[-1][0], b
        else:
            merged.append((a, b))
    return merged


def _across(edge: Edge) -> bool:
    return edge[0][1] == edge[1][1]


def _along_lines(edge: Edge) -> tuple[bool, int, int]:
    """Sort key: edges of one grid line together, in order along it."""
    (x, y), _ = edge
    return (False, y, x) if _across(edge) else (True, x, y)


def units(edge: Edge) -> list[Edge]:
    """An edge between any two posts on one grid line as unit edges."""
    (x1, y1), (x2, y2) = sorted(edge)
    if y1 == y2:
        return [((i, y1), (i + 1, y1)) for i in range(x1, x2)]
    if x1 == x2:
        return [((x1, j), (x1, j + 1)) for j in range(y1, y2)]
    raise ValueError(f"{edge} does not run along a grid line")


_WHERE = {
    "o": "posts 'o' go every 4 characters on the post lines (the 1st, 3rd, 5th, ... lines)",
    "-": "horizontal walls '---' go between two posts, on the post lines",
    "|": "vertical walls '|' go between cells, every 4 characters on the cell lines",
    "S": "'S' and 'G' go in the middle of a cell, 2 characters after the wall",
    "G": "'S' and 'G' go in the middle of a cell, 2 characters after the wall",
}
_SPANS = ("---", "   ")
_ALLOWED = {"corner": "o", "span": "- ", "side": "| ", "middle": " SG", "cell": " "}


@dataclass
class Grid:
    """What the ASCII map says: the size, the unit walls, the S and G cells, with marks."""

    cols: int
    rows: int
    mark_at: Callable[[int, int], Mark]
    edges: set[Edge] = field(default_factory=set)
    starts: list[tuple[Cell, Mark]] = field(default_factory=list)
    goals: dict[Cell, Mark] = field(default_factory=dict)

    def cell_mark(self, cell: Cell) -> Mark:
        return self.mark_at(2 * (self.rows - 1 - cell[1]) + 1, 4 * cell[0] + 2)

    def edge_mark(self, edge: Edge) -> Mark:
        (x, y), (_, y2) = edge
        if y == y2:
            return self.mark_at(2 * (self.rows - y), 4 * x + 1)
        return self.mark_at(2 * (self.rows - 1 - y) + 1, 4 * x)

    def neighbours(self, cell: Cell) -> list[tuple[str, Cell]]:
        return neighbours(self.edges, self.cols, self.rows, cell)


def _role(row: int, col: int) -> str:
    if row % 2 == 0:
        return "corner" if col % 4 == 0 else "span"
    return "side" if col % 4 == 0 else "middle" if col % 4 == 2 else "cell"


def parse_grid(
    text: str, mark_at: Callable[[int, int], Mark], problems: Problems, where: Mark
) -> Grid | None:
    """Read the wall grid; None when its shape is too broken to say which cell is which."""
    raw = text.splitlines()
    used = [i for i, line in enumerate(raw) if line.strip()]
    if not used:
        problems.add(where, "the map is empty")
        return None
    first = used[0]
    lines = [line.rstrip() for line in raw[first : used[-1] + 1]]

    def at(row: int, col: int) -> Mark:
        return mark_at(first + row, col)

    width = len(lines[0])
    if width < 5 or (width - 1) % 4:
        problems.add(
            at(0, 0),
            "the top line must be posts and walls 'o---o---o', 4 characters a cell plus 1, "
            f"got {width} characters",
        )
        return None
    shaped = len(lines) % 2 == 1 and len(lines) >= 3
    if not shaped:
        problems.add(
            at(len(lines) - 1, 0),
            "the map must alternate post lines and cell lines and end with a post line",
        )
    grid = Grid(cols=(width - 1) // 4, rows=len(lines) // 2, mark_at=at)
    for i, line in enumerate(lines):
        if len(line) > width or (i % 2 == 0 and len(line) < width):
            problems.add(
                at(i, min(len(line), width)),
                f"ragged row: {len(line)} characters long where the top line has {width}",
            )
            continue
        _check_line(i, line.ljust(width), at, problems)
        if shaped:
            _read_line(grid, i, line.ljust(width))
    return grid if shaped else None


def _check_line(i: int, line: str, at: Callable[[int, int], Mark], problems: Problems) -> None:
    for j, char in enumerate(line):
        role = _role(i, j)
        if char in _ALLOWED[role]:
            span = line[j : j + 3]
            if role == "span" and j % 4 == 1 and span not in _SPANS and set(span) <= set("- "):
                problems.add(at(i, j), f"a wall between two posts is '---', got '{span}'")
            continue
        if role == "corner":
            problems.add(at(i, j), f"missing post 'o' at a cell corner, found '{char}'")
        elif char in _WHERE:
            problems.add(at(i, j), f"'{char}' in the wrong place: {_WHERE[char]}")
        else:
            problems.add(
                at(i, j), f"unexpected character {char!r} (a map has o - | S G and spaces)"
            )


def _read_line(grid: Grid, i: int, line: str) -> None:
    if i % 2 == 0:
        y = grid.rows - i // 2
        for c in range(grid.cols):
            if line[4 * c + 1 : 4 * c + 4] == "---":
                grid.edges.add(((c, y), (c + 1, y)))
        return
    row = grid.rows - 1 - i // 2
    for c in range(grid.cols + 1):
        if line[4 * c] == "|":
            grid.edges.add(((c, row), (c, row + 1)))
    for c in range(grid.cols):
        mark = grid.mark_at(i, 4 * c + 2)
        if line[4 * c + 2] == "S":
            grid.starts.append(((c, row), mark))
        elif line[4 * c + 2] == "G":
            grid.goals[(c, row)] = mark
