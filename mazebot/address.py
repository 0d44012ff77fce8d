"""`--address HOST[:PORT]`: where the EV3's agent or RPyC server listens, parsed once for
every user.

A pure function of the text, so the command line checks an address before anything runs,
and the EV3 backend's links (`mazebot.backends.ev3.agent_link` and `.link`, each with its
own default port) read it the same way.
"""

from __future__ import annotations

import ipaddress
import re
from urllib.parse import urlsplit

from mazebot.errors import MazebotError

DEFAULT_PORT = 18812
"""The port of RPyC's classic server (`rpyc.utils.classic.DEFAULT_SERVER_PORT`); the agent's
is its own (`mazebot.backends.ev3.agent.DEFAULT_PORT`)."""

_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")


def address_problem(address: str, default_port: int = DEFAULT_PORT) -> str | None:
    """What is wrong with `address` as HOST or HOST:PORT, or None when it is fine."""
    try:
        _split(address, default_port)
    except ValueError as exc:
        return str(exc)
    return None


def parse_address(address: str, default_port: int = DEFAULT_PORT) -> tuple[str, int]:
    """`host` or `host:port` (IPv6 in brackets) -> (host, port); the port defaults to 18812.

    Raises MazebotError naming the flag and what was expected."""
    try:
        return _split(address, default_port)
    except ValueError as exc:
        raise MazebotError(f"--address {address!r}: {exc}") from None


def _split(address: str, default_port: int) -> tuple[str, int]:
    expected = (
        f"expected HOST or HOST:PORT, e.g. ev3dev.local or 192.168.1.20:{default_port} "
        "([::1]:PORT for IPv6)"
    )
    try:
        parts = urlsplit("//" + address)
        port = parts.port
    except ValueError:  # '[::1' (an unclosed bracket), ':port', ':99999'
        raise ValueError(expected) from None
    host = parts.hostname or ""
    netloc = parts.netloc
    if (
        not host
        or parts.path
        or parts.query
        or parts.fragment
        or "@" in netloc
        or netloc.endswith(":")  # 'ev3dev:' with no port
        or not _is_host(host, bracketed=netloc.startswith("["))
    ):
        raise ValueError(expected)
    if port == 0:
        raise ValueError(f"port 0 is no port; {expected}")
    return host, port or default_port


def _is_host(host: str, bracketed: bool) -> bool:
    """An IP address (IPv6 only in brackets) or a DNS name of letters, digits and hyphens."""
    try:
        ip = ipaddress.ip_address(host)
    except ValueError:
        if bracketed or len(host) > 253:
            return False
        return all(_LABEL.fullmatch(label) for label in host.removesuffix(".").split("."))
    return bracketed == (ip.version == 6)
