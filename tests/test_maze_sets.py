"""The maze sets of `mazebot trials --maze` (mazebot.maze_sets): `generate:` specs read and
written back, their mistakes named, folders and globs expanded, and the one-maze spec that
`mazebot run --maze` takes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mazebot.cli import EXIT_BAD_INPUT, main
from mazebot.errors import MazebotError
from mazebot.generate import ALGORITHMS, SEEDS, SIZE
from mazebot.maze import load_maze
from mazebot.maze_command import Options, maze_text
from mazebot.maze_sets import (
    MAX_GENERATED,
    MazeEntry,
    MazeSet,
    MazeSpec,
    maze_set,
    maze_sets,
    parse_spec,
    single_spec,
    write_maze,
)
from mazebot.shipped import DEFAULT_MAZE

ROOT = Path(__file__).resolve().parents[1]
TREE = str(ROOT / "trees" / "hill_climb.yaml")


@st.composite
def specs(draw: st.DrawFn) -> MazeSpec:
    """Any spec parse_spec accepts."""
    goal = draw(st.sampled_from(["exit", "centre"]))
    size = st.integers(3, 64).map(lambda k: k - k % 2 if goal == "centre" and k > 3 else k)
    cols, rows = draw(size), draw(size)
    cols, rows = (max(cols, 4), max(rows, 4)) if goal == "centre" else (cols, rows)
    n = draw(st.integers(1, MAX_GENERATED))
    return MazeSpec(
        cols,
        rows,
        algorithm=draw(st.sampled_from(sorted(ALGORITHMS))),
        braid_pct=draw(st.floats(0, 100)),
        goal=goal,
        seed=draw(st.integers(SEEDS[0], SEEDS[1] - n + 1)),
        n=n,
        cell_cm=draw(st.floats(1, 1000)),
    )


@given(specs())
def test_a_spec_reads_back_from_its_text(spec: MazeSpec) -> None:
    assert parse_spec(str(spec)) == spec


@given(specs())
def test_a_spec_has_n_mazes_with_consecutive_seeds_each_its_own_spec(spec: MazeSpec) -> None:
    each = spec.each()
    assert len(each) == spec.n
    assert [one.seed for one in each[:3]] == list(range(spec.seed, spec.seed + min(3, spec.n)))
    assert all(one.n == 1 and parse_spec(str(one)) == one for one in each[:3])
    assert "seed=" in str(each[0])  # a one-maze spec names its seed, to replay it


def test_the_issues_example_and_its_defaults() -> None:
    spec = parse_spec("generate:16x16,braid=10,goal=centre,n=100")
    assert spec == MazeSpec(16, 16, "backtracker", 10.0, "centre", seed=0, n=100, cell_cm=30.0)
    assert str(spec) == "generate:16x16,braid=10,goal=centre,n=100"
    assert parse_spec("generate:5x3, seed = 7 ,algorithm=prims") == MazeSpec(5, 3, "prims", seed=7)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("generate:16x16,brad=10", "unknown key 'brad' (expected one of: algorithm, braid, "),
        ("generate:16x16,goal=middle", "goal: unknown goal 'middle'"),
        ("generate:15x16,goal=centre", "goal: centre needs even columns and rows, got 15x16"),
        ("generate:16", "size: expected COLSxROWS such as 16x16 first, got '16'"),
        ("generate:2x16", "size: columns and rows must each be 3 to 64"),
        ("generate:4x4,n=0", "n: expected a whole number from 1 to 10000, got '0'"),
        ("generate:4x4,n=1.5", "n: expected a whole number"),
        ("generate:4x4,seed=-1", "seed: expected a whole number from 0 to 2**32-1"),
        ("generate:4x4,seed=4294967295,n=2", "seed: the last maze's seed 4294967296 is above"),
        ("generate:4x4,braid=101", "braid: expected a number from 0 to 100, got '101'"),
        ("generate:4x4,braid=nan", "braid: expected a number from 0 to 100, got 'nan'"),
        ("generate:4x4,cell_cm=0", "cell_cm: expected a number from 1 to 1000"),
        ("generate:4x4,algorithm=elers", "algorithm: unknown algorithm 'elers'"),
        ("generate:4x4,seed", "seed: expected seed=VALUE"),
        ("generate:4x4,seed=", "seed: expected seed=VALUE"),
        ("generate:4x4,braid=ten", "braid: expected a number from 0 to 100, got 'ten'"),
        ("generate:4x4,seed=1,seed=2", "seed: given twice"),
        ("generate:4x4,,n=2", "an empty key"),
    ],
)
def test_a_bad_spec_names_the_spec_and_the_key(
    spec: str, message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(MazebotError) as raised:
        parse_spec(spec)
    assert str(raised.value).startswith(f"--maze {spec}: ") and message in str(raised.value)
    assert main(["trials", TREE, "--maze", spec, "-n", "1", "--no-progress"]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and message in err  # one line, no traceback


def test_generated_mazes_are_the_files_maze_generate_writes(tmp_path: Path) -> None:
    (only,) = maze_sets(["generate:4x4,braid=20,n=3,seed=5"], tmp_path)
    assert only.name == "generate:4x4,braid=20,n=3,seed=5"
    assert [m.label for m in only.mazes] == [f"generate:4x4,braid=20,seed={s}" for s in (5, 6, 7)]
    assert [m.replay for m in only.mazes] == [m.label for m in only.mazes]
    for entry, seed in zip(only.mazes, (5, 6, 7), strict=True):
        assert entry.path is not None and Path(entry.path).parent == tmp_path
        expected, _ = maze_text(Options(entry.path, 4, 4, "backtracker", 20.0, "exit", seed, 30.0))
        assert Path(entry.path).read_text(encoding="utf-8") == expected
        assert load_maze(entry.path).cell_cm == 30.0
    walls = {frozenset(load_maze(m.path).walls) for m in only.mazes if m.path}
    assert len(walls) == 3  # three seeds, three mazes


def test_a_folder_is_its_maze_files_by_name_and_a_glob_its_matches(tmp_path: Path) -> None:
    folder = tmp_path / "mazes"
    for seed in (2, 1):
        write_maze(MazeSpec(4, 4, seed=seed), folder)
    (folder / "notes.md").write_text("not a maze\n", encoding="utf-8")
    (folder / "sub.yaml").mkdir()  # a folder, even with a maze's suffix, is no maze
    found = maze_set(str(folder), tmp_path / "unused")
    names = [Path(m.label).name for m in found.mazes]
    # each maze is its file: the one a trial loads and the one its reproduce command names
    assert all(m.path == m.label == m.replay for m in found.mazes)
    assert all(m.path and Path(m.path).parent == folder for m in found.mazes)
    assert names == sorted(names) and len(names) == 2 and all(n.endswith(".yaml") for n in names)
    assert found.name == str(folder)
    globbed = maze_set(str(folder / "*seed1.yaml"), tmp_path / "unused")
    assert [Path(m.label).name for m in globbed.mazes] == [names[0]]
    assert not (tmp_path / "unused").exists()  # nothing generated


def test_an_empty_folder_or_glob_is_bad_input(tmp_path: Path) -> None:
    with pytest.raises(MazebotError, match=r"--maze .*: no maze files \(.yaml, .yml, .txt\) in"):
        maze_set(str(tmp_path), tmp_path)
    with pytest.raises(MazebotError, match=r"no maze files .* matching the glob"):
        maze_set(str(tmp_path / "*.txt"), tmp_path)


def test_run_takes_one_generated_maze_and_no_more(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = "generate:4x4,braid=10,seed=3"
    assert main(["run", TREE, "--maze", spec, "--json"]) in (0, 1)
    from_spec = json.loads(capsys.readouterr().out)
    path = write_maze(single_spec(spec), tmp_path)
    assert main(["run", TREE, "--maze", str(path), "--json"]) in (0, 1)
    assert json.loads(capsys.readouterr().out) == from_spec  # the same maze, the same run
    assert main(["run", TREE, "--maze", "generate:4x4,n=2", "--json"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == (
        "mazebot: error: --maze generate:4x4,n=2: n: a run takes one maze, got n=2; "
        "give its seed= instead\n"
    )


def test_an_empty_key_is_named_as_one() -> None:
    with pytest.raises(MazebotError) as raised:
        parse_spec("generate:4x4,,n=2")
    assert str(raised.value) == "--maze generate:4x4,,n=2: an empty key"


def test_the_last_seed_is_in_range() -> None:
    last = SEEDS[1]
    assert parse_spec(f"generate:4x4,seed={last}").seed == last
    spec = parse_spec(f"generate:4x4,seed={last - 1},n=2")
    assert [one.seed for one in spec.each()] == [last - 1, last]


def test_a_generated_maze_file_is_named_after_its_spec(tmp_path: Path) -> None:
    """The names a user finds in --keep-mazes DIR: every key in them, one dot only."""
    spec = MazeSpec(16, 16, "prims", 12.5, "centre", seed=7, cell_cm=18.5)
    assert spec.file_name() == "16x16-prims-braid12p5-centre-cell18p5-seed7.yaml"
    (first,), (second,) = (
        maze_set(f"generate:4x4,braid={braid},seed=1", tmp_path).mazes for braid in (10, 20)
    )
    assert first.path != second.path  # the second does not overwrite the first
    assert first.path and second.path
    assert load_maze(first.path).walls != load_maze(second.path).walls


def test_the_keep_mazes_folder_is_made_with_its_parents(tmp_path: Path) -> None:
    folder = tmp_path / "kept" / "16x16"
    (only,) = maze_sets(["generate:4x4,n=2"], folder)
    assert [Path(m.path).parent for m in only.mazes if m.path] == [folder, folder]
    assert all(m.path and Path(m.path).is_file() for m in only.mazes)


def test_a_keep_mazes_folder_that_cannot_be_made_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    taken = tmp_path / "taken"
    taken.write_text("a file, not a folder\n", encoding="utf-8")
    argv = ["trials", TREE, "--maze", "generate:4x4", "-n", "1", "--no-progress"]
    assert main([*argv, "--keep-mazes", str(taken)]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == "" and err == f"mazebot: error: {taken}: cannot make the folder: File exists\n"


def test_a_maze_name_too_long_for_a_folder_is_the_loaders_to_report(
    capsys: pytest.CaptureFixture[str],
) -> None:
    name = "x" * 300 + ".yaml"  # too long for a file name: looking for a folder fails
    assert main(["trials", TREE, "--maze", name, "-n", "1", "--no-progress"]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert (
        out == "" and err == f"mazebot: error: {name}: cannot read maze file: File name too long\n"
    )


def test_a_shipped_maze_is_found_by_its_name_and_run_again_by_its_file(tmp_path: Path) -> None:
    """`--maze paper` is mazes/paper.yaml: the file a trial loads, its label and its replay."""
    paper = str(DEFAULT_MAZE)
    assert maze_set("paper", tmp_path) == MazeSet("paper", (MazeEntry(paper, paper, paper),))
    assert Path(paper).parts[-2:] == ("mazes", "paper.yaml")


def test_a_name_is_looked_up_among_the_shipped_mazes_only(tmp_path: Path) -> None:
    """`hill_climb` is a shipped tree, not a maze, and `nope.yaml` nothing: each is left as
    given for the maze loader to report, not taken for a tree or an empty glob."""
    for name in ("hill_climb", "nope.yaml"):
        assert maze_set(name, tmp_path) == MazeSet(name, (MazeEntry(name, name, name),))
    assert not tmp_path.exists() or not any(tmp_path.iterdir())  # nothing generated


def test_an_empty_folder_or_glob_is_named_in_its_message(tmp_path: Path) -> None:
    pattern = str(tmp_path / "*.txt")
    for argument, where in ((str(tmp_path), "in the folder"), (pattern, "matching the glob")):
        with pytest.raises(MazebotError) as raised:
            maze_set(argument, tmp_path)
        assert str(raised.value) == f"--maze {argument}: no maze files (.yaml, .yml, .txt) {where}"


def test_a_glob_set_is_named_by_its_glob(tmp_path: Path) -> None:
    path = write_maze(MazeSpec(4, 4, seed=1), tmp_path)
    pattern = str(tmp_path / "*.yaml")
    assert maze_set(pattern, tmp_path / "unused") == MazeSet(
        pattern, (MazeEntry(str(path), str(path), str(path)),)
    )


def test_a_spec_takes_the_largest_size_and_a_capital_x() -> None:
    top = SIZE[1]
    assert parse_spec(f"generate:{top}x{top}") == MazeSpec(top, top)
    assert parse_spec(f"generate:{top}X3") == MazeSpec(top, 3)
    assert parse_spec(f"generate:3x{top}") == MazeSpec(3, top)
    for size in (f"{top + 1}x3", f"3x{top + 1}"):
        with pytest.raises(MazebotError, match="columns and rows must each be 3 to 64"):
            parse_spec(f"generate:{size}")
