"""The RPyC link to a brick that runs a classic RPyC server (`rpyc_classic`, brick_server.py).

A connection is what `rpyc.classic.connect` makes (a socket stream, ClassicService),
with bounded waits: connecting gives up after CONNECT_TIMEOUT_S, a request
after REQUEST_TIMEOUT_S. When the link breaks, `stop_motors` tries a new connection to
brake the motors, since the brick's motors keep their last command whatever the PC does.
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import suppress
from importlib.metadata import version
from typing import Any

import rpyc
from mazebot.backends.ev3.modules import BRAKE, MODULES, Ev3dev2Modules, first_line
from rpyc.core.service import ClassicService
from rpyc.utils.factory import connect_stream

from mazebot.address import parse_address  # the engine's: the CLI checks --address too
from mazebot.errors import MazebotError

CONNECT_TIMEOUT_S = 3.0
REQUEST_TIMEOUT_S = 10.0  # the brick's first import of ev3dev2 takes a few seconds
RESCUE_TIMEOUT_S = 2.0  # to connect again and stop the motors, after the link broke

LOST = (EOFError, ConnectionError, TimeoutError)
"""What RPyC raises when the other end is gone: closed, reset, or silent past the timeout."""


def _connect(host: str, port: int, timeout_s: float, attempts: int) -> Any:
    """What rpyc.classic.connect(host, port) does, with bounded waits."""
    stream = rpyc.SocketStream.connect(host, port, timeout=timeout_s, attempts=attempts)
    return connect_stream(stream, ClassicService, {"sync_request_timeout": REQUEST_TIMEOUT_S})


class Link:
    """One classic RPyC connection to the brick at `host:port`."""

    def __init__(self, host: str, port: int, connection: Any) -> None:
        self.host = host
        self.port = port
        self.connection = connection

    @classmethod
    def open(cls, address: str) -> Link:
        host, port = parse_address(address)
        try:
            connection = _connect(host, port, CONNECT_TIMEOUT_S, attempts=2)
        except OSError as exc:
            raise MazebotError(
                f"cannot reach an RPyC server at {host}:{port} ({first_line(exc)}); is one "
                "running on the brick, e.g. `rpyc_classic --host 0.0.0.0`? (docs/ev3.md)"
            ) from exc
        except Exception as exc:  # it answered, but not in this rpyc's protocol
            mine = version("rpyc")
            raise MazebotError(
                f"the RPyC server at {host}:{port} does not answer as rpyc {mine} does "
                f"({first_line(exc)}); the brick needs rpyc {mine.split('.')[0]} too "
                "(docs/ev3.md)"
            ) from exc
        return cls(host, port, connection)

    @property
    def where(self) -> str:
        return f"{self.host}:{self.port}"

    def modules(self) -> Ev3dev2Modules:
        """The brick's python-ev3dev2 modules, imported there."""
        try:
            return Ev3dev2Modules(*(self.connection.modules[name] for name in MODULES))
        except Exception as exc:
            doing = "lost the link" if self.is_lost(exc) else "failed"
            raise MazebotError(
                f"importing python-ev3dev2 on the brick at {self.where} {doing}: {first_line(exc)}"
            ) from exc

    def is_lost(self, exc: BaseException) -> bool:
        """Whether `exc` means the link is gone, rather than a device failing on the brick."""
        return isinstance(exc, LOST) or bool(self.connection.closed)

    def stop_motors(self, addresses: Sequence[str]) -> str | None:
        """Brake the large motors at `addresses` through a new connection: None, or why not."""
        try:
            connection = _connect(self.host, self.port, RESCUE_TIMEOUT_S, attempts=1)
        except Exception as exc:  # refused, unreachable, or hung up at once
            return f"cannot reconnect: {first_line(exc)}"
        try:
            motor = connection.modules["ev3dev2.motor"]
            for address in addresses:
                motor.LargeMotor(address).stop(stop_action=BRAKE)
        except Exception as exc:
            return first_line(exc)
        finally:
            with suppress(Exception):
                connection.close()
        return None

    def close(self) -> None:
        with suppress(Exception):  # a broken link has nothing left to close
            self.connection.close()
