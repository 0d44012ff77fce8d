"""Mapping: start a map and a pose on the blackboard, and sense the walls of a cell into it.

A sensor's reading tells a wall from an opening by the cell size: from the middle of a
cell, the wall on its side is about half a cell away, the next one past an opening a cell
and a half. Several readings are taken and must agree, so one misread does not put a wall
into the map.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from mazebot.behaviours.action import Action, timeout_port
from py_trees.common import Status

from mazebot.cell_map import (
    DIRECTIONS,
    CellMap,
    CellPose,
    check_goal,
    parse_cell,
    parse_goal,
    parse_size,
)
from mazebot.context import RunContext
from mazebot.node import Leaf
from mazebot.ports import Entry, In
from mazebot.robot import NOTHING_IN_RANGE_CM

SENSOR_PORTS = (
    In("front", str, "front", doc="sensor looking ahead", sensor=True),
    In("left", str, "left", doc="sensor looking left", sensor=True),
    In("right", str, "right", doc="sensor looking right", sensor=True),
)
"""The three sensors a cell node reads, by the robot's names for them."""
AGREE = 2 / 3
"""The share of readings that must agree on a wall or an opening."""


def centred_cm(ctx: RunContext, sensor: str, cell_cm: float, wall_cm: float) -> float:
    """What a sensor reads of the wall it faces with the robot's axle at a cell's centre and
    square to the grid: half a cell, less half a wall, less how far out the sensor sits."""
    mount = ctx.mounts.get(sensor)
    out = 0.0
    if mount is not None:
        angle = math.radians(mount.heading_deg)
        out = mount.x_cm * math.cos(angle) + mount.y_cm * math.sin(angle)
    return cell_cm / 2 - wall_cm / 2 - out


class StartMap(Leaf):
    """Start the pose at the start cell and heading, and an empty map of the maze.

    The map knows the maze's size, cell and goal, as a contest robot is told them."""

    ports = (
        In("size", str, "16x16", doc="columns x rows of the maze", form=parse_size),
        In("cell_cm", float, 18.0, "cm", "cell size, post centre to post centre", low=1),
        In("wall_cm", float, 1.2, "cm", "wall thickness", low=0),
        In("start", str, "0,0", doc="start cell COL,ROW from the south-west", form=parse_cell),
        In("heading", str, "north", doc="start heading", choices=DIRECTIONS),
        In("goal", str, "centre", doc="exit, centre, or cells 'COL,ROW COL,ROW'", form=check_goal),
        Entry("map", CellMap, "the map it makes", "out"),
        Entry("pose", CellPose, "the pose it makes", "out"),
    )
    size: str
    cell_cm: float
    wall_cm: float
    start: str
    heading: str
    goal: str

    @classmethod
    def check_values(cls, values: dict[str, Any]) -> list[str]:
        """The start cell and the goal cells inside the maze's size."""
        size, start, goal = (values.get(k) for k in ("size", "start", "goal"))
        if not all(isinstance(v, str) for v in (size, start, goal)):
            return []
        cols, rows = parse_size(str(size))
        wrong = []
        col, row = parse_cell(str(start))
        if not (col < cols and row < rows):
            wrong.append(f"port 'start': cell {start} is outside the maze of {size} cells")
        try:
            parse_goal(str(goal), (cols, rows))
        except ValueError as exc:
            wrong.append(f"port 'goal': {exc}")
        return wrong

    def update(self) -> Status:
        cols, rows = parse_size(self.size)
        start = parse_cell(self.start)
        goal = parse_goal(self.goal, (cols, rows))
        maze_map = CellMap(cols, rows, self.cell_cm, self.wall_cm, goal)
        pose = CellPose(start, DIRECTIONS.index(self.heading))
        maze_map.visit(pose.cell)
        self.write("map", maze_map)
        self.write("pose", pose)
        return Status.SUCCESS


class SenseWalls(Action):
    """Read the front, left and right sensors and write the cell's walls into the map.

    Each sensor is read `samples` times and the readings must agree; more are taken
    until they do (up to three times as many, then the median decides)."""

    ports = (
        *SENSOR_PORTS,
        In("samples", int, 5, doc="readings of each sensor", low=1),
        In("every_s", float, 0.1, "s", "time between readings: the sensors' update period", low=0),
        Entry("map", CellMap, "the map to write into"),
        Entry("pose", CellPose, "where the robot is"),
        timeout_port(5.0),
    )
    front: str
    left: str
    right: str
    samples: int
    every_s: float
    map: CellMap
    pose: CellPose

    def initialise(self) -> None:
        super().initialise()
        self.sides = {"front": self.front, "left": self.left, "right": self.right}
        self.readings: dict[str, list[float]] = {side: [] for side in self.sides}
        self.truths: dict[str, list[float]] = {side: [] for side in self.sides}
        cell, wall = self.map.cell_cm, self.map.wall_cm
        self.thresholds = {  # halfway from this cell's wall to the next one along the look
            side: centred_cm(self.ctx, sensor, cell, wall) + cell / 2
            for side, sensor in self.sides.items()
        }
        self.last_s: float | None = None
        self.ctx.stop()

    def step(self) -> Status:
        now = self.ctx.now()
        if self.last_s is not None and now - self.last_s < self.every_s - 1e-9:
            return Status.RUNNING  # the same update of the sensors: no news
        self.last_s = now
        for side, sensor in self.sides.items():
            self.readings[side].append(self.ctx.distance(sensor))
            self.truths[side].append(self.ctx.truth(sensor))
        taken = len(self.readings["front"])
        if taken < self.samples:
            return Status.RUNNING
        verdicts = {
            side: _verdict(self.readings[side], self.thresholds[side]) for side in self.sides
        }
        if None in verdicts.values() and taken < 3 * self.samples:
            return Status.RUNNING
        for side, wall in verdicts.items():
            if wall is None:  # still split: the median decides
                wall = median(self.readings[side]) < self.thresholds[side]
            self.map.set_wall(self.pose.cell, self.pose.direction(side), wall)
            self._tell_misread(side, wall)
        return Status.SUCCESS

    def _tell_misread(self, side: str, wall: bool) -> None:
        """If the true distances would have given the other answer, tell the backend."""
        truths = self.truths[side]
        true_wall = median(truths) < self.thresholds[side]
        if true_wall != wall:
            read = median(self.readings[side])
            self.ctx.robot.misled(self.sides[side], read, median(truths), self.name)


def _verdict(readings: list[float], threshold: float) -> bool | None:
    """Wall (True) or opening (False) if enough readings agree, else None. Readings of
    nothing in range (255) must agree with the others too: a misread is 255 half the time,
    so a few in a row outvote one wall, though they say less than a distance does."""
    verdict = _agreed(readings, threshold)
    ranged = [r for r in readings if r < NOTHING_IN_RANGE_CM]
    if verdict is None or not ranged or _agreed(ranged, threshold) == verdict:
        return verdict
    return None


def _agreed(readings: list[float], threshold: float) -> bool | None:
    """Wall (True) or opening (False) if `AGREE` of the readings say so, else None."""
    walls = sum(r < threshold for r in readings)
    if walls >= AGREE * len(readings):
        return True
    if len(readings) - walls >= AGREE * len(readings):
        return False
    return None


def median(values: Sequence[float]) -> float:
    """The median of a few readings (statistics.median, without its cost at every tick)."""
    ordered = sorted(values)
    middle = len(ordered) // 2
    if len(ordered) % 2:
        return ordered[middle]
    return (ordered[middle - 1] + ordered[middle]) / 2
