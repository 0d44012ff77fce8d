"""The paper's tree escapes the paper's maze through the real python-ev3dev2, on an emulated
brick whose kernel is the simulator (`mazebot.backends.sim.brick`), as it does on `sim`.

In local mode the brick runs in this process on a virtual clock, so the run is exact and
fast. Through the agent on loopback it runs in real time: the emulated brick in a process
of its own, the agent in another, and `mazebot run --backend ev3` in a third, the same as a
PC and a brick, once directly and once behind a proxy that delays each message by
15 +- 5 ms each way, as Wi-Fi might. The escape is the simulator's referee's, on the brick.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import ev3dev2
import pytest
from mazebot.backends.ev3 import Ev3Backend
from mazebot.backends.ev3.proxy import LatencyProxy
from mazebot.backends.sim import SimRobot
from mazebot.backends.sim.brick import SimBrick
from test_ev3_backend import HILL_CLIMB, ROOT, start_agent, use_virtual_time

from mazebot.compiler import compile_tree
from mazebot.kinematics import Kinematics
from mazebot.maze import load_maze
from mazebot.outcome import Outcome
from mazebot.profile import RobotProfile
from mazebot.robot import BackendOptions, Verdict
from mazebot.runner import Runner

PAPER_MAZE = ROOT / "mazes" / "paper.yaml"
SAME_TIME = 0.05  # the bound: the escape time within 5 % of the sim's


def run(robot: Any, profile: RobotProfile) -> Outcome:
    tree = compile_tree(HILL_CLIMB, {}, profile.sensor_names)
    return Runner(tree, robot, Kinematics.of(profile), time_limit_s=120.0).run()


@pytest.fixture(scope="module")
def on_sim(paper_robot_module: RobotProfile) -> Verdict:
    """The `sim` backend's run: the referee's escape, its time and the route's turns."""
    robot = SimRobot(paper_robot_module, load_maze(PAPER_MAZE))
    outcome = run(robot, paper_robot_module)
    assert (outcome.outcome, outcome.turns) == ("escaped", 6)
    verdict = robot.verdict()
    assert verdict is not None
    return verdict


@pytest.fixture(scope="module")
def paper_robot_module() -> RobotProfile:
    from mazebot.profile import load_profile

    return load_profile(ROOT / "robots" / "ev3_paper.yaml")


def assert_same_escape(on_brick: dict[str, Any], on_sim: Verdict) -> None:
    """The brick's referee saw the escape the sim saw: same route turns, time within 5 %.

    (In real time a command lands a few milliseconds off the tick, so a turn may graze a
    wall that the sim's run clears: the route and the time are what must agree.)"""
    assert on_brick["outcome"] == "escaped", on_brick
    assert on_brick["details"]["route_turns"] == on_sim.details["route_turns"] == 6
    assert abs(on_brick["time_s"] - on_sim.time_s) <= SAME_TIME * on_sim.time_s


def test_in_local_mode_the_paper_tree_escapes_as_on_the_sim(
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    paper_robot_module: RobotProfile,
    on_sim: Verdict,
) -> None:
    clock = use_virtual_time(monkeypatch)
    brick = SimBrick(tmp_path / "class", load_maze(PAPER_MAZE), paper_robot_module)
    clock.while_asleep.append(lambda: brick.step(clock.now_s))
    monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(tmp_path / "class"))
    robot = Ev3Backend(BackendOptions(paper_robot_module))
    try:
        outcome = run(robot, paper_robot_module)
    finally:
        robot.close()
    assert (outcome.outcome, outcome.turns, outcome.overruns) == ("escaped", 6, 0)
    verdict = brick.verdict()
    assert verdict is not None
    assert_same_escape({**vars(verdict)}, on_sim)
    assert verdict.details["faults"] == []  # on a virtual clock, the very same run
    brick.step(clock.now_s)
    last = brick.last_commands()
    assert all(
        c is not None and (c.command, c.stop_action) == ("stop", "brake") for c in last.values()
    )


# -- in real time, over loopback: three processes, as a PC and a brick


def wait_for_line(log: Path, pattern: str, process: subprocess.Popen[bytes]) -> re.Match[str]:
    """The first line of `log` that matches; the bound only keeps a broken start from
    hanging the tests."""
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if found := re.search(pattern, log.read_text(errors="replace")):
            return found
        time.sleep(0.02)
    process.kill()
    raise RuntimeError(f"no {pattern!r} in {log}: {log.read_text(errors='replace')}")


@pytest.fixture
def emulated_brick(tmp_path: Path) -> Iterator[tuple[Path, Path]]:
    """The simulator as a brick's kernel, in real time: (its sysfs, its log)."""
    root, log, out = tmp_path / "class", tmp_path / "brick.jsonl", tmp_path / "brick.out"
    command = [sys.executable, "-m", "mazebot.backends.sim.brick", "--root", str(root)]
    with out.open("wb") as sink:
        brick = subprocess.Popen(
            [*command, "--maze", str(PAPER_MAZE), "--log", str(log)], stdout=sink, stderr=sink
        )
    wait_for_line(out, "emulated brick at", brick)
    yield root, log
    brick.terminate()
    brick.wait(60)


def brick_log(log: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in log.read_text().splitlines() if line.strip()]


WIFI_PACE = ["--set", "speed_cm_s=10", "--set", "turn_speed_deg_s=60"]
"""The paper's tree at two thirds of its pace, for a link with 30 ms of round trip: the
robot then stops as far past its marks as at full pace on loopback (the paper's maze
leaves it about half a centimetre at its 2nd turn)."""


def drive_through(address: str, *settings: str) -> dict[str, Any]:
    """`mazebot run` of the paper's tree on the ev3 backend at `address`: its outcome."""
    command = [sys.executable, "-m", "mazebot", "run", str(HILL_CLIMB), "--backend", "ev3"]
    command += ["--address", address, "--json", "--time-limit-s", "120", *settings]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stdout + done.stderr
    return dict(json.loads(done.stdout))


def test_through_the_agent_the_paper_tree_escapes_as_on_the_sim(
    emulated_brick: tuple[Path, Path], tmp_path: Path, on_sim: Verdict
) -> None:
    root, log = emulated_brick
    agent, port = start_agent(root, tmp_path / "agent.log")
    try:
        outcome = drive_through(f"127.0.0.1:{port}")
    finally:
        agent.terminate()
        agent.wait(60)
    assert (outcome["outcome"], outcome["turns"]) == ("escaped", 6)
    assert isinstance(outcome["overruns"], int)  # counted, whatever the machine's load
    records = brick_log(log)
    verdicts = [r["verdict"] for r in records if "verdict" in r]
    assert verdicts, records[-3:]
    assert_same_escape(verdicts[0], on_sim)
    last = [r for r in records if r.get("port") == "outB"][-1]
    assert (last["command"], last["stop_action"]) == ("stop", "brake")


def test_over_a_link_of_15_ms_each_way_the_paper_tree_still_escapes(
    emulated_brick: tuple[Path, Path], tmp_path: Path
) -> None:
    root, log = emulated_brick
    agent, port = start_agent(root, tmp_path / "agent.log")
    try:
        with LatencyProxy(("127.0.0.1", port), delay_ms=15, jitter_ms=5, seed=1) as proxy:
            host, proxied = proxy.address
            outcome = drive_through(f"{host}:{proxied}", *WIFI_PACE)
    finally:
        agent.terminate()
        agent.wait(60)
    assert (outcome["outcome"], outcome["turns"]) == ("escaped", 6)
    assert isinstance(outcome["overruns"], int)  # counted, whatever the machine's load
    verdicts = [r["verdict"] for r in brick_log(log) if "verdict" in r]
    assert verdicts and verdicts[0]["outcome"] == "escaped", verdicts
    assert verdicts[0]["details"]["route_turns"] == 6
