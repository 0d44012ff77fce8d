"""The tick loop: fixed-rate ticks of backend time, stop conditions, and the outcome.

Whatever ends a run (the tree's result, the backend's verdict, the time limit, Ctrl-C,
SIGTERM, an error) the motors are stopped first, then the tree is halted.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from typing import Any

import py_trees
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.compiler import CompiledTree
from mazebot.context import RunContext
from mazebot.kinematics import Kinematics
from mazebot.outcome import Outcome
from mazebot.robot import Robot, Verdict
from mazebot.trace import STATUS_LETTERS, TraceWriter


class Runner:
    """Runs one compiled tree on one robot."""

    def __init__(
        self,
        tree: CompiledTree,
        robot: Robot,
        kinematics: Kinematics,
        *,
        tick_s: float = 0.05,
        time_limit_s: float = 300.0,
        trace: TraceWriter | None = None,
        header: dict[str, Any] | None = None,
    ) -> None:
        self.tree = tree
        self.robot = robot
        self.tick_s = tick_s
        self.time_limit_s = time_limit_s
        self.trace = trace
        self.header = header or {}
        self.blackboard = RunBlackboard(tree.keys, tree.source.blackboard)
        self.ctx = RunContext(robot, kinematics, self.blackboard)
        self.nodes = list(tree.root.iterate())
        self.interrupted = ""

    def run(self) -> Outcome:
        """Tick until something ends the run; the outcome says what."""
        try:
            with self._signals():
                py_trees.trees.setup(self.tree.root, ctx=self.ctx)
                self._write_header()
                outcome = self._loop()
        finally:
            self._shutdown()
        if self.trace:
            self.trace.write({"outcome": outcome.as_dict()})
        return outcome

    def _loop(self) -> Outcome:
        robot, ctx, tick = self.robot, self.ctx, self.tree.root.tick_once
        start = robot.now()
        deadline = start
        ticks = 0
        distance = 0.0
        last_travel = ctx.kinematics.travelled_cm(*robot.wheel_positions())
        while True:
            ctx.new_tick()
            tick()
            ticks += 1
            travel = ctx.kinematics.travelled_cm(*robot.wheel_positions())
            distance += abs(travel - last_travel)
            last_travel = travel
            if self.trace:
                self._write_tick()
            elapsed = robot.now() - start
            ending = self._ending(elapsed)
            if ending is not None:
                verdict, judged_by = ending
                failed_at = None if verdict.outcome == "escaped" else verdict.turn or None
                return Outcome(
                    verdict.outcome,
                    verdict.reason,
                    elapsed,
                    ticks,
                    ctx.stats.turns,
                    distance,
                    judged_by,
                    failed_at,
                    verdict.details,
                )
            deadline += self.tick_s
            robot.advance(deadline)

    def _ending(self, elapsed: float) -> tuple[Verdict, str] | None:
        """How the run ended and who judged it (referee, tree or runner), or None."""
        root = self.tree.root
        verdict = self.robot.verdict()
        if verdict is None and root.status == Status.SUCCESS:
            verdict = self.robot.final_verdict()  # did it really get out?
        if verdict is not None:
            return verdict, "referee"
        if root.status == Status.SUCCESS:
            return Verdict("escaped", "the tree succeeded"), "tree"
        if root.status == Status.FAILURE:
            tip = root.tip()
            where = (
                f" at {tip.name}: {tip.feedback_message}" if tip and tip.feedback_message else ""
            )
            return Verdict("failed", f"the tree failed{where}"), "tree"
        if self.interrupted:
            return Verdict("interrupted", self.interrupted), "runner"
        if elapsed >= self.time_limit_s:
            return Verdict("timeout", f"no result after {self.time_limit_s:g} s"), "runner"
        return None

    def _shutdown(self) -> None:
        with suppress(Exception):  # a lost connection must not hide the first error
            self.robot.stop()
        with suppress(Exception):
            self.tree.root.stop(Status.INVALID)
        self.blackboard.close()

    def _write_header(self) -> None:
        if self.trace:
            nodes = [[self.tree.paths.get(id(n), ""), n.name, type(n).__name__] for n in self.nodes]
            self.trace.write({"header": {**self.header, "tick_s": self.tick_s, "nodes": nodes}})

    def _write_tick(self) -> None:
        assert self.trace is not None
        ctx = self.ctx
        readings = {name: ctx.distance(name) for name in self.robot.sensor_names}
        record: dict[str, Any] = {
            "t": self.robot.now(),
            "readings": readings,
            "command": list(ctx.command),
            "wheels": list(self.robot.wheel_positions()),
            "status": "".join(STATUS_LETTERS[n.status.name] for n in self.nodes),
        }
        pose = self.robot.pose()
        if pose is not None:
            record["pose"] = list(pose)
        tip = self.tree.root.tip()
        if tip is not None:
            record["active"] = tip.name
        self.trace.write(record)

    @contextmanager
    def _signals(self) -> Iterator[None]:
        """Ctrl-C and SIGTERM end the run at the next tick, through the normal shutdown."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def interrupt(signum: int, _frame: Any) -> None:
            self.interrupted = f"stopped by {signal.Signals(signum).name}"

        previous = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            for sig, handler in previous.items():
                signal.signal(sig, handler)
