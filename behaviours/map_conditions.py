"""Conditions on the map and the pose: a wall on a side, the goal, cells seen, turns counted.

They read the blackboard only, never a sensor: SenseWalls has put what the sensors said
into the map, so choosing the next move costs nothing and is the same on every backend.
"""

from __future__ import annotations

from py_trees.common import Status

from mazebot.cell_map import DIRECTIONS, SIDE_CHOICES, CellMap, CellPose, robot_side
from mazebot.node import Leaf
from mazebot.ports import Entry, In, Port


def _status(ok: bool) -> Status:
    return Status.SUCCESS if ok else Status.FAILURE


def side_port(doc: str, choices: tuple[str, ...] = SIDE_CHOICES) -> tuple[Port, Port]:
    """The `side` a condition looks at, and the `hand` that `hand` and `away` name."""
    return (
        In("side", str, doc=doc, choices=choices),
        In("hand", str, "left", doc="the side `hand` means", choices=("left", "right")),
    )


class MapCondition(Leaf):
    """A condition on the map and the pose."""

    category = "condition"
    map: CellMap
    pose: CellPose


_MAP = Entry("map", CellMap, "the robot's map")
_POSE = Entry("pose", CellPose, "where the robot is")


class WallAt(MapCondition):
    """Succeed when the map has a wall on a side of the robot's cell (not when unknown)."""

    ports = (*side_port("front, left, right, back, hand or away"), _MAP, _POSE)
    side: str
    hand: str

    def update(self) -> Status:
        direction = self.pose.direction(robot_side(self.side, self.hand))
        return _status(self.map.wall(self.pose.cell, direction) is True)


class AtGoal(MapCondition):
    """Succeed when the robot's cell is a goal cell (or, for an exit goal, out of the maze)."""

    ports = (_MAP, _POSE)

    def update(self) -> Status:
        return _status(self.map.at_goal(self.pose.cell))


class Visited(MapCondition):
    """Succeed when the cell on a side (or `here`) has been entered at least `times` times.

    With `same_heading`, only entries with the robot's present heading count: a second one
    is a repeat of a move already made."""

    ports = (
        *side_port("here, front, left, right, back, hand or away", ("here", *SIDE_CHOICES)),
        In("times", int, 1, doc="at least this many times", low=1),
        In("same_heading", bool, False, doc="count only entries with the present heading"),
        _MAP,
        _POSE,
    )
    side: str
    hand: str
    times: int
    same_heading: bool

    def update(self) -> Status:
        pose = self.pose
        cell = (
            pose.cell if self.side == "here" else pose.next_cell(robot_side(self.side, self.hand))
        )
        where = f"cell {cell[0]},{cell[1]} entered"
        if self.same_heading:
            entries = self.map.arrivals.get((cell, pose.heading), 0)
            where += f" heading {DIRECTIONS[pose.heading]}"
        else:
            entries = self.map.visits.get(cell, 0)
        self.feedback_message = f"{where} {entries} time{'s' if entries != 1 else ''}"
        return _status(entries >= self.times)


class TurnCount(MapCondition):
    """Succeed when the robot's net quarter turns since the start equal a number.

    Left turns count +1, right ones -1: 0 is facing the start heading with every turn
    unwound (Pledge's test)."""

    ports = (In("equals", int, 0, doc="the count to match"), _POSE)
    equals: int

    def update(self) -> Status:
        return _status(self.pose.turns == self.equals)
