"""Driving parallel to the walls: the slope of a side wall's readings is the heading.

A quarter turn on the wheels leaves the body a few degrees off (a completed slip, a tyre
that gripped less), and an ultrasonic cone 20 degrees wide cannot tell a few degrees
standing still. Driving along a wall can: 5 degrees off it, the side reading changes by
nearly 1 cm every 10 cm. `Parallel` fits that change over the last stretch of a drive and
steers the error away, so the next wall is met square and the error does not add up from
one leg to the next. `DriveParallelUntil` is the paper's `DriveUntil` driven so.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import ClassVar

from mazebot.behaviours.action import timeout_port
from mazebot.behaviours.mapping import SENSOR_PORTS, median
from mazebot.behaviours.motion import DriveUntil
from py_trees.common import Status

from mazebot.context import RunContext
from mazebot.ports import Port

HEADING_GAIN = 3.0  # deg/s of turn for each degree off parallel
MAX_STEER_DEG_S = 30.0
WINDOW = 20  # ticks of a wall's readings that estimate the heading
LEAST_CM = 10.0  # the least travel over the window that gives a heading
BLEND = 0.1  # how much of each new estimate enters the heading kept
MEDIAN_OF = 5  # ticks of readings whose median is used: a misread lasts one update (two ticks)
LEAST_READINGS = 3  # readings a median needs before it is used
NEAR_CM = 25.0  # a side wall read nearer than this is followed
JUMP_CM = 1.5  # a median this far from the last one is another wall (or an opening)

Track = deque[tuple[float, float, float]]
"""(cm travelled, how far left of the wall's line the robot is, wheels' heading in deg)."""


def heading_of(track: Sequence[tuple[float, float, float]]) -> float | None:
    """The wheels' heading (deg, since the drive began) parallel to a wall, from how far
    left of it the robot was along the drive; None over less than `LEAST_CM`."""
    if not track or track[-1][0] - track[0][0] < LEAST_CM:
        return None
    n = len(track)
    mean_s = sum(t[0] for t in track) / n
    mean_e = sum(t[1] for t in track) / n
    spread = sum((t[0] - mean_s) ** 2 for t in track)
    slope = sum((t[0] - mean_s) * (t[1] - mean_e) for t in track) / spread
    return sum(t[2] for t in track) / n - math.degrees(math.atan(slope))


class Parallel:
    """The turn rate that keeps a straight drive parallel to the side walls in reach."""

    def __init__(self, ctx: RunContext, left: str, right: str) -> None:
        self.ctx = ctx
        self.start = ctx.odometry()
        self.sides = {left: -1.0, right: 1.0}  # a nearer left wall: the robot is more left
        self.recent = {s: deque[float](maxlen=MEDIAN_OF) for s in self.sides}
        self.tracks = {s: Track(maxlen=WINDOW) for s in self.sides}
        self.parallel_deg = 0.0  # the wheels' heading along the walls, as far as known

    def turn_deg_s(self) -> float:
        """This tick's turn rate (CCW positive), after reading both side sensors."""
        left, right = self.ctx.odometry()
        moved = (left - self.start[0], right - self.start[1])
        travelled = self.ctx.kinematics.travelled_cm(*moved)
        heading = self.ctx.kinematics.heading_change_deg(*moved)
        for sensor in self.sides:
            self._follow(sensor, travelled, heading)
        estimates = [heading_of(t) for t in self.tracks.values()]
        known = [e for e in estimates if e is not None]
        if known:
            self.parallel_deg += BLEND * (sum(known) / len(known) - self.parallel_deg)
        turn = -HEADING_GAIN * (heading - self.parallel_deg)
        return max(-MAX_STEER_DEG_S, min(MAX_STEER_DEG_S, turn))

    def _follow(self, sensor: str, travelled: float, heading: float) -> None:
        """Add a wall's median reading to its track; an opening or another wall starts the
        track again."""
        recent, track = self.recent[sensor], self.tracks[sensor]
        recent.append(self.ctx.distance(sensor))
        if len(recent) < LEAST_READINGS:
            return
        reading = median(recent)
        last = track[-1][1] * self.sides[sensor] if track else reading
        if reading >= NEAR_CM or abs(reading - last) > JUMP_CM:
            track.clear()
        if reading < NEAR_CM:
            track.append((travelled, self.sides[sensor] * reading, heading))


class DriveParallelUntil(DriveUntil):
    """Drive until a sensor reads below a distance, parallel to the side walls (not in the paper).

    The paper's `DriveUntil`, steered by the slope of the side readings: the robust hill
    climber's legs, so that each wall is met square."""

    ports: ClassVar[tuple[Port, ...]] = (
        *(port for port in DriveUntil.ports if port.name != "timeout_s"),
        *SENSOR_PORTS[1:],  # the side sensors it steers by
        timeout_port(60.0),
    )
    left: str
    right: str

    def initialise(self) -> None:
        super().initialise()
        self.parallel = Parallel(self.ctx, self.left, self.right)

    def step(self) -> Status:
        if self._close():
            return Status.SUCCESS
        self.ctx.drive(self.speed_cm_s, self.parallel.turn_deg_s())
        return Status.RUNNING
