"""The EV3 robot: two large motors and ultrasonic sensors, through python-ev3dev2.

The same code drives the devices of the ev3dev2 modules imported here (on the brick) and
those of a brick's modules reached over RPyC (`mazebot.backends.ev3.link`): both are module sets.
Every failure of a device or of the link becomes a MazebotError that names the device, its
port and what was expected; a lost link is reported with whether the motors could be stopped.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from mazebot.backends.ev3.modules import BRAKE, Ev3dev2Modules, first_line

from mazebot.errors import MazebotError, Problems, RunFault, unknown
from mazebot.profile import RobotProfile, SensorMount
from mazebot.robot import Verdict, checked_reading

if TYPE_CHECKING:
    from mazebot.backends.ev3.link import Link

US_DIST_CM = "US-DIST-CM"
"""The ultrasonic sensor's mode: continuous distance in tenths of a cm (2550: nothing in range)."""


@dataclass(frozen=True)
class Wheel:
    """One drive motor and what turns degrees into its tacho counts."""

    side: str  # left or right
    port: str  # as the profile names it
    address: str  # as ev3dev2 names it
    device: Any  # ev3dev2.motor.LargeMotor
    counts_per_deg: float
    max_counts_s: int  # speed_sp limit: the profile's maximum or the motor's, the lower


class Ev3Robot:
    """A Robot on python-ev3dev2 devices at the ports of a robot profile.

    The clock is time.monotonic() from the start of the run; `advance` sleeps. Wheel
    positions count from the start of the run, in degrees; positive drives forward.
    """

    sensor_names: tuple[str, ...]

    def __init__(
        self, profile: RobotProfile, ev3dev2_modules: Ev3dev2Modules, link: Link | None = None
    ) -> None:
        self.profile = profile
        self.modules = ev3dev2_modules
        self.link = link
        self.sensor_names = profile.sensor_names
        self._lost: RunFault | None = None  # the link broke: nothing more goes through
        self._unreported: MazebotError | None = None  # broke during a stop the runner muted
        self._command: tuple[int, int] | None = None  # last speed_sp pair sent
        self._wheel_addresses: list[str] = []  # for a stop through a new connection
        problems = Problems()
        wheels = [
            self._find_wheel("left", profile.left_motor_port, problems),
            self._find_wheel("right", profile.right_motor_port, problems),
        ]
        sensors = {m.name: self._find_sensor(m, problems) for m in profile.sensors.values()}
        if link is None and all(d is None for d in [*wheels, *sensors.values()]):
            problems.add(
                None,
                "no EV3 device here at all; to drive a brick from this machine, "
                "give its address: --address HOST (docs/ev3.md)",
            )
        problems.raise_if_any()
        self.left, self.right = (w for w in wheels if w is not None)
        self.sensors: dict[str, tuple[SensorMount, Any]] = {
            name: (profile.sensors[name], device)
            for name, device in sensors.items()
            if device is not None
        }
        self.stop()  # whatever ran before, the run starts at rest
        self._zero = self._tachos()
        self._start_s = time.monotonic()

    # -- the Robot interface

    def distance_cm(self, sensor: str) -> float:
        if sensor not in self.sensors:
            raise MazebotError(unknown("sensor", sensor, self.sensor_names))
        mount, device = self.sensors[sensor]
        with self._io(f"reading sensor '{sensor}' on {mount.port}"):
            value = device.distance_centimeters
        return round(checked_reading(sensor, value), 1)  # the sensor's resolution: 0.1 cm

    def true_distance_cm(self, sensor: str) -> float | None:
        return None  # no one knows what the sensor should have read

    def misled(self, sensor: str, read_cm: float, true_cm: float, node: str) -> None:
        pass  # no referee to tell

    def set_wheel_speeds(self, left_deg_s: float, right_deg_s: float) -> None:
        if not (math.isfinite(left_deg_s) and math.isfinite(right_deg_s)):
            raise MazebotError(f"wheel speeds must be finite, got {left_deg_s!r}, {right_deg_s!r}")
        command = (_counts_s(self.left, left_deg_s), _counts_s(self.right, right_deg_s))
        if command == self._command:
            return
        with self._io("driving the motors"):
            self.left.device.run_forever(speed_sp=command[0])
            self.right.device.run_forever(speed_sp=command[1])
        self._command = command

    def wheel_positions(self) -> tuple[float, float]:
        left, right = self._tachos()
        return (
            (left - self._zero[0]) / self.left.counts_per_deg,
            (right - self._zero[1]) / self.right.counts_per_deg,
        )

    def stop(self) -> None:
        """Brake both motors; one that fails does not keep the other running."""
        self._command = None
        if self._lost is not None:
            return  # the motors were stopped, or could not be, when the link broke
        errors: list[MazebotError] = []
        for wheel in (self.left, self.right):
            try:
                with self._io(f"stopping the {wheel.side} motor on {wheel.port}"):
                    wheel.device.stop(stop_action=BRAKE)
            except MazebotError as error:
                errors.append(error)
        if self._lost is not None:
            self._unreported = self._lost  # the runner mutes errors of its final stop
        if errors:
            raise errors[0]

    def now(self) -> float:
        return time.monotonic() - self._start_s

    def advance(self, until_s: float) -> None:
        """Sleep until the clock reads `until_s`; at once if that time has passed."""
        delay = until_s - self.now()
        if delay > 0:
            time.sleep(delay)

    def verdict(self) -> Verdict | None:
        return None  # no referee on hardware

    def final_verdict(self, ending: Verdict) -> Verdict | None:
        return None

    def pose(self) -> tuple[float, float, float] | None:
        return None  # no one knows where the real robot is

    def close(self) -> None:
        """Close the link; a lost link that only the final stop met is raised here."""
        if self.link is not None:
            self.link.close()
        error, self._unreported = self._unreported, None
        if error is not None:
            raise error

    def _tachos(self) -> tuple[int, int]:
        """Both motors' tacho counts, as the motors count them."""
        with self._io("reading the wheel positions"):
            return self.left.device.position, self.right.device.position

    # -- finding the devices

    def _find_wheel(self, side: str, port: str, problems: Problems) -> Wheel | None:
        role = f"the {side} wheel in {self.profile.file}"
        address = self._address(port, "OUTPUT", self.modules.motor, role, problems)
        if address is None:
            return None
        motor = self.modules.motor
        device = self._find("large motor", motor.LargeMotor, motor.Motor, address, port, role)
        if isinstance(device, str):
            problems.add(None, device)
            return None
        self._wheel_addresses.append(address)
        with self._io(f"reading the {side} motor on {port}"):
            counts_per_rot, max_speed = device.count_per_rot, device.max_speed
        counts_per_deg = counts_per_rot / 360.0
        limit = self.profile.max_wheel_speed_deg_s * counts_per_deg
        return Wheel(side, port, address, device, counts_per_deg, int(min(limit, max_speed)))

    def _find_sensor(self, mount: SensorMount, problems: Problems) -> Any:
        role = f"sensor '{mount.name}' in {self.profile.file}"
        address = self._address(mount.port, "INPUT", self.modules.sensor, role, problems)
        if address is None:
            return None
        us, any_sensor = self.modules.lego.UltrasonicSensor, self.modules.sensor.Sensor
        device = self._find("ultrasonic sensor", us, any_sensor, address, mount.port, role)
        if isinstance(device, str):
            problems.add(None, device)
            return None
        with self._io(f"setting sensor '{mount.name}' on {mount.port} to {US_DIST_CM}"):
            device.mode = US_DIST_CM
        return device

    def _address(
        self, port: str, prefix: str, module: Any, role: str, problems: Problems
    ) -> str | None:
        """ev3dev2's address of a profile's port: 'outB' -> OUTPUT_B (e.g. 'ev3-ports:outB').

        Any other name ('ev3-ports:outB', 'spi0.1:MA') is taken as the address itself.
        """
        match = re.fullmatch(r"out([A-P])" if prefix == "OUTPUT" else r"in([1-9][0-9]?)", port)
        if match is None:
            return port
        with self._io(f"looking up port {port}"):
            address = getattr(module, f"{prefix}_{match[1]}", None)
        if address is None:
            problems.add(None, f"port {port} ({role}) does not exist on this platform")
        return None if address is None else str(address)

    def _find(
        self, kind: str, device_class: Any, generic: Any, address: str, port: str, role: str
    ) -> Any:
        """The device of `device_class` at an address, or what to say about the port."""
        try:
            with self._io(f"looking for the {kind} on {port}"):
                return device_class(address)
        except MazebotError:
            if self._lost is not None:
                raise
        try:
            with self._io(f"looking at port {port}"):
                found = f"a {generic(address).driver_name} is plugged in there"
        except MazebotError:
            if self._lost is not None:
                raise
            found = "nothing is plugged in there"
        return f"no {kind} on {port} ({role}): {found}"

    # -- errors

    @contextmanager
    def _io(self, what: str) -> Iterator[None]:
        """Device and link failures as a MazebotError that says what was being done."""
        if self._lost is not None:
            raise self._lost
        try:
            yield
        except MazebotError:
            raise
        except Exception as exc:
            if self.link is not None and self.link.is_lost(exc):
                raise self._link_lost(what, exc) from exc
            raise MazebotError(f"{what}: {first_line(exc)}") from exc

    def _link_lost(self, what: str, exc: BaseException) -> RunFault:
        """Try to stop the motors through a new connection, and say how that went."""
        assert self.link is not None
        wheels = self._wheel_addresses
        failure = self.link.stop_motors(wheels) if wheels else None
        if not wheels:
            outcome = "no motor had been found yet"
        elif failure is None:
            outcome = "the motors were stopped through a new connection"
        else:
            outcome = (
                f"the motors could not be stopped ({failure}): they keep their last command "
                "on the brick, so stop the robot by hand (see docs/ev3.md, Safety)"
            )
        self._lost = RunFault(
            f"lost the connection to the EV3 at {self.link.where} while {what} "
            f"({type(exc).__name__}: {first_line(exc)}); {outcome}"
        )
        return self._lost


def _counts_s(wheel: Wheel, deg_s: float) -> int:
    """A wheel speed in deg/s as the motor's speed_sp (tacho counts/s), within its limit."""
    counts = round(deg_s * wheel.counts_per_deg)
    return max(-wheel.max_counts_s, min(wheel.max_counts_s, counts))
