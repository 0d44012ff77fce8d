"""Files a run writes (--trace, --plot, --gif) that cannot be written: one clear line each,
the motors stopped, the outcome printed all the same, and exit 3 (a fault)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from mazebot.cli import EXIT_FAULT, main
from mazebot.registry import Registry

FULL = Path("/dev/full")
RUN = ["run", "hill_climb", "--backend", "mock"]
needs_dev_full = pytest.mark.skipif(not FULL.exists(), reason="needs /dev/full (Linux)")


@pytest.fixture
def robots(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """The robots the backends made, to see how their runs ended."""
    made: list[Any] = []
    backend = Registry.backend

    def recording(self: Registry, name: str) -> Any:
        factory = backend(self, name)

        def make(options: Any) -> Any:
            made.append(factory(options))
            return made[-1]

        return make

    monkeypatch.setattr(Registry, "backend", recording)
    return made


def motors_stopped(robot: Any) -> bool:
    last = robot.commands[-1]
    return (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)


@needs_dev_full
def test_a_trace_on_a_full_disk_is_one_error_and_the_outcome_still_printed(
    capsys: pytest.CaptureFixture[str], robots: list[Any]
) -> None:
    assert main([*RUN, "--trace", str(FULL), "--json"]) == EXIT_FAULT
    out, err = capsys.readouterr()
    assert json.loads(out)["outcome"] == "escaped"
    assert err == f"mazebot: error: {FULL}: cannot write the trace: No space left on device\n"
    assert motors_stopped(robots[0])


@needs_dev_full
def test_the_table_is_printed_too(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*RUN, "--trace", str(FULL)]) == EXIT_FAULT
    out, err = capsys.readouterr()
    assert "escaped" in out and "turns" in out
    assert err.count("\n") == 1 and "cannot write the trace" in err


@needs_dev_full
def test_pictures_of_an_incomplete_trace_are_not_drawn(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plot, gif = tmp_path / "run.png", tmp_path / "run.gif"
    args = [*RUN, "--trace", str(FULL), "--plot", str(plot), "--gif", str(gif), "--json"]
    assert main(args) == EXIT_FAULT
    out, err = capsys.readouterr()
    assert json.loads(out)["outcome"] == "escaped"
    assert err.splitlines() == [
        f"mazebot: error: {FULL}: cannot write the trace: No space left on device",
        f"mazebot: error: {plot}: not drawn: the trace {FULL} is incomplete",
        f"mazebot: error: {gif}: not drawn: the trace {FULL} is incomplete",
    ]
    assert not plot.exists() and not gif.exists()


def test_pictures_that_cannot_be_written_are_errors_after_the_outcome(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], robots: list[Any]
) -> None:
    plot, gif = tmp_path / "no" / "run.png", tmp_path / "no" / "run.gif"
    assert main([*RUN, "--plot", str(plot), "--gif", str(gif), "--json"]) == EXIT_FAULT
    out, err = capsys.readouterr()
    assert json.loads(out)["outcome"] == "escaped"
    assert err.splitlines() == [
        f"mazebot: error: {plot}: cannot write the plot: No such file or directory",
        f"mazebot: error: {gif}: cannot write the animation: No such file or directory",
    ]
    assert motors_stopped(robots[0])


def test_a_picture_that_fails_does_not_keep_the_other_from_being_drawn(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    plot, gif = tmp_path / "run.xyz", tmp_path / "run.gif"
    assert main([*RUN, "--plot", str(plot), "--gif", str(gif)]) == EXIT_FAULT
    err = capsys.readouterr().err
    assert err.startswith(f"mazebot: error: {plot}: unknown picture type '.xyz'")
    assert err.count("\n") == 1
    assert gif.stat().st_size > 0


def test_a_trace_that_cannot_be_opened_is_bad_input_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], robots: list[Any]
) -> None:
    trace = tmp_path / "no" / "run.jsonl"
    assert main([*RUN, "--trace", str(trace)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err == f"mazebot: error: {trace}: cannot write the trace: No such file or directory\n"
    assert robots == []  # nothing moved


@needs_dev_full
def test_from_the_command_line() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mazebot", *RUN, "--trace", str(FULL), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert result.returncode == EXIT_FAULT
    assert json.loads(result.stdout)["outcome"] == "escaped"
    assert (
        result.stderr
        == f"mazebot: error: {FULL}: cannot write the trace: No space left on device\n"
    )
