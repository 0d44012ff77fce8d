"""The control nodes and decorators of the tree language, one to one with BehaviorTree.CPP v4.

Each maps onto the py_trees class whose semantics match; where none does, a small
mazebot class stands in: `Parallel` with BT.CPP's success and failure counts, and
`Timeout`, which reads the backend's clock instead of py_trees' wall clock.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import py_trees
from py_trees.behaviour import Behaviour
from py_trees.common import Status

from mazebot.context import RunContext
from mazebot.node_type import NodeType
from mazebot.ports import In


class Parallel(py_trees.composites.Parallel):
    """Ticks every unfinished child each tick, in order; succeeds at `success_count`
    successes and fails at `failure_count` failures (-1: all children), or once success
    is out of reach, halting the rest. As in BehaviorTree.CPP the counts are checked after
    each child, so the first child to reach one decides and the later ones wait."""

    def __init__(
        self, name: str, children: list[Behaviour], success_count: int, failure_count: int
    ):
        super().__init__(name, py_trees.common.ParallelPolicy.SuccessOnAll(), children)
        n = len(children)  # as in BehaviorTree.CPP, -1 is all children, -2 all but one ...
        self.success_count = max(n + success_count + 1, 0) if success_count < 0 else success_count
        self.failure_count = max(n + failure_count + 1, 0) if failure_count < 0 else failure_count

    def tick(self) -> Iterator[Behaviour]:
        if self.status != Status.RUNNING:
            for child in self.children:
                if child.status != Status.INVALID:
                    child.stop(Status.INVALID)
            self.initialise()
        new_status = Status.RUNNING
        for child in self.children:
            if child.status not in (Status.SUCCESS, Status.FAILURE):
                yield from child.tick()
            new_status = self._decide()
            if new_status != Status.RUNNING:
                break
        if new_status != Status.RUNNING:
            self.stop(new_status)
        self.status = new_status
        yield self

    def _decide(self) -> Status:
        successes = sum(c.status == Status.SUCCESS for c in self.children)
        failures = sum(c.status == Status.FAILURE for c in self.children)
        if successes >= self.success_count:
            return Status.SUCCESS
        if failures >= self.failure_count or len(self.children) - failures < self.success_count:
            return Status.FAILURE
        return Status.RUNNING


class Timeout(py_trees.decorators.Decorator):
    """Fails, halting its child, when the child runs longer than `after_s` of backend time."""

    def __init__(self, name: str, child: Behaviour, after_s: float) -> None:
        super().__init__(name, child)
        self.after_s = after_s
        self.deadline = 0.0

    def setup(self, **kwargs: Any) -> None:
        self.ctx: RunContext = kwargs["ctx"]

    def initialise(self) -> None:
        self.deadline = self.ctx.now() + self.after_s

    def update(self) -> Status:
        if self.decorated.status != Status.RUNNING:
            return self.decorated.status
        if self.ctx.now() >= self.deadline:
            self.feedback_message = f"timed out after {self.after_s:g} s"
            return Status.FAILURE
        return Status.RUNNING


def _retry(name: str, child: Behaviour, attempts: int) -> Behaviour:
    if attempts < 0:
        return py_trees.decorators.FailureIsRunning(name, child)
    return py_trees.decorators.Retry(name, child, attempts)


def _composite(memory: bool, selector: bool) -> Any:
    kind = py_trees.composites.Selector if selector else py_trees.composites.Sequence
    return lambda name, values, children: kind(name, memory, children)


def _decorator(kind: Any) -> Any:
    return lambda name, values, children: kind(name, children[0])


CONTROLS: tuple[NodeType, ...] = (
    NodeType.control(
        "Sequence",
        "Ticks its children in order; fails at the first failure, resumes at the running child.",
        _composite(memory=True, selector=False),
    ),
    NodeType.control(
        "ReactiveSequence",
        "Ticks its children in order from the first, every tick; fails at the first failure.",
        _composite(memory=False, selector=False),
    ),
    NodeType.control(
        "Fallback",
        "Tries its children in order until one succeeds, resuming at the running child.",
        _composite(memory=True, selector=True),
    ),
    NodeType.control(
        "ReactiveFallback",
        "Tries its children in order from the first, every tick, until one succeeds.",
        _composite(memory=False, selector=True),
    ),
    NodeType.control(
        "Parallel",
        "Ticks all children together; succeeds or fails when enough of them have.",
        lambda name, v, children: Parallel(name, children, v["success_count"], v["failure_count"]),
        ports=(
            In(
                "success_count",
                int,
                -1,
                doc="successes needed to succeed (-1: all children)",
                counts_children=True,
            ),
            In(
                "failure_count",
                int,
                1,
                doc="failures that make it fail (-1: all children)",
                counts_children=True,
            ),
        ),
    ),
    NodeType.decorator(
        "Inverter",
        "Turns success into failure and failure into success.",
        _decorator(py_trees.decorators.Inverter),
    ),
    NodeType.decorator(
        "ForceSuccess",
        "Succeeds when its child finishes, whatever the child returned.",
        _decorator(py_trees.decorators.FailureIsSuccess),
    ),
    NodeType.decorator(
        "ForceFailure",
        "Fails when its child finishes, whatever the child returned.",
        _decorator(py_trees.decorators.SuccessIsFailure),
    ),
    NodeType.decorator(
        "KeepRunningUntilFailure",
        "Restarts its child each time it succeeds; fails when it fails.",
        _decorator(py_trees.decorators.SuccessIsRunning),
    ),
    NodeType.decorator(
        "Repeat",
        "Runs its child `num_cycles` times while it succeeds; fails when the child fails.",
        lambda name, v, children: py_trees.decorators.Repeat(name, children[0], v["num_cycles"]),
        ports=(
            In("num_cycles", int, doc="how many successes make it succeed (-1: forever)", low=-1),
        ),
    ),
    NodeType.decorator(
        "RetryUntilSuccessful",
        "Restarts its child when it fails, up to `num_attempts` tries; succeeds when it succeeds.",
        lambda name, v, children: _retry(name, children[0], v["num_attempts"]),
        ports=(In("num_attempts", int, doc="tries before giving up (-1: forever)", low=-1),),
    ),
    NodeType.decorator(
        "Timeout",
        "Fails and halts its child when it runs longer than a time of the backend's clock.",
        lambda name, v, children: Timeout(name, children[0], v["after_s"]),
        ports=(In("after_s", float, unit="s", doc="backend time the child may run", low=0),),
    ),
)
