"""The flood of flood fill (mazebot.flood), as properties over random maps: its distances
are the shortest distances through passable steps (checked against a fixpoint that knows
nothing of breadth-first order), the targets are 0, a known wall is never crossed (nor an
unknown one by the flood of known openings), and a proven path is as short as the maze's.
Toward an exit the flood starts beyond the boundary: every boundary side not known to be a
wall (while unknown walls count open) is a way out at 0, and no known outer wall is crossed.
"""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from mazebot.cell_map import EXIT, STEPS, CellMap
from mazebot.flood import flood, passable, proven, ways_out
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


def outer_sides(cols: int, rows: int) -> list[Edge]:
    """Every boundary side of a grid, once (a corner cell has two)."""
    return [
        ((c, r), d)
        for c in range(cols)
        for r in range(rows)
        for d, (dx, dy) in enumerate(STEPS)
        if not (0 <= c + dx < cols and 0 <= r + dy < rows)
    ]


def beyond(cell: Cell, direction: int) -> Cell:
    return cell[0] + STEPS[direction][0], cell[1] + STEPS[direction][1]


@st.composite
def maps(draw: st.DrawFn, full: bool = False, outer: bool = False) -> CellMap:
    """A map of up to 6 x 6 cells; each inner wall (and with `outer`, each boundary side)
    seen present, seen open, or (unless `full`) not seen."""
    cols, rows = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    maze_map = CellMap(cols, rows, 30.0, 1.2, EXIT if outer else frozenset())
    states = st.sampled_from([True, False] if full else [True, False, None])
    for cell, direction in edges(cols, rows) + (outer_sides(cols, rows) if outer else []):
        state = draw(states)
        if state is not None:
            maze_map.set_wall(cell, direction, state)
    return maze_map


def cells_of(maze_map: CellMap) -> list[Cell]:
    return [(c, r) for c in range(maze_map.cols) for r in range(maze_map.rows)]


@st.composite
def targets(draw: st.DrawFn, maze_map: CellMap) -> frozenset[Cell]:
    return frozenset(draw(st.lists(st.sampled_from(cells_of(maze_map)), min_size=1, max_size=4)))


def fixpoint(
    maze_map: CellMap, goal: frozenset[Cell], unknown_open: bool, leave: bool = False
) -> dict[Cell, int]:
    """Shortest distances by relaxing every step until nothing changes (Bellman-Ford); with
    `leave`, steps out of the maze to a goal beyond it count."""
    dist = dict.fromkeys(goal, 0)
    changed = True
    while changed:
        changed = False
        for cell in cells_of(maze_map):
            for direction, (dx, dy) in enumerate(STEPS):
                near = (cell[0] + dx, cell[1] + dy)
                closer = near in dist and dist[near] + 1 < dist.get(cell, 1 << 30)
                if closer and passable(maze_map, cell, direction, unknown_open, leave):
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


def test_proven_takes_its_goal_cells_from_any_iterable_even_a_one_pass_one() -> None:
    """It floods twice from the goal, so it must not read a generator's cells only once."""
    maze_map = CellMap(2, 1, 30.0, 1.2, frozenset())
    maze_map.set_wall((0, 0), 0, False)  # the one wall between the two cells: open
    assert proven(maze_map, (0, 0), [(1, 0)])
    assert proven(maze_map, (0, 0), (cell for cell in [(1, 0)]))


# -- toward an exit: the flood from outside


@given(maps(outer=True), st.booleans())
def test_the_ways_out_are_beyond_every_boundary_side_that_may_be_open(maze_map, unknown_open):
    cols, rows = maze_map.cols, maze_map.rows
    expected = {
        beyond(cell, d)
        for cell, d in outer_sides(cols, rows)
        if maze_map.wall(cell, d) is False or (unknown_open and maze_map.wall(cell, d) is None)
    }
    distances = flood(maze_map, EXIT, unknown_open)
    assert distances.targets == ways_out(maze_map, unknown_open) == expected
    assert all(distances.of(way) == 0 for way in expected)
    for cell, _ in outer_sides(cols, rows):  # a boundary cell: 1 exactly if a way out is by it
        by_it = {beyond(cell, e) for c, e in outer_sides(cols, rows) if c == cell}
        assert (distances.of(cell) == 1) == bool(by_it & expected)


@given(maps(outer=True), st.booleans())
def test_the_exit_flood_is_the_shortest_way_out_and_never_crosses_a_known_outer_wall(
    maze_map, unknown_open
) -> None:
    distances = flood(maze_map, EXIT, unknown_open)
    assert distances.leaves and distances.exit_of == (maze_map.cols, maze_map.rows)
    inside = {c: d for c, d in distances.cells.items() if maze_map.inside(c)}
    outside = {c: d for c, d in distances.cells.items() if not maze_map.inside(c)}
    assert set(outside) == distances.targets and set(outside.values()) <= {0}
    assert inside == {
        c: d
        for c, d in fixpoint(maze_map, distances.targets, unknown_open, leave=True).items()
        if maze_map.inside(c)
    }
    for cell, d in outer_sides(maze_map.cols, maze_map.rows):
        if maze_map.wall(cell, d) is True:  # a known outer wall: no way out through it
            assert beyond(cell, d) not in distances.cells
            assert not passable(maze_map, cell, d, unknown_open, leave=True)
    assert all(distances.reached(way) for way in outside)
    assert not any(distances.reached(cell) for cell in cells_of(maze_map))


def test_an_exit_flood_with_nothing_seen_is_each_cells_distance_to_the_nearest_border() -> None:
    maze_map = CellMap(5, 5, 30.0, 1.2, EXIT)
    distances = flood(maze_map, EXIT)
    assert [distances.of((c, 2)) for c in range(5)] == [1, 2, 3, 2, 1]
    assert flood(maze_map, EXIT, unknown_open=False).cells == {}  # no way out known
    for col in range(5):  # the middle row seen open to the east, out of the maze there
        maze_map.set_wall((col, 2), 0, False)
    assert flood(maze_map, EXIT, unknown_open=False).of((2, 2)) == 3
    assert proven(maze_map, (3, 2), EXIT)  # 2 cells to the east side: none is shorter
    assert not proven(maze_map, (1, 2), EXIT)  # 4 known, but the west side may be open
