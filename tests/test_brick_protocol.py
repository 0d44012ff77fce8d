"""The agent's `Brick` in this process, request by request: what its hello and tick replies
hold, how it names ports, and what it says when a device is missing or gone. The same
code serves the PC over TCP (backends/ev3/agent.py's server), over RPyC and in local mode;
here it runs on the real python-ev3dev2 against the emulated sysfs (`FakeBrick`)."""

from __future__ import annotations

import platform
import time
from pathlib import Path
from typing import Any

import ev3dev2
import pytest
from mazebot.backends.ev3.agent import MAX_WAIT_S, PROTOCOL, Brick, _address, _first_line
from mazebot.backends.ev3.modules import Ev3dev2Modules
from test_ev3_backend import FakeBrick, VirtualTime

STILL = VirtualTime().monotonic  # the kernel's clock: no wheel moves here


@pytest.fixture
def fake(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> FakeBrick:
    fake = FakeBrick.paper(tmp_path / "class", STILL)
    monkeypatch.setattr(ev3dev2.Device, "DEVICE_ROOT_PATH", str(fake.root))
    return fake


@pytest.fixture
def waits() -> list[float]:
    return []


@pytest.fixture
def brick(fake: FakeBrick, waits: list[float]) -> Brick:
    return Brick(Ev3dev2Modules.local(), waits.append)


PAPER_HELLO: dict[str, Any] = {
    "hello": "mazebot",
    "protocol": PROTOCOL,
    "motors": {"left": "outB", "right": "outC"},
    "sensors": [["front", "in1"], ["left", "in2"], ["right", "in3"]],
}


def test_the_hello_says_what_is_where_and_who_answers(brick: Brick) -> None:
    before = time.monotonic()
    reply = brick.handle(PAPER_HELLO)
    assert before <= reply["t"] <= time.monotonic()  # the brick's clock
    assert (reply["agent"], reply["protocol"]) == ("mazebot", PROTOCOL)
    assert reply["python"] == platform.python_version()
    assert reply["problems"] == []
    assert reply["found"]["motors"]["left"]["address"] == "outB"  # this platform's OUTPUT_B
    assert reply["found"]["sensors"] == {
        name: {"address": port} for name, port in PAPER_HELLO["sensors"]
    }
    drivers = ["lego-ev3-l-motor"] * 2 + ["lego-ev3-us"] * 3
    assert reply["devices"] == sorted(
        [f"ev3-ports:{p}", d]
        for p, d in zip(["outB", "outC", "in1", "in2", "in3"], drivers, strict=True)
    )
    assert reply["battery_v"] is None  # no power supply in this sysfs


def test_the_battery_is_read_in_volts(fake: FakeBrick, brick: Brick) -> None:
    fake.sysfs.add_battery(7_456_000)
    assert brick.handle(PAPER_HELLO)["battery_v"] == 7.46
    assert "battery_v" not in brick.handle({})
    assert brick.handle({"battery": True})["battery_v"] == 7.46


def test_another_protocol_gets_one_error_and_no_devices(brick: Brick) -> None:
    reply = brick.handle({**PAPER_HELLO, "protocol": PROTOCOL + 1})
    assert reply == {
        "error": f"the agent on the brick speaks protocol {PROTOCOL}, mazebot asked for "
        f"{PROTOCOL + 1}: copy this mazebot's backends/ev3/agent.py to the brick (docs/ev3.md)"
    }
    tick = brick.handle({})
    assert (tick["tachos"], tick["cm"]) == ([], [])


def test_a_hello_may_ask_for_nothing(brick: Brick) -> None:
    reply = brick.handle({"hello": "mazebot", "protocol": PROTOCOL})
    assert (reply["found"], reply["problems"]) == ({"motors": {}, "sensors": {}}, [])
    tick = brick.handle({})
    assert (tick["tachos"], tick["cm"]) == ([], [])


def test_a_tick_waits_what_it_is_asked_within_a_second(brick: Brick, waits: list[float]) -> None:
    brick.handle(PAPER_HELLO)
    before = time.monotonic()
    assert before <= brick.handle({})["t"] <= time.monotonic()  # the brick's clock
    assert brick.handle({"wait_s": 0.04})["waited_s"] == 0.04
    assert brick.handle({"wait_s": 5.0})["waited_s"] == MAX_WAIT_S == 1.0
    assert brick.handle({"wait_s": -1.0})["waited_s"] == 0.0
    assert brick.handle({})["waited_s"] == 0.0
    assert waits == [0.04, 1.0]  # no wait asked, none made


def test_a_tick_reads_every_sensor_and_both_tachos(fake: FakeBrick, brick: Brick) -> None:
    brick.handle(PAPER_HELLO)
    fake.motors["outB"].position, fake.motors["outC"].position = 12.0, -7.0
    fake.sensors["in2"].cm = 33.5
    fake.step()
    reply = brick.handle({"speeds": [100, -100]})
    assert (reply["tachos"], reply["cm"]) == ([12, -7], [100.0, 33.5, 20.0])
    fake.step()
    assert (fake.motors["outB"].speed_sp, fake.motors["outC"].speed_sp) == (100, -100)


def test_missing_devices_say_which_kind_and_what_is_there(fake: FakeBrick, brick: Brick) -> None:
    fake.unplug("in2")
    fake.add_sensor("in2", driver="lego-ev3-touch")
    fake.unplug("outC")
    reply = brick.handle({**PAPER_HELLO, "sensors": [["left", "in2"], ["back", "in9"]]})
    assert reply["problems"] == [
        {"kind": "motor", "port": "outC", "role": "right", "missing": "device", "found": None},
        {
            "kind": "sensor",
            "port": "in2",
            "role": "left",
            "missing": "device",
            "found": "lego-ev3-touch",
        },
        {"kind": "sensor", "port": "in9", "role": "back", "missing": "port"},
    ]
    assert reply["found"]["motors"]["right"] is None


def test_a_device_gone_mid_run_is_named_with_its_port(fake: FakeBrick, brick: Brick) -> None:
    brick.handle(PAPER_HELLO)
    brick.handle({})  # python-ev3dev2 keeps value0 open from here on: it may still read
    fake.unplug("in2")
    assert brick.handle({}) == {
        "error": "reading sensor 'left' on in2: UltrasonicSensor(in2) is no longer connected"
    }


class Platform:
    """A platform's port names, as python-ev3dev2 gives them (an EV3 has 4 inputs)."""

    OUTPUT_B = "ev3-ports:outB"
    INPUT_1 = "ev3-ports:in1"
    INPUT_10 = "spi0.1:S10"


@pytest.mark.parametrize(
    ("prefix", "port", "address"),
    [
        ("OUTPUT", "outB", "ev3-ports:outB"),
        ("OUTPUT", "outA", None),  # a LEGO name this platform lacks
        ("OUTPUT", "outP", None),
        ("OUTPUT", "outQ", "outQ"),  # not a LEGO name: taken as the address itself
        ("OUTPUT", "outBC", "outBC"),
        ("INPUT", "in1", "ev3-ports:in1"),
        ("INPUT", "in10", "spi0.1:S10"),
        ("INPUT", "in2", None),
        ("INPUT", "in0", "in0"),
        ("INPUT", "in01", "in01"),
        ("INPUT", "in100", "in100"),
        ("INPUT", "inx", "inx"),
        ("INPUT", "ev3-ports:in1", "ev3-ports:in1"),
    ],
)
def test_lego_port_names_become_the_platforms_addresses(
    prefix: str, port: str, address: str | None
) -> None:
    assert _address(Platform, prefix, port) == address


def test_an_error_is_told_by_its_first_line_or_its_kind() -> None:
    assert _first_line(OSError("no such device\nTraceback ...")) == "no such device"
    assert _first_line(TimeoutError()) == "TimeoutError"
