"""The brick agent (backends/ev3/agent.py) as the stock ev3dev image runs it: Python 3.5
code (vermin), run under the oldest Python this machine has against an emulated sysfs,
and its protocol's edges: another protocol, a client that says nothing, a newer client,
a request that is not JSON.
"""

from __future__ import annotations

import glob
import json
import os
import shutil
import socket
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest
from mazebot.backends.ev3 import AgentChannel, Ev3Robot
from mazebot.backends.ev3.agent import PROTOCOL
from test_ev3_backend import AGENT, FakeBrick, VirtualTime, agent_port, start_agent

from mazebot.profile import RobotProfile

STILL = VirtualTime().monotonic  # the emulated kernel's clock: no test here moves a wheel
__all__ = ["agent_port"]  # a fixture of test_ev3_backend's, on this module's brick


def python_3_5_problems(source: Path) -> str | None:
    """What vermin says keeps `source` from running on Python 3.5, or None."""
    vermin = Path(sys.executable).parent / "vermin"
    command = [str(vermin), "-t=3.5-", "--violations", "--eval-annotations", "--no-tips"]
    done = subprocess.run([*command, str(source)], capture_output=True, text=True, check=False)
    return done.stdout if "Target versions not met" in done.stdout else None


def test_the_agent_is_python_3_5_code(tmp_path: Path) -> None:
    """vermin reads the agent as the stock ev3dev image's Python 3.5 would."""
    assert python_3_5_problems(AGENT) is None
    newer = tmp_path / "newer.py"
    newer.write_text('name = "agent"\nprint(f"{name}")\n')  # an f-string: Python 3.6
    assert "Minimum required versions: 3.6" in str(python_3_5_problems(newer))


def python_version(python: str) -> tuple[int, int] | None:
    try:
        done = subprocess.run(
            [python, "-c", "import sys; print(*sys.version_info[:2])"],
            capture_output=True,
            text=True,
            timeout=60,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    major, minor = (int(n) for n in done.stdout.split())
    return major, minor


def oldest_python() -> tuple[str, tuple[int, int]]:
    """The oldest Python 3.5 or later here: pyenv's, the PATH's python3.N, or this one."""
    pyenv = Path(os.environ.get("PYENV_ROOT", Path.home() / ".pyenv")) / "versions"
    found = [sys.executable, *sorted(glob.glob(str(pyenv / "*" / "bin" / "python3")))]
    found += [p for n in range(5, 14) if (p := shutil.which(f"python3.{n}"))]
    known = {p: v for p in found if (v := python_version(p)) and v >= (3, 5)}
    return min(known.items(), key=lambda item: item[1])


@pytest.fixture(scope="module")
def old_python(tmp_path_factory: pytest.TempPathFactory) -> str:
    """A virtual environment of the oldest Python, with the python-ev3dev2 the brick has."""
    python, found = oldest_python()
    print(f"the agent runs on Python {found[0]}.{found[1]} ({python})")
    env = tmp_path_factory.mktemp("old-python") / "venv"
    subprocess.run([python, "-m", "venv", str(env)], check=True, timeout=600)
    pip = [str(env / "bin" / "python"), "-m", "pip", "install", "-q"]
    ev3dev2 = f"python-ev3dev2=={version('python-ev3dev2')}"
    subprocess.run([*pip, ev3dev2], check=True, timeout=600, capture_output=True)
    return str(env / "bin" / "python")


@pytest.fixture
def brick(tmp_path: Path) -> FakeBrick:
    brick = FakeBrick.paper(tmp_path / "class", STILL)
    brick.step()
    return brick


def test_the_agent_runs_on_the_oldest_python_here(
    old_python: str, brick: FakeBrick, tmp_path: Path, paper_robot: RobotProfile
) -> None:
    agent, port = start_agent(brick.root, tmp_path / "agent.log", old_python)
    try:
        robot = Ev3Robot(paper_robot, AgentChannel.open(f"127.0.0.1:{port}"))
        brick.step()  # the kernel takes the robot's first stop
        assert brick.motors["outB"].commands == ["stop"]
        robot.set_wheel_speeds(200.0, -150.0)
        robot.advance(robot.now())
        brick.step()
        assert (brick.motors["outB"].speed_sp, brick.motors["outC"].speed_sp) == (200, -150)
        assert (robot.distance_cm("front"), robot.distance_cm("right")) == (100.0, 20.0)
        robot.stop()
        robot.close()
    finally:
        agent.terminate()
        agent.wait(60)
    brick.step()
    assert [brick.motors[p].commands[-1] for p in ("outB", "outC")] == ["stop", "stop"]


# -- the protocol's edges, on a socket of the test's own


def exchange(sock: socket.socket, message: object) -> dict[str, object]:
    sock.sendall(json.dumps(message).encode() + b"\n")
    line = sock.makefile("rb").readline()
    return dict(json.loads(line))


def hello(protocol: int = PROTOCOL) -> dict[str, object]:
    return {"hello": "mazebot", "protocol": protocol, "motors": {"left": "outB"}, "sensors": []}


def test_another_protocol_is_told_what_to_do(agent_port: int) -> None:
    with socket.create_connection(("127.0.0.1", agent_port), timeout=30) as sock:
        reply = exchange(sock, hello(PROTOCOL + 1))
    assert reply == {
        "error": f"the agent on the brick speaks protocol {PROTOCOL}, mazebot asked for "
        f"{PROTOCOL + 1}: copy this mazebot's backends/ev3/agent.py to the brick (docs/ev3.md)"
    }


def test_a_newer_client_takes_the_brick_over(agent_port: int, brick: FakeBrick) -> None:
    """A PC that ran mazebot again (the old connection perhaps half open) is not locked out:
    the old connection is closed, and the brick answers the new one."""
    old = socket.create_connection(("127.0.0.1", agent_port), timeout=30)
    assert "found" in exchange(old, hello())
    with socket.create_connection(("127.0.0.1", agent_port), timeout=30) as new:
        reply = exchange(new, hello())
        found = reply["found"]
        assert isinstance(found, dict) and found["sensors"] == {}
        assert found["motors"]["left"]["count_per_rot"] == 360
        assert old.recv(1) == b""  # the old one was closed
        tick = exchange(new, {"speeds": [100, 0]})
        assert tick["tachos"] == [0]
    old.close()


def test_a_request_that_is_not_json_ends_the_connection_and_brakes(
    agent_port: int, brick: FakeBrick
) -> None:
    with socket.create_connection(("127.0.0.1", agent_port), timeout=30) as sock:
        exchange(sock, hello())
        sock.sendall(b"drive!\n")
        assert sock.recv(1) == b""
    brick.step()
    assert brick.motors["outB"].commands[-1] == "stop"
