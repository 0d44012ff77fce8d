"""Generated mazes: they load, have a route, follow the start and goal rules, and repeat by seed."""

from __future__ import annotations

import argparse
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mazebot.errors import MazebotError
from mazebot.generate import ALGORITHMS, SEEDS, GeneratedMaze, generate, pairs
from mazebot.maze import Maze, parse_maze
from mazebot.maze_command import add_maze_command
from mazebot.maze_grid import Cell, between
from mazebot.maze_writer import to_grid, to_yaml

FAST = sorted(set(ALGORITHMS) - {"kruskal"})  # mazelib's kruskal is slow on big grids


def _parser() -> argparse.ArgumentParser:
    """The command line as mazebot.cli builds it, with only the maze command."""
    parser = argparse.ArgumentParser(prog="mazebot")
    sub = parser.add_subparsers(required=True)
    add_maze_command(lambda name, summary: sub.add_parser(name, help=summary))
    return parser


def _run(*argv: str) -> int:
    args = _parser().parse_args(["maze", "generate", *argv])
    return int(args.command(args))


def _load(maze: GeneratedMaze) -> Maze:
    return parse_maze(to_yaml(maze, "generated", "a test maze"), "generated.yaml")


def _passages(maze: GeneratedMaze) -> set[tuple[Cell, Cell]]:
    return {pair for pair in pairs(maze.cols, maze.rows) if between(*pair) not in maze.walls}


def _open_between_nodes(maze: GeneratedMaze) -> int:
    """Open inner walls, not counting those inside the goal room (one node)."""
    room = maze.goal_cells
    return sum(1 for a, b in _passages(maze) if not (a in room and b in room))


def _nodes(maze: GeneratedMaze) -> int:
    return maze.cols * maze.rows - max(len(maze.goal_cells) - 1, 0)


@st.composite
def mazes(draw: st.DrawFn) -> tuple[GeneratedMaze, float]:
    goal = draw(st.sampled_from(["exit", "centre"]))
    sizes = st.integers(2, 6).map(lambda n: 2 * n) if goal == "centre" else st.integers(3, 12)
    braid = draw(st.one_of(st.just(0.0), st.floats(0, 100)))
    maze = generate(
        draw(sizes),
        draw(sizes),
        algorithm=draw(st.sampled_from(sorted(ALGORITHMS))),
        braid_pct=braid,
        goal=goal,
        seed=draw(st.integers(*SEEDS)),
    )
    return maze, braid


@settings(max_examples=150)
@given(mazes())
def test_a_generated_maze_loads_and_its_route_reaches_the_goal(drawn) -> None:
    maze, _ = drawn
    loaded = _load(maze)
    route = loaded.route()
    assert route and route[0] == (0, 0)
    if maze.goal == "exit":
        assert route[-1] == (maze.cols - 1, maze.rows - 1)
        assert loaded.exit_cells == {(maze.cols - 1, maze.rows - 1)}
    else:
        assert loaded.goal_cells == maze.goal_cells
        assert route[-1] in maze.goal_cells
    assert _every_cell(loaded) == set(_cells(maze))  # no cell is walled off


@settings(max_examples=150)
@given(mazes())
def test_braid_zero_is_a_tree_and_braiding_makes_loops(drawn) -> None:
    maze, braid = drawn
    edges, nodes = _open_between_nodes(maze), _nodes(maze)
    if braid == 0:
        assert edges == nodes - 1
    elif (maze.goal, maze.cols, maze.rows) != ("centre", 4, 4):  # 4 x 4: no wall may go
        assert edges > nodes - 1


@settings(max_examples=100)
@given(mazes())
def test_the_start_is_the_south_west_cell_open_to_the_north_only(drawn) -> None:
    maze, _ = drawn
    loaded = _load(maze)
    assert loaded.open_neighbours(0, 0) == [(0, 1)]
    assert loaded.cell_of(loaded.start.x_cm, loaded.start.y_cm) == (0, 0)
    assert loaded.start.heading_deg == 90
    if maze.goal == "centre":  # a .txt file has no heading: it faces the one open side
        assert parse_maze(to_grid(maze), "g.txt").start == loaded.start


@settings(max_examples=100)
@given(mazes())
def test_the_centre_room_is_open_inside_with_one_entrance(drawn) -> None:
    maze, _ = drawn
    room = maze.goal_cells
    if maze.goal == "exit":
        assert not room
        return
    x, y = maze.cols // 2 - 1, maze.rows // 2 - 1
    assert room == {(x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1)}
    passages = _passages(maze)
    assert sum(1 for a, b in passages if a in room and b in room) == 4
    assert sum(1 for a, b in passages if (a in room) != (b in room)) == 1


def _cells(maze: GeneratedMaze) -> list[Cell]:
    return [(c, r) for c in range(maze.cols) for r in range(maze.rows)]


def _every_cell(loaded: Maze) -> set[Cell]:
    seen, todo = {(0, 0)}, [(0, 0)]
    while todo:
        for other in loaded.open_neighbours(*todo.pop()):
            if other not in seen:
                seen.add(other)
                todo.append(other)
    return seen


@pytest.mark.parametrize("braid", ["0", "35"])
def test_txt_and_yaml_outputs_load_to_the_same_maze(tmp_path: Path, braid: str) -> None:
    common = ["--size", "10x8", "--goal", "centre", "--seed", "7", "--braid-pct", braid]
    assert _run("-o", str(tmp_path / "m.txt"), *common) == 0
    assert _run("-o", str(tmp_path / "m.yaml"), *common) == 0
    text, yaml = (parse_maze((tmp_path / f"m.{s}").read_text(), f"m.{s}") for s in ("txt", "yaml"))
    assert text.unit_walls() == yaml.unit_walls()
    assert text.goal_cells == yaml.goal_cells and len(text.goal_cells) == 4
    assert text.start == yaml.start
    assert text.route() == yaml.route()


DETERMINISM = """
import sys
from pathlib import Path
sys.argv = ["mazebot", "maze", "generate", "-o", sys.argv[1], *sys.argv[2:]]
sys.path.insert(0, {tests!r})
from test_generate import _parser
args = _parser().parse_args(sys.argv[1:])
args.command(args)
"""


@pytest.mark.parametrize("algorithm", ["backtracker", "prims", "wilsons"])
def test_the_same_seed_writes_the_same_bytes_in_a_fresh_process(
    tmp_path: Path, algorithm: str
) -> None:
    script = DETERMINISM.format(tests=str(Path(__file__).parent))

    def written(run: str, seed: str, hash_seed: str) -> bytes:
        (tmp_path / run).mkdir()
        out = tmp_path / run / "maze.yaml"  # the name goes into the file
        flags = ["--algorithm", algorithm, "--seed", seed, "--braid-pct", "20"]
        env = {"PYTHONHASHSEED": hash_seed, "PATH": "/usr/bin:/bin"}
        subprocess.run(
            [sys.executable, "-c", script, str(out), *flags], check=True, env=env, timeout=60
        )
        return out.read_bytes()

    first = written("a", "11", "1")
    assert written("b", "11", "2") == first
    assert written("c", "12", "1") != first


def test_generating_leaves_the_callers_random_numbers_alone() -> None:
    random.seed(5)
    np.random.seed(5)
    generate(8, 8, seed=3)
    after = random.random(), np.random.random()
    random.seed(5)
    np.random.seed(5)
    assert after == (random.random(), np.random.random())


@pytest.mark.parametrize("algorithm", FAST)
def test_the_passages_are_mazelibs_but_at_the_start(algorithm: str) -> None:
    from mazelib import Maze as Mazelib

    name, options = ALGORITHMS[algorithm]
    module = __import__(f"mazelib.generate.{name}", fromlist=[name])
    Mazelib.set_seed(4)
    grid = getattr(module, name)(9, 12, **options).generate()  # 9 rows of 12 cells
    carved = {(a, b) for a, b in pairs(12, 9) if grid[17 - a[1] - b[1], a[0] + b[0] + 1] == 0}
    ours = _passages(generate(12, 9, algorithm=algorithm, seed=4))
    # the start's east wall closed and its north opened, and one passage to rejoin the tree
    assert len(carved - ours) <= 1 and len(ours - carved) <= 1


def test_every_algorithm_draws_its_own_maze() -> None:
    walls = {generate(12, 12, algorithm=name, seed=1).walls for name in FAST}
    assert len(walls) == len(FAST)


def test_the_command_says_what_it_wrote(tmp_path: Path, capsys) -> None:
    out = tmp_path / "maze.yaml"
    assert _run("-o", str(out), "--size", "6x4", "--cell-cm", "30") == 0
    maze = parse_maze(out.read_text(), str(out))
    assert (maze.cols, maze.rows, maze.cell_cm) == (6, 4, 30)
    assert "goal exit" in capsys.readouterr().out
    assert "--size 6x4" in maze.description


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--size", "0x5"], "--size 0x5: columns and rows must each be 3 to 64"),
        (["--size", "16"], "--size: expected COLSxROWS"),
        (["--size", "1000x1000"], "--size 1000x1000"),
        (["--size", "65x4"], "--size 65x4"),
        (["--braid-pct", "101"], "--braid-pct: expected a number from 0 to 100"),
        (["--braid-pct", "-1"], "--braid-pct"),
        (["--braid-pct", "nan"], "--braid-pct"),
        (["--braid-pct", "inf"], "--braid-pct"),
        (["--braid-pct", "lots"], "--braid-pct"),
        (["--algorithm", "backtrack"], "did you mean 'backtracker'?"),
        (["--algorithm", "eller"], "expected one of: aldous-broder, backtracker"),
        (["--goal", "centre", "--size", "15x16"], "--goal centre needs an even number"),
        (["--goal", "middle"], "--goal: unknown goal 'middle'"),
        (["--seed", "-1"], "--seed"),
        (["--seed", str(2**32)], "--seed"),
        (["--cell-cm", "0"], "--cell-cm"),
    ],
)
def test_bad_flags_name_the_flag(tmp_path: Path, flags: list[str], message: str) -> None:
    out = tmp_path / "m.yaml"
    with pytest.raises(MazebotError, match=message.replace("?", r"\?")):
        _run("-o", str(out), *flags)
    assert not out.exists()


@pytest.mark.parametrize(
    ("name", "flags", "message"),
    [
        ("m.txt", ["--goal", "exit"], "give --goal centre, or write a .yaml file"),
        ("m.txt", ["--cell-cm", "30"], "--cell-cm: a micromouse text file has no cell size"),
        ("m.png", [], "unknown maze file type '.png'"),
        ("no/such/dir/m.yaml", [], "cannot write"),
    ],
)
def test_bad_outputs_are_refused(tmp_path: Path, name: str, flags: list[str], message: str) -> None:
    with pytest.raises(MazebotError, match=message):
        _run("-o", str(tmp_path / name), *flags)


def test_a_txt_file_defaults_to_the_centre_goal(tmp_path: Path) -> None:
    out = tmp_path / "m.txt"
    assert _run("-o", str(out), "--size", "16x16", "--seed", "2") == 0
    maze = parse_maze(out.read_text(), str(out))
    assert maze.goal_cells == {(7, 7), (8, 7), (7, 8), (8, 8)}


def test_the_largest_maze_is_made_quickly_enough() -> None:
    maze = generate(64, 64, algorithm="backtracker", braid_pct=10, goal="centre", seed=9)
    assert _load(maze).route()


@pytest.mark.parametrize(
    ("name", "flags"),
    [
        ("six.txt", ["--size", "6x6", "--goal", "centre", "--seed", "1"]),
        ("small.yaml", ["--size", "5x4", "--braid-pct", "25", "--seed", "2"]),
    ],
)
def test_the_examples_of_the_page_are_what_the_command_writes(
    tmp_path: Path, name: str, flags: list[str]
) -> None:
    page = (Path(__file__).parent.parent / "docs" / "generate.md").read_text(encoding="utf-8")
    assert _run("-o", str(tmp_path / name), *flags) == 0
    assert (tmp_path / name).read_text() in page


def test_the_command_line_writes_a_maze_that_loads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from mazebot.cli import main
    from mazebot.maze import load_maze

    out = tmp_path / "m.yaml"
    assert main(["maze", "generate", "--size", "5x4", "--seed", "3", "-o", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}: 5 x 4 cells, backtracker")
    maze = load_maze(out)
    assert (maze.cols, maze.rows) == (5, 4) and maze.route()
    assert main(["maze", "generate", "--size", "5x5", "--goal", "centre", "-o", str(out)]) == 2
    assert "--goal centre needs an even number" in capsys.readouterr().err
