"""Round trips and I/O time per tick on each way to an EV3: the agent, RPyC, the local mode.

    python benchmarks/ev3_io.py [--ticks 200] [--tick-s 0.05]

The brick is the emulated one (`python -m mazebot.backends.sim.brick`, the simulator as its
kernel, in real time) in a process of its own; the agent and a stock `rpyc_classic`
server serve its sysfs through the real python-ev3dev2, each in a process of its own, and
the local mode reads it from this process. The robot drives back and forth, one command
change every 20 ticks, as a tree would. Round trips are counted on the wire: each remote
link goes through a `LatencyProxy` with no delay, which counts the chunks the PC sends
(one request is one chunk when the link sends a tick's request in one write). I/O time is
the robot's `io_s`: the exchange less the brick's wait for the tick's end.

Target: 1 round trip per tick on the agent (PASS/MISS). The I/O times are printed with
their ratio to the agent's, measured in the same run.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from statistics import mean

import rpyc
from mazebot.backends.ev3 import AgentChannel, Ev3Robot, LocalChannel, RpycChannel
from mazebot.backends.ev3.channel import Channel
from mazebot.backends.ev3.proxy import LatencyProxy

from mazebot.profile import load_profile

ROOT = Path(__file__).resolve().parent.parent
AGENT = ROOT / "backends" / "ev3" / "agent.py"
PAPER_MAZE = ROOT / "mazes" / "paper.yaml"
TARGET_ROUND_TRIPS = 1.0


def start(command: list[str], log: Path, ready: str) -> tuple[subprocess.Popen[bytes], str]:
    """A process and the first match of `ready` in what it prints."""
    with log.open("wb") as out:
        process = subprocess.Popen(command, stdout=out, stderr=out)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if found := re.search(ready, log.read_text(errors="replace")):
            return process, found[1]
        time.sleep(0.02)
    process.kill()
    raise SystemExit(f"{command[:3]} did not start: {log.read_text(errors='replace')}")


def drive(
    channel: Channel, ticks: int, tick_s: float, sent: Callable[[], int]
) -> tuple[int, float]:
    """Ticks of a robot on `channel`: what `sent` counted during them (the hello and the
    stops around them left out) and the mean I/O time, s."""
    robot = Ev3Robot(load_profile(ROOT / "robots" / "ev3_paper.yaml"), channel)
    try:
        before, exchanges, io = sent(), channel.round_trips, []
        for tick in range(ticks):
            speed = 100.0 if (tick // 20) % 2 == 0 else -100.0
            robot.set_wheel_speeds(speed, speed)
            robot.advance(robot.now() + tick_s)
            io.append(robot.io_s)
        counted = sent() - before
        assert channel.round_trips - exchanges == ticks  # the robot's own count: one a tick
        robot.stop()
        return counted, mean(io)
    finally:
        robot.close()


def through_proxy(
    port: int, open_channel: Callable[[str], Channel], ticks: int, tick_s: float
) -> tuple[float, float]:
    """Round trips a tick, counted on the wire, and the mean I/O time, for a remote link."""
    with LatencyProxy(("127.0.0.1", port), delay_ms=0, jitter_ms=0) as proxy:
        host, proxied = proxy.address

        def sent() -> int:  # the chunks the PC has sent: its requests
            return sum(len(v) for k, v in proxy.delays.items() if k.endswith(">"))

        counted, io_s = drive(open_channel(f"{host}:{proxied}"), ticks, tick_s, sent)
    return counted / ticks, io_s


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ticks", type=int, default=200)
    parser.add_argument("--tick-s", type=float, default=0.05)
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="ev3_io."))
    root = work / "class"
    kernel = [sys.executable, "-m", "mazebot.backends.sim.brick", "--root", str(root)]
    brick, _ = start(
        [*kernel, "--maze", str(PAPER_MAZE)],
        work / "brick.log",
        r"(emulated brick at)",
    )
    loopback = ["--host", "127.0.0.1", "--port", "0"]
    agent, agent_port = start(
        [sys.executable, str(AGENT), *loopback, "--sys-class", str(root)],
        work / "agent.log",
        r" on 127\.0\.0\.1:(\d+)",
    )
    server, rpyc_port = start(
        [sys.executable, "-c", "from rpyc.cli.rpyc_classic import main; main()", *loopback],
        work / "rpyc.log",
        r" on \[?127\.0\.0\.1\]?:(\d+)",
    )
    try:
        pointer = rpyc.classic.connect("127.0.0.1", int(rpyc_port))
        pointer.modules["ev3dev2"].Device.DEVICE_ROOT_PATH = str(root)
        pointer.close()
        import ev3dev2

        ev3dev2.Device.DEVICE_ROOT_PATH = str(root)
        rows = {
            "agent": through_proxy(int(agent_port), AgentChannel.open, args.ticks, args.tick_s),
            "rpyc": through_proxy(int(rpyc_port), RpycChannel.open, args.ticks, args.tick_s),
        }
        _, local_io = drive(LocalChannel(), args.ticks, args.tick_s, lambda: 0)
        rows["local"] = (0.0, local_io)  # no link: its exchanges are function calls
    finally:
        for process in (brick, agent, server):
            process.terminate()
            process.wait(60)
    report(rows, args.ticks)


def report(rows: dict[str, tuple[float, float]], ticks: int) -> None:
    agent_io = rows["agent"][1]
    print(f"{ticks} ticks each, against the emulated brick on loopback")
    print(f"{'link':<8} {'round trips/tick':>17} {'I/O ms/tick':>12} {'vs agent':>9}")
    for name, (trips, io_s) in rows.items():
        ratio = io_s / agent_io if agent_io > 0 else float("nan")
        print(f"{name:<8} {trips:>17.2f} {io_s * 1000:>12.2f} {ratio:>9.2f}")
    trips = rows["agent"][0]
    verdict = "PASS" if trips <= TARGET_ROUND_TRIPS else "MISS"
    print(f"agent round trips/tick = {trips:.2f}  target <= {TARGET_ROUND_TRIPS:g}  {verdict}")


if __name__ == "__main__":
    main()
