"""`mazebot trials`: many seeded runs per maze, in parallel, summarised like the paper's Table 1.

Trial i (from 1) of a maze runs with seed `seed + i - 1`, so trial 1 is `mazebot run --seed
SEED` and any row can be replayed alone with its seed. The inputs are checked once, in this
process, before any trial starts.

Every trial runs in a worker process (one with --jobs 1), each worker one trial at a time,
with a wall-clock limit. Whatever a trial does, the batch goes on and one row says what
went wrong, with the `mazebot run` command that reproduces it: `error` when the trial
raised, `hung` when it gave no result within the limit (its worker is killed),
`crashed` when its worker died; a new worker takes the place of a dead one. Ctrl-C and
SIGTERM end the batch with the rows that finished: the workers end their runs at the next
tick (the motors stopped first), and those that do not within STOP_GRACE_S are killed. The
robot of a trial whose worker was killed is stopped through a backend built anew, since a
real robot keeps its last command.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import shlex
import signal
import threading
import time
import traceback
from collections import Counter, deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from dataclasses import asdict, dataclass, field, replace
from multiprocessing.connection import Connection, wait
from multiprocessing.context import SpawnContext, SpawnProcess
from typing import Any

import yaml

from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.maze import load_maze
from mazebot.outcome import SUCCESSES, Outcome, ordinal
from mazebot.provenance import provenance
from mazebot.registry import default_registry
from mazebot.session import RunSettings, backend_options, resolved_profile, run
from mazebot.stats import Spread, wilson_interval

ESCAPED = "escaped"
REACHED_GOAL = "reached_goal"  # a maze's goal cells reached
INTERRUPTED = "interrupted"
ERROR = "error"  # the trial raised an exception
HUNG = "hung"  # no result within the wall-clock limit: its worker was killed
CRASHED = "crashed"  # its worker process died
FAULTS = (ERROR, HUNG, CRASHED)
"""The outcomes of trials that gave no result: the batch is not all it should be."""

STOP_GRACE_S = 0.5
"""After Ctrl-C or SIGTERM, how long the workers have to end their runs before they are
killed (a run ends at its next tick)."""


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


class TrialsInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM stopped the trials; `rows` holds those that finished."""

    def __init__(self, rows: list[TrialRow]) -> None:
        super().__init__(f"trials interrupted after {len(rows)} finished")
        self.rows = rows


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


@dataclass(frozen=True)
class _Trial:
    """What a worker needs for one trial."""

    settings: RunSettings
    maze: str  # the label of the maze in the rows
    trial: int
    params: dict[str, Any] = field(default_factory=dict)  # the tree's resolved parameters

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
) -> list[TrialRow]:
    """Run `n` trials on each maze (None: the backend's default) and return the rows, ordered
    by maze (as given) and trial.

    `jobs` worker processes run them (0: one per CPU). A progress bar shows on stderr when
    `progress` is set and stderr is a terminal; `on_row` is called in this process with each
    row as it finishes, in the order they finish. A trial that takes longer than
    `trial_timeout_s` of wall-clock time (None: `default_trial_timeout_s` of the run's time
    limit) is `hung`. Bad input raises MazebotError before any trial; Ctrl-C and SIGTERM
    raise TrialsInterrupted with the finished rows. `base.seed` and `base.trace` are not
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
    idle = [_Worker(context, trial_timeout_s) for _ in range(jobs)]  # they start up meanwhile
    try:
        params = check(base, mazes)
        trials = [
            _Trial(
                replace(base, maze=maze, seed=seed + i, trace=None),
                _label(base, maze),
                i + 1,
                params,
            )
            for maze in mazes
            for i in range(n)
        ]
        with _terminate_as_interrupt(), _progress_bar(len(trials), progress, on_row) as advance:
            return _run_pool(trials, idle, advance)
    finally:
        _stop_workers(idle)  # after bad input; _run_pool has stopped those it had


def check(base: RunSettings, mazes: Sequence[str | None]) -> dict[str, Any]:
    """Load every input as a trial would (robot, tree, backend, each maze) and raise
    MazebotError at the first file with mistakes; the tree's resolved parameters."""
    registry = default_registry()
    profile = resolved_profile(base)
    tree = compile_tree(base.tree, base.overrides, profile.sensor_names, registry)
    factory = registry.backend(base.backend)
    for maze in mazes:
        if maze is not None:
            load_maze(maze)  # also for backends that ignore the maze
        factory(backend_options(replace(base, maze=maze), profile)).close()
    return dict(tree.params)


def _label(base: RunSettings, maze: str | None) -> str:
    return maze or base.scenario or "default"


def _run_trial(trial: _Trial) -> TrialRow:
    """One trial, in a worker; an exception becomes an `error` row."""
    try:
        return trial.row(run(trial.settings))
    except Exception as exc:  # one crash must not end the other trials
        return trial.error(_describe(exc))


def _describe(exc: BaseException) -> str:
    """'TypeError: message (at file.py:12)', the place being the innermost frame."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


# -- the worker processes

_READY = "ready"
"""What a worker sends once it has started up: its first trial's time starts then."""


def _work(conn: Connection) -> None:
    """A worker process: run each trial that comes through `conn`, send its row back, and
    end when the parent closes its end."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the runner's, during a run
    with suppress(Exception):  # discover the nodes while the parent checks the inputs
        default_registry()  # (a failure shows in the first trial's row)
    try:
        conn.send(_READY)
        while True:
            trial = conn.recv()
            conn.send(_run_trial(trial))
    except (EOFError, OSError, KeyboardInterrupt):  # the parent is done, or gone
        pass


class _Worker:
    """A worker process, its pipe, and the trial it runs: one at a time, within a deadline."""

    def __init__(self, context: SpawnContext, timeout_s: float) -> None:
        self.context = context
        self.conn, theirs = context.Pipe()
        self.process: SpawnProcess = context.Process(target=_work, args=(theirs,), daemon=True)
        self.timeout_s = timeout_s
        self.index = -1  # of the trial it runs, in the batch
        self.trial: _Trial | None = None
        self.deadline = math.inf
        with _ctrl_c_ignored():
            self.process.start()
        theirs.close()

    def give(self, index: int, trial: _Trial) -> None:
        """Start the trial (a worker that is still starting up starts it when it is ready,
        and its time with it); a worker that has died meanwhile shows in `result`."""
        self.index, self.trial = index, trial
        self.deadline = time.monotonic() + self.timeout_s
        with suppress(OSError):
            self.conn.send(trial)

    def result(self, now: float) -> TrialRow | None:
        """Its trial's row once it has one (the worker's, or `crashed` or `hung`), which
        leaves it idle."""
        trial = self.trial
        assert trial is not None, "an idle worker has no result"
        row = self._row(trial, now)
        if row is not None:
            self.trial = None
        return row

    def _row(self, trial: _Trial, now: float) -> TrialRow | None:
        if self.conn.poll():
            with suppress(EOFError, OSError):  # else it died: the pipe closed
                row: TrialRow | str = self.conn.recv()
                if not isinstance(row, str):
                    return row
                self.deadline = now + self.timeout_s  # _READY: started up, the trial starts
                return None
        elif self.process.is_alive():
            if now < self.deadline:
                return None
            self.kill()
            return trial.fault(
                HUNG,
                f"no result within {self.timeout_s:g} s of wall-clock time (--trial-timeout-s), "
                f"so its worker was killed: a node's tick may hang{_stop_robot(trial)}",
            )
        self.process.join()
        how = _exit_status(self.process.exitcode)
        return trial.fault(
            CRASHED, f"the worker process died ({how}) during the trial{_stop_robot(trial)}"
        )

    def kill(self) -> None:
        self.process.kill()
        self.process.join()


def _exit_status(code: int | None) -> str:
    if code is not None and code < 0:
        return f"killed by {signal.Signals(-code).name}"
    return f"exit status {code}"


def _stop_robot(trial: _Trial) -> str:
    """Stop the robot of a trial whose worker died or was killed, through a backend built
    anew: '' or why that failed, as the end of the row's reason."""
    settings = trial.settings
    try:
        options = backend_options(settings, resolved_profile(settings))
        robot = default_registry().backend(settings.backend)(options)
        try:
            robot.stop()
        finally:
            robot.close()
    except Exception as exc:
        return f"; the robot could not be stopped: {_describe(exc)}"
    return ""


def _run_pool(
    trials: list[_Trial], idle: list[_Worker], advance: Callable[[TrialRow], None]
) -> list[TrialRow]:
    """Run the trials in the `idle` workers, each given its next trial when it has finished
    one; a dead or killed worker is replaced by a new one."""
    jobs, context, timeout_s = len(idle), idle[0].context, idle[0].timeout_s
    pending = deque(range(len(trials)))
    rows: dict[int, TrialRow] = {}
    busy: list[_Worker] = []
    try:
        while pending or busy:
            while pending and len(busy) < jobs:
                worker = idle.pop() if idle else _Worker(context, timeout_s)
                worker.give(index := pending.popleft(), trials[index])
                busy.append(worker)
            _wait_for_any(busy)
            now = time.monotonic()
            for worker in list(busy):
                row = worker.result(now)
                if row is None:
                    continue
                if row.outcome == INTERRUPTED:  # a worker's runner caught a signal
                    raise KeyboardInterrupt
                rows[worker.index] = row
                advance(row)
                busy.remove(worker)
                if worker.process.is_alive():
                    idle.append(worker)
    except KeyboardInterrupt:
        raise TrialsInterrupted([rows[i] for i in sorted(rows)]) from None
    finally:
        with _signals_ignored():  # a second Ctrl-C must not leave workers behind
            _stop_workers(busy + idle)
    return [rows[i] for i in range(len(trials))]


def _wait_for_any(workers: list[_Worker]) -> None:
    """Until a worker sends a row or dies, or the first deadline passes."""
    timeout = max(0.0, min(w.deadline for w in workers) - time.monotonic())
    wait([w.conn for w in workers] + [w.process.sentinel for w in workers], timeout)


def _stop_workers(workers: list[_Worker]) -> None:
    """Stop them all: SIGTERM (an idle worker ends; the runner of a busy one stops the
    robot and ends the run at its next tick), then, after STOP_GRACE_S, kill those still
    running and stop their robots anew."""
    for worker in workers:
        worker.conn.close()  # a busy worker's row is not wanted now
        worker.process.terminate()
    deadline = time.monotonic() + STOP_GRACE_S
    running = [w for w in workers if w.process.is_alive()]
    while running and (left := deadline - time.monotonic()) > 0:
        wait([w.process.sentinel for w in running], left)
        running = [w for w in running if w.process.is_alive()]
    for worker in running:
        worker.kill()
        if worker.trial is not None:
            _stop_robot(worker.trial)
    for worker in workers:
        worker.process.join()


@contextmanager
def _ctrl_c_ignored() -> Iterator[None]:
    """Ignore Ctrl-C for a moment. A worker spawned meanwhile starts with it ignored (exec
    keeps an ignored signal), so Ctrl-C while it still imports cannot kill it with a
    traceback before `_work` runs."""
    with _ignored(signal.SIGINT):
        yield


@contextmanager
def _signals_ignored() -> Iterator[None]:
    """Ignore Ctrl-C and SIGTERM for a moment (while the workers are stopped)."""
    with _ignored(signal.SIGINT, signal.SIGTERM):
        yield


@contextmanager
def _ignored(*signals: signal.Signals) -> Iterator[None]:
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in signals}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextmanager
def _terminate_as_interrupt() -> Iterator[None]:
    """SIGTERM stops the trials the way Ctrl-C does."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(_signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextmanager
def _progress_bar(
    total: int, show: bool, on_row: Callable[[TrialRow], None] | None = None
) -> Iterator[Callable[[TrialRow], None]]:
    """A rich progress bar on stderr; yields the function that counts a finished row (and
    passes it on to `on_row`)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    console = Console(stderr=True)
    bar = Progress(
        TextColumn("trials"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[succeeded]} succeeded"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not (show and console.is_terminal),
    )
    with bar:
        task = bar.add_task("trials", total=total, succeeded=0)
        succeeded = 0

        def advance(row: TrialRow) -> None:
            nonlocal succeeded
            succeeded += row.succeeded
            bar.update(task, advance=1, succeeded=succeeded)
            if on_row is not None:
                on_row(row)

        yield advance


# -- statistics


def summarise(rows: Sequence[TrialRow]) -> list[MazeSummary]:
    """One summary per maze, in the order the mazes first appear in the rows."""
    by_maze: dict[str, list[TrialRow]] = {}
    for row in rows:
        by_maze.setdefault(row.maze, []).append(row)
    return [_summary(maze, trials) for maze, trials in by_maze.items()]


def _summary(maze: str, rows: list[TrialRow]) -> MazeSummary:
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


# -- output


def format_table(
    rows: Sequence[TrialRow], summaries: Sequence[MazeSummary], max_rows: int | None = None
) -> str:
    """Per maze, a Markdown table in the shape of the paper's Table 1 (Trial, Result, Time,
    Remarks), the cause table and grid, and the summary below them; `max_rows` cuts each
    per-trial table short."""
    sections = []
    for summary in summaries:
        trials = [r for r in rows if r.maze == summary.maze]
        shown = trials if max_rows is None else trials[:max_rows]
        table = [["Trial", "Result", "Time", "Remarks"]]
        table += [[str(r.trial), _result_word(r), _time(r), _remarks(r)] for r in shown]
        if len(shown) < len(trials):
            table.append(["...", "", "", f"{len(trials) - len(shown)} more trials"])
        seeds = sorted(r.seed for r in trials)
        heading = f"### {summary.maze}" + (f" (seeds {seeds[0]} to {seeds[-1]})" if seeds else "")
        parts = [heading, _markdown(table, (True, False, True, False))]
        parts += [format_causes(summary), _summary_text(summary)]
        sections.append("\n\n".join(part for part in parts if part))
    return "\n\n".join(sections) + "\n"


def format_causes(summary: MazeSummary) -> str:
    """The cause table (Trials, Result, Remarks, n) and, when trials failed, the grid of
    causes by route turn; both Markdown."""
    table = [["Trials", "Result", "Remarks", "n"]]
    for group in summary.causes:
        remarks = _group_remarks(group)
        table.append([_trial_list(group.trials), group.result, remarks, str(group.count)])
    parts = ["Why:", _markdown(table, (False, False, False, True))]
    if summary.cause_grid:
        columns = list(next(iter(summary.cause_grid.values())))
        grid = [["cause × route turn", *columns]]  # noqa: RUF001
        grid += [[cause, *map(str, line.values())] for cause, line in summary.cause_grid.items()]
        parts.append(_markdown(grid, (False, *[True] * len(columns))))
    return "\n\n".join(parts)


def _trial_list(trials: list[int], shown: int = 3) -> str:
    """'2, 6, 17', or '2, 6, 17 … (12)' when there are more than `shown` + 1."""
    if len(trials) <= shown + 1:
        return ", ".join(map(str, trials))
    return ", ".join(map(str, trials[:shown])) + f" … ({len(trials)})"


def _group_remarks(group: CauseGroup) -> str:
    if group.result == "success":
        return "-"
    if group.result in FAULTS:
        return "no result"
    return _failed_at(group.turn, group.cause)


def _failed_at(turn: int | None, cause: str | None) -> str:
    """'failed at 2nd turn (sensor misread)', 'failed at 2nd turn', 'failed (loop)'."""
    where = f"failed at {ordinal(turn)} turn" if turn is not None else "failed"
    return f"{where} ({cause})" if cause else where


def _result_word(row: TrialRow) -> str:
    return "success" if row.succeeded else row.outcome


def _time(row: TrialRow) -> str:
    return f"{row.time_s:.1f} s" if row.succeeded else "-"


def _remarks(row: TrialRow) -> str:
    """'-' for a success; for a failure with a cause, as the paper's: 'failed at 2nd turn
    (incomplete turn)'; else the reason, led by the turn it failed at (a trial without a
    result: the reason and the command that reproduces it)."""
    if row.succeeded:
        return "-"
    if row.reproduce is not None:
        return f"{row.reason}; reproduce: {row.reproduce}"
    if row.cause:
        return _failed_at(row.failed_at_turn, row.cause)
    if row.failed_at_turn is None or f"{ordinal(row.failed_at_turn)} turn" in row.reason:
        return row.reason
    return f"failed at {ordinal(row.failed_at_turn)} turn: {row.reason}"


def _markdown(table: list[list[str]], right: tuple[bool, ...]) -> str:
    """A Markdown table; the columns `right` is true for aligned to the right."""
    cells = [[c.replace("|", "\\|") for c in line] for line in table]
    widths = [max(3, *(len(line[k]) for line in cells)) for k in range(len(cells[0]))]

    def line(values: list[str]) -> str:
        padded = (
            v.rjust(w) if r else v.ljust(w) for v, w, r in zip(values, widths, right, strict=True)
        )
        return "| " + " | ".join(padded) + " |"

    rule = line(["-" * (w - 1) + ":" if r else "-" * w for w, r in zip(widths, right, strict=True)])
    return "\n".join([line(cells[0]), rule, *map(line, cells[1:])])


def _success_words(s: MazeSummary) -> tuple[str, str]:
    """('escaped', 'escape time'), ('reached the goal', 'time to the goal'), or for a mix
    ('succeeded', 'time to success')."""
    if set(s.outcomes) == {REACHED_GOAL}:
        return "reached the goal", "time to the goal"
    if set(s.outcomes) <= {ESCAPED}:
        return "escaped", "escape time"
    return "succeeded", "time to success"


def _summary_text(s: MazeSummary) -> str:
    low, high = s.interval
    failures = ", ".join(f"{name} {count}" for name, count in s.failures.items()) or "none"
    word, time_word = _success_words(s)
    kinds = ""
    if word == "succeeded":
        kinds = " (" + ", ".join(f"{name} {count}" for name, count in s.outcomes.items()) + ")"
    return "\n".join(
        [
            f"- {word}: {s.successes} of {s.n}{kinds} ({s.success_rate:.0%}; "
            f"95% Wilson interval {low:.1%} to {high:.1%})",
            f"- {time_word}: {_spread(s.time_s, 's')}",
            f"- turns: {_spread(s.turns, '', whole=True)}",
            f"- path length: {_spread(s.distance_cm, 'cm')}",
            f"- failures: {failures}",
        ]
    )


def _spread(spread: Spread | None, unit: str, whole: bool = False) -> str:
    """'37.2 ± 1.3 s (min 35.0 s, max 39.9 s)', over the successes."""
    if spread is None:
        return "- (no successes)"
    unit = f" {unit}" if unit else ""
    sd = f" ± {spread.sd:.1f}" if spread.sd is not None else ""
    extreme = "{:.0f}" if whole else "{:.1f}"
    low, high = extreme.format(spread.min), extreme.format(spread.max)
    return f"{spread.mean:.1f}{sd}{unit} (min {low}{unit}, max {high}{unit})"


# -- JSON


def _summary_dict(s: MazeSummary) -> dict[str, Any]:
    data = asdict(s)
    data["causes"] = [asdict(g) | {"count": g.count} for g in s.causes]
    return data


def to_json(rows: Sequence[TrialRow], summaries: Sequence[MazeSummary]) -> str:
    """{"trials": [every row], "summary": [one object per maze]} (docs/formats.md)."""
    data = {"trials": [asdict(r) for r in rows], "summary": [_summary_dict(s) for s in summaries]}
    return json.dumps(data, indent=2)


def flat_row(row: TrialRow) -> dict[str, Any]:
    """A row with its objects spread into dotted keys: misreads.front, provenance.seed,
    provenance.params.stop_cm, ... (one column each in a data frame)."""
    flat: dict[str, Any] = {}

    def spread(prefix: str, value: Any) -> None:
        if not isinstance(value, dict):
            flat[prefix] = value
            return
        for key, inner in value.items():  # an empty one leaves no column
            spread(f"{prefix}.{key}", inner)

    for key, value in asdict(row).items():
        spread(key, value)
    return flat


def to_jsonl(rows: Sequence[TrialRow]) -> str:
    """One JSON object a line, one line a trial: its `flat_row` (docs/formats.md)."""
    return "".join(json.dumps(flat_row(r)) + "\n" for r in rows)


def rows_from_json(text: str) -> list[TrialRow]:
    """The rows of a `to_json` document (summarise them again for the summaries)."""
    return [TrialRow(**row) for row in json.loads(text)["trials"]]
