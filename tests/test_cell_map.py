"""What a cell-by-cell robot believes (mazebot/cell_map.py): its pose, its map, the text
forms of cells, sizes and goals, the map drawn as text (mazebot/map_text.py), and the
parameters a run's maze gives a tree (mazebot/maze_params.py)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mazebot.cell_map import (
    ARROWS,
    DIRECTIONS,
    EXIT,
    SIDES,
    STEPS,
    CellMap,
    CellPose,
    check_goal,
    parse_cell,
    parse_goal,
    parse_size,
    robot_side,
)
from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.generate import generate
from mazebot.map_text import map_text
from mazebot.maze import Maze, centre_cells, load_maze, parse_maze
from mazebot.maze_params import MAZE_PARAMS, maze_params
from mazebot.maze_writer import to_yaml

ROOT = Path(__file__).resolve().parent.parent
SENSORS = ("front", "left", "right")

Cell = tuple[int, int]
cells = st.tuples(st.integers(-3, 40), st.integers(-3, 40))
directions = st.integers(0, 3)


def neighbour(cell: Cell, direction: int) -> Cell:
    return cell[0] + STEPS[direction][0], cell[1] + STEPS[direction][1]


def empty_map(cols: int = 5, rows: int = 5, goal: str | frozenset[Cell] = EXIT) -> CellMap:
    return CellMap(cols, rows, 30.0, 1.2, goal)


# -- the text forms: sizes, cells, goals


@given(st.integers(1, 256), st.integers(1, 256))
def test_a_size_reads_as_columns_then_rows(cols: int, rows: int) -> None:
    assert parse_size(f"{cols}x{rows}") == (cols, rows)
    assert parse_size(f" {cols} X {rows} ") == (cols, rows)


@pytest.mark.parametrize(
    "text", ["16", "16x", "x16", "0x5", "5x0", "257x1", "1x257", "ax3", "-1x3"]
)
def test_a_bad_size_says_what_was_expected(text: str) -> None:
    with pytest.raises(ValueError, match="expected") as caught:
        parse_size(text)
    assert repr(text) in str(caught.value)


@given(st.integers(0, 10_000), st.integers(0, 10_000))
def test_a_cell_reads_as_column_then_row(col: int, row: int) -> None:
    assert parse_cell(f"{col},{row}") == (col, row)
    assert parse_cell(f" {col} , {row} ") == (col, row)


@pytest.mark.parametrize("text", ["3", "3,", ",4", "-1,0", "0,-1", "a,b", "3;4", "3,4,5", ""])
def test_a_bad_cell_says_col_row(text: str) -> None:
    with pytest.raises(ValueError, match="expected a cell as COL,ROW"):
        parse_cell(text)


@pytest.mark.parametrize("word", ["exit", "EXIT", " Exit "])
def test_the_exit_goal(word: str) -> None:
    assert parse_goal(word) == EXIT
    assert parse_goal(word, (5, 5)) == EXIT


@pytest.mark.parametrize("size", [(16, 16), (5, 5), (6, 4), (1, 1)])
@pytest.mark.parametrize("word", ["centre", "center", "CENTRE"])
def test_the_centre_goal_is_the_mazes_centre_cells(size: tuple[int, int], word: str) -> None:
    assert parse_goal(word, size) == centre_cells(*size)
    assert parse_goal("centre", (16, 16)) == {(7, 7), (7, 8), (8, 7), (8, 8)}


@given(
    st.integers(1, 20).flatmap(
        lambda cols: st.tuples(
            st.just(cols),
            st.integers(1, 20).flatmap(
                lambda rows: st.tuples(
                    st.just(rows),
                    st.sets(
                        st.tuples(st.integers(0, cols - 1), st.integers(0, rows - 1)),
                        min_size=1,
                    ),
                )
            ),
        )
    )
)
def test_goal_cells_read_back_as_written(drawn: tuple[int, tuple[int, set[Cell]]]) -> None:
    cols, (rows, goal) = drawn
    text = "  ".join(f"{c},{r}" for c, r in sorted(goal))
    assert parse_goal(text, (cols, rows)) == goal
    assert parse_goal(text) == goal  # without a size nothing is outside


def test_a_goal_cell_outside_the_maze_is_named() -> None:
    with pytest.raises(ValueError, match="goal cell 5,0 is outside 5x5"):
        parse_goal("1,1 5,0", (5, 5))
    with pytest.raises(ValueError, match="goal cell 0,7 is outside 5x7"):
        parse_goal("0,7", (5, 7))


@pytest.mark.parametrize("text", ["", "   ", "nowhere", "centre 1,1", "1,1 x"])
def test_a_goal_that_is_neither_exit_nor_centre_nor_cells_is_an_error(text: str) -> None:
    with pytest.raises(ValueError, match="expected"):
        parse_goal(text, (5, 5))
    with pytest.raises(ValueError):
        check_goal(text)  # what a goal port checks when the tree loads


# -- the robot's sides


def test_hand_and_away_are_the_hands_sides() -> None:
    assert [robot_side("hand", hand) for hand in ("left", "right")] == ["left", "right"]
    assert [robot_side("away", hand) for hand in ("left", "right")] == ["right", "left"]
    for side in ("front", "left", "right", "back"):
        assert robot_side(side, "left") == robot_side(side, "right") == side


# -- the pose


@pytest.mark.parametrize("heading", range(4))
def test_the_pose_knows_the_compass_direction_of_each_side(heading: int) -> None:
    pose = CellPose((3, 3), heading)
    assert pose.direction("front") == heading
    assert pose.direction("left") == (heading + 1) % 4  # counter-clockwise
    assert pose.direction("back") == (heading + 2) % 4
    assert pose.direction("right") == (heading + 3) % 4
    front = pose.next_cell()
    assert front == neighbour((3, 3), heading)
    assert pose.next_cell("front", 3) == (3 + 3 * STEPS[heading][0], 3 + 3 * STEPS[heading][1])
    assert pose.next_cell("back") == (6 - front[0], 6 - front[1])  # the other way


def test_facing_north_the_sides_are_the_compass_points() -> None:
    pose = CellPose((2, 2), DIRECTIONS.index("north"))
    assert {side: DIRECTIONS[pose.direction(side)] for side in SIDES} == {
        "front": "north",
        "left": "west",
        "back": "south",
        "right": "east",
    }
    assert {side: pose.next_cell(side) for side in SIDES} == {
        "front": (2, 3),
        "left": (1, 2),
        "back": (2, 1),
        "right": (3, 2),
    }


@given(directions, st.lists(st.sampled_from([-2, -1, 1, 2]), max_size=30))
def test_turns_count_net_quarters_while_the_heading_wraps(start: int, turns: list[int]) -> None:
    pose = CellPose((0, 0), start)
    for quarters in turns:
        pose.turn(quarters)
    assert pose.heading == (start + sum(turns)) % 4
    assert pose.turns == sum(turns)  # Pledge's counter does not wrap
    assert pose.record() == [0, 0, pose.heading, sum(turns)]


def test_four_left_turns_face_the_start_heading_with_four_turns_counted() -> None:
    pose = CellPose((1, 2), 1)
    for _ in range(4):
        pose.turn(1)
    assert (pose.heading, pose.turns) == (1, 4)
    for _ in range(4):
        pose.turn(-1)
    assert (pose.heading, pose.turns) == (1, 0)


# -- the map: walls seen from either side


@given(cells, directions, st.booleans())
def test_a_wall_set_from_one_cell_is_seen_from_the_neighbour(
    cell: Cell, direction: int, present: bool
) -> None:
    maze_map = empty_map()
    maze_map.set_wall(cell, direction, present)
    assert maze_map.wall(cell, direction) is present
    assert maze_map.wall(neighbour(cell, direction), (direction + 2) % 4) is present
    # and no other side of either cell
    for other in range(4):
        if other != direction:
            assert maze_map.wall(cell, other) is None
    assert len(maze_map.walls) == 1


@given(st.lists(st.tuples(cells, directions, st.booleans()), max_size=40))
def test_the_last_word_on_a_wall_wins_from_whichever_side(
    ops: list[tuple[Cell, int, bool]],
) -> None:
    maze_map = empty_map()
    model: dict[frozenset[Cell], bool] = {}
    changes = 0
    for cell, direction, present in ops:
        edge = frozenset((cell, neighbour(cell, direction)))
        changes += model.get(edge) is not present
        model[edge] = present
        maze_map.set_wall(cell, direction, present)
    for cell, direction, _ in ops:
        expected = model[frozenset((cell, neighbour(cell, direction)))]
        assert maze_map.wall(cell, direction) is expected
        assert maze_map.wall(neighbour(cell, direction), (direction + 2) % 4) is expected
    assert len(maze_map.walls) == len(model)
    assert maze_map.changes == changes  # a wall noted again as it was is no change


def test_an_unknown_wall_is_none_not_open() -> None:
    maze_map = empty_map()
    assert all(maze_map.wall((2, 2), d) is None for d in range(4))
    maze_map.set_wall((2, 2), 0, False)
    assert maze_map.wall((2, 2), 0) is False
    assert maze_map.wall((3, 2), 2) is False


def test_the_exit_goal_is_anywhere_outside_the_maze() -> None:
    maze_map = empty_map(5, 4)
    inside = [(c, r) for c in range(5) for r in range(4)]
    assert not any(maze_map.at_goal(cell) for cell in inside)
    assert all(maze_map.inside(cell) for cell in inside)
    for outside in [(-1, 0), (5, 0), (0, -1), (0, 4), (4, 4), (-1, -1)]:
        assert not maze_map.inside(outside)
        assert maze_map.at_goal(outside)


def test_goal_cells_are_the_goal_and_outside_is_not() -> None:
    maze_map = empty_map(6, 6, frozenset({(2, 2), (3, 3)}))
    assert maze_map.at_goal((2, 2)) and maze_map.at_goal((3, 3))
    assert not maze_map.at_goal((2, 3))
    assert not maze_map.at_goal((-1, 0)) and not maze_map.at_goal((6, 6))


def test_visits_count_every_entry_and_arrivals_the_heading_too() -> None:
    maze_map = empty_map()
    maze_map.visit((0, 0))  # the start: a visit, no arrival
    pose = CellPose((0, 1), 1)
    maze_map.arrive(pose)
    maze_map.arrive(pose)
    maze_map.arrive(CellPose((0, 1), 3))
    assert maze_map.visits == {(0, 0): 1, (0, 1): 3}
    assert maze_map.arrivals == {((0, 1), 1): 2, ((0, 1), 3): 1}
    assert maze_map.changes == 4


def test_the_record_lists_walls_openings_visits_and_the_pose() -> None:
    maze_map = empty_map(3, 2)
    maze_map.set_wall((1, 1), 0, True)  # east of (1, 1)
    maze_map.set_wall((1, 1), 2, False)  # west of (1, 1): east of (0, 1)
    maze_map.set_wall((0, 0), 3, True)  # south of (0, 0): north of (0, -1)
    maze_map.visit((1, 1))
    record = maze_map.record(CellPose((1, 1), 2, turns=-3))
    assert record == {
        "size": [3, 2],
        "cell_cm": 30.0,
        "walls": [[0, -1, 1], [1, 1, 0]],
        "open": [[0, 1, 0]],
        "visits": [[1, 1, 1]],
        "pose": [1, 1, 2, -3],
    }
    assert "pose" not in maze_map.record(None)


# -- the map as text


def read_map_text(text: str, cols: int, rows: int) -> tuple[dict[tuple[int, int, int], bool], dict]:
    """Walls back from map_text's drawing ((col, row, east 0 / north 1) -> wall or open,
    as CellMap.record lists them) and each cell's mark."""
    lines = text.split("\n")
    assert len(lines) == 2 * rows + 1
    assert all(len(line) == 4 * cols + 1 for line in lines), lines
    spans = {"---": True, "   ": False, " . ": None}
    sides = {"|": True, " ": False, ".": None}
    known: dict[tuple[int, int, int], bool | None] = {}
    marks: dict[Cell, str] = {}

    def post_line(line: str, row: int) -> None:
        assert line[::4] == "o" * (cols + 1)
        for col in range(cols):
            known[col, row, 1] = spans[line[4 * col + 1 : 4 * col + 4]]

    for index, row in enumerate(range(rows - 1, -1, -1)):
        post_line(lines[2 * index], row)
        cells_line = lines[2 * index + 1]
        for col in range(-1, cols):
            known[col, row, 0] = sides[cells_line[4 * (col + 1)]]
        for col in range(cols):
            assert cells_line[4 * col + 1] == cells_line[4 * col + 3] == " "
            marks[col, row] = cells_line[4 * col + 2]
    post_line(lines[-1], -1)
    return {key: value for key, value in known.items() if value is not None}, marks


def canonical(maze_map: CellMap) -> dict[tuple[int, int, int], bool]:
    return {(c[0], c[1], d): wall for (c, d), wall in maze_map.walls.items()}


@given(
    st.integers(1, 7).flatmap(
        lambda cols: st.integers(1, 7).flatmap(
            lambda rows: st.tuples(
                st.just(cols),
                st.just(rows),
                st.lists(
                    st.tuples(
                        st.tuples(st.integers(0, cols - 1), st.integers(0, rows - 1)),
                        directions,
                        st.booleans(),
                    ),
                    max_size=60,
                ),
                st.sets(st.tuples(st.integers(0, cols - 1), st.integers(0, rows - 1))),
                st.none()
                | st.tuples(st.integers(0, cols - 1), st.integers(0, rows - 1), directions),
            )
        )
    )
)
def test_map_text_draws_back_the_walls_it_was_given(drawn: tuple) -> None:
    cols, rows, ops, visited, where = drawn
    maze_map = empty_map(cols, rows)
    for cell, direction, present in ops:
        maze_map.set_wall(cell, direction, present)
    for cell in visited:
        maze_map.visit(cell)
    pose = CellPose(where[:2], where[2]) if where else None
    walls, marks = read_map_text(map_text(maze_map.record(pose)), cols, rows)
    assert walls == canonical(maze_map)
    for cell, mark in marks.items():
        if pose and cell == pose.cell:
            assert mark == ARROWS[pose.heading]
        else:
            assert mark == ("*" if cell in visited else " ")


def test_map_text_of_a_small_map() -> None:
    maze_map = empty_map(2, 2)
    maze_map.set_wall((0, 0), 2, True)  # west of the start
    maze_map.set_wall((0, 0), 3, True)  # south
    maze_map.set_wall((0, 0), 0, False)  # east: open
    maze_map.set_wall((0, 0), 1, False)  # north: open
    maze_map.set_wall((0, 1), 1, True)
    maze_map.visit((0, 0))
    text = map_text(maze_map.record(CellPose((0, 1), 1)))
    assert text == textwrap.dedent(
        """\
        o---o . o
        . ^ .   .
        o   o . o
        | *     .
        o---o . o"""
    )


@pytest.mark.parametrize("seed", [0, 1])
def test_a_map_that_knows_every_wall_draws_the_maze_file(seed: int, tmp_path: Path) -> None:
    """Told every wall of a generated maze, the map's text is the maze's own drawing,
    with the start's 'S' as a visited cell."""
    text = to_yaml(generate(6, 5, seed=seed), "g", "a test maze", 30)
    maze = parse_maze(text, "g.yaml")
    maze_map = empty_map(6, 5)
    for col in range(6):
        for row in range(5):
            for direction in range(4):
                next_to = neighbour((col, row), direction)
                open_ = next_to in maze.open_neighbours(col, row) or (
                    (col, row) in maze.exit_cells
                    and not maze_map.inside(next_to)
                    and direction == 1
                )
                maze_map.set_wall((col, row), direction, not open_)
    maze_map.visit((0, 0))
    drawn = text.split("map: |\n", 1)[1]
    grid = "\n".join(line[2:] for line in drawn.rstrip("\n").split("\n"))
    assert map_text(maze_map.record(None)) == grid.replace(" S ", " * ")


# -- what the run's maze tells the tree


def test_the_papers_maze_gives_its_size_cell_walls_start_and_exit() -> None:
    params = maze_params(load_maze(ROOT / "mazes" / "paper.yaml"))
    assert set(params) == set(MAZE_PARAMS)
    assert params == {
        "maze_size": "4x8",
        "cell_cm": 30.0,
        "wall_cm": 1.5,
        "start_cell": "0,0",
        "start_heading": "north",
        "goal": "exit",
    }


def test_a_contest_text_maze_gives_its_centre_goal_cells() -> None:
    maze = load_maze(ROOT / "mazes" / "micromouse" / "training" / "practice-8x8-a.txt")
    params = maze_params(maze)
    assert params["goal"] == "7,7 7,8 8,7 8,8"
    assert (params["maze_size"], params["cell_cm"], params["wall_cm"]) == ("16x16", 18.0, 1.2)
    assert (params["start_cell"], params["start_heading"]) == ("0,0", "north")
    # the goal reads back as the maze's goal cells, through the port's own parser
    assert parse_goal(params["goal"], parse_size(params["maze_size"])) == maze.goal_cells


def maze_file(tmp_path: Path, start: str, goal_mark: str = "G") -> Maze:
    text = f"""\
        cell_cm: 25
        wall_thickness_cm: 2
        start: {start}
        map: |
          o---o---o---o
          |   |     {goal_mark} |
          o   o   o   o
          |           |
          o---o---o---o
        """
    path = tmp_path / "m.yaml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return load_maze(path)


@pytest.mark.parametrize(
    ("start", "cell", "heading"),
    [
        ("{cell: [0, 0], heading: east}", "0,0", "east"),
        ("{cell: [1, 1], heading: 0}", "1,1", "east"),
        ("{cell: [2, 0], heading: 180}", "2,0", "west"),
        ("{cell: [2, 0], heading: -90}", "2,0", "south"),
        ("{cell: [2, 0], heading: 270}", "2,0", "south"),
        ("{x_cm: 60, y_cm: 10, heading: 92}", "2,0", "north"),
        ("{x_cm: 30, y_cm: 30, heading: -178}", "1,1", "west"),
    ],
)
def test_the_start_cell_and_heading_come_from_the_start_pose(
    tmp_path: Path, start: str, cell: str, heading: str
) -> None:
    params = maze_params(maze_file(tmp_path, start))
    assert (params["start_cell"], params["start_heading"]) == (cell, heading)
    assert (params["maze_size"], params["cell_cm"], params["wall_cm"]) == ("3x2", 25.0, 2.0)
    assert params["goal"] == "2,1"


def test_the_maze_fills_the_parameters_a_tree_declares_and_set_wins(tmp_path: Path) -> None:
    tree = tmp_path / "t.yaml"
    tree.write_text(
        textwrap.dedent(
            """\
            params:
              maze_size: 16x16
              goal: centre
              hand: left
            trees:
              Main:
                StartMap: {size: $maze_size, goal: $goal}
            """
        ),
        encoding="utf-8",
    )
    given_by_maze = maze_params(load_maze(ROOT / "mazes" / "paper.yaml"))
    compiled = compile_tree(tree, {}, SENSORS, maze=given_by_maze)
    # what it declares comes from the maze; what it does not is not added
    assert compiled.params == {"maze_size": "4x8", "goal": "exit", "hand": "left"}
    overridden = compile_tree(tree, {"goal": "1,1"}, SENSORS, maze=given_by_maze)
    assert overridden.params == {"maze_size": "4x8", "goal": "1,1", "hand": "left"}
    assert compile_tree(tree, {}, SENSORS).params["maze_size"] == "16x16"  # no maze: its own


def test_the_shipped_trees_take_every_maze_parameter(tmp_path: Path) -> None:
    maze = maze_file(tmp_path, "{cell: [2, 0], heading: west}")
    given_by_maze = maze_params(maze)
    for name in ("wall_follower.yaml", "pledge.yaml"):
        compiled = compile_tree(ROOT / "trees" / name, {}, SENSORS, maze=given_by_maze)
        assert {k: compiled.params[k] for k in MAZE_PARAMS} == given_by_maze, name
    compiled = compile_tree(
        ROOT / "trees" / "wall_follower.yaml", {"start_cell": "1,0"}, SENSORS, maze=given_by_maze
    )
    assert compiled.params["start_cell"] == "1,0"


def test_a_bad_set_of_a_maze_parameter_is_still_a_load_time_error() -> None:
    given_by_maze = maze_params(load_maze(ROOT / "mazes" / "paper.yaml"))
    with pytest.raises(MazebotError, match="start"):
        compile_tree(
            ROOT / "trees" / "wall_follower.yaml", {"start_cell": "x"}, SENSORS, maze=given_by_maze
        )


# -- sight: what a sensor in a cell should read along the walls the map knows


def corridor(open_sides: int, end: bool | None, walled: bool = True) -> CellMap:
    """A map that knows `open_sides` open sides east of (0, 2), then a wall, an opening,
    or nothing (None) on the next; the cells crossed walled north and south, or not."""
    known = empty_map(8, 5)
    for col in range(open_sides):
        known.set_wall((col, 2), 0, False)
        known.set_wall((col + 1, 2), 1, walled)
        known.set_wall((col + 1, 2), 3, walled)
    if end is not None:
        known.set_wall((open_sides, 2), 0, end)
    return known


@pytest.mark.parametrize("open_sides", [0, 1, 2, 3])
def test_sight_reaches_the_first_known_wall(open_sides: int) -> None:
    assert corridor(open_sides, True).sight((0, 2), 0) == (
        pytest.approx((open_sides + 0.5) * 30.0 - 0.6),
        True,
    )


@pytest.mark.parametrize("end", [False, None])
def test_sight_past_what_is_known_is_a_lower_bound(end: bool | None) -> None:
    """An unknown side, or one beyond `cells` sides, says only: at least that far."""
    seen = corridor(2, end).sight((0, 2), 0, cells=2)
    assert seen == (pytest.approx(2.5 * 30.0 - 0.6), False)
    assert corridor(1, None).sight((0, 2), 0) == (pytest.approx(44.4), False)


def test_sight_says_nothing_where_the_cells_own_side_is_unknown() -> None:
    assert corridor(0, None).sight((0, 2), 0) is None
    assert corridor(2, True).sight((0, 2), 1) is None  # north of it: never seen


@pytest.mark.parametrize("open_side", [1, 3])
def test_a_wall_beyond_an_opening_at_the_side_is_not_in_sight(open_side: int) -> None:
    """Where a cell crossed is open to a side, the end of the wall beyond the opening faces
    the sensor a few degrees off its line, and a turn a few degrees off reads it: the
    wall at the corridor's end is no prediction then, only an opening as far as that."""
    known = corridor(3, True)
    known.set_wall((2, 2), open_side, False)
    assert known.sight((0, 2), 0) == (pytest.approx(1.5 * 30.0 + 0.6), False)
    assert corridor(3, True, walled=False).sight((0, 2), 0) == (pytest.approx(15.6), False)
    unknown = corridor(3, True)
    del unknown.walls[((1, 2), 1)]  # not known: no better than open
    assert unknown.sight((0, 2), 0) == (pytest.approx(15.6), False)


def test_sight_is_the_same_from_either_cell_of_a_side() -> None:
    """A wall seen from the cell beyond it (its west side) bounds the sight west too."""
    known = empty_map(8, 5)
    known.set_wall((3, 2), 2, False)  # (3,2) west: open, the side between (2,2) and (3,2)
    known.set_wall((2, 2), 1, True)
    known.set_wall((2, 2), 3, True)
    known.set_wall((2, 2), 2, True)
    assert known.sight((3, 2), 2) == (pytest.approx(1.5 * 30.0 - 0.6), True)
