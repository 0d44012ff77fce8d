"""The EV3 robot: two large motors and ultrasonic sensors, through a brick's `agent.Brick`.

The robot speaks the agent's protocol over a `Channel`, whichever way it reaches the
brick: the agent over TCP, an RPyC server, or python-ev3dev2 in this process. A tick is
one exchange, at `advance`: the tick's motor command goes out and acts at once, the brick
waits out the tick, and every reading, both tachos and the brick's clock come back. Every failure of a device or
of the link becomes a MazebotError that names the device, its port and what was expected;
a lost link is reported with whether the motors could be stopped.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

from mazebot.backends.ev3.agent import BRAKE, PROTOCOL
from mazebot.backends.ev3.channel import Channel, LinkLost

from mazebot.errors import MazebotError, Problems, RunFault, unknown
from mazebot.profile import RobotProfile
from mazebot.robot import Verdict, checked_reading

WATCHDOG_S = 1.0
"""How long the agent waits for the next request before it brakes the motors by itself."""

STOP: dict[str, Any] = {"stop": BRAKE}


@dataclass(frozen=True)
class Wheel:
    """What turns one drive motor's degrees into its tacho counts."""

    counts_per_deg: float
    max_counts_s: int  # speed_sp limit: the profile's maximum or the motor's, the lower


class Ev3Robot:
    """A Robot on a brick's devices at the ports of a robot profile.

    The clock is time.monotonic() from the start of the run; `advance` sleeps. Wheel
    positions count from the start of the run, in degrees; positive drives forward.
    Wheel speeds are sent with the next tick's exchange; `stop` brakes at once.
    """

    sensor_names: tuple[str, ...]

    def __init__(self, profile: RobotProfile, channel: Channel) -> None:
        self.profile = profile
        self.channel = channel
        self.sensor_names = profile.sensor_names
        self._lost: RunFault | None = None  # the link broke: nothing more goes through
        self._unreported: RunFault | None = None  # broke at a stop the runner keeps quiet
        self._sent: tuple[int, int] | None = None  # the speeds the brick runs, None: stopped
        self._pending: dict[str, Any] | None = None  # the tick's command, not yet sent
        self.io_s = 0.0  # how long the latest exchange took, less the brick's wait in it
        self._hello = self._greet()
        self._reading = self._exchange(STOP, "stopping the motors")  # the run starts at rest
        self._zero = self._tachos()
        self._start_s = time.monotonic()

    # -- the Robot interface

    def distance_cm(self, sensor: str) -> float:
        if sensor not in self.sensor_names:
            raise MazebotError(unknown("sensor", sensor, self.sensor_names))
        value = self._reading["cm"][self.sensor_names.index(sensor)]
        return round(checked_reading(sensor, value), 1)  # the sensor's resolution: 0.1 cm

    def true_distance_cm(self, sensor: str) -> float | None:
        return None  # no one knows what the sensor should have read

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        pass  # no referee to tell

    def set_wheel_speeds(self, left_deg_s: float, right_deg_s: float) -> None:
        """The tick's command, sent with its exchange; 0 and 0 brakes."""
        if not (math.isfinite(left_deg_s) and math.isfinite(right_deg_s)):
            raise MazebotError(f"wheel speeds must be finite, got {left_deg_s!r}, {right_deg_s!r}")
        speeds = (_counts_s(self.left, left_deg_s), _counts_s(self.right, right_deg_s))
        wanted = None if speeds == (0, 0) else speeds
        self._pending = None if wanted == self._sent else _command(wanted)

    def wheel_positions(self) -> tuple[float, float]:
        left, right = self._tachos()
        return (
            (left - self._zero[0]) / self.left.counts_per_deg,
            (right - self._zero[1]) / self.right.counts_per_deg,
        )

    def stop(self) -> None:
        """Brake both motors now, in an exchange of its own: the runner's last word."""
        self._pending = None
        if self._lost is not None:
            return  # the motors were stopped, or could not be, when the link broke
        try:
            self._reading = self._exchange(STOP, "stopping the motors")
        except RunFault as fault:
            if fault is self._lost:  # the runner mutes errors of its final stop
                self._unreported = fault
            raise

    def now(self) -> float:
        return time.monotonic() - self._start_s

    def advance(self, until_s: float) -> None:
        """The tick's one exchange: its command acts at once, the brick waits until the
        clock reads `until_s` (not at all if that has passed), and the reply brings the next
        tick's readings. A reply that comes early is waited out here."""
        command, self._pending = self._pending or {}, None
        wait_s = max(until_s - self.now(), 0.0)
        request = {**command, "wait_s": round(wait_s, 4)}
        self._reading = self._exchange(request, "exchanging the tick's command and readings")
        early_s = until_s - self.now()
        if early_s > 0:
            time.sleep(early_s)

    def verdict(self) -> Verdict | None:
        return None  # no referee on hardware

    def final_verdict(self, ending: Verdict) -> Verdict | None:
        return None

    def pose(self) -> tuple[float, float, float] | None:
        return None  # no one knows where the real robot is

    def close(self) -> None:
        """Close the link; a lost link that only the final stop met is raised here."""
        self.channel.close()
        error, self._unreported = self._unreported, None
        if error is not None:
            raise error

    # -- the brick

    def _greet(self) -> dict[str, Any]:
        """Say hello with the profile's ports; every device that is missing, at once."""
        profile = self.profile
        hello = {
            "hello": "mazebot",
            "protocol": PROTOCOL,
            "watchdog_s": WATCHDOG_S,
            "motors": {"left": profile.left_motor_port, "right": profile.right_motor_port},
            "sensors": [[m.name, m.port] for m in profile.sensors.values()],
        }
        reply = self._request(hello, "saying hello to the brick")
        if "error" in reply:
            raise MazebotError(str(reply["error"]))
        self._raise_problems(reply)
        found = reply["found"]["motors"]
        self.left, self.right = (self._wheel(found[side]) for side in ("left", "right"))
        return {"hello": "mazebot", "protocol": PROTOCOL, "motors": hello["motors"]}

    def _raise_problems(self, reply: dict[str, Any]) -> None:
        problems = Problems()
        for problem in reply["problems"]:
            role = problem["role"]
            is_motor = problem["kind"] == "motor"
            what = f"the {role} wheel" if is_motor else f"sensor '{role}'"
            kind = "large motor" if is_motor else "ultrasonic sensor"
            problems.add(None, _missing(problem, f"{what} in {self.profile.file}", kind))
        found = [*reply["found"]["motors"].values(), *reply["found"]["sensors"].values()]
        if self.channel.where is None and all(f is None for f in found):
            problems.add(
                None,
                "no EV3 device here at all; to drive a brick from this machine, "
                "give its address: --address HOST (docs/ev3.md)",
            )
        problems.raise_if_any()

    def _wheel(self, found: dict[str, Any]) -> Wheel:
        counts_per_deg = found["count_per_rot"] / 360.0
        limit = self.profile.max_wheel_speed_deg_s * counts_per_deg
        return Wheel(counts_per_deg, int(min(limit, found["max_speed"])))

    def _tachos(self) -> tuple[int, int]:
        left, right = self._reading["tachos"]
        return int(left), int(right)

    def _exchange(self, command: dict[str, Any], what: str) -> dict[str, Any]:
        """One tick's request and reply; what the brick could not do is a clear error."""
        started = time.monotonic()
        reply = self._request(command, what)
        took_s = time.monotonic() - started
        self.io_s = max(took_s - float(reply.get("waited_s", 0.0)), 0.0)  # clocks may differ
        if "error" in reply:  # a device gone or failing mid-run: a fault of the world
            raise RunFault(str(reply["error"]))
        if "speeds" in command:
            left, right = command["speeds"]
            self._sent = (left, right)
        elif "stop" in command:
            self._sent = None
        return reply

    def _request(self, message: dict[str, Any], what: str) -> dict[str, Any]:
        if self._lost is not None:
            raise self._lost
        try:
            return self.channel.request(message)
        except LinkLost as exc:
            raise self._link_lost(what, exc) from exc

    def _link_lost(self, what: str, exc: LinkLost) -> RunFault:
        """Try to brake the motors through a new connection, and say how that went."""
        hello = getattr(self, "_hello", None)
        failure = self.channel.rescue(hello) if hello else None
        if hello is None:
            outcome = "no motor had been found yet"
        elif failure is None:
            outcome = "the motors were stopped through a new connection"
        else:
            outcome = (
                f"the motors could not be stopped ({failure}): the agent's watchdog brakes "
                "them if it still runs; otherwise they keep their last command, so stop the "
                "robot by hand (see docs/ev3.md, Safety)"
            )
        self._lost = RunFault(
            f"lost the connection to the EV3 at {self.channel.where} while {what} "
            f"({exc}); {outcome}"
        )
        return self._lost


def _command(speeds: tuple[int, int] | None) -> dict[str, Any]:
    return STOP if speeds is None else {"speeds": list(speeds)}


def _missing(problem: dict[str, Any], role: str, kind: str) -> str:
    """A problem of the hello's reply in words: the port, its role, what is there."""
    port = problem["port"]
    if problem["missing"] == "port":
        return f"port {port} ({role}) does not exist on this platform"
    driver = problem.get("found")
    found = f"a {driver} is plugged in there" if driver else "nothing is plugged in there"
    return f"no {kind} on {port} ({role}): {found}"


def _counts_s(wheel: Wheel, deg_s: float) -> int:
    """A wheel speed in deg/s as the motor's speed_sp (tacho counts/s), within its limit."""
    counts = round(deg_s * wheel.counts_per_deg)
    return max(-wheel.max_counts_s, min(wheel.max_counts_s, counts))
