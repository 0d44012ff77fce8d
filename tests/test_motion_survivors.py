"""DriveUntil (behaviours/motion.py) and DriveParallelUntil (behaviours/parallel.py) on a
bench: a robot whose clock, readings and wheels the test sets, ticked one tick at a time, so
the tick a drive stops on and what it commands are exact."""

from __future__ import annotations

from typing import Any

import pytest
from bench import Bench
from mazebot.behaviours.motion import DriveUntil
from mazebot.behaviours.parallel import DriveParallelUntil
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.context import RunContext
from mazebot.kinematics import Kinematics

KINEMATICS = Kinematics(5.6, 12.0)
TICK_S = 0.125


def drive_until(
    bench: Bench, node_type: type[DriveUntil] = DriveUntil, **ports: Any
) -> tuple[DriveUntil, RunContext]:
    node = node_type("drive", {"sensor": "front", "below_cm": 10.0, **ports})
    ctx = RunContext(bench, KINEMATICS, RunBlackboard(()))  # type: ignore[arg-type]
    node.setup(ctx=ctx)
    return node, ctx


def tick(node: DriveUntil, ctx: RunContext, bench: Bench) -> Status:
    ctx.new_tick()
    node.tick_once()
    bench.time_s += TICK_S
    return node.status


@pytest.mark.parametrize("median_s", [0.0, 0.3])
def test_a_reading_of_exactly_below_cm_does_not_stop_the_drive(median_s: float) -> None:
    """Below means less than: 10.0 cm keeps it going, 9.9 cm stops it (on the third
    reading with a median: two earlier ones and this tick's)."""
    bench = Bench({"front": 10.0})
    node, ctx = drive_until(bench, median_s=median_s)
    assert [tick(node, ctx, bench) for _ in range(8)] == [Status.RUNNING] * 8
    bench = Bench({"front": 9.9})
    node, ctx = drive_until(bench, median_s=median_s)
    stops_on = 1 if median_s == 0 else 3
    statuses = [tick(node, ctx, bench) for _ in range(stops_on)]
    assert statuses == [Status.RUNNING] * (stops_on - 1) + [Status.SUCCESS]


def test_a_misread_that_stops_a_median_drive_is_reported_naming_the_node() -> None:
    """The front reads 40, then 5, then misreads 5 where the truth is 40: the median of 40,
    5, 5 stops the drive, that of 40, 5, 40 would not have."""
    bench = Bench({"front": 40.0})
    node, ctx = drive_until(bench, median_s=0.3)
    for front in (40.0, 5.0):
        bench.readings["front"] = front
        assert tick(node, ctx, bench) == Status.RUNNING
    bench.truth = {"front": 40.0}
    assert tick(node, ctx, bench) == Status.SUCCESS
    assert bench.misleads == [("front", 5.0, 40.0, "drive")]


def test_a_parallel_drive_turns_back_to_the_heading_it_began_on() -> None:
    """No wall in reach, the wheels 2 degrees left of where they began: each tick commands
    the forward speed and a turn of 6 deg/s right."""
    bench = Bench({"front": 100.0, "left": 255.0, "right": 255.0})
    node, ctx = drive_until(bench, DriveParallelUntil, speed_cm_s=10.0)
    assert tick(node, ctx, bench) == Status.RUNNING
    spin = KINEMATICS.spin_wheel_deg(2.0)
    bench.wheels = (-spin, spin)
    for _ in range(3):
        assert tick(node, ctx, bench) == Status.RUNNING
    assert (
        bench.speeds
        == [KINEMATICS.wheel_speeds(10.0, 0.0)]
        + [pytest.approx(KINEMATICS.wheel_speeds(10.0, -6.0))] * 3
    )
