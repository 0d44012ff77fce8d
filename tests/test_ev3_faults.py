"""Whatever ends a run on the EV3, its motors' last command is a stop: the faults of a
classroom, on the emulated brick whose kernel is the simulator, through the brick agent.

Three processes, as a PC and a brick: the emulated brick, the agent, and `mazebot run`.
Each test waits for the robot to drive (a `run-forever` in the brick's log), brings on
one fault, and waits for the brick's log to show both motors stopped: the client killed
(the agent brakes when its connection closes), the link cut (the agent's watchdog brakes
when the PC falls silent; the PC gives up after its request timeout), a sensor unplugged
(its files vanish: the run ends with a fault and the runner's own stop), SIGTERM to the
runner (it stops the motors and exits 130).
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.ev3.proxy import LatencyProxy
from test_ev3_backend import HILL_CLIMB, start_agent
from test_ev3_maze import brick_log, emulated_brick

from mazebot.trace import load_trace

__all__ = ["emulated_brick"]  # a fixture of test_ev3_maze, used here

STOPPED_WITHIN_S = 60.0  # the bound only keeps a broken stop from hanging the tests
PORTS = ("outB", "outC")


@pytest.fixture
def agent(emulated_brick: tuple[Path, Path], tmp_path: Path) -> Iterator[tuple[int, Path]]:
    """The agent on the emulated brick: its port and its log."""
    root, _ = emulated_brick
    log = tmp_path / "agent.log"
    process, port = start_agent(root, log)
    yield port, log
    process.terminate()
    process.wait(60)


def start_run(address: str, tmp_path: Path) -> tuple[subprocess.Popen[str], Path]:
    """`mazebot run` of the paper's tree on the brick at `address`, with a trace in
    `tmp_path`: the process, its stderr."""
    err = tmp_path / "run.err"
    command = [sys.executable, "-m", "mazebot", "run", str(HILL_CLIMB), "--backend", "ev3"]
    command += ["--trace", str(tmp_path / "trace.jsonl")]
    with err.open("w") as sink:
        run = subprocess.Popen(
            [*command, "--address", address, "--time-limit-s", "300"],
            stdout=subprocess.DEVNULL,
            stderr=sink,
            text=True,
        )
    return run, err


def start_driving(address: str, tmp_path: Path, log: Path) -> tuple[subprocess.Popen[str], Path]:
    """`start_run`, once the brick's log shows the robot driving."""
    run, err = start_run(address, tmp_path)
    wait_until("the robot to drive", lambda: driving(log), run)
    return run, err


def wait_until(what: str, holds: Any, process: subprocess.Popen[str] | None = None) -> None:
    deadline = time.monotonic() + STOPPED_WITHIN_S
    while not holds():
        assert time.monotonic() < deadline, f"waited in vain for {what}"
        assert process is None or process.poll() is None, f"the run ended before {what}"
        time.sleep(0.02)


def last_commands(log: Path) -> dict[str, dict[str, Any]]:
    """Each motor's latest command in the brick's log."""
    return {r["port"]: r for r in brick_log(log) if r.get("port") in PORTS}


def driving(log: Path) -> bool:
    return any(r["command"] == "run-forever" for r in last_commands(log).values())


def stopped(log: Path) -> bool:
    last = last_commands(log)
    return len(last) == 2 and all(
        (r["command"], r["stop_action"]) in {("stop", "brake"), ("stop", "hold")}
        for r in last.values()
    )


def test_the_client_killed_mid_run_the_agent_brakes(
    emulated_brick: tuple[Path, Path], agent: tuple[int, Path], tmp_path: Path
) -> None:
    _, log = emulated_brick
    port, agent_log = agent
    run, _ = start_driving(f"127.0.0.1:{port}", tmp_path, log)
    run.send_signal(signal.SIGKILL)  # no stop from the PC: only the agent can
    run.wait(60)
    wait_until("the agent to brake", lambda: stopped(log))
    wait_until("the agent to say so", lambda: "client gone: motors braked" in agent_log.read_text())


def test_the_link_cut_the_watchdog_brakes_and_the_run_ends_with_a_fault(
    emulated_brick: tuple[Path, Path], agent: tuple[int, Path], tmp_path: Path
) -> None:
    _, log = emulated_brick
    port, agent_log = agent
    with LatencyProxy(("127.0.0.1", port), delay_ms=0, jitter_ms=0) as proxy:
        host, proxied = proxy.address
        run, err = start_driving(f"{host}:{proxied}", tmp_path, log)
        proxy.cut()  # the Wi-Fi goes: silence both ways, no connection closed
        wait_until("the watchdog to brake", lambda: stopped(log))
        assert "client silent: motors braked" in agent_log.read_text()
        assert run.wait(60) == 3  # a fault of the world, not bad input
    message = err.read_text()
    assert "lost the connection to the EV3 at " in message
    assert "while exchanging the tick's command and readings (TimeoutError" in message
    assert "the agent's watchdog brakes them if it still runs" in message
    assert "Traceback" not in message


def test_a_sensor_unplugged_mid_run_ends_it_with_the_motors_stopped(
    emulated_brick: tuple[Path, Path], agent: tuple[int, Path], tmp_path: Path
) -> None:
    root, log = emulated_brick
    port, _ = agent
    run, err = start_driving(f"127.0.0.1:{port}", tmp_path, log)
    left = next(
        p.parent for p in root.glob("lego-sensor/*/address") if p.read_text() == "ev3-ports:in2"
    )
    shutil.rmtree(left)  # the cable comes out: the kernel removes the device
    assert run.wait(60) == 3
    assert "reading sensor 'left' on in2: " in err.read_text()
    assert "is no longer connected" in err.read_text()
    wait_until("the motors to stop", lambda: stopped(log))


def test_sigterm_to_the_runner_stops_the_motors(
    emulated_brick: tuple[Path, Path], agent: tuple[int, Path], tmp_path: Path
) -> None:
    _, log = emulated_brick
    port, _ = agent
    run, _ = start_driving(f"127.0.0.1:{port}", tmp_path, log)
    run.send_signal(signal.SIGTERM)
    assert run.wait(60) == 130
    wait_until("the motors to stop", lambda: stopped(log))
    stop = load_trace(tmp_path / "trace.jsonl").stop
    assert stop is not None and stop["command"] == [0, 0] and "failed" not in stop  # the runner's
