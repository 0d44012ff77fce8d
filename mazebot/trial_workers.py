"""The worker processes of `mazebot trials`: the pool that runs the trials, their signals,
and the progress bar.

Every trial runs in a worker process, each worker one trial at a time, with a wall-clock
limit: a trial that gives no result within it is `hung` (its worker is killed), one whose
worker died is `crashed`, and a new worker takes the place of a dead one. Ctrl-C and SIGTERM
end the batch with the rows that finished (TrialsInterrupted): the workers end their runs
at the next tick (the motors stopped first), and those that do not within STOP_GRACE_S are
killed. The robot of a trial whose worker was killed is stopped through a backend built
anew, since a real robot keeps its last command.

The pool knows a trial only as a Job (mazebot.trials' own): what it runs in the worker, and
the row of a trial without a result.
"""

from __future__ import annotations

import math
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from multiprocessing.connection import Connection, wait
from multiprocessing.context import SpawnContext, SpawnProcess
from typing import Any, Generic, Protocol, TypeVar

from mazebot.registry import default_registry
from mazebot.session import backend_options, resolved_profile
from mazebot.settings import RunSettings

INTERRUPTED = "interrupted"  # the outcome of a run that a signal ended
HUNG = "hung"  # no result within the wall-clock limit: its worker was killed
CRASHED = "crashed"  # its worker process died

STOP_GRACE_S = 0.5
"""After Ctrl-C or SIGTERM, how long the workers have to end their runs before they are
killed (a run ends at its next tick)."""


class Row(Protocol):
    """A trial's result, as the pool reads it."""

    @property
    def outcome(self) -> str: ...

    @property
    def succeeded(self) -> bool: ...


RowT = TypeVar("RowT", bound=Row)
RowT_co = TypeVar("RowT_co", bound=Row, covariant=True)


class Job(Protocol[RowT_co]):
    """A trial, as the pool sends it to a worker (pickled)."""

    @property
    def settings(self) -> RunSettings: ...

    def run(self) -> RowT_co:
        """Run it, in a worker: its row, whatever happens."""
        ...

    def fault(self, outcome: str, message: str) -> RowT_co:
        """The row of the trial without a result: `hung` or `crashed`, and why."""
        ...


class TrialsInterrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM stopped the trials; `rows` holds those that finished."""

    def __init__(self, rows: list[Any]) -> None:
        super().__init__(f"trials interrupted after {len(rows)} finished")
        self.rows = rows


def describe(exc: BaseException) -> str:
    """'TypeError: message (at file.py:12)', the place being the innermost frame."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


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
            conn.send(trial.run())
    except (EOFError, OSError, KeyboardInterrupt):  # the parent is done, or gone
        pass


class Worker(Generic[RowT]):
    """A worker process, its pipe, and the trial it runs: one at a time, within a deadline."""

    def __init__(self, context: SpawnContext, timeout_s: float) -> None:
        self.context = context
        self.conn, theirs = context.Pipe()
        self.process: SpawnProcess = context.Process(target=_work, args=(theirs,), daemon=True)
        self.timeout_s = timeout_s
        self.index = -1  # of the trial it runs, in the batch
        self.trial: Job[RowT] | None = None
        self.deadline = math.inf
        with _ctrl_c_ignored():
            self.process.start()
        theirs.close()

    def give(self, index: int, trial: Job[RowT]) -> None:
        """Start the trial (a worker that is still starting up starts it when it is ready,
        and its time with it); a worker that has died meanwhile shows in `result`."""
        self.index, self.trial = index, trial
        self.deadline = time.monotonic() + self.timeout_s
        with suppress(OSError):
            self.conn.send(trial)

    def result(self, now: float) -> RowT | None:
        """Its trial's row once it has one (the worker's, or `crashed` or `hung`), which
        leaves it idle."""
        trial = self.trial
        assert trial is not None, "an idle worker has no result"
        row = self._row(trial, now)
        if row is not None:
            self.trial = None
        return row

    def _row(self, trial: Job[RowT], now: float) -> RowT | None:
        if self.conn.poll():
            with suppress(EOFError, OSError):  # else it died: the pipe closed
                row: RowT | str = self.conn.recv()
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


def _stop_robot(trial: Job[Any]) -> str:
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
        return f"; the robot could not be stopped: {describe(exc)}"
    return ""


def run_pool(
    trials: Sequence[Job[RowT]], idle: list[Worker[RowT]], advance: Callable[[RowT], None]
) -> list[RowT]:
    """Run the trials in the `idle` workers, each given its next trial when it has finished
    one; a dead or killed worker is replaced by a new one."""
    jobs, context, timeout_s = len(idle), idle[0].context, idle[0].timeout_s
    pending = deque(range(len(trials)))
    rows: dict[int, RowT] = {}
    busy: list[Worker[RowT]] = []
    try:
        while pending or busy:
            while pending and len(busy) < jobs:
                worker: Worker[RowT] = idle.pop() if idle else Worker(context, timeout_s)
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
            stop_workers(busy + idle)
    return [rows[i] for i in range(len(trials))]


def _wait_for_any(workers: list[Worker[Any]]) -> None:
    """Until a worker sends a row or dies, or the first deadline passes."""
    timeout = max(0.0, min(w.deadline for w in workers) - time.monotonic())
    wait([w.conn for w in workers] + [w.process.sentinel for w in workers], timeout)


def stop_workers(workers: Sequence[Worker[Any]]) -> None:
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
def terminate_as_interrupt() -> Iterator[None]:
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
def progress_bar(
    total: int, show: bool, on_row: Callable[[RowT], None] | None = None
) -> Iterator[Callable[[RowT], None]]:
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

        def advance(row: RowT) -> None:
            nonlocal succeeded
            succeeded += row.succeeded
            bar.update(task, advance=1, succeeded=succeeded)
            if on_row is not None:
                on_row(row)

        yield advance
