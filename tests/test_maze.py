"""The maze model: file formats, geometry, validation, and the paper's mazes."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path
from textwrap import dedent

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mazebot.errors import MazebotError
from mazebot.maze import Maze, Pose, Wall, load_maze, parse_maze

ROOT = Path(__file__).resolve().parents[1]
MICROMOUSE = ROOT / "mazes" / "micromouse"  # the contest mazes, copied into the project
CLASSIC = sorted((MICROMOUSE / "classic").glob("*.txt"))
TRAINING = sorted((MICROMOUSE / "training").glob("*.txt"))
PAPER = ROOT / "mazes" / "paper.yaml"
DEAD_END = ROOT / "mazes" / "dead_end.yaml"

Cell = tuple[int, int]
STEP = {"east": (1, 0), "north": (0, 1), "west": (-1, 0), "south": (0, -1)}
LEFT = {"east": "north", "north": "west", "west": "south", "south": "east"}
RIGHT = {after: before for before, after in LEFT.items()}
COMPASS = {0.0: "east", 90.0: "north", 180.0: "west", -90.0: "south"}
OUT = (-99, -99)


def crossing(maze: Maze, cell: Cell, direction: str) -> Wall:
    """The one-cell piece of wall line between a cell and its neighbour."""
    c, r, s = cell[0], cell[1], maze.cell_cm
    return {
        "east": Wall((c + 1) * s, r * s, (c + 1) * s, (r + 1) * s),
        "west": Wall(c * s, r * s, c * s, (r + 1) * s),
        "north": Wall(c * s, (r + 1) * s, (c + 1) * s, (r + 1) * s),
        "south": Wall(c * s, r * s, (c + 1) * s, r * s),
    }[direction]


def step(maze: Maze, cell: Cell, direction: str) -> Cell | None:
    """The next cell, OUT through an opening of the outer wall, or None at a wall."""
    if crossing(maze, cell, direction) in set(maze.unit_walls()):
        return None
    col, row = cell[0] + STEP[direction][0], cell[1] + STEP[direction][1]
    return (col, row) if 0 <= col < maze.cols and 0 <= row < maze.rows else OUT


def sight_cm(maze: Maze, cell: Cell, direction: str) -> float:
    """From a cell's centre to the first wall straight ahead (inf out of an opening)."""
    cells = 0
    while (ahead := step(maze, cell, direction)) not in (None, OUT):
        assert ahead is not None
        cell, cells = ahead, cells + 1
    return math.inf if ahead == OUT else (cells + 0.5) * maze.cell_cm


def start_cell(maze: Maze) -> Cell:
    cell = maze.cell_of(maze.start.x_cm, maze.start.y_cm)
    assert cell is not None
    return cell


@dataclass
class Climb:
    cells: list[Cell]
    turns: str = ""
    readings: list[tuple[float, float]] = field(default_factory=list)
    escaped: bool = False


def hill_climb(maze: Maze, moves: int = 200) -> Climb:
    """The paper's rule on the grid: drive to the wall, turn toward the longer side."""
    cell, direction = start_cell(maze), COMPASS[maze.start.heading_deg]
    climb = Climb([cell])
    for _ in range(moves):
        ahead = step(maze, cell, direction)
        if ahead == OUT:
            climb.escaped = True
            break
        if ahead is not None:
            cell = ahead
            climb.cells.append(cell)
            continue
        left, right = sight_cm(maze, cell, LEFT[direction]), sight_cm(maze, cell, RIGHT[direction])
        if left == right:
            break
        climb.turns += "L" if left > right else "R"
        climb.readings.append((max(left, right), min(left, right)))
        direction = LEFT[direction] if left > right else RIGHT[direction]
    return climb


def route_turns(maze: Maze, route: list[Cell]) -> str:
    """L/R at each change of direction along the route, out through the exit at the end."""
    moves = [
        next(d for d, s in STEP.items() if (a[0] + s[0], a[1] + s[1]) == b)
        for a, b in pairwise(route)
    ]
    moves.append(next(d for d in STEP if step(maze, route[-1], d) == OUT))
    return "".join("L" if LEFT[a] == b else "R" for a, b in pairwise(moves) if a != b)


def reachable(maze: Maze) -> set[Cell]:
    seen, todo = {start_cell(maze)}, [start_cell(maze)]
    while todo:
        for other in maze.open_neighbours(*todo.pop()):
            if other not in seen:
                seen.add(other)
                todo.append(other)
    return seen


def dead_ends(maze: Maze) -> list[Cell]:
    ends = {start_cell(maze), *maze.exit_cells}
    return [c for c in reachable(maze) if len(maze.open_neighbours(*c)) == 1 and c not in ends]


def passages(maze: Maze) -> int:
    return sum(len(maze.open_neighbours(*c)) for c in reachable(maze)) // 2


def problem(text: str, file: str = "bad.yaml") -> str:
    with pytest.raises(MazebotError) as caught:
        parse_maze(dedent(text).lstrip("\n"), file)
    return str(caught.value)


# The paper's maze.


def test_paper_maze_has_the_papers_board() -> None:
    maze = load_maze(PAPER)
    assert (maze.cols, maze.rows, maze.cell_cm) == (4, 8, 30.0)
    assert (maze.width_cm, maze.height_cm, maze.wall_height_cm) == (120.0, 240.0, 15.0)
    assert maze.goal_cells == frozenset()
    assert maze.exits == (Wall(60.0, 240.0, 90.0, 240.0),)
    assert maze.start.heading_deg == 90.0


def test_paper_route_has_six_turns_and_about_350_cm() -> None:
    maze = load_maze(PAPER)
    route = maze.route()
    turns = route_turns(maze, route)
    length = (len(route) - 1) * maze.cell_cm + maze.cell_cm / 2
    assert turns == "RLLRRL"
    assert len(turns) == 6 and turns.count("L") >= 2 and turns.count("R") >= 2
    assert abs(length - 350) <= 35
    assert route[0] == start_cell(maze) and route[-1] in maze.exit_cells


def test_paper_maze_is_one_corridor_without_dead_ends_or_loops() -> None:
    maze = load_maze(PAPER)
    route = maze.route()
    assert reachable(maze) == set(route)
    assert dead_ends(maze) == []
    assert passages(maze) == len(route) - 1
    assert all(len(maze.open_neighbours(*cell)) <= 2 for cell in route)


def test_hill_climber_escapes_the_paper_maze() -> None:
    maze = load_maze(PAPER)
    climb = hill_climb(maze)
    assert climb.escaped
    assert climb.cells == maze.route()
    assert climb.turns == route_turns(maze, maze.route())
    for longer, shorter in climb.readings:
        assert longer >= 1.5 * maze.cell_cm
        assert shorter == 0.5 * maze.cell_cm


def test_dead_end_maze_traps_the_hill_climber() -> None:
    maze = load_maze(DEAD_END)
    route = maze.route()
    (dead_end,) = dead_ends(maze)
    assert passages(maze) == len(reachable(maze)) - 1  # a tree of roads: no loops
    assert route_turns(maze, route) == "RLLRRL"
    assert abs((len(route) - 1) * maze.cell_cm + maze.cell_cm / 2 - 350) <= 35
    junction = route[2]
    assert dead_end not in route
    # At the junction the longer way, straight on, is the dead end; the way on is the side road.
    assert sight_cm(maze, junction, "north") > sight_cm(maze, junction, "east") >= 2 * maze.cell_cm
    climb = hill_climb(maze)  # deciding only at walls, it drives past the junction
    assert not climb.escaped
    assert junction in climb.cells and climb.cells[-1] == dead_end
    assert climb.turns == ""


# Micromouse text files.


@pytest.mark.parametrize("path", CLASSIC, ids=lambda p: p.stem)
def test_classic_micromouse_mazes_load(path: Path) -> None:
    maze = load_maze(path)
    assert (maze.cols, maze.rows, maze.cell_cm) == (16, 16, 18.0)
    assert (maze.wall_thickness_cm, maze.wall_height_cm) == (1.2, 5.0)
    assert maze.goal_cells == {(7, 7), (7, 8), (8, 7), (8, 8)}
    assert start_cell(maze) in {(0, 0), (15, 0), (0, 15), (15, 15)}
    assert maze.exits == ()
    assert maze.route()[-1] in maze.goal_cells


def test_the_micromouse_folders_hold_every_maze() -> None:
    # a missing or emptied folder fails here, not as tests that silently cover nothing
    assert len(CLASSIC) == 13
    assert len(TRAINING) == 16


# The training files whose start, in the south-west corner, is walled off from the centre.
UNSOLVABLE = {
    "maze-train-10x5-a",
    "maze-train-10x5-b",
    "maze-train-10x5-empty",
    "minimaze",
    "training-10x5-test1",
    "training-10x5-test2",
    "training-10x5-test3",
    "training-10x5-test4",
}


@pytest.mark.parametrize("path", TRAINING, ids=lambda p: p.stem)
def test_training_micromouse_mazes_load_with_the_contest_start_and_goal(path: Path) -> None:
    # None of the training files marks S or G: the contest's convention fills them in
    assert "S" not in path.read_text() and "G" not in path.read_text()
    maze = load_maze(path)
    assert (maze.cols, maze.rows, maze.cell_cm) == (16, 16, 18.0)
    assert maze.start == Pose(9.0, 9.0, 90.0)  # the south-west cell's middle, facing north
    assert maze.goal_cells == {(7, 7), (7, 8), (8, 7), (8, 8)}
    if path.stem in UNSOLVABLE:
        assert maze.route() == []
        assert maze.warnings == (f"{path}: no path from the start to the goal",)
    else:
        assert maze.route()[0] == (0, 0) and maze.route()[-1] in maze.goal_cells
        assert maze.warnings == ()


def test_a_drawn_start_and_goal_win_over_the_convention() -> None:
    text = _open_grid(4, 4)
    maze = parse_maze(text, "m.txt")
    assert maze.start.heading_deg == 0.0  # S's open side, east first
    assert maze.goal_cells == {(3, 3)}
    moved = parse_maze(text.replace(" S ", "   ").replace(" G ", "   "), "m.txt")
    assert (maze.start.x_cm, maze.start.y_cm) == (moved.start.x_cm, moved.start.y_cm)
    assert moved.start.heading_deg == 90.0
    assert moved.goal_cells == {(1, 1), (1, 2), (2, 1), (2, 2)}


@pytest.mark.parametrize(
    ("cols", "rows", "centre"),
    [(16, 16, {(7, 7), (7, 8), (8, 7), (8, 8)}), (5, 5, {(2, 2)}), (5, 4, {(2, 1), (2, 2)})],
)
def test_the_centre_of_a_grid(cols: int, rows: int, centre: set[Cell]) -> None:
    blank = _open_grid(cols, rows).replace(" S ", "   ").replace(" G ", "   ")
    assert parse_maze(blank, "m.txt").goal_cells == centre


@pytest.mark.parametrize("path", CLASSIC[:3], ids=lambda p: p.stem)
def test_unit_walls_are_the_wall_tokens_of_the_text(path: Path) -> None:
    text = path.read_text()
    assert load_maze(path).unit_wall_count == text.count("---") + text.count("|")


@pytest.mark.parametrize("path", [*CLASSIC, PAPER, DEAD_END], ids=lambda p: p.stem)
def test_merging_keeps_every_wall(path: Path) -> None:
    maze = load_maze(path)
    total = sum(wall.length_cm for wall in maze.walls)
    assert total == pytest.approx(maze.unit_wall_count * maze.cell_cm)
    assert len(maze.walls) < maze.unit_wall_count
    starts = {(w.x1, w.y1, w.y1 == w.y2) for w in maze.walls}
    assert not any((w.x2, w.y2, w.y1 == w.y2) in starts for w in maze.walls)


def test_cell_size_can_be_overridden() -> None:
    assert load_maze(CLASSIC[0], cell_cm=25).width_cm == 400.0
    assert load_maze(PAPER, cell_cm=20).height_cm == 160.0


# Geometry.


def test_coordinates_put_row_0_in_the_south() -> None:
    maze = load_maze(PAPER)
    assert maze.cell_of(15, 15) == (0, 0)
    assert maze.cell_of(119.9, 239.9) == (3, 7)
    assert maze.cell_of(120, 10) is None and maze.cell_of(-1, 10) is None
    assert maze.cell_centre(2, 7) == (75.0, 225.0)
    assert (maze.start.x_cm, maze.start.y_cm) == (15.0, 15.0)
    assert maze.open_neighbours(0, 0) == [(0, 1)]
    assert maze.open_neighbours(0, 2) == [(1, 2), (0, 1)]


def test_escape_is_outside_the_box_or_in_a_goal_cell() -> None:
    paper = load_maze(PAPER)
    assert not paper.is_escaped(75, 225) and not paper.is_escaped(75, 240.5)
    assert paper.is_escaped(75, 241) and paper.is_escaped(-5, 100)
    classic = load_maze(CLASSIC[0])
    assert classic.is_escaped(*classic.cell_centre(8, 8))
    assert not classic.is_escaped(*classic.cell_centre(0, 0))


def test_start_pose_from_yaml() -> None:
    text = """\
        cell_cm: 10
        start: {x_cm: 12.5, y_cm: 4, heading: 270}
        map: |
          o---o---o
          |     G |
          o---o---o
        """
    maze = parse_maze(dedent(text), "start.yaml")
    assert (maze.start.x_cm, maze.start.y_cm, maze.start.heading_deg) == (12.5, 4.0, -90.0)
    by_cell = parse_maze(dedent(text).replace("x_cm: 12.5, y_cm: 4", "cell: [0, 0]"), "s.yaml")
    assert (by_cell.start.x_cm, by_cell.start.y_cm) == (5.0, 5.0)


def test_default_heading_faces_the_open_side() -> None:
    text = """\
        cell_cm: 10
        map: |
          o---o---o
          | G   S |
          o---o---o
        """
    assert parse_maze(dedent(text), "west.yaml").start.heading_deg == 180.0


# Validation: every mistake at once, with file:line:column.


def test_missing_post() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o---o
          | S     |
          o       o
          |     G |
          o---o---o
        """)
    assert "bad.yaml:5:7: missing post 'o' at a cell corner" in message


def test_wall_characters_in_the_wrong_place() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o-|-o
          | S  -  |
          o-- o   o
          |  |  G |
          o---o---o
        """)
    assert "bad.yaml:3:9: '|' in the wrong place" in message
    assert "bad.yaml:4:8: '-' in the wrong place" in message
    assert "bad.yaml:5:4: a wall between two posts is '---', got '-- '" in message
    assert "bad.yaml:6:6: '|' in the wrong place" in message
    assert len(message.splitlines()) == 4


def test_ragged_rows() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o---o
          | S     |  |
          o---o
          |     G |
          o---o---o
        """)
    assert "bad.yaml:4:12: ragged row: 12 characters long where the top line has 9" in message
    assert "bad.yaml:5:8: ragged row: 5 characters" in message


def test_no_start() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o---o
          |     G |
          o---o---o
        """)
    assert "bad.yaml:3:3: no start: put 'S' in the start cell" in message


def test_two_starts() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o---o
          | S   S |
          o---o---o
        """)
    assert "bad.yaml:4:9: a second start 'S' (the first is at line 4, column 5)" in message


def test_a_start_cell_that_disagrees_with_the_map() -> None:
    message = problem("""
        cell_cm: 30
        start: {cell: [1, 0]}
        goal: exit
        map: |
          o---o---o
          | S
          o---o---o
        """)
    assert "bad.yaml:2:15: start: two starts: cell [1, 0] here" in message


def test_start_outside_the_grid() -> None:
    message = problem("""
        cell_cm: 30
        start:
          cell: [2, 0]
          heading: nort
        map: |
          o---o---o
          |     G |
          o---o---o
        """)
    assert "bad.yaml:3:9: start: start cell [2, 0] is outside the 2 x 1 grid" in message
    assert "bad.yaml:4:12: start: unknown heading 'nort'" in message
    assert "did you mean 'north'?" in message
    outside = problem("""
        cell_cm: 30
        start: {x_cm: 61, y_cm: 10}
        map: |
          o---o---o
          |     G |
          o---o---o
        """)
    assert "bad.yaml:2:15: start: start (61, 10) cm is outside the maze" in outside


def test_goal_cell_that_no_path_reaches() -> None:
    # one goal cell reached and one not: a slip of the drawing
    message = problem("""
        cell_cm: 30
        map: |
          o---o---o---o
          | S |   | G |
          o   o   o---o
          |         G |
          o---o---o---o
        """)
    assert message.count("no path from the start (at line 4, column 5)") == 1
    assert "bad.yaml:4:13: no path" in message


def test_a_maze_without_a_solution_loads_with_a_warning() -> None:
    text = dedent("""
        cell_cm: 30
        map: |
          o---o---o---o
          | S |   | G |
          o   o   o   o
          |       | G |
          o---o---o---o
        """)
    maze = parse_maze(text, "closed.yaml")
    assert maze.warnings == ("closed.yaml: no path from the start to the goal",)
    assert maze.route() == [] and maze.goal_cells == {(2, 0), (2, 1)}
    assert parse_maze(text.replace("|   | G |", "|     G |"), "open.yaml").warnings == ()


def test_exit_that_no_path_reaches() -> None:
    message = problem("""
        cell_cm: 30
        goal: exit
        colour: red
        map: |
          o---o---o
          | S |
          o---o---o
        """)
    assert "no path" not in message  # no exit reached at all: a warning, not a mistake
    assert "bad.yaml:3:1: unknown key 'colour'" in message


def test_exit_that_no_path_reaches_while_another_is() -> None:
    message = problem("""
        cell_cm: 30
        goal: exit
        map: |
          o---o   o---o
          | S     |   |
          o---o---o   o
        """)
    assert message == (
        "bad.yaml:6:12: no path from the start (at line 5, column 5) reaches this exit"
    )


def test_no_goal() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o---o
          | S     |
          o---o---o
        """)
    assert "bad.yaml:3:3: no goal" in message
    explicit = problem("""
        cell_cm: 30
        goal: cells
        map: |
          o---o---o
          | S     |
          o---o---o
        """)
    assert "bad.yaml:2:7: no goal: mark the goal cells with 'G'" in explicit


def test_goal_cells_with_a_hole_in_the_outer_wall() -> None:
    message = problem("""
        cell_cm: 30
        map: |
          o---o   o
          | S   G |
          o---o---o
        """)
    assert "bad.yaml:3:8: an opening in the outer wall, but the goal is the 'G' cells" in message


def test_unknown_keys_bad_values_and_map_errors_come_together() -> None:
    message = problem("""
        cell_cm: -3
        wall_hieght_cm: 15
        goal: exits
        map: |
          o---o---x
          | S   G |
          o---o---o
        """)
    lines = message.splitlines()
    assert "bad.yaml:1:10: 'cell_cm' must be greater than 0, got -3" in lines
    assert any(line.startswith("bad.yaml:2:1: unknown key 'wall_hieght_cm'") for line in lines)
    assert "did you mean 'wall_height_cm'?" in message
    assert any(line.startswith("bad.yaml:3:7: unknown value for 'goal' 'exits'") for line in lines)
    assert "bad.yaml:5:11: missing post 'o' at a cell corner, found 'x'" in lines


def test_the_map_must_be_a_literal_block() -> None:
    message = problem("""
        cell_cm: 30
        map: >
          o---o---o
          | S   G |
          o---o---o
        """)
    assert "bad.yaml:2:6: the map must be a literal block" in message
    assert (
        problem("cell_cm: 30\n")
        == "bad.yaml:1:1: missing 'map' (the wall grid as a block: 'map: |')"
    )


def test_micromouse_text_errors_point_into_the_text(tmp_path: Path) -> None:
    path = tmp_path / "broken.txt"
    path.write_text("o---o---o\n| S   o |\no---o- -o\n")
    with pytest.raises(MazebotError) as caught:
        load_maze(path)
    message = str(caught.value)
    assert f"{path}:2:7: 'o' in the wrong place" in message
    assert f"{path}:3:6: a wall between two posts is '---', got '- -'" in message
    assert len(caught.value.problems) == 2  # no 'G': the goal is the centre (the convention)


def test_file_errors() -> None:
    with pytest.raises(MazebotError, match=r"unknown maze file type '\.json'"):
        load_maze("maze.json")
    with pytest.raises(MazebotError, match="no such maze file"):
        load_maze("no/such/maze.yaml")


# Round trip: a random grid drawn as text loads back to the walls that were drawn.


def draw(cols: int, rows: int, flat: set[Cell], upright: set[Cell], marks: dict[Cell, str]) -> str:
    """Micromouse text; flat (c, k): a wall on y = k from x = c; upright (x, r): on x from y = r."""
    lines = []
    for k in range(rows, -1, -1):
        lines.append("o" + "o".join("---" if (c, k) in flat else "   " for c in range(cols)) + "o")
        if k:
            row = k - 1
            sides = ["|" if (x, row) in upright else " " for x in range(cols + 1)]
            middles = [f" {marks.get((c, row), ' ')} " for c in range(cols)]
            lines.append("".join(s + m for s, m in zip(sides, [*middles, ""], strict=True)))
    return "\n".join(lines) + "\n"


@st.composite
def grids(draw_: st.DrawFn) -> tuple[int, int, set[Cell], set[Cell], dict[Cell, str]]:
    """A random perfect maze with some inner walls knocked out, so S always reaches G."""
    cols, rows = draw_(st.integers(1, 7)), draw_(st.integers(1, 7))
    if cols * rows < 2:
        cols += 1
    rng: random.Random = draw_(st.randoms(use_true_random=False))
    flat = {(c, k) for c in range(cols) for k in range(rows + 1)}
    upright = {(x, r) for x in range(cols + 1) for r in range(rows)}
    seen, todo = {(0, 0)}, [(0, 0)]
    while todo:
        c, r = todo[-1]
        options = [(c + dx, r + dy) for dx, dy in STEP.values()]
        options = [
            (a, b) for a, b in options if 0 <= a < cols and 0 <= b < rows and (a, b) not in seen
        ]
        if not options:
            todo.pop()
            continue
        a, b = rng.choice(options)
        if a != c:
            upright.discard((max(a, c), r))
        else:
            flat.discard((c, max(b, r)))
        seen.add((a, b))
        todo.append((a, b))
    inner_flat = {(c, k) for c, k in flat if 0 < k < rows}
    inner_upright = {(x, r) for x, r in upright if 0 < x < cols}
    flat -= {wall for wall in sorted(inner_flat) if rng.random() < 0.2}
    upright -= {wall for wall in sorted(inner_upright) if rng.random() < 0.2}
    cells = rng.sample([(c, r) for c in range(cols) for r in range(rows)], 2)
    return cols, rows, flat, upright, {cells[0]: "S", cells[1]: "G"}


@settings(max_examples=60, deadline=None)
@given(grids(), st.sampled_from([18.0, 30.0]))
def test_random_grids_round_trip(
    grid: tuple[int, int, set[Cell], set[Cell], dict[Cell, str]], size: float
) -> None:
    cols, rows, flat, upright, marks = grid
    maze = parse_maze(draw(cols, rows, flat, upright, marks), "random.txt", cell_cm=size)
    assert (maze.cols, maze.rows) == (cols, rows)
    drawn = {Wall(c * size, k * size, (c + 1) * size, k * size) for c, k in flat}
    drawn |= {Wall(x * size, r * size, x * size, (r + 1) * size) for x, r in upright}
    assert set(maze.unit_walls()) == drawn
    assert maze.unit_wall_count == len(drawn)
    assert sum(w.length_cm for w in maze.walls) == pytest.approx(len(drawn) * size)
    start = next(cell for cell, mark in marks.items() if mark == "S")
    assert start_cell(maze) == start
    assert maze.goal_cells == {cell for cell, mark in marks.items() if mark == "G"}


def _open_grid(cols: int, rows: int) -> str:
    """A text maze of open cells inside the outer wall, S in the south-west, G in the north-east."""
    lines = ["o" + "---o" * cols]
    for row in reversed(range(rows)):
        cells = ["   "] * cols
        if row == 0:
            cells[0] = " S "
        if row == rows - 1:
            cells[-1] = " G "
        lines += ["|" + " ".join(cells) + "|", "o" + "   o" * cols]
    lines[-1] = lines[0]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(("size", "cell_cm"), [(16, 18.0), (8, 18.0), (32, 9.0)])
def test_a_text_maze_has_the_contest_cell_of_its_grid(size: int, cell_cm: float) -> None:
    maze = parse_maze(_open_grid(size, size), "open.txt")
    assert (maze.cols, maze.cell_cm) == (size, cell_cm)
    assert parse_maze(_open_grid(size, size), "open.txt", 25.0).cell_cm == 25.0


def test_cell_cm_overrides_a_yaml_maze() -> None:
    maze = load_maze(PAPER, 40.0)
    assert maze.cell_cm == 40.0 and maze.width_cm == 160.0
    assert maze.start.y_cm == 20.0


def test_every_maze_knows_its_route_corners_and_turns() -> None:
    paper = load_maze(PAPER)
    assert paper.route_corners() == (2, 4, 6, 7, 9, 10)
    assert paper.route_turns == 6  # the paper's 6 turns
    assert load_maze(DEAD_END).route_turns == 6
    assert parse_maze(_open_grid(1, 3), "line.txt").route_turns == 0  # straight north
    closed = load_maze(MICROMOUSE / "training" / "minimaze.txt")
    assert closed.route_corners() == () and closed.route_turns == 0


@pytest.mark.parametrize("path", CLASSIC, ids=lambda p: p.stem)
def test_the_route_turns_are_its_changes_of_direction(path: Path) -> None:
    maze = load_maze(path)
    route = maze.route()
    steps = [(b[0] - a[0], b[1] - a[1]) for a, b in pairwise(route)]
    changes = sum(1 for s, t in pairwise(steps) if s != t)
    assert maze.route_turns == changes > 0
    for i in maze.route_corners():
        assert steps[i - 1] != steps[i]
