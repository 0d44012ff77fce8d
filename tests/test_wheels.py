"""Wheels that behave like wheels: they roll along the heading and grip across it.

A robot pushing into a wall pivots or stalls rather than sliding sideways; in the open it
follows its wheels exactly, as the kinematics say."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import pytest
from mazebot.backends.sim import SimRobot

from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.maze import parse_maze
from mazebot.profile import RobotProfile

BOX = """\
cell_cm: 30
goal: cells
start: {{x_cm: 45, y_cm: 20, heading: {heading}}}
map: |
  o---o---o---o
  |         G |
  o   o   o   o
  |           |
  o   o   o   o
  |           |
  o---o---o---o
"""
"""A 90 x 90 cm box; the start is 20 cm from the south wall."""

NARROW = """\
cell_cm: 16
goal: cells
start: {heading: east}
map: |
  o---o---o---o
  |     S   G |
  o---o---o---o
"""
"""A corridor 14.5 cm wide between the walls' faces: the 15 x 12 cm robot cannot turn."""


def box(profile: RobotProfile, heading_deg: float) -> SimRobot:
    return SimRobot(profile, parse_maze(BOX.format(heading=heading_deg), "box.yaml"))


def sideways_cm(robot: SimRobot, seconds: float) -> float:
    """Run for `seconds`; the body's sideways travel in its own frame, step by step."""
    total = 0.0
    x0, y0, h0 = robot.pose()
    end = robot.now() + seconds
    while robot.now() < end:
        robot.advance(robot.now() + robot.dt)
        x, y, h = robot.pose()
        mid = math.radians(h0 + ((h - h0 + 180.0) % 360.0 - 180.0) / 2.0)
        total += abs(-(x - x0) * math.sin(mid) + (y - y0) * math.cos(mid))
        x0, y0, h0 = x, y, h
    return total


@pytest.mark.parametrize("heading", [-30.0, -150.0, -60.0])
def test_a_robot_driving_into_a_wall_does_not_slide_sideways(
    paper_robot: RobotProfile, heading: float
) -> None:
    robot = box(paper_robot, heading)
    robot.set_wheel_speeds(307, 307)  # the paper's 15 cm/s
    assert sideways_cm(robot, 5.0) < 1.0
    assert robot.referee.contact_s > 1.0  # it did push into the wall


def test_a_robot_pushing_into_a_wall_at_30_degrees_pivots_against_it(
    paper_robot: RobotProfile,
) -> None:
    robot = box(paper_robot, -30.0)
    robot.set_wheel_speeds(307, 307)
    robot.advance(5.0)
    _, y, heading = robot.pose()
    assert abs(heading) < 1.0  # turned to run along the south wall
    assert y == pytest.approx(0.75 + 6.0, abs=0.1)  # its side against the wall's face


@pytest.mark.parametrize("tyre_friction", [0.8, 0.4])
def test_a_robot_pushing_head_on_pushes_with_the_grip_of_both_wheels(
    paper_robot: RobotProfile, tyre_friction: float
) -> None:
    """Each wheel pushes with its share of mu times the weight, both together with all."""
    model = dataclasses.replace(paper_robot.motor_model, tyre_friction=tyre_friction)
    robot = box(dataclasses.replace(paper_robot, motor_model=model), -90.0)
    robot.set_wheel_speeds(307, 307)
    robot.advance(1.5)
    weight_n = paper_robot.body.mass_kg * 9.81
    assert robot.body.contact_force(robot.dt) == pytest.approx(tyre_friction * weight_n, rel=1e-3)
    x, _, heading = robot.pose()
    assert (x, heading) == pytest.approx((45.0, -90.0), abs=1e-6)  # square, not turned


def test_a_robot_driving_along_a_wall_cannot_turn_away_from_it(
    paper_robot: RobotProfile,
) -> None:
    """Its rear corner swings into the wall, which holds it: the sideways grip is more than
    the wall's push, so the body does not slide off. The referee calls it blocked."""
    robot = box(paper_robot, -30.0)
    robot.set_wheel_speeds(307, 307)
    robot.advance(2.5)  # pivoted against the south wall, driving along it
    assert abs(robot.pose()[2]) < 5.0
    turn_wheels(robot, 90.0, Kinematics.of(paper_robot))
    [fault] = robot.referee.faults
    assert fault["kind"] == "incomplete turn" and fault["what"].endswith("(blocked)")
    assert fault["turned_deg"] < 10.0


def turn_wheels(robot: SimRobot, degrees: float, kinematics: Kinematics) -> None:
    """Turn in place left until the wheels say `degrees`, then stop."""
    start = kinematics.heading_change_deg(*robot.wheel_positions())
    robot.set_wheel_speeds(-200, 200)
    while kinematics.heading_change_deg(*robot.wheel_positions()) - start < degrees:
        robot.advance(robot.now() + 0.05)
    robot.stop()


def test_a_turn_a_wall_blocks_is_an_incomplete_turn_blocked(paper_robot: RobotProfile) -> None:
    robot = SimRobot(paper_robot, parse_maze(NARROW, "narrow.yaml"))
    turn_wheels(robot, 90.0, Kinematics.of(paper_robot))
    [fault] = robot.referee.faults
    assert fault["kind"] == "incomplete turn" and fault["what"].endswith("(blocked)")
    assert fault["turned_deg"] < 30.0


def arc(profile: RobotProfile, wheels_deg: tuple[float, float]) -> tuple[float, float, float]:
    """Where an ideal differential drive ends from the start pose (45, 20, 90) after its
    wheels turned `wheels_deg`, at a constant ratio of their speeds."""
    k = Kinematics.of(profile)
    left, right = (deg * k.cm_per_wheel_deg for deg in wheels_deg)
    turn = (right - left) / k.track_width_cm
    ahead = (left + right) / 2.0
    if turn == 0.0:
        return 45.0, 20.0 + ahead, 90.0
    radius = ahead / turn
    return (
        45.0 - radius * (1.0 - math.cos(turn)),
        20.0 + radius * math.sin(turn),
        90.0 + math.degrees(turn),
    )


@pytest.mark.parametrize(
    ("left", "right", "seconds"),
    [(307, 307, 3.0), (-193, 193, 1.0), (250, 350, 1.5), (300, -100, 1.0)],
)
def test_a_free_robot_follows_its_wheels(
    paper_robot: RobotProfile, left: float, right: float, seconds: float
) -> None:
    robot = box(paper_robot, 90.0)
    robot.set_wheel_speeds(left, right)
    robot.advance(seconds - robot.dt)
    wheels = robot.drive.left.angle_deg, robot.drive.right.angle_deg
    robot.advance(seconds)  # pymunk moves a body by the velocity of the step before
    x, y, heading = robot.pose()
    ax, ay, aheading = arc(paper_robot, wheels)
    assert (x, y) == pytest.approx((ax, ay), abs=0.1)  # about 1.5 mm in 40 cm of arc
    assert heading == pytest.approx((aheading + 180.0) % 360.0 - 180.0, abs=0.02)
    assert robot.referee.contact_s == 0.0


def test_the_heading_stays_in_its_range_however_far_the_robot_turned(
    paper_robot: RobotProfile,
) -> None:
    robot = box(paper_robot, 90.0)
    robot.set_wheel_speeds(-193, 193)  # 90 deg/s to the left, from north
    robot.advance(5.5)  # about 495 degrees
    wheels = robot.drive.left.angle_deg, robot.drive.right.angle_deg
    turned = Kinematics.of(paper_robot).heading_change_deg(*wheels)
    assert turned > 450.0
    heading = robot.pose()[2]
    assert -180.0 <= heading < 180.0
    assert heading == pytest.approx((90.0 + turned + 180.0) % 360.0 - 180.0, abs=0.5)


# -- the numbers that reach pymunk


def _body(**changes: float) -> Callable[[RobotProfile], RobotProfile]:
    return lambda p: dataclasses.replace(p, body=dataclasses.replace(p.body, **changes))


NAN = math.nan


@pytest.mark.parametrize(
    ("key", "change"),
    [
        ("wheels.diameter_cm", lambda p: dataclasses.replace(p, wheel_diameter_cm=NAN)),
        ("wheels.track_width_cm", lambda p: dataclasses.replace(p, track_width_cm=NAN)),
        ("body.length_cm", _body(length_cm=NAN)),
        ("body.width_cm", _body(width_cm=NAN)),
        ("body.front_cm", _body(front_cm=NAN)),
        ("body.mass_kg", _body(mass_kg=NAN)),
        (
            "motor_model.tyre_friction",
            lambda p: dataclasses.replace(
                p, motor_model=dataclasses.replace(p.motor_model, tyre_friction=NAN)
            ),
        ),
    ],
)
def test_the_body_refuses_a_number_pymunk_would_abort_on_and_names_it(
    paper_robot: RobotProfile, key: str, change: Callable[[RobotProfile], RobotProfile]
) -> None:
    """A profile changed in code skips the loader; pymunk aborts the process on a NaN."""
    with pytest.raises(MazebotError) as caught:
        box(change(paper_robot), 90.0)
    [problem] = caught.value.problems
    assert (
        str(problem)
        == f"{paper_robot.file}: '{key}' must be a finite number"
        + (str(problem).split("must be a finite number", 1)[1])
    )
    assert str(problem).endswith(", got nan")
