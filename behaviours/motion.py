"""Motion: drive until a sensor reads close, drive or turn by odometry, stop.

Distances and angles are measured with the wheels' tachos through the robot's
kinematics; near the target the speed falls off so the robot stops on the mark.
"""

from __future__ import annotations

from typing import ClassVar

from mazebot.behaviours.action import Action, timeout_port
from mazebot.behaviours.filtering import Window, enough, median_with
from py_trees.common import Status

from mazebot.node import Leaf
from mazebot.ports import In, Port

APPROACH_S = 0.25  # within this much time of the target, slow down in proportion
TOLERANCE = 0.1  # cm or degrees: close enough to call it done


def approach_speed(remaining: float, cruise: float) -> float:
    """Speed toward a target `remaining` away: cruise, slowing over the last stretch."""
    return max(min(cruise, remaining / APPROACH_S), cruise * 0.1, 0.5)


class DriveUntil(Action):
    """Drive straight until a sensor reads below a distance (the paper: front, 10 cm)."""

    ports: ClassVar[tuple[Port, ...]] = (
        In("sensor", str, "front", doc="sensor to watch", sensor=True),
        In("below_cm", float, unit="cm", doc="succeed when the sensor reads less than this"),
        In("speed_cm_s", float, 10.0, "cm/s", "forward speed (negative drives backwards)"),
        In(
            "median_s",
            float,
            0.0,
            "s",
            "decide on the median of the readings of this long (0: each reading alone)",
            low=0,
        ),
        timeout_port(60.0),
    )
    sensor: str
    below_cm: float
    speed_cm_s: float
    median_s: float

    def initialise(self) -> None:
        super().initialise()
        self.moving = False
        self.window = Window(self.median_s)

    def step(self) -> Status:
        if self._close():
            return Status.SUCCESS
        if not self.moving:
            self.ctx.drive(self.speed_cm_s)
            self.moving = True
        return Status.RUNNING

    def _close(self) -> bool:
        """The sensor reads below the distance: this tick's reading, or the median of the
        last `median_s` (a lone misread then neither stops the robot nor keeps it going)."""
        sensor, below = self.sensor, self.below_cm
        if self.median_s <= 0:
            return self.ctx.decide(self.name, (sensor,), lambda r: r[sensor] < below)
        now = self.ctx.now()
        prior = self.window.prior(now)
        close = enough(prior) and self.ctx.decide(
            self.name, (sensor,), lambda r: median_with(prior, r[sensor]) < below
        )
        self.window.add(now, self.ctx.distance(sensor))
        return close


class ByOdometry(Action):
    """Moves until the wheels' tachos say a target has been reached."""

    target: float
    cruise: float

    def initialise(self) -> None:
        super().initialise()
        self.start_deg = self.ctx.odometry()

    def progress(self) -> float:
        """How far along the target's direction the robot has gone."""
        raise NotImplementedError

    def move(self, speed: float) -> None:
        raise NotImplementedError

    def step(self) -> Status:
        remaining = abs(self.target) - self.progress()
        if remaining <= TOLERANCE:
            return Status.SUCCESS
        speed = approach_speed(remaining, abs(self.cruise))
        self.move(speed if self.target > 0 else -speed)
        return Status.RUNNING

    def wheels_moved(self) -> tuple[float, float]:
        left, right = self.ctx.odometry()
        return left - self.start_deg[0], right - self.start_deg[1]


class DriveDistance(ByOdometry):
    """Drive straight a signed distance by odometry (the paper: back off 5 cm)."""

    ports = (
        In("distance_cm", float, unit="cm", doc="how far; negative drives backwards"),
        In("speed_cm_s", float, 10.0, "cm/s", "cruising speed"),
        timeout_port(30.0),
    )
    distance_cm: float
    speed_cm_s: float

    def initialise(self) -> None:
        super().initialise()
        self.target, self.cruise = self.distance_cm, self.speed_cm_s

    def progress(self) -> float:
        moved = self.ctx.kinematics.travelled_cm(*self.wheels_moved())
        return moved if self.target > 0 else -moved

    def move(self, speed: float) -> None:
        self.ctx.drive(speed)


class TurnInPlace(ByOdometry):
    """Turns in place until the wheels say the robot has turned `target` degrees."""

    def progress(self) -> float:
        turned = self.ctx.kinematics.heading_change_deg(*self.wheels_moved())
        return turned if self.target > 0 else -turned

    def move(self, speed: float) -> None:
        self.ctx.drive(0.0, speed)


class Turn(TurnInPlace):
    """Turn in place by a signed angle by odometry; positive is left (the paper: 90 deg)."""

    ports = (
        In("angle_deg", float, unit="deg", doc="how far to turn; positive is counter-clockwise"),
        In("speed_deg_s", float, 45.0, "deg/s", "cruising turn rate"),
        timeout_port(20.0),
    )
    angle_deg: float
    speed_deg_s: float

    def initialise(self) -> None:
        super().initialise()
        self.target, self.cruise = self.angle_deg, self.speed_deg_s

    def terminate(self, new_status: Status) -> None:
        super().terminate(new_status)
        if new_status == Status.SUCCESS:
            self.ctx.stats.turns += 1


class Stop(Leaf):
    """Stop both motors."""

    def update(self) -> Status:
        self.ctx.stop()
        return Status.SUCCESS
