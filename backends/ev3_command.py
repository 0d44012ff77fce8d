"""The `mazebot ev3` command: `ev3 check` and `ev3 calibrate` (docs/ev3.md).

The command line finds it through the entry point `ev3` of `mazebot.commands`, so the
engine imports no backend. It lives beside the `ev3` package, not in it: building the
command line (`mazebot --help`, every other command) then imports nothing of the EV3
backend, whose links import RPyC; the handlers import it when they run.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import TYPE_CHECKING

from mazebot.address import address_problem
from mazebot.plot_command import ParserFactory
from mazebot.shipped import DEFAULT_ROBOT

if TYPE_CHECKING:
    from mazebot.robot import BackendOptions

SUMMARY = "check the wiring of an EV3 robot, and calibrate its wheels (docs/ev3.md)"
CHECK = (
    "show what is plugged in where on the EV3 against the robot profile, live readings, "
    "and jog the wheels"
)
CALIBRATE = (
    "measure the wheel diameter and the track width with the robot's own front sensor "
    "and write a calibrated copy of the robot profile"
)
MAX_SECONDS = 3600.0


def add_ev3_command(command: ParserFactory) -> argparse.ArgumentParser:
    """Add `ev3 check ...` and `ev3 calibrate ...`; the handler is `args.command`."""
    ev3 = command("ev3", SUMMARY)
    sub = ev3.add_subparsers(
        required=True, metavar="SUBCOMMAND", help="check: the wiring; calibrate: the wheels"
    )

    def subcommand(name: str, summary: str) -> argparse.ArgumentParser:
        return sub.add_parser(
            name,
            help=summary,
            description=summary[:1].upper() + summary[1:] + ".",
            epilog=ev3.epilog,
            formatter_class=ev3.formatter_class,
        )

    check = subcommand("check", CHECK)
    _add_robot_options(check)
    check.add_argument(
        "--seconds",
        type=_seconds,
        default=3.0,
        metavar="N",
        help="show live readings for N seconds, four lines a second; 0: none "
        "(default: %(default)s)",
    )
    check.add_argument(
        "--jog",
        action="store_true",
        help="then turn each wheel 90 degrees forward and back, one at a time, naming its port",
    )
    check.set_defaults(command=_check)
    calibrate = subcommand("calibrate", CALIBRATE)
    _add_robot_options(calibrate)
    calibrate.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        help="the calibrated profile to write (default: the profile's name with .calibrated.yaml, "
        "in the current folder: ev3_paper.calibrated.yaml)",
    )
    calibrate.set_defaults(command=_calibrate)
    return ev3


def _add_robot_options(parser: argparse.ArgumentParser) -> None:
    """--address, --link and --robot, as `mazebot run --backend ev3` takes them."""
    parser.add_argument(
        "--address",
        type=_address,
        metavar="HOST[:PORT]",
        help="the EV3 to reach, e.g. ev3dev.local (default: none, the EV3 devices of this machine)",
    )
    parser.add_argument(
        "--link",
        choices=("agent", "rpyc"),
        default="agent",
        help="how to reach the EV3 at --address: the brick agent (port 18813) or an RPyC "
        "classic server (port 18812) (default: %(default)s)",
    )
    parser.add_argument(
        "--robot",
        metavar="FILE",
        default=str(DEFAULT_ROBOT),
        help=f"robot profile: ports, wheels (default: {DEFAULT_ROBOT.parent.name}/"
        f"{DEFAULT_ROBOT.name})",
    )


def _address(text: str) -> str:
    """--address, checked as the EV3 backend will read it."""
    problem = address_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"{problem}; got {text!r}")
    return text


def _seconds(text: str) -> float:
    """--seconds: a finite number from 0 to MAX_SECONDS."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and 0.0 <= value <= MAX_SECONDS):
        raise argparse.ArgumentTypeError(
            f"expected a number of seconds from 0 to {MAX_SECONDS:g}, got {text!r}"
        )
    return value


def _options(args: argparse.Namespace) -> BackendOptions:
    """The robot profile and where its brick is."""
    from mazebot.profile import load_profile
    from mazebot.robot import BackendOptions
    from mazebot.shipped import find

    profile = load_profile(find(args.robot, "robots"))
    return BackendOptions(profile, address=args.address, link=args.link)


def _check(args: argparse.Namespace) -> int:
    """`mazebot ev3 check`: backends/ev3/check.py."""
    from mazebot.backends.ev3.check import run_check

    return run_check(_options(args), args.seconds, args.jog)


def _calibrate(args: argparse.Namespace) -> int:
    """`mazebot ev3 calibrate`: backends/ev3/calibrate.py."""
    from mazebot.backends.ev3.calibrate import run_calibrate

    output = Path(args.output) if args.output else None
    return run_calibrate(_options(args), output, print)
