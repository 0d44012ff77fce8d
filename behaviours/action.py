"""The base of actions: non-blocking, bounded in backend time, motors stopped when done."""

from __future__ import annotations

from py_trees.common import Status

from mazebot.node import Leaf
from mazebot.ports import In, Port


def timeout_port(default_s: float) -> Port:
    return In(
        "timeout_s", float, default_s, "s", "fail if not done after this much backend time", low=0
    )


class Action(Leaf):
    """An action runs over many ticks. It fails at its own timeout, and stops the motors
    whenever it ends: success, failure, or interrupted by its parent."""

    timeout_s: float

    def initialise(self) -> None:
        super().initialise()
        self.started_s = self.ctx.now()

    def update(self) -> Status:
        if self.ctx.now() - self.started_s >= self.timeout_s:
            self.feedback_message = f"timed out after {self.timeout_s:g} s"
            return Status.FAILURE
        return self.step()

    def step(self) -> Status:
        """One tick of the action's work, once the timeout has been checked."""
        raise NotImplementedError

    def terminate(self, new_status: Status) -> None:
        if self.status == Status.RUNNING or new_status != Status.INVALID:
            self.ctx.stop()
