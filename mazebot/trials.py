"""`mazebot trials`: many seeded runs of each tree on each maze, in parallel, summarised like
the paper's Table 1 and per tree and maze set (mazebot.maze_sets).

Every tree runs on every maze of every set, n trials each. Trial i (from 1) of a maze runs
with seed `seed + i - 1`, so trial 1 is `mazebot run --seed SEED` and any row can be
replayed alone with its seed (and a generated maze's spec as its --maze). The inputs are
checked once, in this process, before any trial starts.

Every trial runs in a worker process (one with --jobs 1; mazebot.trial_workers), each worker
one trial at a time, with a wall-clock limit. Whatever a trial does, the batch goes on and one
row says what went wrong, with the `mazebot run` command that reproduces it: `error` when the
trial raised, `hung` when it gave no result within the limit (its worker is killed),
`crashed` when its worker died. Ctrl-C and SIGTERM end the batch with the rows that finished
(TrialsInterrupted). The statistics of the rows are mazebot.trial_stats', their table and
JSON mazebot.trial_report's.
"""

from __future__ import annotations

import multiprocessing
import os
import shlex
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import yaml

from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.maze_params import maze_params
from mazebot.maze_sets import MazeEntry, MazeSet
from mazebot.outcome import SUCCESSES, Outcome
from mazebot.provenance import provenance
from mazebot.registry import default_registry
from mazebot.session import RunSettings, backend_options, check_maze, resolved_profile, run
from mazebot.trial_workers import (
    CRASHED,
    HUNG,
    INTERRUPTED,
    Worker,
    describe,
    progress_bar,
    run_pool,
    stop_workers,
    terminate_as_interrupt,
)

ESCAPED = "escaped"
REACHED_GOAL = "reached_goal"  # a maze's goal cells reached
ERROR = "error"  # the trial raised an exception
FAULTS = (ERROR, HUNG, CRASHED)
"""The outcomes of trials that gave no result: the batch is not all it should be."""


def default_trial_timeout_s(time_limit_s: float) -> float:
    """The wall-clock limit of a trial: twice the run's time limit, plus a minute to start.

    A run's time limit counts backend time: the simulator's runs much faster than the wall
    clock, the EV3's as fast, so only a trial that hangs comes near this."""
    return 2 * time_limit_s + 60


@dataclass(frozen=True)
class TrialRow:
    """One trial: the maze, its number (from 1) and seed, how the run ended and why, and
    what it takes to run it again (`provenance`, with its `command`)."""

    maze: str
    trial: int
    seed: int
    outcome: str  # an Outcome name (escaped, reached_goal, collision, ...), or error, hung, crashed
    reason: str
    time_s: float
    turns: int  # the tree's completed Turn actions
    distance_cm: float
    failed_at_turn: int | None = None  # the route turn (corner of the solution) of the cause
    reproduce: str | None = None  # for error, hung and crashed: the `mazebot run` command
    cause: str | None = None  # of a failure: incomplete turn, sensor misread, ... (the sim's)
    cause_detail: str | None = None
    slipped_turns: int = 0
    misreads: dict[str, int] = field(default_factory=dict)  # sensor -> misread readings
    route_turns: int | None = None  # the turns of the maze's solution path
    provenance: dict[str, Any] = field(default_factory=dict)  # mazebot.provenance, + command
    tree: str = ""  # the tree file
    maze_set: str = ""  # the --maze argument the maze came from (mazebot.maze_sets)
    path_cells: int | None = None  # cells entered one after another (the sim's referee)
    route_cells: int | None = None  # the same along the maze's shortest path
    path_ratio: float | None = None  # of a success: path_cells / route_cells
    speed_run_cells: int | None = None  # the last leg from the start to a goal cell (the sim's)
    speed_run_ratio: float | None = None  # of a success with one: speed_run_cells / route_cells

    @property
    def succeeded(self) -> bool:
        """Escaped, or reached the maze's goal."""
        return self.outcome in SUCCESSES

    @property
    def faulted(self) -> bool:
        """Whether the trial gave no result (error, hung, crashed)."""
        return self.outcome in FAULTS


@dataclass(frozen=True)
class _Trial:
    """What a worker needs for one trial."""

    settings: RunSettings
    maze: str  # the label of the maze in the rows
    trial: int
    params: dict[str, Any] = field(default_factory=dict)  # the tree's resolved parameters
    maze_set: str = ""
    replay_maze: str | None = None  # what the reproduce command's --maze names

    @property
    def command(self) -> str:
        """The `mazebot run` command that reproduces the trial."""
        return replay_command(self.settings, self.replay_maze)

    def run(self) -> TrialRow:
        """Run it, in a worker: `_run_trial`."""
        return _run_trial(self)

    def provenance(self) -> dict[str, Any]:
        return provenance(self.settings, self.params) | {"command": self.command}

    def row(self, outcome: Outcome) -> TrialRow:
        turn = outcome.failed_at_turn
        if outcome.outcome in (*SUCCESSES, INTERRUPTED):
            turn = None  # the sim's referee reports the turns done even for an escape
        elif turn is None:
            turn = outcome.turns + 1  # the referee's convention: one more than those completed
        details = outcome.details
        path, route = details.get("path_cells"), details.get("route_cells")
        speed_run = details.get("speed_run_cells")
        won = outcome.outcome in SUCCESSES
        return TrialRow(
            self.maze,
            self.trial,
            self.settings.seed,
            outcome.outcome,
            outcome.reason,
            round(outcome.time_s, 3),  # as `mazebot run --json` reports them
            outcome.turns,
            round(outcome.distance_cm, 1),
            turn,
            cause=details.get("cause"),
            cause_detail=details.get("cause_detail"),
            slipped_turns=int(details.get("slipped_turns", 0)),
            misreads=dict(details.get("misreads", {})),
            route_turns=details.get("route_turns"),
            provenance=self.provenance(),
            tree=self.settings.tree,
            maze_set=self.maze_set,
            path_cells=path,
            route_cells=route,
            path_ratio=_ratio(path, route) if won else None,
            speed_run_cells=speed_run,
            speed_run_ratio=_ratio(speed_run, route) if won else None,
        )

    def fault(self, outcome: str, message: str) -> TrialRow:
        """A row without a result: `error`, `hung` or `crashed`, and how to reproduce it."""
        settings = self.settings
        command = self.command
        return TrialRow(
            self.maze,
            self.trial,
            settings.seed,
            outcome,
            message,
            0.0,
            0,
            0.0,
            None,
            command,
            provenance=self.provenance(),
            tree=settings.tree,
            maze_set=self.maze_set,
        )

    def error(self, message: str) -> TrialRow:
        return self.fault(ERROR, message)


def _ratio(path: Any, route: Any) -> float | None:
    """path / route, to 4 places; None without both (another backend) or a route of 0."""
    if isinstance(path, int) and isinstance(route, int) and route > 0:
        return round(path / route, 4)
    return None


def replay_command(settings: RunSettings, maze: str | None = None) -> str:
    """The `mazebot run` command line that runs `settings` again (its trace aside); `maze`,
    when given, is its --maze (a generated maze's spec, which regenerates it)."""
    if maze is not None:
        settings = replace(settings, maze=maze)
    defaults = RunSettings(tree=settings.tree)
    args = ["mazebot", "run", settings.tree, "--seed", str(settings.seed)]
    for flag, name in (
        ("--backend", "backend"),
        ("--maze", "maze"),
        ("--cell-cm", "cell_cm"),
        ("--robot", "robot"),
        ("--scenario", "scenario"),
        ("--preset", "preset"),
        ("--address", "address"),
        ("--tick-s", "tick_s"),
        ("--time-limit-s", "time_limit_s"),
    ):
        value = getattr(settings, name)
        if value is not None and value != getattr(defaults, name):
            args += [flag, str(value)]
    for name, value in settings.overrides.items():
        args += ["--set", f"{name}={_yaml_scalar(value)}"]
    for key, number in settings.model.items():
        args += ["--model", f"{key}={number!r}"]
    return shlex.join(args)


def _yaml_scalar(value: Any) -> str:
    """A --set value as YAML text that reads back as the same value: '12' quoted, 1.0e+20."""
    text: str = yaml.safe_dump(value, default_flow_style=True, width=1_000_000)
    return text.removesuffix("\n").removesuffix("\n...")


MazeArg = str | None | MazeSet
"""A maze of run_trials: a file (None: the backend's default), or a set of them."""


def run_trials(
    base: RunSettings,
    mazes: Sequence[MazeArg],
    n: int,
    seed: int = 0,
    jobs: int = 1,
    progress: bool = True,
    on_row: Callable[[TrialRow], None] | None = None,
    trial_timeout_s: float | None = None,
    warn: Callable[[str], None] | None = None,
    trees: Sequence[str] = (),
) -> list[TrialRow]:
    """Run `n` trials of each tree (none: `base.tree`) on each maze and return the rows,
    ordered by tree, maze set, maze (as given) and trial.

    A maze is a file (None: the backend's default), its own set, or a MazeSet of several.
    `jobs` worker processes run them (0: one per CPU). A progress bar shows on stderr when
    `progress` is set and stderr is a terminal; `on_row` is called in this process with each
    row as it finishes, in the order they finish. A trial that takes longer than
    `trial_timeout_s` of wall-clock time (None: `default_trial_timeout_s` of the run's time
    limit) is `hung`. Bad input raises MazebotError before any trial, and the mazes' warnings
    go to `warn` once, before the first trial; Ctrl-C and SIGTERM raise TrialsInterrupted
    (mazebot.trial_workers) with the finished rows. `base.seed` and `base.trace` are not
    used: each trial has its own seed and no trace.
    """
    jobs, trial_timeout_s = _checked_counts(base, n, jobs, trial_timeout_s)
    sets = as_sets(base, mazes)
    trees = list(dict.fromkeys(trees)) or [base.tree]
    # spawn: fresh interpreters, the same on every OS, and no fork of a process with threads
    context = multiprocessing.get_context("spawn")
    jobs = min(jobs, n * len(trees) * sum(len(s.mazes) for s in sets))
    # they start up meanwhile
    idle: list[Worker[TrialRow]] = [Worker(context, trial_timeout_s) for _ in range(jobs)]
    try:
        params = check_all(base, trees, sets, warn)
        trials = [
            _Trial(
                replace(base, tree=tree, maze=entry.path, seed=seed + i, trace=None),
                entry.label,
                i + 1,
                params[tree, entry.path],
                maze_set.name,
                entry.replay,
            )
            for tree in trees
            for maze_set in sets
            for entry in maze_set.mazes
            for i in range(n)
        ]
        with terminate_as_interrupt(), progress_bar(len(trials), progress, on_row) as advance:
            return run_pool(trials, idle, advance)
    finally:
        stop_workers(idle)  # after bad input; run_pool has stopped those it had


def _checked_counts(
    base: RunSettings, n: int, jobs: int, trial_timeout_s: float | None
) -> tuple[int, float]:
    """The jobs (0: one per CPU) and the trial timeout (None: the default), checked."""
    if n < 1:
        raise MazebotError(f"the number of trials must be at least 1, got {n}")
    jobs = jobs or os.cpu_count() or 1
    if jobs < 0:
        raise MazebotError(f"the number of jobs must be 0 (one per CPU) or more, got {jobs}")
    if jobs > 1 and base.backend == "ev3":
        raise MazebotError("trials on one EV3 cannot run in parallel; use --jobs 1")
    if trial_timeout_s is None:
        trial_timeout_s = default_trial_timeout_s(base.time_limit_s)
    if not trial_timeout_s > 0:
        raise MazebotError(f"the trial timeout must be more than 0 s, got {trial_timeout_s}")
    return jobs, trial_timeout_s


def as_sets(base: RunSettings, mazes: Sequence[MazeArg]) -> list[MazeSet]:
    """The mazes as sets: a file (or None) its own set, named as its rows' maze."""
    sets: list[MazeSet] = []
    for maze in dict.fromkeys(mazes) or [base.maze]:
        if isinstance(maze, MazeSet):
            sets.append(maze)
        else:
            label = _label(base, maze)
            sets.append(MazeSet(label, (MazeEntry(maze, label, maze),)))
    return sets


def check_all(
    base: RunSettings,
    trees: Sequence[str],
    sets: Sequence[MazeSet],
    warn: Callable[[str], None] | None = None,
) -> dict[tuple[str, str | None], dict[str, Any]]:
    """`check` every tree on the mazes of every set; {(tree, maze): the tree's parameters}.
    Each maze's warnings are told once."""
    mazes = list(dict.fromkeys(entry.path for s in sets for entry in s.mazes))
    params: dict[tuple[str, str | None], dict[str, Any]] = {}
    for k, tree in enumerate(trees):
        found = check(replace(base, tree=tree), mazes, warn if k == 0 else None, backend=k == 0)
        params |= {(tree, maze): value for maze, value in found.items()}
    return params


def check(
    base: RunSettings,
    mazes: Sequence[str | None],
    warn: Callable[[str], None] | None = None,
    backend: bool = True,
) -> dict[str | None, dict[str, Any]]:
    """Load every input as a trial would (robot, tree, backend, each maze) and raise
    MazebotError at the first file with mistakes, telling the mazes' warnings to `warn`;
    the tree's resolved parameters on each maze (which fills its maze parameters).
    `backend` False skips building the backend on each maze (another tree did)."""
    registry = default_registry()
    profile = resolved_profile(base)
    compile_tree(base.tree, base.overrides, profile.sensor_names, registry)
    params: dict[str | None, dict[str, Any]] = {}
    for maze in mazes:  # a named maze also for backends that ignore it
        loaded = check_maze(replace(base, maze=maze), profile, warn)
        filled = maze_params(loaded) if loaded else None
        tree = compile_tree(base.tree, base.overrides, profile.sensor_names, registry, filled)
        params[maze] = dict(tree.params)
    factory = registry.backend(base.backend)
    for maze in mazes if backend else ():
        factory(backend_options(replace(base, maze=maze), profile)).close()
    return params


def _label(base: RunSettings, maze: str | None) -> str:
    return maze or base.scenario or "default"


def _run_trial(trial: _Trial) -> TrialRow:
    """One trial, in a worker; an exception becomes an `error` row."""
    try:
        return trial.row(run(trial.settings))
    except Exception as exc:  # one crash must not end the other trials
        return trial.error(describe(exc))
