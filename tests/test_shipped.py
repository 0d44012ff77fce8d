"""Shipped example files: found by name from anywhere, copied out without losing edits."""

from __future__ import annotations

from pathlib import Path

import pytest

from mazebot.cli import main
from mazebot.shipped import DEFAULT_MAZE, DEFAULT_ROBOT, DEFAULT_SCENARIO, copy_examples, find

ROOT = Path(__file__).resolve().parents[1]


def test_the_defaults_are_the_papers_files() -> None:
    assert DEFAULT_ROBOT == ROOT / "robots" / "ev3_paper.yaml"
    assert DEFAULT_MAZE == ROOT / "mazes" / "paper.yaml"
    assert DEFAULT_SCENARIO == ROOT / "scenarios" / "paper.yaml"


@pytest.mark.parametrize(
    ("name", "kinds", "expected"),
    [
        ("hill_climb", ("trees",), "trees/hill_climb.yaml"),
        ("hill_climb.yaml", ("trees",), "trees/hill_climb.yaml"),
        ("trees/hill_climb.yaml", ("trees",), "trees/hill_climb.yaml"),
        ("paper", ("mazes",), "mazes/paper.yaml"),
        ("paper", ("scenarios",), "scenarios/paper.yaml"),
        ("micromouse/classic/alljapan-001-1980.txt", ("mazes",), None),
        ("ev3_paper", (), "robots/ev3_paper.yaml"),
    ],
)
def test_a_shipped_file_is_found_by_its_name_from_any_directory(
    name: str,
    kinds: tuple[str, ...],
    expected: str | None,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    want = ROOT / (expected or f"mazes/{name}")
    assert find(name, *kinds) == want


def test_a_file_that_exists_wins_over_a_shipped_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "hill_climb").write_text("mine")
    assert find("hill_climb", "trees") == Path("hill_climb")


def test_a_missing_file_is_left_for_its_loader_to_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert find("hill_clim", "trees") == Path("hill_clim")
    assert find(tmp_path / "nope.yaml", "trees") == tmp_path / "nope.yaml"


def test_examples_copies_every_kind_and_keeps_what_is_there(tmp_path: Path) -> None:
    (tmp_path / "trees").mkdir()
    mine = tmp_path / "trees" / "hill_climb.yaml"
    mine.write_text("my edit")
    copied, kept = copy_examples(tmp_path)
    assert kept == [mine] and mine.read_text() == "my edit"
    names = {p.relative_to(tmp_path).as_posix() for p in copied}
    for kind in ("trees", "mazes", "robots", "scenarios"):
        shipped = {p.relative_to(ROOT).as_posix() for p in (ROOT / kind).rglob("*") if p.is_file()}
        assert shipped - {"trees/hill_climb.yaml"} <= names
    assert "mazes/micromouse/classic/alljapan-001-1980.txt" in names


def test_the_examples_command_says_what_it_copied(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["examples", str(tmp_path / "ex")]) == 0
    assert f"into {tmp_path / 'ex'}" in capsys.readouterr().out
    assert main(["examples", str(tmp_path / "ex")]) == 0
    assert "copied 0 example files" in capsys.readouterr().out


def test_examples_into_a_file_is_bad_input(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file").write_text("")
    assert main(["examples", str(tmp_path / "file")]) == 2
    assert "cannot copy the examples" in capsys.readouterr().err
