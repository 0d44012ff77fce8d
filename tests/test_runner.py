"""The runner: fixed-rate ticks of backend time, every ending stops the motors first,
traces, and the outcome."""

from __future__ import annotations

import errno
import json
import os
import signal
from pathlib import Path

import pytest
from mazebot.backends.mock import MockRobot
from py_trees.common import Status

from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.runner import Runner
from mazebot.trace import TraceWriter, load_trace, read_trace

ROOT = Path(__file__).resolve().parent.parent
HILL_CLIMB = ROOT / "trees" / "hill_climb.yaml"
CORRIDOR = "segments:\n  - sensors: {front: {start_cm: 200}, left: 12, right: 12}\n"


class Recording(MockRobot):
    """A mock that notes, at each stop, whether an action of the tree was still running."""

    tree_nodes: list = []
    hooks: dict = {}

    def stop(self) -> None:
        running = [n.name for n in self.tree_nodes if n.status == Status.RUNNING and not n.children]
        self.stops = [*getattr(self, "stops", []), running]
        super().stop()

    def advance(self, until_s: float) -> None:
        hook = self.hooks.get("advance")
        if hook:
            hook(self, until_s)
        super().advance(until_s)


@pytest.fixture
def recording(paper_robot, make_mock):
    def make(scenario: str = CORRIDOR, **hooks) -> Recording:
        robot = make_mock(scenario)
        robot.__class__ = Recording
        robot.hooks = hooks
        return robot

    return make


def motors_stopped_first(robot: Recording) -> bool:
    """The runner's own stop came while the action was still running, and it was the last word."""
    last = robot.commands[-1]
    return (last.left_deg_s, last.right_deg_s) == (0.0, 0.0) and any(robot.stops)


def test_ticks_at_a_fixed_rate_of_backend_time(make_tree, recording, run_tree) -> None:
    robot = recording()
    tree = make_tree(HILL_CLIMB)
    outcome = run_tree(tree, robot, tick_s=0.1, time_limit_s=3.0)
    assert outcome.outcome == "timeout"
    assert outcome.ticks == 31  # t = 0.0, 0.1, ... 3.0
    assert outcome.time_s == pytest.approx(3.0)


def test_time_limit_stops_the_motors_first(make_tree, recording, run_tree) -> None:
    robot = recording()
    tree = make_tree(HILL_CLIMB)
    robot.tree_nodes = list(tree.root.iterate())
    outcome = run_tree(tree, robot, time_limit_s=2.0)
    assert outcome.outcome == "timeout" and outcome.judged_by == "runner"
    assert outcome.distance_cm == pytest.approx(30.0, abs=0.8)  # 2 s at 15 cm/s
    assert robot.stops[0] == ["DriveUntil"]  # stopped while the drive was still running
    assert motors_stopped_first(robot)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_ctrl_c_and_sigterm_end_the_run_with_the_motors_stopped(
    make_tree, recording, run_tree, signum
) -> None:
    def interrupt(robot: MockRobot, until_s: float) -> None:
        if robot.now() >= 1.0 and not getattr(robot, "sent", False):
            robot.sent = True  # type: ignore[attr-defined]
            os.kill(os.getpid(), signum)

    robot = recording(advance=interrupt)
    tree = make_tree(HILL_CLIMB)
    robot.tree_nodes = list(tree.root.iterate())
    outcome = run_tree(tree, robot)
    assert outcome.outcome == "interrupted"
    assert signal.Signals(signum).name in outcome.reason
    assert outcome.time_s == pytest.approx(1.05, abs=0.06)
    assert robot.stops[0] == ["DriveUntil"]
    assert motors_stopped_first(robot)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers restored


def test_an_exception_in_the_backend_stops_the_motors_then_propagates(
    make_tree, recording, run_tree
) -> None:
    def lose_connection(robot: MockRobot, until_s: float) -> None:
        if robot.now() >= 1.0:
            raise EOFError("connection to the brick lost")

    robot = recording(advance=lose_connection)
    tree = make_tree(HILL_CLIMB)
    robot.tree_nodes = list(tree.root.iterate())
    with pytest.raises(EOFError):
        run_tree(tree, robot)
    assert robot.stops[0] == ["DriveUntil"]
    assert motors_stopped_first(robot)


def test_a_bad_sensor_value_is_a_clear_error_and_the_motors_stop(
    make_tree, recording, run_tree
) -> None:
    robot = recording()
    readings = iter([50.0, 40.0, float("nan")])
    robot.distance_cm = lambda sensor: next(readings, 30.0)  # type: ignore[method-assign]
    tree = make_tree(HILL_CLIMB)
    robot.tree_nodes = list(tree.root.iterate())
    with pytest.raises(MazebotError, match=r"sensor '\w+' gave nan cm"):
        run_tree(tree, robot)
    assert motors_stopped_first(robot)


def test_the_tree_failing_ends_the_run_and_says_where(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(CORRIDOR)
    tree = make_tree("trees:\n  Main:\n    DriveUntil: {below_cm: 10, timeout_s: 2}\n")
    outcome = run_tree(tree, robot)
    assert (outcome.outcome, outcome.judged_by) == ("failed", "tree")
    assert "timed out after 2 s" in outcome.reason
    assert outcome.exit_code == 1


def test_the_trace_has_a_header_a_line_a_tick_and_the_outcome(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    robot = make_mock(CORRIDOR)
    tree = make_tree(HILL_CLIMB)
    outcome = run_tree(tree, robot, trace=True, time_limit_s=1.0)
    header, ticks, final = read_trace(tmp_path / "trace.jsonl")
    assert len(ticks) == outcome.ticks == 21
    assert [n[2] for n in header["nodes"]].count("Turn") == 2
    assert final == json.loads(outcome.to_json())
    first, last = ticks[0], ticks[-1]
    assert first["t"] == 0.0 and last["t"] == pytest.approx(1.0)
    assert set(first["readings"]) == {"front", "left", "right"}
    assert first["readings"]["front"] == 200.0
    assert last["readings"]["front"] == pytest.approx(185.0, abs=0.8)  # 1 s at 15 cm/s
    assert all(len(t["status"]) == len(header["nodes"]) for t in ticks)
    drive = [n[2] for n in header["nodes"]].index("DriveUntil")
    assert all(t["status"][drive] == "R" for t in ticks)
    assert last["command"][0] == last["command"][1] > 0
    assert last["active"] == "DriveUntil"


def test_the_trace_ends_with_the_runners_stop_then_the_outcome(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    """The last tick still drives (the time limit came first); the stop record after it
    shows the motors stopped, where the wheels were, and the time."""
    robot = make_mock(CORRIDOR)
    run_tree(make_tree(HILL_CLIMB), robot, trace=True, time_limit_s=1.0)
    lines = (tmp_path / "trace.jsonl").read_text().splitlines()
    assert [next(iter(json.loads(line))) for line in lines[-2:]] == ["stop", "outcome"]
    trace = load_trace(tmp_path / "trace.jsonl")
    assert trace.ticks[-1]["command"][0] > 0
    assert trace.stop is not None
    assert trace.stop["command"] == [0, 0]
    assert trace.stop["t"] == pytest.approx(1.0)
    assert trace.stop["wheels"] == pytest.approx(list(robot.wheel_positions()), abs=1e-3)
    assert trace.stop["wheels"] == pytest.approx(trace.ticks[-1]["wheels"], abs=1e-3)  # stayed
    last = robot.commands[-1]
    assert (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)  # the stop the record tells of
    assert read_trace(tmp_path / "trace.jsonl")[1] == trace.ticks  # ticks only, as before


def test_a_run_cut_short_by_an_error_still_traces_the_stop(
    make_tree, recording, run_tree, tmp_path
) -> None:
    def lose_connection(robot: MockRobot, until_s: float) -> None:
        if robot.now() >= 1.0:
            raise EOFError("connection to the brick lost")

    with pytest.raises(EOFError):
        run_tree(make_tree(HILL_CLIMB), recording(advance=lose_connection), trace=True)
    trace = load_trace(tmp_path / "trace.jsonl")
    assert trace.stop is not None and trace.stop["command"] == [0, 0]
    assert trace.outcome is None  # no outcome: the run has none


def test_a_stop_that_fails_is_in_the_trace(make_tree, recording, run_tree, tmp_path) -> None:
    robot = recording()

    def stop_fails() -> None:
        raise EOFError("connection to the brick lost")

    robot.stop = stop_fails  # type: ignore[method-assign]
    outcome = run_tree(make_tree(HILL_CLIMB), robot, trace=True, time_limit_s=0.5)
    assert outcome.outcome == "timeout"
    stop = load_trace(tmp_path / "trace.jsonl").stop
    assert stop is not None and "command" not in stop  # no claim that the motors stopped
    assert stop["failed"] == "EOFError: connection to the brick lost"


def test_a_trace_that_cannot_be_written_does_not_end_the_run(
    make_tree, recording, run_tree, tmp_path, monkeypatch
) -> None:
    """A full disk: the writer keeps the first error and writes no more."""
    writes: list[str] = []

    class FullDisk:
        def write(self, text: str) -> int:
            writes.append(text)
            if len(writes) > 3:
                raise OSError(errno.ENOSPC, "No space left on device")
            return len(text)

        def close(self) -> None:
            raise OSError(errno.ENOSPC, "No space left on device")

    writer = TraceWriter(tmp_path / "full.jsonl")
    writer.file.close()
    writer.file = FullDisk()  # type: ignore[assignment]
    robot = recording()
    tree = make_tree(HILL_CLIMB)
    robot.tree_nodes = list(tree.root.iterate())
    runner = Runner(tree, robot, Kinematics.of(robot.profile), time_limit_s=1.0, trace=writer)
    outcome = runner.run()
    writer.close()
    assert outcome.outcome == "timeout" and outcome.ticks == 21  # the run went on to its end
    assert len(writes) == 4  # nothing more after the failed write
    assert (
        writer.error
        == f"{tmp_path / 'full.jsonl'}: cannot write the trace: No space left on device"
    )
    assert motors_stopped_first(robot)


def test_the_runner_refuses_a_tick_that_would_hang_it(make_tree, make_mock) -> None:
    robot = make_mock(CORRIDOR)
    tree = make_tree(HILL_CLIMB)
    for tick_s in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="tick_s must be a finite number greater than 0"):
            Runner(tree, robot, Kinematics.of(robot.profile), tick_s=tick_s)
    with pytest.raises(ValueError, match="time_limit_s must be greater than 0"):
        Runner(tree, robot, Kinematics.of(robot.profile), time_limit_s=float("nan"))


def test_the_same_run_writes_the_same_trace(make_tree, make_mock, run_tree, tmp_path) -> None:
    traces = []
    for _ in range(2):
        run_tree(make_tree(HILL_CLIMB), make_mock(CORRIDOR), trace=True, time_limit_s=2.0)
        traces.append((tmp_path / "trace.jsonl").read_bytes())
    assert traces[0] == traces[1]


def test_an_entry_whose_writer_was_skipped_is_a_clear_error(make_tree, recording, run_tree) -> None:
    tree = make_tree(
        """
trees:
  Main:
    Sequence:
      - Fallback:
          - SensorBelow: {sensor: front, cm: 1000}
          - ReadSensor: {sensor: left, value: {side_cm}}
      - DriveUntil: {below_cm: {side_cm}}
"""
    )
    robot = recording()
    robot.tree_nodes = list(tree.root.iterate())
    with pytest.raises(MazebotError, match="blackboard entry 'side_cm' has no value yet"):
        run_tree(tree, robot)
    assert robot.stops  # the runner stopped the motors on the way out
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)


def test_a_count_below_minus_one_is_rejected(make_tree) -> None:
    with pytest.raises(MazebotError, match="port 'num_cycles': expected at least -1, got -3"):
        make_tree("trees:\n  Main:\n    Repeat: {num_cycles: -3, child: Stop}\n")


def test_a_compiled_tree_runs_again_from_a_clean_state(make_tree, make_mock, run_tree) -> None:
    tree = make_tree(HILL_CLIMB)
    late = "segments:\n  - sensors: {front: 200, left: 12, right: 12}\n    ends_after_s: 20\n"
    run_tree(tree, make_mock(late + "  - sensors: {}\n"))
    again = run_tree(tree, make_mock("segments:\n  - sensors: {}\n"))
    fresh = run_tree(make_tree(HILL_CLIMB), make_mock("segments:\n  - sensors: {}\n"))
    assert again == fresh  # nothing of the first run (e.g. OutOfMaze's open time) carries over
    assert again.time_s < 2.0
