"""The simulator plays an EV3's kernel: an ev3dev sysfs in a directory, served by SimRobot.

The real python-ev3dev2 pointed at the directory (`ev3dev2.Device.DEVICE_ROOT_PATH`) finds
the robot profile's motors, ultrasonic sensors and battery there, as on a brick. Between
its calls `SimBrick.step` plays the kernel: it takes the commands written to the motors,
drives the simulated robot with them, and writes back the tachos and the distances. Its
profile is the robot's *true* one, which may differ from the profile the PC believes
(`true_profile`: tyres and track a few percent off), so a run shows what calibration does.

ev3dev2 keeps each attribute file open and writes at its start without truncating: on
sysfs a write is a message, in a plain file it would leave the tail of a longer value. So
the brick takes what was written (`take`, which empties the file) and writes its own
values in place (`put`, which never shows a reader an empty or half-written file).

Run as a process it serves the directory in real time until SIGTERM or SIGINT:

    python -m mazebot.backends.sim.brick --root DIR --maze FILE [--robot FILE] [--seed N]
        [--preset NAME] [--cell-cm X] [--true-scale wheel=1.03 --true-scale track=1.08]
        [--log FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from types import FrameType
from typing import Any, TextIO

from mazebot.backends.sim.backend import SimRobot
from mazebot.backends.sim.referee import Rules

from mazebot.errors import MazebotError, did_you_mean
from mazebot.maze import Maze, load_maze
from mazebot.profile import RobotProfile, load_profile
from mazebot.robot import Verdict
from mazebot.shipped import DEFAULT_ROBOT, find

READ_ONLY = 0o644
READ_WRITE = 0o664
WRITE_ONLY = 0o620
"""Attribute file modes as on sysfs: ev3dev2 opens a file r+ when its group may read and
write it, w when the group may only write (`command`), r otherwise."""

MOTOR_COMMANDS = (
    "run-forever",
    "run-to-abs-pos",
    "run-to-rel-pos",
    "run-timed",
    "run-direct",
    "stop",
    "reset",
)
STOP_ACTIONS = ("coast", "brake", "hold")
US_MODES = ("US-DIST-CM", "US-DIST-IN", "US-LISTEN", "US-SI-CM", "US-SI-IN")
DIST_CM = "US-DIST-CM"
LARGE_MOTOR = "lego-ev3-l-motor"
ULTRASONIC = "lego-ev3-us"
BATTERY = "lego-ev3-battery"
COUNT_PER_ROT = 360  # tacho counts per turn: counts/s are deg/s
MAX_SPEED = 1050  # counts/s, an EV3 large motor's max_speed
MICROVOLTS = 7_800_000  # a fresh set of six AA cells under load
POLL_S = 0.002
PROG = "python -m mazebot.backends.sim.brick"
TRUE_SCALES = {"wheel": "wheel_diameter_cm", "track": "track_width_cm"}
SCALE_RANGE = (0.5, 2.0)


# -- attribute files


def write_attributes(path: Path, values: Mapping[str, object], mode: int) -> None:
    """Attribute files whose group bits tell ev3dev2 how to open them, as sysfs modes do."""
    for name, value in values.items():
        (path / name).write_text(str(value))
        (path / name).chmod(mode)


def take(path: Path) -> str:
    """What was written to an attribute since it was last taken (stripped); the file is left
    empty, so the next write, made at offset 0, is all there is in it. A file that is
    already empty is not touched: a write landing while it is emptied would be lost."""
    if os.stat(path).st_size == 0:
        return ""
    with path.open("r+b") as file:
        text = file.read()
        file.truncate(0)
    return text.decode(errors="replace").strip()


def put(path: Path, text: str) -> None:
    """Write an attribute in place, as the kernel's value: padded with spaces over the old
    one, then cut to length, so a reader (who strips) never sees it empty or mixed."""
    data = text.encode()
    fd = os.open(path, os.O_WRONLY)
    try:
        size = os.fstat(fd).st_size
        os.pwrite(fd, data.ljust(size), 0)
        if size > len(data):
            os.ftruncate(fd, len(data))
    finally:
        os.close(fd)


def known(text: str, choices: Sequence[str]) -> str | None:
    """The choice that `text` starts with: a shorter word written over a longer one leaves
    its tail (`hold` over `coast` reads `holdt`); no choice here is a prefix of another."""
    return next((choice for choice in choices if text.startswith(choice)), None)


def address_of(port: str) -> str:
    """A profile's port as an ev3dev address: outB is ev3-ports:outB."""
    return port if ":" in port else f"ev3-ports:{port}"


# -- the sysfs tree


class Sysfs:
    """An ev3dev sysfs under `root` (what /sys/class holds). Devices are numbered per class
    as they are added, as the kernel numbers them as they come (and never reuses a number),
    so `motor0` need not be on outA: ev3dev2 has to find them by address."""

    def __init__(self, root: Path) -> None:
        self.root = root
        self._numbers: dict[str, int] = {}

    def device(self, kind: str, prefix: str, port: str, driver: str) -> Path:
        """A new device directory `kind/prefixN` with its address and driver_name."""
        self._numbers[kind] = number = self._numbers.get(kind, -1) + 1
        path = self.root / kind / f"{prefix}{number}"
        path.mkdir(parents=True)
        write_attributes(path, {"address": address_of(port), "driver_name": driver}, READ_ONLY)
        return path

    def add_motor(self, port: str, driver: str = LARGE_MOTOR, max_speed: int = MAX_SPEED) -> Path:
        """A tacho motor at rest on `port`, coasting, at position 0."""
        path = self.device("tacho-motor", "motor", port, driver)
        read_only: dict[str, object] = {"count_per_rot": COUNT_PER_ROT, "max_speed": max_speed}
        read_only |= {"speed": 0}
        read_only |= {"state": "", "commands": " ".join(MOTOR_COMMANDS)}
        read_only |= {"stop_actions": " ".join(STOP_ACTIONS)}
        writable = {"position": 0, "speed_sp": 0, "stop_action": "coast", "polarity": "normal"}
        write_attributes(path, read_only, READ_ONLY)
        write_attributes(path, writable, READ_WRITE)
        write_attributes(path, {"command": ""}, WRITE_ONLY)
        return path

    def add_sensor(
        self, port: str, value0: int = 0, driver: str = ULTRASONIC, mode: str = DIST_CM
    ) -> Path:
        """An ultrasonic sensor on `port`: value0 in tenths of a cm (decimals 1)."""
        path = self.device("lego-sensor", "sensor", port, driver)
        read_only = {"decimals": 1, "num_values": 1, "units": "cm", "modes": " ".join(US_MODES)}
        write_attributes(path, {**read_only, "value0": value0}, READ_ONLY)
        write_attributes(path, {"mode": mode}, READ_WRITE)
        return path

    def add_battery(self, microvolts: int = MICROVOLTS) -> Path:
        """The brick's battery, what ev3dev2.power.PowerSupply reads (micro units)."""
        path = self.root / "power_supply" / BATTERY
        path.mkdir(parents=True)
        values: dict[str, object] = {"voltage_now": microvolts, "current_now": 180_000}
        values |= {"technology": "Unknown"}
        values |= {"type": "Battery", "scope": "System"}
        values |= {"voltage_max_design": 9_000_000, "voltage_min_design": 4_800_000}
        write_attributes(path, values, READ_ONLY)
        return path


@dataclass(frozen=True)
class Layout:
    """Where a profile's devices are: motor directories by port, sensors' by sensor name."""

    sysfs: Sysfs
    motors: dict[str, Path]
    sensors: dict[str, Path]
    battery: Path


def lay_out(root: Path, profile: RobotProfile, microvolts: int = MICROVOLTS) -> Layout:
    """The sysfs of a brick with `profile`'s motors and sensors, listed in the reverse order
    of their ports (as a kernel may find them), and its battery."""
    sysfs = Sysfs(root)
    ports = (profile.left_motor_port, profile.right_motor_port)
    motors = {port: sysfs.add_motor(port) for port in sorted(ports, reverse=True)}
    mounts = sorted(profile.sensors.values(), key=lambda mount: mount.port, reverse=True)
    sensors = {mount.name: sysfs.add_sensor(mount.port) for mount in mounts}
    return Layout(sysfs, motors, sensors, sysfs.add_battery(microvolts))


# -- the kernel


def true_profile(profile: RobotProfile, wheel: float = 1.0, track: float = 1.0) -> RobotProfile:
    """The robot as it truly is when the profile is off: tyres `wheel` times and the track
    `track` times what the profile says (a worn tyre, a wheel pushed out on its axle)."""
    return replace(
        profile,
        wheel_diameter_cm=profile.wheel_diameter_cm * wheel,
        track_width_cm=profile.track_width_cm * track,
    )


@dataclass(frozen=True)
class MotorCommand:
    """A command the brick took from a motor, with the sim clock when it took effect."""

    t: float
    port: str
    command: str
    speed_sp: int
    stop_action: str


@dataclass
class _Motor:
    """What the kernel knows of one motor: its set points and whether it runs."""

    port: str
    path: Path
    speed_sp: int = 0
    stop_action: str = "coast"
    running: bool = False


@dataclass
class _Taken:
    """What one motor's files held at a step."""

    command: str = ""
    speed_sp: str = ""
    stop_action: str = ""


def _take_files(path: Path) -> _Taken:
    """The command first, then the set points: ev3dev2 writes the set points before the
    command, so a command seen here comes with the set points written for it."""
    command = take(path / "command")
    return _Taken(command, take(path / "speed_sp"), take(path / "stop_action"))


class SimBrick:
    """An EV3 whose kernel is the simulator: a SimRobot in `maze` with `profile` (the true
    one; `true_profile`) behind a sysfs laid out at `root`. `step(now_s)` plays the
    kernel's part up to the brick's time `now_s`; the sim clock starts at the first run
    command, as a `sim` run starts driving at 0."""

    def __init__(
        self,
        root: Path,
        maze: Maze,
        profile: RobotProfile,
        *,
        seed: int = 0,
        preset: str | None = None,
        rules: Rules | None = None,
        microvolts: int = MICROVOLTS,
    ) -> None:
        self.robot = SimRobot(profile, maze, seed=seed, preset=preset, rules=rules)
        self.layout = lay_out(root, profile, microvolts)
        self.origin_s: float | None = None  # the brick's time of the first run command
        ports = (profile.left_motor_port, profile.right_motor_port)
        self._motors = [_Motor(port, self.layout.motors[port]) for port in ports]
        self.commands: dict[str, list[MotorCommand]] = {port: [] for port in ports}
        self._write_motors()
        self._write_sensors()

    def step(self, now_s: float) -> list[MotorCommand]:
        """The kernel's turn at the brick's time `now_s`: the robot moves to `now_s` on the
        commands it had, takes the new ones, and the tachos and sensors are written."""
        if self.origin_s is not None:
            self.robot.advance(now_s - self.origin_s)
        taken = [c for motor in self._motors if (c := self._take(motor, now_s)) is not None]
        if taken:
            left, right = (float(m.speed_sp) if m.running else 0.0 for m in self._motors)
            self.robot.set_wheel_speeds(left, right)
        self._write_motors()
        self._write_sensors()
        return taken

    def now(self) -> float:
        """The sim clock: 0 until the first run command."""
        return self.robot.now()

    def verdict(self) -> Verdict | None:
        """The sim referee's verdict, once it has decided."""
        return self.robot.verdict()

    def pose(self) -> tuple[float, float, float]:
        """The true pose: x, y (cm) and heading (degrees)."""
        return self.robot.pose()

    @property
    def command_count(self) -> int:
        """How many commands the brick has taken, all motors together."""
        return sum(len(commands) for commands in self.commands.values())

    def last_commands(self) -> dict[str, MotorCommand | None]:
        """Each motor's latest command, None before its first."""
        return {port: (c[-1] if c else None) for port, c in self.commands.items()}

    def _take(self, motor: _Motor, now_s: float) -> MotorCommand | None:
        """Take what ev3dev2 wrote to `motor`; the command it gave, if it gave one."""
        try:
            taken = _take_files(motor.path)
        except FileNotFoundError:  # unplugged
            return None
        motor.speed_sp = _whole(taken.speed_sp, motor.speed_sp)
        motor.stop_action = known(taken.stop_action, STOP_ACTIONS) or motor.stop_action
        if not taken.command:
            return None
        command = known(taken.command, MOTOR_COMMANDS) or taken.command
        if command.startswith("run-") and self.origin_s is None:
            self.origin_s = now_s
        if command == "reset":
            motor.speed_sp, motor.stop_action = 0, "coast"
        motor.running = command == "run-forever"
        record = MotorCommand(self.now(), motor.port, command, motor.speed_sp, motor.stop_action)
        self.commands[motor.port].append(record)
        return record

    def _write_motors(self) -> None:
        drive = self.robot.drive
        speeds = (drive.left.speed_deg_s, drive.right.speed_deg_s)
        for motor, position, speed in zip(
            self._motors, self.robot.wheel_positions(), speeds, strict=True
        ):
            try:
                put(motor.path / "position", str(round(position)))
                put(motor.path / "speed", str(round(speed)))
                put(motor.path / "state", "running" if motor.running else "")
            except FileNotFoundError:
                continue

    def _write_sensors(self) -> None:
        """value0 of each sensor still plugged in: tenths of a cm in US-DIST-CM, else 0."""
        for name, path in self.layout.sensors.items():
            try:
                mode = _mode(path)
                cm = self.robot.distance_cm(name)
                put(path / "value0", str(round(cm * 10) if mode == DIST_CM else 0))
            except FileNotFoundError:  # unplugged
                continue


def _whole(text: str, default: int) -> int:
    """A set point ev3dev2 wrote; the one before when nothing (or no number) was."""
    try:
        return int(text) if text else default
    except ValueError:
        return default


def _mode(path: Path) -> str:
    """The sensor's mode, with a shorter mode written over a longer one set right."""
    text = (path / "mode").read_text()
    mode = known(text, US_MODES)
    if mode is None:
        return text.strip()
    if mode != text:
        put(path / "mode", mode)
    return mode


# -- the process


def parse_true_scales(assignments: Sequence[str]) -> dict[str, float]:
    """--true-scale wheel=1.03 track=1.08: how far the true robot is off, per part."""
    scales: dict[str, float] = {}
    low, high = SCALE_RANGE
    for text in assignments:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or key not in TRUE_SCALES:
            hint = did_you_mean(key, TRUE_SCALES) if sep else ""
            raise MazebotError(
                f"--true-scale {text}: expected wheel=FACTOR or track=FACTOR, "
                f"e.g. --true-scale track=1.08{hint}"
            )
        try:
            value = float(raw)
        except ValueError:
            raise MazebotError(
                f"--true-scale {text}: expected a number, got {raw.strip()!r}"
            ) from None
        if not (math.isfinite(value) and low <= value <= high):
            raise MazebotError(f"--true-scale {text}: a factor must be from {low:g} to {high:g}")
        scales[key] = value
    return scales


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG, description="Serve an emulated EV3 sysfs whose world is the simulator."
    )
    parser.add_argument("--root", required=True, type=Path, help="directory to lay it out in")
    parser.add_argument("--maze", required=True, help="maze file (or a shipped maze's name)")
    parser.add_argument(
        "--robot", default=str(DEFAULT_ROBOT), help="robot profile (default: ev3_paper)"
    )
    parser.add_argument("--seed", type=int, default=0, help="the simulator's seed")
    parser.add_argument("--preset", help="the robot profile's model preset")
    parser.add_argument("--cell-cm", type=float, help="cell size of the maze, in cm")
    parser.add_argument(
        "--true-scale",
        action="append",
        default=[],
        metavar="PART=FACTOR",
        help="the true robot off its profile: wheel=1.03 (tyre diameter), track=1.08",
    )
    parser.add_argument("--log", type=Path, help="JSON lines: verdict, commands, end")
    return parser


def build(args: argparse.Namespace) -> SimBrick:
    """The brick of the command line; MazebotError for a bad file or flag."""
    scales = parse_true_scales(args.true_scale)
    maze = load_maze(find(args.maze, "mazes"), args.cell_cm)
    believed = load_profile(find(args.robot, "robots"))
    profile = true_profile(believed, **scales)
    try:
        args.root.mkdir(parents=True, exist_ok=True)
        return SimBrick(args.root, maze, profile, seed=args.seed, preset=args.preset)
    except OSError as exc:
        raise MazebotError(f"--root {args.root}: cannot lay out a brick there: {exc}") from None


class _Stop:
    """Set by SIGTERM or SIGINT: the brick's loop ends at its next poll."""

    requested = False

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.requested = True


def _line(log: TextIO | None, record: Mapping[str, Any]) -> None:
    if log is not None:
        log.write(json.dumps(record, default=str) + "\n")
        log.flush()


def serve(brick: SimBrick, log: TextIO | None, stop: _Stop, poll_s: float = POLL_S) -> None:
    """Step the brick in real time until `stop`; log its commands, the verdict, the end."""
    judged = False
    try:
        while not stop.requested:
            for command in brick.step(time.monotonic()):
                _line(log, asdict(command))
            verdict = brick.verdict()
            if verdict is not None and not judged:
                judged = True
                _line(log, {"verdict": asdict(verdict)})
            time.sleep(poll_s)
    finally:
        x, y, heading = brick.pose()
        last = {port: c and asdict(c) for port, c in brick.last_commands().items()}
        end = {"pose": {"x_cm": x, "y_cm": y, "heading_deg": heading}, "time_s": brick.now()}
        end |= {"commands": brick.command_count, "last": last}
        _line(log, {"end": end})


def main(argv: Sequence[str] | None = None) -> int:
    """The process: lay out, say so, serve until SIGTERM/SIGINT. Exit 2 for bad input."""
    args = _parser().parse_args(argv)
    try:
        brick = build(args)
        log = args.log.open("w", encoding="utf-8") if args.log else None
    except MazebotError as error:
        for problem in error.problems:
            print(f"{PROG}: error: {problem}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"{PROG}: error: --log {args.log}: {exc.strerror}", file=sys.stderr)
        return 2
    stop = _Stop()
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    print(f"emulated brick at {args.root}", flush=True)
    try:
        serve(brick, log, stop)
    finally:
        if log is not None:
            log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
