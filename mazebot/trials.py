"""`mazebot trials`: many seeded runs per maze, in parallel, summarised like the paper's Table 1.

Trial i (from 1) of a maze runs with seed `seed + i - 1`, so trial 1 is `mazebot run --seed
SEED` and any row can be replayed alone with its seed. The inputs are checked once, in this
process, before any trial starts; a trial that crashes becomes a row with outcome `error`.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import threading
import traceback
from collections import Counter
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import asdict, dataclass, replace
from typing import Any

from mazebot.compiler import compile_tree
from mazebot.errors import MazebotError
from mazebot.maze import load_maze
from mazebot.outcome import Outcome
from mazebot.profile import load_profile
from mazebot.registry import default_registry
from mazebot.robot import BackendOptions
from mazebot.session import RunSettings, run
from mazebot.stats import Spread, wilson_interval

ESCAPED = "escaped"
ERROR = "error"  # the outcome of a trial that crashed
INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class TrialRow:
    """One trial: the maze, its number (from 1) and seed, and how the run ended."""

    maze: str
    trial: int
    seed: int
    outcome: str  # an Outcome name (escaped, failed, collision, ...), or "error"
    reason: str
    time_s: float
    turns: int
    distance_cm: float
    failed_at_turn: int | None = None  # the turn the robot was working on when it failed

    @property
    def escaped(self) -> bool:
        return self.outcome == ESCAPED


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
    failures: dict[str, int]  # outcome name -> count, for every outcome but escaped


class TrialsInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM stopped the trials; `rows` holds those that finished."""

    def __init__(self, rows: list[TrialRow]) -> None:
        super().__init__(f"trials interrupted after {len(rows)} finished")
        self.rows = rows


@dataclass(frozen=True)
class _Trial:
    """What a worker needs for one trial."""

    settings: RunSettings
    maze: str  # the label of the maze in the rows
    trial: int

    def row(self, outcome: Outcome) -> TrialRow:
        turn = outcome.failed_at_turn
        if outcome.outcome in (ESCAPED, INTERRUPTED):
            turn = None  # the sim's referee reports the turns done even for an escape
        elif turn is None:
            turn = outcome.turns + 1  # the referee's convention: one more than those completed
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
        )

    def error(self, message: str) -> TrialRow:
        return TrialRow(self.maze, self.trial, self.settings.seed, ERROR, message, 0.0, 0, 0.0)


def run_trials(
    base: RunSettings,
    mazes: Sequence[str | None],
    n: int,
    seed: int = 0,
    jobs: int = 1,
    progress: bool = True,
    on_row: Callable[[TrialRow], None] | None = None,
) -> list[TrialRow]:
    """Run `n` trials on each maze (None: the backend's default) and return the rows, ordered
    by maze (as given) and trial.

    `jobs` worker processes run them (1: in this process; 0: one per CPU). A progress bar
    shows on stderr when `progress` is set and stderr is a terminal; `on_row` is called in
    this process with each row as it finishes, in the order they finish. Bad input raises
    MazebotError before any trial; Ctrl-C raises TrialsInterrupted with the finished rows.
    `base.seed` and `base.trace` are not used: each trial has its own seed and no trace.
    """
    if n < 1:
        raise MazebotError(f"the number of trials must be at least 1, got {n}")
    jobs = jobs or os.cpu_count() or 1
    if jobs < 0:
        raise MazebotError(f"the number of jobs must be 0 (one per CPU) or more, got {jobs}")
    if jobs > 1 and base.backend == "ev3":
        raise MazebotError("trials on one EV3 cannot run in parallel; use --jobs 1")
    mazes = list(dict.fromkeys(mazes)) or [base.maze]
    check(base, mazes)
    trials = [
        _Trial(replace(base, maze=maze, seed=seed + i, trace=None), _label(base, maze), i + 1)
        for maze in mazes
        for i in range(n)
    ]
    with _terminate_as_interrupt(), _progress_bar(len(trials), progress, on_row) as advance:
        if jobs == 1:
            return _in_process(trials, advance)
        return _in_workers(trials, min(jobs, len(trials)), advance)


def check(base: RunSettings, mazes: Sequence[str | None]) -> None:
    """Load every input as a trial would (robot, tree, backend, each maze) and raise
    MazebotError at the first file with mistakes."""
    registry = default_registry()
    profile = load_profile(base.robot)
    profile.with_preset(base.preset)
    compile_tree(base.tree, base.overrides, profile.sensor_names, registry)
    factory = registry.backend(base.backend)
    for maze in mazes:
        if maze is not None:
            load_maze(maze)  # also for backends that ignore the maze
        options = BackendOptions(profile, maze, base.scenario, base.seed, base.preset, base.address)
        factory(options).close()


def _label(base: RunSettings, maze: str | None) -> str:
    return maze or base.scenario or "default"


def _run_trial(trial: _Trial) -> TrialRow:
    """One trial, in a worker or in this process; a crash becomes an `error` row."""
    try:
        return trial.row(run(trial.settings))
    except Exception as exc:  # one crash must not end the other trials
        return trial.error(_describe(exc))


def _describe(exc: BaseException) -> str:
    """'TypeError: message (at file.py:12)', the place being the innermost frame."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _in_process(trials: list[_Trial], advance: Callable[[TrialRow], None]) -> list[TrialRow]:
    rows: list[TrialRow] = []
    try:
        for trial in trials:
            row = _run_trial(trial)
            if row.outcome == INTERRUPTED:  # the runner caught Ctrl-C or SIGTERM
                raise KeyboardInterrupt
            rows.append(row)
            advance(row)
    except KeyboardInterrupt:
        raise TrialsInterrupted(rows) from None
    return rows


def _in_workers(
    trials: list[_Trial], jobs: int, advance: Callable[[TrialRow], None]
) -> list[TrialRow]:
    rows: dict[int, TrialRow] = {}
    # spawn: fresh interpreters, the same on every OS, and no fork of a process with threads
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(jobs, mp_context=context, initializer=_ignore_sigint) as pool:
        try:
            with _ctrl_c_ignored():  # the first `jobs` submits spawn the workers
                futures = {pool.submit(_run_trial, trials[i]): i for i in range(jobs)}
            futures |= {pool.submit(_run_trial, trials[i]): i for i in range(jobs, len(trials))}
            for future in as_completed(futures):
                i = futures[future]
                row = _result(future, trials[i])
                if row.outcome == INTERRUPTED:  # a worker's runner caught a signal
                    raise KeyboardInterrupt
                rows[i] = row
                advance(row)
        except KeyboardInterrupt:
            raise TrialsInterrupted([rows[i] for i in sorted(rows)]) from None
        finally:  # drop the trials not started; after Ctrl-C the running ones end at a tick
            pool.shutdown(wait=True, cancel_futures=True)
    return [rows[i] for i in range(len(trials))]


def _result(future: Future[TrialRow], trial: _Trial) -> TrialRow:
    """The worker's row, or an `error` row when the worker itself died."""
    exc = future.exception()
    return trial.error(f"worker process failed: {_describe(exc)}") if exc else future.result()


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the runner (which ends its run cleanly) and to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextmanager
def _ctrl_c_ignored() -> Iterator[None]:
    """Ignore Ctrl-C for a moment. A worker spawned meanwhile starts with it ignored (exec
    keeps an ignored signal), so Ctrl-C while it still imports cannot kill it with a
    traceback before `_ignore_sigint` runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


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
        TextColumn("{task.fields[escaped]} escaped"),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=console,
        disable=not (show and console.is_terminal),
    )
    with bar:
        task = bar.add_task("trials", total=total, escaped=0)
        escaped = 0

        def advance(row: TrialRow) -> None:
            nonlocal escaped
            escaped += row.escaped
            bar.update(task, advance=1, escaped=escaped)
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
    wins = [r for r in rows if r.escaped]
    failures = Counter(r.outcome for r in rows if not r.escaped)
    return MazeSummary(
        maze=maze,
        n=len(rows),
        successes=len(wins),
        success_rate=len(wins) / len(rows),
        interval=wilson_interval(len(wins), len(rows)),
        time_s=Spread.of(r.time_s for r in wins),
        turns=Spread.of(r.turns for r in wins),
        distance_cm=Spread.of(r.distance_cm for r in wins),
        failures=dict(sorted(failures.items(), key=lambda item: (-item[1], item[0]))),
    )


# -- output


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, ..., 11th, 12th, 13th, ..., 21st."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def format_table(
    rows: Sequence[TrialRow], summaries: Sequence[MazeSummary], max_rows: int | None = None
) -> str:
    """Per maze, a Markdown table in the shape of the paper's Table 1 (Trial, Result, Time,
    Remarks) and the summary below it; `max_rows` cuts each table short."""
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
        sections.append("\n".join([heading, "", _markdown(table), "", _summary_text(summary)]))
    return "\n\n".join(sections) + "\n"


def _result_word(row: TrialRow) -> str:
    return "success" if row.escaped else row.outcome


def _time(row: TrialRow) -> str:
    return f"{row.time_s:.1f} s" if row.escaped else "-"


def _remarks(row: TrialRow) -> str:
    """'-' for an escape, else the reason, led by the turn it failed at: 'failed at 2nd turn: ...'."""
    if row.escaped:
        return "-"
    if row.failed_at_turn is None or f"{ordinal(row.failed_at_turn)} turn" in row.reason:
        return row.reason
    return f"failed at {ordinal(row.failed_at_turn)} turn: {row.reason}"


def _markdown(table: list[list[str]]) -> str:
    cells = [[c.replace("|", "\\|") for c in line] for line in table]
    widths = [max(len(line[k]) for line in cells) for k in range(len(cells[0]))]
    right = (True, False, True, False)  # numbers and times to the right

    def line(values: list[str]) -> str:
        padded = (
            v.rjust(w) if r else v.ljust(w) for v, w, r in zip(values, widths, right, strict=True)
        )
        return "| " + " | ".join(padded) + " |"

    rule = line(["-" * (w - 1) + ":" if r else "-" * w for w, r in zip(widths, right, strict=True)])
    return "\n".join([line(cells[0]), rule, *map(line, cells[1:])])


def _summary_text(s: MazeSummary) -> str:
    low, high = s.interval
    failures = ", ".join(f"{name} {count}" for name, count in s.failures.items()) or "none"
    return "\n".join(
        [
            f"- escaped: {s.successes} of {s.n} ({s.success_rate:.0%}; "
            f"95% Wilson interval {low:.1%} to {high:.1%})",
            f"- escape time: {_spread(s.time_s, 's')}",
            f"- turns: {_spread(s.turns, '', whole=True)}",
            f"- path length: {_spread(s.distance_cm, 'cm')}",
            f"- failures: {failures}",
        ]
    )


def _spread(spread: Spread | None, unit: str, whole: bool = False) -> str:
    """'37.2 ± 1.3 s (min 35.0 s, max 39.9 s)', over the escapes."""
    if spread is None:
        return "- (no escapes)"
    unit = f" {unit}" if unit else ""
    sd = f" ± {spread.sd:.1f}" if spread.sd is not None else ""
    extreme = "{:.0f}" if whole else "{:.1f}"
    low, high = extreme.format(spread.min), extreme.format(spread.max)
    return f"{spread.mean:.1f}{sd}{unit} (min {low}{unit}, max {high}{unit})"


def to_json(rows: Sequence[TrialRow], summaries: Sequence[MazeSummary]) -> str:
    """{"trials": [every row], "summary": [one object per maze]}."""
    data = {"trials": [asdict(r) for r in rows], "summary": [asdict(s) for s in summaries]}
    return json.dumps(data, indent=2)


def rows_from_json(text: str) -> list[TrialRow]:
    """The rows of a `to_json` document (summarise them again for the summaries)."""
    return [TrialRow(**row) for row in json.loads(text)["trials"]]
