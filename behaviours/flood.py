"""Flood fill's nodes: the flood (one computation, as a planner is in Nav2) and the
conditions and counts a tree chooses its moves by.

`Flood` writes the distances of every cell to a target (the goal cells, the start, or an
exit: out of the maze) into a blackboard entry; `Downhill` says whether the neighbour on a
side (or outside, toward an exit) is one step closer through an opening; `AtTarget` whether
the robot is in a target cell (or out of the maze); `PathProven` whether
the map already holds a shortest path; `DownhillCells` counts the cells straight ahead that
go downhill one after another, for one long drive of a speed run.
"""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from mazebot.cell_map import STEPS, CellMap, CellPose, check_goal, parse_cell, parse_goal
from mazebot.errors import MazebotError
from mazebot.flood import Distances, flood, passable, proven
from mazebot.maze_grid import Cell
from mazebot.node import Leaf
from mazebot.ports import Entry, In, KeyRef, Out

_MAP = Entry("map", CellMap, "the robot's map")
_POSE = Entry("pose", CellPose, "where the robot is")
_DISTANCES = Entry("distances", Distances, "a flood's distances to its target")
_TARGET_DOC = "exit (out of the maze), centre, or cells 'COL,ROW COL,ROW'"


def target_cells(
    text: str, maze_map: CellMap, node: str, port: str = "target"
) -> frozenset[Cell] | str:
    """The cells a `target` port (or another, `port`) names in the map's maze, or EXIT; a
    cell outside the maze is an error (the maze's size is known only when the map is)."""
    try:
        return parse_goal(text, (maze_map.cols, maze_map.rows))
    except ValueError as exc:
        raise MazebotError(f"{node}: port '{port}': {exc}") from None


def downhill(distances: Distances, maze_map: CellMap, cell: Cell, direction: int) -> bool:
    """Whether the step from `cell` toward `direction` is open (or unknown, for a flood that
    counts unknown walls open) and comes one cell closer to the target (out of the maze, for
    a flood toward an exit)."""
    leave = distances.leaves
    here = distances.of(cell)
    if not here or not passable(maze_map, cell, direction, distances.unknown_open, leave):
        return False
    dx, dy = STEPS[direction]
    return distances.of((cell[0] + dx, cell[1] + dy)) == here - 1


def _same(seen: tuple[object, ...], before: tuple[object, ...]) -> bool:
    """The same map object (kept, so its id is not reused) and the same state of it."""
    return bool(before) and seen[0] is before[0] and seen[1:] == before[1:]


def _status(ok: bool) -> Status:
    return Status.SUCCESS if ok else Status.FAILURE


class Flood(Leaf):
    """Flood the map from target cells (outside, for an exit): each cell's distance, in cells.

    Unknown walls count as open (`unknown: open`, to explore by) or as walls (`unknown:
    wall`, the known paths a speed run takes). It floods again only when a wall (or, for
    `unknown: wall`, an opening) has been seen since its last flood."""

    ports = (
        In("target", str, "centre", doc=_TARGET_DOC, form=check_goal),
        In("unknown", str, "open", doc="what an unseen wall counts as", choices=("open", "wall")),
        _MAP,
        Entry("distances", Distances, "the distances it writes", "out"),
    )
    target: str
    unknown: str
    map: CellMap

    def __init__(self, name: str, values: dict[str, Any]) -> None:
        super().__init__(name, values)
        self._flooded: tuple[object, ...] = ()  # what the last flood was of
        self._distances: Distances | None = None

    def update(self) -> Status:
        seen = (self.map, self.target, self.unknown, self._walls())
        if self._distances is None or not _same(seen, self._flooded):
            targets = target_cells(self.target, self.map, self.name)
            self._distances = flood(self.map, targets, self.unknown == "open")
            self._flooded = seen
        self.write("distances", self._distances)
        self.feedback_message = f"{len(self._distances.cells)} cells reach the target"
        return Status.SUCCESS

    def _walls(self) -> frozenset[object]:
        """What the flood depends on: the walls seen, and with unknown walls counted walls,
        the openings seen too."""
        known = self.map.walls.items()
        if self.unknown == "open":
            return frozenset(edge for edge, wall in known if wall)
        return frozenset(known)


class AtTarget(Leaf):
    """Succeed when the robot's cell is one of the flood's target cells (or out, for an exit)."""

    category = "condition"
    ports = (_DISTANCES, _POSE)
    distances: Distances
    pose: CellPose

    def update(self) -> Status:
        return _status(self.distances.reached(self.pose.cell))


class Downhill(Leaf):
    """Succeed when the neighbour on a side is open and one step closer to the target.

    An unknown wall counts as open where the flood counts it so (`unknown: open`), unless
    `seen` asks for a side the map has seen open (behind the start, where no sensor looked)."""

    category = "condition"
    ports = (
        In(
            "side",
            str,
            doc="front, left, right or back",
            choices=("front", "left", "right", "back"),
        ),
        In("seen", bool, False, doc="only through a side the map has seen open"),
        _DISTANCES,
        _MAP,
        _POSE,
    )
    side: str
    seen: bool
    distances: Distances
    map: CellMap
    pose: CellPose

    def update(self) -> Status:
        cell, direction = self.pose.cell, self.pose.direction(self.side)
        if self.seen and self.map.wall(cell, direction) is not False:
            return Status.FAILURE
        return _status(downhill(self.distances, self.map, cell, direction))


class PathProven(Leaf):
    """Succeed when the map holds a shortest path from `start` to `goal`.

    No unknown wall could open a shorter one: the flood over known openings reaches the
    start as soon as the one with unknown walls open. Worked out again when the map changes."""

    category = "condition"
    ports = (
        In("start", str, "0,0", doc="the start cell COL,ROW", form=parse_cell),
        In("goal", str, "centre", doc=_TARGET_DOC, form=check_goal),
        _MAP,
    )
    start: str
    goal: str
    map: CellMap

    def __init__(self, name: str, values: dict[str, Any]) -> None:
        super().__init__(name, values)
        self._checked: tuple[object, ...] = ()
        self._proven = False

    def update(self) -> Status:
        seen = (self.map, self.start, self.goal, self.map.changes)  # cheap: ticked reactively
        if not _same(seen, self._checked):
            goal = target_cells(self.goal, self.map, self.name, "goal")
            self._proven = proven(self.map, parse_cell(self.start), goal)
            self._checked = seen
        return _status(self._proven)


class DownhillCells(Leaf):
    """Count the cells straight ahead that go downhill one after another, into an entry.

    The count is how far one drive may go on a speed run; fails when the front is not
    downhill."""

    ports = (
        In("most", int, 16, doc="count at most this many", low=1),
        _DISTANCES,
        _MAP,
        _POSE,
        Out("cells", int, doc="the entry the count goes to", default=KeyRef("run_cells")),
    )
    most: int
    distances: Distances
    map: CellMap
    pose: CellPose

    def update(self) -> Status:
        cell, direction = self.pose.cell, self.pose.heading
        dx, dy = STEPS[direction]
        count = 0
        while count < self.most and downhill(self.distances, self.map, cell, direction):
            cell = (cell[0] + dx, cell[1] + dy)
            count += 1
        self.feedback_message = f"{count} cells straight ahead"
        if count:
            self.write("cells", count)
        return _status(count > 0)
