"""The referee: watches the true robot and says when the run is over, and why.

It samples the robot at a fixed period of simulated time and judges:

- `escaped` (exit mazes) or `reached_goal` (mazes with goal cells): the robot's centre (its
  axle midpoint, the point of its pose) is out of the maze or in a goal cell
  (`Maze.is_escaped`);
- `collision`: the walls push the robot harder than `collision_force_n` for
  `collision_time_s` while it moves less than `collision_travel_cm` (a wall blocks it; a
  robot scraping along a wall is not stopped, and only its contact time is counted);
- `stuck`: in `stuck_time_s` the robot moved less than `stuck_distance_cm` and its
  headings spanned less than `stuck_turn_deg` (a robot turning in place to look about is
  not stuck: a checked turn and its completions can take longer than that; one pressed
  motionless against a wall, or spinning its wheels, is);
- `loop`: the robot entered the same cell with the same heading (rounded to 90 degrees)
  `loop_entries` times;
- with `goal_ends_run` off (a tree that ends its own run, `ends_own_run` in its file) in
  a maze with goal cells, reaching one does not end the run and no loop is judged: the tree's success ends
  it, `reached_goal` if the robot is then in a goal cell, else a false exit. The run's
  details then tell the goal's first arrival (`first_goal_s`) and the last leg from the
  start cell to a goal cell, the speed run of flood fill (`speed_run_cells`, the cells it
  entered, and `speed_run_s`, from the last moment in the start cell to the goal);
- `no_solution` (a maze with no path from the start to the goal): the robot has entered
  every cell reachable from the start, so it has seen there is no way on.

It follows the robot along the maze's route (`Maze.route`): progress is the highest route
index of the route cells it has entered, and the route turn it is at is 1 + the corners
(route cells where the direction of travel changes) before that index. The simulator
reports faults to it (`fault`: an incomplete turn, a misread that changed a decision), and
whether the robot recovered from them (`settle`: an incomplete turn completed before the
robot drove on); a failure's cause is the first fault not recovered from, else what its
outcome implies ("drift into a wall" for a collision or a stuck robot). A failure is at
the route turn of its cause: "failed at 2nd turn: incomplete turn (turned 23° of 90°,
slipped), then collision (blocked by a wall for 1.0 s) at 12.30 s". Past the last corner it
is "failed after the last (6th) turn".
"""

from __future__ import annotations

import math
from bisect import bisect_left
from dataclasses import dataclass
from typing import Any

from mazebot.maze import Maze, route_corners
from mazebot.maze_grid import Cell
from mazebot.outcome import turn_phrase
from mazebot.robot import Verdict

INCOMPLETE_TURN = "incomplete turn"
SENSOR_MISREAD = "sensor misread"
MAX_FAULTS = 100
"""The faults a run keeps (the first ones); the first not recovered from is the cause."""

SUCCESS_OUTCOMES = ("escaped", "reached_goal")
_WORDS = {"escaped": "escaped", "reached_goal": "reached the goal", "false_exit": "false exit"}
_DRIFT = "drift into a wall"
_CAUSE_WITHOUT_FAULT = {
    "collision": _DRIFT,
    "stuck": _DRIFT,
    "loop": "loop",
    "timeout": "timeout",
    "false_exit": "false exit",
}


@dataclass(frozen=True)
class Rules:
    """The referee's thresholds."""

    sample_period_s: float = 0.05
    collision_force_n: float = 1.0  # a sixth of the drive's grip on the paper's robot
    collision_time_s: float = 1.0
    collision_travel_cm: float = 2.0
    stuck_distance_cm: float = 2.0
    stuck_time_s: float = 10.0
    stuck_turn_deg: float = 45.0
    loop_entries: int = 4
    cell_margin_cm: float = 2.0  # a cell counts as entered this far inside it
    turn_check_min_deg: float = 45.0  # in-place turns of the wheels this large are checked
    turn_tolerance_deg: float = 10.0  # the body may turn this much less than the wheels
    goal_ends_run: bool = True  # off: the tree's success ends the run (its file's ends_own_run)


@dataclass
class _Legs:
    """The legs of a run from the start cell to a goal cell: when it was last in the start
    cell, the cells entered since, and the last leg that reached the goal."""

    from_s: float = 0.0
    cells: int = 0
    done: bool = False
    first_goal_s: float | None = None
    last: tuple[int, float] | None = None  # cells, seconds

    def at_start(self, time_s: float) -> None:
        """A sample in the start cell: a new leg begins from here."""
        self.from_s, self.cells, self.done = time_s, 0, False

    def entered(self, time_s: float, start: bool, goal: bool) -> None:
        """A cell entered: the start (a new leg), a goal cell (the leg's end), or another."""
        if start:
            self.cells, self.done = 0, False
            return
        self.cells += 1
        if goal and self.first_goal_s is None:
            self.first_goal_s = time_s
        if goal and not self.done:
            self.last, self.done = (self.cells, time_s - self.from_s), True

    def details(self) -> dict[str, Any]:
        found: dict[str, Any] = {"first_goal_s": self.first_goal_s}
        if self.last is not None:
            found |= {"speed_run_cells": self.last[0], "speed_run_s": round(self.last[1], 6)}
        return found


def fault_detail(fault: dict[str, Any]) -> str:
    """A fault's `what` as the parenthesis of a reason: 'turned 23° of 90°, slipped'."""
    what = str(fault["what"])
    head, _, tail = what.rpartition(" (")
    return f"{head}, {tail[:-1]}" if head and tail.endswith(")") else what


def _moved(since: tuple[float, ...], x: float, y: float) -> float:
    return math.hypot(x - since[1], y - since[2])


def _relative(since: tuple[float, float, float, float], heading_deg: float) -> float:
    """The heading as an angle from the one at `since` (deg, -180 to 180)."""
    return (heading_deg - since[3] + 180.0) % 360.0 - 180.0


def _where(x: float, y: float, heading_deg: float) -> dict[str, Any]:
    """A verdict's details: where the robot was."""
    return {"x_cm": round(x, 2), "y_cm": round(y, 2), "heading_deg": round(heading_deg, 1)}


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
        self.verdict: Verdict | None = None
        x, y, heading_deg = start
        self._pressed: tuple[float, float, float] | None = None  # since when, and where
        self.contact_s = 0.0  # time spent pressed against walls, blocked or scraping
        self._anchor = (0.0, x, y, heading_deg)  # since when, where and which way it is still
        self._span = (0.0, 0.0)  # the headings since the anchor, least and most, from its own
        self._cell: tuple[int, int] | None = None
        self.entries: dict[tuple[tuple[int, int], int], int] = {}
        self.route = maze.route()
        self._route_index = {cell: i for i, cell in enumerate(self.route)}
        self.corners = route_corners(self.route)  # the route of `maze.route_corners()`
        self.progress = 0  # the highest route index entered
        self.seen: set[Cell] = set()  # the cells entered
        self.path_cells = 0  # cells entered one after another: the path's length in cells
        unsolvable = not self.route and bool(maze.goal_cells or maze.exits)
        self._reachable = len(maze.reachable_cells()) if unsolvable else 0
        self.faults: list[dict[str, Any]] = []
        self._success = "reached_goal" if maze.goal_cells else "escaped"
        self._goal_ends = self.rules.goal_ends_run or not maze.goal_cells
        self._start_cell = maze.cell_of(x, y)
        self.legs = _Legs()

    @property
    def route_turns(self) -> int:
        """How many corners the route has: the turns a faultless run makes."""
        return len(self.corners)

    @property
    def route_cells(self) -> int:
        """The shortest path's length in cells: the cells it enters after the start."""
        return max(0, len(self.route) - 1)

    def route_turn(self) -> int:
        """The route turn the robot is at: 1 + the corners before its progress."""
        return 1 + bisect_left(self.corners, self.progress)

    def fault(self, kind: str, time_s: float, x: float, y: float, what: str, **keys: Any) -> None:
        """Record a fault the simulator knows of (until the verdict; the first MAX_FAULTS)."""
        if self.verdict is None and len(self.faults) < MAX_FAULTS:
            where = {"x_cm": round(x, 2), "y_cm": round(y, 2)}
            self.faults.append(
                {"kind": kind, "t": round(time_s, 6), "route_turn": self.route_turn()}
                | where
                | {"what": what, **keys}
            )

    def settle(self, kind: str, recovered: bool) -> None:
        """Judge the faults of a kind not judged yet: recovered from, or not."""
        for fault in self.faults:
            if fault["kind"] == kind:
                fault.setdefault("recovered", recovered)

    def observe(
        self, time_s: float, pose: tuple[float, float, float], wall_force_n: float
    ) -> Verdict | None:
        """Judge one sample: the pose (cm, cm, deg) and the walls' push on the robot (N)."""
        if self.verdict is not None:
            return self.verdict
        x, y, heading_deg = pose
        if self._goal_ends:
            escaped = self._escaped(time_s, x, y, heading_deg)
            if escaped is not None:
                return escaped
        elif self.maze.cell_of(x, y) == self._start_cell:
            self.legs.at_start(time_s)
        blocked = self._blocked(time_s, x, y, heading_deg, wall_force_n)
        if blocked is not None:
            return blocked
        return self._track(time_s, x, y, heading_deg)

    def _blocked(
        self, time_s: float, x: float, y: float, heading_deg: float, wall_force_n: float
    ) -> Verdict | None:
        """A collision or a stuck robot, else None."""
        r = self.rules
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
        anchor, turned = self._anchor, _relative(self._anchor, heading_deg)
        low, high = min(self._span[0], turned), max(self._span[1], turned)
        self._span = low, high
        if _moved(anchor, x, y) >= r.stuck_distance_cm or high - low >= r.stuck_turn_deg:
            self._anchor, self._span = (time_s, x, y, heading_deg), (0.0, 0.0)
        elif time_s - anchor[0] >= r.stuck_time_s - 1e-9:
            return self._fail(
                "stuck",
                time_s,
                _where(x, y, heading_deg),
                f"moved less than {r.stuck_distance_cm:g} cm and turned through less than"
                f" {r.stuck_turn_deg:g}° in {r.stuck_time_s:g} s",
            )
        return None

    def _track(self, time_s: float, x: float, y: float, heading_deg: float) -> Verdict | None:
        """Cell entries: route progress, and a loop when one repeats too often."""
        cell = self._entered_cell(x, y)
        if cell is None:
            return None
        self.progress = max(self.progress, self._route_index.get(cell, 0))
        self.path_cells += bool(self.seen)  # not the start cell, the first one entered
        self.seen.add(cell)
        if not self._goal_ends:
            self.legs.entered(time_s, cell == self._start_cell, cell in self.maze.goal_cells)
            return self._no_solution(time_s, x, y, heading_deg)
        no_solution = self._no_solution(time_s, x, y, heading_deg)
        if no_solution is not None:
            return no_solution
        key = (cell, round(heading_deg / 90.0) % 4)
        self.entries[key] = count = self.entries.get(key, 0) + 1
        if count < self.rules.loop_entries:
            return None
        heading = ("east", "north", "west", "south")[key[1]]
        return self._fail(
            "loop",
            time_s,
            {**_where(x, y, heading_deg), "cell": list(cell)},
            f"entered cell {cell} heading {heading} {count} times",
        )

    def _no_solution(self, time_s: float, x: float, y: float, heading_deg: float) -> Verdict | None:
        """`no_solution` once the robot has entered every cell reachable in a maze without a
        path to its goal, else None."""
        if self._reachable and len(self.seen) >= self._reachable:
            return self._end(
                "no_solution",
                time_s,
                {**_where(x, y, heading_deg), "reachable_cells": self._reachable},
                f"no_solution: saw all {self._reachable} reachable cells, no path to the goal,",
                0,
            )
        return None

    def run_details(self) -> dict[str, Any]:
        """What a run that ends itself adds to the verdict's details: the goal's first
        arrival and the last leg from the start to the goal (none for other runs)."""
        if self._goal_ends:
            return {}
        return self.legs.details()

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

    def judge_ending(
        self, ending: Verdict, time_s: float, pose: tuple[float, float, float]
    ) -> Verdict:
        """The runner's ending (a tree success, a tree failure, a timeout), judged."""
        if self.verdict is not None or ending.outcome in SUCCESS_OUTCOMES:
            return self.judge_end(time_s, pose)
        x, y, heading_deg = pose
        return self._fail(ending.outcome, time_s, _where(x, y, heading_deg), ending.reason)

    def _escaped(self, time_s: float, x: float, y: float, heading_deg: float) -> Verdict | None:
        if not self.maze.is_escaped(x, y):
            return None
        outcome = self._success
        return self._end(outcome, time_s, _where(x, y, heading_deg), _WORDS[outcome], 0)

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
        """A failure, explained by its cause: the first fault not recovered from, else what the
        outcome implies."""
        # a tree failure's `what` is its own reason ("the tree failed at ..."), no parentheses
        ending = what if outcome == "failed" else f"{_WORDS.get(outcome, outcome)} ({what})"
        first = next((f for f in self.faults if not f.get("recovered")), None)
        if first is not None:
            cause, detail, turn = first["kind"], fault_detail(first), first["route_turn"]
            story = f"{cause} ({detail}), then {ending}"
        else:
            cause = _CAUSE_WITHOUT_FAULT.get(outcome, "tree failure")
            detail, turn = ("" if cause == _DRIFT else what), self.route_turn()
            story = f"{cause}, then {ending}" if cause == _DRIFT else ending
        reason = f"failed {turn_phrase(turn, self.route_turns)}: {story}"
        details = {**details, "cause": cause, "cause_detail": detail}
        return self._end(outcome, time_s, details, reason, turn)

    def _end(
        self, outcome: str, time_s: float, details: dict[str, Any], reason: str, turn: int
    ) -> Verdict:
        self.verdict = Verdict(
            outcome=outcome,
            reason=f"{reason} at {time_s:.2f} s",
            time_s=round(time_s, 6),
            turn=turn,
            details=details,
        )
        return self.verdict
