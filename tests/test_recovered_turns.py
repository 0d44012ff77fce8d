"""Faults a robot recovers from: an incomplete turn it completed before driving on is not
its failure's cause; the first fault it did not recover from is."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.sim import Referee, SimRobot
from mazebot.backends.sim.referee import INCOMPLETE_TURN, SENSOR_MISREAD, Rules
from mazebot.backends.sim.turns import TurnWatch
from test_causes import HalfWheels, turn_wheels
from test_referee_verdicts import box

from mazebot.maze import Pose
from mazebot.profile import RobotProfile
from mazebot.robot import Verdict
from mazebot.session import run
from mazebot.settings import RunSettings

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = Verdict("timeout", "no result after 9 s")


def short_turn(w: TurnWatch, start_deg: float, wheels_deg: float, body_deg: float) -> None:
    """One turn episode from the body at `start_deg`: the wheels turn `wheels_deg` (from
    tachos at zero), the body `body_deg`; it must come out incomplete."""
    w.command(True, False, math.radians(start_deg), (0, 0))
    tachos = (round(-wheels_deg), round(wheels_deg))
    assert w.command(False, False, math.radians(start_deg + body_deg), tachos) is not None


def watch() -> TurnWatch:
    return TurnWatch(HalfWheels(), Rules())  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("wheels", "body_at_drive", "recovered"),
    [
        (90, 90, True),  # completed
        (90, 80, True),  # within the tolerance, as a turn is judged
        (90, 79.9, False),
        (90, 100.1, False),  # completed too far
        (-90, -80, True),  # right turns alike
        (-90, -79.9, False),
        (180, 180, True),
    ],
)
def test_a_short_turn_is_made_good_when_the_body_has_turned_as_meant_at_the_next_drive(
    wheels: int, body_at_drive: float, recovered: bool
) -> None:
    w = watch()
    short_turn(w, 30.0, wheels, wheels / 4)
    assert w.drive(math.radians(30.0 + body_at_drive)) is recovered
    assert w.drive(math.radians(30.0 + body_at_drive)) is None  # judged once


def test_a_drive_without_a_short_turn_before_it_judges_nothing() -> None:
    w = watch()
    assert w.drive(0.0) is None
    w.command(True, False, 0.0, (0, 0))
    assert w.command(False, False, math.radians(90.0), (-90, 90)) is None  # a full turn
    assert w.drive(math.radians(90.0)) is None


def test_short_turns_one_after_another_are_judged_by_the_first() -> None:
    """A completion that falls short is a short turn too; what counts is whether the body
    turned as the first one meant to, from where that one began."""
    w = watch()
    short_turn(w, 0.0, 90, 20)
    short_turn(w, 20.0, 70, 10)  # the completion slipped as well
    assert w.drive(math.radians(30.0)) is False
    short_turn(w, 0.0, 90, 20)
    short_turn(w, 20.0, 70, 10)
    assert w.drive(math.radians(88.0)) is True  # a third completion made both good


def test_settling_judges_each_fault_of_the_kind_once() -> None:
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    referee.fault(INCOMPLETE_TURN, 0.05, 60.0, 60.0, "first")
    referee.fault(SENSOR_MISREAD, 0.10, 60.0, 60.0, "misread")
    referee.settle(INCOMPLETE_TURN, True)
    referee.fault(INCOMPLETE_TURN, 0.15, 60.0, 60.0, "second")
    referee.settle(INCOMPLETE_TURN, False)
    assert [f.get("recovered") for f in referee.faults] == [True, None, False]


def ending(faults: list[tuple[str, bool | None]]) -> Verdict:
    """A timeout after these faults, each settled (True, False) or not (None)."""
    referee = Referee(box(4, 4), (60.0, 60.0, 0.0))
    for i, (kind, recovered) in enumerate(faults):
        referee.fault(kind, 0.05 * (i + 1), 60.0, 60.0, f"fault {i}")
        if recovered is not None:
            referee.faults[-1]["recovered"] = recovered
    return referee.judge_ending(TIMEOUT, 9.0, (60.0, 60.0, 0.0))


@pytest.mark.parametrize(
    ("faults", "cause"),
    [
        ([(INCOMPLETE_TURN, True), (SENSOR_MISREAD, None)], "sensor misread (fault 1)"),
        ([(INCOMPLETE_TURN, True), (INCOMPLETE_TURN, False)], "incomplete turn (fault 1)"),
        ([(INCOMPLETE_TURN, None), (SENSOR_MISREAD, None)], "incomplete turn (fault 0)"),
        ([(INCOMPLETE_TURN, False), (INCOMPLETE_TURN, True)], "incomplete turn (fault 0)"),
    ],
)
def test_the_cause_is_the_first_fault_not_recovered_from(
    faults: list[tuple[str, bool | None]], cause: str
) -> None:
    verdict = ending(faults)
    assert (
        verdict.reason
        == f"failed at 1st turn: {cause}, then timeout (no result after 9 s) at 9.00 s"
    )


def test_a_failure_whose_faults_were_all_recovered_from_is_its_outcomes() -> None:
    verdict = ending([(INCOMPLETE_TURN, True), (INCOMPLETE_TURN, True)])
    assert verdict.reason == "failed at 1st turn: timeout (no result after 9 s) at 9.00 s"
    assert verdict.details["cause"] == "timeout"


def open_field(profile: RobotProfile, slips: bool) -> SimRobot:
    """A robot in the middle of a large empty box, its turns slipping or not."""
    model = replace(profile.motor_model, turn_slip_probability=1.0 if slips else 0.0)
    maze = replace(box(10, 10), start=Pose(150, 150, 0))
    return SimRobot(replace(profile, motor_model=model), maze)


def turn_body(robot: SimRobot, degrees: float) -> None:
    """Turn in place left until the body has turned `degrees` from east, then stop."""
    robot.set_wheel_speeds(-200, 200)
    while math.degrees(robot.body.body.angle) < degrees:
        robot.advance(robot.now() + 0.01)
    robot.stop()


@pytest.mark.parametrize(("completed", "recovered"), [(True, True), (False, False)])
def test_the_simulator_settles_a_slipped_turn_at_the_next_drive(
    paper_robot: RobotProfile, completed: bool, recovered: bool
) -> None:
    robot = open_field(paper_robot, slips=True)
    turn_wheels(robot, 90.0, paper_robot)
    [fault] = robot.referee.faults
    assert fault["slipped"] is True and "recovered" not in fault
    robot.drive.model = replace(robot.drive.model, turn_slip_probability=0.0)  # grips again
    if completed:
        turn_body(robot, 90.0)
    robot.stop()
    assert "recovered" not in fault  # a stop is not a drive
    robot.set_wheel_speeds(200, 200)
    assert fault["recovered"] is recovered


def test_a_flood_fill_run_is_failed_at_the_slip_it_did_not_complete() -> None:
    """Seed 3 on a contest maze: flood fill completes its first slipped turns, then at the
    10th route turn one slips where no wall is near to check it, and the run fails later."""
    maze = ROOT / "mazes" / "micromouse" / "classic" / "alljapan-001-1980.txt"
    settings = RunSettings(
        tree=str(ROOT / "trees" / "flood_fill.yaml"),
        maze=str(maze),
        cell_cm=30.0,
        preset="paper",
        seed=3,
        overrides={"check_turns": True},
        time_limit_s=3000.0,
    )
    outcome = run(settings)
    faults: list[dict[str, Any]] = outcome.details["faults"]
    first_left = next(f for f in faults if not f["recovered"])
    assert faults[0]["recovered"] is True and first_left is not faults[0]
    assert outcome.failed_at_turn == first_left["route_turn"] == 10
    assert outcome.reason.startswith("failed at 10th turn: incomplete turn (turned 22° of 90°")
