"""The RPyC link to a brick that runs a classic RPyC server (`rpyc_classic`, brick_server.py).

The agent's `Brick` (backends/ev3/agent.py) is run on the server, so the robot speaks the
same protocol as to the agent, one round trip a tick.

A connection is what `rpyc.classic.connect` makes (a socket stream, ClassicService), with
bounded waits: connecting (the TCP connection and the server's first answer) gives up after
CONNECT_TIMEOUT_S in all, each request after REQUEST_TIMEOUT_S, the one that imports
python-ev3dev2 on the brick after IMPORT_TIMEOUT_S. When the link breaks, `stop_motors`
`rescue` tries a new connection to brake the motors, since the brick's motors keep their
last command whatever the PC does.
"""

from __future__ import annotations

import json
import time
from contextlib import suppress
from importlib.metadata import version
from pathlib import Path
from typing import Any

import mazebot.backends.ev3.agent as agent
import rpyc
from mazebot.backends.ev3.channel import LinkLost
from mazebot.backends.ev3.modules import first_line
from rpyc.core.service import ClassicService
from rpyc.utils.factory import connect_stream

from mazebot.address import parse_address  # the engine's: the CLI checks --address too
from mazebot.errors import MazebotError

CONNECT_TIMEOUT_S = 3.0  # the TCP connection and the server's first answer, in all
REQUEST_TIMEOUT_S = 3.0  # each request after that: a tick's readings and commands
IMPORT_TIMEOUT_S = 30.0  # the brick's first import of ev3dev2 takes seconds on its CPU
RESCUE_TIMEOUT_S = 2.0  # to connect again and stop the motors, after the link broke

AGENT_SOURCE = Path(agent.__file__).read_text(encoding="utf-8")
"""What the server runs: the agent's Brick, without its server (`__name__` is not main)."""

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


class RpycChannel:
    """One classic RPyC connection to the brick at `host:port`, serving the agent's Brick.

    The agent's source is run on the server once; each request is then one call of its
    `Brick.handle_json`, one round trip, with JSON text each way.
    """

    def __init__(self, host: str, port: int, connection: Any) -> None:
        self.host = host
        self.port = port
        self.where: str | None = f"{host}:{port}"
        self.connection = connection
        self.round_trips = 0
        self._handle = self._brick()

    @classmethod
    def open(cls, address: str) -> RpycChannel:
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
        try:
            return cls(host, port, connection)
        except BaseException:
            connection.close()
            raise

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        try:
            reply = json.loads(self._handle(json.dumps(message)))
        except Exception as exc:
            if isinstance(exc, LOST) or self.connection.closed:
                raise LinkLost(f"{type(exc).__name__}: {first_line(exc)}") from exc
            raise MazebotError(f"the brick at {self.where} failed: {first_line(exc)}") from exc
        self.round_trips += 1
        return dict(reply)

    def rescue(self, hello: dict[str, Any]) -> str | None:
        try:
            connection = _connect(self.host, self.port, RESCUE_TIMEOUT_S)
        except Exception as exc:  # refused, unreachable, silent or hung up at once
            return f"cannot reconnect: {first_line(exc)}"
        try:
            channel = RpycChannel(self.host, self.port, connection)
            for message in (hello, {"stop": "brake"}):
                reply = channel.request(message)
                if "error" in reply:
                    return str(reply["error"])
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

    def _brick(self) -> Any:
        """The agent's Brick on the server, python-ev3dev2 imported there (within
        IMPORT_TIMEOUT_S): its `handle_json`, fetched once so a call is one round trip."""
        config = self.connection._config
        config["sync_request_timeout"] = IMPORT_TIMEOUT_S
        try:
            self.connection.execute(AGENT_SOURCE)
            return self.connection.namespace["Brick"]().handle_json
        except TimeoutError as exc:
            raise MazebotError(
                f"importing python-ev3dev2 on the brick at {self.where}: no answer within "
                f"{IMPORT_TIMEOUT_S:g} s"
            ) from exc
        except Exception as exc:
            lost = isinstance(exc, LOST) or self.connection.closed
            doing = "lost the link" if lost else "failed"
            raise MazebotError(
                f"importing python-ev3dev2 on the brick at {self.where} {doing}: {first_line(exc)}"
            ) from exc
        finally:
            config["sync_request_timeout"] = REQUEST_TIMEOUT_S
