"""`mazebot ev3 check`: is the robot wired as its profile says?

It says hello to the brick as a run does and prints a table of ports: what the profile
expects on each (a large motor for each wheel, an ultrasonic sensor for each sensor) and
what is plugged in there, then every other device plugged in, then the battery. When all
the profile needs is there it shows live readings of every sensor (and both tachos, so a
wheel turned by hand shows which is which) for a few seconds, and with `--jog` turns each
wheel 90 degrees forward and back, one at a time, naming its port: the wheel that moves
is the one the profile thinks, and it moves the way that drives the robot forward.

Exit 0 when everything is there, 2 when a device is missing or another one is plugged in
its place (the table is printed all the same), 3 when the link is lost mid-check. The
motors are braked however it ends.
"""

from __future__ import annotations

import io
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from mazebot.backends.ev3 import open_channel
from mazebot.backends.ev3.channel import Channel
from mazebot.backends.ev3.moves import Ticker, braked_at_end, move_to, wheel
from mazebot.backends.ev3.robot import Ev3Robot

from mazebot.errors import MazebotError
from mazebot.profile import RobotProfile
from mazebot.robot import NOTHING_IN_RANGE_CM, BackendOptions, Robot

LOW_BATTERY_V = 7.0
"""Below this the battery is low: six AA cells read about 9 V fresh, 7.8 V under load."""
READING_PERIOD_S = 0.25
"""Live readings, four lines a second."""
JOG_DEG = 90.0
JOG_DEG_S = 90.0
MOTOR, SENSOR = "large motor", "ultrasonic sensor"


@dataclass(frozen=True)
class PortRow:
    """One line of the table: a port, its role, what is expected there and what is there."""

    port: str
    role: str  # "left wheel", "sensor front"; "" for a device the profile does not name
    expected: str  # MOTOR, SENSOR or ""
    found: str | None  # the driver plugged in there, None for nothing
    status: str  # ok, MISSING, WRONG DEVICE, NO SUCH PORT, or "not in the profile"


class HelloTap:
    """A channel that keeps the brick's answer to hello, whatever the robot makes of it:
    the table shows the ports even when the robot refuses to start."""

    def __init__(self, channel: Channel) -> None:
        self.channel = channel
        self.where = channel.where
        self.hello: dict[str, Any] | None = None

    @property
    def round_trips(self) -> int:
        return self.channel.round_trips

    @round_trips.setter
    def round_trips(self, value: int) -> None:
        self.channel.round_trips = value

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        reply = self.channel.request(message)
        if "hello" in message:
            self.hello = reply
        return reply

    def rescue(self, hello: dict[str, Any]) -> str | None:
        return self.channel.rescue(hello)

    def close(self) -> None:
        self.channel.close()


def run_check(
    options: BackendOptions, seconds: float, jog: bool, say: Callable[[str], None] = print
) -> int:
    """The command: the table, then the readings and the jog; 0 when all is there."""
    profile = options.profile
    tap = HelloTap(open_channel(options))
    where = f"the EV3 at {tap.where}" if tap.where else "this machine's EV3 devices"
    try:
        robot = Ev3Robot(profile, tap)
    except BaseException as error:
        tap.close()
        answered = tap.hello is not None and "found" in tap.hello  # not refused at hello
        if isinstance(error, MazebotError) and tap.hello is not None and answered:
            say(port_table(profile, tap.hello, where))
            warn_battery(tap.hello.get("battery_v"))
        raise  # the problems, one a line, and exit 2 (3 for a lost link)
    assert tap.hello is not None
    say(port_table(profile, tap.hello, where))
    warn_battery(tap.hello.get("battery_v"))
    with braked_at_end(robot):
        show_readings(robot, seconds, say)
        if jog:
            jog_wheels(robot, profile, say)
    return 0


def port_rows(profile: RobotProfile, hello: dict[str, Any]) -> list[PortRow]:
    """The profile's ports with what the hello found there, then every other device."""
    devices = [(str(address), str(driver)) for address, driver in hello.get("devices", [])]
    problems = {(p["kind"], p["role"]): p for p in hello.get("problems", [])}
    found = hello["found"]
    wanted = [
        ("motor", side, port, f"{side} wheel", MOTOR, found["motors"].get(side))
        for side, port in (("left", profile.left_motor_port), ("right", profile.right_motor_port))
    ]
    wanted += [
        ("sensor", m.name, m.port, f"sensor {m.name}", SENSOR, found["sensors"].get(m.name))
        for m in profile.sensors.values()
    ]
    rows = []
    for kind, role, port, what, expected, there in wanted:
        if there is not None:
            driver = next((d for a, d in devices if _same_port(a, there["address"])), "?")
            rows.append(PortRow(port, what, expected, driver, "ok"))
            continue
        problem = problems.get((kind, role), {})
        if problem.get("missing") == "port":
            rows.append(PortRow(port, what, expected, None, "NO SUCH PORT"))
        else:
            driver = problem.get("found")
            status = "WRONG DEVICE" if driver else "MISSING"
            rows.append(PortRow(port, what, expected, driver, status))
    named = [row.port for row in rows] + [t["address"] for *_, t in wanted if t is not None]
    for address, driver in sorted(devices):
        if not any(_same_port(address, port) for port in named):
            rows.append(PortRow(address.rpartition(":")[2], "", "", driver, "not in the profile"))
    return rows


def _same_port(address: str, port: str) -> bool:
    """Whether a device's address is a port: the same, or one is the other's last part
    (`ev3-ports:outB` is `outB`; python-ev3dev2 names ports one way or the other)."""
    return address == port or address.endswith(":" + port) or port.endswith(":" + address)


def port_table(profile: RobotProfile, hello: dict[str, Any], where: str) -> str:
    """The table of ports and the battery, as text."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    title = f"{profile.file} on {where}"
    table = Table(title=title, box=box.SIMPLE_HEAD, title_justify="left", min_width=len(title))
    for column in ("port", "role", "expected", "found", ""):
        table.add_column(column)
    for row in port_rows(profile, hello):
        table.add_row(row.port, row.role, row.expected, row.found or "nothing", row.status)
    volts = hello.get("battery_v")
    shown = "not reported" if volts is None else f"{volts:.2f} V"
    state = "" if volts is None else ("LOW" if volts < LOW_BATTERY_V else "ok")
    table.add_row("battery", "", f"{LOW_BATTERY_V:g} V or more", shown, state)
    out = io.StringIO()
    Console(file=out, width=100, no_color=True, highlight=False).print(table)
    return "\n".join(line.rstrip() for line in out.getvalue().rstrip().splitlines())


def warn_battery(volts: float | None) -> None:
    """A warning on stderr when the battery is low."""
    if volts is not None and volts < LOW_BATTERY_V:
        print(
            f"mazebot: warning: the battery reads {volts:.2f} V, under {LOW_BATTERY_V:g} V: "
            "motor speed sags with the battery; charge it or put in fresh cells",
            file=sys.stderr,
            flush=True,
        )


def show_readings(robot: Robot, seconds: float, say: Callable[[str], None]) -> None:
    """Every sensor and both tachos, READING_PERIOD_S apart, for `seconds`."""
    if seconds <= 0:
        return
    say(f"readings for {seconds:g} s (turn a wheel by hand to see its tacho):")
    ticker = Ticker(robot, READING_PERIOD_S)
    start_s = robot.now()
    while robot.now() - start_s < seconds - 1e-9:
        ticker.tick()
        say(reading_line(robot, robot.now() - start_s))


def reading_line(robot: Robot, t: float) -> str:
    """One line of live readings: time, every sensor, both wheels."""
    shown = []
    for name in robot.sensor_names:
        cm = robot.distance_cm(name)
        shown.append(f"{name} {'255 (no echo)' if cm >= NOTHING_IN_RANGE_CM else f'{cm:5.1f} cm'}")
    left, right = robot.wheel_positions()
    return f"{t:5.2f} s  {'  '.join(shown)}  wheels {left:+.0f} {right:+.0f} deg"


def jog_wheels(robot: Robot, profile: RobotProfile, say: Callable[[str], None]) -> None:
    """Each wheel JOG_DEG forward and back to where it was, one at a time, saying which."""
    ticker = Ticker(robot)
    ports = {"left": profile.left_motor_port, "right": profile.right_motor_port}
    for side, port in ports.items():
        position, speeds = wheel(side)
        what = f"the {side} wheel ({port})"
        say(f"jog: {what} turns {JOG_DEG:g} degrees forward, then back")
        start = position(robot)
        there = move_to(ticker, position, speeds, start + JOG_DEG, JOG_DEG_S, what)
        back = move_to(ticker, position, speeds, start, JOG_DEG_S, what)
        say(f"     went to {there - start:+.0f} degrees and back to {back - start:+.0f}")
    say(
        "each wheel should have turned the way that drives the robot forward; one that "
        "went backwards needs its motor's polarity inversed (docs/ev3.md)"
    )
