"""The simulated ultrasonic sensors: cone, range, incidence, noise, misreads, update rate."""

from __future__ import annotations

import math
import random
import statistics
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.sim import SimRobot
from mazebot.backends.sim.ultrasonic import Ultrasonic
from mazebot.backends.sim.world import build_space

from mazebot.errors import MazebotError
from mazebot.maze import Maze, Pose, Wall
from mazebot.profile import RobotProfile, load_profile
from mazebot.robot import NOTHING_IN_RANGE_CM

ROOT = Path(__file__).resolve().parent.parent
PROFILE = load_profile(ROOT / "robots" / "ev3_paper.yaml")
FRONT_X = PROFILE.sensors["front"].x_cm  # the front sensor sits this far ahead of the axle
FACE = 100 - 0.75  # the near face of a 1.5 cm wall along x = 100


def sensing(**model: Any) -> RobotProfile:
    """The paper's robot with some ultrasonic model fields changed."""
    return replace(PROFILE, ultrasonic_model=replace(PROFILE.ultrasonic_model, **model))


QUIET = sensing(noise_fraction=0.0)


def one_wall(x: float, y: float, heading: float, wall_x: float = 100) -> Maze:
    """A single long wall along x = wall_x; the robot's axle at (x, y)."""
    walls = (Wall(wall_x, -500, wall_x, 500),)
    return Maze("wall", "", 4, 4, 30.0, 1.5, 15.0, walls, Pose(x, y, heading))


def test_a_sensor_20_cm_from_a_wall_reads_20_cm() -> None:
    robot = SimRobot(QUIET, one_wall(FACE - 20 - FRONT_X, 0, 0))
    assert robot.distance_cm("front") == pytest.approx(20.0, abs=1.0)
    assert robot.distance_cm("front") == pytest.approx(20.0, abs=0.05)  # the axis ray hits
    assert robot.distance_cm("left") == NOTHING_IN_RANGE_CM  # the robot's body is not an echo
    assert robot.distance_cm("right") == NOTHING_IN_RANGE_CM


def test_facing_open_space_reads_255() -> None:
    robot = SimRobot(QUIET, one_wall(50, 0, 180))  # the wall is behind
    assert robot.distance_cm("front") == NOTHING_IN_RANGE_CM


def test_a_wall_beyond_the_range_reads_255() -> None:
    model = QUIET.ultrasonic_model
    far = SimRobot(QUIET, one_wall(FACE - model.max_range_cm - FRONT_X - 5, 0, 0))
    near = SimRobot(QUIET, one_wall(FACE - model.max_range_cm - FRONT_X + 5, 0, 0))
    assert far.distance_cm("front") == NOTHING_IN_RANGE_CM
    assert near.distance_cm("front") == pytest.approx(model.max_range_cm - 5, abs=0.05)


def test_the_nearest_echo_of_the_cone_wins() -> None:
    """30 degrees off the wall's normal: the ray 10 degrees nearer the normal is shortest."""
    robot = SimRobot(QUIET, one_wall(50, 0, 30))
    sensor_x = 50 + FRONT_X * math.cos(math.radians(30))
    perpendicular = FACE - sensor_x
    expected = perpendicular / math.cos(math.radians(30 - QUIET.ultrasonic_model.cone_deg / 2))
    assert robot.distance_cm("front") == pytest.approx(expected, abs=0.05)


@pytest.mark.parametrize(("heading", "echo"), [(50, True), (60, False), (-60, False)])
def test_a_wall_met_too_obliquely_gives_no_echo(heading: float, echo: bool) -> None:
    """Max incidence 45 degrees and a 20 degree cone: at 50 only the inner rays return."""
    robot = SimRobot(QUIET, one_wall(50, 0, heading))
    assert (robot.distance_cm("front") != NOTHING_IN_RANGE_CM) is echo


def test_closer_than_the_minimum_reads_the_minimum() -> None:
    front = replace(QUIET.sensors["front"], x_cm=QUIET.body.front_cm - 1.0)
    bumper = replace(QUIET, sensors={**QUIET.sensors, "front": front})
    robot = SimRobot(bumper, one_wall(70, 0, 0))
    robot.set_wheel_speeds(300, 300)
    robot.advance(3.0)  # pressed against the wall: the sensor is 1 cm behind the bumper
    assert robot.distance_cm("front") == QUIET.ultrasonic_model.min_range_cm


def test_noise_grows_with_distance_and_keeps_the_mean() -> None:
    def readings(distance: float) -> list[float]:
        robot = SimRobot(PROFILE, one_wall(FACE - distance - FRONT_X, 0, 0), seed=3)
        values = []
        for i in range(1, 301):
            robot.advance(i * 0.1)
            values.append(robot.distance_cm("front"))
        return values

    near, far = readings(20.0), readings(100.0)
    sigma = PROFILE.ultrasonic_model.noise_fraction
    assert statistics.mean(far) == pytest.approx(100.0, abs=0.3)
    assert statistics.stdev(far) == pytest.approx(sigma * 100.0, rel=0.25)
    assert statistics.stdev(near) == pytest.approx(sigma * 20.0, rel=0.35)
    assert all(round(v * 10) == pytest.approx(v * 10) for v in far)  # tenths of a cm


def test_misreads_give_255_or_a_random_distance() -> None:
    robot = SimRobot(sensing(misread_probability=1.0), one_wall(FACE - 20 - FRONT_X, 0, 0))
    values = []
    for i in range(1, 201):
        robot.advance(i * 0.1)
        values.append(robot.distance_cm("front"))
    spurious = [v for v in values if v != NOTHING_IN_RANGE_CM]
    assert 60 < len(spurious) < 140
    assert all(3.0 <= v <= 250.0 for v in spurious)
    assert statistics.mean(spurious) > 60  # not the wall at 20 cm


def test_readings_hold_between_updates() -> None:
    period = PROFILE.ultrasonic_model.update_period_s
    robot = SimRobot(QUIET, one_wall(30, 0, 0))
    first = robot.distance_cm("front")
    robot.set_wheel_speeds(500, 500)
    robot.advance(period * 0.9)
    assert robot.distance_cm("front") == first  # moved, but no new reading yet
    robot.advance(period)
    assert robot.distance_cm("front") < first - 1


def test_an_unknown_sensor_is_a_clear_error() -> None:
    robot = SimRobot(QUIET, one_wall(30, 0, 0))
    with pytest.raises(MazebotError, match="did you mean 'front'"):
        robot.distance_cm("frnt")


def _sensor(**model: Any) -> Ultrasonic:
    """The paper's front sensor alone, with some model fields changed, facing one wall."""
    space = build_space(one_wall(0, 0, 0))
    mount = PROFILE.sensors["front"]
    return Ultrasonic(mount, replace(PROFILE.ultrasonic_model, **model), space, random.Random(7))


def _unit(deg: float) -> tuple[float, float]:
    return math.cos(math.radians(deg)), math.sin(math.radians(deg))


@pytest.mark.parametrize("rays", [1, 2, 3])
def test_the_cone_s_rays_spread_evenly_about_the_sensor_s_heading(rays: int) -> None:
    """One ray looks straight along the heading; more span the cone from edge to edge."""
    sensor = _sensor(rays=rays, cone_deg=20.0)
    heading = PROFILE.sensors["front"].heading_deg
    expected = {1: [0.0], 2: [-10.0, 10.0], 3: [-10.0, 0.0, 10.0]}[rays]
    got = [c for ray in sorted(sensor.rays) for c in ray]  # the set of rays: order is no matter
    assert got == pytest.approx(
        [c for ray in sorted(_unit(heading + a) for a in expected) for c in ray]
    )


def test_a_distance_of_exactly_the_range_is_in_range() -> None:
    sensor = _sensor()
    reach = PROFILE.ultrasonic_model.max_range_cm
    assert sensor._as_read(reach) == reach
    assert sensor._as_read(reach + 0.01) == NOTHING_IN_RANGE_CM


def test_every_misread_is_counted() -> None:
    sensor = _sensor(misread_probability=1.0)
    for _ in range(5):
        sensor.measure(0.0, 0.0, 0.0)
    assert sensor.misreads == 5


def test_a_sensor_draws_only_what_its_model_needs() -> None:
    """The random streams are part of a seed's run: a noiseless sensor that never misreads
    draws nothing, and one with noise but no misreads draws one Gaussian a reading."""
    quiet = _sensor(noise_fraction=0.0, misread_probability=0.0)
    before = quiet.rng.getstate()
    quiet.measure(0.0, 0.0, 0.0)
    assert quiet.rng.getstate() == before
    noisy = _sensor(noise_fraction=0.05, misread_probability=0.0)
    replay = random.Random(7)
    for _ in range(3):
        echo = noisy.echo_cm(0.0, 0.0, 0.0)
        assert echo is not None
        expected = noisy._as_read(echo + replay.gauss(0.0, 0.05 * echo))
        assert noisy.measure(0.0, 0.0, 0.0) == expected
