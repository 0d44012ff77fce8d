"""`mazebot trials`: many seeded runs per maze, in parallel, summarised like the paper's Table 1.

Trial i (from 1) of a maze runs with seed `seed + i - 1`, so trial 1 is `mazebot run --seed
SEED` and any row can be replayed alone with its seed. The inputs are checked once, in this
process, before any trial starts.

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

    def run(self) -> TrialRow:
        """Run it, in a worker: `_run_trial`."""
        return _run_trial(self)

    def provenance(self) -> dict[str, Any]:
        return provenance(self.settings, self.params) | {"command": replay_command(self.settings)}

    def row(self, outcome: Outcome) -> TrialRow:
        turn = outcome.failed_at_turn
        if outcome.outcome in (*SUCCESSES, INTERRUPTED):
            turn = None  # the sim's referee reports the turns done even for an escape
        elif turn is None:
            turn = outcome.turns + 1  # the referee's convention: one more than those completed
        details = outcome.details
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
        )

    def fault(self, outcome: str, message: str) -> TrialRow:
        """A row without a result: `error`, `hung` or `crashed`, and how to reproduce it."""
        settings = self.settings
        command = replay_command(settings)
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
        )

    def error(self, message: str) -> TrialRow:
        return self.fault(ERROR, message)


def replay_command(settings: RunSettings) -> str:
    """The `mazebot run` command line that runs `settings` again (its trace aside)."""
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


def run_trials(
    base: RunSettings,
    mazes: Sequence[str | None],
    n: int,
    seed: int = 0,
    jobs: int = 1,
    progress: bool = True,
    on_row: Callable[[TrialRow], None] | None = None,
    trial_timeout_s: float | None = None,
    warn: Callable[[str], None] | None = None,
) -> list[TrialRow]:
    """Run `n` trials on each maze (None: the backend's default) and return the rows, ordered
    by maze (as given) and trial.

    `jobs` worker processes run them (0: one per CPU). A progress bar shows on stderr when
    `progress` is set and stderr is a terminal; `on_row` is called in this process with each
    row as it finishes, in the order they finish. A trial that takes longer than
    `trial_timeout_s` of wall-clock time (None: `default_trial_timeout_s` of the run's time
    limit) is `hung`. Bad input raises MazebotError before any trial, and the mazes' warnings
    go to `warn` once, before the first trial; Ctrl-C and SIGTERM
    raise TrialsInterrupted (mazebot.trial_workers) with the finished rows. `base.seed` and `base.trace` are not
    used: each trial has its own seed and no trace.
    """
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
    mazes = list(dict.fromkeys(mazes)) or [base.maze]
    # spawn: fresh interpreters, the same on every OS, and no fork of a process with threads
    context = multiprocessing.get_context("spawn")
    jobs = min(jobs, n * len(mazes))
    # they start up meanwhile
    idle: list[Worker[TrialRow]] = [Worker(context, trial_timeout_s) for _ in range(jobs)]
    try:
        params = check(base, mazes, warn)
        trials = [
            _Trial(
                replace(base, maze=maze, seed=seed + i, trace=None),
                _label(base, maze),
                i + 1,
                params[maze],
            )
            for maze in mazes
            for i in range(n)
        ]
        with terminate_as_interrupt(), progress_bar(len(trials), progress, on_row) as advance:
            return run_pool(trials, idle, advance)
    finally:
        stop_workers(idle)  # after bad input; run_pool has stopped those it had


def check(
    base: RunSettings,
    mazes: Sequence[str | None],
    warn: Callable[[str], None] | None = None,
) -> dict[str | None, dict[str, Any]]:
    """Load every input as a trial would (robot, tree, backend, each maze) and raise
    MazebotError at the first file with mistakes, telling the mazes' warnings to `warn`;
    the tree's resolved parameters on each maze (which fills its maze parameters)."""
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
    for maze in mazes:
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
