"""Mazes at any scale: the warnings of a maze without a solution, and robots that fit the
roads they drive in."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from mazebot.cli import main
from mazebot.errors import MazebotError
from mazebot.fit import check_fit, fit_problem, fitting_cell_cm, road_width_cm, swept_diameter_cm
from mazebot.maze import load_maze
from mazebot.profile import load_profile
from mazebot.registry import Registry

ROOT = Path(__file__).resolve().parents[1]
MICROMOUSE = ROOT / "mazes" / "micromouse"
CLASSIC = sorted((MICROMOUSE / "classic").glob("*.txt"))
TRAINING = MICROMOUSE / "training"
EVERY_TEXT_MAZE = [*CLASSIC, *sorted(TRAINING.glob("*.txt"))]
PAPER_ROBOT = load_profile(ROOT / "robots" / "ev3_paper.yaml")
UK = MICROMOUSE / "classic" / "alljapan-001-1980.txt"
TOO_BIG = (
    "robots/ev3_paper.yaml needs 19.2 cm to turn in place; the roads of alljapan-001-1980.txt "
    "at 18 cm cells are 16.8 cm wide: use --cell-cm 21 or a smaller robot"
)
CLOSED = TRAINING / "minimaze.txt"  # its start is walled off from the centre
NO_PATH = f"mazebot: warning: {CLOSED}: no path from the start to the goal\n"


def test_validate_warns_of_a_maze_without_a_solution_and_passes_it(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["validate", str(CLOSED)]) == 0
    out, err = capsys.readouterr()
    assert out == f"{CLOSED}: ok (maze)\n"
    assert err == NO_PATH


def test_a_maze_with_a_solution_gives_no_warning(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(TRAINING / "test-a.txt")]) == 0
    assert capsys.readouterr().err == ""


def test_run_warns_before_it_runs(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["run", "hill_climb", "--backend", "mock", "--maze", str(CLOSED), "--cell-cm", "30"]
    main([*args, "--time-limit-s", "0.5", "--json"])
    assert capsys.readouterr().err == NO_PATH


def test_trials_warn_once_before_the_first_trial(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["trials", "hill_climb", "--backend", "mock", "--maze", str(CLOSED), "-n", "2"]
    main([*args, "--cell-cm", "30", "--time-limit-s", "0.5", "--no-progress", "--jsonl"])
    assert capsys.readouterr().err == NO_PATH


def test_the_paper_robot_sweeps_19_2_cm_and_fits_the_papers_roads() -> None:
    # a 15 x 12 cm body with the axle in its middle: corners 9.6 cm from the axle midpoint (the hypotenuse of 7.5 and 6)
    assert swept_diameter_cm(PAPER_ROBOT.body) == pytest.approx(19.21, abs=0.01)
    for name in ("paper.yaml", "dead_end.yaml"):
        maze = load_maze(ROOT / "mazes" / name)
        assert road_width_cm(maze) == 28.5
        assert fit_problem(PAPER_ROBOT, maze) is None


@pytest.mark.parametrize("path", EVERY_TEXT_MAZE, ids=lambda p: p.stem)
def test_every_contest_file_loads_at_its_contest_cell_and_fits_the_paper_robot_at_30_cm(
    path: Path,
) -> None:
    assert load_maze(path).cell_cm == 18.0
    check_fit(PAPER_ROBOT, load_maze(path, 30.0))
    assert fit_problem(PAPER_ROBOT, load_maze(path)) is not None


def test_at_18_cm_the_paper_robot_is_too_big(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(ROOT)
    with pytest.raises(MazebotError) as caught:
        check_fit(PAPER_ROBOT, load_maze(UK))
    assert str(caught.value) == TOO_BIG


def test_the_suggested_cell_is_the_smallest_whole_cm_that_fits() -> None:
    assert fitting_cell_cm(PAPER_ROBOT.body, 1.2) == 21  # 19.2 + 1.2 = 20.4 cm
    assert fit_problem(PAPER_ROBOT, load_maze(UK, 21.0)) is None
    assert fit_problem(PAPER_ROBOT, load_maze(UK, 20.0)) is not None
    exact = replace(PAPER_ROBOT, body=replace(PAPER_ROBOT.body, length_cm=16.0, front_cm=8.0))
    assert swept_diameter_cm(exact.body) == 20.0
    assert fitting_cell_cm(exact.body, 1.0) == 21  # a road exactly as wide as needed fits


def test_an_axle_off_the_middle_sweeps_from_the_farther_end() -> None:
    body = replace(PAPER_ROBOT.body, length_cm=15.0, front_cm=3.0)  # 12 cm behind the axle
    assert swept_diameter_cm(body) == pytest.approx(2 * (12**2 + 6**2) ** 0.5)


@pytest.fixture
def nothing_moves(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fails a test that gets as far as a backend or a trial."""

    def backend(self: Registry, name: str) -> Any:
        raise AssertionError(f"backend {name!r} reached")

    monkeypatch.setattr(Registry, "backend", backend)
    monkeypatch.setattr("mazebot.trials._run_trial", lambda *a: pytest.fail("a trial ran"))
    monkeypatch.chdir(ROOT)


@pytest.mark.parametrize(
    "command",
    [
        ["run", "hill_climb", "--maze", str(UK.relative_to(ROOT))],
        ["trials", "hill_climb", "-n", "2", "--no-progress", "--maze", str(UK.relative_to(ROOT))],
        ["validate", "--robot", "robots/ev3_paper.yaml", str(UK.relative_to(ROOT))],
    ],
    ids=["run", "trials", "validate"],
)
def test_a_robot_too_big_for_the_roads_is_bad_input_before_anything_moves(
    command: list[str], capsys: pytest.CaptureFixture[str], nothing_moves: None
) -> None:
    if command[0] != "validate":
        command = [*command, "--robot", "robots/ev3_paper.yaml"]
    assert main(command) == 2
    out, err = capsys.readouterr()
    assert err == f"mazebot: error: {TOO_BIG}\n" and out == ""


def test_validate_at_30_cm_fits_the_paper_robot_in_every_contest_file(
    capsys: pytest.CaptureFixture[str],
) -> None:
    files = [str(path) for path in EVERY_TEXT_MAZE]
    assert main(["validate", "--robot", "robots/ev3_paper.yaml", "--cell-cm", "30", *files]) == 0
    assert capsys.readouterr().out.count("ok (maze)") == len(files)


def test_validate_without_robot_checks_the_maze_alone(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", str(UK)]) == 0


MICROMOUSE_ROBOT = ROOT / "robots" / "micromouse.yaml"


def test_the_micromouse_robot_is_a_valid_shipped_robot(capsys: pytest.CaptureFixture[str]) -> None:
    from mazebot.shipped import find

    assert main(["validate", str(MICROMOUSE_ROBOT)]) == 0
    assert find("micromouse", "robots").resolve() == MICROMOUSE_ROBOT
    profile = load_profile(MICROMOUSE_ROBOT)
    assert profile.sensor_names == ("front", "left", "right")
    every_number_explained = [
        line
        for line in MICROMOUSE_ROBOT.read_text().splitlines()
        if ":" in line and line.split(":")[-1].strip()[:1].isdigit() and "#" not in line
    ]
    assert every_number_explained == []


@pytest.mark.parametrize("path", CLASSIC, ids=lambda p: p.stem)
def test_the_micromouse_robot_fits_every_classic_maze_at_18_cm(path: Path) -> None:
    maze = load_maze(path)
    assert maze.cell_cm == 18.0
    check_fit(load_profile(MICROMOUSE_ROBOT), maze)


def test_the_micromouse_robot_runs_hill_climb_in_a_classic_maze_to_a_verdict(
    capsys: pytest.CaptureFixture[str],
) -> None:
    maze = str(CLASSIC[0])
    args = ["run", "hill_climb", "--robot", str(MICROMOUSE_ROBOT), "--maze", maze, "--json"]
    code = main([*args, "--time-limit-s", "60"])
    outcome = json.loads(capsys.readouterr().out)
    assert code == (0 if outcome["outcome"] == "reached_goal" else 1)
    assert outcome["judged_by"] in ("referee", "runner") and outcome["reason"]
