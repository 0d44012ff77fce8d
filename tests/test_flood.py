"""The flood of flood fill (mazebot.flood), as properties over random maps: its distances
are the shortest distances through passable steps (checked against a fixpoint that knows
nothing of breadth-first order), the targets are 0, a known wall is never crossed (nor an
unknown one by the flood of known openings), and a proven path is as short as the maze's.
"""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from mazebot.cell_map import STEPS, CellMap
from mazebot.flood import flood, passable, proven
from mazebot.maze_grid import Cell

Edge = tuple[Cell, int]


def edges(cols: int, rows: int) -> list[Edge]:
    """Every inner wall of a grid, once: the east and north sides of its cells."""
    return [
        ((c, r), d)
        for c in range(cols)
        for r in range(rows)
        for d in (0, 1)
        if c + STEPS[d][0] < cols and r + STEPS[d][1] < rows
    ]


@st.composite
def maps(draw: st.DrawFn, full: bool = False) -> CellMap:
    """A map of up to 6 x 6 cells; each inner wall seen present, seen open, or (unless
    `full`) not seen."""
    cols, rows = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    maze_map = CellMap(cols, rows, 30.0, 1.2, frozenset())
    states = st.sampled_from([True, False] if full else [True, False, None])
    for cell, direction in edges(cols, rows):
        state = draw(states)
        if state is not None:
            maze_map.set_wall(cell, direction, state)
    return maze_map


def cells_of(maze_map: CellMap) -> list[Cell]:
    return [(c, r) for c in range(maze_map.cols) for r in range(maze_map.rows)]


@st.composite
def targets(draw: st.DrawFn, maze_map: CellMap) -> frozenset[Cell]:
    return frozenset(draw(st.lists(st.sampled_from(cells_of(maze_map)), min_size=1, max_size=4)))


def fixpoint(maze_map: CellMap, goal: frozenset[Cell], unknown_open: bool) -> dict[Cell, int]:
    """Shortest distances by relaxing every step until nothing changes (Bellman-Ford)."""
    dist = dict.fromkeys(goal, 0)
    changed = True
    while changed:
        changed = False
        for cell in cells_of(maze_map):
            for direction, (dx, dy) in enumerate(STEPS):
                near = (cell[0] + dx, cell[1] + dy)
                closer = near in dist and dist[near] + 1 < dist.get(cell, 1 << 30)
                if closer and passable(maze_map, cell, direction, unknown_open):
                    dist[cell] = dist[near] + 1
                    changed = True
    return dist


@given(st.data(), st.booleans())
def test_the_distances_are_the_shortest_and_the_targets_are_zero(data, unknown_open) -> None:
    maze_map = data.draw(maps())
    goal = data.draw(targets(maze_map))
    distances = flood(maze_map, goal, unknown_open)
    assert distances.cells == fixpoint(maze_map, goal, unknown_open)
    assert all(distances.of(t) == 0 for t in goal)
    assert distances.targets == goal and distances.unknown_open is unknown_open


@given(st.data(), st.booleans())
def test_every_step_downhill_goes_through_an_opening_never_a_known_wall(data, unknown_open) -> None:
    maze_map = data.draw(maps())
    distances = flood(maze_map, data.draw(targets(maze_map)), unknown_open)
    for cell, here in distances.cells.items():
        if here == 0:
            continue
        steps = [
            d
            for d, (dx, dy) in enumerate(STEPS)
            if distances.of((cell[0] + dx, cell[1] + dy)) == here - 1
            and passable(maze_map, cell, d, unknown_open)
        ]
        assert steps, f"{cell} at {here} has no way one step closer"
        for direction in steps:
            wall = maze_map.wall(cell, direction)
            assert wall is not True
            assert unknown_open or wall is False  # the known flood crosses no unknown wall


@given(st.data())
def test_a_known_wall_is_never_passable_and_the_outer_wall_neither(data) -> None:
    maze_map = data.draw(maps())
    for cell in cells_of(maze_map):
        for direction, (dx, dy) in enumerate(STEPS):
            near = (cell[0] + dx, cell[1] + dy)
            for unknown_open in (True, False):
                if maze_map.wall(cell, direction) is True or not maze_map.inside(near):
                    assert not passable(maze_map, cell, direction, unknown_open)


@given(st.data())
def test_a_proven_path_is_as_short_as_the_mazes_shortest(data) -> None:
    maze = data.draw(maps(full=True))  # the maze: every wall known
    seen = CellMap(maze.cols, maze.rows, 30.0, 1.2, frozenset())
    for (cell, direction), wall in maze.walls.items():
        if data.draw(st.booleans()):
            seen.set_wall(cell, direction, wall)
    start = data.draw(st.sampled_from(cells_of(maze)))
    goal = data.draw(targets(maze))
    shortest = flood(maze, goal, unknown_open=False).of(start)
    if proven(seen, start, goal):
        assert flood(seen, goal, unknown_open=False).of(start) == shortest
    assert proven(maze, start, goal) == (shortest is not None)  # all known: proven if reachable


def test_a_map_with_nothing_seen_is_flooded_as_an_open_grid() -> None:
    maze_map = CellMap(4, 3, 30.0, 1.2, frozenset())
    distances = flood(maze_map, [(0, 0)])
    assert distances.of((3, 2)) == 5 and distances.of((1, 1)) == 2
    assert flood(maze_map, [(0, 0)], unknown_open=False).cells == {(0, 0): 0}
    assert not proven(maze_map, (3, 2), [(0, 0)])  # nothing known: no path known
