"""Passage marks (Trémaux's chalk): mark the passage on a side of the robot's cell, and a
condition on how many marks a passage has.

A passage is the side between two cells, one mark a crossing; the marks live in the map's
`marks` (mazebot.cell_map.CellMap), so the trees that choose by them (trees/tremaux.yaml,
trees/hill_climb_backtrack.yaml) remember the junctions and the branches tried at each.
"""

from __future__ import annotations

from mazebot.behaviours.map_conditions import MapCondition, side_port
from py_trees.common import Status

from mazebot.cell_map import DIRECTIONS, CellMap, CellPose, robot_side
from mazebot.node import Leaf
from mazebot.ports import Entry, In


def _where(pose: CellPose, side: str, hand: str) -> tuple[tuple[int, int], int]:
    """The robot's cell and the compass direction of one of its sides."""
    return pose.cell, pose.direction(robot_side(side, hand))


def _passage(cell: tuple[int, int], direction: int) -> str:
    return f"passage {DIRECTIONS[direction]} of {cell[0]},{cell[1]}"


class MarkPassage(Leaf):
    """Mark the passage on a side of the robot's cell once more: a crossing of it.

    After a move, `back` is the passage the robot came through. Fails, marking nothing,
    where the map has a wall."""

    ports = (
        *side_port("front, left, right, back, hand or away"),
        Entry("map", CellMap, "the map whose marks it adds to"),
        Entry("pose", CellPose, "where the robot is"),
    )
    side: str
    hand: str
    map: CellMap
    pose: CellPose

    def update(self) -> Status:
        cell, direction = _where(self.pose, self.side, self.hand)
        if self.map.wall(cell, direction) is True:
            self.feedback_message = f"{_passage(cell, direction)} is a wall"
            return Status.FAILURE
        marks = self.map.mark(cell, direction)
        self.feedback_message = f"{_passage(cell, direction)} marked {marks}"
        return Status.SUCCESS


class Marks(MapCondition):
    """Succeed when the passage on a side of the robot's cell has fewer marks than `below`.

    `below: 1` is unmarked, `below: 2` marked at most once (Trémaux never enters a passage
    marked twice)."""

    ports = (
        *side_port("front, left, right, back, hand or away"),
        In("below", int, 1, doc="fewer marks than this", low=1),
        Entry("map", CellMap, "the robot's map"),
        Entry("pose", CellPose, "where the robot is"),
    )
    side: str
    hand: str
    below: int

    def update(self) -> Status:
        cell, direction = _where(self.pose, self.side, self.hand)
        marks = self.map.marks_at(cell, direction)
        self.feedback_message = f"{_passage(cell, direction)} has {marks} marks"
        return Status.SUCCESS if marks < self.below else Status.FAILURE
