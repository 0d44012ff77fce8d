"""The simulator's body and motors: walls hold, wheels lag and saturate, turns turn."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
from mazebot.backends.sim import SimRobot

from mazebot.kinematics import Kinematics
from mazebot.maze import Maze, Pose, Wall
from mazebot.profile import RobotProfile, load_profile

PROFILE = load_profile("robots/ev3_paper.yaml")
KIN = Kinematics.of(PROFILE)
MAX = PROFILE.max_wheel_speed_deg_s
TAU = PROFILE.motor_model.time_constant_s


def box(width: float, height: float, start: Pose, thickness: float = 1.5) -> Maze:
    """A walled rectangle with nothing inside."""
    walls = (
        Wall(0, 0, width, 0),
        Wall(width, 0, width, height),
        Wall(width, height, 0, height),
        Wall(0, height, 0, 0),
    )
    return Maze(
        "box", "", round(width / 30), round(height / 30), 30.0, thickness, 15.0, walls, start
    )


def penetration_cm(robot: SimRobot, wall: Wall, radius: float) -> float:
    """How deep the body's corners are inside the wall (its centre line swept by `radius`)."""
    ax, ay, bx, by = wall.x1, wall.y1, wall.x2, wall.y2
    deepest = 0.0
    for px, py in robot.body.footprint():
        t = max(
            0.0,
            min(
                1.0,
                ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / ((bx - ax) ** 2 + (by - ay) ** 2),
            ),
        )
        gap = math.hypot(px - (ax + t * (bx - ax)), py - (ay + t * (by - ay)))
        deepest = max(deepest, radius - gap)
    return deepest


@pytest.mark.parametrize("heading", [0.0, 30.0, -30.0])
def test_full_speed_into_a_wall_never_passes_through(heading: float) -> None:
    wall = Wall(100, -200, 100, 200)
    maze = Maze("wall", "", 4, 4, 30.0, 1.5, 15.0, (wall,), Pose(40, 0, heading))
    robot = SimRobot(PROFILE, maze)
    robot.set_wheel_speeds(MAX, MAX)
    deepest = 0.0
    for i in range(1, 501):  # 5 s: reaches the wall in about 1.2 s, then keeps pushing
        robot.advance(i * 0.01)
        deepest = max(deepest, penetration_cm(robot, wall, 0.75))
        assert robot.body.centre()[0] < 100  # never on the far side
    x, _, _ = robot.pose()
    assert x > 85  # it did reach the wall
    assert deepest < 0.5  # under 5 mm


def test_wheel_speed_follows_its_command_with_a_lag() -> None:
    robot = SimRobot(PROFILE, box(600, 120, Pose(30, 60, 0)))
    robot.set_wheel_speeds(500, 500)
    robot.advance(TAU)
    assert robot.drive.left.speed_deg_s == pytest.approx(500 * (1 - math.exp(-1)), rel=0.02)
    robot.advance(0.5)
    expected = 500 * (0.5 - TAU * (1 - math.exp(-0.5 / TAU)))  # integral of the lagged speed
    left, right = robot.wheel_positions()
    assert left == right == pytest.approx(expected, abs=1)
    assert left == int(left)  # tachos count whole degrees


def test_wheel_speed_saturates_at_the_motor_maximum() -> None:
    robot = SimRobot(PROFILE, box(600, 120, Pose(30, 60, 0)))
    robot.set_wheel_speeds(3000, -3000)
    robot.advance(1.0)
    left, right = robot.wheel_positions()
    assert left == pytest.approx(MAX * (1.0 - TAU), abs=1)
    assert right == -left
    assert robot.drive.left.speed_deg_s == pytest.approx(MAX)


def test_straight_drive_moves_the_body_as_far_as_the_tachos_say() -> None:
    robot = SimRobot(PROFILE, box(600, 120, Pose(30, 60, 0)))
    robot.set_wheel_speeds(360, 360)
    robot.advance(2.0)
    robot.stop()
    robot.advance(2.5)
    x, y, heading = robot.pose()
    assert x - 30 == pytest.approx(KIN.travelled_cm(*robot.wheel_positions()), abs=0.3)
    assert y == pytest.approx(60, abs=0.01)
    assert heading == pytest.approx(0, abs=0.01)


def turn_by_tachos(robot: SimRobot, angle_deg: float, cruise_deg_s: float = 90.0) -> None:
    """Turn in place the way behaviours do: by the tachos, slowing near the target."""
    start = robot.wheel_positions()
    tick = 0.02
    for _ in range(1000):
        left, right = robot.wheel_positions()
        turned = KIN.heading_change_deg(left - start[0], right - start[1])
        remaining = angle_deg - turned
        if remaining <= 0.1:
            break
        rate = max(min(cruise_deg_s, remaining / 0.25), cruise_deg_s * 0.1)
        robot.set_wheel_speeds(*KIN.wheel_speeds(0.0, rate))
        robot.advance(robot.now() + tick)
    robot.stop()
    robot.advance(robot.now() + 0.5)


def test_a_90_degree_turn_by_wheel_degrees_turns_the_body_90_degrees() -> None:
    robot = SimRobot(PROFILE, box(120, 120, Pose(60, 60, 0)))
    turn_by_tachos(robot, 90.0)
    x, y, heading = robot.pose()
    assert heading == pytest.approx(90.0, abs=1.5)
    assert KIN.heading_change_deg(*robot.wheel_positions()) == pytest.approx(heading, abs=1.0)
    assert math.hypot(x - 60, y - 60) < 0.2  # in place, about the axle


def slipping(profile: RobotProfile, fraction: float) -> RobotProfile:
    model = replace(profile.motor_model, turn_slip_probability=1.0, turn_slip_fraction=fraction)
    return replace(profile, motor_model=model)


def test_a_slipping_turn_is_incomplete_while_the_tachos_count_it_all() -> None:
    robot = SimRobot(slipping(PROFILE, 0.3), box(120, 120, Pose(60, 60, 0)))
    turn_by_tachos(robot, 90.0)
    _, _, heading = robot.pose()
    assert KIN.heading_change_deg(*robot.wheel_positions()) == pytest.approx(90.0, abs=1.0)
    assert heading == pytest.approx(63.0, abs=2.0)
    assert robot.drive.slipped_turns == 1


def test_slip_only_touches_turns() -> None:
    robot = SimRobot(slipping(PROFILE, 0.5), box(600, 120, Pose(30, 60, 0)))
    robot.set_wheel_speeds(360, 360)
    robot.advance(1.0)
    _, y, heading = robot.pose()
    assert robot.drive.slipped_turns == 0
    assert heading == pytest.approx(0.0, abs=0.01)
    assert y == pytest.approx(60.0, abs=0.01)


def test_the_clock_runs_in_whole_physics_steps() -> None:
    robot = SimRobot(PROFILE, box(120, 120, Pose(60, 60, 0)), physics_dt=0.01)
    robot.advance(0.033)
    assert robot.now() == pytest.approx(0.04)  # reaches until_s, never stops short
    robot.advance(0.02)  # the past: nothing happens
    assert robot.now() == pytest.approx(0.04)
