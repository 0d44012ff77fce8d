"""The referee: watches the true robot and says when the run is over, and why.

It samples the robot at a fixed period of simulated time and judges:

- `escaped`: the robot's centre (its axle midpoint, the point of its pose) is out of the
  maze (`Maze.is_escaped`);
- `collision`: the walls push the robot harder than `collision_force_n` for
  `collision_time_s` while it moves less than `collision_travel_cm` (a wall blocks it; a
  robot scraping along a wall is not stopped, and only its contact time is counted);
- `stuck`: the robot moved less than `stuck_distance_cm` in `stuck_time_s`;
- `loop`: the robot entered the same cell with the same heading (rounded to 90 degrees)
  `loop_entries` times.

It also counts turns: each time the heading settles at least `turn_min_deg` away from the
last settled heading (one turn per 90 degrees). A failure happens at the turn the robot was
working on, one more than those it completed: "failed at 2nd turn: collision".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from mazebot.maze import Maze
from mazebot.robot import Verdict


@dataclass(frozen=True)
class Rules:
    """The referee's thresholds."""

    sample_period_s: float = 0.05
    collision_force_n: float = 1.0  # a sixth of the drive's grip on the paper's robot
    collision_time_s: float = 1.0
    collision_travel_cm: float = 2.0
    stuck_distance_cm: float = 2.0
    stuck_time_s: float = 10.0
    loop_entries: int = 4
    cell_margin_cm: float = 2.0  # a cell counts as entered this far inside it
    turn_min_deg: float = 45.0
    settle_rate_deg_s: float = 5.0  # slower than this, the heading has settled


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, ..., 21st."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def _moved(since: tuple[float, float, float], x: float, y: float) -> float:
    return math.hypot(x - since[1], y - since[2])


def _where(x: float, y: float, heading_deg: float) -> dict[str, Any]:
    """A verdict's details: where the robot was."""
    return {"x_cm": round(x, 2), "y_cm": round(y, 2), "heading_deg": round(heading_deg, 1)}


def angle_diff(a_deg: float, b_deg: float) -> float:
    """a - b, wrapped to [-180, 180)."""
    return (a_deg - b_deg + 180.0) % 360.0 - 180.0


class Referee:
    """Judges one run in one maze; `observe` it every `rules.sample_period_s`."""

    def __init__(
        self,
        maze: Maze,
        start: tuple[float, float, float],
        rules: Rules | None = None,
    ) -> None:
        self.maze = maze
        self.rules = rules or Rules()
        self.turns = 0
        self.verdict: Verdict | None = None
        x, y, heading_deg = start
        self._last_deg = heading_deg
        self._unwrapped_deg = self._settled_deg = 0.0  # turned since the start
        self._pressed: tuple[float, float, float] | None = None  # since when, and where
        self.contact_s = 0.0  # time spent pressed against walls, blocked or scraping
        self._anchor = (0.0, x, y)
        self._cell: tuple[int, int] | None = None
        self.entries: dict[tuple[tuple[int, int], int], int] = {}

    def observe(
        self, time_s: float, pose: tuple[float, float, float], wall_force_n: float
    ) -> Verdict | None:
        """Judge one sample: the pose (cm, cm, deg) and the walls' push on the robot (N)."""
        if self.verdict is not None:
            return self.verdict
        r = self.rules
        x, y, heading_deg = pose
        self._count_turns(heading_deg)
        escaped = self._escaped(time_s, x, y, heading_deg)
        if escaped is not None:
            return escaped
        if wall_force_n > r.collision_force_n:
            self.contact_s += r.sample_period_s
            if self._pressed is None or _moved(self._pressed, x, y) >= r.collision_travel_cm:
                self._pressed = (time_s, x, y)
            elif time_s - self._pressed[0] >= r.collision_time_s - 1e-9:
                return self._fail(
                    "collision",
                    time_s,
                    {**_where(x, y, heading_deg), "force_n": round(wall_force_n, 2)},
                    f"blocked by a wall for {time_s - self._pressed[0]:.1f} s",
                )
        else:
            self._pressed = None
        if _moved(self._anchor, x, y) >= r.stuck_distance_cm:
            self._anchor = (time_s, x, y)
        elif time_s - self._anchor[0] >= r.stuck_time_s - 1e-9:
            return self._fail(
                "stuck",
                time_s,
                _where(x, y, heading_deg),
                f"moved less than {r.stuck_distance_cm:g} cm in {r.stuck_time_s:g} s",
            )
        cell = self._entered_cell(x, y)
        if cell is not None:
            key = (cell, round(heading_deg / 90.0) % 4)
            self.entries[key] = count = self.entries.get(key, 0) + 1
            if count >= r.loop_entries:
                heading = ("east", "north", "west", "south")[key[1]]
                return self._fail(
                    "loop",
                    time_s,
                    {**_where(x, y, heading_deg), "cell": list(cell)},
                    f"entered cell {cell} heading {heading} {count} times",
                )
        return None

    def judge_end(self, time_s: float, pose: tuple[float, float, float]) -> Verdict:
        """The tree has ended the run: escaped if the robot is out, else a false exit."""
        if self.verdict is not None:
            return self.verdict
        x, y, heading_deg = pose
        escaped = self._escaped(time_s, x, y, heading_deg)
        if escaped is not None:
            return escaped
        cell = self.maze.cell_of(x, y)
        return self._fail(
            "false_exit",
            time_s,
            {**_where(x, y, heading_deg), "cell": list(cell) if cell else None},
            f"the tree stopped, taking the robot to be out, in cell {cell}",
        )

    def _escaped(self, time_s: float, x: float, y: float, heading_deg: float) -> Verdict | None:
        if not self.maze.is_escaped(x, y):
            return None
        return self._end(
            "escaped", time_s, _where(x, y, heading_deg), f"escaped after {self.turns} turns"
        )

    def _count_turns(self, heading_deg: float) -> None:
        r = self.rules
        step = angle_diff(heading_deg, self._last_deg)
        self._last_deg = heading_deg
        self._unwrapped_deg += step  # so that a 270 degree turn is not a 90 the other way
        if abs(step) < r.settle_rate_deg_s * r.sample_period_s:
            change = abs(self._unwrapped_deg - self._settled_deg)
            if change >= r.turn_min_deg:
                self.turns += max(1, round(change / 90.0))
                self._settled_deg = self._unwrapped_deg

    def _entered_cell(self, x: float, y: float) -> tuple[int, int] | None:
        """The cell the robot has just entered (well inside it), else None."""
        cell = self.maze.cell_of(x, y)
        if cell is None or cell == self._cell:
            return None
        cx, cy = self.maze.cell_centre(*cell)
        inner = self.maze.cell_cm / 2.0 - self.rules.cell_margin_cm
        if abs(x - cx) > inner or abs(y - cy) > inner:
            return None
        self._cell = cell
        return cell

    def _fail(self, outcome: str, time_s: float, details: dict[str, Any], what: str) -> Verdict:
        turn = self.turns + 1
        return self._end(
            outcome, time_s, details, f"failed at {ordinal(turn)} turn: {outcome} ({what})", turn
        )

    def _end(
        self,
        outcome: str,
        time_s: float,
        details: dict[str, Any],
        reason: str,
        turn: int | None = None,
    ) -> Verdict:
        self.verdict = Verdict(
            outcome=outcome,
            reason=f"{reason} at {time_s:.2f} s",
            time_s=round(time_s, 6),
            turn=self.turns if turn is None else turn,
            details=details,
        )
        return self.verdict
