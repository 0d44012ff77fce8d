"""Ticks that overrun their period: the runner counts them in the outcome and warns once,
and the trace gives each tick's I/O time where the backend measures one (the EV3's).

The robot is the scripted mock with a clock that, on chosen ticks, reads later than the
tick's start by what the tick's work took; ticks of 0.25 s keep the times exact."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from mazebot.backends.mock import MockRobot

from mazebot.trace import read_trace

HILL_CLIMB = Path(__file__).resolve().parent.parent / "trees" / "hill_climb.yaml"
CORRIDOR = "segments:\n  - sensors: {front: {start_cm: 200}, left: 12, right: 12}\n"
TICK_S = 0.25


class Slow(MockRobot):
    """A mock whose clock reads `work_s[n]` later during the n-th tick (from 0)."""

    work_s: dict[int, float] = {}
    ticks = 0

    def now(self) -> float:
        return super().now() + self.work_s.get(self.ticks, 0.0)

    def advance(self, until_s: float) -> None:
        self.ticks += 1
        super().advance(until_s)


@pytest.fixture
def slow(make_mock: Any) -> Any:
    def make(**work_s: float) -> Slow:
        robot = make_mock(CORRIDOR)
        robot.__class__ = Slow
        robot.work_s = {int(tick[1:]): s for tick, s in work_s.items()}
        return robot

    return make


def test_ticks_that_overran_are_counted_and_told_once(
    make_tree: Any, slow: Any, run_tree: Any
) -> None:
    told: list[str] = []
    robot = slow(t3=TICK_S + 0.125, t5=TICK_S + 0.5)  # the 4th and 6th ticks' work ran late
    outcome = run_tree(
        make_tree(HILL_CLIMB), robot, tick_s=TICK_S, time_limit_s=3.0, warn=told.append
    )
    assert outcome.overruns == 2
    assert outcome.as_dict()["overruns"] == 2
    assert told == [
        "tick 4 overran its 0.25 s period by 125 ms (the link or the tree is slower than "
        "--tick-s); the run goes on, and the outcome counts the ticks that overran"
    ]


def test_a_tick_that_ends_on_the_next_ones_start_is_on_time(
    make_tree: Any, slow: Any, run_tree: Any
) -> None:
    told: list[str] = []
    robot = slow(t2=TICK_S, t4=TICK_S + 0.0625)  # the 3rd tick's work took its whole period
    outcome = run_tree(
        make_tree(HILL_CLIMB), robot, tick_s=TICK_S, time_limit_s=3.0, warn=told.append
    )
    assert outcome.overruns == 1
    assert told[0].startswith("tick 5 overran its 0.25 s period by 62 ms")


def test_overruns_are_counted_without_anyone_to_tell(
    make_tree: Any, slow: Any, run_tree: Any
) -> None:
    robot = slow(t1=1.0, t2=1.0, t3=1.0)
    outcome = run_tree(make_tree(HILL_CLIMB), robot, tick_s=TICK_S, time_limit_s=3.0)
    assert outcome.overruns == 3


def test_the_trace_gives_each_ticks_io_time_where_the_backend_measures_it(
    make_tree: Any, make_mock: Any, run_tree: Any, tmp_path: Path, paper_robot: Any
) -> None:
    robot = make_mock(CORRIDOR)
    run_tree(make_tree(HILL_CLIMB), robot, trace=True, tick_s=TICK_S, time_limit_s=1.0)
    _, ticks, _ = read_trace(tmp_path / "trace.jsonl")
    assert ticks and all("io_ms" not in tick for tick in ticks)  # the mock has no link
    robot = make_mock(CORRIDOR)
    robot.io_s = 0.0123456  # what an EV3 backend's exchange took, less the brick's wait
    run_tree(make_tree(HILL_CLIMB), robot, trace=True, tick_s=TICK_S, time_limit_s=1.0)
    _, ticks, _ = read_trace(tmp_path / "trace.jsonl")
    assert [tick["io_ms"] for tick in ticks] == [12.35] * len(ticks)
