"""The tick loop: fixed-rate ticks of backend time, stop conditions, and the outcome.

Whatever ends a run (the tree's result, the backend's verdict, the time limit, Ctrl-C,
SIGTERM, an error) the motors are stopped first, then the tree is halted.

Ctrl-C and SIGTERM end the run at the next tick, through that normal shutdown. A node
whose tick hangs cannot stop Ctrl-C: when the tick loop has not seen the signal within
`GRACE_S` (plus a tick), or a second signal comes, KeyboardInterrupt is raised where the
run is, the shutdown stops the motors and halts the tree, and the outcome is `interrupted`
all the same. A signal that comes while the motors are being stopped waits until they are.
"""

from __future__ import annotations

import math
import signal
import threading
import traceback
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager, suppress
from typing import Any

import py_trees
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.compiler import CompiledTree
from mazebot.context import RunContext
from mazebot.kinematics import Kinematics
from mazebot.outcome import SUCCESSES, Outcome, success_reason
from mazebot.profile import SensorMount
from mazebot.robot import Robot, Verdict
from mazebot.trace import STATUS_LETTERS, TraceWriter
from mazebot.trace_maps import MapWriter

GRACE_S = 1.0
"""How long after Ctrl-C or SIGTERM (beyond one tick) the tick loop has to notice it before
the runner cuts the tick in progress short."""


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
        mounts: Mapping[str, SensorMount] | None = None,
        warn: Callable[[str], None] | None = None,
    ) -> None:
        if not (math.isfinite(tick_s) and tick_s > 0):
            raise ValueError(f"tick_s must be a finite number greater than 0, got {tick_s!r}")
        if not time_limit_s > 0:  # inf is no limit
            raise ValueError(f"time_limit_s must be greater than 0, got {time_limit_s!r}")
        self.tree = tree
        self.robot = robot
        self.tick_s = tick_s
        self.time_limit_s = time_limit_s
        self.trace = trace
        self.header = header or {}
        self.warn = warn
        self.blackboard = RunBlackboard(tree.keys, tree.source.blackboard)
        self.ctx = RunContext(robot, kinematics, self.blackboard, mounts)
        self.maps = MapWriter(self.blackboard, trace) if trace else None
        self.nodes = list(tree.root.iterate())
        self._reset()

    def _reset(self) -> None:
        """The state of one run."""
        self.interrupted = ""  # "stopped by SIGINT" once a signal came
        self._signals_seen = 0
        self._stopping = False  # the motors are being stopped: a signal waits
        self._timer_armed = False
        self._previous_alarm: tuple[Any, tuple[float, float]] | None = None
        self._cut_short = False  # a KeyboardInterrupt raised by this runner is on its way
        self._start = 0.0
        self._ticks = 0
        self._overruns = 0
        self._distance = 0.0

    def run(self) -> Outcome:
        """Tick until something ends the run; the outcome says what."""
        self._reset()
        with self._signals():
            try:
                outcome = self._run_tree()
            finally:
                self._disarm()
                try:
                    self._shutdown()
                except KeyboardInterrupt:  # a hanging halt cut short, the motors stopped
                    if not self._cut_short:
                        raise  # not this runner's; a run's own error goes on unhidden
        if self.trace:
            self.trace.write({"outcome": outcome.as_dict()})
        return outcome

    def _run_tree(self) -> Outcome:
        """Set the tree up and tick it; a tick cut short after Ctrl-C is `interrupted`."""
        try:
            py_trees.trees.setup(self.tree.root, ctx=self.ctx)
            self._write_header()
            return self._loop()
        except KeyboardInterrupt as interrupt:
            if not self._cut_short:
                raise  # not this runner's: a caller's Ctrl-C handler, say
            return self._cut_short_outcome(interrupt)

    def _loop(self) -> Outcome:
        robot, ctx, tick = self.robot, self.ctx, self.tree.root.tick_once
        self._start = start = robot.now()
        deadline = start
        last_travel = ctx.kinematics.travelled_cm(*robot.wheel_positions())
        while True:
            ctx.new_tick()
            tick()
            self._ticks += 1
            travel = ctx.kinematics.travelled_cm(*robot.wheel_positions())
            self._distance += abs(travel - last_travel)
            last_travel = travel
            if self.trace:
                self._write_tick()
            elapsed = robot.now() - start
            ending = self._ending(elapsed)
            if ending is not None:
                self._disarm()  # the loop has seen the signal, if one came
                verdict, judged_by = ending
                return self._outcome(verdict, judged_by, elapsed)
            deadline += self.tick_s
            self._count_overrun(robot.now() - deadline)
            robot.advance(deadline)

    def _count_overrun(self, late_s: float) -> None:
        """A tick that ended past the next one's start overran its period: counted, and
        told once."""
        if late_s <= 0:
            return
        self._overruns += 1
        if self._overruns == 1 and self.warn is not None:
            self.warn(
                f"tick {self._ticks} overran its {self.tick_s:g} s period by "
                f"{late_s * 1000:.0f} ms (the link or the tree is slower than --tick-s); "
                "the run goes on, and the outcome counts the ticks that overran"
            )

    def _outcome(self, verdict: Verdict, judged_by: str, elapsed: float) -> Outcome:
        """The outcome of a verdict; a referee's success is told with the tree's turns."""
        turns = self.ctx.stats.turns
        success = verdict.outcome in SUCCESSES
        reason = verdict.reason
        if success and judged_by == "referee":
            reason = success_reason(verdict.outcome, turns, verdict.time_s)
        return Outcome(
            verdict.outcome,
            reason,
            elapsed,
            self._ticks,
            turns,
            self._distance,
            judged_by,
            None if success else verdict.turn or None,
            verdict.details,
            self._overruns,
        )

    def _cut_short_outcome(self, interrupt: KeyboardInterrupt) -> Outcome:
        """`interrupted`, when the signal had to be raised into the run: where it was."""
        node = _innermost_node(interrupt)
        where = node and (self.tree.paths.get(id(node)) or node.name)
        reason = f"{self.interrupted}; the tick in progress did not return, cut short" + (
            f" in {where}" if where else ""
        )
        try:
            elapsed = self.robot.now() - self._start if self._ticks else 0.0
        except Exception:  # the robot's clock is not worth a second error here
            elapsed = 0.0
        return self._outcome(Verdict("interrupted", reason), "runner", elapsed)

    def _ending(self, elapsed: float) -> tuple[Verdict, str] | None:
        """How the run ended and who judged it (referee, tree or runner), or None.

        The backend's referee judges the runner's own ending (did the tree's success get
        the robot out? why did a failure or a timeout happen?); an interruption is not
        judged."""
        verdict = self.robot.verdict()
        if verdict is not None:
            return verdict, "referee"
        own = self._own_ending(elapsed)
        if own is None or own[0].outcome == "interrupted":
            return own
        ending, judged_by = own
        judged = self.robot.final_verdict(ending)
        if judged is None:
            return own
        return judged, "referee" if ending.outcome in SUCCESSES else judged_by

    def _own_ending(self, elapsed: float) -> tuple[Verdict, str] | None:
        """The tree's success or failure, an interruption, the time limit, or None."""
        root = self.tree.root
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
        self._stopping = True  # Ctrl-C now must not cut the stop itself short
        stopped: Exception | None = None
        try:
            self.robot.stop()
        except Exception as exc:  # a lost connection must not hide the first error
            stopped = exc
        finally:
            self._stopping = False
        if self.interrupted:
            self._arm()  # a halt that hangs after Ctrl-C is cut short too
        try:
            with suppress(Exception):
                self.tree.root.stop(Status.INVALID)
        finally:
            self._disarm()
            try:
                self._write_final_maps()
            finally:  # a second Ctrl-C in it: the entries go, the stop is written all the same
                self.blackboard.close()
                if self.trace:
                    self._write_stop(stopped)

    def _write_final_maps(self) -> None:
        """The robot's maps as the run left them, before the stop line."""
        if self.maps is None:
            return
        t = None
        with suppress(Exception):  # a lost link has no clock to read
            t = self.robot.now()
        with suppress(Exception):  # nor may a map that cannot be written hide the run's end
            self.maps.write_final(t)

    def _write_stop(self, failed: Exception | None) -> None:
        """The runner's last stop, after the last tick: a trace shows the motors stopped."""
        assert self.trace is not None
        record: dict[str, Any] = {}
        with suppress(Exception):  # a lost link has no clock to read
            record["t"] = self.robot.now()
        if failed is not None:
            record["failed"] = f"{type(failed).__name__}: {failed}"
        else:
            record["command"] = [0.0, 0.0]
            with suppress(Exception):
                record["wheels"] = list(self.robot.wheel_positions())
                pose = self.robot.pose()
                if pose is not None:
                    record["pose"] = list(pose)
        self.trace.write({"stop": record})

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
        io_s = getattr(self.robot, "io_s", None)  # a link's backend: the tick's exchange
        if io_s is not None:
            record["io_ms"] = round(io_s * 1000, 2)
        tip = self.tree.root.tip()
        if tip is not None:
            record["active"] = tip.name
        self.trace.write(record)
        if self.maps:
            self.maps.write_changed(record["t"])

    @contextmanager
    def _signals(self) -> Iterator[None]:
        """Ctrl-C and SIGTERM end the run at the next tick, through the normal shutdown;
        the caller's handlers (and alarm) are back when the run is over."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        previous = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield
        finally:
            self._disarm()
            for sig, handler in previous.items():
                signal.signal(sig, handler)
            if self._previous_alarm is not None:
                handler, (delay, interval) = self._previous_alarm
                signal.signal(signal.SIGALRM, handler)
                if delay > 0:
                    signal.setitimer(signal.ITIMER_REAL, delay, interval)

    def _on_signal(self, signum: int, _frame: Any) -> None:
        self._signals_seen += 1
        if not self.interrupted:
            self.interrupted = f"stopped by {signal.Signals(signum).name}"
        if self._stopping:
            return  # the motors first; the shutdown goes on from here
        if self._signals_seen > 1:  # the second Ctrl-C: now, whatever the tick is doing
            self._raise()
        self._arm()

    def _arm(self) -> None:
        """Raise into the run if the tick loop has not noticed the signal in time."""
        if not hasattr(signal, "setitimer"):
            return  # no alarms on this system: the second Ctrl-C still gets through
        if self._previous_alarm is None:
            handler = signal.signal(signal.SIGALRM, self._on_alarm)
            self._previous_alarm = (handler, signal.getitimer(signal.ITIMER_REAL))
        self._timer_armed = True
        signal.setitimer(signal.ITIMER_REAL, GRACE_S + self.tick_s)

    def _disarm(self) -> None:
        if self._timer_armed:
            self._timer_armed = False
            signal.setitimer(signal.ITIMER_REAL, 0)

    def _on_alarm(self, _signum: int, _frame: Any) -> None:
        if self._timer_armed:  # never while stopping: the timer is disarmed before
            self._timer_armed = False
            self._raise()

    def _raise(self) -> None:
        self._cut_short = True
        raise KeyboardInterrupt(self.interrupted)


def _innermost_node(exc: BaseException) -> py_trees.behaviour.Behaviour | None:
    """The innermost tree node that was running where `exc` was raised."""
    found = None
    for frame, _line in traceback.walk_tb(exc.__traceback__):
        node = frame.f_locals.get("self")
        if isinstance(node, py_trees.behaviour.Behaviour):
            found = node
    return found
