"""`mazebot trials` when a trial goes wrong: a node that raises or hangs, a worker process
killed mid-batch, and Ctrl-C or SIGTERM while a node hangs.

The faults come from a plugin, installed as a third-party package is (a dist-info folder
on the path: spawned workers get this process's sys.path, a `mazebot` subprocess gets it
through PYTHONPATH). Its node `Trap` succeeds in every trial of a batch but one, the
`at`-th (from 0) to reach it, where it raises or hangs after writing its worker's pid to
the file `sprung`. Its backend `recording` is the mock whose `stop` writes the pid of the
process that called it to the file `stops`: a killed worker's robot is stopped anew by the
parent. No test sleeps for a fixed time: each waits for an event (the file, a row, the end
of the batch).
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest

import mazebot.registry
import mazebot.trials as trials
from mazebot.cli import _parser, _settings, main
from mazebot.settings import RunSettings
from mazebot.trial_report import format_table, to_json
from mazebot.trial_stats import summarise
from mazebot.trials import TrialRow, replay_command, run_trials

ROOT = Path(__file__).resolve().parents[1]

TRAP = '''
"""A node that, once in a batch of trials, raises or hangs."""
import os
import time
from pathlib import Path

from py_trees.common import Status
from mazebot.node import Leaf
from mazebot.ports import In


class Trap(Leaf):
    """Succeed, except in the at-th trial to get here: raise or hang there, for good."""

    category = "action"
    ports = (
        In("dir", str, doc="folder that counts the trials"),
        In("at", int, 0, doc="the trial that springs it, from 0"),
        In("action", str, "hang", doc="hang or raise"),
    )

    def update(self):
        folder = Path(self.dir)
        k = 0
        while True:  # the k-th trial here creates call-k: a count across processes
            try:
                os.close(os.open(folder / f"call-{k}", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
                break
            except FileExistsError:
                k += 1
        if k != self.at:
            return Status.SUCCESS
        (folder / "sprung.tmp").write_text(str(os.getpid()))
        os.replace(folder / "sprung.tmp", folder / "sprung")
        if self.action == "raise":
            raise ZeroDivisionError("float division by zero")
        while True:  # a hang that not even KeyboardInterrupt ends (a bare except, say)
            try:
                time.sleep(3600)
            except BaseException:
                pass


NODES = [Trap]


def RecordingBackend(options):
    """The mock, whose stop() writes the pid of its caller to $TRAP_STOPS."""
    from mazebot.backends.mock import MockBackend

    robot = MockBackend(options)
    stop = robot.stop

    def recorded_stop():
        with open(os.environ["TRAP_STOPS"], "a", encoding="utf-8") as stops:
            stops.write(f"{os.getpid()}\\n")
        stop()

    robot.stop = recorded_stop
    return robot
'''

# The bounds on waits only keep a broken child from hanging the tests; the one bound that
# is the behaviour under test (Ctrl-C within 2 s) says so where it is asserted.
WAIT_S = 120.0


@pytest.fixture
def trap(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The plugin on sys.path (the process's registry rediscovered, $TRAP_STOPS set, which
    the workers inherit); the trap's folder."""
    site = tmp_path / "site"
    (site / "trapplugin").mkdir(parents=True)
    (site / "trapplugin" / "__init__.py").write_text(TRAP, encoding="utf-8")
    dist = site / "trapplugin-1.0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: trapplugin\nVersion: 1.0\n")
    (dist / "entry_points.txt").write_text(
        "[mazebot.behaviours]\ntrapplugin = trapplugin:NODES\n\n"
        "[mazebot.backends]\nrecording = trapplugin:RecordingBackend\n"
    )
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.setattr(mazebot.registry, "_default", None)
    folder = tmp_path / "trap"
    folder.mkdir()
    monkeypatch.setenv("TRAP_STOPS", str(folder / "stops"))
    return folder


def stopped_by(folder: Path) -> list[int]:
    """The pids of the processes that stopped a robot, in order."""
    stops = folder / "stops"
    return [int(pid) for pid in stops.read_text().split()] if stops.exists() else []


def trap_tree(folder: Path, at: int, action: str = "hang") -> str:
    tree = folder.parent / "trap.yaml"
    text = f"trees:\n  Main:\n    Trap: {{dir: {json.dumps(str(folder))}, at: {at}, action: {action}}}\n"
    tree.write_text(text, encoding="utf-8")
    return str(tree)


def sprung_pid(folder: Path, child: subprocess.Popen[str] | None = None) -> int:
    """The pid the trap writes when it springs, once it has (an event, not a sleep)."""
    deadline = time.monotonic() + WAIT_S
    while not (folder / "sprung").exists():
        assert time.monotonic() < deadline, "the trap never sprang"
        assert child is None or child.poll() is None, "mazebot ended before the trap sprang"
        time.sleep(0.01)
    return int((folder / "sprung").read_text())


def gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False


def the_odd_one(rows: list[TrialRow], outcome: str) -> TrialRow:
    """The one row with `outcome`; every other row escaped."""
    (odd,) = [r for r in rows if r.outcome == outcome]
    assert all(r.outcome == "escaped" for r in rows if r is not odd), rows
    return odd


def test_an_exception_is_an_error_row_that_says_how_to_reproduce_it(trap: Path) -> None:
    settings = RunSettings(tree=trap_tree(trap, at=1, action="raise"), backend="mock")
    rows = run_trials(settings, [None], n=3, seed=5, progress=False)
    assert [r.outcome for r in rows] == ["escaped", "error", "escaped"]
    error = rows[1]
    assert error.reason.startswith("ZeroDivisionError: float division by zero (at __init__.py:")
    assert error.reproduce == replay_command(replace(settings, seed=6))
    assert summarise(rows)[0].failures == {"error": 1}
    assert rows[0].reproduce is None  # a trial with a result replays with its seed alone


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_hung_trial_is_killed_and_reported_and_the_batch_goes_on(trap: Path, jobs: int) -> None:
    settings = RunSettings(tree=trap_tree(trap, at=1), backend="recording")
    # 3 s: the other trials take a small part of it, however busy the machine
    rows = run_trials(settings, [None], n=4, jobs=jobs, progress=False, trial_timeout_s=3)
    assert [r.trial for r in rows] == [1, 2, 3, 4]
    hung = the_odd_one(rows, "hung")
    assert jobs > 1 or hung.trial == 2  # one worker: the 2nd trial is the 2nd to get there
    assert "no result within 3 s of wall-clock time (--trial-timeout-s)" in hung.reason
    assert hung.reproduce == replay_command(replace(settings, seed=hung.seed))
    assert gone(sprung_pid(trap))  # its worker was killed, and reaped
    assert stopped_by(trap).count(os.getpid()) == 1  # and its robot stopped anew, from here
    table = format_table(rows, summarise(rows))
    line = next(x for x in table.splitlines() if "| hung " in x)
    assert f"reproduce: {hung.reproduce}" in line
    assert "failures: hung 1" in table
    (row,) = [r for r in json.loads(to_json(rows, summarise(rows)))["trials"] if r["reproduce"]]
    assert (row["outcome"], row["seed"], row["reproduce"]) == ("hung", hung.seed, hung.reproduce)


def test_the_cli_takes_the_trial_timeout_and_exits_1_for_a_hung_trial(
    trap: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["trials", trap_tree(trap, at=0), "--backend", "mock", "-n", "2", "--json"]
    assert main([*args, "--trial-timeout-s", "3", "--no-progress"]) == 1
    rows = json.loads(capsys.readouterr().out)["trials"]
    assert [r["outcome"] for r in rows] == ["hung", "escaped"]
    assert rows[0]["reason"].startswith("no result within 3 s of wall-clock time")
    assert rows[0]["reproduce"].startswith("mazebot run ")


def test_the_default_trial_timeout_follows_the_time_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    assert trials.default_trial_timeout_s(300.0) == 660.0  # for the default --time-limit-s
    assert _parser().parse_args(["trials", "x", "-n", "1"]).trial_timeout_s is None
    seen: list[float] = []
    real = trials.run_pool

    def spy(batch: list, idle: list, advance: object) -> list[TrialRow]:
        seen.extend(worker.timeout_s for worker in idle)
        return real(batch, idle, advance)  # type: ignore[arg-type]

    monkeypatch.setattr(trials, "run_pool", spy)
    settings = RunSettings(tree=str(ROOT / "trees" / "hill_climb.yaml"), backend="mock")
    run_trials(replace(settings, time_limit_s=50.0), [None], n=1, progress=False)
    run_trials(settings, [None], n=1, progress=False, trial_timeout_s=7.5)
    assert seen == [160.0, 7.5]


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_killed_worker_costs_its_own_trial_only(trap: Path, jobs: int) -> None:
    settings = RunSettings(tree=trap_tree(trap, at=2), backend="recording")
    killed: list[int] = []

    def kill_the_trapped_worker() -> None:
        pid = sprung_pid(trap)
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)

    killer = threading.Thread(target=kill_the_trapped_worker)
    killer.start()
    try:
        # no trial times out here: the kill, not the clock, ends the trapped one
        rows = run_trials(settings, [None], n=6, jobs=jobs, progress=False)
    finally:
        killer.join(WAIT_S)
    assert killed
    assert [r.trial for r in rows] == [1, 2, 3, 4, 5, 6]
    crashed = the_odd_one(rows, "crashed")
    assert jobs > 1 or crashed.trial == 3
    assert "the worker process died (killed by SIGKILL) during the trial" in crashed.reason
    assert crashed.reproduce == replay_command(replace(settings, seed=crashed.seed))
    assert len(list(trap.glob("call-*"))) == 6  # a new worker ran the trials after it
    assert stopped_by(trap).count(os.getpid()) == 1  # the dead worker's robot, stopped anew


@pytest.mark.parametrize("jobs", [1, 2])
@pytest.mark.parametrize("how", ["Ctrl-C", "SIGTERM"])
def test_ctrl_c_and_sigterm_end_a_batch_whose_node_hangs(
    trap: Path, tmp_path: Path, jobs: int, how: str
) -> None:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        filter(None, [str(tmp_path / "site"), env.get("PYTHONPATH")])
    )
    tree = trap_tree(trap, at=3)
    command = [
        sys.executable,
        "-m",
        "mazebot",
        "trials",
        tree,
        "--backend",
        "recording",
        "-n",
        "20",
    ]
    err = tmp_path / "stderr.txt"
    with err.open("w", encoding="utf-8") as err_file:
        child = subprocess.Popen(
            [*command, "--jobs", str(jobs), "--no-progress"],
            cwd=ROOT,
            env=env,
            stdout=subprocess.PIPE,
            stderr=err_file,
            text=True,
            start_new_session=True,  # its own process group, as a terminal's Ctrl-C reaches it
        )
    try:
        pid = sprung_pid(trap, child)  # the 4th trial hangs now; 3 have passed the trap
        start = time.monotonic()
        if how == "Ctrl-C":
            os.killpg(child.pid, signal.SIGINT)  # the terminal's Ctrl-C: every process
        else:
            os.kill(child.pid, signal.SIGTERM)  # `kill PID`: mazebot alone
        out, _ = child.communicate(timeout=WAIT_S)
        took = time.monotonic() - start
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    assert child.returncode == 130, err.read_text()
    # the behaviour under test: the batch ends within 2 s, the hung node notwithstanding
    assert took < 2.0, f"{how} took {took:.1f} s to end the batch"
    assert gone(pid)  # the hung worker was killed, not left behind
    assert child.pid in stopped_by(trap)  # and its robot stopped anew by mazebot itself
    listed = [line.split("|")[1:3] for line in out.splitlines() if line.startswith("| ")]
    rows = [(int(trial), result.strip()) for trial, result in listed if trial.strip().isdigit()]
    assert len(rows) >= 2 and {result for _, result in rows} == {"success"}, out
    if jobs == 1:
        assert rows == [(1, "success"), (2, "success"), (3, "success")]  # those before it
    assert "Traceback" not in err.read_text()


def test_the_reproduce_command_reads_back_as_the_same_settings(tmp_path: Path) -> None:
    settings = RunSettings(
        tree="trees/hill climb.yaml",  # a space: the command quotes it
        backend="mock",
        maze="mazes/dead_end.yaml",
        robot="robots/other.yaml",
        scenario="scenarios/x.yaml",
        seed=41,
        preset="paper",
        address="ev3dev.local:1234",
        overrides={"stop_cm": 12, "speed": 12.5, "label": "12", "on": True, "side": "left"},
        tick_s=0.02,
        time_limit_s=90.0,
    )
    command = replay_command(settings)
    argv = shlex.split(command)
    assert argv[:2] == ["mazebot", "run"]
    assert _settings(_parser().parse_args(argv[1:])) == settings
    plain = RunSettings(tree="trees/hill_climb.yaml", seed=3)
    assert replay_command(plain) == "mazebot run trees/hill_climb.yaml --seed 3"
