"""`mazebot ev3 check` on the real python-ev3dev2, against the emulated brick whose kernel
is the simulator (`mazebot.backends.sim.brick`).

In local mode the command runs in this process (`main`), the brick on a virtual clock
that moves only while the robot waits: the table of ports with everything found, a
missing and a wrong device (exit 2, the table all the same), live readings, the jog of
each wheel forward and back, a low battery, a lost link (exit 3). Once through the brick
agent on loopback in real time, as from a PC.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import ev3dev2
import mazebot.backends.ev3.check as check
import pytest
from mazebot.backends.ev3.channel import LinkLost, LocalChannel
from mazebot.backends.sim.brick import MICROVOLTS, SimBrick, true_profile
from test_ev3_backend import ROOT, VirtualTime, start_agent, use_virtual_time
from test_ev3_maze import brick_log, emulated_brick

from mazebot.cli import EXIT_BAD_INPUT, EXIT_FAULT, main
from mazebot.maze import load_maze
from mazebot.profile import RobotProfile

__all__ = ["emulated_brick"]  # a fixture of test_ev3_maze, used here

BOX = """\
name: calibration box
description: A closed box of 4 x 4 cells, the robot 50 cm from the wall ahead, a side wall
  nearer than that and room to spin.
cell_cm: 30
start: {x_cm: 45, y_cm: 65, heading: north}
goal: cells
map: |
  o---o---o---o---o
  |               |
  o   o   o   o   o
  |               |
  o   o   o   o   o
  |               |
  o   o   o   o   o
  |             G |
  o---o---o---o---o
"""
"""The robot's axle 55 cm from the north wall (its front sensor 50 cm), 45 cm from the west
one: the readings of a spin differ all round."""


@dataclass
class Local:
    """An emulated brick in local mode on a virtual clock, its true poses as it goes."""

    brick: SimBrick
    clock: VirtualTime
    poses: list[tuple[float, bool, tuple[float, ...]]] = field(default_factory=list)
    tachos: list[tuple[float, float]] = field(default_factory=list)
    hooks: list[Callable[[], None]] = field(default_factory=list)

    def step(self) -> None:
        """The kernel's turn, and what the tests watch of the true robot."""
        self.brick.step(self.clock.now_s)
        robot = self.brick.robot
        self.poses.append((robot.now(), robot.drive.turning, robot.pose()))
        self.tachos.append(robot.wheel_positions())
        for hook in self.hooks:
            hook()

    def assert_braked(self) -> None:
        """Both motors' last command was a stop with brake (once the kernel took it)."""
        self.brick.step(self.clock.now_s)
        last = self.brick.last_commands()
        assert all(
            c is not None and (c.command, c.stop_action) == ("stop", "brake") for c in last.values()
        ), last


def local_brick(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    profile: RobotProfile,
    maze: Path | None = None,
    microvolts: int = MICROVOLTS,
) -> Local:
    """The simulator as this machine's EV3 (python-ev3dev2 pointed at its sysfs), with
    the true robot `profile`, in `maze` (default: the calibration box)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    if maze is None:
        maze = tmp_path / "box.yaml"
        maze.write_text(BOX, encoding="utf-8")
    clock = use_virtual_time(monkeypatch)
    root = tmp_path / "class"
    local = Local(SimBrick(root, load_maze(maze), profile, microvolts=microvolts), clock)
    clock.while_asleep.append(local.step)
    monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(root))
    return local


def table_row(out: str, *cells: str) -> bool:
    """Whether the table has a line of these cells, in this order, columns apart."""
    pattern = r"^\s*" + r"\s{2,}".join(re.escape(c) for c in cells) + r"\s*$"
    return re.search(pattern, out, re.MULTILINE) is not None


def reading_lines(out: str) -> list[str]:
    return re.findall(r"^\s*\d+\.\d\d s  front .*$", out, re.MULTILINE)


@pytest.fixture
def local(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, paper_robot: RobotProfile) -> Local:
    return local_brick(tmp_path, monkeypatch, true_profile(paper_robot, 1.03, 1.08))


# -- the table


def test_the_table_shows_every_port_found_and_exits_0(
    local: Local, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["ev3", "check", "--seconds", "0"]) == 0
    out = capsys.readouterr().out
    assert "robots/ev3_paper.yaml on this machine's EV3 devices" in out
    for row in (
        ("outB", "left wheel", "large motor", "lego-ev3-l-motor", "ok"),
        ("outC", "right wheel", "large motor", "lego-ev3-l-motor", "ok"),
        ("in1", "sensor front", "ultrasonic sensor", "lego-ev3-us", "ok"),
        ("in2", "sensor left", "ultrasonic sensor", "lego-ev3-us", "ok"),
        ("in3", "sensor right", "ultrasonic sensor", "lego-ev3-us", "ok"),
        ("battery", "7 V or more", "7.80 V", "ok"),
    ):
        assert table_row(out, *row), (row, out)
    assert "not in the profile" not in out and not reading_lines(out)
    local.assert_braked()


def test_a_missing_a_wrong_and_an_extra_device_are_shown_and_exit_2(
    local: Local, capsys: pytest.CaptureFixture[str]
) -> None:
    layout = local.brick.layout
    shutil.rmtree(layout.motors["outC"])
    layout.sysfs.add_motor("outC", driver="lego-ev3-m-motor")
    shutil.rmtree(layout.sensors["left"])  # in2: nothing there
    layout.sysfs.add_sensor("in4", driver="lego-ev3-touch")
    assert main(["ev3", "check", "--seconds", "1", "--jog"]) == EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert table_row(out, "outB", "left wheel", "large motor", "lego-ev3-l-motor", "ok")
    assert table_row(out, "outC", "right wheel", "large motor", "lego-ev3-m-motor", "WRONG DEVICE")
    assert table_row(out, "in2", "sensor left", "ultrasonic sensor", "nothing", "MISSING")
    assert table_row(out, "in4", "lego-ev3-touch", "not in the profile")
    assert table_row(out, "battery", "7 V or more", "7.80 V", "ok")
    assert "mazebot: error: no large motor on outC (the right wheel in " in err
    assert "mazebot: error: no ultrasonic sensor on in2 (sensor 'left' in " in err
    assert not reading_lines(out) and "jog:" not in out  # nothing moves on a bad setup
    assert all(c is None for c in local.brick.last_commands().values())


def test_a_port_the_platform_lacks_is_shown(
    local: Local, capsys: pytest.CaptureFixture[str], tmp_path: Path, paper_robot: RobotProfile
) -> None:
    robot = tmp_path / "robot.yaml"
    text = Path(paper_robot.file).read_text(encoding="utf-8")
    robot.write_text(text.replace("right_port: outC", "right_port: outE"), encoding="utf-8")
    assert main(["ev3", "check", "--robot", str(robot)]) == EXIT_BAD_INPUT
    out = capsys.readouterr().out
    assert table_row(out, "outE", "right wheel", "large motor", "nothing", "NO SUCH PORT")
    assert table_row(out, "outC", "lego-ev3-l-motor", "not in the profile")


# -- readings, the jog, the battery


def test_live_readings_of_every_sensor_a_few_times_a_second(
    local: Local, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["ev3", "check", "--seconds", "1"]) == 0
    lines = reading_lines(capsys.readouterr().out)
    assert [line.split(" s ")[0].strip() for line in lines] == ["0.25", "0.50", "0.75", "1.00"]
    sim = local.brick.robot
    cm = {name: sim.distance_cm(name) for name in ("front", "left", "right")}
    assert abs(cm["front"] - 50.2) < 1.5 and abs(cm["left"] - 39.2) < 1.5  # the box, laid out
    assert lines[-1].split()[2:] == [
        "front", f"{cm['front']:.1f}", "cm", "left", f"{cm['left']:.1f}", "cm",
        "right", f"{cm['right']:.1f}", "cm", "wheels", "+0", "+0", "deg",
    ]  # fmt: skip
    local.assert_braked()


def test_jog_turns_each_wheel_forward_and_back_one_at_a_time(
    local: Local, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["ev3", "check", "--seconds", "0", "--jog"]) == 0
    out = capsys.readouterr().out
    left_at, right_at = out.index("the left wheel (outB)"), out.index("the right wheel (outC)")
    assert left_at < right_at
    assert out.count("went to +90 degrees and back to +0") == 2, out
    lefts = [left for left, _ in local.tachos]
    rights = [right for _, right in local.tachos]
    peak_left, peak_right = lefts.index(max(lefts)), rights.index(max(rights))
    assert 88 <= lefts[peak_left] <= 92 and rights[peak_left] == 0  # forward: the tacho rises
    assert 88 <= rights[peak_right] <= 92 and abs(lefts[peak_right]) <= 1
    assert peak_left < peak_right  # the left wheel first, then the right
    assert min(lefts) >= -2 and min(rights) >= -2  # back, not past where it started
    assert abs(lefts[-1]) <= 1 and abs(rights[-1]) <= 1
    local.assert_braked()


def test_a_low_battery_is_told(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    paper_robot: RobotProfile,
    capsys: pytest.CaptureFixture[str],
) -> None:
    local_brick(tmp_path, monkeypatch, paper_robot, microvolts=6_500_000)
    assert main(["ev3", "check", "--seconds", "0"]) == 0  # a warning, not a failure
    out, err = capsys.readouterr()
    assert table_row(out, "battery", "7 V or more", "6.50 V", "LOW")
    assert err == (
        "mazebot: warning: the battery reads 6.50 V, under 7 V: motor speed sags with the "
        "battery; charge it or put in fresh cells\n"
    )


# -- a lost link


class FlakyChannel:
    """This machine's devices behind a link that breaks at request `breaks_at`; its
    rescue brakes the motors, as the agent's new connection would."""

    def __init__(self, breaks_at: int) -> None:
        self.inner = LocalChannel()
        self.where: str | None = "127.0.0.1:18813"
        self.round_trips = 0
        self.breaks_at = breaks_at

    def request(self, message: dict[str, Any]) -> dict[str, Any]:
        self.round_trips += 1
        if self.round_trips >= self.breaks_at:
            raise LinkLost("ConnectionResetError: reset by the test")
        return self.inner.request(message)

    def rescue(self, hello: dict[str, Any]) -> str | None:
        for message in (hello, {"stop": "brake"}):
            self.inner.request(message)
        return None

    def close(self) -> None:
        pass


def test_a_lost_link_is_exit_3_and_the_motors_end_braked(
    local: Local, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(check, "open_channel", lambda options: FlakyChannel(breaks_at=6))
    assert main(["ev3", "check", "--seconds", "2", "--jog"]) == EXIT_FAULT
    out, err = capsys.readouterr()
    assert table_row(out, "outB", "left wheel", "large motor", "lego-ev3-l-motor", "ok")
    assert len(reading_lines(out)) == 3  # hello, the start's stop, 3 readings; then lost
    assert err.startswith("mazebot: error: lost the connection to the EV3 at 127.0.0.1:18813")
    assert "the motors were stopped through a new connection" in err
    local.assert_braked()


# -- through the agent, in real time


def test_through_the_agent_in_real_time(emulated_brick: tuple[Path, Path], tmp_path: Path) -> None:
    root, log = emulated_brick
    agent, port = start_agent(root, tmp_path / "agent.log")
    command = [sys.executable, "-m", "mazebot", "ev3", "check", "--address"]
    command += [f"127.0.0.1:{port}", "--seconds", "1", "--jog"]
    try:
        done = subprocess.run(
            command, capture_output=True, text=True, timeout=600, check=False, cwd=ROOT
        )
    finally:
        agent.terminate()
        agent.wait(60)
    assert done.returncode == 0, done.stdout + done.stderr
    out = done.stdout
    assert f"robots/ev3_paper.yaml on the EV3 at 127.0.0.1:{port}" in out
    assert table_row(out, "outC", "right wheel", "large motor", "lego-ev3-l-motor", "ok")
    assert table_row(out, "battery", "7 V or more", "7.80 V", "ok")
    assert len(reading_lines(out)) == 4
    moves = re.findall(r"went to ([+-]\d+) degrees and back to ([+-]\d+)", out)
    assert len(moves) == 2 and all(88 <= int(a) <= 92 and abs(int(b)) <= 2 for a, b in moves)
    records = brick_log(log)
    for port_name in ("outB", "outC"):
        last = [r for r in records if r.get("port") == port_name][-1]
        assert (last["command"], last["stop_action"]) == ("stop", "brake")
