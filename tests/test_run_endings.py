"""How a run ends, as the outcome tells it: what happened, who judged it, when, at which
turn, and what a failing stop at the end may not hide. The real Runner, on the mock and
on the pymunk simulator."""

from __future__ import annotations

import re
import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import pytest
from mazebot.backends.mock import MockRobot
from mazebot.backends.sim import SimRobot
from py_trees.common import Status
from test_signals import SignalThenHang

from mazebot import runner as runner_module
from mazebot.kinematics import Kinematics
from mazebot.maze import parse_maze
from mazebot.node import Leaf
from mazebot.runner import Runner
from mazebot.trace import load_trace, read_trace

OPEN = "segments:\n  - sensors: {}\n"
HOLD = "KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 1000}}"


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


@contextmanager
def restored_sigint() -> Iterator[None]:
    """Ctrl-C as Python has it by default during the test, and the suite's own after."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, before)


# -- the tree's own ending, on a backend without a referee


def test_a_tree_that_succeeds_is_an_escape_judged_by_the_tree(
    make_tree, make_mock, run_tree
) -> None:
    outcome = run_tree(make_tree(tree("Turn: {angle_deg: 90}")), make_mock(OPEN))
    assert (outcome.outcome, outcome.reason, outcome.judged_by) == (
        "escaped",
        "the tree succeeded",
        "tree",
    )
    assert outcome.turns == 1 and outcome.failed_at_turn is None and outcome.exit_code == 0


@pytest.mark.parametrize(
    ("body", "reason"),
    [
        ("SensorBelow: {sensor: front, cm: 10}", "the tree failed"),  # no message to give
        (
            "Sequence:\n  - Stop\n  - DriveUntil: {below_cm: 5, timeout_s: 1}",
            "the tree failed at DriveUntil: timed out after 1 s",
        ),
    ],
)
def test_a_tree_that_fails_says_where_when_the_node_says_why(
    make_tree, make_mock, run_tree, body, reason
) -> None:
    outcome = run_tree(make_tree(tree(body)), make_mock(OPEN))
    assert (outcome.outcome, outcome.reason, outcome.judged_by) == ("failed", reason, "tree")
    assert outcome.exit_code == 1


# -- the runner's time limit and clock


def test_the_time_limit_ends_the_run_on_the_tick_it_is_reached(
    make_tree, make_mock, run_tree
) -> None:
    outcome = run_tree(make_tree(tree(HOLD)), make_mock(OPEN), tick_s=0.25, time_limit_s=1.0)
    assert (outcome.outcome, outcome.judged_by) == ("timeout", "runner")
    assert outcome.reason == "no result after 1 s"
    assert (outcome.time_s, outcome.ticks) == (1.0, 5)  # t = 0, 0.25, 0.5, 0.75, 1.0


def test_the_default_time_limit_is_300_s(make_tree, make_mock, paper_robot) -> None:
    runner = Runner(make_tree(tree(HOLD)), make_mock(OPEN), Kinematics.of(paper_robot), tick_s=1)
    outcome = runner.run()
    assert outcome.outcome == "timeout" and outcome.reason == "no result after 300 s"
    assert (outcome.time_s, outcome.ticks) == (300.0, 301)


def test_a_runs_time_counts_from_its_start_not_from_the_backends_zero(
    make_tree, make_mock, run_tree
) -> None:
    robot: MockRobot = make_mock(OPEN)
    robot.advance(10.0)  # the EV3's clock, say, has run since the robot was made
    outcome = run_tree(make_tree(tree(HOLD)), robot, tick_s=0.25, time_limit_s=1.0)
    assert (outcome.outcome, outcome.time_s, outcome.ticks) == ("timeout", 1.0, 5)
    assert robot.now() == 11.0


# -- the referee's verdicts end a run on the simulator

CORNER = """
cell_cm: 30
goal: exit
start: {heading: north}
map: |
  o---o
  | S
  o---o
"""
"""One cell, open to the east; the robot starts facing the north wall."""


def sim(maze_text: str, paper_robot: Any) -> SimRobot:
    return SimRobot(paper_robot, parse_maze(maze_text, "corner.yaml"))


def test_the_referees_verdict_ends_the_run_at_once(make_tree, run_tree, paper_robot) -> None:
    # DriveUntil 1 cm is never reached (the wall stops the robot first): the referee
    # ends the run for the collision, long before the drive's 60 s timeout
    outcome = run_tree(make_tree(tree("DriveUntil: {below_cm: 1}")), sim(CORNER, paper_robot))
    assert (outcome.outcome, outcome.judged_by) == ("collision", "referee")
    assert outcome.time_s < 3.0
    assert outcome.failed_at_turn == 1
    assert outcome.reason.startswith(
        "failed at 1st turn: drift into a wall, then collision (blocked by a wall for"
    )
    assert (outcome.details["cause"], outcome.details["cause_detail"]) == ("drift into a wall", "")
    assert outcome.details["force_n"] > 1.0 and outcome.details["slipped_turns"] == 0


def test_an_escape_after_a_turn_failed_at_no_turn(make_tree, run_tree, paper_robot) -> None:
    body = "Sequence:\n  - Turn: {angle_deg: -90}\n  - DriveDistance: {distance_cm: 40}"
    outcome = run_tree(make_tree(tree(body)), sim(CORNER, paper_robot))
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee")
    assert outcome.turns == 1 and outcome.details["faults"] == []
    assert outcome.failed_at_turn is None  # an escape fails at no turn
    assert re.fullmatch(r"escaped after 1 turn at \d+\.\d\d s", outcome.reason)  # 1: singular


# -- a stop that fails at the end


class StopFails(MockRobot):
    """A mock whose stop command cannot be sent (the link to the motors is gone)."""

    def stop(self) -> None:
        raise ConnectionError("the stop could not be sent")


class LinkLost(StopFails):
    """... and whose clock cannot be advanced past 1 s either."""

    def advance(self, until_s: float) -> None:
        if self.now() >= 1.0:
            raise EOFError("connection to the brick lost")
        super().advance(until_s)


def test_a_stop_that_fails_after_an_error_does_not_hide_the_error(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock("segments:\n  - sensors: {front: {start_cm: 200}}\n")
    robot.__class__ = LinkLost
    with pytest.raises(EOFError, match="connection to the brick lost"):
        # the runner's stop raises, and so does the drive's own when the tree is halted
        run_tree(make_tree(tree("DriveUntil: {below_cm: 10}")), robot)


def test_a_stop_that_fails_at_the_end_of_a_run_still_gives_the_outcome(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = StopFails
    outcome = run_tree(make_tree(tree(HOLD)), robot, tick_s=0.25, time_limit_s=0.5)
    assert (outcome.outcome, outcome.time_s) == ("timeout", 0.5)  # only the runner stopped


# -- the trace: what the runner writes each tick


def test_the_trace_names_each_node_by_its_path_and_gives_the_tick(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    body = "Sequence:\n  - Stop\n  - Inverter: {name: NotClose, child: {SensorBelow: {cm: 5}}}"
    run_tree(make_tree(tree(body)), make_mock(OPEN), trace=True, tick_s=0.25)
    header, ticks, _ = read_trace(tmp_path / "trace.jsonl")
    assert header["tick_s"] == 0.25
    assert header["nodes"] == [
        ["Main/Sequence[0]/Stop", "Stop", "Stop"],
        ["Main/Sequence[1]/Inverter/SensorBelow", "SensorBelow", "SensorBelow"],
        ["Main/Sequence[1]/Inverter", "NotClose", "Inverter"],
        ["Main/Sequence", "Main", "Sequence"],
    ]
    assert ticks[0]["pose"] == [0.0, 0.0, 0.0]  # the mock knows where it is


def test_a_backend_that_knows_no_pose_writes_none(make_tree, make_mock, run_tree, tmp_path):
    robot = make_mock(OPEN)
    robot.pose = lambda: None  # as on the EV3  # type: ignore[method-assign]
    run_tree(make_tree(tree("Stop")), robot, trace=True)
    _, ticks, outcome = read_trace(tmp_path / "trace.jsonl")
    assert "pose" not in ticks[0] and outcome is not None and outcome["outcome"] == "escaped"


# -- the runner's last stop, in the trace


class FailsAfterTheStop(MockRobot):
    """A mock whose link goes after the runner's stop: the clock and tachos cannot be read."""

    gone = False

    def stop(self) -> None:
        super().stop()
        self.gone = True

    def now(self) -> float:
        if self.gone:
            raise ConnectionError("no clock")
        return super().now()

    def wheel_positions(self) -> tuple[float, float]:
        if self.gone:
            raise ConnectionError("no tachos")
        return super().wheel_positions()


def test_the_trace_ends_with_the_runners_stop(make_tree, make_mock, run_tree, tmp_path) -> None:
    robot = make_mock(OPEN)
    run_tree(make_tree(tree("DriveDistance: {distance_cm: 5}")), robot, trace=True)
    stop = load_trace(tmp_path / "trace.jsonl").stop
    assert stop is not None
    assert stop["command"] == [0.0, 0.0] and stop["t"] == pytest.approx(robot.now(), abs=1e-4)
    assert stop["wheels"] == pytest.approx(list(robot.wheel_positions()), abs=1e-4)
    assert stop["pose"] == pytest.approx(list(robot.pose()), abs=1e-4)


def test_a_stop_record_without_a_pose_where_none_is_known(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    robot = make_mock(OPEN)
    robot.pose = lambda: None  # type: ignore[method-assign]
    run_tree(make_tree(tree("Stop")), robot, trace=True)
    stop = load_trace(tmp_path / "trace.jsonl").stop
    assert stop is not None and "pose" not in stop and stop["command"] == [0.0, 0.0]


def test_a_stop_record_after_the_link_went_says_what_it_could(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = FailsAfterTheStop
    outcome = run_tree(make_tree(tree(HOLD)), robot, trace=True, tick_s=0.25, time_limit_s=0.5)
    assert outcome.outcome == "timeout"
    stop = load_trace(tmp_path / "trace.jsonl").stop
    assert stop == {"command": [0.0, 0.0]}  # no time, no wheels: they could not be read


def test_a_stop_that_failed_is_in_the_trace(make_tree, make_mock, run_tree, tmp_path) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = StopFails
    run_tree(make_tree(tree(HOLD)), robot, trace=True, tick_s=0.25, time_limit_s=0.5)
    stop = load_trace(tmp_path / "trace.jsonl").stop
    assert stop == {"t": 0.5, "failed": "ConnectionError: the stop could not be sent"}


# -- a run cut short: the tick never returned after Ctrl-C


def test_a_run_cut_short_gives_the_time_of_its_last_tick(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    robot = make_mock(OPEN)
    robot.advance(10.0)  # the backend's clock does not start at 0
    with restored_sigint():
        outcome = run_tree(one_node_tree(SignalThenHang, "at: 3, signals: 1"), robot, tick_s=0.25)
    assert outcome.outcome == "interrupted" and outcome.ticks == 2
    assert outcome.time_s == 0.5  # the third tick, at 0.5 s into the run, hung


def test_a_run_cut_short_on_its_first_tick_took_no_time(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    with restored_sigint():
        outcome = run_tree(one_node_tree(SignalThenHang, "at: 1, signals: 1"), make_mock(OPEN))
    assert (outcome.outcome, outcome.ticks, outcome.time_s) == ("interrupted", 0, 0.0)


class HangsInAdvance(MockRobot):
    """A backend that hangs, after Ctrl-C, while the runner waits for the next tick; its
    clock cannot be read after that."""

    hung = False

    def advance(self, until_s: float) -> None:
        if until_s >= 0.5 and not self.hung:
            self.hung = True
            signal.raise_signal(signal.SIGINT)
            deadline = time.monotonic() + 60.0  # the test fails, not hangs, if nothing
            while time.monotonic() < deadline:  # cuts this short
                pass
        super().advance(until_s)

    def now(self) -> float:
        if self.hung:
            raise ConnectionError("no clock")
        return super().now()


def test_a_run_cut_short_outside_the_tree_names_no_node(
    make_tree, make_mock, run_tree, monkeypatch
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    robot = make_mock(OPEN)
    robot.__class__ = HangsInAdvance
    with restored_sigint():
        outcome = run_tree(make_tree(tree(HOLD)), robot, tick_s=0.25)
    assert (outcome.outcome, outcome.judged_by) == ("interrupted", "runner")
    assert outcome.reason == "stopped by SIGINT; the tick in progress did not return, cut short"
    assert outcome.time_s == 0.0  # the clock could not be read: no time rather than an error


class HaltHangs(Leaf):
    """Drive; on its second tick send Ctrl-C (and return); when halted, hang for up to
    10 s of wall-clock time, a node of another library that never returns from a halt."""

    category = "action"
    halt_returned: bool | None = None

    def initialise(self) -> None:
        super().initialise()
        self.seen = 0

    def update(self) -> Status:
        self.ctx.drive(10.0)
        self.seen += 1
        if self.seen == 2:
            signal.raise_signal(signal.SIGINT)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            self.halt_returned = False
            busy(10.0)
            self.halt_returned = True


def test_a_halt_that_hangs_after_ctrl_c_is_cut_short_and_the_outcome_stands(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    compiled = one_node_tree(HaltHangs)
    robot = make_mock(OPEN)
    with restored_sigint():
        outcome = run_tree(compiled, robot)
    assert (outcome.outcome, outcome.reason, outcome.ticks) == (
        "interrupted",
        "stopped by SIGINT",
        2,
    )
    assert compiled.root.halt_returned is False  # the halt was cut short, not waited for
    before, last = robot.commands[-2:]
    assert before.left_deg_s > 0 and (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_a_keyboard_interrupt_that_is_not_the_runners_goes_on_up(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(OPEN)
    advance = robot.advance

    def interrupted_at_half_a_second(until_s: float) -> None:
        if until_s > 0.5:
            raise KeyboardInterrupt  # e.g. a caller's own Ctrl-C handling, in the backend
        advance(until_s)

    robot.advance = interrupted_at_half_a_second  # type: ignore[method-assign]
    with pytest.raises(KeyboardInterrupt):
        run_tree(make_tree(tree("DriveUntil: {below_cm: 10}")), robot, tick_s=0.25)
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)


class StopInterrupted(MockRobot):
    """A mock whose stop (after it stopped) raises KeyboardInterrupt, as a caller's Ctrl-C
    handler running there would."""

    def stop(self) -> None:
        super().stop()
        raise KeyboardInterrupt


def test_a_keyboard_interrupt_in_the_last_stop_goes_on_up(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(OPEN)
    robot.__class__ = StopInterrupted
    with pytest.raises(KeyboardInterrupt):
        run_tree(make_tree(tree(HOLD)), robot, tick_s=0.25, time_limit_s=0.5)


@pytest.mark.parametrize("limit", [0.0, -1.0])
def test_a_time_limit_must_be_above_zero(make_tree, make_mock, paper_robot, limit) -> None:
    with pytest.raises(ValueError, match=f"time_limit_s must be greater than 0, got {limit!r}"):
        Runner(
            make_tree(tree("Stop")), make_mock(OPEN), Kinematics.of(paper_robot), time_limit_s=limit
        )


class HangsTwice(HaltHangs):
    """HaltHangs whose second tick, after sending Ctrl-C, hangs too (for up to 10 s of
    wall-clock time): the tick and then the halt must both be cut short."""

    def update(self) -> Status:
        status = super().update()
        if self.seen == 2:
            busy(10.0)
        return status


class SetupHangs(Leaf):
    """Send Ctrl-C and hang while the tree is being set up, before the first tick."""

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        signal.raise_signal(signal.SIGINT)
        busy(10.0)

    def update(self) -> Status:
        return Status.RUNNING


def busy(seconds: float) -> None:
    """Hang, as a node of another library may; the test fails, not hangs, if nothing cuts
    this short."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        pass


def test_a_tick_and_then_a_halt_that_hang_are_both_cut_short(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    compiled = one_node_tree(HangsTwice)
    robot = make_mock(OPEN)
    with restored_sigint():
        outcome = run_tree(compiled, robot)
    assert (outcome.outcome, outcome.ticks) == ("interrupted", 1)
    assert outcome.reason.endswith("did not return, cut short in Main/HangsTwice")
    assert compiled.root.halt_returned is False  # the second alarm cut the halt short too
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_a_run_cut_short_while_setting_up_took_no_time(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    robot = make_mock(OPEN)
    robot.advance(10.0)  # the backend's clock does not start at 0
    with restored_sigint():
        outcome = run_tree(one_node_tree(SetupHangs), robot)
    assert (outcome.outcome, outcome.ticks, outcome.time_s) == ("interrupted", 0, 0.0)


class FailsThenHaltHangs(HaltHangs):
    """HaltHangs whose second tick, after sending Ctrl-C, raises an error."""

    def update(self) -> Status:
        status = super().update()
        if self.seen == 2:
            raise RuntimeError("the node broke")
        return status


def test_an_error_then_a_halt_that_hangs_after_ctrl_c_the_error_goes_on_up(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    """The halt is cut short, and the run's own error, not the runner's interrupt,
    reaches the caller: the first fault is the one to read."""
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    compiled = one_node_tree(FailsThenHaltHangs)
    robot = make_mock(OPEN)
    with restored_sigint(), pytest.raises(RuntimeError, match="the node broke"):
        run_tree(compiled, robot)
    assert compiled.root.halt_returned is False
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


class StraySignals(Leaf):
    """Drive; on the second tick send Ctrl-C; note being halted."""

    category = "action"
    halted = False

    def update(self) -> Status:
        self.ctx.drive(10.0)
        if self.status == Status.RUNNING:  # the second tick
            signal.raise_signal(signal.SIGINT)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        StraySignals.halted = new_status == Status.INVALID


def test_an_alarm_the_runner_did_not_set_does_not_cut_the_run_short(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    """After Ctrl-C the runner's alarm handler stays installed until the run is over; an
    alarm that comes when its timer is not armed (sent by someone else) is ignored."""
    StraySignals.halted = False
    compiled = one_node_tree(StraySignals)
    robot = make_mock(OPEN)
    stop = robot.stop

    def stop_then_stray_alarm() -> None:
        stop()
        signal.raise_signal(signal.SIGALRM)  # the runner's handler, its timer disarmed

    robot.stop = stop_then_stray_alarm  # type: ignore[method-assign]
    with restored_sigint():
        outcome = run_tree(compiled, robot)
    assert (outcome.outcome, outcome.reason) == ("interrupted", "stopped by SIGINT")
    assert StraySignals.halted  # the shutdown went on to halt the tree


def test_a_callers_alarm_outlives_a_run_without_signals(make_tree, make_mock, run_tree) -> None:
    """The runner touches the real-time timer only once it armed it itself."""
    signal.setitimer(signal.ITIMER_REAL, 3600.0)
    try:
        outcome = run_tree(make_tree(tree(HOLD)), make_mock(OPEN), tick_s=0.25, time_limit_s=0.5)
        assert outcome.outcome == "timeout"
        delay, _interval = signal.getitimer(signal.ITIMER_REAL)
        assert 3000.0 < delay <= 3600.0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


class SecondCtrlCInHalt(Leaf):
    """Drive; on the second tick send Ctrl-C; when halted, send the second and hang."""

    category = "action"
    halt_returned: bool | None = None

    def update(self) -> Status:
        self.ctx.drive(10.0)
        if self.status == Status.RUNNING:
            signal.raise_signal(signal.SIGINT)
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID:
            SecondCtrlCInHalt.halt_returned = False
            signal.raise_signal(signal.SIGINT)
            busy(10.0)
            SecondCtrlCInHalt.halt_returned = True


def test_a_second_ctrl_c_during_a_hanging_halt_cuts_it_short_at_once(
    one_node_tree, make_mock, run_tree, monkeypatch
) -> None:
    """Once the motors are stopped, a second Ctrl-C is obeyed at once, long before the
    grace (made 60 s here) would cut the halt short."""
    monkeypatch.setattr(runner_module, "GRACE_S", 60.0)
    SecondCtrlCInHalt.halt_returned = None
    robot = make_mock(OPEN)
    with restored_sigint():
        outcome = run_tree(one_node_tree(SecondCtrlCInHalt), robot)
    assert (outcome.outcome, outcome.reason) == ("interrupted", "stopped by SIGINT")
    assert SecondCtrlCInHalt.halt_returned is False
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
