"""`mazebot ev3 calibrate`: the wheel diameter and the track width, measured by the robot.

No tape measure: the robot faces a wall 40 to 60 cm ahead, roughly square on, with room
to spin, and uses its front sensor and its tachos (the numbers: `calibration_fits`).

1. **Spin.** It spins in place, slowly and steadily, a little over two turns, reading the
   front sensor against the wheels' difference (right minus left, degrees). The walls
   come round again once a turn, so the readings repeat: the shift that lays them best
   over themselves is the wheels' difference for one turn of the body, W. By
   `mazebot.kinematics` a spin of h degrees turns each wheel h * track / diameter
   degrees, so W = 720 * track / diameter: the track is diameter * W / 720. A turn of
   360 degrees needs no length, so turns come out right even where the sensor's
   distances are a little off (the speed of sound changes with the temperature).
2. **Square on.** The readings folded onto one turn are symmetric about the heading that
   faces the wall square on; the robot spins back to it.
3. **Drive.** Toward the wall down to 15 cm, back, and again (four passes), slowly,
   fitting the front distance against the wheels' mean degrees by least squares: the
   slope is the cm rolled per wheel degree, pi * diameter / 360.

It then writes a copy of the robot profile with the two numbers changed (`profile_edit`)
and says how far the old ones were off. The motors are braked however it ends. A bad setup
is an error (exit 2): no wall ahead, too close or too far, readings too noisy to fit.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

import numpy as np
from mazebot.backends.ev3 import Ev3Backend
from mazebot.backends.ev3.calibration_fits import Sample, fit_line, square_on, turn_wheel_deg
from mazebot.backends.ev3.moves import Ticker, braked_at_end, move_to, spin

from mazebot.errors import MazebotError
from mazebot.kinematics import Kinematics
from mazebot.profile import RobotProfile
from mazebot.profile_edit import write_calibrated
from mazebot.robot import NOTHING_IN_RANGE_CM, BackendOptions, Robot

WALL_CM = (30.0, 100.0)
"""Where the wall ahead must be at the start: far enough for a fit, near enough to see."""
STOP_CM = 15.0
"""A drive toward the wall ends when the front sensor reads this."""
DRIVE_CM_S = 5.0
"""The drive's speed, by the profile's numbers: slow, for many readings."""
DRIVE_PASSES = 4
"""Toward the wall, back, toward it and back: four times the readings of one pass."""
SPIN_DEG_S = 30.0
"""The spin's rate, by the profile's numbers: a reading every few degrees."""
SPIN_TURNS = 2.2
"""How far it spins, by the profile's numbers: over two turns, so that more than a turn of
readings can be laid over the next, however far off (within 20 %) the profile is."""
STEADY_S = 1.0
"""The wall ahead is read at rest for this long (the median: a stray echo does not count)."""
START_S = 0.5
"""Readings from the first half second of a move are left out: the wheels speed up."""


@dataclass(frozen=True)
class Calibration:
    """What the robot measured, and how well."""

    wheel_diameter_cm: float
    track_width_cm: float
    turn_wheel_deg: float  # W: the wheels' difference for one turn of the body
    drive_points: int
    drive_residual_cm: float  # RMS of the drive's readings about the fitted line
    slope_error: float  # the fit's standard error, a share of the slope
    spin_mismatch_cm: float  # RMS difference of the spin's readings from a turn before


def run_calibrate(options: BackendOptions, output: Path | None, say: Callable[[str], None]) -> int:
    """The command: measure, write the calibrated profile, say what changed; exit 0."""
    profile = options.profile
    target = output or default_output(profile)
    folder = target.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK):
        raise MazebotError(
            f"{target}: cannot write the calibrated profile there (no such folder, or not writable)"
        )
    say(f"calibrating {profile.file}: the robot faces a wall 40 to 60 cm ahead, with room to spin")
    measured = calibrate(Ev3Backend(options), profile, say)
    new = {"diameter_cm": measured.wheel_diameter_cm, "track_width_cm": measured.track_width_cm}
    written = write_calibrated(profile, target, new, datetime.now().strftime("%Y-%m-%d %H:%M"))
    for line in report(profile, written, measured):
        say(line)
    say(f"wrote {target}; run with --robot {target}")
    return 0


def default_output(profile: RobotProfile) -> Path:
    """`<profile stem>.calibrated.yaml` in the current folder (robots/ev3_paper.yaml:
    ev3_paper.calibrated.yaml); a calibrated profile calibrated again keeps its name."""
    stem = Path(profile.file).stem
    return Path(stem.removesuffix(".calibrated") + ".calibrated.yaml")


def report(old: RobotProfile, new: RobotProfile, measured: Calibration) -> list[str]:
    """How far the old numbers were off, and what that did to turns and distances."""

    def change(what: str, before: float, after: float) -> str:
        return f"{what} {before:.2f} cm -> {after:.2f} cm ({100 * (after / before - 1):+.1f} %)"

    old_turn = Kinematics.of(old).spin_wheel_deg(90.0) * 2.0  # the wheels' difference
    truly_deg = 90.0 * old_turn / (measured.turn_wheel_deg / 4.0)
    truly_cm = 100.0 * new.wheel_diameter_cm / old.wheel_diameter_cm
    return [
        change("wheel diameter", old.wheel_diameter_cm, new.wheel_diameter_cm),
        change("track width   ", old.track_width_cm, new.track_width_cm),
        f"with the old numbers a 90 degree turn was {truly_deg:.1f} degrees, "
        f"a 100 cm drive {truly_cm:.1f} cm",
        f"(fits: {measured.drive_points} readings {measured.drive_residual_cm:.1f} cm off the "
        f"line, slope within {100 * measured.slope_error:.2f} %; a turn is "
        f"{measured.turn_wheel_deg:.0f} wheel degrees, the spin's readings "
        f"{measured.spin_mismatch_cm:.1f} cm off a turn later)",
    ]


def calibrate(robot: Robot, profile: RobotProfile, say: Callable[[str], None]) -> Calibration:
    """Measure the wheel diameter and the track width; the motors end braked."""
    sensor = front_sensor(profile)
    kinematics = Kinematics.of(profile)
    expected = 2.0 * kinematics.spin_wheel_deg(360.0)  # the profile's W
    spin_deg_s = 2.0 * kinematics.spin_wheel_deg(SPIN_DEG_S)
    with braked_at_end(robot):
        ticker = Ticker(robot)
        ticker.brake()
        check_wall(steady_cm(ticker, sensor), sensor)
        say(f"spinning in place, {SPIN_TURNS:g} turns, slowly ...")
        samples = record_spin(ticker, sensor, expected * SPIN_TURNS, spin_deg_s)
        turn_deg, mismatch = turn_wheel_deg(samples, expected)
        say("turning back to face the wall square on ...")
        facing = square_on(samples, turn_deg)
        target = facing + turn_deg * round((samples[-1][0] - facing) / turn_deg)
        move_to(ticker, *spin(), target, spin_deg_s, "the spin back to the wall")
        check_wall(steady_cm(ticker, sensor), sensor)
        say(f"driving toward the wall down to {STOP_CM:g} cm and back, {DRIVE_PASSES} times ...")
        line = fit_line(drive(ticker, sensor, kinematics))
    diameter = 360.0 * -line.slope / math.pi
    return Calibration(
        wheel_diameter_cm=diameter,
        track_width_cm=diameter * turn_deg / 720.0,
        turn_wheel_deg=turn_deg,
        drive_points=line.points,
        drive_residual_cm=line.residual,
        slope_error=line.slope_error / abs(line.slope),
        spin_mismatch_cm=mismatch,
    )


def front_sensor(profile: RobotProfile) -> str:
    """The sensor that looks straight ahead (heading 0), `front` if several do."""
    ahead = [m.name for m in profile.sensors.values() if abs(m.heading_deg) < 1e-6]
    if not ahead:
        raise MazebotError(
            f"{profile.file}: calibrate needs a sensor that looks straight ahead "
            "(heading_deg: 0); this robot has none"
        )
    return "front" if "front" in ahead else ahead[0]


def check_wall(reading_cm: float, sensor: str) -> None:
    """The wall ahead where calibration needs it, or a clear error (exit 2)."""
    low, high = WALL_CM
    place = "place the robot facing a wall 40 to 60 cm ahead, with room to spin"
    if reading_cm >= NOTHING_IN_RANGE_CM:
        raise MazebotError(f"the {sensor} sensor sees no wall ahead (it reads 255): {place}")
    if reading_cm > high:
        raise MazebotError(f"the wall ahead is too far ({reading_cm:g} cm, over {high:g}): {place}")
    if reading_cm < low:
        raise MazebotError(
            f"the wall ahead is too close ({reading_cm:g} cm, under {low:g}): {place}"
        )


def steady_cm(ticker: Ticker, sensor: str) -> float:
    """The sensor's reading at rest: the median over STEADY_S."""
    readings = []
    for _ in range(max(1, round(STEADY_S / ticker.period_s))):
        ticker.tick()
        readings.append(ticker.robot.distance_cm(sensor))
    return float(np.median(readings))


def record_spin(ticker: Ticker, sensor: str, until_deg: float, deg_s: float) -> list[Sample]:
    """Spin steadily until the wheels' difference reaches `until_deg`, each new reading
    with the difference it came at (from START_S on); then brake. MazebotError when the
    spin takes twice as long as it should (a wheel blocked)."""
    robot = ticker.robot
    position, speeds = spin()
    samples: list[Sample] = []
    started_s, last = robot.now(), None
    give_up_s = started_s + 2.0 * until_deg / deg_s + 2.0
    robot.set_wheel_speeds(*speeds(deg_s))
    while (x := position(robot)) < until_deg:
        if robot.now() > give_up_s:
            raise MazebotError("the spin did not come round in time: is a wheel blocked?")
        reading = robot.distance_cm(sensor)
        if reading != last and robot.now() - started_s >= START_S:
            samples.append((x, reading))
        last = reading
        ticker.tick()
    ticker.brake()
    return samples


def drive(ticker: Ticker, sensor: str, kinematics: Kinematics) -> list[list[Sample]]:
    """DRIVE_PASSES passes toward the wall and back, each new reading with the wheels' mean
    degrees: toward it until the front sensor reads STOP_CM (or the robot has gone 10 cm
    past where the wall should be), back to where it started."""
    robot = ticker.robot
    home = sum(robot.wheel_positions()) / 2.0
    give_up = home + kinematics.wheel_deg(robot.distance_cm(sensor) - STOP_CM + 10.0)
    speed = kinematics.wheel_deg(DRIVE_CM_S)

    def near(x: float, reading: float) -> bool:
        return reading <= STOP_CM or x >= give_up

    def back(x: float, _reading: float) -> bool:
        return x <= home

    limit_s = 2.0 * (give_up - home) / speed + 5.0
    passes = []
    for _ in range(DRIVE_PASSES // 2):
        passes.append(_drive_pass(ticker, sensor, speed, near, limit_s))
        passes.append(_drive_pass(ticker, sensor, -speed, back, limit_s))
    return passes


def _drive_pass(
    ticker: Ticker,
    sensor: str,
    speed: float,
    done: Callable[[float, float], bool],
    limit_s: float,
) -> list[Sample]:
    """Drive at `speed` (wheel deg/s) until `done(the wheels' mean, the median of the last
    three readings)`, then brake; each new reading (from START_S on) with the wheels' mean
    degrees, none of them 255. MazebotError after `limit_s` (a wheel blocked)."""
    robot = ticker.robot
    samples: list[Sample] = []
    started_s, recent = robot.now(), [robot.distance_cm(sensor)] * 3
    robot.set_wheel_speeds(speed, speed)
    while not done(x := sum(robot.wheel_positions()) / 2.0, sorted(recent)[1]):
        if robot.now() > started_s + limit_s:
            raise MazebotError(
                f"the drive did not get there in {limit_s:.0f} s: is a wheel blocked?"
            )
        reading = robot.distance_cm(sensor)
        if reading != recent[-1] and robot.now() - started_s >= START_S:
            samples.append((x, reading))
        recent = [*recent[1:], reading]
        ticker.tick()
    ticker.brake()
    return [(x, r) for x, r in samples if r < NOTHING_IN_RANGE_CM]
