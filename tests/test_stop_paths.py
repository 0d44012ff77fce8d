"""Each path that stops the motors, observed at the moment it should act.

The runner stops the motors once more when a run ends, and that last stop would hide a
path that forgot to stop. So each test here keeps the run going after the moment under
test (HOLD keeps the tree RUNNING without touching the motors), and looks at the commands
the mock recorded at that tick and at whether the wheels turned afterwards.
"""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.mock import MockRobot
from py_trees.common import Status

from mazebot.compiler import CompiledTree, compile_tree
from mazebot.node import Leaf
from mazebot.node_type import NodeType
from mazebot.ports import In
from mazebot.registry import discover
from mazebot.trace import read_trace

OPEN = "segments:\n  - sensors: {}\n"
WALL_AHEAD = "segments:\n  - sensors: {front: {start_cm: 40}, left: 30, right: 20}\n"
HOLD = "KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 1000}}"
"""Keeps the tree RUNNING for the rest of the run and sends no command."""
LIMIT_S = 2.0


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


def then_hold(first: str) -> str:
    return tree(f"Sequence:\n  - {first}\n  - {HOLD}\n")


def ending_tick(trace_path: Path, node_type: str) -> dict[str, Any]:
    """The trace's tick at which the first node of a type stopped RUNNING."""
    header, ticks, _ = read_trace(trace_path)
    index = next(i for i, n in enumerate(header["nodes"]) if n[2] == node_type)
    was_running = False
    for tick in ticks:
        status = tick["status"][index]
        if was_running and status != "R":
            return tick
        was_running = status == "R"
    raise AssertionError(f"{node_type} never ended after running")


def commands_at(robot: MockRobot, time_s: float) -> list[tuple[float, float]]:
    """The wheel speeds commanded at one tick (a trace rounds its times to 0.1 ms)."""
    return [(c.left_deg_s, c.right_deg_s) for c in robot.commands if abs(c.time_s - time_s) < 1e-4]


def only_stops_after(robot: MockRobot, time_s: float) -> bool:
    later = [c for c in robot.commands if c.time_s > time_s + 1e-4]
    return all(c.left_deg_s == c.right_deg_s == 0.0 for c in later)


@pytest.mark.parametrize(
    ("action", "ends"),
    [
        ("DriveDistance: {distance_cm: 5, speed_cm_s: 10}", "succeeds"),
        ("Turn: {angle_deg: 45, speed_deg_s: 90}", "succeeds"),
        ("DriveUntil: {below_cm: 5, timeout_s: 0.5}", "times out"),  # open space: no wall
        ("DriveDistance: {distance_cm: 50, timeout_s: 0.5}", "times out"),
        ("Turn: {angle_deg: 360, speed_deg_s: 90, timeout_s: 0.5}", "times out"),
    ],
)
def test_an_action_that_ends_stops_the_motors_at_that_tick(
    make_tree, make_mock, run_tree, tmp_path, action, ends
) -> None:
    body = then_hold(action) if ends == "succeeds" else tree(f"Fallback:\n  - {action}\n  - {HOLD}")
    robot = make_mock(OPEN)
    outcome = run_tree(make_tree(body), robot, trace=True, time_limit_s=LIMIT_S)
    assert outcome.outcome == "timeout"  # HOLD kept the run going to the time limit
    end = ending_tick(tmp_path / "trace.jsonl", action.split(":")[0])
    assert 0.0 < end["t"] < LIMIT_S - 0.5
    assert commands_at(robot, end["t"])[-1:] == [(0.0, 0.0)]  # its own stop, not the runner's
    assert only_stops_after(robot, end["t"])
    assert list(robot.wheel_positions()) == pytest.approx(end["wheels"], abs=1e-3)  # stayed


def test_an_action_halted_by_its_parent_stops_the_motors_at_that_tick(
    make_tree, make_mock, run_tree
) -> None:
    body = f"""
Fallback:
  - ReactiveSequence:
      - SensorAbove: {{sensor: front, cm: 21}}
      - DriveUntil: {{below_cm: 5, speed_cm_s: 10}}
  - {HOLD}
"""
    robot = make_mock(WALL_AHEAD)
    outcome = run_tree(make_tree(tree(body)), robot, tick_s=0.25, time_limit_s=5.0)
    assert outcome.outcome == "timeout"
    # 40 cm ahead at 10 cm/s: the guard reads 20 cm at 2.0 s and halts the running drive.
    assert commands_at(robot, 2.0) == [(0.0, 0.0)]
    assert only_stops_after(robot, 2.0)
    assert robot.distance_cm("front") == pytest.approx(20.0, abs=1e-6)


def test_an_action_whose_goal_is_reached_at_once_still_stops_the_motors(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(WALL_AHEAD)
    robot.set_wheel_speeds(200.0, 200.0)  # whatever ran before left the wheels turning
    tree_text = then_hold("DriveUntil: {below_cm: 100}")  # 40 < 100 on its first tick
    outcome = run_tree(make_tree(tree_text), robot, time_limit_s=LIMIT_S)
    assert outcome.outcome == "timeout"
    assert commands_at(robot, 0.0) == [(200.0, 200.0), (0.0, 0.0)]
    assert robot.wheel_positions() == (0.0, 0.0)


def test_stop_stops_motors_left_running(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(OPEN)
    robot.set_wheel_speeds(200.0, -100.0)
    outcome = run_tree(make_tree(then_hold("Stop")), robot, time_limit_s=LIMIT_S)
    assert outcome.outcome == "timeout"
    assert commands_at(robot, 0.0) == [(200.0, -100.0), (0.0, 0.0)]
    assert robot.wheel_positions() == (0.0, 0.0)  # it never moved


# -- the runner's own stop: first, and whatever the tree does


class Events:
    """The order of what happens around the end of a run: the tree's ticks, the robot's
    stops and the nodes' terminations (observed, not changed)."""

    def __init__(self, robot: MockRobot, compiled: CompiledTree) -> None:
        self.log: list[tuple[str, str]] = []
        robot_stop = robot.stop

        def stop() -> None:
            self.log.append(("stop", ""))
            robot_stop()

        robot.stop = stop  # type: ignore[method-assign]
        root = compiled.root
        tick_once = root.tick_once

        def tick() -> None:
            tick_once()
            self.log.append(("ticked", ""))

        root.tick_once = tick  # type: ignore[method-assign]
        for node in root.iterate():
            self._watch(node)

    def _watch(self, node: Any) -> None:
        terminate = node.terminate

        def watched(new_status: Status) -> None:
            self.log.append(("terminate", f"{type(node).__name__}:{new_status.name}"))
            terminate(new_status)

        node.terminate = watched

    def after_the_last_tick(self) -> list[tuple[str, str]]:
        last = max(i for i, (kind, _) in enumerate(self.log) if kind == "ticked")
        return self.log[last + 1 :]


def lose_link_at_1_s(robot: MockRobot) -> None:
    advance = robot.advance

    def advance_or_fail(until_s: float) -> None:
        if robot.now() >= 1.0:
            raise EOFError("connection to the brick lost")
        advance(until_s)

    robot.advance = advance_or_fail  # type: ignore[method-assign]


@pytest.mark.parametrize("ending", ["timeout", "error"])
def test_the_runner_stops_the_motors_before_it_halts_the_tree(
    make_tree, make_mock, run_tree, ending
) -> None:
    robot = make_mock("segments:\n  - sensors: {front: {start_cm: 200}, left: 12, right: 12}\n")
    if ending == "error":
        lose_link_at_1_s(robot)
    compiled = make_tree(tree("DriveUntil: {below_cm: 10}"))
    events = Events(robot, compiled)
    if ending == "error":
        with pytest.raises(EOFError):
            run_tree(compiled, robot)
    else:
        assert run_tree(compiled, robot, time_limit_s=1.0).outcome == "timeout"
    shutdown = events.after_the_last_tick()
    assert shutdown[0] == ("stop", "")  # the motors first (README: "the motors are stopped
    assert ("terminate", "DriveUntil:INVALID") in shutdown[1:]  # first"), then the tree halted
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)


class DriveForever(Leaf):
    """Drive forward and keep running (a node of another library that never stops)."""

    ports = (In("speed_cm_s", float, 10.0, "cm/s", "forward speed"),)
    speed_cm_s: float

    def update(self) -> Status:
        self.ctx.drive(self.speed_cm_s)
        return Status.RUNNING


@pytest.fixture
def with_plugin(tmp_path: Path, paper_robot: Any) -> Any:
    """Compile a tree whose nodes may include DriveForever."""
    registry = discover()
    registry.add(NodeType.leaf(DriveForever, origin="tests:stop_paths"))

    def make(body: str) -> CompiledTree:
        path = tmp_path / "plugin_tree.yaml"
        path.write_text(tree(body), encoding="utf-8")
        return compile_tree(path, sensors=paper_robot.sensor_names, registry=registry)

    return make


@pytest.mark.parametrize("ending", ["timeout", "tree failed", "SIGTERM", "error"])
def test_the_runner_stops_motors_that_no_node_stops(
    with_plugin, make_mock, run_tree, ending
) -> None:
    robot = make_mock(WALL_AHEAD)
    body = "DriveForever"
    if ending == "tree failed":  # the guard fails at 30 cm and halts the drive, which goes on
        body = "ReactiveSequence:\n  - SensorAbove: {sensor: front, cm: 30}\n  - DriveForever"
    if ending == "error":
        lose_link_at_1_s(robot)
    if ending == "SIGTERM":
        advance = robot.advance

        def advance_and_term(until_s: float) -> None:
            if robot.now() >= 1.0:
                signal.raise_signal(signal.SIGTERM)
            advance(until_s)

        robot.advance = advance_and_term  # type: ignore[method-assign]
    compiled = with_plugin(body)
    if ending == "error":
        with pytest.raises(EOFError):
            run_tree(compiled, robot, time_limit_s=3.0)
    else:
        outcome = run_tree(compiled, robot, time_limit_s=3.0)
        expected = {"timeout": "timeout", "tree failed": "failed", "SIGTERM": "interrupted"}
        assert outcome.outcome == expected[ending]
    before, last = robot.commands[-2:]
    assert before.left_deg_s > 0  # the node's drive was on until the end ...
    assert (last.left_deg_s, last.right_deg_s) == (0.0, 0.0)  # ... and the runner stopped it


def test_the_callers_signal_handlers_are_restored_after_a_run(
    make_tree, make_mock, run_tree
) -> None:
    seen: list[int] = []

    def mine(signum: int, _frame: Any) -> None:
        seen.append(signum)

    before = {s: signal.signal(s, mine) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        outcome = run_tree(make_tree(tree("DriveDistance: {distance_cm: 3}")), make_mock(OPEN))
        assert outcome.outcome == "escaped"
        assert signal.getsignal(signal.SIGTERM) is mine
        assert signal.getsignal(signal.SIGINT) is mine
        signal.raise_signal(signal.SIGTERM)  # the caller's handler gets it, not the old run
        assert seen == [signal.SIGTERM]
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)


def test_sigterm_during_a_run_ends_that_run_at_the_next_tick(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(OPEN)
    advance = robot.advance

    def term_once_at_half_a_second(until_s: float) -> None:
        if robot.now() == 0.5:
            signal.raise_signal(signal.SIGTERM)
        advance(until_s)

    robot.advance = term_once_at_half_a_second  # type: ignore[method-assign]
    body = tree("DriveUntil: {below_cm: 10}")
    first = run_tree(make_tree(body), robot, tick_s=0.25)
    assert (first.outcome, first.judged_by, first.reason) == (
        "interrupted",
        "runner",
        "stopped by SIGTERM",
    )
    assert first.time_s == 0.75  # the tick after the signal
    assert first.exit_code == 130
    again = run_tree(make_tree(body), make_mock(OPEN), tick_s=0.25, time_limit_s=1.0)
    assert again.outcome == "timeout"  # the next run starts uninterrupted
