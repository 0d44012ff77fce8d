"""The statistics of `mazebot trials`' rows, per tree and maze (Table 1's) and per tree and
maze set: the success rate with its Wilson interval, the spreads or quartiles over the
successes, and the causes of the failures."""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from mazebot.stats import Spread, wilson_interval
from mazebot.trials import TrialRow


@dataclass(frozen=True)
class MazeSummary:
    """The trials of one maze: the success rate with its 95% Wilson interval, and the
    spread of escape time, turns and path length over the escapes."""

    maze: str
    n: int
    successes: int
    success_rate: float
    interval: tuple[float, float]
    time_s: Spread | None
    turns: Spread | None
    distance_cm: Spread | None
    failures: dict[str, int]  # outcome name -> count, for every outcome but a success
    outcomes: dict[str, int] = field(default_factory=dict)  # of the successes: escaped, ...
    causes: list[CauseGroup] = field(default_factory=list)  # the cause table, Table 1's shape
    cause_grid: dict[str, dict[str, int]] = field(default_factory=dict)  # cause -> turn -> n
    tree: str = ""
    maze_set: str = ""


@dataclass(frozen=True)
class CauseGroup:
    """The trials with one result, cause and route turn: a row of the cause table."""

    result: str  # success, or the outcome of a failure
    cause: str | None
    turn: int | None  # the route turn of the cause
    trials: list[int]

    @property
    def count(self) -> int:
        return len(self.trials)


def summarise(rows: Sequence[TrialRow]) -> list[MazeSummary]:
    """One summary per tree, maze set and maze, in the order they first appear in the rows."""
    by_maze: dict[tuple[str, str, str], list[TrialRow]] = {}
    for row in rows:
        by_maze.setdefault((row.tree, row.maze_set, row.maze), []).append(row)
    return [_summary(key[2], trials, *key[:2]) for key, trials in by_maze.items()]


def _summary(maze: str, rows: list[TrialRow], tree: str = "", maze_set: str = "") -> MazeSummary:
    wins = [r for r in rows if r.succeeded]
    failures = Counter(r.outcome for r in rows if not r.succeeded)
    return MazeSummary(
        maze=maze,
        n=len(rows),
        successes=len(wins),
        success_rate=len(wins) / len(rows),
        interval=wilson_interval(len(wins), len(rows)),
        time_s=Spread.of(r.time_s for r in wins),
        turns=Spread.of(r.turns for r in wins),
        distance_cm=Spread.of(r.distance_cm for r in wins),
        failures=_by_count(failures),
        outcomes=_by_count(Counter(r.outcome for r in wins)),
        causes=cause_groups(rows),
        cause_grid=cause_grid(rows),
        tree=tree,
        maze_set=maze_set,
    )


def _by_count(counts: Counter[str]) -> dict[str, int]:
    return dict(sorted(counts.items(), key=lambda item: (-item[1], item[0])))


def cause_groups(rows: Sequence[TrialRow]) -> list[CauseGroup]:
    """The trials grouped by (result, cause, route turn): the successes (one group), then
    the failures, the most frequent group first (ties: the one with the earlier trial)."""
    groups: dict[tuple[str, str | None, int | None], list[int]] = {}
    for row in rows:
        key = ("success", None, None) if row.succeeded else _failure_key(row)
        groups.setdefault(key, []).append(row.trial)
    found = [CauseGroup(*key, trials) for key, trials in groups.items()]
    return sorted(found, key=lambda g: (g.result != "success", -g.count, g.trials[0]))


def _failure_key(row: TrialRow) -> tuple[str, str | None, int | None]:
    return (row.outcome, row.cause, None if row.faulted else row.failed_at_turn)


UNTURNED = "-"
"""The cause grid's column of failures without a route turn."""


def cause_grid(rows: Sequence[TrialRow]) -> dict[str, dict[str, int]]:
    """{cause: {route turn: failures}} with every turn 1 to the last one seen (or the
    route's), '-' for failures without a turn when there are any, and 'all'. A failure
    without a cause counts under its outcome."""
    failed = [r for r in rows if not r.succeeded]
    last = max([r.failed_at_turn or 0 for r in failed] + [r.route_turns or 0 for r in rows])
    columns = [str(k) for k in range(1, last + 1)]
    if any(r.failed_at_turn is None or r.faulted for r in failed):
        columns.append(UNTURNED)
    grid: dict[str, dict[str, int]] = {}
    for row in failed:
        line = grid.setdefault(row.cause or row.outcome, dict.fromkeys([*columns, "all"], 0))
        turn = None if row.faulted else row.failed_at_turn
        line[UNTURNED if turn is None else str(turn)] += 1
        line["all"] += 1
    return dict(sorted(grid.items(), key=lambda item: (-item[1]["all"], item[0])))


# -- per tree and maze set


@dataclass(frozen=True)
class Quartiles:
    """The median and quartiles of some values (`n` of them)."""

    n: int
    q1: float
    median: float
    q3: float

    @classmethod
    def of(cls, values: Iterable[float | None]) -> Quartiles | None:
        """The quartiles of the values that are not None, or None when there are none."""
        data = sorted(float(v) for v in values if v is not None)
        if not data:
            return None
        if len(data) == 1:
            return cls(1, data[0], data[0], data[0])
        q1, median, q3 = statistics.quantiles(data, n=4, method="inclusive")
        return cls(len(data), q1, median, q3)


@dataclass(frozen=True)
class GroupSummary:
    """The trials of one tree on one maze set: the success rate with its 95% Wilson
    interval; over the successes, the quartiles of the path in cells, of its ratio to the
    shortest path and of the time; the failures' causes, and the trials without a result;
    and, where the runs had a speed run (flood fill), the quartiles of its ratio."""

    tree: str
    maze_set: str
    mazes: int
    n: int
    successes: int
    success_rate: float
    interval: tuple[float, float]
    path_cells: Quartiles | None
    path_ratio: Quartiles | None
    time_s: Quartiles | None
    causes: dict[str, int]  # of the failures: cause (else outcome) -> count
    faults: int  # error, hung, crashed
    speed_run_ratio: Quartiles | None = None  # of the successes with a speed run (flood fill)


def group_summaries(rows: Sequence[TrialRow]) -> list[GroupSummary]:
    """One summary per tree and maze set, in the order they first appear in the rows."""
    groups: dict[tuple[str, str], list[TrialRow]] = {}
    for row in rows:
        groups.setdefault((row.tree, row.maze_set or row.maze), []).append(row)
    return [_group(tree, name, trials) for (tree, name), trials in groups.items()]


def _group(tree: str, maze_set: str, rows: list[TrialRow]) -> GroupSummary:
    wins = [r for r in rows if r.succeeded]
    return GroupSummary(
        tree=tree,
        maze_set=maze_set,
        mazes=len({r.maze for r in rows}),
        n=len(rows),
        successes=len(wins),
        success_rate=len(wins) / len(rows),
        interval=wilson_interval(len(wins), len(rows)),
        path_cells=Quartiles.of(r.path_cells for r in wins),
        path_ratio=Quartiles.of(r.path_ratio for r in wins),
        time_s=Quartiles.of(r.time_s for r in wins),
        causes=_by_count(Counter(r.cause or r.outcome for r in rows if not r.succeeded)),
        faults=sum(r.faulted for r in rows),
        speed_run_ratio=Quartiles.of(r.speed_run_ratio for r in wins),
    )
