"""A channel to a brick's `agent.Brick`: one request and one reply, three ways to get there.

The EV3 robot speaks the agent's protocol (backends/ev3/agent.py) to whatever runs a
`Brick`: the agent over TCP (`agent_link`), an RPyC server (`link`), or this process
(`LocalChannel`, for boards with ev3dev's drivers and a recent Python). Each counts its
round trips, and raises `LinkLost` when the other end is gone.
"""

from __future__ import annotations

import time
from typing import Any, Protocol

from mazebot.backends.ev3.agent import Brick
from mazebot.backends.ev3.modules import Ev3dev2Modules


class LinkLost(Exception):
    """The other end is gone: closed, reset, or silent past the timeout."""


class Channel(Protocol):
    """Requests to a Brick; `where` is None for one in this process."""

    where: str | None
    round_trips: int

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        """One request, its reply; raises LinkLost when the brick is out of reach."""

    def rescue(self, hello: dict[str, Any]) -> str | None:
        """After LinkLost: brake the motors of `hello` over a new connection; None, or why not."""

    def close(self) -> None: ...


class LocalChannel:
    """The Brick in this process, on this machine's python-ev3dev2: nothing to lose."""

    def __init__(self, modules: Ev3dev2Modules | None = None) -> None:
        self.where: str | None = None
        self.round_trips = 0  # none cross a link: this counts the exchanges
        self.brick = Brick(modules or Ev3dev2Modules.local(), lambda s: time.sleep(s))

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        self.round_trips += 1
        return self.brick.handle(message)

    def rescue(self, hello: dict[str, Any]) -> str | None:
        return None

    def close(self) -> None:
        pass
