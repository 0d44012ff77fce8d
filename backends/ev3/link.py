"""The RPyC link to a brick that runs a classic RPyC server (`rpyc_classic`, brick_server.py).

A connection is what `rpyc.classic.connect` makes (a socket stream, ClassicService), with
bounded waits: connecting (the TCP connection and the server's first answer) gives up after
CONNECT_TIMEOUT_S in all, each request after REQUEST_TIMEOUT_S, the one that imports
python-ev3dev2 on the brick after IMPORT_TIMEOUT_S. When the link breaks, `stop_motors`
tries a new connection to brake the motors, since the brick's motors keep their last
command whatever the PC does.
"""

from __future__ import annotations

import time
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

CONNECT_TIMEOUT_S = 3.0  # the TCP connection and the server's first answer, in all
REQUEST_TIMEOUT_S = 3.0  # each request after that: a tick's readings and commands
IMPORT_TIMEOUT_S = 30.0  # the brick's first import of ev3dev2 takes seconds on its CPU
RESCUE_TIMEOUT_S = 2.0  # to connect again and stop the motors, after the link broke

LOST = (EOFError, ConnectionError, TimeoutError)
"""What RPyC raises when the other end is gone: closed, reset, or silent past the timeout."""

_IS_IT_RPYC = (
    "is an RPyC server running there, e.g. `rpyc_classic --host 0.0.0.0` or brick_server.py "
    "on the brick? (docs/ev3.md)"
)


class _Unanswered(Exception):
    """The server took the TCP connection but did not answer the first request: it was
    silent, closed the connection or reset it. The message says which, and where."""


def _connect(host: str, port: int, timeout_s: float) -> Any:
    """What rpyc.classic.connect(host, port) does, within `timeout_s` in all.

    Raises OSError when the port cannot be reached, _Unanswered when the server does not
    answer, and what RPyC raises when it answers in another protocol.
    """
    deadline = time.monotonic() + timeout_s
    try:
        stream = rpyc.SocketStream.connect(host, port, timeout=timeout_s, attempts=1)
    except ConnectionResetError as exc:  # accepted, and reset before connect() returned
        raise _Unanswered(_silence(f"{host}:{port}", EOFError(exc), timeout_s)) from exc
    # ClassicService asks for the server's root object while connecting: its first answer
    left_s = max(deadline - time.monotonic(), 0.001)
    try:
        connection = connect_stream(stream, ClassicService, {"sync_request_timeout": left_s})
    except (EOFError, TimeoutError) as exc:
        stream.close()
        raise _Unanswered(_silence(f"{host}:{port}", exc, timeout_s)) from exc
    except BaseException:
        stream.close()
        raise
    connection._config["sync_request_timeout"] = REQUEST_TIMEOUT_S  # rpyc reads it per request
    return connection


def _silence(where: str, exc: EOFError | TimeoutError, timeout_s: float) -> str:
    """How a server failed to answer: silent past the timeout, closed, or reset."""
    if isinstance(exc, TimeoutError):
        return f"the server at {where} did not answer within {timeout_s:g} s"
    cause = exc.args[0] if exc.args else None  # rpyc's SocketStream wraps the socket's error
    if isinstance(cause, ConnectionResetError):
        return f"the connection to {where} was reset by the server before it answered"
    return f"the server at {where} closed the connection before it answered"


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
            connection = _connect(host, port, CONNECT_TIMEOUT_S)
        except _Unanswered as exc:
            raise MazebotError(f"{exc}; {_IS_IT_RPYC}") from exc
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
        """The brick's python-ev3dev2 modules, imported there (within IMPORT_TIMEOUT_S)."""
        config = self.connection._config
        config["sync_request_timeout"] = IMPORT_TIMEOUT_S
        try:
            return Ev3dev2Modules(*(self.connection.modules[name] for name in MODULES))
        except TimeoutError as exc:
            raise MazebotError(
                f"importing python-ev3dev2 on the brick at {self.where}: no answer within "
                f"{IMPORT_TIMEOUT_S:g} s"
            ) from exc
        except Exception as exc:
            doing = "lost the link" if self.is_lost(exc) else "failed"
            raise MazebotError(
                f"importing python-ev3dev2 on the brick at {self.where} {doing}: {first_line(exc)}"
            ) from exc
        finally:
            config["sync_request_timeout"] = REQUEST_TIMEOUT_S

    def is_lost(self, exc: BaseException) -> bool:
        """Whether `exc` means the link is gone, rather than a device failing on the brick."""
        return isinstance(exc, LOST) or bool(self.connection.closed)

    def stop_motors(self, addresses: Sequence[str]) -> str | None:
        """Brake the large motors at `addresses` through a new connection: None, or why not."""
        try:
            connection = _connect(self.host, self.port, RESCUE_TIMEOUT_S)
        except Exception as exc:  # refused, unreachable, silent or hung up at once
            return f"cannot reconnect: {first_line(exc)}"
        try:
            motor = connection.modules["ev3dev2.motor"]
            for address in addresses:
                motor.LargeMotor(address).stop(stop_action=BRAKE)
        except TimeoutError:
            return f"no answer within {REQUEST_TIMEOUT_S:g} s"
        except Exception as exc:
            return first_line(exc)
        finally:
            with suppress(Exception):
                connection.close()
        return None

    def close(self) -> None:
        with suppress(Exception):  # a broken link has nothing left to close
            self.connection.close()
