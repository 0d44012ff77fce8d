"""The EV3 backend: a brick's motors and sensors on the robot profile's ports.

With an address it drives a brick over a link: the brick agent (the default) or an RPyC
server (`--link rpyc`); without one it uses this machine's python-ev3dev2 (a Raspberry Pi
with a BrickPi3 or PiStorms). Wiring, setup and safety: docs/ev3.md.
"""

from __future__ import annotations

from collections.abc import Callable

from mazebot.backends.ev3.agent_link import AgentChannel
from mazebot.backends.ev3.channel import Channel, LocalChannel
from mazebot.backends.ev3.link import RpycChannel, parse_address
from mazebot.backends.ev3.modules import Ev3dev2Modules
from mazebot.backends.ev3.robot import Ev3Robot

from mazebot.robot import BackendOptions

LINKS: dict[str, Callable[[str], Channel]] = {"agent": AgentChannel.open, "rpyc": RpycChannel.open}
"""How `--link` reaches the brick at `--address`."""


def open_channel(options: BackendOptions) -> Channel:
    """This machine's devices, or a link to those of the brick at the address."""
    if options.address is None:
        return LocalChannel()
    return LINKS[options.link](options.address)


def Ev3Backend(options: BackendOptions) -> Ev3Robot:
    """The backend entry point: a robot on the channel the options name."""
    channel = open_channel(options)
    try:
        return Ev3Robot(options.profile, channel)
    except BaseException:
        channel.close()
        raise


__all__ = [
    "AgentChannel",
    "Ev3Backend",
    "Ev3Robot",
    "Ev3dev2Modules",
    "LocalChannel",
    "RpycChannel",
    "open_channel",
    "parse_address",
]
