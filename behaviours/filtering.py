"""Filtered readings: medians over a stretch of backend time, so one misread is outvoted.

An EV3 ultrasonic sensor gives a new distance about ten times a second and a misread lasts
one of them; a median over a few of them ignores it. The decision on the median still goes
through `RunContext.decide` with this tick's reading, so a misread that does change it is
reported to the simulator as the paper's failure cause.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence

from mazebot.behaviours.action import Action, timeout_port
from mazebot.behaviours.mapping import median
from py_trees.common import Status

from mazebot.ports import In

LEAST_SAMPLES = 3
"""Readings a median needs before a decision is taken on it (one misread among them loses)."""


class Window:
    """One sensor's readings over the last `seconds` of backend time."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self.samples: deque[tuple[float, float]] = deque()

    def prior(self, now: float) -> list[float]:
        """The readings still inside the window at `now`, oldest first (this tick's excluded
        until `add`)."""
        while self.samples and self.samples[0][0] <= now - self.seconds:
            self.samples.popleft()
        return [value for _, value in self.samples]

    def add(self, now: float, value: float) -> None:
        self.samples.append((now, value))

    def values(self) -> list[float]:
        """Every reading kept, oldest first."""
        return [value for _, value in self.samples]


def median_with(prior: Sequence[float], reading: float) -> float:
    """The median of earlier readings and this tick's."""
    return median([*prior, reading])


def enough(prior: Sequence[float]) -> bool:
    """Whether the earlier readings and this tick's make a median to decide on."""
    return len(prior) + 1 >= LEAST_SAMPLES


class MedianGreater(Action):
    """Measure two sensors for a while and succeed when the first's median reads farther.

    The paper's side comparison made robust: standing still, it reads both sensors for
    `for_s` and compares the medians, so a misread side does not choose the turn."""

    ports = (
        In("sensor", str, doc="the sensor that should read farther", sensor=True),
        In("other", str, doc="the sensor it is compared with", sensor=True),
        In("margin_cm", float, 0.0, "cm", "by at least this much"),
        In("for_s", float, 0.5, "s", "how long to measure (about 10 readings a second)", low=0),
        timeout_port(10.0),
    )
    sensor: str
    other: str
    margin_cm: float
    for_s: float

    def initialise(self) -> None:
        super().initialise()
        # every reading since it started: a window of for_s and a little more would drop
        # the first readings when a tick is longer than half a second (--tick-s goes to 1)
        self.windows = {s: Window(math.inf) for s in (self.sensor, self.other)}

    def step(self) -> Status:
        ctx, a, b, margin = self.ctx, self.sensor, self.other, self.margin_cm
        now = ctx.now()
        prior = {s: w.prior(now) for s, w in self.windows.items()}
        if now - self.started_s >= self.for_s and enough(prior[a]):

            def farther(r: Mapping[str, float]) -> bool:
                return median_with(prior[a], r[a]) > median_with(prior[b], r[b]) + margin

            return Status.SUCCESS if ctx.decide(self.name, (a, b), farther) else Status.FAILURE
        for sensor, window in self.windows.items():
            window.add(now, ctx.distance(sensor))
        return Status.RUNNING
