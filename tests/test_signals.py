"""Ctrl-C and SIGTERM at every moment of a command: before the run, during a tick that
hangs, while the motors are being stopped, after the outcome was printed.

The subprocess tests wait for an event (a line on stderr or stdout) before they send the
signal, never for a fixed time; their only clock is a generous bound on how long the
process may take to end, which is the behaviour under test (Ctrl-C works)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import pytest
from py_trees.common import Status

from mazebot import runner as runner_module
from mazebot.cli import EXIT_INTERRUPTED, main
from mazebot.node import Leaf
from mazebot.ports import In
from mazebot.trace import load_trace

OPEN = "segments:\n  - sensors: {}\n"
CORRIDOR = "segments:\n  - sensors: {front: {start_cm: 200}, left: 12, right: 12}\n"
BOUND_S = 30.0
"""How long a process may take to end after the signal: Ctrl-C works within this, however
busy the machine (it takes about a second)."""

pytestmark = pytest.mark.skipif(not hasattr(signal, "setitimer"), reason="POSIX signals")

# -- the runner, in this process: a tick that hangs is cut short, the motors stopped first


class SignalThenHang(Leaf):
    """Drive, then on its `at`-th tick send itself `signals` Ctrl-Cs and hang (a node of
    another library that never returns), for at most `hang_s` of wall-clock time."""

    category = "action"
    ports = (
        In("at", int, 3, doc="the tick that hangs"),
        In("signals", int, 1, doc="Ctrl-Cs sent before hanging"),
        In("hang_s", float, 60.0, "s", "how long it hangs at most"),
    )
    at: int
    signals: int
    hang_s: float

    def initialise(self) -> None:
        super().initialise()
        self.seen = 0

    def update(self) -> Status:
        self.ctx.drive(10.0)
        self.seen += 1
        if self.seen == self.at:
            for _ in range(self.signals):
                signal.raise_signal(signal.SIGINT)
            deadline = time.monotonic() + self.hang_s  # the test fails, not hangs, if
            while time.monotonic() < deadline:  # nothing cuts this short
                pass
        return Status.RUNNING


@pytest.fixture
def hanging_tree(one_node_tree: Any) -> Any:
    """A tree of SignalThenHang with the given ports."""
    return lambda ports: one_node_tree(SignalThenHang, ports)


@pytest.fixture
def caller_handlers() -> Iterator[dict[str, Any]]:
    """The handlers a caller had before the run: they must be back after it."""
    seen: list[int] = []

    def mine(signum: int, _frame: Any) -> None:
        seen.append(signum)

    sigint = signal.signal(signal.SIGINT, signal.default_int_handler)
    alarm = signal.signal(signal.SIGALRM, mine)
    try:
        yield {"alarm": mine}
    finally:
        signal.signal(signal.SIGINT, sigint)
        signal.signal(signal.SIGALRM, alarm)
    assert seen == []  # the runner's alarm never reached the caller's handler


def assert_cut_short_and_stopped(outcome: Any, robot: Any, caller: dict[str, Any]) -> None:
    assert (outcome.outcome, outcome.judged_by) == ("interrupted", "runner")
    assert outcome.reason == (
        "stopped by SIGINT; the tick in progress did not return, cut short in Main/SignalThenHang"
    )
    assert outcome.exit_code == EXIT_INTERRUPTED
    assert outcome.ticks == 2  # the third tick never finished
    before, last = robot.commands[-2:]
    assert before.left_deg_s > 0  # the node's drive was on when it hung ...
    assert (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)  # ... and the runner stopped it
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handlers back
    assert signal.getsignal(signal.SIGALRM) is caller["alarm"]
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)  # no alarm left behind


def test_a_tick_that_hangs_after_ctrl_c_is_cut_short_after_the_grace(
    hanging_tree, make_mock, run_tree, monkeypatch, caller_handlers
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    robot = make_mock(OPEN)
    tree = hanging_tree("at: 3, signals: 1")
    outcome = run_tree(tree, robot)
    assert_cut_short_and_stopped(outcome, robot, caller_handlers)
    assert all(node.status == Status.INVALID for node in tree.root.iterate())  # halted


def test_a_second_ctrl_c_cuts_a_hanging_tick_short_at_once(
    hanging_tree, make_mock, run_tree, monkeypatch, caller_handlers
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 3600.0)  # only the second Ctrl-C can do it
    robot = make_mock(OPEN)
    outcome = run_tree(hanging_tree("at: 3, signals: 2"), robot)
    assert_cut_short_and_stopped(outcome, robot, caller_handlers)


def test_a_tick_that_returns_in_time_ends_the_run_normally(
    hanging_tree, make_mock, run_tree, caller_handlers
) -> None:
    robot = make_mock(OPEN)  # the default grace: the hang of 1 ms ends well before it
    outcome = run_tree(hanging_tree("at: 3, signals: 1, hang_s: 0.001"), robot, tick_s=0.1)
    assert (outcome.outcome, outcome.reason, outcome.ticks) == (
        "interrupted",
        "stopped by SIGINT",
        3,  # the tick the signal came in, which returned
    )
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_ctrl_c_while_the_motors_are_stopped_lets_the_stop_finish(
    make_tree, make_mock, run_tree, caller_handlers
) -> None:
    robot = make_mock(CORRIDOR)
    stop = robot.stop
    finished: list[bool] = []

    def stop_under_fire() -> None:
        if not finished:  # the runner's own stop, the first after the last tick
            signal.raise_signal(signal.SIGINT)
            signal.raise_signal(signal.SIGINT)  # a second Ctrl-C cuts anything else short
        stop()
        finished.append(True)

    robot.stop = stop_under_fire  # type: ignore[method-assign]
    tree = make_tree("trees:\n  Main:\n    DriveUntil: {below_cm: 10}\n")
    outcome = run_tree(tree, robot, time_limit_s=1.0)
    assert outcome.outcome == "timeout"  # the run had ended before the signals came
    assert finished[:1] == [True]  # the stop went on after them (then the halt's own stop)
    last = robot.commands[-1]
    assert (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


def test_a_callers_alarm_is_set_again_after_a_cut_short_run(
    hanging_tree, make_mock, run_tree, monkeypatch, caller_handlers
) -> None:
    monkeypatch.setattr(runner_module, "GRACE_S", 0.05)
    signal.setitimer(signal.ITIMER_REAL, 3600.0)
    try:
        run_tree(hanging_tree("at: 3, signals: 1"), make_mock(OPEN))
        delay, _interval = signal.getitimer(signal.ITIMER_REAL)
        assert 3000.0 < delay <= 3600.0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)


# -- the command, in a process of its own

PLUGIN = '''
"""Nodes and a backend that hang, to send signals to."""
import sys
import time

from py_trees.common import Status

from mazebot.node import Leaf
from mazebot.ports import In


class DriveThenHang(Leaf):
    """Drive; on the third tick say so on stderr and hang: busy (a Python loop) or
    blocked (a sleep in C)."""

    category = "action"
    ports = (In("how", str, "busy", doc="busy or blocked"),)

    def initialise(self):
        super().initialise()
        self.seen = 0

    def update(self):
        self.ctx.drive(10.0)
        self.seen += 1
        if self.seen == 3:
            print("hanging", file=sys.stderr, flush=True)
            if self.how == "blocked":
                time.sleep(3600)
            while True:
                pass
        return Status.RUNNING


NODES = [DriveThenHang]


def hanging_backend(options):
    """A backend that never finishes starting (a robot that never answers)."""
    print("starting", file=sys.stderr, flush=True)
    time.sleep(3600)
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with a plugin package and its dist-info, for the child's PYTHONPATH."""
    folder = tmp_path_factory.mktemp("hangplugin")
    (folder / "hangplugin").mkdir()
    (folder / "hangplugin" / "__init__.py").write_text(textwrap.dedent(PLUGIN))
    dist = folder / "hangplugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: hangplugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[mazebot.behaviours]\nhangplugin = hangplugin:NODES\n\n"
        "[mazebot.backends]\nhanging = hangplugin:hanging_backend\n"
    )
    return folder


def start(args: list[str], plugin: Path, cwd: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin), *sys.path])}
    return subprocess.Popen(
        [sys.executable, "-m", "mazebot", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=cwd,
    )


def wait_for_line(stream: IO[str], expected: str, process: subprocess.Popen[str]) -> list[str]:
    """Read lines until one is `expected` (the event to act on); the lines read."""
    lines = []
    while True:
        line = stream.readline()
        if not line:
            rest = process.communicate(timeout=BOUND_S)
            raise AssertionError(f"ended before {expected!r}: {lines} {rest}")
        lines.append(line)
        if line.strip() == expected:
            return lines


def signal_and_finish(
    process: subprocess.Popen[str], signum: int, before: list[str]
) -> tuple[int, str, str]:
    process.send_signal(signum)
    try:
        out, err = process.communicate(timeout=BOUND_S)
    except subprocess.TimeoutExpired:
        process.kill()
        out, err = process.communicate()
        raise AssertionError(f"still running {BOUND_S} s after {signum}: {err}") from None
    return process.returncode, out, "".join(before) + err


@pytest.mark.parametrize("how", ["busy", "blocked"])
def test_ctrl_c_ends_a_run_whose_node_hangs(plugin_path: Path, tmp_path: Path, how: str) -> None:
    (tmp_path / "tree.yaml").write_text(f"trees:\n  Main:\n    DriveThenHang: {{how: {how}}}\n")
    args = ["run", "tree.yaml", "--backend", "mock", "--json", "--trace", "run.jsonl"]
    process = start(args, plugin_path, tmp_path)
    assert process.stderr is not None
    before = wait_for_line(process.stderr, "hanging", process)
    code, out, err = signal_and_finish(process, signal.SIGINT, before)
    assert code == EXIT_INTERRUPTED, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err
    outcome = json.loads(out)
    assert outcome["outcome"] == "interrupted"
    assert outcome["reason"].startswith("stopped by SIGINT; the tick in progress did not return")
    trace = load_trace(tmp_path / "run.jsonl")
    assert trace.ticks[-1]["command"][0] > 0  # driving when the node hung ...
    assert trace.stop is not None and trace.stop["command"] == [0, 0]  # ... then stopped
    assert trace.outcome == outcome


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_before_the_run_starts_exits_130_quietly(
    plugin_path: Path, tmp_path: Path, signum: int
) -> None:
    """The backend is still starting: the runner has not installed its handlers yet."""
    process = start(["run", "hill_climb", "--backend", "hanging"], plugin_path, tmp_path)
    assert process.stderr is not None
    before = wait_for_line(process.stderr, "starting", process)
    code, out, err = signal_and_finish(process, signum, before)
    assert (code, out, err) == (EXIT_INTERRUPTED, "", "starting\n")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_after_the_outcome_was_printed_exits_130_quietly(
    plugin_path: Path, tmp_path: Path, signum: int
) -> None:
    """The run is over, the runner's handlers are gone, the plot is being drawn: into a
    named pipe nobody reads, so the command cannot end before the signal."""
    os.mkfifo(tmp_path / "run.png")
    args = ["run", "hill_climb", "--backend", "mock", "--json", "--plot", "run.png"]
    process = start(args, plugin_path, tmp_path)
    assert process.stdout is not None
    printed = process.stdout.readline()
    assert json.loads(printed)["outcome"] == "escaped"
    code, out, err = signal_and_finish(process, signum, [])
    assert (code, out) == (EXIT_INTERRUPTED, ""), err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err


def test_main_puts_the_callers_handlers_back(capsys: pytest.CaptureFixture[str]) -> None:
    def mine(_signum: int, _frame: Any) -> None:
        raise AssertionError("not sent")

    before = {s: signal.signal(s, mine) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        assert main(["run", "hill_climb", "--backend", "mock", "--json"]) == 0
        assert signal.getsignal(signal.SIGINT) is mine
        with pytest.raises(SystemExit):  # argparse's error, with main's handlers in place
            main(["run", "hill_climb", "--tick-s", "0"])
    finally:
        after = {s: signal.signal(s, handler) for s, handler in before.items()}
    assert after == {signal.SIGINT: mine, signal.SIGTERM: mine}
    capsys.readouterr()
