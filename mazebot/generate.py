"""Generated mazes: a mazelib generator, then the contest's start, a goal and loops.

mazelib carves a perfect maze (a spanning tree of the cells) on a grid of (2h+1) x (2w+1)
with walls as 1. mazebot then keeps that tree but bends it to its conventions:

- the start is the south-west cell (0, 0), open only to the north (the contest's start);
- the goal is an opening in the outer wall (`exit`: the north wall of the north-east cell)
  or the centre 2 x 2 cells opened into one room with one entrance (`centre`);
- `braid_pct` percent of the inner walls that may go (not the start's, not the room's) are
  knocked out, which makes loops.

The passages mazelib carved are kept where these rules allow; a wall the rules close is
replaced by another opening chosen at random, so the maze stays one tree (the room counting
as one cell) until the braiding. Everything is computed from the seed alone.
"""

from __future__ import annotations

import importlib
import math
import random
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from mazebot.maze_grid import Cell, Edge, between, boundary

ALGORITHMS: dict[str, tuple[str, dict[str, float]]] = {
    "aldous-broder": ("AldousBroder", {}),
    "backtracker": ("BacktrackingGenerator", {}),
    "binary-tree": ("BinaryTree", {}),
    "division": ("Division", {}),
    "growing-tree": ("GrowingTree", {"backtrack_chance": 0.5}),
    "hunt-and-kill": ("HuntAndKill", {}),
    "kruskal": ("Kruskal", {}),
    "prims": ("Prims", {}),
    "sidewinder": ("Sidewinder", {}),
    "wilsons": ("Wilsons", {}),
}
"""--algorithm: the mazelib generator class and its options. (mazelib's Ellers fails above
64 cells, its CellularAutomaton and DungeonRooms do not make perfect mazes.)"""

GOALS = ("exit", "centre")
SIZE = (3, 64)
"""Columns and rows, each: mazelib's smallest, and 4096 cells (kruskal takes seconds)."""
SEEDS = (0, 2**32 - 1)
"""What numpy's global generator, which mazelib draws from, can be seeded with."""

Pair = tuple[Cell, Cell]
"""Two neighbouring cells, the lower (col, row) first: the wall or passage between them."""


@dataclass(frozen=True)
class GeneratedMaze:
    """A generated maze: its unit walls (the outer wall too) and where it starts and ends."""

    cols: int
    rows: int
    walls: frozenset[Edge]
    goal: str
    goal_cells: frozenset[Cell] = frozenset()
    exit: Edge | None = None
    start: Cell = (0, 0)


@dataclass(frozen=True)
class _Rules:
    """What the start and the goal demand of the passages."""

    room: frozenset[Cell]
    opened: frozenset[Pair]
    closed: frozenset[Pair]


def generate(
    cols: int,
    rows: int,
    algorithm: str = "backtracker",
    braid_pct: float = 0.0,
    goal: str = "exit",
    seed: int = 0,
) -> GeneratedMaze:
    """A maze of `cols` x `rows` cells; the same arguments give the same maze."""
    _check(cols, rows, algorithm, braid_pct, goal, seed)
    rng = random.Random(seed)
    carved = _carve(cols, rows, algorithm, seed)
    rules = _rules(cols, rows, goal, carved, rng)
    passages = _spanning(cols, rows, carved, rules, rng)
    passages |= _braid(cols, rows, passages, rules, braid_pct, rng)
    exit_edge = ((cols - 1, rows), (cols, rows)) if goal == "exit" else None
    closed = {between(*pair) for pair in pairs(cols, rows) if pair not in passages}
    outer = set(boundary(cols, rows)) - {exit_edge}
    return GeneratedMaze(
        cols=cols,
        rows=rows,
        walls=frozenset(closed | outer),
        goal=goal,
        goal_cells=rules.room,
        exit=exit_edge,
    )


def _check(cols: int, rows: int, algorithm: str, braid_pct: float, goal: str, seed: int) -> None:
    """ValueError for arguments outside what `generate` takes (the command says it better)."""
    if not (SIZE[0] <= cols <= SIZE[1] and SIZE[0] <= rows <= SIZE[1]):
        raise ValueError(f"size {cols} x {rows} outside {SIZE[0]} to {SIZE[1]}")
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algorithm!r}")
    if not (math.isfinite(braid_pct) and 0 <= braid_pct <= 100):
        raise ValueError(f"braid_pct {braid_pct} outside 0 to 100")
    if goal not in GOALS or (goal == "centre" and (cols % 2 or rows % 2)):
        raise ValueError(f"goal {goal!r} on {cols} x {rows} cells")
    if not SEEDS[0] <= seed <= SEEDS[1]:
        raise ValueError(f"seed {seed} outside 0 to 2**32-1")


def pairs(cols: int, rows: int) -> list[Pair]:
    """Every two neighbouring cells, in order."""
    found = []
    for col in range(cols):
        for row in range(rows):
            if col + 1 < cols:
                found.append(((col, row), (col + 1, row)))
            if row + 1 < rows:
                found.append(((col, row), (col, row + 1)))
    return found


def _carve(cols: int, rows: int, algorithm: str, seed: int) -> set[Pair]:
    """The passages of mazelib's maze, with rows counted from the south."""
    name, options = ALGORITHMS[algorithm]
    generator = getattr(importlib.import_module(f"mazelib.generate.{name}"), name)
    with _seeded(seed):
        grid = np.asarray(generator(rows, cols, **options).generate())
    found = set()
    for a, b in pairs(cols, rows):
        r = a[1] + b[1] + 1  # grid rows count from the north: 2 * (rows - 1 - row) + 1
        if grid[2 * rows - r, a[0] + b[0] + 1] == 0:
            found.add((a, b))
    return found


@contextmanager
def _seeded(seed: int) -> Iterator[None]:
    """mazelib draws from the global `random` and `numpy.random`: seed both, then put
    back what they were, so a caller's random numbers do not change."""
    python_state, numpy_state = random.getstate(), np.random.get_state()
    random.seed(seed)
    np.random.seed(seed)
    try:
        yield
    finally:
        random.setstate(python_state)
        np.random.set_state(numpy_state)


def _rules(cols: int, rows: int, goal: str, carved: set[Pair], rng: random.Random) -> _Rules:
    """The start cell open to the north only; for `centre`, the room and its one entrance."""
    opened = {((0, 0), (0, 1))}
    closed = {((0, 0), (1, 0))}
    room: frozenset[Cell] = frozenset()
    if goal == "centre":
        x, y = cols // 2 - 1, rows // 2 - 1
        room = frozenset({(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)})
        inner = [p for p in pairs(cols, rows) if p[0] in room and p[1] in room]
        doors = [p for p in pairs(cols, rows) if (p[0] in room) != (p[1] in room)]
        entrance = rng.choice([p for p in doors if p in carved] or doors)
        opened |= {*inner, entrance}
        closed |= set(doors) - {entrance}
    return _Rules(room, frozenset(opened), frozenset(closed))


def _spanning(
    cols: int, rows: int, carved: set[Pair], rules: _Rules, rng: random.Random
) -> set[Pair]:
    """A spanning tree (the room one node) with the rules' passages, mazelib's where they
    fit, and random ones where the rules cut the tree apart."""
    forest = _Forest(rules.room)
    kept = set(rules.opened)
    for pair in rules.opened:
        forest.join(*pair)
    rest = [p for p in pairs(cols, rows) if p not in carved]
    rng.shuffle(rest)
    for pair in [*sorted(carved), *rest]:
        if pair not in rules.closed and pair not in kept and forest.join(*pair):
            kept.add(pair)
    return kept


def _braid(
    cols: int, rows: int, passages: set[Pair], rules: _Rules, pct: float, rng: random.Random
) -> set[Pair]:
    """`pct` percent (rounded up) of the walls that may go, chosen at random."""
    removable = [p for p in pairs(cols, rows) if p not in passages and p not in rules.closed]
    count = math.ceil(len(removable) * pct / 100)  # a tiny pct can underflow to 0
    return set(rng.sample(removable, max(count, 1) if pct > 0 and removable else count))


class _Forest:
    """Union-find over cells; the cells of `merged` start as one."""

    def __init__(self, merged: Iterable[Cell]) -> None:
        self.parent: dict[Cell, Cell] = {}
        cells = sorted(merged)
        for cell in cells[1:]:
            self.parent[cell] = cells[0]

    def find(self, cell: Cell) -> Cell:
        while (up := self.parent.get(cell, cell)) != cell:
            self.parent[cell] = self.parent.get(up, up)
            cell = up
        return cell

    def join(self, a: Cell, b: Cell) -> bool:
        """Join the trees of `a` and `b`; False when they are one already."""
        root_a, root_b = self.find(a), self.find(b)
        if root_a == root_b:
            return False
        self.parent[root_a] = root_b
        return True
