"""The control nodes and decorators, as a tree file builds them, ticked by the real Runner
on the mock: memory against reactive, sequence against fallback, each decorator's
mapping of results, retries, Parallel's counts, Timeout on the backend's clock.

Ticks are 0.25 s (exact in binary), so times are compared exactly.
"""

from __future__ import annotations

import pytest

from mazebot.trace import read_trace

TICK_S = 0.25
OPEN = "segments:\n  - sensors: {}\n"
HOLD = "KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 1000}}"
OK = "SensorBelow: {sensor: front, cm: 1000}"  # open space reads 255: succeeds
NO = "SensorBelow: {sensor: front, cm: 1}"  # fails


def tree(body: str) -> str:
    return "trees:\n  Main:\n" + "".join(f"    {line}\n" for line in body.strip().splitlines())


def front_steps(*steps: tuple[float, float]) -> str:
    pairs = ", ".join(f"[{t}, {cm}]" for t, cm in steps)
    return f"segments:\n  - sensors: {{front: {{after_s: [{pairs}]}}}}\n"


@pytest.mark.parametrize(
    ("control", "outcome", "time_s", "distance_cm"),
    [
        # the wall is near (10 cm) for the first half second, then gone
        ("Sequence", "escaped", 1.0, 10.0),  # checked once, then the drive runs to its end
        ("ReactiveSequence", "failed", 0.5, 5.0),  # checked every tick: fails, halting it
    ],
)
def test_a_sequence_remembers_its_running_child_a_reactive_one_checks_again(
    make_tree, make_mock, run_tree, control, outcome, time_s, distance_cm
) -> None:
    body = f"""
{control}:
  - SensorBelow: {{sensor: front, cm: 100}}
  - DriveDistance: {{distance_cm: 10, speed_cm_s: 10}}
"""
    robot = make_mock(front_steps((0, 10), (0.5, 255)))
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S)
    assert (result.outcome, result.time_s) == (outcome, time_s)
    assert result.distance_cm == pytest.approx(distance_cm, abs=1e-6)


@pytest.mark.parametrize(
    ("control", "time_s", "distance_cm"),
    [
        # the wall appears at 0.5 s
        ("Fallback", 1.0, 10.0),  # the first child failed once; the second runs to its end
        ("ReactiveFallback", 0.5, 5.0),  # the first is tried again each tick: it wins at 0.5 s
    ],
)
def test_a_fallback_remembers_its_running_child_a_reactive_one_tries_again(
    make_tree, make_mock, run_tree, control, time_s, distance_cm
) -> None:
    body = f"""
{control}:
  - SensorBelow: {{sensor: front, cm: 100}}
  - DriveDistance: {{distance_cm: 10, speed_cm_s: 10}}
"""
    robot = make_mock(front_steps((0, 255), (0.5, 10)))
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S)
    assert (result.outcome, result.time_s) == ("escaped", time_s)
    assert result.distance_cm == pytest.approx(distance_cm, abs=1e-6)


@pytest.mark.parametrize(
    ("decorator", "child", "outcome"),
    [
        ("Inverter", OK, "failed"),
        ("Inverter", NO, "escaped"),
        ("ForceSuccess", NO, "escaped"),
        ("ForceSuccess", OK, "escaped"),
        ("ForceFailure", OK, "failed"),
        ("ForceFailure", NO, "failed"),
        ("KeepRunningUntilFailure", NO, "failed"),
    ],
)
def test_each_decorator_maps_its_childs_result(
    make_tree, make_mock, run_tree, decorator, child, outcome
) -> None:
    body = f"{decorator}: {{child: {{{child}}}}}"
    result = run_tree(make_tree(tree(body)), make_mock(OPEN), tick_s=TICK_S)
    assert (result.outcome, result.ticks) == (outcome, 1)


def test_keep_running_until_failure_runs_while_its_child_succeeds(
    make_tree, make_mock, run_tree
) -> None:
    robot = make_mock(front_steps((0, 10), (1, 255)))
    body = "KeepRunningUntilFailure: {SensorBelow: {sensor: front, cm: 100}}"
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S)
    assert (result.outcome, result.time_s) == ("failed", 1.0)


def test_controls_and_decorators_keep_the_names_the_file_gives_them(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    body = f"""
Sequence:
  name: Steps
  children:
    - Fallback: {{name: Either, children: [{NO}, {OK}]}}
    - ReactiveSequence: {{name: Guarded, children: [{OK}]}}
    - ReactiveFallback: {{name: AnyOf, children: [{OK}]}}
    - Inverter: {{name: Not, child: {{{NO}}}}}
    - ForceSuccess: {{name: Anyway, child: {{{NO}}}}}
    - ForceFailure: {{name: NoMatter, child: {{{OK}}}}}
"""
    run_tree(make_tree(tree(body)), make_mock(OPEN), trace=True)
    header, _, _ = read_trace(tmp_path / "trace.jsonl")
    named = {name: kind for _, name, kind in header["nodes"] if name != "SensorBelow"}
    assert named == {
        "Either": "Selector",
        "Guarded": "Sequence",
        "AnyOf": "Selector",
        "Not": "Inverter",
        "Anyway": "FailureIsSuccess",
        "NoMatter": "SuccessIsFailure",
        "Steps": "Sequence",
    }


@pytest.mark.parametrize(("attempts", "ticks"), [(1, 1), (3, 3), (0, 1)])
def test_retry_gives_up_after_its_attempts(make_tree, make_mock, run_tree, attempts, ticks) -> None:
    # one attempt a tick; 0 is one try (docs/tree-language.md)
    body = f"RetryUntilSuccessful: {{num_attempts: {attempts}, child: {{{NO}}}}}"
    result = run_tree(make_tree(tree(body)), make_mock(OPEN), tick_s=TICK_S, time_limit_s=5.0)
    assert (result.outcome, result.ticks) == ("failed", ticks)


def test_retry_forever_keeps_trying(make_tree, make_mock, run_tree) -> None:
    robot = make_mock(front_steps((0, 255), (1, 5)))  # the wall shows up after 1 s
    body = "RetryUntilSuccessful: {num_attempts: -1, child: {SensorBelow: {sensor: front, cm: 10}}}"
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S)
    assert (result.outcome, result.time_s) == ("escaped", 1.0)


@pytest.mark.parametrize(
    ("counts", "children", "outcome", "ticks"),
    [
        ("{}", [OK, OK], "escaped", 1),  # all must succeed, and do
        ("{}", [OK, HOLD], "timeout", 4),  # all must succeed: one never does
        ("{}", [NO, HOLD], "failed", 1),  # one failure is enough to fail
        ("{success_count: 1}", [HOLD, OK], "escaped", 1),
        ("{success_count: -2}", [OK, HOLD, OK], "escaped", 1),  # all but one
        ("{success_count: -2}", [OK, HOLD, HOLD], "timeout", 4),
        ("{success_count: 1, failure_count: -1}", [NO, HOLD], "timeout", 4),  # all must fail
        ("{success_count: 1, failure_count: -1}", [NO, NO], "failed", 1),
        ("{failure_count: 2}", [NO, HOLD, NO], "failed", 1),
        ("{success_count: 2}", [NO, OK, HOLD], "failed", 1),  # two successes out of reach
    ],
)
def test_parallel_counts_successes_and_failures(
    make_tree, make_mock, run_tree, counts, children, outcome, ticks
) -> None:
    ports = counts.strip("{}") + ", " if counts != "{}" else ""
    body = f"Parallel: {{{ports}children: [{', '.join('{' + c + '}' for c in children)}]}}"
    result = run_tree(make_tree(tree(body)), make_mock(OPEN), tick_s=TICK_S, time_limit_s=0.75)
    assert (result.outcome, result.ticks) == (outcome, ticks)


def test_a_parallel_run_again_runs_all_its_children_again(make_tree, make_mock, run_tree) -> None:
    body = """
Repeat:
  num_cycles: 2
  child:
    Parallel:
      - Turn: {angle_deg: 10}
      - Turn: {angle_deg: -30}
"""
    result = run_tree(make_tree(tree(body)), make_mock(OPEN))
    assert (result.outcome, result.turns) == ("escaped", 4)  # both turns, twice


def test_a_parallel_that_ends_halts_its_running_children(
    make_tree, make_mock, run_tree, tmp_path
) -> None:
    body = f"""
Sequence:
  - Parallel:
      success_count: 1
      children:
        - DriveUntil: {{below_cm: 1}}
        - DriveDistance: {{distance_cm: 0}}
  - {HOLD}
"""
    robot = make_mock(OPEN)
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S, time_limit_s=1.0)
    assert result.outcome == "timeout"
    assert result.distance_cm == 0.0  # the drive was halted on the first tick, and stopped
    assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)
    assert [c.time_s for c in robot.commands if c.left_deg_s] == [0.0]


@pytest.mark.parametrize(
    ("distance_cm", "outcome"),
    [(2.5, "escaped"), (5.0, "failed")],  # done on the deadline's tick: it keeps its result
)
def test_timeout_fails_its_child_on_the_backends_clock(
    make_tree, make_mock, run_tree, distance_cm, outcome
) -> None:
    body = f"Timeout: {{after_s: 0.25, child: {{DriveDistance: {{distance_cm: {distance_cm}, speed_cm_s: 10}}}}}}"
    robot = make_mock(OPEN)
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S)
    assert (result.outcome, result.time_s) == (outcome, 0.25)
    if outcome == "failed":
        assert result.reason == "the tree failed at Main: timed out after 0.25 s"
        assert (robot.commands[-1].left_deg_s, robot.commands[-1].right_deg_s) == (0.0, 0.0)


def test_a_parallel_run_again_sends_no_stop_for_children_that_had_finished(
    make_tree, make_mock, run_tree
) -> None:
    body = """
Repeat:
  num_cycles: 2
  child:
    Parallel:
      - DriveDistance: {distance_cm: 1}
      - DriveDistance: {distance_cm: 1}
"""
    robot = make_mock(OPEN)
    result = run_tree(make_tree(tree(body)), robot, tick_s=TICK_S)
    assert result.outcome == "escaped"
    assert result.distance_cm == pytest.approx(2.0, abs=1e-6)  # 1 cm a cycle, each one tick
    # the first cycle ends at 0.25 s, both drives stopping; the second starts at 0.5 s
    speeds = [(c.time_s, c.left_deg_s != 0.0) for c in robot.commands]
    assert [moving for t, moving in speeds if t == 0.5] == [True, True]  # no stop first
