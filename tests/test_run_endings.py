"""How a run ends, as the outcome tells it: what happened, who judged it, when, at which
turn, and what a failing stop at the end may not hide. The real Runner, on the mock and
on the pymunk simulator."""

from __future__ import annotations

from typing import Any

import pytest
from mazebot.backends.mock import MockRobot
from mazebot.backends.sim import SimRobot

from mazebot.kinematics import Kinematics
from mazebot.maze import parse_maze
from mazebot.runner import Runner
from mazebot.trace import read_trace

OPEN = "segments:\n  - sensors: {}\n"
HOLD = "KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 1000}}"


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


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
    assert outcome.reason.startswith("failed at 1st turn: collision (blocked by a wall for")
    assert outcome.details["force_n"] > 1.0 and outcome.details["slipped_turns"] == 0


def test_an_escape_after_a_turn_failed_at_no_turn(make_tree, run_tree, paper_robot) -> None:
    body = "Sequence:\n  - Turn: {angle_deg: -90}\n  - DriveDistance: {distance_cm: 40}"
    outcome = run_tree(make_tree(tree(body)), sim(CORNER, paper_robot))
    assert (outcome.outcome, outcome.judged_by) == ("escaped", "referee")
    assert outcome.turns == 1 and outcome.details["turns_by_heading"] == 1
    assert outcome.failed_at_turn is None  # an escape fails at no turn
    assert outcome.reason.startswith("escaped after 1 turns at ")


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
