"""Mazes at any scale: the warnings of a maze without a solution, and robots that fit the
roads they drive in."""

from __future__ import annotations

from pathlib import Path

import pytest

from mazebot.cli import main

ROOT = Path(__file__).resolve().parents[1]
TRAINING = ROOT / "mazes" / "micromouse" / "training"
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
