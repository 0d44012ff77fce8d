"""MedianGreater (behaviours/filtering.py) on a bench: a robot whose clock and readings the
test sets, ticked one tick at a time, so when it decides and on what is exact."""

from __future__ import annotations

import math
from typing import Any

import pytest
from bench import Bench
from hypothesis import example, given
from hypothesis import strategies as st
from mazebot.behaviours.filtering import MedianGreater, Window
from py_trees.common import Status

from mazebot.blackboard import RunBlackboard
from mazebot.context import RunContext
from mazebot.kinematics import Kinematics


def compare(bench: Bench, **ports: Any) -> tuple[MedianGreater, RunContext]:
    node = MedianGreater("compare", {"sensor": "left", "other": "right", **ports})
    ctx = RunContext(bench, Kinematics(5.6, 12.0), RunBlackboard(()))  # type: ignore[arg-type]
    node.setup(ctx=ctx)
    return node, ctx


def ticks_to_decide(node: MedianGreater, ctx: RunContext, bench: Bench, tick_s: float) -> int:
    """Tick until the node decides; how many ticks that took (its first tick counts 1)."""
    for n in range(1, 1000):
        ctx.new_tick()
        node.tick_once()
        if node.status != Status.RUNNING:
            return n
        bench.time_s += tick_s
    raise AssertionError("never decided")


tenths = st.integers(0, 2550).map(lambda k: k / 10)


@given(farther=tenths, other=tenths, margin=st.integers(0, 50).map(lambda k: k / 10))
@example(farther=20.0, other=20.0, margin=0.0)  # a tie: not farther
@example(farther=21.0, other=20.0, margin=2.0)  # farther, but by less than the margin
@example(farther=22.5, other=20.0, margin=2.0)
def test_the_first_sensor_must_read_farther_than_the_other_by_more_than_the_margin(
    farther: float, other: float, margin: float
) -> None:
    bench = Bench({"left": farther, "right": other})
    node, ctx = compare(bench, margin_cm=margin, for_s=0.25)
    ticks_to_decide(node, ctx, bench, 0.125)
    assert (node.status == Status.SUCCESS) == (farther > other + margin)


@pytest.mark.parametrize("started_s", [0.0, 7.0])
def test_it_measures_for_for_s_from_its_own_start_wherever_the_clock_is(started_s: float) -> None:
    """Ticks of 1/8 s and for_s 0.5: it decides on the fifth tick, 0.5 s after its first,
    on the five readings of those ticks, whenever in the run it starts."""
    bench = Bench({"left": 40.0, "right": 30.0})
    bench.time_s = started_s
    node, ctx = compare(bench, for_s=0.5)
    reads = {0: 40.0, 3: 5.0}  # left from the first tick, and from the fourth
    for n in range(1, 10):
        bench.readings["left"] = reads.get(n - 1, bench.readings["left"])
        ctx.new_tick()
        node.tick_once()
        if node.status != Status.RUNNING:
            break
        bench.time_s += 0.125
    # 40, 40, 40, 5, 5: the median reads farther; on a sixth tick it would not (22.5)
    assert (n, node.status) == (5, Status.SUCCESS)


@pytest.mark.parametrize("tick_s", [0.125, 0.75, 1.0])
def test_it_decides_after_three_readings_when_for_s_is_shorter_than_them(tick_s: float) -> None:
    """for_s 0 (or less than two ticks): the third reading decides, however long a tick
    (--tick-s goes up to 1 s), not a timeout."""
    for for_s in (0.0, 0.5):
        bench = Bench({"left": 40.0, "right": 30.0})
        node, ctx = compare(bench, for_s=for_s)
        assert ticks_to_decide(node, ctx, bench, tick_s) == max(3, math.ceil(for_s / tick_s) + 1)
        assert node.status == Status.SUCCESS, node.feedback_message


def test_a_misread_that_changes_the_decision_is_reported_naming_the_node() -> None:
    """The left reads 40, then 5, then misreads 5 where the truth is 50: the median of 40,
    5, 5 is no farther than the right, that of 40, 5, 50 is."""
    bench = Bench({"left": 40.0, "right": 30.0})
    node, ctx = compare(bench, for_s=0.0)
    for left in (40.0, 5.0):
        bench.readings["left"] = left
        ctx.new_tick()
        node.tick_once()
        bench.time_s += 0.125
    assert node.status == Status.RUNNING
    bench.truth = {"left": 50.0, "right": 30.0}
    ctx.new_tick()
    node.tick_once()
    assert node.status == Status.FAILURE
    assert bench.misleads == [("left", 5.0, 50.0, "compare")]


def test_a_window_holds_the_readings_younger_than_its_seconds() -> None:
    """DriveUntil's median_s: a reading exactly that old is out of the median."""
    window = Window(0.25)
    window.add(0.0, 1.0)
    window.add(0.125, 2.0)
    assert window.prior(0.125) == [1.0, 2.0]
    assert window.prior(0.25) == [2.0]
    assert window.values() == [2.0]
