"""The TCP link to the brick agent (backends/ev3/agent.py): one JSON line each way a tick.

Waits are bounded: connecting and the hello give up after CONNECT_TIMEOUT_S, each tick's
request after REQUEST_TIMEOUT_S. The agent brakes the motors by itself when this side
falls silent or goes away (its watchdog); `rescue` also tries a new connection to brake
them at once.
"""

from __future__ import annotations

import json
import socket
from contextlib import suppress
from typing import Any

from mazebot.backends.ev3.agent import DEFAULT_PORT
from mazebot.backends.ev3.channel import LinkLost
from mazebot.backends.ev3.modules import first_line

from mazebot.address import parse_address
from mazebot.errors import MazebotError

CONNECT_TIMEOUT_S = 3.0  # the TCP connection and the agent's answer to hello
REQUEST_TIMEOUT_S = 3.0  # each request after that

_IS_IT_THE_AGENT = "is the agent running on the brick, `python3 agent.py`? (docs/ev3.md)"


class AgentChannel:
    """One connection to the agent at `host:port`."""

    def __init__(self, host: str, port: int, sock: socket.socket) -> None:
        self.host, self.port = host, port
        self.where: str | None = f"{host}:{port}"
        self.sock = sock
        self.round_trips = 0
        self._buffer = b""

    @classmethod
    def open(cls, address: str) -> AgentChannel:
        """Connect, within CONNECT_TIMEOUT_S; a clear error when nothing answers there."""
        host, port = parse_address(address, DEFAULT_PORT)
        try:
            sock = socket.create_connection((host, port), timeout=CONNECT_TIMEOUT_S)
        except OSError as exc:
            raise MazebotError(
                f"cannot reach the brick agent at {host}:{port} ({first_line(exc)}); "
                f"{_IS_IT_THE_AGENT}"
            ) from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # a line is a message
        return cls(host, port, sock)

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        first = self.round_trips == 0
        self.sock.settimeout(CONNECT_TIMEOUT_S if first else REQUEST_TIMEOUT_S)
        try:
            self.sock.sendall(json.dumps(message).encode() + b"\n")
            line = self._line()
        except (OSError, EOFError) as exc:
            if first:
                raise MazebotError(self._unanswered(exc)) from exc
            raise LinkLost(_lost(exc)) from exc
        self.round_trips += 1
        try:
            reply = json.loads(line)
        except ValueError as exc:
            raise MazebotError(
                f"the brick at {self.where} does not speak the agent's protocol "
                f"(it answered {line[:60]!r}); {_IS_IT_THE_AGENT}"
            ) from exc
        if not isinstance(reply, dict):
            raise MazebotError(f"the agent at {self.where} answered {line[:60]!r}, not an object")
        return reply

    def rescue(self, hello: dict[str, Any]) -> str | None:
        try:
            host_port = f"[{self.host}]:{self.port}" if ":" in self.host else self.where
            channel = AgentChannel.open(str(host_port))
        except MazebotError as exc:
            return f"cannot reconnect: {exc}"
        try:
            for message in (hello, {"stop": "brake"}):
                reply = channel.request(message)
                if "error" in reply:
                    return str(reply["error"])
        except (MazebotError, LinkLost) as exc:
            return str(exc)
        finally:
            channel.close()
        return None

    def close(self) -> None:
        with suppress(OSError):
            self.sock.close()

    def _line(self) -> bytes:
        while b"\n" not in self._buffer:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise EOFError("connection closed by the agent")
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        return line

    def _unanswered(self, exc: BaseException) -> str:
        if isinstance(exc, TimeoutError):
            what = f"did not answer within {CONNECT_TIMEOUT_S:g} s"
        elif isinstance(exc, ConnectionResetError):
            what = "reset the connection before it answered"
        else:
            what = f"closed the connection before it answered ({first_line(exc)})"
        return f"the brick at {self.where} {what}; {_IS_IT_THE_AGENT}"


def _lost(exc: BaseException) -> str:
    if isinstance(exc, TimeoutError):
        return f"TimeoutError: no answer within {REQUEST_TIMEOUT_S:g} s"
    return f"{type(exc).__name__}: {first_line(exc)}"
