"""Moves by the tachos for `mazebot ev3 check` and `mazebot ev3 calibrate`, outside a tree.

The commands drive the robot themselves: ticks of the robot's own clock (one exchange
each, so a virtual clock serves the tests as the brick's serves a run), a wheel or a spin
brought to a tacho target at a speed that falls as it nears it, and the motors braked
however the command ends (done, an error, a lost link, Ctrl-C).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress

from mazebot.errors import MazebotError
from mazebot.robot import Robot

TICK_S = 0.05
"""The commands' tick, as a run's (`--tick-s`)."""
SETTLE_S = 0.3
"""Braked this long after a move, so that the next one starts from rest."""
TOLERANCE_DEG = 1.0
"""A move is done this close to its target (a tacho counts whole degrees)."""
GAIN_PER_S = 4.0
"""Speed (deg/s) per degree still to go: a move slows down as it nears its target."""
MIN_DEG_S = 12.0
"""The slowest a move goes, so that it arrives."""

Speeds = Callable[[float], tuple[float, float]]
"""The wheel speeds (left, right, deg/s) that move a position at a signed speed."""


class Ticker:
    """The robot's ticks at a fixed period of its clock; `tick()` is one exchange."""

    def __init__(self, robot: Robot, period_s: float = TICK_S) -> None:
        self.robot = robot
        self.period_s = period_s
        self.deadline_s = robot.now()

    def tick(self) -> None:
        """Send the command given since the last tick, wait out the tick, read anew."""
        self.deadline_s = max(self.deadline_s + self.period_s, self.robot.now())
        self.robot.advance(self.deadline_s)

    def wait(self, seconds: float) -> None:
        """Tick for `seconds` of the robot's clock, commanding nothing new."""
        until_s = self.robot.now() + seconds
        while self.robot.now() < until_s - 1e-9:
            self.tick()

    def brake(self) -> None:
        """Brake both wheels now and let the robot come to rest."""
        self.robot.stop()
        self.wait(SETTLE_S)


def wheel(side: str) -> tuple[Callable[[Robot], float], Speeds]:
    """One wheel's position (deg) and the speeds that turn it alone."""
    index = ("left", "right").index(side)

    def speeds(deg_s: float) -> tuple[float, float]:
        return (deg_s, 0.0) if index == 0 else (0.0, deg_s)

    return (lambda robot: robot.wheel_positions()[index]), speeds


def spin() -> tuple[Callable[[Robot], float], Speeds]:
    """The wheels' difference, right minus left (deg), and the speeds that spin the robot
    in place (counter-clockwise for a rising difference)."""

    def difference(robot: Robot) -> float:
        left, right = robot.wheel_positions()
        return right - left

    return difference, lambda deg_s: (-deg_s / 2.0, deg_s / 2.0)


def move_to(
    ticker: Ticker,
    position: Callable[[Robot], float],
    speeds: Speeds,
    target_deg: float,
    max_deg_s: float,
    what: str,
) -> float:
    """Move `position` to `target_deg`, then brake; where it came to rest.

    MazebotError when it does not get there in twice the time it should take (a wheel
    blocked, a motor that does not turn)."""
    robot = ticker.robot
    distance = abs(target_deg - position(robot))
    give_up_s = robot.now() + 2.0 * (distance / MIN_DEG_S) + 2.0
    while abs(left := target_deg - position(robot)) > TOLERANCE_DEG:
        if robot.now() > give_up_s:
            robot.stop()
            raise MazebotError(
                f"{what} did not get to its target ({left:+.0f} degrees still to go): "
                "is a wheel blocked, or a motor not turning?"
            )
        speed = min(max_deg_s, max(MIN_DEG_S, GAIN_PER_S * abs(left)))
        robot.set_wheel_speeds(*speeds(math.copysign(speed, left)))
        ticker.tick()
    ticker.brake()
    return position(robot)


@contextmanager
def braked_at_end(robot: Robot) -> Iterator[Robot]:
    """The robot for a block of moves: braked and closed when the block ends, however it
    ends; the block's own error is the one raised, not one of the stop's."""
    try:
        yield robot
    except BaseException:
        with suppress(MazebotError):
            robot.stop()
        with suppress(MazebotError):
            robot.close()
        raise
    try:
        robot.stop()
    finally:
        robot.close()
