"""Sensing: conditions on the ultrasonic readings, and reading them into the blackboard."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from mazebot.node import Leaf
from mazebot.ports import In, Out
from mazebot.robot import NOTHING_IN_RANGE_CM


def _status(ok: bool) -> Status:
    return Status.SUCCESS if ok else Status.FAILURE


class Condition(Leaf):
    category = "condition"


class SensorBelow(Condition):
    """Succeed when a sensor reads less than a distance."""

    ports = (
        In("sensor", str, "front", doc="sensor to read", sensor=True),
        In("cm", float, unit="cm", doc="the threshold"),
    )
    sensor: str
    cm: float

    def update(self) -> Status:
        return _status(self.ctx.distance(self.sensor) < self.cm)


class SensorAbove(Condition):
    """Succeed when a sensor reads more than a distance."""

    ports = SensorBelow.ports
    sensor: str
    cm: float

    def update(self) -> Status:
        return _status(self.ctx.distance(self.sensor) > self.cm)


class SensorGreater(Condition):
    """Succeed when one sensor reads farther than another (the paper: left vs right)."""

    ports = (
        In("sensor", str, doc="the sensor that should read farther", sensor=True),
        In("other", str, doc="the sensor it is compared with", sensor=True),
        In("margin_cm", float, 0.0, "cm", "by at least this much"),
    )
    sensor: str
    other: str
    margin_cm: float

    def update(self) -> Status:
        return _status(
            self.ctx.distance(self.sensor) > self.ctx.distance(self.other) + self.margin_cm
        )


class OutOfMaze(Condition):
    """Succeed when every sensor reads open space (for `for_s`): the robot has left the maze."""

    ports = (
        In(
            "open_cm", float, NOTHING_IN_RANGE_CM, "cm", "a reading at least this far is open space"
        ),
        In(
            "for_s",
            float,
            0.0,
            "s",
            "for at least this long (echoes lost in a turn are brief)",
            low=0,
        ),
    )
    open_cm: float
    for_s: float

    def setup(self, **kwargs: Any) -> None:
        super().setup(**kwargs)
        self.open_since: float | None = None  # per run: a new run's clock starts again

    def update(self) -> Status:
        ctx = self.ctx
        if not all(ctx.distance(s) >= self.open_cm for s in ctx.robot.sensor_names):
            self.open_since = None
            return Status.FAILURE
        now = ctx.now()
        if self.open_since is None:
            self.open_since = now
        return _status(now - self.open_since >= self.for_s)


class ReadSensor(Leaf):
    """Write a sensor's reading into the blackboard."""

    ports = (
        In("sensor", str, doc="sensor to read", sensor=True),
        Out("value", float, "cm", "the entry that receives the reading"),
    )
    sensor: str

    def update(self) -> Status:
        self.write("value", self.ctx.distance(self.sensor))
        return Status.SUCCESS
