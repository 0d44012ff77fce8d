"""Sensing: conditions on the ultrasonic readings, and reading them into the blackboard."""

from __future__ import annotations

from collections.abc import Mapping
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
        cm = self.cm
        return _status(self.ctx.decide(self.name, (self.sensor,), lambda r: r[self.sensor] < cm))


class SensorAbove(Condition):
    """Succeed when a sensor reads more than a distance."""

    ports = SensorBelow.ports
    sensor: str
    cm: float

    def update(self) -> Status:
        cm = self.cm
        return _status(self.ctx.decide(self.name, (self.sensor,), lambda r: r[self.sensor] > cm))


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
        a, b, margin = self.sensor, self.other, self.margin_cm
        return _status(self.ctx.decide(self.name, (a, b), lambda r: r[a] > r[b] + margin))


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
        now, sensors = ctx.now(), ctx.robot.sensor_names
        out = ctx.decide(self.name, sensors, lambda readings: self._out(readings, now))
        if not all(ctx.distance(s) >= self.open_cm for s in sensors):  # as `_out` read them
            self.open_since = None
        elif self.open_since is None:
            self.open_since = now
        return _status(out)

    def _out(self, readings: Mapping[str, float], now: float) -> bool:
        """This tick's result for these readings: open, and open for long enough."""
        if not all(v >= self.open_cm for v in readings.values()):
            return False
        since = now if self.open_since is None else self.open_since
        return now - since >= self.for_s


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
