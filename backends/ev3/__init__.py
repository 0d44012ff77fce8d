"""The EV3 backend: python-ev3dev2 devices on the robot profile's ports.

On the brick (ev3dev with a recent Python, BrickPi3, PiStorms) it imports ev3dev2; with
an address it drives a brick's ev3dev2 over RPyC. Wiring, setup and safety: docs/ev3.md.
"""

from __future__ import annotations

from mazebot.backends.ev3.link import Link, parse_address
from mazebot.backends.ev3.modules import Ev3dev2Modules
from mazebot.backends.ev3.robot import Ev3Robot

from mazebot.robot import BackendOptions


def Ev3Backend(options: BackendOptions) -> Ev3Robot:
    """The backend entry point: this machine's devices, or those of the brick at the address."""
    if options.address is None:
        return Ev3Robot(options.profile, Ev3dev2Modules.local())
    link = Link.open(options.address)
    try:
        return Ev3Robot(options.profile, link.modules(), link)
    except BaseException:
        link.close()
        raise


__all__ = ["Ev3Backend", "Ev3Robot", "Ev3dev2Modules", "Link", "parse_address"]
