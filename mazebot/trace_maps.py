"""The robot's maps in the trace: each CellMap on a run's blackboard, written when it changed.

A map record is `{"map": {...CellMap.record(pose)..., "t": time, "entry": its blackboard
name}}`. The runner writes one after a tick whenever a map's `changes` counter moved since
the last record of it (a new wall, an opening, a visit), and the final map of each at the
end of the run, before the stop line, when it differs from the last one written (a turn
changes the pose, not the map). The pose written is the blackboard's CellPose: the entry
`pose` when there are several, else the only one.
"""

from __future__ import annotations

from typing import Any

from mazebot.blackboard import RunBlackboard
from mazebot.cell_map import CellMap, CellPose
from mazebot.trace import TraceWriter, rounded

POSE_ENTRY = "pose"
"""The CellPose written with the maps when the blackboard holds more than one."""
WHOLE_LISTS = frozenset({"walls", "open", "visits"})
"""The parts of a map record that hold whole numbers only (mazebot.cell_map.CellMap.record)."""


def _maps_and_pose(blackboard: RunBlackboard) -> tuple[dict[str, CellMap], CellPose | None]:
    """The blackboard's maps by entry name, and the pose to write with them."""
    entries = blackboard.snapshot()
    maps = {key: value for key, value in entries.items() if isinstance(value, CellMap)}
    poses = {key: value for key, value in entries.items() if isinstance(value, CellPose)}
    pose = poses.get(POSE_ENTRY) or next(iter(poses.values()), None)
    return maps, pose


class MapWriter:
    """Writes a run's maps into its trace when they change, and once more at the end."""

    def __init__(self, blackboard: RunBlackboard, trace: TraceWriter) -> None:
        self.blackboard = blackboard
        self.trace = trace
        self._seen: dict[str, tuple[CellMap, int]] = {}  # the map and its count, last written
        self._last: dict[str, dict[str, Any]] = {}  # the last record written, by entry

    def write_changed(self, t: float) -> None:
        """After a tick: a record of each map that changed since its last record."""
        if not self.blackboard.keys:
            return  # a tree with no blackboard entries has no map
        maps, pose = _maps_and_pose(self.blackboard)
        for key, cell_map in maps.items():
            seen = self._seen.get(key)
            if seen is None or seen[0] is not cell_map or seen[1] != cell_map.changes:
                self._write(key, cell_map, pose, t)

    def write_final(self, t: float | None) -> None:
        """At the end of the run: each map as it is now, unless its last record says so."""
        if not self.blackboard.keys or self.blackboard.closed:
            return
        maps, pose = _maps_and_pose(self.blackboard)
        for key, cell_map in maps.items():
            if cell_map.record(pose) != self._last.get(key):
                self._write(key, cell_map, pose, t)

    def _write(self, key: str, cell_map: CellMap, pose: CellPose | None, t: float | None) -> None:
        record = cell_map.record(pose)
        self._seen[key] = (cell_map, cell_map.changes)
        self._last[key] = record
        line = {**record, **({} if t is None else {"t": t}), "entry": key}
        # the lists of cells are whole numbers, thousands of them: only the rest is rounded
        line = {k: v if k in WHOLE_LISTS else rounded(v) for k, v in line.items()}
        self.trace.write({"map": line}, round_floats=False)
